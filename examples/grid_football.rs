//! Train one method on the paper's grid football and print a summary. The
//! task is described in `docs/rules/grid-football.md`; the whole
//! reproduction is the lab's `reproduce` binary.
//!
//! ```text
//! cargo run --release --example grid_football -- --opponents midfielder --method sands \
//!     --episodes 100000 --seed 1 [--threshold X] [--tau T] [--json]
//! ```

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use utree::learn::EpsilonSchedule;
use utree::split::Method;
use utree::train::{run, RunConfig, Trained};
use utree::tree::export;
use utree_envs::grid::{GridConfig, GridFootball, Opponents};
use utree_lab::grid::{exact_greedy_moves, grid_mdp};

#[derive(Parser, Debug)]
#[command(about = "U-Tree / SARSA on the paper's grid football", allow_negative_numbers = true)]
struct Args {
    /// static, offender or midfielder
    #[arg(long, default_value = "midfielder", value_parser = |s: &str| Opponents::parse(s))]
    opponents: Opponents,
    /// sarsa, ks, uks, igr, uigr, smgr or sands
    #[arg(long, default_value = "sands", value_parser = |s: &str| Method::parse(s))]
    method: Method,
    /// Learning episodes (paper: 100000)
    #[arg(long, default_value_t = 100_000)]
    episodes: usize,
    /// Seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Split threshold (default: the method's tuned value)
    #[arg(long)]
    threshold: Option<f64>,
    /// Softmax temperature of SANDS/SMGR (default: tuned value)
    #[arg(long)]
    tau: Option<f64>,
    /// SANDS in its advantage form (not in the paper)
    #[arg(long)]
    sands_advantage: bool,
    /// Minimum samples before a leaf is evaluated (default 240)
    #[arg(long)]
    min_leaf_samples: Option<usize>,
    /// Trace decay of SARSA(lambda) (default 0: the paper's one-step SARSA)
    #[arg(long, default_value_t = 0.0)]
    lambda: f64,
    /// Re-evaluate a full leaf only after this many new samples (1: the paper's rule)
    #[arg(long, default_value_t = 1)]
    reevaluate_after: u32,
    /// Q-values of a split's children: `copy` (the paper's), `zero` or `mean`
    #[arg(long, default_value = "copy")]
    child_q: utree::tree::ChildQ,
    /// Episodes a slowly filling leaf waits before it is evaluated on what
    /// it holds (default: a quarter of the episodes; 0: wait for
    /// `min_leaf_samples`, the paper's rule)
    #[arg(long)]
    patience: Option<u64>,
    /// Exploration `start,decay,min` (default the paper's 0.2,0.99999,0)
    #[arg(long, default_value = "0.2,0.99999,0", value_parser = epsilon)]
    epsilon: EpsilonSchedule,
    /// Write the learned tree as Graphviz DOT to this file
    #[arg(long)]
    dot: Option<std::path::PathBuf>,
    /// Save the final greedy policy, frozen, to this file (read it with
    /// the `utree` command or `Frozen::from_any_json`)
    #[arg(long)]
    save: Option<std::path::PathBuf>,
    /// Also compute the exact expected moves of the final greedy policy
    /// (`greedy_moves`, through the exact model of the task)
    #[arg(long)]
    greedy_exact: bool,
    /// Print one JSON object as the last line
    #[arg(long)]
    json: bool,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

fn epsilon(s: &str) -> Result<EpsilonSchedule, String> {
    let e: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--epsilon takes start,decay,min (e.g. 0.2,0.99999,0), got `{s}`"))?;
    let [start, decay, min] = e[..] else {
        return Err(format!("--epsilon takes three numbers start,decay,min, got `{s}`"));
    };
    Ok(EpsilonSchedule {
        start,
        decay,
        min,
        hold: None,
    })
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    // Output files are checked writable before any training.
    for path in [&args.dot, &args.save].into_iter().flatten() {
        std::fs::File::create(path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let (opponents, method) = (args.opponents, args.method);
    let mut env = GridFootball::new(GridConfig::new(opponents))?;
    let mut cfg = RunConfig::new(method, args.episodes, args.seed)
        .lambda(args.lambda)
        .epsilon(args.epsilon);
    cfg.threshold = args.threshold;
    cfg.tau = args.tau;
    cfg.sands_advantage = args.sands_advantage;
    if let Some(n) = args.min_leaf_samples {
        cfg.utree.min_leaf_samples = n;
    }
    cfg.utree.extensions.reevaluate_after = args.reevaluate_after;
    cfg.utree.extensions.child_q = args.child_q;
    if let Some(p) = args.patience {
        cfg.utree.extensions.patience = (p > 0).then_some(p);
    }
    let pb = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.episodes as u64)
    };
    pb.set_style(ProgressStyle::with_template(
        "{spinner} {msg} [{bar:30}] {pos}/{len} episodes ({eta})",
    )?);
    let mut recent = 0u64;
    let (res, trained) = run(&mut env, &cfg, |ep, st| {
        recent += st.length as u64;
        if (ep + 1) % 1000 == 0 {
            pb.set_position(ep as u64 + 1);
            pb.set_message(format!("{method} vs {opponents}: {:.1} moves", recent as f64 / 1000.0));
            recent = 0;
        }
    })?;
    pb.finish_and_clear();

    println!(
        "grid football, {opponents} opponents, {} episodes, seed {}",
        res.episodes, res.seed
    );
    println!("  method               {method}");
    if let Some(t) = res.threshold {
        println!("  threshold            {t}");
    }
    if let Some(t) = res.tau {
        println!("  tau                  {t}");
    }
    println!("  moves (last 10%)     {:.3}", res.mean_length_last);
    println!("  goal rate (last 10%) {:.4}", res.success_rate_last);
    println!("  return (last 10%)    {:.4}", res.mean_return_last);
    if let Trained::Sarsa(s) = &trained {
        let paper = GridFootball::with_opponents(opponents).paper_state_count();
        let (cells, visited) = (s.table_cells(), s.visited());
        println!("  table states         {cells} (paper count {paper}), {visited} visited");
    } else {
        println!("  leaves               {}", res.leaves);
        println!("  depth                {}", res.depth);
        println!("  leaf evaluations     {}", res.evaluations);
    }
    let greedy_moves = if args.greedy_exact {
        let mdp = grid_mdp(opponents)?;
        let frozen = trained.freeze();
        let policy = frozen.policy();
        let moves = exact_greedy_moves(&mdp, opponents, |o| {
            policy
                .act(o)
                .expect("the model's observations fit the spec the policy learned on")
        })?;
        println!("  greedy moves (exact) {moves:.4}");
        Some(moves)
    } else {
        None
    };
    let rate = res.steps as f64 / res.wall_s / 1e6;
    println!("  env steps            {} ({rate:.2} M steps/s)", res.steps);
    println!("  wall time            {:.2} s", res.wall_s);
    let peak = utree_lab::record::peak_rss_mb();
    if let Some(mb) = peak {
        println!("  peak memory          {mb:.1} MB");
    }
    if let Some(path) = &args.dot {
        let dot = match &trained {
            Trained::Biased(t) => export::to_dot(t.tree()),
            Trained::Unbiased(t) => export::to_dot(t.tree()),
            Trained::Cqi(t) => export::to_dot(t.tree()),
            Trained::Sarsa(_) => return Err("--dot needs a tree method".into()),
        };
        std::fs::write(path, dot)?;
        println!("  tree written to      {}", path.display());
    }
    if let Some(path) = &args.save {
        std::fs::write(path, trained.freeze().to_json()?)?;
        println!("  policy written to    {}", path.display());
    }
    if args.json {
        let table = match &trained {
            Trained::Sarsa(s) => Some(s.table_cells() as usize),
            _ => None,
        };
        let v = serde_json::json!({
            "method": method.name(),
            "opponents": opponents.name(),
            "episodes": res.episodes,
            "seed": res.seed,
            "threshold": res.threshold,
            "tau": res.tau,
            "sands_advantage": res.sands_advantage,
            "moves_last": res.mean_length_last,
            "greedy_moves": greedy_moves,
            "goal_rate_last": res.success_rate_last,
            "return_last": res.mean_return_last,
            "leaves": table.unwrap_or(res.leaves),
            "visited_states": table.map(|_| res.leaves),
            "depth": res.depth,
            "evaluations": res.evaluations,
            "steps": res.steps,
            "wall_s": res.wall_s,
            "peak_rss_mb": peak,
        });
        println!("{v}");
    }
    Ok(())
}
