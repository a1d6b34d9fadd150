//! The learners' options beyond the paper: re-evaluation after new samples,
//! a leaf cap, eligibility traces (lambda), multi-step samples, and the
//! Q-values a split's children start with.

mod common;

use common::{constant_epsilon, Corridor};
use utree::prelude::*;
use utree_envs::grid::{GridFootball, Opponents};

/// The re-evaluation policy: a leaf is evaluated only once it gained
/// `reevaluate_after` samples since its last evaluation. Evaluations drop,
/// the tree still learns, and every leaf's fresh count stays below the
/// trigger after a processing phase (or the leaf is too small to evaluate).
#[test]
fn reevaluate_after_skips_evaluations_of_leaves_with_few_new_samples() {
    let run = |r: u32| {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).reevaluate_after(r).check().unwrap();
        let mut a = UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        let log = train(&mut env, &mut a, 15_000, 1, 1000, |_, _, _| {}).unwrap();
        let mut full = 0;
        for l in 0..a.tree().n_leaves() as u32 {
            let leaf = a.tree().leaf(l);
            assert!(
                leaf.fresh < r || leaf.samples.len() < 240,
                "leaf {l}: {} fresh",
                leaf.fresh
            );
            full += usize::from(leaf.samples.len() >= 240);
        }
        assert!(full > 0, "no leaf is big enough to be evaluated");
        a.tree().check_invariants().unwrap();
        (
            a.process_stats().evaluations,
            log.mean_length_last(0.1),
            a.tree().n_leaves(),
        )
    };
    let (e1, m1, _) = run(1);
    let (e12, m12, leaves12) = run(12);
    assert!(e12 * 4 < e1, "evaluations {e12} vs {e1}");
    assert!(leaves12 > 20, "{leaves12} leaves");
    assert!(m1 < 30.0 && m12 < 30.0, "moves {m1} / {m12}");
}

/// A leaf cap: the tree grows to exactly the cap (an uncapped tree grows
/// past it on the same run), then stops evaluating leaves, and keeps
/// learning its Q-values.
#[test]
fn max_leaves_caps_the_tree_and_stops_its_evaluations() {
    let run = |cap: Option<usize>, episodes: usize| {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).max_leaves(cap).check().unwrap();
        let mut a = UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        train(&mut env, &mut a, episodes, 1, 1000, |_, _, _| {}).unwrap();
        a.tree().check_invariants().unwrap();
        a
    };
    let free = run(None, 5_000);
    assert!(free.tree().n_leaves() > 30, "{} leaves", free.tree().n_leaves());
    let capped = run(Some(12), 5_000);
    assert_eq!(capped.tree().n_leaves(), 12);
    // Once full, a longer run makes no further evaluations.
    let capped_longer = run(Some(12), 5_500);
    assert_eq!(capped_longer.tree().n_leaves(), 12);
    assert_eq!(
        capped_longer.process_stats().evaluations,
        capped.process_stats().evaluations,
        "a full tree is not evaluated"
    );
    assert_ne!(
        capped_longer.to_json().unwrap(),
        capped.to_json().unwrap(),
        "the Q-values keep learning"
    );
}

/// A corridor `x = 0..=5` from 0 to a +1 goal at 5 (no step cost).
fn chain() -> Corridor {
    Corridor::new(
        "chain",
        Feature::discrete("x", 0, 5),
        &[("left", -1.0), ("right", 1.0)],
        0.0,
    )
}

#[test]
fn sarsa_lambda_carries_a_goal_back_to_the_start_in_one_episode() {
    let q_start = |lambda: f64| {
        let mut env = chain();
        let eps = constant_epsilon(0.0);
        let p = SarsaParams::new()
            .gamma(0.99)
            .epsilon(eps)
            .lambda(lambda)
            .check()
            .unwrap();
        let mut a = Sarsa::new(env.spec(), p).unwrap();
        train(&mut env, &mut a, 1, 3, 1, |_, _, _| {}).unwrap();
        (a.q_values(&[0.0]), a.q_values(&[4.0]))
    };
    // One-step SARSA: only the last pair before the goal learns.
    let (start, last) = q_start(0.0);
    assert_eq!(start, vec![0.0, 0.0]);
    assert!(last[1] > 0.0);
    // SARSA(1): the goal reaches the start state at once, discounted.
    let (start, last) = q_start(1.0);
    assert!(start.iter().any(|&q| q > 0.0), "{start:?}");
    assert!(last[1] > start.iter().cloned().fold(0.0, f64::max));
    assert!(SarsaParams::new().lambda(1.5).check().is_err());
    assert!(UTreeParams::new().lambda(-0.5).check().is_err());
}

#[test]
fn utree_lambda_is_deterministic_and_learns() {
    let run = || {
        let mut env = GridFootball::with_opponents(Opponents::Static);
        let p = UTreeParams::new().threshold(0.01).lambda(0.8).check().unwrap();
        let mut a: UTree<Sands, UnbiasedStore> = UTree::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap();
        let log = train(&mut env, &mut a, 8000, 5, 1000, |_, _, _| {}).unwrap();
        a.tree().check_invariants().unwrap();
        (log.mean_length_last(0.1), a.to_json().unwrap())
    };
    let (m1, t1) = run();
    let (m2, t2) = run();
    assert_eq!(m1.to_bits(), m2.to_bits());
    assert_eq!(t1, t2);
    assert!(m1 < 40.0, "{m1}");
}

/// Multi-step samples (`sample_steps`, not in the paper): each stored
/// sample holds the discounted return of the next k steps and bootstraps
/// with gamma^k; at the end of an episode the last samples are shorter,
/// terminal (0) or bootstrapping from the final observation (truncation).
#[test]
fn multi_step_samples_hold_k_step_returns() {
    for truncated in [false, true] {
        let spec = EnvSpec {
            name: "line".into(),
            features: vec![Feature::discrete("t", 0, 10)],
            actions: vec!["a".into(), "b".into()],
        };
        let p = UTreeParams::new()
            .gamma(0.5)
            .sample_steps(3)
            .epsilon(constant_epsilon(0.0))
            .check()
            .unwrap();
        let mut agent = UTree::<_, UnbiasedStore>::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
        let mut rng = utree::rng::rng_from_seed(1);
        agent.begin_episode(&[0.0], &mut rng);
        for t in 0..5 {
            let r = (t + 1) as f64;
            let step = match (t, truncated) {
                (4, false) => Step::terminated(r),
                (4, true) => Step::truncated(r),
                _ => Step::running(r),
            };
            agent.observe(&[t as f64], 1, step, &[(t + 1) as f64], &mut rng);
        }
        let tree = agent.tree();
        let b = &tree.leaf(0).samples;
        let got: Vec<(f64, f64, u8, f64)> = (0..b.len())
            .map(|i| {
                (
                    b.obs(tree.coder(), i)[0],
                    b.reward(i),
                    b.steps(i),
                    b.next_obs(tree.coder(), i)[0],
                )
            })
            .collect();
        let want = if truncated {
            vec![
                (0.0, 2.75, 3, 3.0),
                (1.0, 4.5, 3, 4.0),
                (2.0, 6.25, 3, 5.0),
                (3.0, 6.5, 2, 5.0),
                (4.0, 5.0, 1, 5.0),
            ]
        } else {
            vec![
                (0.0, 2.75, 3, 3.0),
                (1.0, 4.5, 3, 4.0),
                (2.0, 6.25, 0, 5.0),
                (3.0, 6.5, 0, 5.0),
                (4.0, 5.0, 0, 5.0),
            ]
        };
        assert_eq!(got, want, "truncated: {truncated}");
    }
    assert!(UTreeParams::new().sample_steps(0).check().is_err());
}

/// One continuous feature `x` in `[0, 1]` and two actions.
fn line_spec() -> EnvSpec {
    EnvSpec {
        name: "line".into(),
        features: vec![Feature::continuous("x", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    }
}

/// With `ChildQ::SampleMean`, each child of a split starts with the mean
/// `V(T)` of its side's samples per action (terminal samples: `V(T) = r`),
/// and keeps the parent's `Q(a)` for an action with fewer than `min_side`
/// samples on its side.
#[test]
fn sample_mean_children_start_at_their_sides_sample_means() {
    let spec = line_spec();
    let p = UTreeParams::new()
        .threshold(0.0)
        .capacity(60)
        .min_leaf_samples(40)
        .child_q(ChildQ::SampleMean)
        .check()
        .unwrap();
    // KS scores any split of differing value distributions above 0.
    let mut agent: UTree<Ks, BiasedStore> = UTree::new(&spec, p, Ks::new()).unwrap();
    let mut rng = rng_from_seed(3);
    // Action 0 pays x below 0.5 and 2x above; action 1 is taken twice only
    // (fewer than `min_side` on any side), so both children keep Q(1).
    let sample = |i: usize| {
        let x = (i as f64 + 0.5) / 50.0;
        let a = usize::from(i >= 48);
        (x, a, if x < 0.5 { x } else { 2.0 * x } + a as f64)
    };
    for i in 0..50 {
        let (x, a, r) = sample(i);
        agent.begin_episode(&[x], &mut rng);
        agent.observe(&[x], a, Step::terminated(r), &[x], &mut rng);
    }
    let parent_q1 = agent.tree().q(0)[1];
    let best = agent.evaluate_leaf(0).expect("a candidate");
    let mut expect = [[(0.0, 0usize); 2]; 2];
    for i in 0..50 {
        let (x, a, r) = sample(i);
        let side = usize::from(x > best.threshold);
        expect[side][a].0 += r;
        expect[side][a].1 += 1;
    }
    assert_eq!(agent.process().unwrap(), 1);
    let (l, r) = (agent.tree().lookup(&[0.0]), agent.tree().lookup(&[1.0]));
    assert_ne!(l, r);
    let (mut means, mut kept) = (0, 0);
    for (side, leaf) in [(0, l), (1, r)] {
        for (a, &(sum, n)) in expect[side].iter().enumerate() {
            let q = agent.tree().q(leaf)[a];
            if n >= 3 {
                means += 1;
                assert!(
                    (q - sum / n as f64).abs() < 1e-12,
                    "side {side} action {a}: {q} vs {}",
                    sum / n as f64
                );
            } else {
                kept += 1;
                assert_eq!(q, parent_q1, "side {side} action {a} keeps the parent's Q");
            }
        }
    }
    assert_eq!((means, kept), (2, 2), "each side has one sample mean and one kept Q");
    assert!("mean".parse::<ChildQ>().unwrap() == ChildQ::SampleMean);
    let e = "average".parse::<ChildQ>().unwrap_err().to_string();
    assert!(e.contains("`copy`"), "{e}");
}
