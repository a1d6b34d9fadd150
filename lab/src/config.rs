//! The TOML configuration of the physics football job (see
//! `docs/rules/physics-football.md` for the task): environment, learners
//! and evaluation, with named presets under `lab/presets/`. Unknown keys
//! are refused, and values out of range are reported by their key.
//!
//! ```toml
//! opponents = "static"
//! methods = ["sarsa", "sands", "smgr"]
//! episodes = 1500
//! seed = 1
//!
//! [env]
//! obs = "both"
//!
//! [learn]
//! gamma = 0.95
//! thresholds = { sands = 0.001 }
//!
//! [learn.epsilon]
//! decay = 0.998
//! ```

use crate::api::{ChildQ, EpsilonSchedule, Method, Potential, RunConfig};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use utree::learn::UTreeParams;

use utree_envs::grid::Opponents;
use utree_envs::physics::{approach_potential, physics_spec, ObsGroups, PhysicsConfig};

/// The physics football job: what `examples/rapier_football.rs` runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsJob {
    /// Opponent kind.
    pub opponents: Opponents,
    /// Methods, each trained once (no repeats).
    pub methods: Vec<Method>,
    /// Learning episodes per method.
    pub episodes: usize,
    /// Seed.
    pub seed: u64,
    /// The environment.
    pub env: EnvSettings,
    /// The learners: the keys a TOML file leaves out take the library's
    /// defaults; with no file, the default job's.
    #[serde(default)]
    pub learn: LearnSettings,
    /// The frozen evaluation and the tree files.
    pub eval: EvalSettings,
}

/// Observation, drive and shaping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvSettings {
    /// Observation groups: absolute, egocentric or both.
    pub obs: ObsGroups,
    /// Also observe the learner's odometry (not in the task's observation).
    pub odometry: Odometry,
    /// Wheel acceleration limit, m/s^2.
    pub accel: f64,
    /// Potential-based shaping of the learners; `{ ball = 0.0, goal = 0.0 }`
    /// (or absent, when the defaults hold none) is the task's reward alone.
    /// Reported figures are always the task's.
    pub shaping: Option<Shaping>,
}

/// The learner's odometry in the observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Odometry {
    /// None (the task's observation).
    #[default]
    Off,
    /// The wheel speeds.
    Wheels,
    /// The body's speed and spin rate.
    Twist,
}

/// Shaping potential: minus `ball` times the learner-ball distance plus
/// `goal` times the ball-goal distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shaping {
    /// Weight of the learner-ball distance.
    pub ball: f64,
    /// Weight of the ball-goal distance.
    pub goal: f64,
}

/// Settings of every learner. A key left out takes the library's default
/// for the job's budget ([`RunConfig::new`]; `docs/rules/utree.md`), so a
/// job states only what it changes, and every key it sets is one its rules
/// justify (`docs/rules/physics-football.md`, "The default job").
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnSettings {
    /// Learning rate of every method's SARSA update.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Discount per 0.1 s control step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// Trace decay of SARSA(lambda) (0 = one-step SARSA).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    /// Bins per continuous feature of the flat SARSA table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bins: Option<usize>,
    /// Split thresholds per method (absent: the method's default).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub thresholds: BTreeMap<Method, f64>,
    /// Softmax temperatures of SANDS and SMGR (absent: the default).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub tau: BTreeMap<Method, f64>,
    /// Samples per leaf.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity: Option<usize>,
    /// Samples a leaf needs before it is evaluated (absent: two thirds of
    /// the capacity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_leaf_samples: Option<usize>,
    /// Samples of an action a candidate split needs on each side.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_side: Option<usize>,
    /// Thresholds scored per continuous feature, at evenly spaced
    /// quantiles (0 = every midpoint).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_thresholds: Option<usize>,
    /// Stop splitting a tree at this many leaves (absent: no limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_leaves: Option<usize>,
    /// Re-evaluate a full leaf only after this many new samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reevaluate_after: Option<u32>,
    /// Permutations of the noise yardstick of continuous splits (0 = off;
    /// see `Extensions::noise_permutations`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_permutations: Option<u8>,
    /// Steps per tree sample (k-step returns).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_steps: Option<u8>,
    /// Q-values of a split's children: `copy`, `zero` or `mean`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub child_q: Option<String>,
    /// Start each tree from the flat table's grid with this many bins per
    /// feature (0 = one leaf).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_bins: Option<usize>,
    /// SANDS in its advantage form.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sands_advantage: Option<bool>,
    /// Exploration schedule (each key left out: the library's schedule for
    /// the budget, [`EpsilonSchedule::for_budget`]).
    #[serde(skip_serializing_if = "Epsilon::is_empty")]
    pub epsilon: Epsilon,
    /// Flat SARSA's exploration, where it differs from the trees': each
    /// key left out is `epsilon`'s.
    #[serde(skip_serializing_if = "Epsilon::is_empty")]
    pub sarsa_epsilon: Epsilon,
}

impl LearnSettings {
    /// The default job's learner keys (`lab/presets/learn.toml`): the
    /// task's discount and the flat table's 3 bins, and the keys its rules
    /// justify by a measurement.
    pub fn default_job() -> Self {
        LearnSettings {
            gamma: Some(0.999),
            bins: Some(3),
            thresholds: BTreeMap::from([(Method::Sands, 0.001)]),
            max_thresholds: Some(24),
            reevaluate_after: Some(8),
            sample_steps: Some(10),
            initial_bins: Some(3),
            sarsa_epsilon: Epsilon {
                start: Some(1.0),
                decay: Some(0.99975),
                min: Some(0.005),
                hold: None,
            },
            ..Self::default()
        }
    }
}

/// Decaying epsilon-greedy exploration; a key left out takes the library's
/// schedule for the budget.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Epsilon {
    /// Rate of the first episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Decay per episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decay: Option<f64>,
    /// Floor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Exponent of how long an exploratory action is held
    /// (`EpsilonSchedule::hold`; left out, one step at a time).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<f64>,
}

impl Epsilon {
    /// No key set: the library's schedule.
    pub fn is_empty(&self) -> bool {
        *self == Epsilon::default()
    }
    /// These keys over `base`'s: each key left out here is `base`'s.
    pub fn over(&self, base: &Epsilon) -> Epsilon {
        Epsilon {
            start: self.start.or(base.start),
            decay: self.decay.or(base.decay),
            min: self.min.or(base.min),
            hold: self.hold.or(base.hold),
        }
    }
    /// The schedule for a budget of `episodes`: the keys set over the
    /// library's [`EpsilonSchedule::for_budget`].
    pub fn schedule(&self, episodes: usize) -> EpsilonSchedule {
        let lib = EpsilonSchedule::for_budget(episodes);
        let start = self.start.unwrap_or(lib.start);
        EpsilonSchedule {
            start,
            decay: self.decay.unwrap_or(lib.decay),
            min: self.min.unwrap_or(lib.min).min(start),
            hold: self.hold,
        }
    }
}

/// Frozen evaluation and tree files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalSettings {
    /// Episodes of the frozen policies after training (0 = none).
    pub episodes: usize,
    /// Exploration rate of the second frozen evaluation.
    pub eps: f64,
    /// A tree deeper than this also gets `<method>_tree_top.dot`.
    pub dot_depth: u32,
    /// Greedy episodes of every method's frozen policy pictured in
    /// `<method>_episodes.svg`, from seeded starts that are the same for
    /// every method (0 = none; at most [`MAX_RENDER_STARTS`]).
    pub render_starts: usize,
}

/// The most frozen evaluation episodes a job may ask for.
pub const MAX_EVAL_EPISODES: usize = 10_000_000;

/// The most starts a picture of episodes holds.
pub const MAX_RENDER_STARTS: usize = 16;

impl Default for PhysicsJob {
    fn default() -> Self {
        PhysicsJob {
            opponents: Opponents::Static,
            methods: vec![Method::Sarsa, Method::Sands, Method::Smgr],
            episodes: 20_000,
            seed: 1,
            env: EnvSettings::default(),
            learn: LearnSettings::default_job(),
            eval: EvalSettings::default(),
        }
    }
}

impl Default for EnvSettings {
    fn default() -> Self {
        EnvSettings {
            obs: ObsGroups::Egocentric,
            odometry: Odometry::Wheels,
            accel: 2.0,
            shaping: Some(Shaping { ball: 3.0, goal: 3.0 }),
        }
    }
}

impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            episodes: 100,
            eps: 0.1,
            dot_depth: 4,
            render_starts: 4,
        }
    }
}

/// The named presets: `lab/presets/<name>.toml`.
pub const PRESETS: [(&str, &str); 4] = [
    ("learn", include_str!("../presets/learn.toml")),
    ("plain", include_str!("../presets/plain.toml")),
    ("grid-start", include_str!("../presets/grid-start.toml")),
    ("discount", include_str!("../presets/discount.toml")),
];

/// `key = value: why` for a value out of range.
fn bad(key: &str, value: impl std::fmt::Display, why: &str) -> String {
    format!("{key} = {value}: {why}")
}

impl PhysicsJob {
    /// Parse and validate a TOML text (`what` names it in errors).
    pub fn from_toml(text: &str, what: &str) -> Result<Self, String> {
        let job: PhysicsJob = toml::from_str(text).map_err(|e| format!("{what}: {e}"))?;
        job.validate().map_err(|e| format!("{what}: {e}"))?;
        Ok(job)
    }

    /// Load and validate a TOML file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// A named preset.
    pub fn preset(name: &str) -> Result<Self, String> {
        match PRESETS.iter().find(|p| p.0 == name) {
            Some((n, text)) => Self::from_toml(text, &format!("preset {n}")),
            None => Err(format!(
                "no preset `{name}`; the presets are {}",
                PRESETS.map(|p| p.0).join(", ")
            )),
        }
    }

    /// As TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a job serialises")
    }

    /// Check every range; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |key: &str, v: f64, open_low: bool| {
            let ok = if open_low {
                v > 0.0 && v <= 1.0
            } else {
                (0.0..=1.0).contains(&v)
            };
            if ok {
                Ok(())
            } else {
                let range = if open_low { "(0, 1]" } else { "[0, 1]" };
                Err(bad(key, v, &format!("must be in {range}")))
            }
        };
        if self.methods.is_empty() {
            return Err("methods lists no method".into());
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(bad("methods", m, "each method runs once; it is listed twice"));
            }
        }
        if self.episodes == 0 {
            return Err(bad("episodes", 0, "run at least one episode"));
        }
        let (env, l, e) = (&self.env, &self.learn, &self.learn.epsilon);
        // A differential-drive robot's wheels: up to 1,000 m/s^2 (a hundred g).
        if !(env.accel > 0.0 && env.accel <= 1000.0) {
            return Err(bad("env.accel", env.accel, "must be a number of m/s^2 in (0, 1000]"));
        }
        if let Some(s) = env.shaping {
            if !(s.ball.is_finite() && s.goal.is_finite() && s.ball.abs() <= 1e9 && s.goal.abs() <= 1e9) {
                return Err(bad(
                    "env.shaping",
                    format!("{s:?}"),
                    "weights must be finite numbers within ±1e9 (per metre)",
                ));
            }
        }
        if self.eval.episodes > MAX_EVAL_EPISODES {
            return Err(bad(
                "eval.episodes",
                self.eval.episodes,
                &format!("at most {MAX_EVAL_EPISODES} evaluation episodes"),
            ));
        }
        for (key, sched) in [("learn.epsilon", e), ("learn.sarsa_epsilon", &l.sarsa_epsilon)] {
            // The library's rule for the exponent, under this file's key.
            if let Some(h) = sched.hold {
                if let Err(utree::Error::InvalidParam { reason, .. }) = EpsilonSchedule::check_hold(h) {
                    return Err(bad(&format!("{key}.hold"), h, &reason));
                }
            }
            let start = sched.start.unwrap_or(EpsilonSchedule::for_budget(self.episodes).start);
            if let Some(min) = sched.min {
                if min > start {
                    return Err(bad(
                        &format!("{key}.min"),
                        min,
                        &format!("the floor must not exceed {key}.start ({start})"),
                    ));
                }
            }
        }
        let opt = |key: &str, v: Option<f64>, open_low: bool| v.map_or(Ok(()), |v| unit(key, v, open_low));
        opt("learn.alpha", l.alpha, true)?;
        opt("learn.gamma", l.gamma, true)?;
        opt("learn.lambda", l.lambda, false)?;
        opt("learn.epsilon.start", e.start, false)?;
        opt("learn.epsilon.decay", e.decay, true)?;
        opt("learn.epsilon.min", e.min, false)?;
        let s = &l.sarsa_epsilon;
        opt("learn.sarsa_epsilon.start", s.start, false)?;
        opt("learn.sarsa_epsilon.decay", s.decay, true)?;
        opt("learn.sarsa_epsilon.min", s.min, false)?;
        unit("eval.eps", self.eval.eps, false)?;
        if self.eval.render_starts > MAX_RENDER_STARTS {
            return Err(bad(
                "eval.render_starts",
                self.eval.render_starts,
                &format!("at most {MAX_RENDER_STARTS} starts fit one picture"),
            ));
        }
        for (key, v) in [
            ("learn.bins", l.bins),
            ("learn.capacity", l.capacity),
            ("learn.min_side", l.min_side),
            ("learn.sample_steps", l.sample_steps.map(usize::from)),
            ("learn.reevaluate_after", l.reevaluate_after.map(|n| n as usize)),
        ] {
            if v == Some(0) {
                return Err(bad(key, 0, "must be at least 1"));
            }
        }
        let capacity = l.capacity.unwrap_or(UTreeParams::default().capacity);
        if l.min_leaf_samples.is_some_and(|n| n == 0 || n > capacity) {
            return Err(bad(
                "learn.min_leaf_samples",
                l.min_leaf_samples.unwrap_or(0),
                &format!("must be in 1..={capacity} (learn.capacity)"),
            ));
        }
        if l.max_leaves == Some(0) {
            return Err(bad("learn.max_leaves", 0, "must be at least 1 (absent: no limit)"));
        }
        if l.initial_bins == Some(1) {
            return Err(bad("learn.initial_bins", 1, "use 0 (one leaf) or at least 2 bins"));
        }
        for (key, map) in [("learn.thresholds", &l.thresholds), ("learn.tau", &l.tau)] {
            for (m, v) in map {
                if !(v.is_finite() && *v >= 0.0) {
                    return Err(bad(&format!("{key}.{m}"), v, "must be a non-negative number"));
                }
            }
        }
        if l.tau.values().any(|&t| t == 0.0) {
            return Err(bad("learn.tau", 0, "a temperature must be positive"));
        }
        self.child_q()?;
        Ok(())
    }

    /// The child rule (absent: the library's).
    pub fn child_q(&self) -> Result<ChildQ, String> {
        match &self.learn.child_q {
            None => Ok(ChildQ::default()),
            Some(s) => s
                .parse()
                .map_err(|_| bad("learn.child_q", s, "use `copy`, `zero` or `mean`")),
        }
    }

    /// The environment's configuration.
    pub fn physics(&self) -> Result<PhysicsConfig, String> {
        let mut cfg = PhysicsConfig::new(self.opponents).obs(self.env.obs);
        cfg = match self.env.odometry {
            Odometry::Off => cfg,
            Odometry::Wheels => cfg.odometry(true),
            Odometry::Twist => cfg.twist_odometry(),
        };
        cfg.drive.max_accel = self.env.accel;
        cfg.validate().map_err(|e| e.to_string())?;
        Ok(cfg)
    }

    /// The learners' shaping potential on `cfg`'s observation, if any.
    pub fn potential(&self, cfg: &PhysicsConfig) -> Result<Option<Potential>, String> {
        self.env
            .shaping
            .filter(|s| s.ball != 0.0 || s.goal != 0.0)
            .map(|s| approach_potential(&physics_spec(cfg), s.ball, s.goal).map_err(|e| e.to_string()))
            .transpose()
    }

    /// The run configuration of one method (without the shaping
    /// potential): the library's defaults for the job's budget
    /// ([`RunConfig::new`]) with the keys the job sets.
    pub fn run_config(&self, method: Method, seed: u64) -> Result<RunConfig, String> {
        let l = &self.learn;
        let mut cfg = RunConfig::new(method, self.episodes, seed);
        cfg.utree.epsilon = l.epsilon.schedule(self.episodes);
        cfg.sarsa.epsilon = l.sarsa_epsilon.over(&l.epsilon).schedule(self.episodes);
        if let Some(g) = l.gamma {
            cfg = cfg.gamma(g);
        }
        if let Some(a) = l.alpha {
            cfg = cfg.alpha(a);
        }
        if let Some(x) = l.lambda {
            cfg = cfg.lambda(x);
        }
        cfg.threshold = l.thresholds.get(&method).copied();
        cfg.tau = l.tau.get(&method).copied();
        set(&mut cfg.sarsa.bins, l.bins);
        set(&mut cfg.sands_advantage, l.sands_advantage);
        let u = &mut cfg.utree;
        set(&mut u.extensions.reevaluate_after, l.reevaluate_after);
        set(&mut u.extensions.noise_permutations, l.noise_permutations);
        set(&mut u.extensions.initial_bins, l.initial_bins);
        set(&mut u.extensions.sample_steps, l.sample_steps);
        if l.child_q.is_some() {
            u.extensions.child_q = self.child_q()?;
        }
        if l.max_leaves.is_some() {
            u.extensions.max_leaves = l.max_leaves;
        }
        if let Some(c) = l.capacity {
            u.capacity = c;
            u.min_leaf_samples = c * 2 / 3;
        }
        set(&mut u.min_leaf_samples, l.min_leaf_samples);
        set(&mut u.split.min_side, l.min_side);
        // Continuous features: score quantile thresholds only (0: no cap).
        if let Some(n) = l.max_thresholds {
            u.split.max_thresholds = (n > 0).then_some(n);
        }
        cfg.curve_every = (self.episodes / 50).max(1);
        Ok(cfg)
    }
}

/// Overwrite `slot` with `v` when the job sets it.
fn set<T>(slot: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *slot = v;
    }
}
