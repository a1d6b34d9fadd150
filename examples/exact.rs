//! The exact optimum of the grid football: reachable states, `Q*` by value
//! iteration, and the exact expected moves of the greedy optimal policy and
//! of the optimal epsilon-soft policy (the fixed point of SARSA with a fixed
//! epsilon), episodes capped at 1000 moves.
//!
//! ```text
//! cargo run --release --example exact -- --opponents midfielder [--eps 0.0774] [--homes 3,2,3,4] [--json]
//! ```

use clap::Parser;
use std::time::Instant;
use utree::exact::Mdp;
use utree_envs::grid::{Cell, GridConfig, GridModel, Opponents};

#[derive(Parser, Debug)]
#[command(about = "Exact optimum of the grid football", allow_negative_numbers = true)]
struct Args {
    /// static, offender or midfielder
    #[arg(long, default_value = "midfielder")]
    opponents: String,
    /// Exploration rate of the epsilon-soft policy (default: the paper's
    /// rate over the last 10% of episodes, 0.2 * 0.99999^95000)
    #[arg(long, default_value_t = 0.0774, value_parser = in_range(0.0, 1.0, true))]
    eps: f64,
    /// Opponent homes x1,y1,x2,y2
    #[arg(long, default_value = "3,2,3,4")]
    homes: String,
    /// Discount
    #[arg(long, default_value_t = 0.95, value_parser = in_range(0.0, 1.0, false))]
    gamma: f64,
    /// Print one JSON object as the last line
    #[arg(long)]
    json: bool,
}

/// A number in `[lo, hi]` (`[lo, hi)` unless `closed`), checked as the
/// command line is read.
fn in_range(lo: f64, hi: f64, closed: bool) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |s| {
        let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
        let ok = v >= lo && (v < hi || (closed && v == hi));
        ok.then_some(v)
            .ok_or_else(|| format!("must be in [{lo}, {hi}{}", if closed { "]" } else { ")" }))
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
    let kind = Opponents::parse(&args.opponents)?;
    let h: Vec<i8> = args
        .homes
        .split(',')
        .map(|x| x.trim().parse::<i8>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--homes takes four integers x1,y1,x2,y2, got `{}`", args.homes))?;
    if h.len() != 4 {
        return Err(format!("--homes takes four integers x1,y1,x2,y2, got `{}`", args.homes).into());
    }
    if !(0.0..=1.0).contains(&args.eps) {
        return Err(format!("--eps must be in [0, 1], got {}", args.eps).into());
    }
    let cfg = GridConfig::new(kind).homes(Cell::new(h[0], h[1]), Cell::new(h[2], h[3]));
    let model = GridModel::new(cfg)?;
    let t0 = Instant::now();
    let mdp = Mdp::build(&model)?;
    let t_build = t0.elapsed().as_secs_f64();
    let opt = mdp.optimum(args.gamma, args.eps, 1000)?;
    let (sweeps, sweeps_eps) = opt.sweeps;
    let (greedy_moves, eps_moves) = (opt.greedy_moves, opt.eps_soft_moves);
    let wall = t0.elapsed().as_secs_f64();
    println!("grid football, {kind} opponents, homes {}", args.homes);
    println!("  reachable states        {}", mdp.n_states());
    println!("  transitions             {}", mdp.n_transitions());
    println!("  value iteration sweeps  {sweeps} (greedy), {sweeps_eps} (epsilon-soft)");
    println!("  greedy optimal moves    {greedy_moves:.4}");
    println!("  eps-soft moves          {eps_moves:.4} (epsilon {})", args.eps);
    println!("  time                    {wall:.1} s ({t_build:.1} s enumeration)");
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "opponents": kind.name(),
                "homes": args.homes,
                "reachable_states": mdp.n_states(),
                "greedy_moves": greedy_moves,
                "eps_soft_moves": eps_moves,
                "eps": args.eps,
                "gamma": args.gamma,
                "sweeps": sweeps,
                "wall_s": wall,
            })
        );
    }
    Ok(())
}
