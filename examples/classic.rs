//! The classic suite (CartPole-v1, MountainCar-v0, Acrobot-v1,
//! CliffWalking-v0, FrozenLake8x8-v1) and the navigation task through the
//! benchmark against flat SARSA, every learner on the library's defaults
//! (`RunConfig::new`): no per-task setting but the episode budget.
//!
//! ```text
//! cargo run --release --example classic -- --env cartpole --methods sarsa,sands,smgr \
//!     --seeds 1-5 [--episodes N] [--json] [--shard i/n | --merge] [--fresh]
//! ```
//!
//! `size.svg` draws the task's reference policies, played frozen on the
//! runs' own evaluation starts: the hand-written trees of CartPole (4
//! leaves) and MountainCar (2 leaves), and for navigation its hand-written
//! controller, which is not a tree, as a level line without a size.
//!
//! The same command again resumes from the runs already recorded in
//! `--out` (`--fresh` starts over); `--shard i/n` runs one slice of the
//! (method, seed) jobs, and `--merge` gathers the shards' files (see
//! `examples/compare.rs`).

use clap::Parser;
use std::path::PathBuf;
use utree::env::Env;
use utree::train::RunConfig;
use utree_envs::classic::reference::{cartpole_tree, mountain_car_tree};
use utree_envs::classic::{Acrobot, CartPole, CliffWalking, FrozenLake, MountainCar};
use utree_envs::navigation::Navigation;
use utree_lab::compare::report::reference_point;
use utree_lab::compare::{compare, Comparison, Reference, Settings};
use utree_lab::schedule::Shard;

#[derive(Parser, Debug)]
#[command(
    about = "The classic suite: tree learners against flat SARSA",
    allow_negative_numbers = true
)]
struct Args {
    /// cartpole, mountaincar, acrobot, cliffwalking, frozenlake or navigation
    #[arg(long, default_value = "cartpole")]
    env: String,
    /// Comma-separated methods (sarsa, ks, uks, igr, uigr, smgr, sands, cqi)
    #[arg(long, default_value = "sarsa,sands,smgr")]
    methods: String,
    /// Seeds: a range `1-5` or a list `1,2,7`
    #[arg(long, default_value = "1-5")]
    seeds: String,
    /// Learning episodes per run (default: the task's budget, see `budget`)
    #[arg(long)]
    episodes: Option<usize>,
    /// Greedy episodes of each final policy, played frozen
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Output folder (runs.jsonl, table.md, modes.md, summary.json, curves.svg, size.svg)
    #[arg(long, default_value = "out/classic")]
    out: PathBuf,
    /// Run only the slice i/n of the (method, seed) jobs (shards count
    /// from 0), into runs-i-of-n.jsonl in --out
    #[arg(long, value_name = "i/n", conflicts_with = "merge")]
    shard: Option<String>,
    /// Run nothing: check and merge the shards' runs-i-of-n.jsonl in --out
    /// into runs.jsonl, then write the table, curves and summary
    #[arg(long)]
    merge: bool,
    /// Start over: discard the runs already recorded in --out instead of
    /// resuming from them
    #[arg(long)]
    fresh: bool,
    /// Print the summary as one JSON object on the last line
    #[arg(long)]
    json: bool,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// The default episode budget of each task.
fn budget(env: &str) -> usize {
    match env {
        "cartpole" | "acrobot" => 2_000,
        "mountaincar" => 5_000,
        // cliffwalking, frozenlake, navigation
        _ => 10_000,
    }
}

/// The task's reference policies for `size.svg`, played on the runs'
/// evaluation starts (none without evaluation episodes).
fn references(env: &str, settings: &Settings) -> Result<Vec<Reference>, String> {
    if settings.eval_episodes == 0 {
        return Ok(Vec::new());
    }
    let tree = |t: &utree::policy::FrozenTree| {
        let n = t.n_leaves();
        (format!("hand-written tree, {n} leaves"), Some(n as f64))
    };
    Ok(match env {
        "cartpole" => {
            let t = cartpole_tree();
            let (label, leaves) = tree(&t);
            vec![reference_point(settings, &mut CartPole::new(), &t, &label, leaves)?]
        }
        "mountaincar" => {
            let t = mountain_car_tree();
            let (label, leaves) = tree(&t);
            vec![reference_point(settings, &mut MountainCar::new(), &t, &label, leaves)?]
        }
        "navigation" => {
            let mut task = Navigation::new();
            let controller = task.reference();
            let label = "hand-written controller (not a tree, no size)";
            vec![reference_point(settings, &mut task, &controller, label, None)?]
        }
        _ => Vec::new(),
    })
}

fn run<E: Env + Send>(settings: &Settings, episodes: usize, make: impl Fn() -> E + Sync) -> Result<Comparison, String> {
    compare(
        settings,
        |_| Ok(make()),
        |m, seed| Ok(RunConfig::new(m, episodes, seed)),
    )
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let mut settings = Settings::parse(&args.methods, &args.seeds)?;
    settings.eval_episodes = args.eval_episodes;
    settings.quiet = args.quiet;
    settings.runs_file = Some(args.out.join("runs.jsonl"));
    settings.shard = args.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    settings.merge = args.merge;
    settings.fresh = args.fresh;
    settings.env_id = args.env.clone();
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let episodes = args.episodes.unwrap_or_else(|| budget(&args.env));
    let cmp = match args.env.as_str() {
        "cartpole" => run(&settings, episodes, CartPole::new)?,
        "mountaincar" => run(&settings, episodes, MountainCar::new)?,
        "acrobot" => run(&settings, episodes, Acrobot::new)?,
        "cliffwalking" => run(&settings, episodes, CliffWalking::new)?,
        "frozenlake" => run(&settings, episodes, FrozenLake::new)?,
        "navigation" => run(&settings, episodes, Navigation::new)?,
        other => {
            return Err(format!(
                "--env `{other}`: use cartpole, mountaincar, acrobot, cliffwalking, frozenlake or navigation"
            )
            .into())
        }
    };
    if let Some(s) = settings.shard {
        println!(
            "shard {}/{}: {} runs -> {}; once every shard is done, merge them with the same command and --merge instead of --shard",
            s.index,
            s.count,
            cmp.runs.len(),
            Shard::path(Some(s), &args.out.join("runs.jsonl")).display()
        );
        return Ok(());
    }
    println!("{}, {episodes} episodes per run\n\n{}", args.env, cmp.table());
    let refs = references(&args.env, &settings)?;
    for r in &refs {
        println!(
            "reference: {}: frozen greedy return {:.3} per episode ({} seeds x {} episodes, the runs' evaluation starts)",
            r.label,
            r.value,
            settings.seeds.len(),
            settings.eval_episodes
        );
    }
    cmp.write_with(&args.out, &refs)?;
    println!(
        "runs, table.md, modes.md, summary.json, curves.svg and size.svg -> {}",
        args.out.display()
    );
    if args.json {
        println!("{}", cmp.json());
    }
    Ok(())
}
