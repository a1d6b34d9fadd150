//! Value learning on a given abstraction: flat SARSA, with the library's
//! defaults, on the leaves of a hand-written tree. Each leaf becomes one
//! value of a single discrete feature, so the table has one row per leaf.
//! The run asks whether the values can be learned once the partition is
//! right. A tree learner must also find that partition.
//!
//! ```text
//! cargo run --release --example fixed_partition -- [--seeds 1-5] [--hold 2] [--horizon-discount] [--lambda 0.9]
//! ```
//!
//! For each classic task with a reference tree (`classic::reference`), the
//! example trains SARSA for the task's budget on that tree's leaves. It
//! then plays the frozen greedy policy on 100 episodes per seed, and the
//! same on flat SARSA's own grid for comparison.

use clap::Parser;
use utree::learn::EpsilonSchedule;
use utree::policy::FrozenTree;
use utree::prelude::*;
use utree::rng::rng_from_seed;
use utree::train::{evaluate, run, RunConfig};
use utree_envs::classic::{reference, CartPole, MountainCar};
use utree_lab::compare::parse_seeds;

/// An environment seen through a tree's leaves: the observation is the
/// index of the leaf the inner observation falls in.
struct Leaves<E> {
    inner: E,
    tree: FrozenTree,
    spec: EnvSpec,
    buf: Vec<f64>,
}

impl<E: Env> Leaves<E> {
    fn new(inner: E, tree: FrozenTree) -> Self {
        let n = tree.n_leaves() as i64;
        let spec = EnvSpec {
            name: format!("{} leaves", inner.spec().name),
            features: vec![Feature::discrete("leaf", 0, n - 1)],
            actions: inner.spec().actions.clone(),
        };
        Leaves {
            inner,
            tree,
            spec,
            buf: Vec::new(),
        }
    }
    fn push_leaf(&self, obs: &mut Vec<f64>) {
        // `leaf` fails only on an observation that does not fit the task's
        // spec, which these tasks never produce.
        obs.push(self.tree.leaf(&self.buf).map_or(0.0, |l| l as f64));
    }
}

impl<E: Env> Env for Leaves<E> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.buf.clear();
        self.inner.reset(rng, &mut self.buf);
        self.push_leaf(obs);
    }
    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.buf.clear();
        let step = self.inner.step(action, rng, &mut self.buf);
        self.push_leaf(obs);
        step
    }
    fn max_episode_steps(&self) -> Option<usize> {
        self.inner.max_episode_steps()
    }
}

/// Train flat SARSA on `env` for `episodes`, seed by seed, and return each
/// seed's frozen greedy return and the table's visited cells.
fn learn(env: &mut dyn Env, episodes: usize, seeds: &[u64], args: &Args) -> Result<Vec<(f64, usize)>> {
    seeds
        .iter()
        .map(|&seed| {
            let mut cfg = RunConfig::new(Method::Sarsa, episodes, seed)
                .epsilon(EpsilonSchedule {
                    hold: args.hold,
                    ..EpsilonSchedule::for_budget(episodes)
                })
                .lambda(args.lambda);
            cfg.horizon_discount = args.horizon_discount;
            let (_, trained) = run(&mut *env, &cfg, |_, _| {})?;
            let (mut env_rng, mut act_rng) = (rng_from_seed(1_000 + seed), rng_from_seed(2_000 + seed));
            let e = evaluate(
                &mut *env,
                &trained.freeze(),
                100,
                0.0,
                &mut env_rng,
                &mut act_rng,
                10_000,
            )?;
            Ok((e.mean_return(), trained.agent().size()))
        })
        .collect()
}

#[derive(Parser)]
struct Args {
    /// Seeds: a range `1-5` or a list `1,2,7`.
    #[arg(long, default_value = "1-5")]
    seeds: String,
    /// Hold exploratory actions with this exponent (`EpsilonSchedule::hold`;
    /// left out, the library's one step at a time).
    #[arg(long)]
    hold: Option<f64>,
    /// The discount `1 - 1/H` from the task's episode limit `H`
    /// (`RunConfig::horizon_discount`) instead of the library's 0.95.
    #[arg(long)]
    horizon_discount: bool,
    /// Trace decay of SARSA(lambda) (0: the library's one-step SARSA).
    #[arg(long, default_value_t = 0.0)]
    lambda: f64,
}

/// Print the rows of one task: SARSA on `tree`'s leaves, then on its grid.
fn task<E: Env>(
    name: &str,
    episodes: usize,
    make: impl Fn() -> E,
    tree: FrozenTree,
    seeds: &[u64],
    args: &Args,
) -> Result<()> {
    let n = tree.n_leaves();
    let leaves: &mut dyn Env = &mut Leaves::new(make(), tree);
    let grid: &mut dyn Env = &mut make();
    for (what, env) in [
        (format!("the reference tree's {n} leaves"), leaves),
        ("flat SARSA's grid".into(), grid),
    ] {
        let r = learn(env, episodes, seeds, args)?;
        let per: Vec<String> = r.iter().map(|(g, _)| format!("{g:.1}")).collect();
        let mean = r.iter().map(|(g, _)| g).sum::<f64>() / r.len() as f64;
        let rows = r.iter().map(|(_, s)| *s).max().unwrap_or(0);
        println!(
            "| {name} ({episodes}) | {what} | {} | {mean:.1} | {rows} |",
            per.join(", ")
        );
    }
    Ok(())
}

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let seeds = parse_seeds(&args.seeds)?;
    if seeds.is_empty() {
        return Err("--seeds: give at least one seed, as 1-5 or 1,2,7".into());
    }
    println!("| task (episodes) | partition | frozen greedy return per seed | mean | table rows (largest seed) |");
    println!("|---|---|---|---|---|");
    task(
        "CartPole-v1",
        2_000,
        CartPole::new,
        reference::cartpole_tree(),
        &seeds,
        &args,
    )?;
    task(
        "MountainCar-v0",
        5_000,
        MountainCar::new,
        reference::mountain_car_tree(),
        &seeds,
        &args,
    )?;
    Ok(())
}
