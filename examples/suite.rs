//! Every task of the suite on one set of learner settings: the library's
//! defaults, or the defaults with overrides (`--set path=value` on the run
//! configuration), 5 seeds per task, one table per task. The harness of the
//! measurements in docs/growth.md: an idea is tried on every task at
//! once. `physics` is the default job's task and discount with the
//! library's learner defaults (the tree from one leaf). Each task's table,
//! curves and size-against-return picture go to `out/suite/LABEL/TASK/`.
//!
//! ```text
//! cargo run --release --example suite -- --tasks cartpole,mountaincar,acrobot,cliffwalking,frozenlake,navigation,grid,physics \
//!     --methods sarsa,sands,smgr --seeds 1-5 [--set utree.alpha=0.2] [--label NAME] [--loops]
//! ```
//!
//! `--loops` adds, per task, how each run's frozen greedy episodes end and
//! the loops among its time-outs (`utree_lab::loops`).
//!
//! `--set` takes a dotted path into the JSON of `RunConfig` (`utree.gamma`,
//! `utree.split.min_side`, `sarsa.alpha`, ...) and a JSON value; it applies
//! to every method whose configuration has that path.

use clap::Parser;
use std::path::PathBuf;
use utree::env::Env;
use utree::rng::{derive_seed, rng_from_seed};
use utree::split::Method;
use utree::train::RunConfig;
use utree_envs::classic::{Acrobot, CartPole, CliffWalking, FrozenLake, MountainCar};
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::navigation::Navigation;
use utree_envs::physics::PhysicsFootball;
use utree_lab::compare::{compare, Comparison, Settings};
use utree_lab::config::PhysicsJob;
use utree_lab::loops::{endings, WINDOW};
use utree_lab::overrides;

#[derive(Parser, Debug)]
#[command(
    about = "The task suite on one set of learner settings",
    allow_negative_numbers = true
)]
struct Args {
    /// Comma-separated tasks: cartpole, mountaincar, acrobot, cliffwalking, frozenlake, navigation,
    /// grid, physics
    #[arg(long, default_value = "cartpole,mountaincar,acrobot,cliffwalking,frozenlake")]
    tasks: String,
    /// Comma-separated methods
    #[arg(long, default_value = "sarsa,sands,smgr")]
    methods: String,
    /// Seeds: a range `1-5` or a list `1,2,7`
    #[arg(long, default_value = "1-5")]
    seeds: String,
    /// Overrides `path=value` of the run configuration (repeatable)
    #[arg(long = "set")]
    sets: Vec<String>,
    /// Scale every task's episode budget by this factor
    #[arg(long, default_value_t = 1.0)]
    budget: f64,
    /// Name of this setting (output folder out/suite/NAME)
    #[arg(long, default_value = "defaults")]
    label: String,
    /// Discount of both learners `1 - k / H` for a task cut at `H` steps
    #[arg(long)]
    horizon_k: Option<f64>,
    /// Exploration of every learner from `START` to `END` over each task's
    /// budget: epsilon starts at START and decays geometrically per episode
    /// to the floor END at the last episode
    #[arg(long, value_name = "START,END")]
    explore: Option<String>,
    /// Hold every learner's exploratory actions for a heavy-tailed number
    /// of steps with this exponent (`EpsilonSchedule::hold`; 2 is usual)
    #[arg(long, value_name = "MU")]
    hold: Option<f64>,
    /// Also sort every run's frozen greedy episodes into successes,
    /// failures, time-outs and the loops among them (`utree_lab::loops`),
    /// a table per task in the summary
    #[arg(long)]
    loops: bool,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// The configuration prefixes of the learners' exploration
/// (`--set LEARNER.path=value`): CQI explores as the U-Tree does.
const LEARNERS: [&str; 2] = ["utree", "sarsa"];

/// The episode limit of each task.
fn horizon(task: &str) -> f64 {
    match task {
        "cartpole" | "acrobot" | "cliffwalking" => 500.0,
        "navigation" => 250.0,
        "grid" | "physics" => 1000.0,
        _ => 200.0,
    }
}

/// The episode budget of each task.
fn budget(task: &str) -> usize {
    match task {
        "cartpole" | "acrobot" => 2_000,
        "mountaincar" => 5_000,
        "physics" => 20_000,
        "grid" => 100_000,
        _ => 10_000,
    }
}

/// Apply `path=value` overrides to a configuration.
fn apply(cfg: &RunConfig, sets: &[String]) -> Result<RunConfig, String> {
    let sets = sets
        .iter()
        .map(|s| overrides::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    overrides::apply(cfg, &sets).map_err(|e| format!("--set: {e}"))
}

fn run<E: Env + Send>(
    settings: &Settings,
    episodes: usize,
    sets: &[String],
    make: impl Fn() -> E + Sync,
    loops: bool,
) -> Result<(Comparison, String), String> {
    let cmp = compare(
        settings,
        |_| Ok(make()),
        |m, seed| apply(&RunConfig::new(m, episodes, seed), sets),
    )?;
    let table = loops_if(loops, &cmp, || Ok(make()), settings)?;
    Ok((cmp, table))
}

/// With `loops`, the [`loops_table`] of a task's comparison on an env that
/// `make` builds then; empty without.
fn loops_if<E: Env>(
    loops: bool,
    cmp: &Comparison,
    make: impl FnOnce() -> Result<E, String>,
    settings: &Settings,
) -> Result<String, String> {
    if loops {
        loops_table(cmp, &mut make()?, settings)
    } else {
        Ok(String::new())
    }
}

/// How each run's frozen greedy episodes end on `env` (as many as the
/// evaluation's, from starts seeded by the run's seed): one row per run.
fn loops_table<E: Env>(cmp: &Comparison, env: &mut E, settings: &Settings) -> Result<String, String> {
    let actions = env.spec().actions.clone();
    let mut s = format!(
        "\nfrozen greedy endings, {} episodes per run; a loop: a time-out whose last observation repeats one of the {WINDOW} before it (on a stochastic task, a repeat):\n\n| method | seed | successes | failures | time-outs | in a loop | loops |\n|---|---|---|---|---|---|---|\n",
        settings.eval_episodes
    );
    for (run, policy) in cmp.runs.iter().zip(&cmp.policies) {
        let Some(policy) = policy else { continue };
        let r = &run.result;
        let mut starts = rng_from_seed(derive_seed(r.seed, "loops"));
        let e = endings(
            env,
            policy.policy(),
            settings.eval_episodes,
            &mut starts,
            settings.eval_max_steps,
        )
        .map_err(|e| e.to_string())?;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.method.name(),
            r.seed,
            e.successes,
            e.failures,
            e.time_outs,
            e.looped(),
            e.describe(&actions, 3)
        ));
    }
    Ok(s)
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

/// One line per method: greedy return (mean ± CI, worst seed), leaves,
/// success while learning, seconds per run.
fn summary(task: &str, cmp: &Comparison) -> String {
    let mut s = format!("## {task}\n\n| method | greedy return | worst seed | greedy success | leaves | learning success | s/run |\n|---|---|---|---|---|---|---|\n");
    for &m in &cmp.methods {
        let (r, rc) = cmp.mean_ci(m, "greedy_return");
        let worst = cmp
            .by_seed(m, "greedy_return")
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
        let (g, _) = cmp.mean_ci(m, "greedy_success_rate");
        let (l, _) = cmp.mean_ci(m, "leaves");
        let (sr, _) = cmp.mean_ci(m, "success_rate");
        let (w, _) = cmp.mean_ci(m, "wall_s");
        // One seed has no interval.
        let ci = if rc.is_finite() {
            format!(" ± {rc:.2}")
        } else {
            String::new()
        };
        s.push_str(&format!(
            "| {} | {r:.2}{ci} | {worst:.2} | {g:.3} | {l:.0} | {sr:.3} | {w:.2} |\n",
            m.name()
        ));
    }
    s
}

/// The options that shape the learners, as they were given: every
/// `--set`, then `--explore`, `--hold`, `--horizon-k` and `--budget` where
/// they differ from their defaults (`defaults` when none do).
fn settings_line(args: &Args) -> String {
    let mut parts: Vec<String> = args.sets.iter().map(|s| format!("--set {s}")).collect();
    if let Some(e) = &args.explore {
        parts.push(format!("--explore {e}"));
    }
    if let Some(mu) = args.hold {
        parts.push(format!("--hold {mu}"));
    }
    if let Some(k) = args.horizon_k {
        parts.push(format!("--horizon-k {k}"));
    }
    if args.budget != 1.0 {
        parts.push(format!("--budget {}", args.budget));
    }
    if parts.is_empty() {
        "defaults".into()
    } else {
        parts.join(" ")
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let out = PathBuf::from("out/suite").join(&args.label);
    std::fs::create_dir_all(&out)?;
    let mut report = format!("settings: {}\n\n", settings_line(&args));
    for task in args.tasks.split(',').map(str::trim) {
        let mut settings = Settings::parse(&args.methods, &args.seeds)?;
        settings.quiet = args.quiet;
        settings.fresh = true;
        settings.runs_file = Some(out.join(format!("{task}.jsonl")));
        let episodes = ((budget(task) as f64 * args.budget) as usize).max(1);
        let mut sets = args.sets.clone();
        if let Some(e) = &args.explore {
            let (start, end) = e
                .split_once(',')
                .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)))
                .filter(|&(a, b)| 0.0 < b && b <= a && a <= 1.0)
                .ok_or_else(|| format!("--explore `{e}`: use START,END with 0 < END <= START <= 1"))?;
            let decay = (end / start).powf(1.0 / episodes as f64);
            let eps = format!(r#"{{"start":{start},"decay":{decay},"min":{end}}}"#);
            for learner in LEARNERS {
                sets.push(format!("{learner}.epsilon={eps}"));
            }
        }
        if let Some(mu) = args.hold {
            for learner in LEARNERS {
                sets.push(format!("{learner}.epsilon.hold={mu}"));
            }
        }
        if let Some(k) = args.horizon_k {
            let g = 1.0 - k / horizon(task);
            sets.push(format!("utree.gamma={g}"));
            sets.push(format!("sarsa.gamma={g}"));
        }
        let sets = &sets;
        let (cmp, loops) = match task {
            "cartpole" => run(&settings, episodes, sets, CartPole::new, args.loops)?,
            "mountaincar" => run(&settings, episodes, sets, MountainCar::new, args.loops)?,
            "acrobot" => run(&settings, episodes, sets, Acrobot::new, args.loops)?,
            "cliffwalking" => run(&settings, episodes, sets, CliffWalking::new, args.loops)?,
            "frozenlake" => run(&settings, episodes, sets, FrozenLake::new, args.loops)?,
            "navigation" => run(&settings, episodes, sets, Navigation::new, args.loops)?,
            "physics" => {
                // The default job's task (observation, odometry, shaping,
                // static opponents) and its rules' discount, with the
                // library's learner defaults: the tree from one leaf, flat
                // SARSA on the job's 3 bins.
                let job = PhysicsJob::default();
                let cfg = job.physics()?;
                let potential = job.potential(&cfg)?;
                let cmp = compare(
                    &settings,
                    |_| PhysicsFootball::new(cfg).map_err(|e| e.to_string()),
                    |m, seed| {
                        let mut rc = apply(&RunConfig::new(m, episodes, seed), sets)?;
                        if let Some(g) = job.learn.gamma {
                            rc = rc.gamma(g);
                        }
                        if let Some(b) = job.learn.bins {
                            rc.sarsa.bins = b;
                        }
                        rc.potential = potential.clone();
                        Ok(rc)
                    },
                )?;
                let loops = loops_if(
                    args.loops,
                    &cmp,
                    || PhysicsFootball::new(cfg).map_err(|e| e.to_string()),
                    &settings,
                )?;
                (cmp, loops)
            }
            "grid" => {
                settings.methods.retain(|m| *m != Method::Sarsa);
                let grid = || GridFootball::with_opponents(Opponents::Midfielder);
                run(&settings, episodes, sets, grid, args.loops)?
            }
            other => return Err(format!("unknown task `{other}`").into()),
        };
        // Each task's table, curves and size-against-return picture.
        cmp.write(&out.join(task))?;
        let s = summary(task, &cmp) + &loops;
        println!("{s}");
        report.push_str(&s);
        report.push('\n');
    }
    std::fs::write(out.join("summary.md"), &report)?;
    Ok(())
}
