//! Benchmark tree learners against flat SARSA on one task: every method on
//! every seed in parallel, each final policy played frozen (greedily and in
//! every default act mode), then one table (mean ± 95% CI over the seeds,
//! and each tree method's difference to flat SARSA paired by seed), the
//! table of the act modes, the runs as JSON lines and the learning curves.
//!
//! ```text
//! cargo run --release --example compare -- --env physics --opponents static \
//!     --methods sarsa,sands,smgr --seeds 1-5 --episodes 1500 [--config FILE] [--json] \
//!     [--shard i/n | --merge] [--fresh] [--no-modes]
//! ```
//!
//! Run again, the same command resumes: the runs its `runs.jsonl` (or the
//! journal beside it) already holds with the same settings are kept, only
//! the others run; `--fresh` starts over. `--shard i/n` runs the slice `i`
//! of `n` of the (method, seed) jobs into `runs-i-of-n.jsonl`; once every
//! shard is done, the same command with `--merge` instead checks the
//! shards' files and writes what an unsharded run writes.
//!
//! With your own environment, call `utree_lab::compare::compare` the same
//! way (see `main` below): an environment per seed, a run configuration per
//! method and seed.

use clap::Parser;
use std::path::PathBuf;
use utree::train::RunConfig;
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::physics::PhysicsFootball;
use utree_lab::compare::{compare, Comparison, Settings};
use utree_lab::config::PhysicsJob;
use utree_lab::schedule::Shard;

#[derive(Parser, Debug)]
#[command(
    about = "SANDS, SMGR and the other criteria against flat SARSA, paired by seed",
    allow_negative_numbers = true
)]
struct Args {
    /// The task: `grid` (the paper's grid football) or `physics` (the rapier2d football)
    #[arg(long, default_value = "physics")]
    env: String,
    /// static, offender or midfielder
    #[arg(long, default_value = "static")]
    opponents: String,
    /// Comma-separated methods (sarsa, ks, uks, igr, uigr, smgr, sands, cqi)
    #[arg(long, default_value = "sarsa,sands,smgr")]
    methods: String,
    /// Seeds: a range `1-5` or a list `1,2,7`
    #[arg(long, default_value = "1-5")]
    seeds: String,
    /// Learning episodes per run (default: the task's own budget)
    #[arg(long)]
    episodes: Option<usize>,
    /// The physics job's TOML configuration (default: the default job);
    /// `--opponents` and `--episodes` apply over it
    #[arg(long)]
    config: Option<PathBuf>,
    /// Episodes of each final policy, played frozen: greedily, and as many
    /// in every default act mode (modes.md)
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Play the final policies greedily only, not in the act modes (the
    /// records and fingerprints of the runs before the modes, which then
    /// resume)
    #[arg(long)]
    no_modes: bool,
    /// Output folder (runs.jsonl, table.md, modes.md, summary.json, curves.svg, size.svg)
    #[arg(long, default_value = "out/compare")]
    out: PathBuf,
    /// Rebuild the table, curves and summary of a runs file instead of running
    #[arg(long, value_name = "RUNS.jsonl")]
    from: Option<std::path::PathBuf>,
    /// Run only the slice i/n of the (method, seed) jobs (shards count
    /// from 0), into runs-i-of-n.jsonl in --out
    #[arg(long, value_name = "i/n", conflicts_with_all = ["merge", "from"])]
    shard: Option<String>,
    /// Run nothing: check and merge the shards' runs-i-of-n.jsonl in --out
    /// into runs.jsonl, then write the table, curves and summary
    #[arg(long, conflicts_with = "from")]
    merge: bool,
    /// Start over: discard the runs already recorded in --out instead of
    /// resuming from them
    #[arg(long, conflicts_with = "from")]
    fresh: bool,
    /// Print the summary as one JSON object on the last line
    #[arg(long)]
    json: bool,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    if let Some(path) = &args.from {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let cmp = Comparison::from_runs(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        return report(&cmp, &args, &path.display().to_string());
    }
    let kind = Opponents::parse(&args.opponents)?;
    let mut settings = Settings::parse(&args.methods, &args.seeds)?;
    settings.eval_episodes = args.eval_episodes;
    settings.eval_modes = !args.no_modes;
    settings.quiet = args.quiet;
    settings.runs_file = Some(args.out.join("runs.jsonl"));
    settings.shard = args.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    settings.merge = args.merge;
    settings.fresh = args.fresh;
    let cmp: Comparison = match args.env.as_str() {
        "grid" => {
            if args.config.is_some() {
                return Err("--config holds the physics job's settings; the grid task takes none".into());
            }
            let episodes = args.episodes.unwrap_or(100_000);
            settings.env_id = format!("grid football, {kind} opponents");
            compare(
                &settings,
                |_| Ok(GridFootball::with_opponents(kind)),
                |m, seed| Ok(RunConfig::new(m, episodes, seed)),
            )?
        }
        "physics" => {
            let mut job = match &args.config {
                Some(path) => PhysicsJob::load(path)?,
                None => PhysicsJob::default(),
            };
            job.opponents = kind;
            job.episodes = args.episodes.unwrap_or(job.episodes);
            job.validate()?;
            let cfg = job.physics()?;
            let potential = job.potential(&cfg)?;
            // The job's whole configuration names the physics and the
            // shaping, which the runs' configurations do not hold.
            settings.env_id = job.to_toml();
            compare(
                &settings,
                |_| PhysicsFootball::new(cfg).map_err(|e| e.to_string()),
                |m, seed| {
                    let mut rc = job.run_config(m, seed)?;
                    rc.potential = potential.clone();
                    Ok(rc)
                },
            )?
        }
        other => return Err(format!("--env `{other}`: use `grid` or `physics`").into()),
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
    report(&cmp, &args, &format!("{}, {} opponents", args.env, kind))
}

/// Print the tables, write table.md, modes.md, summary.json, curves.svg
/// and size.svg.
fn report(cmp: &Comparison, args: &Args, title: &str) -> Result<(), Box<dyn std::error::Error>> {
    println!("{title}\n\n{}\n{}", cmp.table(), cmp.modes_table());
    cmp.write(&args.out)?;
    println!(
        "table.md, modes.md, summary.json, curves.svg and size.svg -> {}",
        args.out.display()
    );
    if args.json {
        println!("{}", cmp.json());
    }
    Ok(())
}
