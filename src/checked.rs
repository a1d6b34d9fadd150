//! Hyper-parameters, validated once into checked parameters (linfa's
//! pattern): build a params struct, call `.check()`, and hand the checked
//! value to a learner. Every params struct is serde-(de)serialisable.

use serde::{Deserialize, Serialize};
use std::ops::Deref;

/// Parameters that passed their `check()`. Dereferences to the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Checked<P>(pub(crate) P);

impl<P> Deref for Checked<P> {
    type Target = P;
    fn deref(&self) -> &P {
        &self.0
    }
}

impl<P> Checked<P> {
    /// The parameters, for editing and re-checking.
    pub fn into_inner(self) -> P {
        self.0
    }
}

/// Check `alpha` (learning rate) and `gamma` (discount) ranges.
pub(crate) fn check_td(alpha: f64, gamma: f64) -> crate::Result<()> {
    if !(alpha > 0.0 && alpha <= 1.0) {
        return Err(crate::Error::param(
            "alpha",
            alpha,
            "the learning rate must be in (0, 1]",
        ));
    }
    if !(0.0..1.0).contains(&gamma) {
        return Err(crate::Error::param("gamma", gamma, "the discount must be in [0, 1)"));
    }
    Ok(())
}
