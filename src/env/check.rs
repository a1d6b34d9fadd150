//! The checks applied to whatever an environment returns: observations
//! against the spec ([`ObsCheck`]), rewards finite, actions in range.

use super::{Env, EnvSpec, FeatureKind, Step};
use crate::error::{Error, Result};
use crate::rng::Rng;

/// The per-step observation check of [`EnvSpec::check_observation`],
/// compiled once from a spec into flat bounds: for every feature
/// `lo <= v <= hi` (for a continuous feature the finite range, so that the
/// test also rejects NaN and infinities), and an integer value for a
/// discrete one. [`ObsCheck::passes`] is a branch-free pass; when it fails,
/// [`ObsCheck::check`] asks the spec for the message.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObsCheck {
    lo: Vec<f64>,
    hi: Vec<f64>,
    integral: Vec<bool>,
    /// Some discrete range reaches past `+-2^51`, where the rounding test of
    /// [`ObsCheck::passes`] does not hold: use conversions instead.
    wide: bool,
}

/// `1.5 * 2^52`: for `|v| < 2^51`, `v + ROUND - ROUND` is `v` rounded to an
/// integer (two additions, where a checked float-to-int conversion costs a
/// dozen instructions).
const ROUND: f64 = 6_755_399_441_055_744.0;

impl ObsCheck {
    /// The check of `spec`'s observations.
    pub fn new(spec: &EnvSpec) -> Self {
        let mut c = ObsCheck::default();
        c.extend(spec);
        c
    }

    fn extend(&mut self, spec: &EnvSpec) {
        for f in &spec.features {
            let (lo, hi, integral) = match f.kind {
                FeatureKind::Discrete { min, max } => (min as f64, max as f64, true),
                FeatureKind::Continuous { .. } => (f64::MIN, f64::MAX, false),
            };
            self.wide |= integral && (lo <= -ROUND / 3.0 || hi >= ROUND / 3.0);
            self.lo.push(lo);
            self.hi.push(hi);
            self.integral.push(integral);
        }
    }

    /// Make this the check of `spec` (a no-op when it already is; costs
    /// one pass over the features).
    pub fn prepare(&mut self, spec: &EnvSpec) {
        let same = self.lo.len() == spec.features.len()
            && spec.features.iter().enumerate().all(|(i, f)| match f.kind {
                FeatureKind::Discrete { min, max } => {
                    self.integral[i] && self.lo[i] == min as f64 && self.hi[i] == max as f64
                }
                FeatureKind::Continuous { .. } => !self.integral[i],
            });
        if !same {
            self.lo.clear();
            self.hi.clear();
            self.integral.clear();
            self.wide = false;
            self.extend(spec);
        }
    }

    /// Whether `obs` is a valid observation.
    #[inline]
    pub fn passes(&self, obs: &[f64]) -> bool {
        let mut ok = obs.len() == self.lo.len();
        let values = obs.iter().zip(&self.lo).zip(&self.hi).zip(&self.integral);
        if self.wide {
            for (((&v, &lo), &hi), &int) in values {
                ok &= (v >= lo) & (v <= hi) & (!int | ((v as i64) as f64 == v));
            }
        } else {
            for (((&v, &lo), &hi), &int) in values {
                ok &= (v >= lo) & (v <= hi) & (!int | (v + ROUND - ROUND == v));
            }
        }
        ok
    }

    /// `Ok` for a valid observation, else the spec's error message.
    #[inline]
    pub fn check(&self, spec: &EnvSpec, obs: &[f64]) -> Result<()> {
        if self.passes(obs) {
            Ok(())
        } else {
            spec.check_observation(obs)
        }
    }
}

/// Reset `env` and check the observation it wrote.
pub fn checked_reset<E: Env + ?Sized>(env: &mut E, rng: &mut Rng, obs: &mut Vec<f64>) -> Result<()> {
    obs.clear();
    env.reset(rng, obs);
    env.spec().check_observation(obs)
}

/// [`checked_reset`] with the observation checked by `check`, compiled from
/// `env`'s spec (see [`ObsCheck::prepare`]).
pub fn checked_reset_with<E: Env + ?Sized>(
    env: &mut E,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    check: &ObsCheck,
) -> Result<()> {
    obs.clear();
    env.reset(rng, obs);
    check.check(env.spec(), obs)
}

/// Step `env` with a checked action, and check the observation and reward it
/// returned. `step_index` is only used in error messages.
pub fn checked_step<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
) -> Result<Step> {
    step_then_check(env, action, rng, obs, step_index, |spec, obs| {
        spec.check_observation(obs)
    })
}

/// The largest reward magnitude accepted from an environment: beyond it
/// returns summed over long episodes overflow the Q-values.
pub const MAX_REWARD: f64 = 1e12;

/// [`checked_step`] with the observation checked by `check`, compiled from
/// `env`'s spec (the learning loop's per-step path).
pub fn checked_step_with<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
    check: &ObsCheck,
) -> Result<Step> {
    step_then_check(env, action, rng, obs, step_index, |spec, obs| check.check(spec, obs))
}

#[inline]
fn step_then_check<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
    check: impl FnOnce(&EnvSpec, &[f64]) -> Result<()>,
) -> Result<Step> {
    let n_actions = env.spec().n_actions();
    if action >= n_actions {
        return Err(Error::BadAction { action, n_actions });
    }
    obs.clear();
    let step = env.step(action, rng, obs);
    if !(step.reward.is_finite() && step.reward.abs() <= MAX_REWARD) {
        return Err(Error::BadReward {
            reward: step.reward,
            step: step_index,
        });
    }
    check(env.spec(), obs)?;
    Ok(step)
}
