//! The learners' SARSA update, checked step by step against its definition
//! on a tree and on a flat table.

mod common;

use common::{constant_epsilon, Corridor};
use utree::prelude::*;

/// A line `x in [0, 1]`: action 0 moves +0.07, action 1 moves -0.03,
/// action 2 stays; -0.01 per step, +1 and the end at `x >= 1`.
fn line() -> Corridor {
    let moves = [("up", 0.07), ("down", -0.03), ("stay", 0.0)];
    Corridor::new("line", Feature::continuous("x", 0.0, 1.0), &moves, -0.01)
}

/// Drive `agent` on the line for `episodes` episodes of at most 120 steps
/// and check every step against one-step SARSA: `Q(s, a)` moves by exactly
/// `alpha * (r + gamma Q(s', a') - Q(s, a))` (no bootstrap at a terminal
/// step) and the other actions of `s` stay. `q` reads the learner's row of
/// an observation.
fn check_sarsa_steps<A: Agent>(
    agent: &mut A,
    episodes: usize,
    alpha: f64,
    gamma: f64,
    q: impl Fn(&A, &[f64]) -> Vec<f64>,
) {
    let mut env = line();
    let mut rng = rng_from_seed(7);
    for _ in 0..episodes {
        let mut obs = Vec::new();
        env.reset(&mut rng, &mut obs);
        let mut a = agent.begin_episode(&obs, &mut rng);
        for t in 0..120 {
            let mut next = Vec::new();
            let mut step = env.step(a, &mut rng, &mut next);
            if t == 119 && step.status == Status::Running {
                step = Step::truncated(step.reward);
            }
            let before = q(agent, &obs);
            let next_before = q(agent, &next);
            let na = agent.observe(&obs, a, step, &next, &mut rng);
            let after = q(agent, &obs);
            let boot = if step.status == Status::Terminated {
                0.0
            } else {
                next_before[na]
            };
            let want = before[a] + alpha * (step.reward + gamma * boot - before[a]);
            assert!((after[a] - want).abs() < 1e-12, "step {t}: {} != {want}", after[a]);
            for b in (0..before.len()).filter(|&b| b != a) {
                assert_eq!(after[b], before[b]);
            }
            if step.status != Status::Running {
                break;
            }
            obs = next;
            a = na;
        }
        agent.end_episode(&mut rng).unwrap();
    }
}

#[test]
fn sarsa_updates_a_cell_every_step() {
    let env = line();
    let p = SarsaParams::new()
        .bins(5)
        .epsilon(constant_epsilon(0.2))
        .check()
        .unwrap();
    let mut a = Sarsa::new(env.spec(), p).unwrap();
    check_sarsa_steps(&mut a, 30, 0.1, 0.95, |a, o| a.q_values(o));
}

#[test]
fn utree_updates_a_leaf_every_step() {
    let p = UTreeParams::new()
        .capacity(60)
        .min_leaf_samples(30)
        .threshold(0.0)
        .epsilon(constant_epsilon(0.2))
        .check()
        .unwrap();
    let mut a: UTree<Sands, UnbiasedStore> = UTree::new(line().spec(), p, Sands::new(0.1).unwrap()).unwrap();
    check_sarsa_steps(&mut a, 30, 0.1, 0.95, |a, o| a.tree().q(a.tree().lookup(o)).to_vec());
    assert!(a.stats().leaves > 2, "the tree never split: {:?}", a.stats());
    a.tree().check_invariants().unwrap();
}
