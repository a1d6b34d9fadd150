//! A benchmark against flat SARSA for any [`Env`]: every method on every
//! seed (in parallel on the rayon pool), each final policy played frozen,
//! then per method the mean ± 95% CI of the success rate, episode length,
//! return, leaves and time, and per tree method its difference to flat
//! SARSA paired by seed.
//!
//! ```no_run
//! use utree::split::Method;
//! use utree::train::RunConfig;
//! use utree_envs::grid::{GridFootball, Opponents};
//! use utree_lab::compare::{compare, Settings};
//!
//! let settings = Settings::new(vec![Method::Sarsa, Method::Sands], vec![1, 2, 3]);
//! let cmp = compare(
//!     &settings,
//!     |_seed| Ok(GridFootball::with_opponents(Opponents::Static)),
//!     |method, seed| Ok(RunConfig::new(method, 20_000, seed)),
//! )
//! .unwrap();
//! println!("{}", cmp.table());
//! ```
//!
//! With a runs file ([`Settings::runs_file`]), a comparison resumes: the
//! (method, seed) jobs already recorded there with the same settings are
//! kept, only the others run ([`runs`] checks the records). A shard
//! ([`Settings::shard`]) runs a deterministic slice of the jobs into its
//! own runs file, and a merge ([`Settings::merge`]) gathers the shards'
//! files into the one an unsharded comparison writes.
//!
//! Each final policy is frozen (a tree compacted: [`Run::frozen_leaves`]
//! beside the learned [`RunResult::leaves`]) and played greedily (the
//! `greedy` block of its record, and every figure computed from it), then,
//! unless [`Settings::eval_modes`] is off, in every default act mode on the
//! same starts ([`Run::modes`]: greedy again, softmax at the run's
//! temperature in units of its Q-values, epsilon-soft at 0.05 and at 0.1;
//! the temperature's rules are in [`crate::modes`]), and the mode of the
//! highest mean return is recorded ([`Run::best_mode`], ties to the simpler
//! mode). [`Comparison::modes_table`] reports every mode per method.
//!
//! - [`runs`]: the runs file: fingerprints of a run's settings, resuming,
//!   merging shards.
//! - [`frozen`]: the frozen evaluations of a run's final policy, greedy and
//!   in each act mode.
//! - [`report`]: the tables, the JSON summary and the plots of a
//!   comparison.

pub mod frozen;
pub mod report;
pub mod runs;

pub use crate::plot::Reference;
pub use frozen::{Greedy, ModeFigures};
pub use report::GreedyFigure;

use crate::api::{run, ActMode, Env, Frozen, Method, RunConfig, RunResult};
use crate::modes::{run_modes, LargestReward};
use crate::schedule::{longest_first, Shard};
use indicatif::{ProgressBar, ProgressStyle};
use runs::{Job, Recorded};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What to compare and how to report it.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The methods; flat SARSA is the baseline of the paired differences
    /// when it is among them.
    pub methods: Vec<Method>,
    /// The seeds: every method runs once on each.
    pub seeds: Vec<u64>,
    /// Episodes of each final policy played frozen (no learning), greedily
    /// and in each act mode, on the same starts for every method; 0 skips
    /// the evaluation.
    pub eval_episodes: usize,
    /// Step limit of a frozen episode (a greedy policy may loop forever).
    pub eval_max_steps: u32,
    /// Also play each final policy, as many episodes, in every default act
    /// mode on the greedy evaluation's starts ([`Run::modes`]). Off, a
    /// run's fingerprint is what it was before the modes (so the records
    /// written then resume), and its record has no `modes` or `best_mode`.
    /// Default: on.
    pub eval_modes: bool,
    /// The runs file: each finished run is journalled beside it as it
    /// comes, and the file holds every run at the end. A comparison whose
    /// runs file already holds runs resumes from them.
    pub runs_file: Option<PathBuf>,
    /// What identifies the runs' settings beyond their [`RunConfig`]s and
    /// the environment's spec: the environment's own settings and any
    /// reward shaping ([`RunConfig::potential`] is not serialised, so it
    /// counts only as present or absent). Part of every run's fingerprint
    /// ([`runs::fingerprint`]). Default: empty.
    pub env_id: String,
    /// Run only this slice of the (method, seed) jobs (in method then seed
    /// order, the jobs whose position is `index` modulo `count`), recorded
    /// in the shard's own runs file ([`Shard::path`] of `runs_file`).
    pub shard: Option<Shard>,
    /// Run nothing: check the shards' runs files beside `runs_file` and
    /// merge them into it, as an unsharded comparison would have written it.
    pub merge: bool,
    /// Start over: discard the runs recorded in the runs file and its
    /// journal instead of resuming from them (with `merge`: replace a
    /// runs file that holds other runs).
    pub fresh: bool,
    /// No progress bar.
    pub quiet: bool,
}

impl Settings {
    /// `methods` x `seeds`, 100 frozen episodes of at most 10,000 steps
    /// greedily and in every default act mode, no runs file, no shard, a
    /// progress bar.
    pub fn new(methods: Vec<Method>, seeds: Vec<u64>) -> Self {
        Settings {
            methods,
            seeds,
            eval_episodes: 100,
            eval_max_steps: 10_000,
            eval_modes: true,
            runs_file: None,
            env_id: String::new(),
            shard: None,
            merge: false,
            fresh: false,
            quiet: false,
        }
    }

    /// Settings from a command line's lists: comma-separated methods
    /// (`sarsa,sands,smgr`) and seeds ([`parse_seeds`]), checked
    /// ([`Settings::validate`]).
    pub fn parse(methods: &str, seeds: &str) -> Result<Self, String> {
        let methods = methods
            .split(',')
            .map(|m| Method::parse(m.trim()).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        let s = Settings::new(methods, parse_seeds(seeds)?);
        s.validate()?;
        Ok(s)
    }

    /// Refuse an empty or repeated method or seed list, a shard or a merge
    /// without a runs file, and a shard that merges.
    pub fn validate(&self) -> Result<(), String> {
        if self.methods.is_empty() {
            return Err("compare needs at least one method".into());
        }
        if self.seeds.is_empty() {
            return Err("compare needs at least one seed".into());
        }
        for (i, m) in self.methods.iter().enumerate() {
            if self.methods[..i].contains(m) {
                return Err(format!("method `{}` is listed twice", m.name()));
            }
        }
        for (i, s) in self.seeds.iter().enumerate() {
            if self.seeds[..i].contains(s) {
                return Err(format!("seed {s} is listed twice"));
            }
        }
        if self.eval_episodes > 0 && self.eval_max_steps == 0 {
            return Err("eval_max_steps must be at least 1".into());
        }
        if self.runs_file.is_none() && (self.shard.is_some() || self.merge) {
            return Err("a shard and a merge need a runs file (Settings::runs_file) to write and read".into());
        }
        if let (Some(s), true) = (self.shard, self.merge) {
            return Err(format!(
                "--merge reads every shard's runs file: give it without --shard {}/{}",
                s.index, s.count
            ));
        }
        Ok(())
    }

    /// Whether the final policies are played in the act modes: with
    /// [`Settings::eval_modes`] and at least one evaluation episode.
    pub fn evaluates_modes(&self) -> bool {
        self.eval_modes && self.eval_episodes > 0
    }
}

/// One run of a comparison: the library's run result, the frozen
/// evaluations of its final policy and the fingerprint of its settings.
///
/// Records written before the act modes have no `frozen_leaves`, `modes`
/// or `best_mode`; they load as `None` and empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The run's figures (method and seed included).
    #[serde(flatten)]
    pub result: RunResult,
    /// The final policy played greedily (absent when not evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub greedy: Option<Greedy>,
    /// Leaves of the frozen policy (a tree compacted at freeze; the
    /// visited cells of a flat table), beside the learned
    /// [`RunResult::leaves`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frozen_leaves: Option<usize>,
    /// The final policy played in every default act mode, in
    /// [`ActMode::defaults`]' order, on the greedy evaluation's starts
    /// (empty when not evaluated).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModeFigures>,
    /// The mode of the highest mean return among `modes`, ties to the
    /// simpler mode (absent when not evaluated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_mode: Option<ActMode>,
    /// What identifies the run's settings ([`runs::fingerprint`]; absent
    /// in records written before runs carried it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingerprint: Option<String>,
}

/// The runs of a comparison, in method then seed order.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Methods, in the order given.
    pub methods: Vec<Method>,
    /// Every run.
    pub runs: Vec<Run>,
    /// Each run's final policy, frozen as it was evaluated, beside `runs`
    /// (to read a tree's rules, `utree::tree::export::to_rules_top`, or
    /// save it, [`Frozen::to_json`]); `None` for a run read back from a
    /// runs file instead of run.
    pub policies: Vec<Option<Frozen>>,
}

/// Seeds as a command line gives them: a range `1-5` or a list `1,2,7`
/// (ranges go up, by at most 10,000 seeds).
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let bad = |p: &str| format!("--seeds: `{p}` is not a seed or a range like 1-5");
    let mut seeds = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (a.parse().map_err(|_| bad(part))?, b.parse().map_err(|_| bad(part))?);
                if b < a || b - a >= 10_000 {
                    return Err(format!(
                        "--seeds: the range `{part}` must go up, by at most 10,000 seeds"
                    ));
                }
                seeds.extend(a..=b);
            }
            None => seeds.push(part.parse().map_err(|_| bad(part))?),
        }
    }
    Ok(seeds)
}

/// Run every method of `settings` on every seed. `make_env(seed)` builds a
/// fresh environment for a run, `config(method, seed)` its configuration
/// (the run's seed must be `seed`). Runs go in parallel on the rayon pool;
/// each has its own seeded streams, so the results do not depend on the
/// thread count or the shard.
///
/// With a runs file, each finished run is journalled at once, so an
/// interrupted comparison keeps what it finished, and the runs the file
/// (or the journal) already holds with the same settings are not run
/// again; a record of the same job with other settings is an error. With
/// a shard, only its jobs run, into its own file; with `merge`, nothing
/// runs and the comparison is the shards' runs. Builds one environment
/// per seed first, for the fingerprints ([`runs::fingerprint`]).
pub fn compare<E, M, C>(settings: &Settings, make_env: M, config: C) -> Result<Comparison, String>
where
    E: Env,
    M: Fn(u64) -> Result<E, String> + Sync,
    C: Fn(Method, u64) -> Result<RunConfig, String> + Sync,
{
    settings.validate()?;
    let mut configs: Vec<RunConfig> = Vec::new();
    for &m in &settings.methods {
        for &s in &settings.seeds {
            let c = config(m, s)?;
            if c.method != m || c.seed != s {
                return Err(format!(
                    "config({}, {s}) returned a run of {} seed {}",
                    m.name(),
                    c.method.name(),
                    c.seed
                ));
            }
            configs.push(c);
        }
    }
    let configs = Shard::select(settings.shard, configs);
    let jobs = runs::jobs(settings, configs, &make_env)?;
    let Some(whole) = &settings.runs_file else {
        let (runs, policies) = run_jobs(settings, &jobs, &make_env)?
            .into_iter()
            .map(|(r, p)| (r, Some(p)))
            .unzip();
        return Ok(Comparison {
            methods: settings.methods.clone(),
            runs,
            policies,
        });
    };
    if settings.merge {
        let merged = runs::merge(whole, &jobs, settings)?;
        return Ok(Comparison {
            methods: settings.methods.clone(),
            policies: vec![None; merged.len()],
            runs: merged.into_iter().map(|r| r.run).collect(),
        });
    }
    let target = Shard::path(settings.shard, whole);
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let resumed = runs::resume(&target, &jobs, settings)?;
    let todo: Vec<Job> = jobs
        .iter()
        .zip(&resumed.kept)
        .filter(|(_, k)| k.is_none())
        .map(|(j, _)| j.clone())
        .collect();
    let journal = &resumed.journal;
    let mut new = run_jobs_with(settings, &todo, &make_env, |run| {
        let line = serde_json::to_string(run).map_err(|e| e.to_string())?;
        journal.append(&(line + "\n"))
    })?
    .into_iter();
    let mut policies = Vec::with_capacity(resumed.kept.len());
    let recorded: Vec<Recorded> = resumed
        .kept
        .into_iter()
        .map(|k| match k {
            Some(r) => {
                policies.push(None);
                Ok(r)
            }
            None => {
                let (run, policy) = new.next().expect("one new run per job not recorded");
                policies.push(Some(policy));
                Recorded::new(run)
            }
        })
        .collect::<Result<_, _>>()?;
    let text: String = recorded.iter().map(|r| format!("{}\n", r.line)).collect();
    resumed.journal.complete(&target, &text)?;
    Ok(Comparison {
        methods: settings.methods.clone(),
        runs: recorded.into_iter().map(|r| r.run).collect(),
        policies,
    })
}

/// Run `jobs` on the rayon pool (longest first) and return their runs and
/// final policies in the jobs' order.
fn run_jobs<E: Env, M: Fn(u64) -> Result<E, String> + Sync>(
    settings: &Settings,
    jobs: &[Job],
    make_env: &M,
) -> Result<Vec<(Run, Frozen)>, String> {
    run_jobs_with(settings, jobs, make_env, |_| Ok(()))
}

/// [`run_jobs`], handing each run to `finished` as soon as it is done.
fn run_jobs_with<E: Env, M: Fn(u64) -> Result<E, String> + Sync>(
    settings: &Settings,
    jobs: &[Job],
    make_env: &M,
    finished: impl Fn(&Run) -> Result<(), String> + Sync,
) -> Result<Vec<(Run, Frozen)>, String> {
    let total: u64 = jobs.iter().map(|j| j.config.episodes as u64).sum();
    let pb = if settings.quiet || jobs.is_empty() {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(total);
        let style =
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} episodes, {msg} (eta {eta})")
                .map_err(|e| e.to_string())?
                .progress_chars("=> ");
        pb.set_style(style);
        pb
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = longest_first(
        jobs,
        |j| if j.config.method == Method::Sarsa { 1.0 } else { 2.0 },
        |job| -> Result<(Run, Frozen), String> {
            let (cfg, seed) = (&job.config, job.config.seed);
            let mut env = make_env(seed)?;
            let mut watched = LargestReward::new(&mut env);
            let (result, trained) = run(&mut watched, cfg, |ep, _| {
                if ep % 64 == 63 {
                    pb.inc(64);
                }
            })
            .map_err(|e| format!("{} seed {seed}: {e}", cfg.method.name()))?;
            let largest_reward = watched.largest();
            pb.inc(cfg.episodes as u64 % 64);
            let policy = trained.freeze();
            let frozen_leaves = Some(match &policy {
                Frozen::Tree(t) => t.n_leaves(),
                Frozen::Table(t) => t.n_cells(),
            });
            let (n, max_steps) = (settings.eval_episodes, settings.eval_max_steps);
            let greedy = match n {
                0 => None,
                n => Some(frozen::greedy(&mut env, policy.policy(), n, max_steps, seed)?),
            };
            let (modes, best_mode) = if settings.evaluates_modes() {
                let modes = run_modes(&result, &trained, largest_reward)?;
                frozen::modes(&mut env, policy.policy(), &modes, n, max_steps, seed)
                    .map_err(|e| format!("{} seed {seed}: {e}", cfg.method.name()))?
            } else {
                (Vec::new(), None)
            };
            let run = Run {
                result,
                greedy,
                frozen_leaves,
                modes,
                best_mode,
                fingerprint: Some(job.fingerprint.clone()),
            };
            finished(&run)?;
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            pb.set_message(format!("{k}/{} runs", jobs.len()));
            Ok((run, policy))
        },
    );
    pb.finish_and_clear();
    results.into_iter().collect()
}
