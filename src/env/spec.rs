//! What an environment declares: its observation features ([`Feature`],
//! [`FeatureKind`]) and actions, in an [`EnvSpec`].

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The kind of one observation feature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FeatureKind {
    /// Integer values in `min..=max` (stored as `f64`). Tree thresholds on a
    /// discrete feature are `v + 0.5`.
    Discrete {
        /// Smallest value.
        min: i64,
        /// Largest value (inclusive).
        max: i64,
    },
    /// Real values, nominally in `[low, high]` (units are the environment's;
    /// the bounds are used for binning by flat learners and for plots, and
    /// values outside them are accepted as long as they are finite).
    Continuous {
        /// Nominal lower bound.
        low: f64,
        /// Nominal upper bound.
        high: f64,
    },
}

/// One named observation feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feature {
    /// Name, used in tree exports (e.g. `ball_x`).
    pub name: String,
    /// Kind and range.
    pub kind: FeatureKind,
    /// Unit for exports (e.g. `m`, `rad`, `cell`); empty when unitless.
    pub unit: String,
}

impl Feature {
    /// A discrete feature with values `min..=max`.
    pub fn discrete(name: impl Into<String>, min: i64, max: i64) -> Self {
        Feature {
            name: name.into(),
            kind: FeatureKind::Discrete { min, max },
            unit: String::new(),
        }
    }

    /// A continuous feature with nominal bounds `[low, high]`.
    pub fn continuous(name: impl Into<String>, low: f64, high: f64) -> Self {
        Feature {
            name: name.into(),
            kind: FeatureKind::Continuous { low, high },
            unit: String::new(),
        }
    }

    /// Set the unit shown in exports.
    pub fn with_unit(mut self, unit: impl Into<String>) -> Self {
        self.unit = unit.into();
        self
    }

    /// `name [unit]`, or the name alone for a feature without a unit: how
    /// exports (rules, DOT, pictures) name the feature.
    pub fn label(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }

    /// Number of distinct values of a discrete feature; `None` for a
    /// continuous one, an empty range, or more values than a `u64` counts
    /// (the full `i64` range).
    pub fn cardinality(&self) -> Option<u64> {
        match self.kind {
            FeatureKind::Discrete { min, max } => u64::try_from(i128::from(max) - i128::from(min) + 1)
                .ok()
                .filter(|&n| n > 0),
            FeatureKind::Continuous { .. } => None,
        }
    }

    /// Whether the feature is discrete.
    pub fn is_discrete(&self) -> bool {
        matches!(self.kind, FeatureKind::Discrete { .. })
    }
}

/// What an environment observes and what it can do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// Environment name, for reports.
    pub name: String,
    /// Observation features, in observation order.
    pub features: Vec<Feature>,
    /// Action names; action `i` is `actions[i]`.
    pub actions: Vec<String>,
}

impl EnvSpec {
    /// Number of observation features.
    pub fn n_features(&self) -> usize {
        self.features.len()
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// Check that the spec is usable: at least one feature and one action,
    /// non-empty ranges, finite bounds, unique feature names.
    pub fn validate(&self) -> Result<()> {
        if self.features.is_empty() {
            return Err(Error::InvalidSpec(format!(
                "`{}` declares no observation features; add at least one Feature to EnvSpec::features",
                self.name
            )));
        }
        if self.actions.is_empty() || self.actions.len() > u16::MAX as usize {
            return Err(Error::InvalidSpec(format!(
                "`{}` declares {} actions; U-Tree needs between 1 and {} discrete actions",
                self.name,
                self.actions.len(),
                u16::MAX
            )));
        }
        for (i, f) in self.features.iter().enumerate() {
            match f.kind {
                FeatureKind::Discrete { min, max } if min > max => {
                    return Err(Error::InvalidSpec(format!(
                        "feature {i} `{}` has an empty range {min}..={max}; use min <= max",
                        f.name
                    )))
                }
                // Values travel as f64: a range wider than 2^53 has integers
                // that an f64 cannot hold.
                FeatureKind::Discrete { min, max } if i128::from(max) - i128::from(min) >= 1 << 53 => {
                    return Err(Error::InvalidSpec(format!(
                        "feature {i} `{}` has the range {min}..={max}, wider than 2^53 values; \
                         declare it continuous, or narrow the range",
                        f.name
                    )))
                }
                FeatureKind::Continuous { low, high } if !(low.is_finite() && high.is_finite() && low < high) => {
                    return Err(Error::InvalidSpec(format!(
                        "feature {i} `{}` has bounds [{low}, {high}]; use finite bounds with low < high",
                        f.name
                    )))
                }
                _ => {}
            }
            if self.features[..i].iter().any(|g| g.name == f.name) {
                return Err(Error::InvalidSpec(format!(
                    "feature name `{}` is used twice; feature names must be unique",
                    f.name
                )));
            }
        }
        Ok(())
    }

    /// Index of the feature called `name`.
    pub fn feature_index(&self, name: &str) -> Option<usize> {
        self.features.iter().position(|f| f.name == name)
    }

    /// Check one observation against the spec: its length, finiteness, and
    /// for discrete features an integer value inside the declared range.
    pub fn check_observation(&self, obs: &[f64]) -> Result<()> {
        // Fast path: one branch-free pass; the messages below are only built
        // for a bad observation. (A loop that checks every step uses the
        // compiled [`ObsCheck`] instead.)
        let mut ok = obs.len() == self.features.len();
        for (&v, f) in obs.iter().zip(&self.features) {
            ok &= match f.kind {
                FeatureKind::Discrete { min, max } => v >= min as f64 && v <= max as f64 && (v as i64) as f64 == v,
                _ => v.is_finite(),
            };
        }
        if ok {
            return Ok(());
        }
        if obs.len() != self.features.len() {
            return Err(Error::BadObservation(format!(
                "`{}` wrote {} values but its spec declares {} features; write exactly one value per feature",
                self.name,
                obs.len(),
                self.features.len()
            )));
        }
        for (i, (&v, f)) in obs.iter().zip(&self.features).enumerate() {
            if !v.is_finite() {
                return Err(Error::BadObservation(format!(
                    "feature {i} `{}` is {v}; observations must be finite",
                    f.name
                )));
            }
            if let FeatureKind::Discrete { min, max } = f.kind {
                // `v as i64` is a plain conversion instruction (`fract` calls libm).
                if v < min as f64 || v > max as f64 || (v as i64) as f64 != v {
                    return Err(Error::BadObservation(format!(
                        "discrete feature {i} `{}` is {v}; it must be an integer in {min}..={max} (fix the value, or widen the range in the spec)",
                        f.name
                    )));
                }
            }
        }
        Ok(())
    }

    /// [`check_observation`](Self::check_observation), and every continuous
    /// value inside its feature's declared bounds: the strict rule
    /// ([`Buffers::strict_bounds`](crate::train::Buffers::strict_bounds),
    /// [`Trainer::strict_bounds`](crate::train::Trainer::strict_bounds),
    /// [`Strict`](crate::policy::Strict)). By default the bounds are
    /// nominal: a finite value outside them is valid (a flat table puts it
    /// in the end bin, a tree follows its thresholds).
    pub fn check_within_bounds(&self, obs: &[f64]) -> Result<()> {
        self.check_observation(obs)?;
        for (i, (&v, f)) in obs.iter().zip(&self.features).enumerate() {
            if let FeatureKind::Continuous { low, high } = f.kind {
                if !(low..=high).contains(&v) {
                    return Err(Error::BadObservation(format!(
                        "feature {i} `{}` is {v}, outside its declared bounds [{low}, {high}] (strict bounds: \
                         widen the bounds in the spec, or leave strict bounds off to accept it)",
                        f.name
                    )));
                }
            }
        }
        Ok(())
    }
}
