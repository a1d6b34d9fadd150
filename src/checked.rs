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
