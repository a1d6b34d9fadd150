//! Reproduce the paper's evaluation on the grid football: every method x
//! opponent kind x run, in parallel, then tables 1-3 beside the paper's
//! figures and the exact optimum, and figure 3.
//!
//! ```text
//! cargo run --release --example reproduce -- [--runs 30] [--episodes 100000] \
//!     [--opponents static,offender,midfielder] [--methods sarsa,ks,uks,igr,uigr,smgr,sands] \
//!     [--out out/reproduce] [--shard i/n] [--threads N] [--merge]
//! ```
//!
//! Every run is seeded from (method, opponents, run index) alone, so results
//! do not depend on the thread count or the shard. `--shard i/n` runs the
//! jobs whose index is `i` modulo `n` and writes `runs-i-of-n.jsonl`;
//! `--merge` builds the tables from all `runs*.jsonl` files in `--out`.

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;
use utree::exact::Mdp;
use utree::rng::derive_seed;
use utree::split::Method;
use utree::train::experiment::{run, run_lockstep, RunConfig, RunResult, Trained};
use utree::tree::ChildQ;
use utree_envs::grid::{GridConfig, GridFootball, GridModel, GridState, Opponents};

#[derive(Parser, Debug, Clone)]
#[command(about = "Reproduce the paper's tables 1-3 and figure 3 on the grid football")]
struct Args {
    /// Runs per method and opponent kind (paper: 30)
    #[arg(long, default_value_t = 30)]
    runs: usize,
    /// Episodes per run (paper: 100000)
    #[arg(long, default_value_t = 100_000)]
    episodes: usize,
    /// Comma-separated opponent kinds
    #[arg(long, default_value = "static,offender,midfielder")]
    opponents: String,
    /// Comma-separated methods
    #[arg(long, default_value = "sarsa,ks,uks,igr,uigr,smgr,sands")]
    methods: String,
    /// Thresholds, e.g. `sands=0.01,ks=0.85` (default: each method's tuned value)
    #[arg(long, default_value = "")]
    thresholds: String,
    /// Softmax temperatures, e.g. `sands=0.1,smgr=0.03`
    #[arg(long, default_value = "")]
    taus: String,
    /// Output folder
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// Run only the slice i/n of the jobs
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (default: all cores)
    #[arg(long)]
    threads: Option<usize>,
    /// Only build the tables from the JSON lines already in --out (with
    /// --tune: the tuning tables, choice and plot from its tuning.jsonl)
    #[arg(long)]
    merge: bool,
    /// Keep the runs an interrupted sweep already finished (its
    /// runs*.jsonl.partial file) and run only the others
    #[arg(long)]
    resume: bool,
    /// Evaluate the final greedy policy exactly for the first N runs of each
    /// method and opponent kind (needs the exact model: ~50 s and 1.3 GB for
    /// the midfielder)
    #[arg(long, default_value_t = 3)]
    greedy_eval: usize,
    /// Base seed
    #[arg(long, default_value_t = 2006)]
    seed: u64,
    /// Tune thresholds (and SANDS/SMGR temperatures) instead: a grid of
    /// settings per method and opponent kind, on seeds that are never
    /// reported; writes tuning.md, tuning.json and tuning.svg
    #[arg(long)]
    tune: bool,
    /// Runs per setting when tuning
    #[arg(long, default_value_t = 2)]
    tune_runs: usize,
    /// Tuning grid overrides, e.g. `uigr=0.05/0.1/0.2,sands=0.01:0.1/0.003:0.1`
    /// (threshold[:tau] settings separated by `/`; default: the built-in grid)
    #[arg(long, default_value = "")]
    grid: String,
    /// When tuning, stop a run whose tree grows past this many leaves and
    /// reject its setting (counted as 1000 moves, the episode cap): runaway
    /// trees cost minutes and lose anyway. 0 = never stop
    #[arg(long, default_value_t = 30_000)]
    tune_stop_leaves: usize,
    /// When tuning, stop a run once a block of 1000 episodes after the
    /// first 10% averages more moves than this (stuck near the episode
    /// cap) and count it as 1000 moves, like a runaway tree. 0 = never stop
    #[arg(long, default_value_t = 500.0)]
    tune_stop_moves: f64,
    /// Use the thresholds and temperatures chosen by a tuning run (its
    /// tuning.json). With --tune: the settings to start from; methods tuned
    /// now replace theirs
    #[arg(long)]
    tuned: Option<PathBuf>,
    /// Re-evaluation policy of the tree methods: evaluate a full leaf only
    /// after this many new samples since its last evaluation (default 1:
    /// the spec's rule, every processing phase after a new sample)
    #[arg(long, default_value_t = 1)]
    reevaluate_after: u32,
    /// Q-values of a split's children: `copy` (the parent's, the spec's
    /// default), `zero` or `mean` (each side's sample means of V(T)).
    /// Given, it applies to every tree method; otherwise each method takes
    /// the choice of `--tuned` (copy where it has none)
    #[arg(long)]
    child_q: Option<String>,
    /// When tuning: try every grid setting with each of these child
    /// Q-value rules (comma-separated; default: `--child-q`, or copy)
    #[arg(long)]
    tune_child_q: Option<String>,
    /// Train flat-SARSA runs this many at a time in one thread, in lockstep
    /// (same results, bit for bit; their table misses overlap). A run's
    /// seconds are then its batch's over the batch size. 1 = one at a time
    #[arg(long, default_value_t = 6)]
    lockstep: usize,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// One run's record: a JSON line.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Record {
    method: Method,
    opponents: Opponents,
    run: usize,
    seed: u64,
    episodes: usize,
    threshold: Option<f64>,
    tau: Option<f64>,
    moves_last: f64,
    leaves: usize,
    depth: u32,
    goal_rate_last: f64,
    evaluations: u64,
    steps: u64,
    wall_s: f64,
    moves_curve: Vec<f64>,
    leaves_curve: Vec<usize>,
    /// Exact expected moves of the final greedy policy (capped at 1000).
    greedy_moves: Option<f64>,
    /// Seconds spent on that exact evaluation (not in `wall_s`).
    #[serde(default)]
    greedy_s: Option<f64>,
    /// Stopped early by --tune-stop-leaves or --tune-stop-moves (tuning only).
    #[serde(default)]
    stopped: bool,
    /// Re-evaluation policy (`--reevaluate-after`; 1 = the spec's rule).
    #[serde(default = "one")]
    reevaluate_after: u32,
    /// Q-values of a split's children (`--child-q`; copy = the spec's).
    #[serde(default)]
    child_q: ChildQ,
    /// Runs trained together in lockstep in one thread (`--lockstep`; 1 =
    /// alone). `wall_s` is then the batch's time over this number.
    #[serde(default = "one")]
    lockstep: u32,
}

fn one() -> u32 {
    1
}

impl Record {
    /// The record of a run made with `cfg`.
    fn new(method: Method, opponents: Opponents, run: usize, seed: u64, res: RunResult, cfg: &RunConfig) -> Self {
        Record {
            method,
            opponents,
            run,
            seed,
            episodes: res.episodes,
            threshold: res.threshold,
            tau: res.tau,
            moves_last: res.mean_length_last,
            leaves: res.leaves,
            depth: res.depth,
            goal_rate_last: res.success_rate_last,
            evaluations: res.evaluations,
            steps: res.steps,
            wall_s: res.wall_s,
            moves_curve: res.length_curve,
            leaves_curve: res.leaves_curve,
            greedy_moves: None,
            greedy_s: None,
            stopped: res.stopped,
            reevaluate_after: cfg.utree.extensions.reevaluate_after,
            child_q: cfg.utree.extensions.child_q,
            lockstep: 1,
        }
    }
}

/// Rough relative cost of one run (seconds per run in the committed
/// 30-run reproduction, spec re-evaluation rule), used only to schedule the
/// longest runs first so that no core idles through a long tail.
fn expected_cost(method: Method, kind: Opponents) -> f64 {
    use Method::*;
    let m = match method {
        Sarsa => 1.0,
        Ks | Smgr | Sands => 5.0,
        Uks | Igr | Uigr => 15.0,
    };
    let k = match kind {
        Opponents::Static => 1.0,
        Opponents::Offender => 2.0,
        Opponents::Midfielder if method == Sarsa => 18.0,
        Opponents::Midfielder => 4.0,
    };
    m * k
}

/// Run `f` on every job on the rayon pool, longest expected job first (each
/// worker takes the next job from a shared queue). Results come back in the
/// jobs' order; they do not depend on the schedule (every run has its own
/// seed).
fn longest_first<J: Sync, R: Send>(jobs: &[J], cost: impl Fn(&J) -> f64, f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| cost(&jobs[b]).total_cmp(&cost(&jobs[a])).then(a.cmp(&b)));
    let next = AtomicUsize::new(0);
    let out: Vec<std::sync::Mutex<Option<R>>> = jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    (0..rayon::current_num_threads()).into_par_iter().for_each(|_| loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(&j) = order.get(i) else { break };
        let r = f(&jobs[j]);
        *out[j].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
    });
    out.into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job ran")
        })
        .collect()
}

/// The paper's figures (tables 1-3), for comparison only.
fn paper(method: Method, kind: Opponents) -> (f64, f64, f64) {
    use Method::*;
    use Opponents::*;
    // (moves, leaves, minutes)
    match (kind, method) {
        (Static, Sarsa) => (10.85, 2452.0, 1.0),
        (Static, Ks) => (11.23, 692.0, 14.0),
        (Static, Uks) => (11.35, 596.0, f64::NAN),
        (Static, Igr) => (11.21, 703.0, 15.0),
        (Static, Uigr) => (11.23, 666.0, f64::NAN),
        (Static, Smgr) => (11.12, 516.0, 13.0),
        (Static, Sands) => (11.1, 491.0, 10.0),
        (Offender, Sarsa) => (19.63, 120052.0, 11.0),
        (Offender, Ks) => (14.97, 1476.0, 25.0),
        (Offender, Uks) => (14.91, 1331.0, f64::NAN),
        (Offender, Igr) => (14.55, 1536.0, 27.0),
        (Offender, Uigr) => (14.58, 1242.0, f64::NAN),
        (Offender, Smgr) => (14.28, 1259.0, 18.0),
        (Offender, Sands) => (14.39, 1282.0, 12.0),
        (Midfielder, Sarsa) => (668.36, 3001252.0, 50.0),
        (Midfielder, Ks) => (18.41, 1857.0, 35.0),
        (Midfielder, Uks) => (17.39, 1651.0, f64::NAN),
        (Midfielder, Igr) => (18.65, 2263.0, 40.0),
        (Midfielder, Uigr) => (17.39, 1533.0, f64::NAN),
        (Midfielder, Smgr) => (16.84, 1436.0, 27.0),
        (Midfielder, Sands) => (16.95, 1313.0, 15.0),
    }
}

fn parse_list<T>(s: &str, f: impl Fn(&str) -> utree::Result<T>) -> Result<Vec<T>, Box<dyn std::error::Error>> {
    Ok(s.split(',')
        .filter(|x| !x.trim().is_empty())
        .map(|x| f(x.trim()))
        .collect::<Result<_, _>>()?)
}

fn parse_overrides(s: &str, what: &str) -> Result<BTreeMap<Method, f64>, Box<dyn std::error::Error>> {
    let mut m = BTreeMap::new();
    for kv in s.split(',').filter(|x| !x.trim().is_empty()) {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("--{what} takes method=value pairs, got `{kv}`"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("--{what}: `{v}` is not a number"))?;
        m.insert(Method::parse(k.trim())?, v);
    }
    Ok(m)
}

fn parse_shard(s: &str) -> Result<(usize, usize), Box<dyn std::error::Error>> {
    let (i, n) = s.split_once('/').ok_or("--shard takes i/n, e.g. 0/4")?;
    let (i, n): (usize, usize) = (i.parse()?, n.parse()?);
    if n == 0 || i >= n {
        return Err(format!("--shard {s}: need 0 <= i < n").into());
    }
    Ok((i, n))
}

/// Two-sided 95% Student t quantile for `df` degrees of freedom.
fn t95(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        _ => 1.96,
    }
}

/// Mean and 95% confidence half-width.
fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    (m, t95(n - 1) * (var / n as f64).sqrt())
}

fn fmt_ci((m, c): (f64, f64), digits: usize) -> String {
    if c.is_nan() {
        format!("{m:.digits$}")
    } else {
        format!("{m:.digits$} ± {c:.digits$}")
    }
}

/// Exact figures of one opponent kind.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Exact {
    reachable_states: usize,
    greedy_moves: f64,
    eps_soft_moves: f64,
    eps: f64,
}

/// The exact model of an opponent kind, with its optimum written to
/// `out/exact-{kind}.json`.
fn exact_model(kind: Opponents, out: &Path) -> Result<Mdp<GridState>, String> {
    let mdp =
        Mdp::build(&GridModel::new(GridConfig::new(kind)).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
    let path = out.join(format!("exact-{kind}.json"));
    let json = serde_json::to_string(&exact_for(&mdp)).map_err(|e| e.to_string())?;
    std::fs::write(&path, json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(mdp)
}

fn exact_for(mdp: &Mdp<GridState>) -> Exact {
    let o = mdp.optimum(0.95, 0.0774, 1000);
    Exact {
        reachable_states: mdp.n_states(),
        greedy_moves: o.greedy_moves,
        eps_soft_moves: o.eps_soft_moves,
        eps: o.epsilon,
    }
}

/// The tuning grid of a method: (threshold, tau) pairs. Start-up barrier:
/// thresholds above a criterion-dependent value leave the tree at one leaf.
fn tuning_grid(m: Method) -> Vec<(f64, Option<f64>)> {
    match m {
        Method::Sarsa => vec![],
        Method::Ks | Method::Uks => [0.5, 0.7, 0.85].map(|t| (t, None)).to_vec(),
        Method::Igr | Method::Uigr => [0.05, 0.1, 0.2].map(|t| (t, None)).to_vec(),
        Method::Sands => vec![
            (0.003, Some(0.1)),
            (0.01, Some(0.1)),
            (0.03, Some(0.1)),
            (0.01, Some(0.05)),
            (0.01, Some(0.2)),
        ],
        Method::Smgr => vec![
            (0.1, Some(0.03)),
            (0.2, Some(0.03)),
            (0.4, Some(0.03)),
            (0.2, Some(0.01)),
            (0.2, Some(0.1)),
        ],
    }
}

/// A tuned setting: threshold, softmax temperature and, when it was tuned
/// too, the children's Q-value rule. A tuning.json stores it as
/// `[threshold, tau]` or `[threshold, tau, child_q]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "SettingRepr", into = "SettingRepr")]
struct Setting {
    threshold: f64,
    tau: Option<f64>,
    child_q: Option<ChildQ>,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum SettingRepr {
    WithChildren(f64, Option<f64>, ChildQ),
    Plain(f64, Option<f64>),
}

impl From<SettingRepr> for Setting {
    fn from(r: SettingRepr) -> Self {
        match r {
            SettingRepr::WithChildren(threshold, tau, c) => Setting {
                threshold,
                tau,
                child_q: Some(c),
            },
            SettingRepr::Plain(threshold, tau) => Setting {
                threshold,
                tau,
                child_q: None,
            },
        }
    }
}

impl From<Setting> for SettingRepr {
    fn from(s: Setting) -> Self {
        match s.child_q {
            Some(c) => SettingRepr::WithChildren(s.threshold, s.tau, c),
            None => SettingRepr::Plain(s.threshold, s.tau),
        }
    }
}

/// A chosen setting per opponent kind and method.
type Tuned = BTreeMap<Opponents, BTreeMap<Method, Setting>>;

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let child_q: Option<ChildQ> = args.child_q.as_deref().map(str::parse).transpose()?;
    let kinds = parse_list(&args.opponents, Opponents::parse)?;
    let methods = parse_list(&args.methods, Method::parse)?;
    let thresholds = parse_overrides(&args.thresholds, "thresholds")?;
    let taus = parse_overrides(&args.taus, "taus")?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global()?;
    }
    let t0 = Instant::now();
    let tuned: Tuned = match &args.tuned {
        Some(p) => serde_json::from_str(
            &std::fs::read_to_string(p).map_err(|e| format!("cannot read --tuned {}: {e}", p.display()))?,
        )
        .map_err(|e| format!("{} is not a tuning.json: {e}", p.display()))?,
        None => Tuned::new(),
    };
    if args.tune {
        let grid = parse_grid(&args.grid)?;
        let children: Vec<ChildQ> = match &args.tune_child_q {
            Some(list) => list.split(',').map(str::parse).collect::<Result<_, _>>()?,
            None => vec![child_q.unwrap_or_default()],
        };
        return tune(&args, &children, &kinds, &methods, &grid, tuned);
    }
    let mut exact: BTreeMap<Opponents, Exact> = BTreeMap::new();
    if !args.merge {
        let shard = args.shard.as_deref().map(parse_shard).transpose()?;
        let mut jobs = Vec::new();
        for &k in &kinds {
            for &m in &methods {
                for r in 0..args.runs {
                    jobs.push((m, k, r));
                }
            }
        }
        let jobs: Vec<_> = jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.is_none_or(|(s, n)| i % n == s))
            .map(|(_, j)| j)
            .collect();
        // Exact models (for the greedy-policy evaluation and the optimum),
        // built the biggest first by a task on the same thread pool as the
        // runs (the first idle worker takes it, then joins the runs), so
        // that no core idles while they are solved and none is shared. A
        // run that needs a model before it is ready waits for it (or builds
        // it, if the builder has not reached it yet).
        let models: BTreeMap<Opponents, OnceLock<Result<Mdp<GridState>, String>>> = kinds
            .iter()
            .filter(|&&k| jobs.iter().any(|&(_, kk, r)| kk == k && r < args.greedy_eval))
            .map(|&k| (k, OnceLock::new()))
            .collect();
        let model_of = |k: Opponents| -> Option<Result<&Mdp<GridState>, String>> {
            let cell = models.get(&k)?;
            Some(
                cell.get_or_init(|| exact_model(k, &args.out))
                    .as_ref()
                    .map_err(Clone::clone),
            )
        };
        let pb = if args.quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(jobs.len() as u64)
        };
        pb.set_style(
            ProgressStyle::with_template("{spinner} [{bar:30}] {pos}/{len} runs ({elapsed}, eta {eta}) {msg}").unwrap(),
        );
        let name = match shard {
            Some((i, n)) => format!("runs-{i}-of-{n}.jsonl"),
            None => "runs.jsonl".to_string(),
        };
        // Finished runs are appended to a partial file as they come, so an
        // interrupted sweep keeps its work; `--resume` skips them.
        let partial_path = args.out.join(format!("{name}.partial"));
        let mut done: Vec<Record> = Vec::new();
        if args.resume {
            if let Ok(text) = std::fs::read_to_string(&partial_path) {
                done = text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
            }
        } else {
            let _ = std::fs::remove_file(&partial_path);
        }
        let jobs: Vec<_> = jobs
            .into_iter()
            .filter(|&(m, k, r)| !done.iter().any(|d| (d.method, d.opponents, d.run) == (m, k, r)))
            .collect();
        // Flat-SARSA runs of one opponent kind go in lockstep batches of
        // `--lockstep`; every other run is a batch of one.
        let mut batches: Vec<Vec<(Method, Opponents, usize)>> = Vec::new();
        for &k in &kinds {
            let sarsa: Vec<_> = jobs
                .iter()
                .copied()
                .filter(|&(m, kk, _)| m == Method::Sarsa && kk == k)
                .collect();
            batches.extend(sarsa.chunks(args.lockstep.max(1)).map(<[_]>::to_vec));
        }
        batches.extend(jobs.iter().filter(|&&(m, _, _)| m != Method::Sarsa).map(|&j| vec![j]));
        let partial = std::sync::Mutex::new(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&partial_path)
                .map_err(|e| format!("cannot write {}: {e}", partial_path.display()))?,
        );
        let results = rayon::scope(|scope| {
            scope.spawn(|_| {
                for &k in models.keys().rev() {
                    let _ = model_of(k);
                }
            });
            longest_first(
                &batches,
                |b: &Vec<(Method, Opponents, usize)>| b.iter().map(|&(m, k, _)| expected_cost(m, k)).sum(),
                |batch| -> Result<Vec<Record>, String> {
                    let mut envs = Vec::with_capacity(batch.len());
                    let mut cfgs = Vec::with_capacity(batch.len());
                    for &(method, kind, r) in batch {
                        let seed = derive_seed(args.seed, &format!("{method}/{kind}/{r}"));
                        envs.push(GridFootball::new(GridConfig::new(kind)).map_err(|e| e.to_string())?);
                        let mut cfg = RunConfig::new(method, args.episodes, seed);
                        let chosen = tuned.get(&kind).and_then(|t| t.get(&method));
                        cfg.threshold = thresholds.get(&method).copied().or(chosen.map(|c| c.threshold));
                        cfg.tau = taus.get(&method).copied().or(chosen.and_then(|c| c.tau));
                        cfg.utree.extensions.reevaluate_after = args.reevaluate_after;
                        cfg.utree.extensions.child_q = child_q.or(chosen.and_then(|c| c.child_q)).unwrap_or_default();
                        cfgs.push(cfg);
                    }
                    let trained = if batch.len() == 1 {
                        vec![run(&mut envs[0], &cfgs[0], |_, _| {}).map_err(|e| e.to_string())?]
                    } else {
                        run_lockstep(&mut envs, &cfgs).map_err(|e| e.to_string())?
                    };
                    let mut recs = Vec::with_capacity(batch.len());
                    for ((&(method, kind, r), cfg), (res, trained)) in batch.iter().zip(&cfgs).zip(trained) {
                        let (mut greedy_moves, mut greedy_s) = (None, None);
                        if r < args.greedy_eval {
                            if let Some(mdp) = model_of(kind) {
                                let mdp = mdp?;
                                let t_greedy = Instant::now();
                                let model = GridModel::new(GridConfig::new(kind)).map_err(|e| e.to_string())?;
                                let agent = trained.agent();
                                let pol = mdp.policy_of(&model, |o| agent.greedy_action(o));
                                greedy_moves = Some(mdp.expected_moves(&pol, 1000).moves);
                                greedy_s = Some(t_greedy.elapsed().as_secs_f64());
                            }
                        }
                        let leaves = match &trained {
                            Trained::Sarsa(s) => s.table_cells() as usize + 2,
                            _ => res.leaves,
                        };
                        pb.inc(1);
                        pb.set_message(format!("{method} vs {kind}: {:.2} moves", res.mean_length_last));
                        let mut rec = Record::new(method, kind, r, cfg.seed, res, cfg);
                        rec.leaves = leaves;
                        rec.greedy_moves = greedy_moves;
                        rec.greedy_s = greedy_s;
                        rec.lockstep = batch.len() as u32;
                        use std::io::Write as _;
                        let line = serde_json::to_string(&rec).map_err(|e| e.to_string())? + "\n";
                        partial
                            .lock()
                            .map_err(|_| "a worker panicked".to_string())?
                            .write_all(line.as_bytes())
                            .map_err(|e| e.to_string())?;
                        recs.push(rec);
                    }
                    Ok(recs)
                },
            )
        });
        let mut records: Vec<Record> = results
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .flatten()
            .collect();
        pb.finish_and_clear();
        records.extend(done);
        records.sort_by_key(|r| (r.opponents, r.method, r.run));
        let mut text = String::new();
        for r in &records {
            text.push_str(&serde_json::to_string(r)?);
            text.push('\n');
        }
        std::fs::write(args.out.join(&name), text)?;
        let _ = std::fs::remove_file(&partial_path);
        println!(
            "{} runs in {:.1} s -> {}",
            records.len(),
            t0.elapsed().as_secs_f64(),
            args.out.join(&name).display()
        );
        if shard.is_some() {
            println!("merge the shards with --merge --out {}", args.out.display());
            return Ok(());
        }
    }
    let records = read_records(&args.out)?;
    for k in Opponents::ALL {
        if let Ok(s) = std::fs::read_to_string(args.out.join(format!("exact-{k}.json"))) {
            exact.entry(k).or_insert(serde_json::from_str(&s)?);
        }
    }
    let tables = tables(&records, &exact);
    std::fs::write(args.out.join("tables.md"), &tables)?;
    figure3(&records, &args.out.join("figure3.svg"))?;
    println!("{tables}");
    println!(
        "tables -> {}, figure -> {}",
        args.out.join("tables.md").display(),
        args.out.join("figure3.svg").display()
    );
    Ok(())
}

/// Tuning settings per method: `(threshold, tau)` pairs.
type Grid = BTreeMap<Method, Vec<(f64, Option<f64>)>>;

/// Parse `--grid`: `method=t[:tau]/t[:tau],...`.
fn parse_grid(s: &str) -> Result<Grid, Box<dyn std::error::Error>> {
    let mut out = BTreeMap::new();
    for item in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
        let (m, v) = item
            .split_once('=')
            .ok_or_else(|| format!("--grid entry `{item}` must look like `uigr=0.05/0.1` or `sands=0.01:0.1`"))?;
        let m = Method::parse(m.trim())?;
        let mut settings = Vec::new();
        for st in v.split('/') {
            let (t, tau) = match st.split_once(':') {
                Some((t, tau)) => (t, Some(tau)),
                None => (st, None),
            };
            let t: f64 = t
                .trim()
                .parse()
                .map_err(|_| format!("--grid: threshold `{t}` of {m} is not a number"))?;
            let tau = tau
                .map(|x| x.trim().parse::<f64>())
                .transpose()
                .map_err(|_| format!("--grid: temperature in `{st}` of {m} is not a number"))?;
            settings.push((t, tau));
        }
        out.insert(m, settings);
    }
    Ok(out)
}

/// The tuning sweep: every grid setting (crossed with each child rule) on
/// tuning seeds; writes tuning.md, tuning.json, tuning.jsonl and tuning.svg.
fn tune(
    args: &Args,
    children: &[ChildQ],
    kinds: &[Opponents],
    methods: &[Method],
    grid: &Grid,
    base: Tuned,
) -> Result<(), Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    if args.merge {
        // Rebuild the tables, the choice and the plot from a finished sweep.
        let path = args.out.join("tuning.jsonl");
        let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let recs: Vec<Record> = text
            .lines()
            .map(serde_json::from_str)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{} is not a tuning.jsonl: {e}", path.display()))?;
        if recs.is_empty() {
            return Err(format!("{} holds no tuning runs", path.display()).into());
        }
        return tune_report(args, &recs, base, t0);
    }
    let grid_of = |m: Method| grid.get(&m).cloned().unwrap_or_else(|| tuning_grid(m));
    let mut jobs = Vec::new();
    for &k in kinds {
        for &m in methods {
            for (t, tau) in grid_of(m) {
                // SARSA has no tree: one child rule is enough.
                let cs = if m == Method::Sarsa { &children[..1] } else { children };
                for &c in cs {
                    for r in 0..args.tune_runs {
                        jobs.push((k, m, t, tau, c, r));
                    }
                }
            }
        }
    }
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(jobs.len() as u64)
    };
    pb.set_style(
        ProgressStyle::with_template("{spinner} tuning [{bar:30}] {pos}/{len} runs ({elapsed}, eta {eta}) {msg}")
            .unwrap(),
    );
    let recs: Vec<Record> = jobs
        .par_iter()
        .map(|&(kind, method, t, tau, child_q, r)| -> Result<Record, String> {
            // Tuning seeds: a stream of their own, never used for reported
            // runs; the same for every child rule of a setting (paired runs).
            let seed = derive_seed(args.seed, &format!("tune/{method}/{kind}/{t}/{tau:?}/{r}"));
            let mut env = GridFootball::new(GridConfig::new(kind)).map_err(|e| e.to_string())?;
            let mut cfg = RunConfig::new(method, args.episodes, seed);
            cfg.threshold = Some(t);
            cfg.tau = tau;
            cfg.stop_above_size = (args.tune_stop_leaves > 0).then_some(args.tune_stop_leaves);
            cfg.stop_above_moves = (args.tune_stop_moves > 0.0).then_some(args.tune_stop_moves);
            cfg.utree.extensions.reevaluate_after = args.reevaluate_after;
            cfg.utree.extensions.child_q = child_q;
            let (res, _) = run(&mut env, &cfg, |_, _| {}).map_err(|e| e.to_string())?;
            pb.inc(1);
            pb.set_message(format!("{method} {t} vs {kind}: {:.2}", res.mean_length_last));
            let mut rec = Record::new(method, kind, r, seed, res, &cfg);
            rec.moves_curve.clear();
            rec.leaves_curve.clear();
            Ok(rec)
        })
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();
    let mut text = String::new();
    for r in &recs {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    std::fs::write(args.out.join("tuning.jsonl"), text)?;
    tune_report(args, &recs, base, t0)
}

/// The tuning tables, choice and plot from the runs of a sweep: the mean
/// per setting (threshold, tau, child rule) of each opponent kind and
/// method; the chosen setting has the fewest moves.
fn tune_report(args: &Args, recs: &[Record], base: Tuned, t0: Instant) -> Result<(), Box<dyn std::error::Error>> {
    let mut groups: BTreeMap<(Opponents, Method), Vec<&Record>> = BTreeMap::new();
    for r in recs {
        groups.entry((r.opponents, r.method)).or_default().push(r);
    }
    let rule_order = |c: ChildQ| ChildQ::ALL.iter().position(|&x| x == c);
    let mut by: TuneRows = BTreeMap::new();
    let mut per_setting = 0;
    for (&(k, m), rs) in groups.iter_mut() {
        // Runs of one setting (threshold, tau, child rule) side by side.
        rs.retain(|r| r.threshold.is_some());
        rs.sort_by(|a, b| {
            a.threshold
                .unwrap_or(0.0)
                .total_cmp(&b.threshold.unwrap_or(0.0))
                .then(a.tau.unwrap_or(0.0).total_cmp(&b.tau.unwrap_or(0.0)))
                .then(rule_order(a.child_q).cmp(&rule_order(b.child_q)))
        });
        for v in rs.chunk_by(|a, b| (a.threshold, a.tau, a.child_q) == (b.threshold, b.tau, b.child_q)) {
            per_setting = per_setting.max(v.len());
            // A stopped (runaway or stuck) run counts as the episode cap.
            let mv = v
                .iter()
                .map(|r| if r.stopped { 1000.0 } else { r.moves_last })
                .sum::<f64>()
                / v.len() as f64;
            let lv = v.iter().map(|r| r.leaves as f64).sum::<f64>() / v.len() as f64;
            let t = v[0].threshold.unwrap_or(0.0);
            by.entry((k, m)).or_default().push((t, v[0].tau, v[0].child_q, mv, lv));
        }
    }
    let several_rules = recs
        .first()
        .is_some_and(|f| recs.iter().any(|r| r.child_q != f.child_q));
    let mut chosen: Tuned = base;
    let stopped = recs.iter().filter(|r| r.stopped).count();
    let mut md = format!(
        "Threshold tuning: {} runs per setting, {} episodes, tuning seeds only (never reported). Mean moves over the last 10% / mean leaves; the chosen setting (fewest moves) is marked *. {}\n\n| opponents | method | threshold | tau | children | moves | leaves |\n|---|---|---|---|---|---|---|\n",
        per_setting,
        recs.iter().map(|r| r.episodes).max().unwrap_or(0),
        {
            let mut why = Vec::new();
            if args.tune_stop_leaves > 0 {
                why.push(format!("whose tree grew past {} leaves", args.tune_stop_leaves));
            }
            if args.tune_stop_moves > 0.0 {
                why.push(format!(
                    "that averaged over {} moves in a block of 1000 episodes after the first 10%",
                    args.tune_stop_moves
                ));
            }
            if why.is_empty() {
                String::new()
            } else {
                format!(
                    "A run {} was stopped and counts as 1000 moves ({stopped} of {} runs).",
                    why.join(" or "),
                    recs.len()
                )
            }
        }
    );
    for ((k, m), v) in &by {
        let best = v
            .iter()
            .min_by(|a, b| a.3.total_cmp(&b.3).then(a.4.total_cmp(&b.4)))
            .unwrap();
        // The child rule is recorded only when more than one was tried.
        let child_q = (several_rules && *m != Method::Sarsa).then_some(best.2);
        chosen.entry(*k).or_default().insert(
            *m,
            Setting {
                threshold: best.0,
                tau: best.1,
                child_q,
            },
        );
        for e in v {
            let star = if std::ptr::eq(e, best) { " *" } else { "" };
            let tau = e.1.map(|t| t.to_string()).unwrap_or("-".into());
            md.push_str(&format!(
                "| {k} | {} | {}{star} | {tau} | {} | {:.2} | {:.0} |\n",
                m.name().to_uppercase(),
                e.0,
                e.2.name(),
                e.3,
                e.4
            ));
        }
    }
    std::fs::write(args.out.join("tuning.md"), &md)?;
    std::fs::write(args.out.join("tuning.json"), serde_json::to_string_pretty(&chosen)?)?;
    tuning_plot(&by, &args.out.join("tuning.svg"))?;
    println!("{md}");
    println!(
        "{} tuning runs in {:.1} s; chosen settings -> {} (pass it with --tuned)",
        recs.len(),
        t0.elapsed().as_secs_f64(),
        args.out.join("tuning.json").display()
    );
    Ok(())
}

/// Points `(threshold, value)` of one line of the tuning plot.
type Curve = Vec<(f64, f64)>;

/// Per (opponents, method): threshold, tau, child rule, mean moves, mean leaves.
type TuneRows = BTreeMap<(Opponents, Method), Vec<(f64, Option<f64>, ChildQ, f64, f64)>>;

/// Moves and leaves against threshold, one panel pair per opponent kind
/// (settings at each method's default temperature).
fn tuning_plot(by: &TuneRows, path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let kinds: Vec<Opponents> = Opponents::ALL
        .into_iter()
        .filter(|k| by.keys().any(|(kk, _)| kk == k))
        .collect();
    let root = SVGBackend::new(path, (1200, 380 * kinds.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let rows = root.split_evenly((kinds.len().max(1), 2));
    let colors = [&BLACK, &RED, &MAGENTA, &BLUE, &CYAN, &GREEN, &RGBColor(230, 140, 0)];
    let several = by.values().flatten().any(|e| e.2 != ChildQ::CopyParent);
    for (i, &k) in kinds.iter().enumerate() {
        for (j, what) in ["moves", "leaves"].iter().enumerate() {
            // One line per method and child rule (solid: the spec's copy).
            let mut pts: Vec<(Method, ChildQ, Curve)> = Vec::new();
            for ((_, m), v) in by.iter().filter(|((kk, _), _)| *kk == k) {
                let tau0 = Some(m.default_tau()).filter(|_| matches!(m, Method::Sands | Method::Smgr));
                for cq in ChildQ::ALL {
                    let mut p: Vec<(f64, f64)> = v
                        .iter()
                        .filter(|e| e.1 == tau0 && e.2 == cq)
                        .map(|e| (e.0, if j == 0 { e.3 } else { e.4.max(1.0) }))
                        .collect();
                    if p.is_empty() {
                        continue;
                    }
                    p.sort_by(|a, b| a.0.total_cmp(&b.0));
                    pts.push((*m, cq, p));
                }
            }
            let ys = pts.iter().flat_map(|p| p.2.iter().map(|x| x.1));
            let (ylo, yhi) = ys.fold((f64::INFINITY, 1.0f64), |(l, h), y| (l.min(y), h.max(y)));
            let mut c = ChartBuilder::on(&rows[i * 2 + j])
                .caption(
                    if several {
                        format!("{what} vs threshold ({k}; dashed: sample-mean children, dotted: zero)")
                    } else {
                        format!("{what} vs threshold ({k})")
                    },
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d((0.002f64..1.0).log_scale(), (ylo.max(1.0) * 0.9..yhi * 1.1).log_scale())?;
            c.configure_mesh()
                .x_desc("threshold")
                .y_desc(*what)
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_label_formatter(&|v| format!("{v}"))
                .draw()?;
            // One legend entry per method: its first line (solid when the
            // spec's copy rule was tried).
            let mut labelled = Vec::new();
            for (m, cq, p) in &pts {
                let col = colors[Method::ALL.iter().position(|x| x == m).unwrap_or(0) % colors.len()];
                let series = match cq {
                    ChildQ::CopyParent => c.draw_series(LineSeries::new(p.iter().copied(), col))?,
                    ChildQ::SampleMean => c.draw_series(DashedLineSeries::new(p.iter().copied(), 6, 4, col.into()))?,
                    ChildQ::Zero => c.draw_series(DashedLineSeries::new(p.iter().copied(), 2, 3, col.into()))?,
                };
                if !labelled.contains(m) {
                    labelled.push(*m);
                    series
                        .label(m.name().to_uppercase())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
                }
                c.draw_series(p.iter().map(|&q| Circle::new(q, 3, col.filled())))?;
            }
            c.configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font(("sans-serif", 12))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}

fn read_records(dir: &Path) -> Result<Vec<Record>, Box<dyn std::error::Error>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("runs") && n.ends_with(".jsonl"))
        })
        .collect();
    files.sort();
    let mut recs = Vec::new();
    for f in &files {
        for (i, line) in std::fs::read_to_string(f)?.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let r: Record = serde_json::from_str(line)
                .map_err(|e| format!("{}: line {}: not a run record: {e}", f.display(), i + 1))?;
            recs.push(r);
        }
    }
    if recs.is_empty() {
        return Err(format!("no runs*.jsonl records in {}; run without --merge first", dir.display()).into());
    }
    // Shards may overlap if a sweep was re-run: keep one record per job.
    recs.sort_by_key(|r| (r.opponents, r.method, r.run));
    recs.dedup_by(|a, b| (a.opponents, a.method, a.run) == (b.opponents, b.method, b.run));
    Ok(recs)
}

type Groups<'a> = BTreeMap<(Opponents, Method), Vec<&'a Record>>;

fn group(records: &[Record]) -> Groups<'_> {
    let mut g: Groups = BTreeMap::new();
    for r in records {
        g.entry((r.opponents, r.method)).or_default().push(r);
    }
    g
}

fn tables(records: &[Record], exact: &BTreeMap<Opponents, Exact>) -> String {
    let g = group(records);
    let kinds: Vec<Opponents> = Opponents::ALL
        .into_iter()
        .filter(|k| g.keys().any(|(kk, _)| kk == k))
        .collect();
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| g.keys().any(|(_, mm)| mm == m))
        .collect();
    let runs = g.values().map(|v| v.len()).max().unwrap_or(0);
    let episodes = records.first().map(|r| r.episodes).unwrap_or(0);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Grid football, {episodes} episodes per run, up to {runs} runs per cell; mean ± 95% CI (Student t). Paper figures in brackets.\n"
    );
    let header = |out: &mut String, extra: &str| {
        let _ = write!(out, "| opponents |");
        for m in &methods {
            let _ = write!(out, " {} |", m.name().to_uppercase());
        }
        let _ = writeln!(out, "{extra}");
        let _ = write!(out, "|---|");
        for _ in &methods {
            let _ = write!(out, "---|");
        }
        let _ = writeln!(out, "{}", if extra.is_empty() { "" } else { "---|" });
    };
    let _ = writeln!(
        out,
        "### Table 1: moves per episode, mean over the last 10% of episodes\n"
    );
    header(&mut out, " exact eps-soft optimum |");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.moves_last));
            let _ = write!(out, " {} [{}] |", fmt_ci(mean_ci(&v), 2), paper(m, k).0);
        }
        let opt = exact
            .get(&k)
            .map(|e| format!("{:.4}", e.eps_soft_moves))
            .unwrap_or("-".into());
        let _ = writeln!(out, " {opt} |");
    }
    let _ = writeln!(
        out,
        "\n### Table 2: leaves of the learned trees (flat table states for SARSA)\n"
    );
    header(&mut out, "");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.leaves as f64));
            let _ = write!(out, " {} [{}] |", fmt_ci(mean_ci(&v), 0), paper(m, k).1);
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "\n### Greedy policy after learning: exact expected moves (capped at 1000)\n"
    );
    header(&mut out, " exact greedy optimum |");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| r.greedy_moves);
            let cell = if v.is_empty() {
                "-".to_string()
            } else {
                format!("{} (n={})", fmt_ci(mean_ci(&v), 3), v.len())
            };
            let _ = write!(out, " {cell} |");
        }
        let opt = exact
            .get(&k)
            .map(|e| format!("{:.4}", e.greedy_moves))
            .unwrap_or("-".into());
        let _ = writeln!(out, " {opt} |");
    }
    let _ = writeln!(
        out,
        "\n### Table 3: computation time, seconds per run (paper: minutes per run)\n"
    );
    header(&mut out, "");
    for &k in &kinds {
        let _ = write!(out, "| {k} |");
        for &m in &methods {
            let v = cell(&g, k, m, |r| Some(r.wall_s));
            let p = paper(m, k).2;
            let ps = if p.is_nan() { "-".into() } else { format!("{p} min") };
            let _ = write!(out, " {:.1} s [{ps}] |", mean_ci(&v).0);
        }
        let _ = writeln!(out);
    }
    let total: f64 = records.iter().map(|r| r.wall_s).sum();
    let _ = writeln!(out, "\nSum of run times: {total:.0} s over {} runs.", records.len());
    if let Some(k) = records.iter().map(|r| r.lockstep).filter(|&k| k > 1).max() {
        let _ = writeln!(
            out,
            "Flat-SARSA runs were trained up to {k} at a time in one thread, in lockstep (`--lockstep`; results bit-identical to one at a time): each run is charged its batch's time over the batch size."
        );
    }
    let greedy: Vec<f64> = records.iter().filter_map(|r| r.greedy_s).collect();
    if !greedy.is_empty() {
        let _ = writeln!(
            out,
            "Exact greedy-policy evaluations (not in the run times): {:.1} s over the {} runs that timed them.",
            greedy.iter().sum::<f64>(),
            greedy.len()
        );
    }
    let _ = writeln!(out, "\n### Settings\n");
    for &m in &methods {
        // Thresholds are tuned per opponent kind: one entry per kind.
        let per_kind: Vec<(Opponents, String)> = kinds
            .iter()
            .filter_map(|&k| g.get(&(k, m)).map(|v| (k, v[0])))
            .map(|(k, r)| {
                let t = r
                    .threshold
                    .map(|t| format!("threshold {t}"))
                    .unwrap_or_else(|| "flat table".into());
                let tau = r.tau.map(|t| format!(", tau {t}")).unwrap_or_default();
                let children = match (m, r.child_q) {
                    (Method::Sarsa, _) | (_, ChildQ::CopyParent) => String::new(),
                    (_, c) => format!(", children {}", c.name()),
                };
                (k, format!("{t}{tau}{children}"))
            })
            .collect();
        let text = if per_kind.windows(2).all(|w| w[0].1 == w[1].1) {
            per_kind.first().map(|p| p.1.clone())
        } else {
            Some(
                per_kind
                    .iter()
                    .map(|(k, t)| format!("{k} {t}"))
                    .collect::<Vec<_>>()
                    .join("; "),
            )
        };
        if let Some(text) = text {
            let _ = writeln!(out, "- {}: {text}", m.name().to_uppercase());
        }
    }
    let policies: std::collections::BTreeSet<u32> = records.iter().map(|r| r.reevaluate_after).collect();
    let _ = writeln!(
        out,
        "- re-evaluation of full leaves: after {} new sample(s) (1 = the spec's rule)",
        policies.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(" / ")
    );
    let children: std::collections::BTreeSet<&str> = records
        .iter()
        .filter(|r| r.method != Method::Sarsa)
        .map(|r| r.child_q.name())
        .collect();
    let _ = writeln!(
        out,
        "- Q-values of a split's children: {} (copy = the spec's rule; `children mean` / `children zero` above mark the cells whose children start at their side's sample means / at zero)",
        children.into_iter().collect::<Vec<_>>().join(" / ")
    );
    out.push_str(&claims(&g, &kinds));
    out
}

/// The values `f` gives for the runs of one (opponents, method) cell.
fn cell(g: &Groups, k: Opponents, m: Method, f: impl Fn(&Record) -> Option<f64>) -> Vec<f64> {
    g.get(&(k, m))
        .map(|v| v.iter().filter_map(|r| f(r)).collect())
        .unwrap_or_default()
}

fn mean_of(g: &Groups, k: Opponents, m: Method, f: impl Fn(&Record) -> f64) -> Option<f64> {
    g.get(&(k, m))
        .map(|v| v.iter().map(|r| f(r)).sum::<f64>() / v.len() as f64)
}

fn claims(g: &Groups, kinds: &[Opponents]) -> String {
    use Method::*;
    let mut out = String::from("\n### The paper's claims on this run\n\n");
    let tree_methods = [Ks, Uks, Igr, Uigr, Smgr, Sands];
    for &k in kinds {
        let best = tree_methods
            .iter()
            .filter_map(|&m| mean_of(g, k, m, |r| r.moves_last).map(|v| (v, m)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, m)) = best {
            let holds = matches!(m, Smgr | Sands);
            let _ = writeln!(
                out,
                "- {k}: best tree method is {} ({v:.2} moves): SANDS/SMGR best {}",
                m.name().to_uppercase(),
                if holds { "holds" } else { "does not hold" }
            );
        }
        for (b, u) in [(Ks, Uks), (Igr, Uigr)] {
            if let (Some(x), Some(y)) = (mean_of(g, k, b, |r| r.moves_last), mean_of(g, k, u, |r| r.moves_last)) {
                let _ = writeln!(
                    out,
                    "- {k}: {} {x:.2} vs {} {y:.2} moves: unbiased beats biased {}",
                    b.name().to_uppercase(),
                    u.name().to_uppercase(),
                    if y < x { "holds" } else { "does not hold" }
                );
            }
        }
        let small = tree_methods
            .iter()
            .filter_map(|&m| mean_of(g, k, m, |r| r.leaves as f64).map(|v| (v, m)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, m)) = small {
            let _ = writeln!(
                out,
                "- {k}: smallest trees: {} ({v:.0} leaves): SANDS/SMGR smallest {}",
                m.name().to_uppercase(),
                if matches!(m, Smgr | Sands) {
                    "holds"
                } else {
                    "does not hold"
                }
            );
        }
        if let (Some(s), Some(kt)) = (mean_of(g, k, Sands, |r| r.wall_s), mean_of(g, k, Ks, |r| r.wall_s)) {
            let _ = writeln!(
                out,
                "- {k}: SANDS {s:.1} s vs KS {kt:.1} s per run: SANDS faster than KS {}",
                if s < kt { "holds" } else { "does not hold" }
            );
        }
    }
    if let (Some(s), Some(b)) = (
        mean_of(g, Opponents::Midfielder, Sarsa, |r| r.moves_last),
        mean_of(g, Opponents::Midfielder, Sands, |r| r.moves_last),
    ) {
        let _ = writeln!(
            out,
            "- midfielder: flat SARSA {s:.1} vs SANDS {b:.2} moves: SARSA collapses {}",
            if s > 2.0 * b { "holds" } else { "does not hold" }
        );
    }
    out
}

/// Figure 3: moves and leaves per 1000 episodes, midfielder (or the last
/// opponent kind present), mean over runs, every method.
fn figure3(records: &[Record], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let g = group(records);
    let kind = [Opponents::Midfielder, Opponents::Offender, Opponents::Static]
        .into_iter()
        .find(|k| g.keys().any(|(kk, _)| kk == k))
        .ok_or("no records")?;
    let mut series: Vec<(Method, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut every = 1000;
    for ((k, m), v) in &g {
        if *k != kind {
            continue;
        }
        every = v[0].episodes / v[0].moves_curve.len().max(1);
        let n = v.iter().map(|r| r.moves_curve.len()).min().unwrap_or(0);
        let mc: Vec<f64> = (0..n)
            .map(|i| v.iter().map(|r| r.moves_curve[i]).sum::<f64>() / v.len() as f64)
            .collect();
        let nl = v.iter().map(|r| r.leaves_curve.len()).min().unwrap_or(0);
        let lc: Vec<f64> = (0..nl)
            .map(|i| v.iter().map(|r| r.leaves_curve[i] as f64).sum::<f64>() / v.len() as f64)
            .collect();
        series.push((*m, mc, lc));
    }
    let root = SVGBackend::new(path, (1200, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(600);
    let n = series.iter().map(|s| s.1.len()).max().unwrap_or(1).max(1);
    let xmax = (n * every) as f64 / 1000.0;
    let ymax = series.iter().flat_map(|s| s.1.iter().copied()).fold(10.0, f64::max) * 1.1;
    let ymin = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .fold(f64::INFINITY, f64::min)
        .max(1.0)
        * 0.9;
    // Start at a power of ten: the log axis labels only whole decades.
    let ymin = 10f64.powf(ymin.log10().floor());
    let colors = [&BLACK, &RED, &MAGENTA, &BLUE, &CYAN, &GREEN, &RGBColor(230, 140, 0)];
    let mut c = ChartBuilder::on(&left)
        .caption(format!("moves per episode ({kind})"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..xmax, (ymin..ymax).log_scale())?;
    c.configure_mesh()
        .x_desc("episodes (x1000)")
        .y_desc("moves (mean per 1000 episodes)")
        .y_labels(30)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    for (m, mc, _) in &series {
        let col = colors[Method::ALL.iter().position(|x| x == m).unwrap_or(0) % colors.len()];
        c.draw_series(LineSeries::new(
            mc.iter()
                .enumerate()
                .map(|(i, &y)| ((i + 1) as f64 * every as f64 / 1000.0, y)),
            col,
        ))?
        .label(m.name().to_uppercase())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    let tree: Vec<_> = series.iter().filter(|s| s.0 != Method::Sarsa).collect();
    let lmax = tree.iter().flat_map(|s| s.2.iter().copied()).fold(10.0, f64::max) * 1.1;
    let mut c = ChartBuilder::on(&right)
        .caption(format!("leaves of the tree ({kind})"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..xmax, (1f64..lmax).log_scale())?;
    c.configure_mesh()
        .x_desc("episodes (x1000)")
        .y_desc("leaves (log scale)")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    for (m, _, lc) in &tree {
        let col = colors[Method::ALL.iter().position(|x| x == m).unwrap_or(0) % colors.len()];
        c.draw_series(LineSeries::new(
            lc.iter()
                .enumerate()
                .map(|(i, &y)| ((i + 1) as f64 * every as f64 / 1000.0, y)),
            col,
        ))?
        .label(m.name().to_uppercase())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
