//! Criterion benchmarks of the flat baseline and the exact solver: one
//! training step of tabular SARSA on the grid football (environment step,
//! action choice and update; the table is small for the static opponents
//! and large for the midfielder), and value iteration and policy evaluation
//! on the enumerated static and offender models.
//!
//! `cargo bench --bench learn`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use utree::env::Env;
use utree::exact::{Mdp, Rule};
use utree::learn::{Sarsa, SarsaParams};
use utree::rng::rng_from_seed;
use utree::train::Agent;
use utree_envs::grid::{GridConfig, GridFootball, GridModel, Opponents};

fn bench_sarsa(c: &mut Criterion) {
    let mut g = c.benchmark_group("sarsa");
    for kind in [Opponents::Static, Opponents::Midfielder] {
        let mut env = GridFootball::with_opponents(kind);
        let mut agent = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
        let (mut env_rng, mut agent_rng) = (rng_from_seed(1), rng_from_seed(2));
        let (mut obs, mut next) = (Vec::with_capacity(9), Vec::with_capacity(9));
        env.reset(&mut env_rng, &mut obs);
        let mut action = agent.begin_episode(&obs, &mut agent_rng);
        let name = format!("step_{kind}_{}_cells", agent.table_cells());
        g.bench_function(name, |b| {
            b.iter(|| {
                next.clear();
                let step = env.step(action, &mut env_rng, &mut next);
                action = agent.observe(&obs, action, step, &next, &mut agent_rng);
                if step.status.is_done() {
                    agent.end_episode(&mut agent_rng).unwrap();
                    obs.clear();
                    env.reset(&mut env_rng, &mut obs);
                    action = agent.begin_episode(&obs, &mut agent_rng);
                } else {
                    std::mem::swap(&mut obs, &mut next);
                }
                black_box(action)
            })
        });
    }
    g.finish();
}

fn bench_exact(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact");
    g.sample_size(10);
    for kind in [Opponents::Static, Opponents::Offender] {
        let mdp = Mdp::build(&GridModel::new(GridConfig::new(kind)).unwrap()).unwrap();
        g.bench_function(format!("value_iteration_{kind}"), |b| {
            b.iter(|| black_box(mdp.solve(0.95, 0.0, 1e-12, 10_000)))
        });
        let (q_star, _) = mdp.solve(0.95, 0.0, 1e-12, 10_000);
        let v = mdp.values(&q_star);
        g.bench_function(format!("eps_soft_iteration_{kind}"), |b| {
            b.iter(|| black_box(mdp.solve_from(0.95, 0.0774, 1e-12, 10_000, Some(&v))))
        });
        let (qe, _) = mdp.solve_from(0.95, 0.0774, 1e-12, 10_000, Some(&v));
        let greedy = Rule::Deterministic(mdp.greedy(&q_star, 1e-9));
        let soft = Rule::EpsilonGreedy {
            greedy: mdp.greedy(&qe, 1e-9),
            epsilon: 0.0774,
        };
        g.bench_function(format!("policy_evaluation_greedy_{kind}"), |b| {
            b.iter(|| black_box(mdp.expected_moves(&greedy, 1000)))
        });
        g.bench_function(format!("policy_evaluation_eps_soft_{kind}"), |b| {
            b.iter(|| black_box(mdp.expected_moves(&soft, 1000)))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench_sarsa, bench_exact
}
criterion_main!(benches);
