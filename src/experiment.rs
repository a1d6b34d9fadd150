//! One learning run of a paper method on any [`Env`]: the glue the examples
//! and the reproduction harness share. Pick a [`Method`], set a
//! [`RunConfig`], get a [`RunResult`] (serde, one JSON line per run) and the
//! trained agent.

use crate::criterion::{AnyCriterion, Method};
use crate::env::Env;
use crate::error::{Error, Result};
use crate::learner::{UTree, UTreeParams};
use crate::policy::EpsilonSchedule;
use crate::sarsa::{Sarsa, SarsaParams};
use crate::shaping::{Potential, Shaped};
use crate::store::{BiasedStore, UnbiasedStore};
use crate::train::{train_while, Agent, EpisodeStats, TrainLog};
use serde::{Deserialize, Serialize};
use std::time::Instant;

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
    /// U-Tree parameters other than the threshold.
    pub utree: UTreeParams,
    /// SARSA parameters (for [`Method::Sarsa`]).
    pub sarsa: SarsaParams,
    /// IGR value bins.
    pub igr_bins: usize,
    /// Episodes per point of the curves.
    pub curve_every: usize,
    /// Stop the run once the agent is larger than this (leaves or visited
    /// states); the result is then marked [`RunResult::stopped`]. For
    /// screening settings (a runaway tree costs minutes and is rejected
    /// anyway), never for reported runs. Default: `None` (run to the end).
    #[serde(default)]
    pub stop_above_size: Option<usize>,
    /// Stop the run once a block of `curve_every` episodes, after the first
    /// 10% of the episodes, averages more moves than this (a run stuck at
    /// the episode cap); the result is then marked [`RunResult::stopped`].
    /// For screening settings, never for reported runs. Default: `None`.
    #[serde(default)]
    pub stop_above_moves: Option<f64>,
    /// Potential-based reward shaping of the learner (see
    /// [`crate::shaping`]; not serialised). Default: `None` (the task's
    /// reward, as in the paper).
    #[serde(skip)]
    pub potential: Option<Potential>,
}

impl RunConfig {
    /// Paper settings for `method`, `episodes`, `seed`.
    pub fn new(method: Method, episodes: usize, seed: u64) -> Self {
        RunConfig {
            method,
            episodes,
            seed,
            threshold: None,
            tau: None,
            utree: UTreeParams::default(),
            sarsa: SarsaParams::default(),
            igr_bins: 10,
            curve_every: 1000,
            stop_above_size: None,
            stop_above_moves: None,
            potential: None,
        }
    }
    /// The threshold in effect.
    pub fn threshold(&self) -> f64 {
        self.threshold.unwrap_or(self.method.default_threshold())
    }
    /// The temperature in effect.
    pub fn tau(&self) -> f64 {
        self.tau.unwrap_or(self.method.default_tau())
    }
    /// Set the discount of both learners (tree and table), so that a
    /// comparison runs them alike.
    pub fn gamma(mut self, gamma: f64) -> Self {
        self.utree.gamma = gamma;
        self.sarsa.gamma = gamma;
        self
    }
    /// Set the trace decay of both learners (0 = one-step SARSA).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.utree.lambda = lambda;
        self.sarsa.lambda = lambda;
        self
    }
    /// Set the exploration schedule of both learners.
    pub fn epsilon(mut self, epsilon: EpsilonSchedule) -> Self {
        self.utree.epsilon = epsilon;
        self.sarsa.epsilon = epsilon;
        self
    }
    /// Set the initial Q-values of both learners.
    pub fn q_init(mut self, q: f64) -> Self {
        self.utree.q_init = q;
        self.sarsa.q_init = q;
        self
    }
}

/// The figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Method name.
    pub method: Method,
    /// Environment name.
    pub env: String,
    /// Seed.
    pub seed: u64,
    /// Episodes run.
    pub episodes: usize,
    /// Threshold used (NaN for SARSA, serialised as null).
    pub threshold: Option<f64>,
    /// Temperature used (SANDS/SMGR).
    pub tau: Option<f64>,
    /// Mean moves over the last 10% of the episodes.
    pub moves_last: f64,
    /// Leaves of the tree, or visited states of the table.
    pub leaves: usize,
    /// Flat table cells (SARSA only).
    pub table_cells: Option<u64>,
    /// Deepest leaf.
    pub depth: u32,
    /// Fraction of episodes in the last 10% that ended with a +1 reward.
    pub goal_rate_last: f64,
    /// Mean moves per `curve_every` episodes.
    pub moves_curve: Vec<f64>,
    /// Leaves after every `curve_every` episodes.
    pub leaves_curve: Vec<usize>,
    /// Episodes per curve point.
    pub curve_every: usize,
    /// Leaf evaluations made.
    pub evaluations: u64,
    /// Environment steps taken.
    pub steps: u64,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// Whether [`RunConfig::stop_above_size`] or
    /// [`RunConfig::stop_above_moves`] stopped the run before
    /// `RunConfig::episodes` (then `episodes` is the number actually run).
    #[serde(default)]
    pub stopped: bool,
}

/// A trained agent of any method.
#[derive(Debug, Clone)]
pub enum Trained {
    /// Flat SARSA.
    Sarsa(Sarsa),
    /// A U-Tree on the biased store.
    Biased(UTree<AnyCriterion, BiasedStore>),
    /// A U-Tree on the unbiased store.
    Unbiased(UTree<AnyCriterion, UnbiasedStore>),
}

impl Trained {
    /// As a dynamic agent.
    pub fn agent(&self) -> &dyn Agent {
        match self {
            Trained::Sarsa(a) => a,
            Trained::Biased(a) => a,
            Trained::Unbiased(a) => a,
        }
    }
}

fn finish<A: Agent>(log: &TrainLog, cfg: &RunConfig, env: String, agent: &A, wall_s: f64) -> RunResult {
    let n = log.moves.len();
    RunResult {
        method: cfg.method,
        env,
        seed: cfg.seed,
        episodes: n,
        threshold: (cfg.method != Method::Sarsa).then(|| cfg.threshold()),
        tau: matches!(cfg.method, Method::Sands | Method::Smgr).then(|| cfg.tau()),
        moves_last: log.mean_moves_last(0.1),
        leaves: agent.size(),
        table_cells: None,
        depth: 0,
        goal_rate_last: 0.0,
        moves_curve: log.moves_curve(cfg.curve_every),
        leaves_curve: log.sizes.clone(),
        curve_every: cfg.curve_every,
        evaluations: 0,
        steps: log.moves.iter().map(|&m| m as u64).sum(),
        wall_s,
        stopped: n < cfg.episodes,
    }
}

/// Train `agent` as `cfg` says (shaped when `cfg.potential` is set), stopping
/// early past `cfg.stop_above_size` or `cfg.stop_above_moves`.
fn train_agent<E: Env + ?Sized, A: Agent>(
    env: &mut E,
    agent: A,
    cfg: &RunConfig,
    gamma: f64,
    cb: &mut impl FnMut(usize, &EpisodeStats),
) -> Result<(TrainLog, A)> {
    fn go<E: Env + ?Sized, A: Agent>(
        env: &mut E,
        a: &mut A,
        cfg: &RunConfig,
        cb: &mut impl FnMut(usize, &EpisodeStats),
    ) -> Result<TrainLog> {
        let every = cfg.curve_every.max(1);
        let mut block = 0u64;
        train_while(env, a, cfg.episodes, cfg.seed, every, |e, s, a| {
            cb(e, s);
            block += s.moves as u64;
            let mut go_on = cfg.stop_above_size.is_none_or(|m| a.size() <= m);
            if (e + 1) % every == 0 {
                let stuck = cfg
                    .stop_above_moves
                    .is_some_and(|m| e + 1 >= cfg.episodes / 10 && block as f64 / every as f64 > m);
                go_on &= !stuck;
                block = 0;
            }
            go_on
        })
    }
    match &cfg.potential {
        None => {
            let mut a = agent;
            Ok((go(env, &mut a, cfg, cb)?, a))
        }
        Some(p) => {
            let mut a = Shaped {
                agent,
                potential: p.clone(),
                gamma,
            };
            Ok((go(env, &mut a, cfg, cb)?, a.agent))
        }
    }
}

/// Run `cfg` on `env`. `progress(episode, stats)` is called after every episode.
pub fn run<E: Env + ?Sized>(
    env: &mut E,
    cfg: &RunConfig,
    mut progress: impl FnMut(usize, &EpisodeStats),
) -> Result<(RunResult, Trained)> {
    if cfg.episodes == 0 {
        return Err(Error::param("episodes", 0, "run at least one episode"));
    }
    let spec = env.spec().clone();
    let t0 = Instant::now();
    let mut goals_last = 0usize;
    let last_from = cfg.episodes - (cfg.episodes / 10).max(1);
    let mut cb = |ep: usize, st: &EpisodeStats| {
        if ep >= last_from && st.status == crate::env::Status::Terminated && st.last_reward > 0.0 {
            goals_last += 1;
        }
        progress(ep, st)
    };
    let (mut res, trained) = match cfg.method {
        Method::Sarsa => {
            let p = cfg.sarsa.clone().check()?;
            let gamma = p.gamma;
            let (log, a) = train_agent(env, Sarsa::new(&spec, p)?, cfg, gamma, &mut cb)?;
            let mut r = finish(&log, cfg, spec.name.clone(), &a, t0.elapsed().as_secs_f64());
            r.table_cells = Some(a.table_cells());
            (r, Trained::Sarsa(a))
        }
        m => {
            let crit = m.criterion(cfg.tau(), cfg.igr_bins)?.expect("tree method");
            let params = cfg.utree.clone().threshold(cfg.threshold()).check()?;
            let gamma = params.gamma;
            if m.unbiased() {
                let a: UTree<AnyCriterion, UnbiasedStore> = UTree::new(&spec, params, crit)?;
                let (log, a) = train_agent(env, a, cfg, gamma, &mut cb)?;
                let mut r = finish(&log, cfg, spec.name.clone(), &a, t0.elapsed().as_secs_f64());
                r.depth = a.stats().max_depth;
                r.evaluations = a.process_stats().evaluations;
                (r, Trained::Unbiased(a))
            } else {
                let a: UTree<AnyCriterion, BiasedStore> = UTree::new(&spec, params, crit)?;
                let (log, a) = train_agent(env, a, cfg, gamma, &mut cb)?;
                let mut r = finish(&log, cfg, spec.name.clone(), &a, t0.elapsed().as_secs_f64());
                r.depth = a.stats().max_depth;
                r.evaluations = a.process_stats().evaluations;
                (r, Trained::Biased(a))
            }
        }
    };
    let k = cfg.episodes - last_from;
    res.goal_rate_last = goals_last as f64 / k as f64;
    Ok((res, trained))
}
