//! The main job: flat SARSA, SANDS and SMGR learn the physics football
//! (rapier2d, differential-drive robots) against one opponent kind, then a
//! comparison table, learning curves, the learned SANDS tree and one
//! rendered greedy episode.
//!
//! ```text
//! cargo run --release --example rapier_football -- [--opponents static] [--methods sarsa,sands,smgr] \
//!     [--episodes 1500] [--seed 1] [--obs both] [--out out/rapier_football] [--json]
//! ```

use clap::Parser;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use utree::env::{Env, Status};
use utree::learn::explore::EpsilonSchedule;
use utree::rng::{derive_seed, rng_from_seed};
use utree::split::Method;
use utree::train::experiment::{run, RunConfig, RunResult, Trained};
use utree::train::{Agent, EpisodeStats};
use utree_envs::grid::Opponents;
use utree_envs::physics::{
    approach_potential, play_frozen, ObsGroups, PhysicsConfig, PhysicsFootball, ReflexController, Snapshot,
    BALL_RADIUS, GOAL_DEPTH, GOAL_HALF_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_HALF,
};

#[derive(Parser, Debug, Clone)]
#[command(about = "SANDS and SMGR against flat SARSA on the rapier2d physics football")]
struct Args {
    /// static, offender or midfielder
    #[arg(long, default_value = "static")]
    opponents: String,
    /// Comma-separated methods (sarsa, sands, smgr, ks, uks, igr, uigr)
    #[arg(long, default_value = "sarsa,sands,smgr")]
    methods: String,
    /// Learning episodes per method (the default fits 3 minutes on 2 cores)
    #[arg(long, default_value_t = 1500)]
    episodes: usize,
    /// Seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Observation groups: absolute, egocentric or both
    #[arg(long, default_value = "both")]
    obs: String,
    /// Output folder
    #[arg(long, default_value = "out/rapier_football")]
    out: std::path::PathBuf,
    /// Bins per continuous feature of the flat SARSA table (3: of the 2, 3,
    /// 4 and 6 measured, the grid at which flat SARSA learned most in 8,000
    /// episodes with either observation group; a finer grid pays at longer
    /// budgets; see README)
    #[arg(long, default_value_t = 3)]
    bins: usize,
    /// Exploration rate of the first episode
    #[arg(long, default_value_t = 1.0)]
    eps_start: f64,
    /// Exploration decay per episode
    #[arg(long, default_value_t = 0.998)]
    eps_decay: f64,
    /// Exploration floor (the rate never decays below it)
    #[arg(long, default_value_t = 0.02)]
    eps_min: f64,
    /// Episodes of the frozen learned policies after training (same starts
    /// for every method), played greedily and at `--eval-eps`; 0 = none
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Exploration rate of the second frozen evaluation (random actions
    /// break the loops a deterministic memoryless policy can fall into)
    #[arg(long, default_value_t = 0.1)]
    eval_eps: f64,
    /// Learning rate of every method's SARSA update (the paper's 0.1)
    #[arg(long, default_value_t = 0.1)]
    alpha: f64,
    /// Discount per 0.1 s control step
    #[arg(long, default_value_t = 0.95)]
    gamma: f64,
    /// Potential-based shaping of the learners, `w_ball,w_goal`: phi is minus
    /// w_ball times the learner-ball distance plus w_goal times the ball-goal
    /// distance; `off` learns from the task's reward alone. Reported figures
    /// are always the task's
    #[arg(long, default_value = "off")]
    shaping: String,
    /// Wheel acceleration limit, m/s^2 (spec default 2.0)
    #[arg(long, default_value_t = 2.0)]
    accel: f64,
    /// Trace decay of SARSA(lambda) for every method (0 = the paper's one-step SARSA)
    #[arg(long, default_value_t = 0.0)]
    lambda: f64,
    /// Samples per leaf (the paper's 360; the unbiased store keeps
    /// capacity / 6 per action)
    #[arg(long, default_value_t = 360)]
    capacity: usize,
    /// Samples a leaf needs before it is evaluated (default: two thirds of
    /// the capacity)
    #[arg(long)]
    min_leaf_samples: Option<usize>,
    /// Stop splitting a tree once it has this many leaves (default: no
    /// limit); the leaves keep learning their Q-values
    #[arg(long)]
    max_leaves: Option<usize>,
    /// Samples of an action a candidate split needs on each side for that
    /// action to count (the criteria spec's default 3); larger values keep
    /// the criteria from splitting off a few lucky samples
    #[arg(long, default_value_t = 3)]
    min_side: usize,
    /// Thresholds scored per continuous feature: the first candidate at or
    /// after each of this many evenly spaced quantiles of the leaf's samples
    /// (0 = every midpoint between sample values, the spec's candidates)
    #[arg(long, default_value_t = 24)]
    max_thresholds: usize,
    /// Steps per tree sample: k-step returns with a gamma^k bootstrap
    /// (1 = the paper's one-step samples)
    #[arg(long, default_value_t = 1)]
    sample_steps: u8,
    /// Start each tree from the flat table's grid with this many bins per
    /// feature, for the criterion to refine (0 = one leaf, the paper's; not
    /// in the paper)
    #[arg(long, default_value_t = 0)]
    initial_bins: usize,
    /// Re-evaluate a full leaf only after this many new samples (1 = the
    /// spec's rule)
    #[arg(long, default_value_t = 1)]
    reevaluate_after: u32,
    /// Q-values of a split's children: `copy` (the parent's, the paper's
    /// default), `zero` or `mean` (each side's sample means of V(T) per action)
    #[arg(long, default_value = "copy")]
    child_q: String,
    /// Also observe the learner's odometry (not in the spec's observation):
    /// `--odometry` or `--odometry wheels` for the wheel speeds, `--odometry
    /// twist` for the body's speed and spin rate
    #[arg(long, num_args = 0..=1, default_missing_value = "wheels")]
    odometry: Option<String>,
    /// Split thresholds, e.g. `sands=0.01,smgr=0.2`
    #[arg(long, default_value = "")]
    thresholds: String,
    /// SANDS in its advantage form: each action's policy change is scored on
    /// its advantage over the leaf's policy on each side, so the score does
    /// not move with the level of the values (not in the paper)
    #[arg(long)]
    sands_advantage: bool,
    /// Softmax temperatures of SANDS and SMGR, e.g. `sands=0.01,smgr=0.003`
    /// (defaults: the grid's, 0.1 and 0.03)
    #[arg(long, default_value = "")]
    tau: String,
    /// A tree deeper than this also gets `<method>_tree_top.dot`: its top
    /// levels, with each deeper subtree drawn as one box
    #[arg(long, default_value_t = 4)]
    dot_depth: u32,
    /// Print one JSON object as the last line
    #[arg(long)]
    json: bool,
    /// No progress bars
    #[arg(long)]
    quiet: bool,
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

/// Parse `method=value` pairs (`flag` names the option in errors).
fn per_method(flag: &str, list: &str) -> Result<std::collections::BTreeMap<Method, f64>, String> {
    let mut out = std::collections::BTreeMap::new();
    for kv in list.split(',').filter(|x| !x.trim().is_empty()) {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("{flag} takes method=value pairs, got `{kv}`"))?;
        let v = v
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("{flag}: `{v}` is not a number"))?;
        out.insert(Method::parse(k.trim()).map_err(|e| e.to_string())?, v);
    }
    Ok(out)
}

/// The configuration of one method's run on the physics football.
fn physics_run_config(method: Method, seed: u64, args: &Args) -> Result<RunConfig, String> {
    let eps = EpsilonSchedule {
        start: args.eps_start,
        decay: args.eps_decay,
        min: args.eps_min.min(args.eps_start),
    };
    let mut cfg = RunConfig::new(method, args.episodes, seed)
        .gamma(args.gamma)
        .alpha(args.alpha)
        .lambda(args.lambda)
        .epsilon(eps);
    cfg.sarsa.bins = args.bins;
    cfg.utree.extensions.reevaluate_after = args.reevaluate_after;
    cfg.utree.extensions.initial_bins = args.initial_bins;
    cfg.sands_advantage = args.sands_advantage;
    cfg.utree.extensions.child_q = args.child_q.parse().map_err(|e: utree::Error| e.to_string())?;
    cfg.utree.capacity = args.capacity;
    cfg.utree.extensions.sample_steps = args.sample_steps;
    cfg.utree.min_leaf_samples = args.min_leaf_samples.unwrap_or(args.capacity * 2 / 3);
    cfg.utree.extensions.max_leaves = args.max_leaves;
    cfg.utree.split.min_side = args.min_side;
    // Continuous features: score quantile thresholds only (0: no cap).
    cfg.utree.split.max_thresholds = (args.max_thresholds > 0).then_some(args.max_thresholds);
    cfg.curve_every = (args.episodes / 50).max(1);
    Ok(cfg)
}

struct Outcome {
    method: Method,
    res: RunResult,
    trained: Trained,
    own_goal_rate: f64,
    /// Frozen evaluations: greedy, then at `--eval-eps`.
    eval: Option<[Eval; 2]>,
}

/// A frozen policy's figures over the evaluation episodes.
#[derive(Debug, Clone, Copy)]
struct Eval {
    goal_rate: f64,
    own_goal_rate: f64,
    mean_steps: f64,
}

impl Eval {
    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "goal_rate": self.goal_rate,
            "own_goal_rate": self.own_goal_rate,
            "mean_steps": self.mean_steps,
        })
    }
}

/// Play `episodes` episodes of a frozen policy at exploration rate
/// `epsilon`. The starts come from the seed alone, so every method and the
/// reflex controller are evaluated on the same starts.
fn evaluate(
    cfg: PhysicsConfig,
    agent: &dyn Agent,
    episodes: usize,
    epsilon: f64,
    seed: u64,
) -> Result<Eval, Box<dyn std::error::Error>> {
    let mut rng = rng_from_seed(derive_seed(seed, "evaluation"));
    let mut act_rng = rng_from_seed(derive_seed(seed, "evaluation-actions"));
    let (goals, own, steps) = play_frozen(cfg, agent, episodes, epsilon, &mut rng, &mut act_rng)?;
    let n = episodes.max(1) as f64;
    Ok(Eval {
        goal_rate: goals as f64 / n,
        own_goal_rate: own as f64 / n,
        mean_steps: steps as f64 / n,
    })
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let kind = Opponents::parse(&args.opponents)?;
    let obs = ObsGroups::parse(&args.obs)?;
    let methods: Vec<Method> = args
        .methods
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| Method::parse(s.trim()))
        .collect::<Result<_, _>>()?;
    if methods.is_empty() {
        return Err("--methods lists no method".into());
    }
    if !(0.0..=1.0).contains(&args.eval_eps) {
        return Err(format!("--eval-eps takes a rate in [0, 1], got {}", args.eval_eps).into());
    }
    let thresholds = per_method("--thresholds", &args.thresholds)?;
    let taus = per_method("--tau", &args.tau)?;
    let mut cfg = PhysicsConfig::new(kind).obs(obs);
    match args.odometry.as_deref() {
        None => {}
        Some("wheels") => cfg = cfg.odometry(true),
        Some("twist") => cfg = cfg.twist_odometry(),
        Some(o) => return Err(format!("--odometry takes `wheels` or `twist`, got `{o}`").into()),
    }
    cfg.drive.max_accel = args.accel;
    cfg.validate()?;
    let potential = match args.shaping.trim() {
        "off" | "none" | "" => None,
        w => {
            let (a, b) = w
                .split_once(',')
                .ok_or_else(|| format!("--shaping takes `w_ball,w_goal` (e.g. 0.5,1) or `off`, got `{w}`"))?;
            let num = |x: &str| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("--shaping: `{x}` is not a number"))
            };
            Some(approach_potential(
                &utree_envs::physics::physics_spec(&cfg),
                num(a)?,
                num(b)?,
            )?)
        }
    };
    std::fs::create_dir_all(&args.out).map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let mp = MultiProgress::new();
    if args.quiet {
        mp.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let style =
        ProgressStyle::with_template("{prefix:>6} [{bar:30}] {pos}/{len} episodes ({elapsed}, eta {eta}) {msg}")
            .unwrap()
            .progress_chars("=> ");
    let t0 = Instant::now();
    let outcomes: Vec<Outcome> = methods
        .par_iter()
        .map(|&method| -> Result<Outcome, String> {
            let pb = mp.add(ProgressBar::new(args.episodes as u64));
            pb.set_style(style.clone());
            pb.set_prefix(method.name().to_uppercase());
            let mut env = PhysicsFootball::new(cfg).map_err(|e| e.to_string())?;
            let seed = derive_seed(args.seed, method.name());
            let mut rc = physics_run_config(method, seed, &args)?;
            rc.threshold = thresholds.get(&method).copied();
            rc.tau = taus.get(&method).copied();
            rc.potential = potential.clone();
            let last_from = args.episodes - (args.episodes / 10).max(1);
            let (mut goals, mut own, mut n) = (0usize, 0usize, 0usize);
            let mut recent = (0u64, 0u64);
            let (res, trained) = run(&mut env, &rc, |ep, st: &EpisodeStats| {
                recent.0 += st.length as u64;
                recent.1 += (st.status == Status::Terminated && st.last_reward > 0.0) as u64;
                if ep >= last_from {
                    n += 1;
                    goals += (st.status == Status::Terminated && st.last_reward > 0.0) as usize;
                    own += (st.status == Status::Terminated && st.last_reward < 0.0) as usize;
                }
                if (ep + 1) % 50 == 0 {
                    pb.set_position(ep as u64 + 1);
                    pb.set_message(format!(
                        "{:.0} steps, {:.0}% goals",
                        recent.0 as f64 / 50.0,
                        recent.1 as f64 * 2.0
                    ));
                    recent = (0, 0);
                }
            })
            .map_err(|e| e.to_string())?;
            let eval = if args.eval_episodes > 0 {
                pb.set_message("frozen evaluation");
                let ev =
                    |eps| evaluate(cfg, trained.agent(), args.eval_episodes, eps, args.seed).map_err(|e| e.to_string());
                Some([ev(0.0)?, ev(args.eval_eps)?])
            } else {
                None
            };
            pb.finish_with_message(format!(
                "{:.1} steps, {:.1}% goals",
                res.mean_length_last,
                100.0 * goals as f64 / n as f64
            ));
            Ok(Outcome {
                method,
                own_goal_rate: own as f64 / n.max(1) as f64,
                res,
                trained,
                eval,
            })
        })
        .collect::<Result<_, _>>()?;
    let wall = t0.elapsed().as_secs_f64();

    // Comparison table.
    let mut table = format!(
        "physics football, {kind} opponents, {} observation, {} episodes per method, seed {}\n\n",
        args.obs, args.episodes, args.seed
    );
    let _ = writeln!(
        table,
        "| method | goal rate | own-goal rate | mean control steps | frozen: greedy goal rate | frozen: goal rate at eps {} | leaves / table cells | wall time |\n|---|---|---|---|---|---|---|---|",
        args.eval_eps
    );
    let ev = |e: &Option<[Eval; 2]>, i: usize| e.map_or("-".to_string(), |e| format!("{:.3}", e[i].goal_rate));
    for o in &outcomes {
        let size = match &o.trained {
            Trained::Sarsa(s) => format!("{} visited cells", s.visited()),
            _ => format!("{} leaves", o.res.leaves),
        };
        let _ = writeln!(
            table,
            "| {} | {:.3} | {:.3} | {:.1} | {} | {} | {size} | {:.1} s |",
            o.method.name().to_uppercase(),
            o.res.success_rate_last,
            o.own_goal_rate,
            o.res.mean_length_last,
            ev(&o.eval, 0),
            ev(&o.eval, 1),
            o.res.wall_s
        );
    }
    // Reference: a hand-written reflex controller on the same task and the
    // same evaluation starts.
    let reflex = match ReflexController::new(&cfg) {
        Ok(c) => {
            let n = if args.eval_episodes > 0 {
                args.eval_episodes
            } else {
                100
            };
            Some([
                evaluate(cfg, &c, n, 0.0, args.seed)?,
                evaluate(cfg, &c, n, args.eval_eps, args.seed)?,
            ])
        }
        Err(_) => None,
    };
    if reflex.is_some() {
        let _ = writeln!(
            table,
            "| reflex controller (hand-written reference, no learning) | - | - | - | {} | {} | - | - |",
            ev(&reflex, 0),
            ev(&reflex, 1)
        );
    }
    let _ = writeln!(
        table,
        "\n(goal rate, own-goal rate and steps over the last 10% of the learning episodes; frozen: the final policies \
         over {} further episodes with the same starts for every method, greedy and with a random action at rate {}; \
         {wall:.1} s in all)",
        args.eval_episodes, args.eval_eps
    );
    println!("{table}");
    std::fs::write(args.out.join("table.md"), &table)?;
    curves(&outcomes, &args.out.join("curves.svg"))?;

    // The learned SANDS tree (or the first tree method's).
    let spec = PhysicsFootball::new(cfg)?.spec().clone();
    let tree_outcome = outcomes
        .iter()
        .find(|o| o.method == Method::Sands)
        .or_else(|| outcomes.iter().find(|o| !matches!(o.trained, Trained::Sarsa(_))));
    if let Some(o) = tree_outcome {
        let top_depth = (o.res.depth > args.dot_depth).then_some(args.dot_depth);
        let TreeFiles {
            dot,
            top,
            rules,
            counts,
            gaps,
        } = match &o.trained {
            Trained::Biased(t) => tree_files(t.tree(), t.learned_split_counts(), top_depth),
            Trained::Unbiased(t) => tree_files(t.tree(), t.learned_split_counts(), top_depth),
            Trained::Sarsa(_) => unreachable!(),
        };
        let name = o.method.name();
        std::fs::write(args.out.join(format!("{name}_tree.dot")), dot)?;
        if let Some(top) = top {
            std::fs::write(args.out.join(format!("{name}_tree_top.dot")), top)?;
        }
        std::fs::write(args.out.join(format!("{name}_rules.txt")), rules)?;
        let mut used: Vec<(usize, &str)> = counts
            .iter()
            .zip(&spec.features)
            .filter(|(c, _)| **c > 0)
            .map(|(c, f)| (*c, f.name.as_str()))
            .collect();
        used.sort_by_key(|u| std::cmp::Reverse(u.0));
        println!(
            "{} splits per feature: {}",
            name.to_uppercase(),
            used.iter()
                .map(|(c, n)| format!("{n} {c}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        println!(
            "{} Q-values over {} leaves: action gap (best minus second best) median {:.4}, \
             90th percentile {:.4}; greedy Q from {:.3} to {:.3}",
            name.to_uppercase(),
            o.res.leaves,
            gaps.0,
            gaps.1,
            gaps.2,
            gaps.3
        );
        // One greedy episode of the learned policy, rendered.
        let frames = greedy_episode(cfg, o.trained.agent(), args.seed)?;
        std::fs::write(args.out.join("episode.svg"), render_episode(&frames, kind))?;
        println!(
            "greedy {} episode: {} control steps -> {}",
            name.to_uppercase(),
            frames.len() - 1,
            args.out.join("episode.svg").display()
        );
    }
    println!(
        "wrote {} (table.md, curves.svg, *_tree.dot, *_rules.txt, episode.svg)",
        args.out.display()
    );
    if args.json {
        let mut per = serde_json::Map::new();
        for o in &outcomes {
            let (process, counts, grid_splits) = match &o.trained {
                Trained::Biased(t) => (Some(t.process_stats()), t.learned_split_counts(), t.grid_splits()),
                Trained::Unbiased(t) => (Some(t.process_stats()), t.learned_split_counts(), t.grid_splits()),
                Trained::Sarsa(_) => (None, Vec::new(), 0),
            };
            // The learned splits per feature (not the starting grid's).
            let splits: serde_json::Map<String, serde_json::Value> = counts
                .iter()
                .zip(&spec.features)
                .filter(|(c, _)| **c > 0)
                .map(|(c, f)| (f.name.clone(), (*c).into()))
                .collect();
            let mut m = serde_json::json!({
                "goal_rate": o.res.success_rate_last,
                "own_goal_rate": o.own_goal_rate,
                "mean_steps": o.res.mean_length_last,
                "leaves": o.res.leaves,
                "wall_s": o.res.wall_s,
                "greedy": o.eval.map(|e| e[0].json()),
                "explore": o.eval.map(|e| e[1].json()),
                "process": process,
            });
            if process.is_some() {
                m["splits"] = splits.into();
            }
            if grid_splits > 0 {
                m["grid_splits"] = grid_splits.into();
            }
            per.insert(o.method.name().into(), m);
        }
        println!(
            "{}",
            serde_json::json!({
                "opponents": kind.name(),
                "obs": args.obs,
                "episodes": args.episodes,
                "seed": args.seed,
                "methods": per,
                "eval_episodes": args.eval_episodes,
                "eval_eps": args.eval_eps,
                "reflex": reflex.map(|e| serde_json::json!({
                    "greedy": e[0].json(), "explore": e[1].json(),
                })),
                "wall_s": wall,
                "argv": std::env::args().skip(1).collect::<Vec<_>>(),
            })
        );
    }
    Ok(())
}

/// What the example writes and prints about a learned tree.
struct TreeFiles {
    dot: String,
    /// The top levels only, when the tree is deeper than `--dot-depth`.
    top: Option<String>,
    rules: String,
    counts: Vec<usize>,
    gaps: (f64, f64, f64, f64),
}

/// `counts`: the learned splits per feature (without a starting grid's).
fn tree_files<S: utree::tree::store::SampleStore>(
    tree: &utree::tree::Tree<S>,
    counts: Vec<usize>,
    top_depth: Option<u32>,
) -> TreeFiles {
    TreeFiles {
        dot: utree::tree::export::to_dot(tree),
        top: top_depth.map(|d| utree::tree::export::to_dot_top(tree, d)),
        rules: utree::tree::export::to_rules(tree),
        counts,
        gaps: q_summary(tree),
    }
}

/// The learned Q-values of a tree: median and 90th percentile over the
/// leaves of the action gap (best minus second-best Q), and the range of the
/// leaves' greedy Q.
fn q_summary<S: utree::tree::store::SampleStore>(tree: &utree::tree::Tree<S>) -> (f64, f64, f64, f64) {
    let mut gaps = Vec::with_capacity(tree.n_leaves());
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in 0..tree.n_leaves() {
        let mut q = tree.q(l as utree::tree::LeafId).to_vec();
        q.sort_by(|a, b| b.total_cmp(a));
        gaps.push(q[0] - q.get(1).copied().unwrap_or(q[0]));
        lo = lo.min(q[0]);
        hi = hi.max(q[0]);
    }
    gaps.sort_by(f64::total_cmp);
    let at = |p: f64| gaps[((gaps.len() - 1) as f64 * p).round() as usize];
    (at(0.5), at(0.9), lo, hi)
}

/// Play one greedy episode (no exploration, no learning) and record frames.
fn greedy_episode(
    cfg: PhysicsConfig,
    agent: &dyn Agent,
    seed: u64,
) -> Result<Vec<Snapshot>, Box<dyn std::error::Error>> {
    let mut env = PhysicsFootball::new(cfg)?;
    let mut rng = rng_from_seed(derive_seed(seed, "render"));
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    let mut frames = vec![env.snapshot()];
    loop {
        let a = agent.greedy_action(&obs);
        obs.clear();
        let s = env.step(a, &mut rng, &mut obs);
        frames.push(env.snapshot());
        if s.status.is_done() {
            return Ok(frames);
        }
    }
}

/// An animated SVG of an episode: field, goals, robots, ball (SMIL).
fn render_episode(frames: &[Snapshot], kind: Opponents) -> String {
    let scale = 400.0;
    let (w, h) = (
        2.0 * (HALF_LENGTH + GOAL_DEPTH + 0.05) * scale,
        2.0 * (HALF_WIDTH + 0.05) * scale,
    );
    let px = |x: f64| (x + HALF_LENGTH + GOAL_DEPTH + 0.05) * scale;
    let py = |y: f64| (HALF_WIDTH + 0.05 - y) * scale;
    let dur = frames.len() as f64 * 0.1;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{:.0}" viewBox="0 0 {w:.0} {:.0}">"##,
        h + 30.0,
        h + 30.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#2e7d32"/>"##);
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="white" stroke-width="3"/>"##,
        px(-HALF_LENGTH),
        py(HALF_WIDTH),
        2.0 * HALF_LENGTH * scale,
        2.0 * HALF_WIDTH * scale
    );
    for (x0, col) in [(-HALF_LENGTH - GOAL_DEPTH, "#ffeb3b"), (HALF_LENGTH, "#ef9a9a")] {
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{col}" stroke="white" stroke-width="2"/>"##,
            px(x0),
            py(GOAL_HALF_WIDTH),
            GOAL_DEPTH * scale,
            2.0 * GOAL_HALF_WIDTH * scale
        );
    }
    let _ = writeln!(
        s,
        r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="white" stroke-width="2"/>"##,
        px(0.0),
        py(HALF_WIDTH),
        px(0.0),
        py(-HALF_WIDTH)
    );
    let keys = |f: &dyn Fn(&Snapshot) -> String| frames.iter().map(f).collect::<Vec<_>>().join(";");
    // Trails, so that a still picture (a viewer without SMIL) shows the episode.
    let trail = |f: &dyn Fn(&Snapshot) -> (f64, f64)| {
        frames
            .iter()
            .map(|fr| {
                let (x, y) = f(fr);
                format!("{:.1},{:.1}", px(x), py(y))
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="#90caf9" stroke-width="2" opacity="0.8"/>"##,
        trail(&|f: &Snapshot| (f.robots[0].0, f.robots[0].1))
    );
    let _ = writeln!(
        s,
        r##"<polyline points="{}" fill="none" stroke="orange" stroke-width="2" stroke-dasharray="6 4" opacity="0.9"/>"##,
        trail(&|f: &Snapshot| f.ball)
    );
    let side = 2.0 * ROBOT_HALF * scale;
    for (i, col) in [(0usize, "#1565c0"), (1, "#c62828"), (2, "#c62828")] {
        let tr = keys(&|f: &Snapshot| {
            let (x, y, _) = f.robots[i];
            format!("{:.1},{:.1}", px(x), py(y))
        });
        let rot = keys(&|f: &Snapshot| format!("{:.1}", -f.robots[i].2.to_degrees()));
        let (x0, y0, h0) = frames.last().map(|f| f.robots[i]).unwrap_or_default();
        let _ = writeln!(
            s,
            r##"<g transform="translate({:.1},{:.1})"><animateTransform attributeName="transform" type="translate" values="{tr}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><g transform="rotate({:.1})"><animateTransform attributeName="transform" type="rotate" values="{rot}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><rect x="{:.1}" y="{:.1}" width="{side:.1}" height="{side:.1}" fill="{col}" stroke="black"/><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="white"/></g></g>"##,
            px(x0),
            py(y0),
            -h0.to_degrees(),
            -side / 2.0,
            -side / 2.0,
            side / 2.0 - 4.0,
            -side / 4.0,
            4.0,
            side / 2.0
        );
    }
    let bx = keys(&|f: &Snapshot| format!("{:.1}", px(f.ball.0)));
    let by = keys(&|f: &Snapshot| format!("{:.1}", py(f.ball.1)));
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="orange" stroke="black"><animate attributeName="cx" values="{bx}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/><animate attributeName="cy" values="{by}" dur="{dur:.1}s" repeatCount="indefinite" calcMode="discrete"/></circle>"##,
        frames.last().map(|f| px(f.ball.0)).unwrap_or(0.0),
        frames.last().map(|f| py(f.ball.1)).unwrap_or(0.0),
        BALL_RADIUS * scale * 1.3
    );
    let _ = writeln!(
        s,
        r##"<text x="10" y="{:.0}" fill="white" font-family="sans-serif" font-size="16">greedy episode vs {kind} opponents: {} steps of 0.1 s; learner blue, ball orange (trails), target goal yellow</text>"##,
        h + 22.0,
        frames.len() - 1
    );
    s.push_str("</svg>\n");
    s
}

/// Learning curves: goal rate, control steps per episode and leaves, per block.
fn curves(outcomes: &[Outcome], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (1500, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    let every = outcomes.first().map(|o| o.res.curve_every).unwrap_or(1) as f64;
    let n = outcomes.iter().map(|o| o.res.length_curve.len()).max().unwrap_or(1) as f64;
    let along = |ys: &[f64]| -> Vec<(f64, f64)> {
        ys.iter()
            .enumerate()
            .map(|(i, &y)| ((i + 1) as f64 * every, y))
            .collect()
    };
    let per_method = |curve: fn(&RunResult) -> &[f64]| -> Vec<_> {
        outcomes.iter().map(|o| (o.method, along(curve(&o.res)))).collect()
    };
    let steps = per_method(|r| &r.length_curve);
    let goals = per_method(|r| &r.success_curve);
    let leaves: Vec<_> = outcomes
        .iter()
        .filter(|o| o.method != Method::Sarsa)
        .map(|o| {
            let ls: Vec<f64> = o.res.leaves_curve.iter().map(|&l| l as f64).collect();
            (o.method, along(&ls))
        })
        .collect();
    let lmax = leaves.iter().flat_map(|l| l.1.iter().map(|p| p.1)).fold(10.0, f64::max) * 1.1;
    let x = n * every;
    line_panel(
        &panels[0],
        "goal rate (learning episodes)",
        "goals per episode (block)",
        (x, 1.0),
        &goals,
    )?;
    line_panel(
        &panels[1],
        "control steps per episode",
        "steps (block mean)",
        (x, 620.0),
        &steps,
    )?;
    line_panel(&panels[2], "leaves (trees) over episodes", "leaves", (x, lmax), &leaves)?;
    root.present()?;
    Ok(())
}

/// One panel of lines, one per method, on linear axes from 0 to `max`.
fn line_panel(
    area: &plotters::drawing::DrawingArea<plotters::prelude::SVGBackend, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    max: (f64, f64),
    lines: &[(Method, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let colors = [&BLACK, &RED, &MAGENTA, &BLUE, &CYAN, &GREEN, &RGBColor(230, 140, 0)];
    let mut c = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..max.0, 0f64..max.1)?;
    c.configure_mesh().x_desc("episode").y_desc(y_desc).draw()?;
    for (m, pts) in lines {
        let col = colors[Method::ALL.iter().position(|x| x == m).unwrap_or(0) % colors.len()];
        c.draw_series(LineSeries::new(pts.iter().copied(), col))?
            .label(m.name().to_uppercase())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
