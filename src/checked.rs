//! Hyper-parameters, validated once into checked parameters (linfa's
//! pattern): build a params struct, call `.check()`, and hand the checked
//! value to a learner. Every params struct is serde-(de)serialisable, and
//! deserialising a `Checked<P>` runs the same check: no file or config
//! gets around it.

use serde::{Deserialize, Deserializer, Serialize};
use std::ops::Deref;

/// Parameters that validate themselves into [`Checked`] parameters.
pub trait Check: Sized {
    /// Validate: the checked parameters, or an error naming the first
    /// parameter out of range and its accepted range.
    fn check(self) -> crate::Result<Checked<Self>>;
}

/// Parameters that passed their `check()`. Dereferences to the parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Checked<P>(pub(crate) P);

impl<'de, P: Deserialize<'de> + Check> Deserialize<'de> for Checked<P> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        P::deserialize(d)?.check().map_err(serde::de::Error::custom)
    }
}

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
