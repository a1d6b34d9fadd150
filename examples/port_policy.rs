//! Learn one policy on a classic port with the library's defaults and save
//! it frozen, or load one made elsewhere for the port's spec
//! (`FrozenTree::load_for` / `FrozenTable::load_for`) and play it: the Rust
//! side of the Python package's round trips (a policy learned here played
//! in Gymnasium's own env, and one learned in Python played here).
//!
//! ```text
//! cargo run --release --example port_policy -- --env cartpole --method sands --seed 1 --episodes 2000 --out policy.json
//! cargo run --release --example port_policy -- --env cartpole --load policy.json   # mean greedy return, 100 episodes
//! ```

use clap::Parser;
use std::path::{Path, PathBuf};
use utree::env::Env;
use utree::policy::{peek, FileKind, Frozen, FrozenTable, FrozenTree};
use utree::rng::run_rngs;
use utree::split::Method;
use utree::train::{evaluate, run, RunConfig};
use utree_envs::classic::{Acrobot, CartPole, CliffWalking, FrozenLake, MountainCar};

#[derive(Parser, Debug)]
#[command(about = "Learn a policy on a classic port and save it frozen")]
struct Args {
    /// cartpole, mountaincar, acrobot, cliffwalking or frozenlake
    #[arg(long)]
    env: String,
    /// Method (sarsa, sands, smgr, ...)
    #[arg(long, default_value = "sands")]
    method: String,
    /// Seed of the run
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Episodes (the suite's budget of the task: 2,000 for cartpole and
    /// acrobot, 5,000 for mountaincar, 10,000 otherwise)
    #[arg(long)]
    episodes: Option<usize>,
    /// Where to write the frozen policy (JSON)
    #[arg(long, required_unless_present = "load")]
    out: Option<PathBuf>,
    /// Load this policy for the port's spec instead of learning one, and
    /// print its mean greedy return over 100 episodes (starts from --seed)
    #[arg(long, conflicts_with = "out")]
    load: Option<PathBuf>,
}

/// Load `path` for `env`'s spec and play it greedily.
fn play(env: &mut dyn Env, path: &Path, seed: u64) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let policy = match peek(&text).map_err(|e| e.to_string())?.kind {
        FileKind::FrozenTable => Frozen::Table(FrozenTable::load_for(&text, env.spec()).map_err(|e| e.to_string())?),
        _ => Frozen::Tree(FrozenTree::load_for(&text, env.spec()).map_err(|e| e.to_string())?),
    };
    let (mut env_rng, mut act_rng) = run_rngs(seed);
    let e = evaluate(env, &policy, 100, 0.0, &mut env_rng, &mut act_rng, 10_000).map_err(|e| e.to_string())?;
    println!("{}", e.mean_return());
    Ok(())
}

fn learn(env: &mut dyn Env, args: &Args, budget: usize) -> Result<(), String> {
    if let Some(path) = &args.load {
        return play(env, path, args.seed);
    }
    let out = args.out.as_ref().ok_or("give --out FILE (or --load FILE)")?;
    let method = Method::parse(&args.method).map_err(|e| e.to_string())?;
    let cfg = RunConfig::new(method, args.episodes.unwrap_or(budget), args.seed);
    let (result, trained) = run(env, &cfg, |_, _| {}).map_err(|e| e.to_string())?;
    let json = trained.freeze().to_json().map_err(|e| e.to_string())?;
    std::fs::write(out, json).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    println!(
        "{} {} seed {}: {} episodes, {} leaves -> {}",
        args.env,
        method.name(),
        args.seed,
        result.episodes,
        result.leaves,
        out.display()
    );
    Ok(())
}

fn main() {
    let args = Args::parse();
    let out = match args.env.as_str() {
        "cartpole" => learn(&mut CartPole::new(), &args, 2_000),
        "acrobot" => learn(&mut Acrobot::new(), &args, 2_000),
        "mountaincar" => learn(&mut MountainCar::new(), &args, 5_000),
        "cliffwalking" => learn(&mut CliffWalking::new(), &args, 10_000),
        "frozenlake" => learn(&mut FrozenLake::new(), &args, 10_000),
        other => Err(format!(
            "unknown env `{other}`: use cartpole, mountaincar, acrobot, cliffwalking or frozenlake"
        )),
    };
    if let Err(e) = out {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
