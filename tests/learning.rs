//! End-to-end learning on the grid football: the learners reach the task,
//! the exploration schedule and frozen play, the run's screening rule and
//! its curves.

mod common;

use common::sands_agent;
use utree::prelude::*;
use utree::train::run_greedy_episode;
use utree::train::{run, RunConfig};
use utree_envs::grid::{GridFootball, Opponents};

#[test]
fn sands_learns_the_static_task_and_splits() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = sands_agent(&env, 0.01);
    let log = train(&mut env, &mut a, 15_000, 1, 1000, |_, _, _| {}).unwrap();
    assert!(a.tree().n_leaves() > 20, "{} leaves", a.tree().n_leaves());
    // Random play takes hundreds of moves; the optimum is 11.5.
    assert!(log.mean_length_last(0.1) < 30.0, "{}", log.mean_length_last(0.1));
    a.tree().check_invariants().unwrap();
}

#[test]
fn flat_sarsa_learns_the_static_task() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    let log = train(&mut env, &mut a, 20_000, 1, 1000, |_, _, _| {}).unwrap();
    assert_eq!(a.table_cells(), 2450);
    assert!(log.mean_length_last(0.1) < 20.0, "{}", log.mean_length_last(0.1));
    // The visited states are the reachable ones.
    assert_eq!(a.visited(), 1122);
}

#[test]
fn kss_start_up_barrier_is_visible() {
    // At a confidence above the barrier the root never splits.
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let p = UTreeParams::new().threshold(0.999).check().unwrap();
    let mut a: UTree<Ks, UnbiasedStore> = UTree::new(env.spec(), p, Ks::new()).unwrap();
    train(&mut env, &mut a, 300, 1, 100, |_, _, _| {}).unwrap();
    assert_eq!(a.tree().n_leaves(), 1);
    assert!(a.process_stats().evaluations > 0);
}

#[test]
fn epsilon_schedule_follows_the_paper() {
    let e = EpsilonSchedule::default();
    assert_eq!(e.after(0), 0.2);
    assert!((e.after(100_000) - 0.2 * 0.99999f64.powi(100_000)).abs() < 1e-12);
    assert!((e.after(95_000) - 0.0774).abs() < 1e-3);
}

#[test]
fn frozen_episodes_are_greedy_at_epsilon_zero_and_explore_above() {
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 3000, 5, 100, |_, _, _| {}).unwrap();
    let untrained = sands_agent(&env, 0.01);
    let frozen_of = |agent: &UTree<Sands, UnbiasedStore>, eps: f64, env: &mut GridFootball| {
        let (mut rng, mut act) = (rng_from_seed(1), rng_from_seed(2));
        let mut buf = utree::train::Buffers::default();
        (0..20)
            .map(|_| {
                utree::train::run_frozen_episode(env, &agent.freeze(), eps, &mut rng, &mut act, &mut buf, 500)
                    .unwrap()
                    .length
            })
            .collect::<Vec<_>>()
    };
    let frozen = |eps: f64, env: &mut GridFootball| frozen_of(&a, eps, env);
    let mut rng = rng_from_seed(1);
    let mut buf = utree::train::Buffers::default();
    let greedy: Vec<u32> = (0..20)
        .map(|_| {
            run_greedy_episode(&mut env, &a.freeze(), &mut rng, &mut buf, 500)
                .unwrap()
                .length
        })
        .collect();
    assert_eq!(frozen(0.0, &mut env), greedy);
    // At rate 1 every action is random: reproducible, not the greedy
    // policy's episodes, and the same whatever the agent.
    let random = frozen(1.0, &mut env);
    assert_eq!(random, frozen(1.0, &mut env));
    assert_ne!(random, greedy);
    assert_eq!(random, frozen_of(&untrained, 1.0, &mut env));
    assert_ne!(frozen(0.2, &mut env), greedy);
    let (mut r1, mut r2) = (rng_from_seed(1), rng_from_seed(2));
    let e = utree::train::run_frozen_episode(&mut env, &a.freeze(), 1.5, &mut r1, &mut r2, &mut buf, 10).unwrap_err();
    assert!(e.to_string().contains("epsilon"), "{e}");
}

#[test]
fn screening_stops_a_run_stuck_at_the_episode_cap() {
    // Above KS's start-up barrier the tree stays one leaf and nearly every
    // static-task episode runs to the cap: a screening run stops at the
    // first block of `curve_every` episodes after the first 10%.
    let mut env = GridFootball::with_opponents(Opponents::Static);
    let mut cfg = RunConfig::new(Method::Uks, 400, 3);
    cfg.threshold = Some(0.999);
    cfg.curve_every = 20;
    cfg.stop_above_moves = Some(500.0);
    let (res, _) = run(&mut env, &cfg, |_, _| {}).unwrap();
    assert!(res.stopped);
    assert_eq!(res.episodes, 40, "stopped at the first block past 10% of 400 episodes");
    // The same run without the rule goes to the end.
    cfg.stop_above_moves = None;
    let (full, _) = run(&mut env, &cfg, |_, _| {}).unwrap();
    assert!(!full.stopped && full.episodes == 400 && full.mean_length_last > 500.0);
}

/// The goal-rate curve counts, per block of `curve_every` episodes (the
/// last one shorter), the episodes that end with a goal, as the progress
/// callback sees them; its last full block is `goal_rate_last` when that
/// block is the last 10%.
#[test]
fn goal_curve_counts_the_goals_of_every_block() {
    for episodes in [400, 410] {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let mut cfg = RunConfig::new(Method::Sarsa, episodes, 4);
        cfg.curve_every = 40;
        let mut goals = Vec::new();
        let (res, _) = run(&mut env, &cfg, |_, st| {
            goals.push(st.status == Status::Terminated && st.last_reward > 0.0)
        })
        .unwrap();
        assert_eq!(res.success_curve.len(), episodes.div_ceil(40));
        for (i, (rate, block)) in res.success_curve.iter().zip(goals.chunks(40)).enumerate() {
            let expect = block.iter().filter(|&&g| g).count() as f64 / block.len() as f64;
            assert_eq!(*rate, expect, "{episodes} episodes, block {i}");
        }
        assert!(goals.iter().any(|&g| g), "no goal in {episodes} episodes");
        if episodes == 400 {
            assert_eq!(res.success_curve[9], res.success_rate_last);
        }
    }
}
