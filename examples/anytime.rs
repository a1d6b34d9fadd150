//! Quality against compute on the grid football: the exact expected moves
//! of the greedy policy, every `--every` episodes, against the CPU seconds
//! spent learning (one core), for SANDS and SMGR over several seeds.
//!
//! ```text
//! cargo run --release --example anytime -- --opponents midfielder --seeds 1-5 \
//!     [--episodes 100000] [--every 5000] [--out out/anytime]
//! ```
//!
//! Writes `anytime.jsonl` (one line per checkpoint), `table.md` and
//! `anytime.svg` (each seed thin, the median thick), with the points a DQN
//! agent reached on the same rules (measured elsewhere, on one CPU thread)
//! drawn as a reference. `--from anytime.jsonl` redraws from a record.

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;
use utree::learn::EpsilonSchedule;
use utree::policy::Policy;
use utree::prelude::{Env, Trainer};
use utree::rng::derive_seed;
use utree::split::Method;
use utree::train::RunConfig;
use utree::tree::UnbiasedStore;
use utree_envs::grid::{GridConfig, GridFootball, Opponents};
use utree_lab::anytime::{plot, table, Point};
use utree_lab::compare::Settings;
use utree_lab::grid::{exact_greedy_moves, grid_mdp};

#[derive(Parser, Debug)]
#[command(about = "Exact greedy value against learning time on the grid football")]
struct Args {
    /// static, offender or midfielder
    #[arg(long, default_value = "midfielder", value_parser = |s: &str| Opponents::parse(s))]
    opponents: Opponents,
    /// Comma-separated tree methods on the unbiased store (sands, smgr, uks, uigr)
    #[arg(long, default_value = "sands,smgr")]
    methods: String,
    /// Seeds: a range `1-5` or a list `1,2,7`
    #[arg(long, default_value = "1-5")]
    seeds: String,
    /// Learning episodes per run
    #[arg(long, default_value_t = 100_000)]
    episodes: usize,
    /// Episodes between two exact evaluations of the greedy policy
    #[arg(long, default_value_t = 5_000)]
    every: usize,
    /// Output folder
    #[arg(long, default_value = "out/anytime")]
    out: PathBuf,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
    /// Redraw the table and the picture from a record of an earlier run
    #[arg(long)]
    from: Option<PathBuf>,
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    if args.every == 0 || args.episodes == 0 {
        return Err("--episodes and --every must be at least 1".into());
    }
    let settings = Settings::parse(&args.methods, &args.seeds)?;
    if let Some(m) = settings.methods.iter().find(|m| !m.unbiased()) {
        return Err(format!(
            "--methods: `{m}`: the anytime curve is for tree methods on the unbiased store (sands, smgr, uks, uigr)"
        )
        .into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let kind = args.opponents;
    let chunks = args.episodes.div_ceil(args.every);
    let points = match &args.from {
        Some(path) => read_points(path)?,
        None => learn_all(&args, &settings, kind, chunks)?,
    };
    // A record holds its own number of checkpoints.
    let chunks = points
        .iter()
        .filter(|p| p.method == points[0].method && p.seed == points[0].seed)
        .count();
    if chunks == 0 {
        return Err("no checkpoint to report".into());
    }
    let mut lines = String::new();
    for p in &points {
        lines += &serde_json::to_string(p)?;
        lines.push('\n');
    }
    std::fs::write(args.out.join("anytime.jsonl"), lines)?;
    let every = points[0].episodes;
    let table = table(&settings.methods, &points, every, chunks);
    println!("{table}");
    std::fs::write(args.out.join("table.md"), &table)?;
    plot(&args.out.join("anytime.svg"), kind, &settings.methods, &points, chunks)?;
    println!("anytime.jsonl, table.md and anytime.svg -> {}", args.out.display());
    Ok(())
}

/// The checkpoints of a record written by an earlier run.
fn read_points(path: &std::path::Path) -> Result<Vec<Point>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("{} line {}: {e}", path.display(), i + 1)))
        .collect()
}

/// Every (method, seed) run, in parallel.
fn learn_all(args: &Args, settings: &Settings, kind: Opponents, chunks: usize) -> Result<Vec<Point>, String> {
    let mdp = grid_mdp(kind)?;
    let jobs: Vec<(Method, u64)> = settings
        .methods
        .iter()
        .flat_map(|&m| settings.seeds.iter().map(move |&s| (m, s)))
        .collect();
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((jobs.len() * chunks) as u64)
    };
    pb.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} checkpoints ({eta})").expect("a valid template"));
    let runs: Vec<Result<Vec<Point>, String>> = jobs
        .par_iter()
        .map(|&(method, seed)| {
            one_run(args, &mdp, kind, method, seed, &pb).map_err(|e| format!("{method} seed {seed}: {e}"))
        })
        .collect();
    pb.finish_and_clear();
    Ok(runs.into_iter().collect::<Result<Vec<_>, _>>()?.concat())
}

/// Learn in chunks of `every` episodes and evaluate the greedy policy
/// exactly after each; the evaluation time is not counted.
fn one_run(
    args: &Args,
    mdp: &utree::exact::Mdp<utree_envs::grid::GridState>,
    kind: Opponents,
    method: Method,
    seed: u64,
    pb: &ProgressBar,
) -> Result<Vec<Point>, Box<dyn std::error::Error>> {
    let cfg = RunConfig::new(method, args.episodes, seed).epsilon(EpsilonSchedule::default());
    let mut env = GridFootball::new(GridConfig::new(kind))?;
    let mut agent = cfg.tree_learner::<UnbiasedStore>(env.spec())?;
    let (mut done, mut cpu, mut out) = (0, 0.0, Vec::new());
    for chunk in 0.. {
        let n = args.every.min(args.episodes - done);
        if n == 0 {
            break;
        }
        let t = Instant::now();
        // Each chunk's streams derive from the run's seed and the chunk.
        Trainer::new(n)
            .seed(derive_seed(seed, &format!("chunk {chunk}")))
            .run(&mut env, &mut agent)?;
        cpu += t.elapsed().as_secs_f64();
        done += n;
        let frozen = agent.freeze();
        let greedy_moves = exact_greedy_moves(mdp, kind, |o| {
            frozen
                .act(o)
                .expect("the model's observations fit the spec the policy learned on")
        })?;
        out.push(Point {
            method: method.name().into(),
            seed,
            episodes: done,
            cpu_s: cpu,
            greedy_moves,
            leaves: agent.tree().n_leaves(),
        });
        pb.inc(1);
    }
    Ok(out)
}
