//! Reproduce the paper's evaluation on the grid football: every method x
//! opponent kind x run, in parallel, then tables 1-3 beside the paper's
//! figures and the exact optimum, and figure 3.
//!
//! ```text
//! cargo run --release -p utree-lab --bin reproduce -- [--runs 30] [--episodes 100000] \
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
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;
use utree_envs::grid::Opponents;
use utree_lab::api::{ChildQ, Method};
use utree_lab::grid::{report, Sweep};
use utree_lab::schedule::Shard;
use utree_lab::tune::{parse_grid, read_tuned, Tuned, Tuning};

#[derive(Parser, Debug, Clone)]
#[command(
    about = "Reproduce the paper's tables 1-3 and figure 3 on the grid football",
    allow_negative_numbers = true
)]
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
    /// method and opponent kind (needs the exact model; the midfielder's is
    /// large)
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
    /// (`threshold[:tau]` settings separated by `/`; default: the built-in grid)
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
    /// the paper's rule, every processing phase after a new sample)
    #[arg(long, default_value_t = 1)]
    reevaluate_after: u32,
    /// Q-values of a split's children: `copy` (the parent's, the paper's),
    /// `zero` or `mean` (each side's sample means of V(T)). Given, it
    /// applies to every tree method; otherwise each method takes the choice
    /// of `--tuned` (copy where it has none)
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

type Error = Box<dyn std::error::Error>;

/// A comma-separated list of `what`, not empty, without repeats.
fn parse_list<T: PartialEq>(s: &str, what: &str, f: impl Fn(&str) -> utree::Result<T>) -> Result<Vec<T>, Error> {
    let v: Vec<T> = s
        .split(',')
        .filter(|x| !x.trim().is_empty())
        .map(|x| f(x.trim()))
        .collect::<Result<_, _>>()?;
    if v.is_empty() {
        return Err(format!("--{what} lists nothing; give a comma-separated list").into());
    }
    if (1..v.len()).any(|i| v[..i].contains(&v[i])) {
        return Err(format!("--{what} lists an entry twice: `{s}`").into());
    }
    Ok(v)
}

fn parse_overrides(s: &str, what: &str) -> Result<BTreeMap<Method, f64>, Error> {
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

fn progress(quiet: bool, len: usize, template: &str) -> ProgressBar {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len as u64)
    };
    pb.set_style(ProgressStyle::with_template(template).expect("a valid template"));
    pb
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Error> {
    let args = Args::parse();
    let child_q: Option<ChildQ> = args.child_q.as_deref().map(str::parse).transpose()?;
    let kinds = parse_list(&args.opponents, "opponents", Opponents::parse)?;
    let methods = parse_list(&args.methods, "methods", Method::parse)?;
    let thresholds = parse_overrides(&args.thresholds, "thresholds")?;
    let taus = parse_overrides(&args.taus, "taus")?;
    let shard: Option<Shard> = args.shard.as_deref().map(str::parse).transpose()?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global()?;
    }
    let t0 = Instant::now();
    let tuned: Tuned = match &args.tuned {
        Some(p) => read_tuned(p)?,
        None => Tuned::new(),
    };
    if args.tune {
        let children: Vec<ChildQ> = match &args.tune_child_q {
            Some(list) => list.split(',').map(str::parse).collect::<Result<_, _>>()?,
            None => vec![child_q.unwrap_or_default()],
        };
        let tuning = Tuning {
            episodes: args.episodes,
            runs: args.tune_runs,
            kinds,
            methods,
            grid: parse_grid(&args.grid)?,
            children,
            seed: args.seed,
            stop_leaves: args.tune_stop_leaves,
            stop_moves: args.tune_stop_moves,
            reevaluate_after: args.reevaluate_after,
        };
        let recs = if args.merge {
            // Rebuild the tables, the choice and the plot from a finished sweep.
            Tuning::read(&args.out)?
        } else {
            let pb = progress(
                args.quiet,
                0,
                "{spinner} tuning [{bar:30}] {pos}/{len} runs ({elapsed}, eta {eta}) {msg}",
            );
            let recs = tuning.run(&args.out, &pb)?;
            pb.finish_and_clear();
            recs
        };
        let md = tuning.report(&args.out, &recs, tuned)?;
        println!("{md}");
        println!(
            "{} tuning runs in {:.1} s; chosen settings -> {} (pass it with --tuned)",
            recs.len(),
            t0.elapsed().as_secs_f64(),
            args.out.join("tuning.json").display()
        );
        return Ok(());
    }
    if !args.merge {
        let sweep = Sweep {
            runs: args.runs,
            episodes: args.episodes,
            kinds,
            methods,
            thresholds,
            taus,
            tuned,
            seed: args.seed,
            greedy_eval: args.greedy_eval,
            reevaluate_after: args.reevaluate_after,
            child_q,
            lockstep: args.lockstep,
        };
        let n = Shard::select(shard, sweep.jobs()).len();
        let pb = progress(
            args.quiet,
            n,
            "{spinner} [{bar:30}] {pos}/{len} runs ({elapsed}, eta {eta}) {msg}",
        );
        let (records, file) = sweep.run(&args.out, shard, args.resume, &pb)?;
        pb.finish_and_clear();
        println!(
            "{} runs in {:.1} s -> {}",
            records.len(),
            t0.elapsed().as_secs_f64(),
            file.display()
        );
        if shard.is_some() {
            println!("merge the shards with --merge --out {}", args.out.display());
            return Ok(());
        }
    }
    let tables = report(&args.out)?;
    println!("{tables}");
    println!(
        "tables -> {}, figure -> {}",
        args.out.join("tables.md").display(),
        args.out.join("figure3.svg").display()
    );
    Ok(())
}
