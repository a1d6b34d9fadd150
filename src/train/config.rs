//! The settings of one learning run ([`RunConfig`]): the method, the budget,
//! the seed and every learner's parameters, with the library's defaults.

use crate::env::{Env, EnvSpec};
use crate::error::{Error, Result};
use crate::learn::{CqiParams, EpsilonSchedule, Potential, SarsaParams, UTree, UTreeParams};
use crate::split::{AnyCriterion, Method};
use crate::tree::SampleStore;
use serde::{Deserialize, Serialize};

/// Settings of one run. `None` fields take the method's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Method.
    pub method: Method,
    /// Episodes.
    pub episodes: usize,
    /// Seed of the run's random streams.
    pub seed: u64,
    /// Split threshold (default: [`Method::default_threshold`]).
    pub threshold: Option<f64>,
    /// Softmax temperature of SANDS/SMGR (default: [`Method::default_tau`]).
    pub tau: Option<f64>,
    /// SANDS in its advantage form (see [`crate::split::Sands`]; not in
    /// the paper). Default: `false`, the paper's eq. 16.
    #[serde(default)]
    pub sands_advantage: bool,
    /// U-Tree parameters other than the threshold.
    pub utree: UTreeParams,
    /// SARSA parameters (for [`Method::Sarsa`]).
    pub sarsa: SarsaParams,
    /// CQI parameters (for [`Method::Cqi`]; its discount and exploration
    /// follow the U-Tree's, see [`RunConfig::cqi_params`]).
    #[serde(default)]
    pub cqi: CqiParams,
    /// IGR value bins.
    pub igr_bins: usize,
    /// Episodes per point of the curves.
    pub curve_every: usize,
    /// Stop the run once the agent is larger than this (leaves or visited
    /// states); the result is then marked [`RunResult::stopped`](super::RunResult::stopped). For
    /// screening settings (a runaway tree costs minutes and is rejected
    /// anyway), never for reported runs. Default: `None` (run to the end).
    #[serde(default)]
    pub stop_above_size: Option<usize>,
    /// Stop the run once a block of `curve_every` episodes, after the first
    /// 10% of the episodes, averages more moves than this (a run stuck at
    /// the episode cap); the result is then marked [`RunResult::stopped`](super::RunResult::stopped).
    /// For screening settings, never for reported runs. Default: `None`.
    #[serde(default)]
    pub stop_above_moves: Option<f64>,
    /// Derive the discount of every learner from the task's episode limit
    /// ([`Env::max_episode_steps`], [`discount_for_horizon`](crate::env::discount_for_horizon))
    /// when the task has one; the learners' own `gamma` otherwise.
    /// [`RunConfig::gamma`] turns it off.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub horizon_discount: bool,
    /// Potential-based reward shaping of the learner (see
    /// [`Shaped`](crate::learn::Shaped); not serialised). Default: `None` (the task's
    /// reward, as in the paper).
    #[serde(skip)]
    pub potential: Option<Potential>,
}

impl RunConfig {
    /// The library's defaults for `method`, `episodes`, `seed`: the paper's
    /// settings, with the exploration schedule and the leaves' patience
    /// fitted to the budget ([`UTreeParams::for_budget`]; the paper's
    /// exploration at 100,000 episodes).
    pub fn new(method: Method, episodes: usize, seed: u64) -> Self {
        let utree = UTreeParams::for_budget(episodes);
        RunConfig {
            method,
            episodes,
            seed,
            threshold: None,
            tau: None,
            sands_advantage: false,
            sarsa: SarsaParams {
                epsilon: utree.epsilon,
                ..SarsaParams::default()
            },
            cqi: CqiParams::for_budget(episodes),
            utree,
            igr_bins: 10,
            curve_every: 1000,
            stop_above_size: None,
            stop_above_moves: None,
            horizon_discount: false,
            potential: None,
        }
    }
    /// This configuration for `env`: with [`RunConfig::horizon_discount`]
    /// and an episode limit, every learner's discount set from the limit.
    pub fn for_env<E: Env + ?Sized>(&self, env: &E) -> RunConfig {
        match env.max_episode_steps().filter(|_| self.horizon_discount) {
            Some(h) => self.clone().gamma(crate::env::discount_for_horizon(h)),
            None => self.clone(),
        }
    }
    /// Check the run's own settings (the learners' parameters are checked
    /// when the learner is built): at least one episode per curve point,
    /// at most [`MAX_EPISODES`](super::MAX_EPISODES) episodes.
    pub fn validate(&self) -> Result<()> {
        if self.curve_every == 0 {
            return Err(Error::param("curve_every", 0, "a curve point needs at least 1 episode"));
        }
        if self.episodes > super::MAX_EPISODES {
            return Err(Error::param(
                "episodes",
                self.episodes,
                format!(
                    "at most {} per run (the training log keeps 14 bytes per episode)",
                    super::MAX_EPISODES
                ),
            ));
        }
        Ok(())
    }

    /// The threshold in effect (CQI: its bar after a split).
    pub fn threshold(&self) -> f64 {
        match self.method {
            Method::Cqi => self.threshold.unwrap_or(self.cqi.bar_reset),
            m => self.threshold.unwrap_or(m.default_threshold()),
        }
    }
    /// CQI's parameters in effect: [`RunConfig::cqi`] with the U-Tree's
    /// learning rate, discount, exploration and leaf cap (so that a
    /// comparison runs every tree alike) and the threshold as its bar.
    ///
    /// An error if `cqi.alpha`, `cqi.gamma` or `cqi.epsilon` was changed to
    /// another value than the U-Tree's (it would not be used), or if
    /// `cqi.max_leaves` and `utree.max_leaves` disagree.
    pub fn cqi_params(&self) -> Result<CqiParams> {
        let (own, c) = (CqiParams::for_budget(self.episodes), &self.cqi);
        // A copy changed from CQI's own default to another value than the
        // U-Tree's would be unused.
        let copies = [
            (
                "cqi.alpha",
                c.alpha != own.alpha && c.alpha != self.utree.alpha,
                c.alpha.to_string(),
            ),
            (
                "cqi.gamma",
                c.gamma != own.gamma && c.gamma != self.utree.gamma,
                c.gamma.to_string(),
            ),
            (
                "cqi.epsilon",
                c.epsilon != own.epsilon && c.epsilon != self.utree.epsilon,
                format!("{:?}", c.epsilon),
            ),
        ];
        if let Some((name, _, value)) = copies.into_iter().find(|copy| copy.1) {
            return Err(Error::param(
                name,
                value,
                "CQI learns with the U-Tree's learning rate, discount and exploration, so that a \
                 comparison runs every tree alike: set utree.alpha, utree.gamma or utree.epsilon instead",
            ));
        }
        let max_leaves = match (c.max_leaves, self.utree.extensions.max_leaves) {
            (Some(a), Some(b)) if a != b => {
                return Err(Error::param(
                    "cqi.max_leaves",
                    a,
                    format!("utree.max_leaves is {b}; CQI follows it, so set one of them (or both alike)"),
                ))
            }
            (a, b) => a.or(b),
        };
        Ok(CqiParams {
            alpha: self.utree.alpha,
            gamma: self.utree.gamma,
            epsilon: self.utree.epsilon,
            bar_reset: self.threshold(),
            max_leaves,
            ..c.clone()
        })
    }
    /// The temperature in effect.
    pub fn tau(&self) -> f64 {
        self.tau.unwrap_or(self.method.default_tau())
    }
    /// The criterion of a tree method with this configuration's settings
    /// (temperature, IGR bins, SANDS form); `None` for SARSA.
    pub fn criterion(&self) -> Result<Option<AnyCriterion>> {
        let mut crit = self.method.criterion(self.tau(), self.igr_bins)?;
        if let Some(AnyCriterion::Sands(s)) = &mut crit {
            s.advantage = self.sands_advantage;
        }
        Ok(crit)
    }
    /// The U-Tree learner of a tree method with this configuration's
    /// parameters, threshold and criterion, for `spec` (an error for SARSA).
    /// What [`run`](super::run) trains; for a caller that drives the learning itself.
    pub fn tree_learner<S: SampleStore>(&self, spec: &EnvSpec) -> Result<UTree<AnyCriterion, S>> {
        let crit = self
            .criterion()?
            .ok_or_else(|| Error::param("method", self.method, "flat SARSA has no tree; pick a tree method"))?;
        let params = self.utree.clone().threshold(self.threshold()).check()?;
        UTree::new(spec, params, crit)
    }
    /// Set the discount of both learners (tree and table), so that a
    /// comparison runs them alike.
    pub fn gamma(mut self, gamma: f64) -> Self {
        self.utree.gamma = gamma;
        self.sarsa.gamma = gamma;
        self.horizon_discount = false;
        self
    }
    /// Set the learning rate of both learners (the paper's 0.1 by default).
    pub fn alpha(mut self, alpha: f64) -> Self {
        self.utree.alpha = alpha;
        self.sarsa.alpha = alpha;
        self
    }
    /// Set the trace decay of both learners (0 = one-step SARSA).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.utree.extensions.lambda = lambda;
        self.sarsa.lambda = lambda;
        self
    }
    /// Set the exploration schedule of both learners.
    pub fn epsilon(mut self, epsilon: EpsilonSchedule) -> Self {
        self.utree.epsilon = epsilon;
        self.sarsa.epsilon = epsilon;
        self
    }
}
