//! The classic suite's rules, checked against the published definitions:
//! one step of each dynamics from a known state (CartPole's first step
//! matches Gymnasium's printed values), walls, goals, rewards, termination
//! and truncation, the slippery ice's odds.

use utree::env::{Env, Status, Step};
use utree::rng::rng_from_seed;
use utree_envs::classic::{Acrobot, CartPole, CliffWalking, FrozenLake, MountainCar};

fn step<E: Env>(env: &mut E, a: usize) -> (Vec<f64>, Step) {
    let mut rng = rng_from_seed(1);
    let mut obs = Vec::new();
    let s = env.step(a, &mut rng, &mut obs);
    (obs, s)
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol)
}

#[test]
fn cartpole_first_step_matches_gymnasium() {
    let mut env = CartPole::new();
    env.set_state([0.0; 4]);
    let (obs, s) = step(&mut env, 1);
    // Gymnasium: pushing right from rest gives [0, 0.19512195, 0, -0.29268293].
    assert!(close(&obs, &[0.0, 0.195_121_95, 0.0, -0.292_682_93], 1e-8), "{obs:?}");
    assert_eq!(s, Step::running(1.0));
    env.set_state([0.0; 4]);
    let (left, _) = step(&mut env, 0);
    assert!(close(&left, &[0.0, -0.195_121_95, 0.0, 0.292_682_93], 1e-8), "{left:?}");
}

#[test]
fn cartpole_ends_when_the_pole_falls_or_the_cart_leaves_and_is_cut_at_500() {
    let mut env = CartPole::new();
    env.set_state([0.0, 0.0, 0.2, 0.5]);
    let (_, s) = step(&mut env, 1);
    assert_eq!((s.status, s.reward), (Status::Terminated, 1.0), "past 12 degrees");
    env.set_state([2.39, 1.0, 0.0, 0.0]);
    let (_, s) = step(&mut env, 1);
    assert_eq!(s.status, Status::Terminated, "past 2.4 m");
    // A balancing controller lasts until the cut.
    let mut rng = rng_from_seed(3);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    let mut n = 0;
    loop {
        let a = usize::from(obs[2] + 0.3 * obs[3] + 0.01 * obs[0] + 0.05 * obs[1] > 0.0);
        obs.clear();
        let s = env.step(a, &mut rng, &mut obs);
        n += 1;
        if s.status.is_done() {
            assert_eq!((s.status, n), (Status::Truncated, 500));
            break;
        }
    }
}

#[test]
fn mountain_car_follows_the_hill_stops_at_the_left_wall_and_reaches_the_flag() {
    let mut env = MountainCar::new();
    env.set_state(-0.5, 0.0);
    let (obs, s) = step(&mut env, 1);
    let v = (3.0f64 * -0.5).cos() * -0.0025;
    assert!(close(&obs, &[-0.5 + v, v], 1e-15), "{obs:?}");
    assert_eq!(s, Step::running(-1.0));
    env.set_state(-1.2, -0.01);
    let (obs, _) = step(&mut env, 0);
    assert_eq!(obs, vec![-1.2, 0.0], "the wall stops the car");
    env.set_state(0.49, 0.02);
    let (_, s) = step(&mut env, 2);
    assert_eq!(s, Step::success(-1.0));
    // Doing nothing from the valley's bottom never gets there: cut at 200.
    let mut rng = rng_from_seed(2);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    assert!((-0.6..-0.4).contains(&obs[0]) && obs[1] == 0.0);
    let n = (1..=1000)
        .find(|_| {
            obs.clear();
            env.step(1, &mut rng, &mut obs).status.is_done()
        })
        .unwrap();
    assert_eq!(n, 200);
}

#[test]
fn acrobot_rests_hanging_down_and_succeeds_above_the_line() {
    let mut env = Acrobot::new();
    env.set_state([0.0; 4]);
    let (obs, s) = step(&mut env, 1);
    assert!(close(&obs, &[1.0, 0.0, 1.0, 0.0, 0.0, 0.0], 1e-9), "{obs:?}");
    assert_eq!(s, Step::running(-1.0));
    // Torque moves the second link first.
    env.set_state([0.0; 4]);
    step(&mut env, 2);
    let st = env.state();
    assert!(st[3] > 0.0 && st[2] < 0.0, "{st:?}");
    // Straight up: the tip is 2 above the pivot.
    env.set_state([std::f64::consts::PI, 0.0, 0.0, 0.0]);
    let (_, s) = step(&mut env, 1);
    assert_eq!(s, Step::success(0.0));
    // Hanging down with no torque: cut at 500.
    env.set_state([0.0; 4]);
    let n = (1..=1000).find(|_| step(&mut env, 1).1.status.is_done()).unwrap();
    assert_eq!(n, 500);
    // Velocities stay within their bounds.
    env.set_state([0.0, 0.0, 100.0, 100.0]);
    let (obs, _) = step(&mut env, 2);
    assert!(obs[4].abs() <= 4.0 * std::f64::consts::PI && obs[5].abs() <= 9.0 * std::f64::consts::PI);
}

#[test]
fn cliff_walking_pays_the_cliff_and_the_shortest_safe_path_returns_minus_13() {
    let mut env = CliffWalking::new();
    let mut rng = rng_from_seed(1);
    let mut obs = Vec::new();
    env.reset(&mut rng, &mut obs);
    assert_eq!(obs, vec![3.0, 0.0]);
    let (obs, s) = step(&mut env, 1);
    assert_eq!(
        (obs, s),
        (vec![3.0, 0.0], Step::running(-100.0)),
        "the cliff sends the walker back"
    );
    let (obs, _) = step(&mut env, 3);
    assert_eq!(obs, vec![3.0, 0.0], "the border stops a move");
    let mut ret = 0.0;
    let path = std::iter::once(0)
        .chain(std::iter::repeat_n(1, 11))
        .chain(std::iter::once(2));
    let mut last = Step::running(0.0);
    for a in path {
        last = step(&mut env, a).1;
        ret += last.reward;
    }
    assert_eq!((ret, last), (-13.0, Step::success(-1.0)));
    let mut short = CliffWalking::with_max_steps(3);
    short.set_position(0, 0);
    let n = (1..=10).find(|_| step(&mut short, 0).1.status.is_done()).unwrap();
    assert_eq!(n, 3);
}

#[test]
fn frozen_lake_holes_end_the_episode_and_the_ice_slips_one_way_in_three() {
    let mut env = FrozenLake::with_slippery(false);
    env.set_position(2, 2);
    let (obs, s) = step(&mut env, 2);
    assert_eq!((obs, s), (vec![2.0, 3.0], Step::terminated(0.0)), "(2, 3) is a hole");
    env.set_position(7, 6);
    let (_, s) = step(&mut env, 2);
    assert_eq!(s, Step::success(1.0));
    // Slippery: from (4, 4) moving down lands down, left or right, each 1/3.
    let mut env = FrozenLake::new();
    let mut rng = rng_from_seed(9);
    let mut counts = std::collections::BTreeMap::new();
    let n = 30_000;
    for _ in 0..n {
        env.set_position(4, 4);
        let mut obs = Vec::new();
        env.step(1, &mut rng, &mut obs);
        *counts.entry((obs[0] as i64, obs[1] as i64)).or_insert(0) += 1;
    }
    assert_eq!(counts.keys().copied().collect::<Vec<_>>(), vec![(4, 3), (4, 5), (5, 4)]);
    for (&cell, &c) in &counts {
        let p = c as f64 / n as f64;
        assert!((p - 1.0 / 3.0).abs() < 0.015, "{cell:?}: {p}");
    }
}

#[test]
fn the_discrete_tasks_exact_optima() {
    use utree_envs::classic::exact::{optimal_return, CliffModel, LakeModel};
    // CliffWalking: the shortest safe path, 13 steps at -1.
    let cliff = optimal_return(&CliffModel { max_steps: 500 }).unwrap();
    assert!((cliff + 13.0).abs() < 1e-9, "cliff optimum {cliff}");
    // FrozenLake 8x8 slippery within 200 steps: a success probability,
    // below 1 (the slips reach holes from some cells whatever the policy)
    // and well above the 0.57 of the best learner in the suite.
    let lake = optimal_return(&LakeModel::default()).unwrap();
    assert!((0.85..0.99).contains(&lake), "lake optimum {lake}");
    // Without slips every step goes where chosen: the goal is sure.
    assert!(lake < 1.0 - 1e-6);
    println!("exact optima: cliff {cliff}, lake {lake:.4}");
}
