//! CQI's rules: thresholds, utility, parameters and traces.

use super::*;
use crate::env::Feature;
use crate::rng::rng_from_seed;

/// A CQI learner on `x` in `[0, 10]` with two actions, split at `x = 5`
/// by hand, that never splits again.
fn two_leaves(lambda: f64, epsilon: f64) -> Cqi {
    let spec = EnvSpec {
        name: "chain".into(),
        features: vec![Feature::continuous("x", 0.0, 10.0)],
        actions: vec!["a".into(), "b".into()],
    };
    let p = CqiParams {
        lambda,
        epsilon: EpsilonSchedule {
            start: epsilon,
            decay: 1.0,
            min: epsilon,
            hold: None,
        },
        bar_reset: 1e12,
        bar_decay: 1.0,
        ..CqiParams::default()
    };
    let mut c = Cqi::new(&spec, p.check().unwrap()).unwrap();
    c.tree.split(0, 0, 5.0, 0.0, ChildQ::CopyParent).unwrap();
    c.leaves.push(LeafState::default());
    c
}

#[test]
fn traces_carry_a_reward_back_to_the_leaf_before() {
    for (lambda, expected) in [(0.0, 0.0), (0.9, 0.1 * 0.95 * 0.9)] {
        let mut c = two_leaves(lambda, 0.0);
        let rng = &mut rng_from_seed(1);
        let (left, right) = (c.tree.lookup(&[2.0]), c.tree.lookup(&[7.0]));
        let a = c.begin_episode(&[2.0], rng);
        let b = c.observe(&[2.0], a, Step::running(0.0), &[7.0], rng);
        c.observe(&[7.0], b, Step::terminated(1.0), &[7.0], rng);
        assert_eq!(c.tree.q(right)[b], 0.1, "lambda {lambda}");
        assert!(
            (c.tree.q(left)[a] - expected).abs() < 1e-12,
            "lambda {lambda}: {:?}",
            c.tree.q(left)
        );
    }
}

#[test]
fn an_exploratory_action_cuts_the_traces() {
    let mut c = two_leaves(0.9, 0.5);
    let rng = &mut rng_from_seed(7);
    // Distinct values, so that the greedy action is unique everywhere.
    c.tree.set_q_row(0, &[1.0, 0.0]);
    c.tree.set_q_row(1, &[0.0, 1.0]);
    let mut obs = 2.0;
    let mut action = c.begin_episode(&[obs], rng);
    let (mut cut, mut kept) = (0, 0);
    for i in 0..200 {
        let next = if i % 3 == 0 { 7.0 } else { 2.0 };
        action = c.observe(&[obs], action, Step::running(0.0), &[next], rng);
        let greedy = argmax(c.tree.q(c.tree.lookup(&[next])));
        assert_eq!(c.traces.is_empty(), action != greedy, "step {i}");
        if action == greedy {
            kept += 1;
        } else {
            cut += 1;
        }
        obs = next;
    }
    assert!(cut > 10 && kept > 10, "{cut} cut, {kept} kept");
}

#[test]
fn thresholds_sit_between_distinct_values_with_room_on_each_side() {
    let col: Vec<f64> = (0..32).map(f64::from).collect();
    let t = threshold_near(&col, 16, false).unwrap();
    assert!(t > 15.0 && t < 16.0);
    // A column of one value has no threshold.
    assert_eq!(threshold_near(&[1.0; 32], 16, false), None);
    // Near the end, the threshold moves inward to keep an eighth aside.
    let t = threshold_near(&col, 31, false).unwrap();
    assert!(t < 28.0, "{t}");
    let ints = [0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
    assert_eq!(threshold_near(&ints, 4, true), Some(1.5));
}

#[test]
fn utility_is_the_visit_weighted_gain_over_the_leafs_greedy_action() {
    let c = Candidate {
        feature: 0,
        threshold: 0.0,
        q: vec![1.0, 3.0, 2.0, 0.0],
        visits: [0.25, 0.75],
    };
    // Greedy action 0: the left side gains 2, the right side none.
    assert_eq!(c.utility(2, 0), 0.5);
    assert_eq!(c.utility(2, 1), 0.75 * 2.0);
}

/// A change of one parameter.
type Setter = fn(&mut CqiParams);

#[test]
fn bad_parameters_are_refused_with_their_name() {
    let cases: [(Setter, &str); 6] = [
        (|p| p.visit_decay = 1.0, "visit_decay"),
        (|p| p.bar_reset = 0.0, "bar_reset"),
        (|p| p.bar_decay = 0.0, "bar_decay"),
        (|p| p.splits_per_feature = 0, "splits_per_feature"),
        (|p| p.reservoir = 1, "reservoir"),
        (|p| p.lambda = 1.5, "lambda"),
    ];
    for (set, name) in cases {
        let mut p = CqiParams::default();
        set(&mut p);
        let e = p.check().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}
