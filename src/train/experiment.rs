//! One learning run of a paper method on any [`Env`]: the glue the examples
//! and the reproduction harness share. Pick a [`Method`], set a
//! [`RunConfig`], get a [`RunResult`] (serde, one JSON line per run) and the
//! trained agent.

use super::{train_lockstep, train_while, Agent, EpisodeStats, RunConfig, TrainLog};
use crate::env::{Env, EnvSpec};
use crate::error::{Error, Result};
use crate::learn::{Cqi, Sarsa, Shaped, UTree};
use crate::policy::Frozen;
use crate::split::{AnyCriterion, Method};
use crate::tree::{BiasedStore, SampleStore, UnbiasedStore};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Method name.
    pub method: Method,
    /// Environment name (empty in records written without it).
    #[serde(default)]
    pub env: String,
    /// Seed.
    pub seed: u64,
    /// Episodes run.
    pub episodes: usize,
    /// Threshold used (NaN for SARSA, serialised as null).
    pub threshold: Option<f64>,
    /// Temperature used (SANDS/SMGR).
    pub tau: Option<f64>,
    /// The learner's discount (absent from records written before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// SANDS ran in its advantage form (left out of the JSON when false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub sands_advantage: bool,
    /// Mean episode length over the last 10% of the episodes.
    #[serde(alias = "moves_last")]
    pub mean_length_last: f64,
    /// Mean undiscounted return over the last 10% of the episodes (0 in
    /// records written before this field existed).
    #[serde(default)]
    pub mean_return_last: f64,
    /// Leaves of the tree, or visited states of the table.
    pub leaves: usize,
    /// Flat table cells (SARSA only).
    pub table_cells: Option<u64>,
    /// Deepest leaf.
    pub depth: u32,
    /// Fraction of the episodes in the last 10% that ended in a success
    /// ([`Step::success`](crate::env::Step::success)).
    #[serde(alias = "goal_rate_last")]
    pub success_rate_last: f64,
    /// Mean episode length per `curve_every` episodes.
    #[serde(alias = "moves_curve")]
    pub length_curve: Vec<f64>,
    /// Leaves after every `curve_every` episodes.
    pub leaves_curve: Vec<usize>,
    /// Fraction of the episodes of every block of `curve_every` (the last
    /// may be shorter, as in `length_curve`) that ended in a success: the
    /// rate of `success_rate_last`, per block.
    #[serde(default, alias = "goal_curve")]
    pub success_curve: Vec<f64>,
    /// Episodes per curve point (0 in records written without it).
    #[serde(default)]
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
    /// A CQI tree.
    Cqi(Cqi),
}

impl Trained {
    /// The untrained learner of `cfg` (its method, parameters and
    /// threshold; the discount of [`RunConfig::for_env`] is the caller's to
    /// apply) for `spec`: what [`run`] trains, for a caller that drives the
    /// learning itself (an [`Env`] of its own loop, a
    /// [`ControlLoop`](super::ControlLoop)). Shaping ([`RunConfig::potential`])
    /// is left out: it wraps the learner, see [`Shaped`].
    pub fn new(spec: &EnvSpec, cfg: &RunConfig) -> Result<Trained> {
        struct Build;
        impl Train for Build {
            type Out = Trained;
            fn train<A: Finish>(self, agents: Vec<(A, f64)>) -> Result<Trained> {
                let (agent, _) = agents.into_iter().next().expect("one configuration");
                Ok(agent.into_trained())
            }
        }
        spec.validate()?;
        with_agents(spec, std::slice::from_ref(cfg), Build)
    }

    /// As a dynamic agent, to learn.
    pub fn agent_mut(&mut self) -> &mut dyn Agent {
        match self {
            Trained::Sarsa(a) => a,
            Trained::Biased(a) => a,
            Trained::Unbiased(a) => a,
            Trained::Cqi(a) => a,
        }
    }

    /// The learner's tree as it is now (every leaf, nothing compacted), for
    /// a tree method; `None` for flat SARSA.
    pub fn tree(&self) -> Option<&dyn crate::tree::TreeView> {
        match self {
            Trained::Sarsa(_) => None,
            Trained::Biased(a) => Some(a.tree()),
            Trained::Unbiased(a) => Some(a.tree()),
            Trained::Cqi(a) => Some(a.tree()),
        }
    }

    /// As a dynamic agent.
    pub fn agent(&self) -> &dyn Agent {
        match self {
            Trained::Sarsa(a) => a,
            Trained::Biased(a) => a,
            Trained::Unbiased(a) => a,
            Trained::Cqi(a) => a,
        }
    }

    /// The greedy policy as it is now, frozen (no samples, no learner).
    pub fn freeze(&self) -> Frozen {
        match self {
            Trained::Sarsa(a) => Frozen::Table(a.freeze()),
            Trained::Biased(a) => Frozen::Tree(a.freeze()),
            Trained::Unbiased(a) => Frozen::Tree(a.freeze()),
            Trained::Cqi(a) => Frozen::Tree(a.freeze()),
        }
    }

    /// Save the learner as a binary checkpoint ([`UTree::to_bytes`],
    /// [`Sarsa::to_bytes`]; `docs/format.md`). CQI learners save as JSON
    /// only ([`to_json`](Self::to_json)).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        match self {
            Trained::Sarsa(a) => a.to_bytes(),
            Trained::Biased(a) => a.to_bytes(),
            Trained::Unbiased(a) => a.to_bytes(),
            Trained::Cqi(_) => Err(crate::error::Error::param(
                "method",
                "cqi",
                "a CQI learner saves as JSON only (to_json)",
            )),
        }
    }

    /// Save the learner as a checkpoint ([`UTree::to_json`], [`Sarsa::to_json`]).
    pub fn to_json(&self) -> Result<String> {
        match self {
            Trained::Sarsa(a) => a.to_json(),
            Trained::Biased(a) => a.to_json(),
            Trained::Unbiased(a) => a.to_json(),
            Trained::Cqi(a) => a.to_json(),
        }
    }
}

/// A trained agent learns on as its learner does.
impl Agent for Trained {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut crate::rng::Rng) -> usize {
        self.agent_mut().begin_episode(obs, rng)
    }
    fn observe(
        &mut self,
        obs: &[f64],
        action: usize,
        step: crate::env::Step,
        next_obs: &[f64],
        rng: &mut crate::rng::Rng,
    ) -> usize {
        self.agent_mut().observe(obs, action, step, next_obs, rng)
    }
    fn end_episode(&mut self, rng: &mut crate::rng::Rng) -> Result<()> {
        self.agent_mut().end_episode(rng)
    }
    fn greedy_action(&self, obs: &[f64]) -> usize {
        self.agent().greedy_action(obs)
    }
    fn size(&self) -> usize {
        self.agent().size()
    }
    fn epsilon(&self) -> f64 {
        self.agent().epsilon()
    }
    fn prefetch(&self, next_obs: &[f64]) {
        self.agent().prefetch(next_obs)
    }
}

/// What a run's result takes from its agent beyond [`Agent`]: the
/// method-specific figures, and the agent as a [`Trained`].
trait Finish: Agent + Sized {
    fn extras(&self, r: &mut RunResult);
    fn into_trained(self) -> Trained;
}

impl Finish for Sarsa {
    fn extras(&self, r: &mut RunResult) {
        r.table_cells = Some(self.table_cells());
    }
    fn into_trained(self) -> Trained {
        Trained::Sarsa(self)
    }
}

impl Finish for UTree<AnyCriterion, BiasedStore> {
    fn extras(&self, r: &mut RunResult) {
        r.depth = self.stats().max_depth;
        r.evaluations = self.process_stats().evaluations;
    }
    fn into_trained(self) -> Trained {
        Trained::Biased(self)
    }
}

impl Finish for UTree<AnyCriterion, UnbiasedStore> {
    fn extras(&self, r: &mut RunResult) {
        r.depth = self.stats().max_depth;
        r.evaluations = self.process_stats().evaluations;
    }
    fn into_trained(self) -> Trained {
        Trained::Unbiased(self)
    }
}

impl Finish for Cqi {
    fn extras(&self, r: &mut RunResult) {
        r.depth = self.tree().stats().max_depth;
    }
    fn into_trained(self) -> Trained {
        Trained::Cqi(self)
    }
}

/// The per-episode bookkeeping of one run: successes in the last 10%, and the
/// early stops of [`RunConfig::stop_above_size`] and
/// [`RunConfig::stop_above_moves`].
struct Monitor {
    last_from: usize,
    goals_last: usize,
    block: u64,
    block_goals: u32,
    goal_curve: Vec<f64>,
}

impl Monitor {
    fn new(cfg: &RunConfig) -> Self {
        Monitor {
            last_from: cfg.episodes - (cfg.episodes / 10).max(1),
            goals_last: 0,
            block: 0,
            block_goals: 0,
            goal_curve: Vec::new(),
        }
    }

    /// Record episode `e`; whether the run goes on.
    fn after(&mut self, cfg: &RunConfig, e: usize, st: &EpisodeStats, size: usize) -> bool {
        let goal = st.success;
        if goal && e >= self.last_from {
            self.goals_last += 1;
        }
        let every = cfg.curve_every.max(1);
        self.block += st.length as u64;
        self.block_goals += goal as u32;
        let mut go_on = cfg.stop_above_size.is_none_or(|m| size <= m);
        if (e + 1) % every == 0 {
            let stuck = cfg
                .stop_above_moves
                .is_some_and(|m| e + 1 >= cfg.episodes / 10 && self.block as f64 / every as f64 > m);
            go_on &= !stuck;
            self.block = 0;
            self.goal_curve.push(self.block_goals as f64 / every as f64);
            self.block_goals = 0;
        }
        go_on
    }

    /// The result of a finished run.
    fn finish<A: Finish>(
        &self,
        log: &TrainLog,
        cfg: &RunConfig,
        env: String,
        agent: A,
        wall_s: f64,
    ) -> (RunResult, Trained) {
        let n = log.lengths.len();
        let mut r = RunResult {
            method: cfg.method,
            env,
            seed: cfg.seed,
            episodes: n,
            threshold: (cfg.method != Method::Sarsa).then(|| cfg.threshold()),
            tau: matches!(cfg.method, Method::Sands | Method::Smgr).then(|| cfg.tau()),
            gamma: Some(if cfg.method == Method::Sarsa {
                cfg.sarsa.gamma
            } else {
                cfg.utree.gamma
            }),
            sands_advantage: cfg.method == Method::Sands && cfg.sands_advantage,
            mean_length_last: log.mean_length_last(0.1),
            mean_return_last: log.mean_return_last(0.1),
            leaves: agent.size(),
            table_cells: None,
            depth: 0,
            success_rate_last: self.goals_last as f64 / (cfg.episodes - self.last_from) as f64,
            length_curve: log.length_curve(cfg.curve_every),
            leaves_curve: log.sizes.clone(),
            success_curve: {
                let mut c = self.goal_curve.clone();
                let rest = n % cfg.curve_every.max(1);
                if rest > 0 {
                    c.push(self.block_goals as f64 / rest as f64);
                }
                c
            },
            curve_every: cfg.curve_every,
            evaluations: 0,
            steps: log.lengths.iter().map(|&m| m as u64).sum(),
            wall_s,
            stopped: n < cfg.episodes,
        };
        agent.extras(&mut r);
        (r, agent.into_trained())
    }
}

/// Train `agent` as `cfg` says (shaped when `cfg.potential` is set).
fn train_one<E: Env + ?Sized, A: Finish>(
    env: &mut E,
    agent: A,
    cfg: &RunConfig,
    gamma: f64,
    progress: &mut impl FnMut(usize, &EpisodeStats),
) -> Result<(RunResult, Trained)> {
    let t0 = Instant::now();
    let mut mon = Monitor::new(cfg);
    let every = cfg.curve_every.max(1);
    let mut cb = |e: usize, st: &EpisodeStats, size: usize| {
        progress(e, st);
        mon.after(cfg, e, st, size)
    };
    let (log, agent) = match &cfg.potential {
        None => {
            let mut a = agent;
            let log = train_while(env, &mut a, cfg.episodes, cfg.seed, every, |e, s, a| cb(e, s, a.size()))?;
            (log, a)
        }
        Some(p) => {
            let mut a = Shaped {
                agent,
                potential: p.clone(),
                gamma,
            };
            let log = train_while(env, &mut a, cfg.episodes, cfg.seed, every, |e, s, a| cb(e, s, a.size()))?;
            (log, a.agent)
        }
    };
    Ok(mon.finish(&log, cfg, env.spec().name.clone(), agent, t0.elapsed().as_secs_f64()))
}

/// Train `agents[i]` (with its learner's discount) on `envs[i]` as
/// `cfgs[i]` says, all in lockstep.
fn train_many<E: Env, A: Finish>(
    envs: &mut [E],
    agents: Vec<(A, f64)>,
    cfgs: &[RunConfig],
) -> Result<Vec<(RunResult, Trained)>> {
    let t0 = Instant::now();
    let mut mons: Vec<Monitor> = cfgs.iter().map(Monitor::new).collect();
    let seeds: Vec<u64> = cfgs.iter().map(|c| c.seed).collect();
    let (episodes, every) = (cfgs[0].episodes, cfgs[0].curve_every.max(1));
    let mut cb = |i: usize, e: usize, st: &EpisodeStats, size: usize| mons[i].after(&cfgs[i], e, st, size);
    let (logs, agents): (Vec<TrainLog>, Vec<A>) = match &cfgs[0].potential {
        None => {
            let mut agents: Vec<A> = agents.into_iter().map(|(a, _)| a).collect();
            let logs = train_lockstep(envs, &mut agents, episodes, &seeds, every, |i, e, s, a| {
                cb(i, e, s, a.size())
            })?;
            (logs, agents)
        }
        Some(_) => {
            let mut shaped: Vec<Shaped<A>> = agents
                .into_iter()
                .zip(cfgs)
                .map(|((agent, gamma), c)| Shaped {
                    agent,
                    potential: c.potential.clone().expect("checked: all runs are shaped"),
                    gamma,
                })
                .collect();
            let logs = train_lockstep(envs, &mut shaped, episodes, &seeds, every, |i, e, s, a| {
                cb(i, e, s, a.size())
            })?;
            (logs, shaped.into_iter().map(|s| s.agent).collect())
        }
    };
    // The runs shared the thread: each is charged an equal share.
    let wall_s = t0.elapsed().as_secs_f64() / cfgs.len() as f64;
    Ok(logs
        .iter()
        .zip(agents)
        .zip(envs.iter())
        .enumerate()
        .map(|(i, ((log, a), env))| mons[i].finish(log, &cfgs[i], env.spec().name.clone(), a, wall_s))
        .collect())
}

/// What to do with the agents [`with_agents`] builds.
trait Train {
    type Out;
    /// Train `agents`, each with its learner's discount.
    fn train<A: Finish>(self, agents: Vec<(A, f64)>) -> Result<Self::Out>;
}

/// Build the agent of every configuration (all of `cfgs[0]`'s method) on
/// `spec` and hand them to `t`: the one place where a method becomes an
/// agent type.
fn with_agents<T: Train>(spec: &EnvSpec, cfgs: &[RunConfig], t: T) -> Result<T::Out> {
    for c in cfgs {
        c.validate()?;
    }
    fn trees<S: SampleStore>(spec: &EnvSpec, cfgs: &[RunConfig]) -> Result<Vec<(UTree<AnyCriterion, S>, f64)>> {
        cfgs.iter()
            .map(|c| Ok((c.tree_learner(spec)?, c.utree.gamma)))
            .collect()
    }
    match cfgs[0].method {
        Method::Sarsa => {
            let agents = cfgs
                .iter()
                .map(|c| {
                    let p = c.sarsa.clone().check()?;
                    let gamma = p.gamma;
                    Ok((Sarsa::new(spec, p)?, gamma))
                })
                .collect::<Result<Vec<_>>>()?;
            t.train(agents)
        }
        Method::Cqi => {
            let agents = cfgs
                .iter()
                .map(|c| {
                    let p = c.cqi_params()?.check()?;
                    let gamma = p.gamma;
                    Ok((Cqi::new(spec, p)?, gamma))
                })
                .collect::<Result<Vec<_>>>()?;
            t.train(agents)
        }
        m if m.unbiased() => t.train(trees::<UnbiasedStore>(spec, cfgs)?),
        _ => t.train(trees::<BiasedStore>(spec, cfgs)?),
    }
}

/// Run `cfg` on `env`. `progress(episode, stats)` is called after every episode.
pub fn run<E: Env + ?Sized>(
    env: &mut E,
    cfg: &RunConfig,
    progress: impl FnMut(usize, &EpisodeStats),
) -> Result<(RunResult, Trained)> {
    struct One<'a, E: ?Sized, F> {
        env: &'a mut E,
        cfg: &'a RunConfig,
        progress: F,
    }
    impl<E: Env + ?Sized, F: FnMut(usize, &EpisodeStats)> Train for One<'_, E, F> {
        type Out = (RunResult, Trained);
        fn train<A: Finish>(mut self, agents: Vec<(A, f64)>) -> Result<Self::Out> {
            let (agent, gamma) = agents.into_iter().next().expect("one configuration");
            train_one(self.env, agent, self.cfg, gamma, &mut self.progress)
        }
    }
    if cfg.episodes == 0 {
        return Err(Error::param("episodes", 0, "run at least one episode"));
    }
    let spec = env.spec().clone();
    let cfg = &cfg.for_env(&*env);
    with_agents(&spec, std::slice::from_ref(cfg), One { env, cfg, progress })
}

/// Run `cfgs[i]` on `envs[i]` for every `i`, all in one thread in lockstep
/// ([`train_lockstep`]): each run's result and agent are bit-identical to
/// [`run`]'s, and its `wall_s` is the batch's wall time divided by the
/// number of runs. Pays for agents whose every step misses the cache (flat
/// SARSA on a large table). The runs must share the method, the episode
/// count and the curve interval, and be all shaped or all unshaped.
pub fn run_lockstep<E: Env>(envs: &mut [E], cfgs: &[RunConfig]) -> Result<Vec<(RunResult, Trained)>> {
    struct Many<'a, E> {
        envs: &'a mut [E],
        cfgs: &'a [RunConfig],
    }
    impl<E: Env> Train for Many<'_, E> {
        type Out = Vec<(RunResult, Trained)>;
        fn train<A: Finish>(self, agents: Vec<(A, f64)>) -> Result<Self::Out> {
            train_many(self.envs, agents, self.cfgs)
        }
    }
    let Some(first) = cfgs.first() else {
        return Ok(Vec::new());
    };
    if envs.len() != cfgs.len() {
        return Err(Error::param(
            "lockstep runs",
            format!("{} environments for {} configurations", envs.len(), cfgs.len()),
            "give one environment per configuration",
        ));
    }
    if first.episodes == 0 {
        return Err(Error::param("episodes", 0, "run at least one episode"));
    }
    for c in cfgs {
        if c.method != first.method
            || c.episodes != first.episodes
            || c.curve_every != first.curve_every
            || c.potential.is_some() != first.potential.is_some()
        {
            return Err(Error::param(
                "lockstep runs",
                format!("{} for {} episodes", c.method, c.episodes),
                format!(
                    "runs trained in lockstep share the method, episodes, curve interval and shaping (the first is {} for {} episodes); run the others apart",
                    first.method, first.episodes
                ),
            ));
        }
    }
    let spec = envs[0].spec().clone();
    let cfgs: &[RunConfig] = &cfgs
        .iter()
        .zip(envs.iter())
        .map(|(c, e)| c.for_env(e))
        .collect::<Vec<_>>();
    with_agents(&spec, cfgs, Many { envs, cfgs })
}
