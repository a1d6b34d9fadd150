//! Helpers shared by the integration tests (each test crate uses a part of
//! them, hence `dead_code` is allowed).
#![allow(dead_code)]

pub mod json;

use utree::prelude::*;
use utree_envs::grid::GridFootball;

/// A SANDS tree on the unbiased store with split threshold `threshold`,
/// the other parameters at their defaults.
pub fn sands_agent(env: &GridFootball, threshold: f64) -> UTree<Sands, UnbiasedStore> {
    let p = UTreeParams::new().threshold(threshold).check().unwrap();
    UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap()
}

/// A constant exploration rate `e` (no decay).
pub fn constant_epsilon(e: f64) -> EpsilonSchedule {
    EpsilonSchedule {
        start: e,
        decay: 1.0,
        min: e,
        hold: None,
    }
}

/// A corridor along one feature `x` from its lower bound `lo` to its upper
/// bound `hi`: an episode starts at `lo`, action `a` moves `x` by its step
/// (clamped to `[lo, hi]`), reaching `hi` ends the episode with +1 and every
/// other step pays `step_reward`.
pub struct Corridor {
    spec: EnvSpec,
    steps: Vec<f64>,
    lo: f64,
    hi: f64,
    step_reward: f64,
    x: f64,
}

impl Corridor {
    /// A corridor named `name` along `feature` with the actions `(name, step)`.
    pub fn new(name: &str, feature: Feature, actions: &[(&str, f64)], step_reward: f64) -> Self {
        let (lo, hi) = match feature.kind {
            FeatureKind::Discrete { min, max } => (min as f64, max as f64),
            FeatureKind::Continuous { low, high } => (low, high),
        };
        Corridor {
            spec: EnvSpec {
                name: name.into(),
                features: vec![feature],
                actions: actions.iter().map(|(n, _)| n.to_string()).collect(),
            },
            steps: actions.iter().map(|&(_, s)| s).collect(),
            lo,
            hi,
            step_reward,
            x: lo,
        }
    }
}

impl Env for Corridor {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.x = self.lo;
        obs.push(self.x);
    }
    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.x = (self.x + self.steps[action]).clamp(self.lo, self.hi);
        obs.push(self.x);
        if self.x >= self.hi {
            Step::terminated(1.0)
        } else {
            Step::running(self.step_reward)
        }
    }
}

/// A continuous corridor `x` in `[0, 10]` walked left or right by 1, each
/// step paying -0.01, cut at 200 steps.
pub fn continuous_corridor() -> TimeLimit<Corridor> {
    TimeLimit::new(
        Corridor::new(
            "corridor",
            Feature::continuous("x", 0.0, 10.0),
            &[("left", -1.0), ("right", 1.0)],
            -0.01,
        ),
        200,
    )
}

/// `n` observations drawn uniformly over each feature's range: every value
/// of a discrete feature, a continuous feature's bounds widened by a tenth
/// on each side (values outside the nominal bounds are valid input).
pub fn random_observations(spec: &EnvSpec, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rng_from_seed(seed);
    (0..n)
        .map(|_| {
            spec.features
                .iter()
                .map(|f| match f.kind {
                    FeatureKind::Discrete { min, max } => rng.random_range(min..=max) as f64,
                    FeatureKind::Continuous { low, high } => {
                        let pad = 0.1 * (high - low);
                        rng.random_range(low - pad..high + pad)
                    }
                })
                .collect()
        })
        .collect()
}

/// The system's C compiler (`CC`, else `cc`), if it runs. With
/// `UTREE_REQUIRE_CC` set (CI), a missing compiler is a failure, not a skip.
pub fn c_compiler() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    match std::process::Command::new(&cc).arg("--version").output() {
        Ok(o) if o.status.success() => Some(cc),
        _ => {
            assert!(
                std::env::var_os("UTREE_REQUIRE_CC").is_none(),
                "UTREE_REQUIRE_CC is set but the C compiler `{cc}` does not run"
            );
            eprintln!("C export check skipped: no C compiler (`{cc}`) on this machine");
            None
        }
    }
}
