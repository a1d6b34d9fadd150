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
use plotters::prelude::*;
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
use utree_lab::compare::Settings;
use utree_lab::grid::{exact_greedy_moves, grid_mdp};
use utree_lab::stats::mean_ci;

/// DQN (2x256 MLP, one CPU thread) on the same rules against the
/// midfielder, measured elsewhere: (CPU seconds, exact greedy moves).
const DQN_MIDFIELDER: [(f64, f64); 3] = [(360.0, 11.16), (480.0, 11.11), (2100.0, 11.056)];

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

/// One checkpoint of one run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Point {
    method: String,
    seed: u64,
    episodes: usize,
    cpu_s: f64,
    greedy_moves: f64,
    leaves: usize,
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

/// The values of checkpoint `k` of method `m`, one per seed: CPU seconds,
/// exact greedy moves, leaves.
fn at_checkpoint(points: &[Point], m: Method, k: usize) -> Vec<&Point> {
    let mut seeds: Vec<u64> = points.iter().filter(|p| p.method == m.name()).map(|p| p.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds
        .iter()
        .filter_map(|&s| points.iter().filter(|p| p.method == m.name() && p.seed == s).nth(k))
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Mean CPU seconds, mean ± 95% CI and median of the greedy moves, mean
/// leaves at checkpoint `k` of method `m`.
fn per_checkpoint(points: &[Point], m: Method, k: usize) -> (f64, (f64, f64), f64, f64) {
    let at = at_checkpoint(points, m, k);
    let moves: Vec<f64> = at.iter().map(|p| p.greedy_moves).collect();
    let cpu = mean_ci(&at.iter().map(|p| p.cpu_s).collect::<Vec<_>>()).0;
    let leaves = mean_ci(&at.iter().map(|p| p.leaves as f64).collect::<Vec<_>>()).0;
    (cpu, mean_ci(&moves), median(moves), leaves)
}

fn table(methods: &[Method], points: &[Point], every: usize, chunks: usize) -> String {
    let mut s =
        String::from("| method | episodes | CPU s (mean) | exact greedy moves, mean ± 95% CI | median | leaves |\n|---|---|---|---|---|---|\n");
    for &m in methods {
        for k in 0..chunks {
            let (cpu, (mv, ci), med, leaves) = per_checkpoint(points, m, k);
            s += &format!(
                "| {m} | {} | {cpu:.2} | {mv:.3} ± {ci:.3} | {med:.3} | {leaves:.0} |\n",
                (k + 1) * every
            );
        }
    }
    s
}

fn plot(
    path: &std::path::Path,
    kind: Opponents,
    methods: &[Method],
    points: &[Point],
    chunks: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (760, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let xmax = points.iter().map(|p| p.cpu_s).fold(1.0, f64::max).max(2500.0);
    let ymin = points
        .iter()
        .map(|p| p.greedy_moves)
        .fold(f64::INFINITY, f64::min)
        .min(10.8);
    let ymax = 14.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("grid football vs {kind}: greedy policy against learning time"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d((0.5f64..xmax).log_scale(), ymin..ymax)?;
    chart
        .configure_mesh()
        .x_desc("CPU seconds spent learning (one core, log scale)")
        .y_desc("exact expected moves of the greedy policy")
        .draw()?;
    let colours = [BLUE, RED, GREEN, MAGENTA];
    for (i, &m) in methods.iter().enumerate() {
        let c = colours[i % colours.len()];
        let mut seeds: Vec<u64> = points.iter().filter(|p| p.method == m.name()).map(|p| p.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        for s in seeds {
            let run: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.method == m.name() && p.seed == s)
                .map(|p| (p.cpu_s, p.greedy_moves.min(ymax)))
                .collect();
            chart.draw_series(LineSeries::new(run, c.mix(0.25)))?;
        }
        let line: Vec<(f64, f64)> = (0..chunks)
            .map(|k| {
                let (cpu, _, med, _) = per_checkpoint(points, m, k);
                (cpu, med.min(ymax))
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))?
            .label(format!("{m}: median of the seeds (thin: each seed)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
    }
    if kind == Opponents::Midfielder {
        let dqn = DQN_MIDFIELDER.to_vec();
        chart
            .draw_series(LineSeries::new(dqn.clone(), BLACK.stroke_width(1)))?
            .label("DQN 2x256 MLP, one CPU thread (measured elsewhere, same rules)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        chart.draw_series(dqn.iter().map(|&p| TriangleMarker::new(p, 5, BLACK.filled())))?;
        let opt = 10.938;
        chart
            .draw_series(LineSeries::new(vec![(0.5, opt), (xmax, opt)], BLACK.mix(0.4)))?
            .label("exact optimum (greedy, 10.938)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.4)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
