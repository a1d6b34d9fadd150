//! Speed of flat SARSA trained one run at a time and in lockstep batches
//! (`utree::train::train_lockstep`): nanoseconds per environment step for
//! each batch size, on one core. The runs are those of `reproduce` (same
//! seeds), so every batch gives the same moves as the runs alone; the
//! example checks it.
//!
//! `cargo run --release --example lockstep -- --opponents midfielder --episodes 3000`

use clap::Parser;
use std::time::Instant;
use utree::learn::Sarsa;
use utree::rng::derive_seed;
use utree::split::Method;
use utree::train::train_lockstep;
use utree::train::RunConfig;
use utree_envs::grid::{GridConfig, GridFootball, Opponents};

#[derive(Parser, Debug)]
#[command(
    about = "Flat SARSA: nanoseconds per step, alone and in lockstep batches",
    allow_negative_numbers = true
)]
struct Args {
    /// Opponent kind (the midfielder's table is 144 MB: a miss per step)
    #[arg(long, default_value = "midfielder")]
    opponents: String,
    /// Episodes per run
    #[arg(long, default_value_t = 3000)]
    episodes: usize,
    /// Comma-separated batch sizes
    #[arg(long, default_value = "1,2,4,6,8")]
    batches: String,
    /// Base seed (as `reproduce`'s)
    #[arg(long, default_value_t = 2006)]
    seed: u64,
    /// One JSON object per batch size as the last line
    #[arg(long)]
    json: bool,
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let kind = Opponents::parse(&args.opponents)?;
    let sizes: Vec<usize> = args
        .batches
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<usize>()
                .ok()
                .filter(|&k| k > 0)
                .ok_or_else(|| format!("batch size `{s}`: use positive integers, e.g. 1,2,4"))
        })
        .collect::<Result<_, _>>()?;
    let cfg = RunConfig::new(Method::Sarsa, args.episodes, 0);
    let mut alone: Vec<f64> = Vec::new();
    let mut rows = Vec::new();
    println!("| runs in lockstep | ns per step | steps | s |");
    println!("|---|---|---|---|");
    for &k in &sizes {
        let seeds: Vec<u64> = (0..k)
            .map(|r| derive_seed(args.seed, &format!("{}/{kind}/{r}", Method::Sarsa)))
            .collect();
        let mut envs: Vec<GridFootball> = (0..k)
            .map(|_| GridFootball::new(GridConfig::new(kind)))
            .collect::<Result<_, _>>()?;
        let spec = utree::env::Env::spec(&envs[0]).clone();
        let mut agents: Vec<Sarsa> = (0..k)
            .map(|_| Sarsa::new(&spec, cfg.sarsa.clone().check()?))
            .collect::<Result<_, _>>()?;
        let t = Instant::now();
        let logs = train_lockstep(&mut envs, &mut agents, args.episodes, &seeds, 1000, |_, _, _, _| true)?;
        let dt = t.elapsed().as_secs_f64();
        let steps: u64 = logs.iter().flat_map(|l| &l.lengths).map(|&m| m as u64).sum();
        let moves: Vec<f64> = logs.iter().map(|l| l.mean_length_last(0.1)).collect();
        // Run r is the same run whatever the batch: its figure must agree.
        for (r, &m) in moves.iter().enumerate() {
            match alone.get(r) {
                Some(&a) if a.to_bits() != m.to_bits() => {
                    return Err(format!("run {r}: {m} moves in a batch of {k}, {a} before").into())
                }
                Some(_) => {}
                None => alone.push(m),
            }
        }
        let ns = dt / steps as f64 * 1e9;
        println!("| {k} | {ns:.1} | {steps} | {dt:.2} |");
        rows.push(serde_json::json!({"runs": k, "ns_per_step": ns, "steps": steps, "wall_s": dt}));
    }
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "opponents": kind.to_string(), "episodes": args.episodes, "batches": rows })
        );
    }
    Ok(())
}
