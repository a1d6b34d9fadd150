//! Learn one policy on a classic port with the library's defaults and save
//! it frozen: the Rust side of the Python package's round trips (a policy
//! learned here, loaded and played in Gymnasium's own env).
//!
//! ```text
//! cargo run --release --example port_policy -- --env cartpole --method sands --seed 1 --episodes 2000 --out policy.json
//! ```

use clap::Parser;
use std::path::PathBuf;
use utree::env::Env;
use utree::split::Method;
use utree::train::{run, RunConfig};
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
    #[arg(long)]
    out: PathBuf,
}

fn learn(env: &mut dyn Env, args: &Args, budget: usize) -> Result<(), String> {
    let method = Method::parse(&args.method).map_err(|e| e.to_string())?;
    let cfg = RunConfig::new(method, args.episodes.unwrap_or(budget), args.seed);
    let (result, trained) = run(env, &cfg, |_, _| {}).map_err(|e| e.to_string())?;
    let json = trained.freeze().to_json().map_err(|e| e.to_string())?;
    std::fs::write(&args.out, json).map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
    println!(
        "{} {} seed {}: {} episodes, {} leaves -> {}",
        args.env,
        method.name(),
        args.seed,
        result.episodes,
        result.leaves,
        args.out.display()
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
