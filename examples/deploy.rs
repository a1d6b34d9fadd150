//! Deploy a learned policy: load one against the robot's own spec and drive
//! the physics robot in its control loop with the loaded policy alone,
//! printing the goal rate it drove and how the episodes ended (the loops
//! among the time-outs, `utree_lab::loops`). By default it drives the default job's
//! SANDS policy (`out/rapier_football/sands_policy.json`, written by
//! `cargo run --release --example rapier_football`) when that file exists;
//! `--load FILE` drives another. Without a saved policy, or with `--train`,
//! it trains a tree (SANDS by default) on the default job's settings,
//! freezes it, saves the frozen policy and the learner's checkpoint, loads
//! the frozen file back and drives with it, checking every action against
//! the learner's greedy action (a short run scores few goals: the default
//! job's 20,000 episodes are what score).
//!
//! ```sh
//! cargo run --release --example deploy
//! cargo run --release --example deploy -- --load out/rapier_football/sands_policy.json
//! cargo run --release -p utree-cli -- inspect out/deploy/policy.json
//! ```

use clap::Parser;
use std::path::{Path, PathBuf};
use utree::policy::{spec_difference, Frozen, Policy};
use utree::prelude::*;
use utree::split::Method;
use utree::train::run;
use utree_envs::physics::PhysicsFootball;
use utree_lab::config::PhysicsJob;
use utree_lab::loops::{Endings, Recent};

#[derive(Parser)]
#[command(
    about = "Train, freeze, save, reload and drive the physics robot with the loaded policy",
    allow_negative_numbers = true
)]
struct Args {
    /// The physics job's TOML configuration (default: the default job).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The tree method learned (`sands`, `smgr`, ...).
    #[arg(long, default_value = "sands")]
    method: String,
    /// Learning episodes before the policy is frozen.
    #[arg(long, default_value_t = 300)]
    episodes: usize,
    /// Seed of the learning run and of the robot's starts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Episodes driven by the loaded policy.
    #[arg(long, default_value_t = 50)]
    drive: usize,
    /// Drive this saved policy instead of learning one (frozen policy or
    /// checkpoint, made for the default job's observation; default: the
    /// default job's SANDS policy when it exists).
    #[arg(long, conflicts_with = "train")]
    load: Option<PathBuf>,
    /// Train a policy even when the default job's saved policy exists.
    #[arg(long)]
    train: bool,
    /// Output folder (policy.json, checkpoint.json).
    #[arg(long, default_value = "out/deploy")]
    out: PathBuf,
    /// Print one JSON object on the last line.
    #[arg(long)]
    json: bool,
}

/// Load a saved policy (any kind) and check it against the robot's spec.
fn load(path: &Path, spec: &EnvSpec) -> Result<Frozen, Box<dyn std::error::Error>> {
    let policy = Frozen::from_any_json(&std::fs::read_to_string(path)?)?;
    match spec_difference(policy.spec(), spec) {
        Some(d) => Err(format!("{} does not fit the robot: {d}", path.display()).into()),
        None => Ok(policy),
    }
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;

    let job = match &args.config {
        Some(path) => PhysicsJob::load(path)?,
        None => PhysicsJob::default(),
    };
    let cfg = job.physics()?;
    let mut robot = PhysicsFootball::new(cfg)?;
    let main_job_policy = PathBuf::from("out/rapier_football/sands_policy.json");
    let load_path = match &args.load {
        Some(p) => Some(p.clone()),
        None if !args.train && main_job_policy.exists() => {
            println!("driving the default job's saved policy {}", main_job_policy.display());
            Some(main_job_policy)
        }
        None => None,
    };
    let (learned, policy) = match &load_path {
        // A policy saved elsewhere: load it against the robot's spec.
        Some(path) => (None, load(path, robot.spec())?),
        None => {
            // 1. Learn (on the shaped reward of the default job).
            let mut rc = job.run_config(Method::parse(&args.method)?, args.seed)?;
            rc.episodes = args.episodes;
            rc.potential = job.potential(&cfg)?;
            let (result, trained) = run(&mut PhysicsFootball::new(cfg)?, &rc, |_, _| {})?;
            // 2. Freeze and save: the policy to ship, the checkpoint to resume from.
            let (policy_path, ckpt_path) = (args.out.join("policy.json"), args.out.join("checkpoint.json"));
            let sizes = (trained.freeze().to_json()?, trained.to_json()?);
            std::fs::write(&policy_path, &sizes.0)?;
            std::fs::write(&ckpt_path, &sizes.1)?;
            println!(
                "learned {} episodes: {} leaves, goal rate {:.3} in the last 10%; saved {} ({} bytes, frozen) and {} ({} bytes, checkpoint)",
                args.episodes,
                result.leaves,
                result.success_rate_last,
                policy_path.display(),
                sizes.0.len(),
                ckpt_path.display(),
                sizes.1.len()
            );
            // 3. On the robot: load the policy against the robot's own spec.
            let policy = load(&policy_path, robot.spec())?;
            (Some((trained, sizes.0.len(), sizes.1.len())), policy)
        }
    };

    // 4. The control loop: observe, act, step; the loaded policy alone decides.
    let mut rng = rng_from_seed(args.seed);
    //    Each episode's last steps are kept to sort it by how it ends: a
    //    time-out whose observation repeats is a loop the policy cannot leave.
    let (mut obs, mut next) = (Vec::new(), Vec::new());
    let (mut observations, mut agree) = (0u64, 0u64);
    let (mut recent, mut ends) = (Recent::default(), Endings::default());
    for _ in 0..args.drive {
        obs.clear();
        recent.clear();
        robot.reset(&mut rng, &mut obs);
        loop {
            let action = policy.act(&obs)?;
            observations += 1;
            if let Some((trained, ..)) = &learned {
                agree += u64::from(action == trained.agent().greedy_action(&obs));
            }
            next.clear();
            let step = robot.step(action, &mut rng, &mut next);
            recent.push(&obs, action);
            if step.status.is_done() {
                ends.end(Some(&step), &recent, &next);
                break;
            }
            std::mem::swap(&mut obs, &mut next);
        }
    }
    let goals = ends.successes;
    let agree = learned.as_ref().map(|_| agree as f64 / observations.max(1) as f64);
    println!(
        "drove {} episodes with the loaded policy: {goals} goals (goal rate {:.3}), {observations} observations{}",
        args.drive,
        goals as f64 / args.drive.max(1) as f64,
        agree.map_or(String::new(), |a| format!(
            ", the learner's greedy action agreed on {:.1}% of them",
            100.0 * a
        ))
    );
    println!(
        "their endings: {} goals, {} terminated otherwise, {} time-outs, {} of them in a loop ({})",
        ends.successes,
        ends.failures,
        ends.time_outs,
        ends.looped(),
        ends.describe(&robot.spec().actions, 3)
    );
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "observations": observations,
                "agree": agree,
                "goals": goals,
                "time_outs": ends.time_outs,
                "loops": ends.looped(),
                "episodes": args.drive,
                "frozen_bytes": learned.as_ref().map(|l| l.1),
                "checkpoint_bytes": learned.as_ref().map(|l| l.2),
            })
        );
    }
    Ok(())
}
