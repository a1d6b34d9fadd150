//! A robot of your own in one file: a differential-drive robot that must
//! dock at a charging station, written with the `Env` trait alone, learned
//! with SANDS and compared with flat SARSA.
//!
//! ```text
//! cargo run --release --example custom_robot -- [--episodes 4000] [--seed 1] [--child-q mean|copy|zero]
//! ```
//!
//! The robot lives in a 2 m x 2 m room (walls at |x|, |y| = 1 m) with the
//! charger on the left wall at (-1, 0), facing +x. Each control step
//! (0.2 s) it drives forward at 0.5 m/s, turns in place at 1.5 rad/s either
//! way, or backs up at 0.25 m/s. It docks (+1, episode ends) when its front
//! reaches the charger's contacts (within 0.12 m of (-0.9, 0)) heading
//! within 30 degrees of -x; bumping a wall costs -0.1; every step costs
//! -0.01; episodes are cut after 250 steps.

use clap::Parser;
use std::f64::consts::PI;
use std::time::Instant;
use utree::prelude::*;

/// The docking robot: pose in the room frame (m, rad).
struct Docking {
    x: f64,
    y: f64,
    heading: f64,
    spec: EnvSpec,
}

const DOCK: (f64, f64) = (-0.9, 0.0);
const DT: f64 = 0.2;

/// An angle in (-pi, pi].
fn wrap(a: f64) -> f64 {
    match a % (2.0 * PI) {
        a if a <= -PI => a + 2.0 * PI,
        a if a > PI => a - 2.0 * PI,
        a => a,
    }
}

impl Docking {
    fn new() -> Self {
        Docking {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            // Step 1: declare what the robot senses and what it can do.
            spec: EnvSpec {
                name: "docking".into(),
                features: vec![
                    Feature::continuous("dock_distance", 0.0, 2.9).with_unit("m"),
                    Feature::continuous("dock_bearing", -PI, PI).with_unit("rad"),
                    Feature::continuous("heading_error", -PI, PI).with_unit("rad"),
                    Feature::continuous("wall_ahead", 0.0, 2.9).with_unit("m"),
                ],
                actions: vec!["forward".into(), "left".into(), "right".into(), "back".into()],
            },
        }
    }

    /// Distance to the wall along the heading.
    fn wall_ahead(&self) -> f64 {
        let along = |p: f64, d: f64| match d {
            d if d > 1e-9 => (1.0 - p) / d,
            d if d < -1e-9 => (-1.0 - p) / d,
            _ => f64::INFINITY,
        };
        along(self.x, self.heading.cos())
            .min(along(self.y, self.heading.sin()))
            .min(2.9)
    }

    // Step 2: what the robot observes, in the order of the declared features.
    fn observe(&self, obs: &mut Vec<f64>) {
        let (dx, dy) = (DOCK.0 - self.x, DOCK.1 - self.y);
        obs.push(dx.hypot(dy).min(2.9));
        obs.push(wrap(dy.atan2(dx) - self.heading));
        obs.push(wrap(PI - self.heading));
        obs.push(self.wall_ahead());
    }
}

impl Env for Docking {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    // Step 3: draw a start from the explicit RNG.
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        use utree::rng::RngExt;
        self.x = rng.random_range(-0.2..0.85);
        self.y = rng.random_range(-0.85..0.85);
        self.heading = rng.random_range(-PI..PI);
        self.observe(obs);
    }

    // Step 4: one control step of unicycle kinematics.
    fn step(&mut self, action: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let (v, w) = match action {
            0 => (0.5, 0.0),
            1 => (0.0, 1.5),
            2 => (0.0, -1.5),
            _ => (-0.25, 0.0),
        };
        self.heading = wrap(self.heading + w * DT);
        let nx = self.x + v * DT * self.heading.cos();
        let ny = self.y + v * DT * self.heading.sin();
        let r = 0.08; // robot radius
        let bumped = nx.abs() > 1.0 - r || ny.abs() > 1.0 - r;
        self.x = nx.clamp(-1.0 + r, 1.0 - r);
        self.y = ny.clamp(-1.0 + r, 1.0 - r);
        self.observe(obs);
        let front = (self.x + r * self.heading.cos(), self.y + r * self.heading.sin());
        let docked = (front.0 - DOCK.0).hypot(front.1 - DOCK.1) < 0.12 && wrap(PI - self.heading).abs() < PI / 6.0;
        if docked {
            Step::success(1.0) // a terminal step that reached the goal: counted as a success
        } else {
            Step::running(if bumped { -0.1 } else { -0.01 })
        }
    }
}

#[derive(Parser, Debug)]
#[command(
    about = "A docking robot learned with SANDS and flat SARSA",
    allow_negative_numbers = true
)]
struct Args {
    /// Learning episodes per method
    #[arg(long, default_value_t = 4000)]
    episodes: usize,
    /// Seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Q-values of a split's children: `mean` (each side's sample means,
    /// the default here), `copy` (the parent's, the paper's) or `zero`
    #[arg(long, default_value = "mean")]
    child_q: String,
}

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn real_main() -> utree::Result<()> {
    let args = Args::parse();
    if args.episodes == 0 {
        return Err(Error::param("episodes", 0, "learn at least 1 episode per method"));
    }
    // Explore fully at first (the tree's single leaf has no optimism to
    // drive exploration, unlike a zero-initialised table), then decay.
    let eps = EpsilonSchedule {
        start: 1.0,
        decay: 0.999,
        min: 0.02,
        hold: None,
    };
    // Flat SARSA on a uniform grid of 8 bins per feature.
    let t0 = Instant::now();
    let mut env = TimeLimit::new(Docking::new(), 250);
    let mut sarsa = Sarsa::new(env.spec(), SarsaParams::new().bins(8).epsilon(eps).check()?)?;
    let log_s = Trainer::new(args.episodes).seed(args.seed).run(&mut env, &mut sarsa)?;
    let t_s = t0.elapsed().as_secs_f64();
    // SANDS on the unbiased store; continuous features score 24 quantile
    // thresholds. A split's children start from their own side's sample
    // means, not the parent's Q: on a continuous task a copied Q keeps a
    // child's untried actions at the parent's values, and whole regions
    // stay at the never-docking value.
    let t0 = Instant::now();
    let params = UTreeParams::new()
        .threshold(0.001)
        .epsilon(eps)
        .max_thresholds(Some(24))
        .child_q(args.child_q.parse()?)
        .check()?;
    let mut tree: UTree<Sands, UnbiasedStore> = UTree::new(env.spec(), params, Sands::new(0.1)?)?;
    let log_t = Trainer::new(args.episodes).seed(args.seed).run(&mut env, &mut tree)?;
    let t_t = t0.elapsed().as_secs_f64();

    let docked = |log: &TrainLog| log.success_rate_last(0.1);
    println!(
        "docking robot, {} episodes per method, seed {}\n",
        args.episodes, args.seed
    );
    println!("| method | docked (last 10%) | steps (last 10%) | size | wall time |");
    println!("|---|---|---|---|---|");
    println!(
        "| flat SARSA, 8 bins | {:.3} | {:.1} | {} visited cells of {} | {:.1} s |",
        docked(&log_s),
        log_s.mean_length_last(0.1),
        sarsa.visited(),
        sarsa.table_cells(),
        t_s
    );
    println!(
        "| SANDS | {:.3} | {:.1} | {} leaves | {:.1} s |",
        docked(&log_t),
        log_t.mean_length_last(0.1),
        tree.tree().n_leaves(),
        t_t
    );
    let rules = utree::tree::export::to_rules_top(tree.tree(), Some(15));
    println!(
        "\nThe learned SANDS rules ({} leaves; the 15 most visited):",
        tree.tree().n_leaves()
    );
    for line in rules.lines() {
        println!("  {line}");
    }
    let counts = tree.tree().split_counts();
    let features = env.spec().features.iter();
    let names: Vec<String> = features.zip(&counts).map(|(f, c)| format!("{} {c}", f.name)).collect();
    println!("\nsplits per feature: {}", names.join(", "));
    Ok(())
}
