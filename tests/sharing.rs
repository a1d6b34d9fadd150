//! What a split keeps of the parent's experience: children re-estimated by
//! sample backups (`child_backups`) and the parent's running value shared
//! with its children (`parent_prior`).

mod common;

use common::{constant_epsilon, continuous_corridor as corridor};
use utree::prelude::*;

/// One continuous feature `x` in `[0, 1]` and two actions.
fn line_spec() -> EnvSpec {
    EnvSpec {
        name: "line".into(),
        features: vec![Feature::continuous("x", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    }
}

/// A one-leaf tree fed 50 terminal samples: action 0 pays `x` below 0.5
/// and `2x` above, action 1 (the last two samples) pays `x + 1`. KS at
/// threshold 0 splits it at the first processing phase.
fn fed(p: UTreeParams) -> UTree<Ks, BiasedStore> {
    let p = p.threshold(0.0).capacity(60).min_leaf_samples(40).check().unwrap();
    let mut agent: UTree<Ks, BiasedStore> = UTree::new(&line_spec(), p, Ks::new()).unwrap();
    let mut rng = rng_from_seed(3);
    for i in 0..50 {
        let x = (i as f64 + 0.5) / 50.0;
        let a = usize::from(i >= 48);
        let r = if x < 0.5 { x } else { 2.0 * x } + a as f64;
        agent.begin_episode(&[x], &mut rng);
        agent.observe(&[x], a, Step::terminated(r), &[x], &mut rng);
    }
    agent
}

/// On terminal samples `V(T) = r` whatever the Q-values, so one sample
/// backup sets each child's `Q(a)` to its side's mean reward of action `a`,
/// and keeps the copied parent's where a side holds fewer than `min_side`.
#[test]
fn a_sample_backup_sets_each_child_to_its_sides_mean() {
    let mut agent = fed(UTreeParams::new().child_backups(1));
    let parent = agent.tree().q(0).to_vec();
    let best = agent.evaluate_leaf(0).expect("a candidate");
    assert_eq!(agent.process().unwrap(), 1);
    for (side, x) in [(0, 0.0), (1, 1.0)] {
        let leaf = agent.tree().lookup(&[x]);
        let (mut sum, mut n) = (0.0, 0);
        for i in 0..48 {
            let x = (i as f64 + 0.5) / 50.0;
            if usize::from(x > best.threshold) == side {
                sum += if x < 0.5 { x } else { 2.0 * x };
                n += 1;
            }
        }
        let q = agent.tree().q(leaf);
        assert!(
            (q[0] - sum / n as f64).abs() < 1e-12,
            "side {side}: {} vs {}",
            q[0],
            sum / n as f64
        );
        assert_eq!(q[1], parent[1], "side {side} keeps the parent's Q(1): too few samples");
    }
    // Without backups the children copy the parent.
    let mut copied = fed(UTreeParams::new());
    assert_eq!(copied.process().unwrap(), 1);
    assert_eq!(copied.tree().q(copied.tree().lookup(&[0.0])), &parent[..]);
}

/// After a split the parent's row keeps learning from both children, and
/// each child acts on `(n Q_own + k Q_parent) / (n + k)`.
#[test]
fn a_shared_parent_learns_from_both_children_and_hands_over() {
    let k = 10.0;
    let mut agent = fed(UTreeParams::new().parent_prior(k));
    let alpha = agent.params().alpha;
    let p0 = agent.tree().q(0)[0];
    assert_eq!(agent.process().unwrap(), 1);
    let (l, r) = (agent.tree().lookup(&[0.0]), agent.tree().lookup(&[1.0]));
    assert_ne!(l, r);
    // Both children start on the parent's value.
    assert_eq!(agent.tree().q(l)[0], p0);
    assert_eq!(agent.tree().q(r)[0], p0);
    let mut rng = rng_from_seed(4);
    // A step in the left child moves its own row and the parent's: both
    // started at p0, so the left blend is their common value, and the right
    // child, which took no step, moves with its parent.
    agent.begin_episode(&[0.0], &mut rng);
    agent.observe(&[0.0], 0, Step::terminated(5.0), &[0.0], &mut rng);
    let parent = p0 + alpha * (5.0 - p0);
    assert!((agent.tree().q(l)[0] - parent).abs() < 1e-12);
    assert!(
        (agent.tree().q(r)[0] - parent).abs() < 1e-12,
        "the sibling shares the parent's learning"
    );
    // A step in the right child: its own row (from p0) and the parent's.
    agent.begin_episode(&[1.0], &mut rng);
    agent.observe(&[1.0], 0, Step::terminated(-1.0), &[1.0], &mut rng);
    let own_r = p0 + alpha * (-1.0 - p0);
    let parent = parent + alpha * (-1.0 - parent);
    let own_l = p0 + alpha * (5.0 - p0);
    let want_r = (own_r + k * parent) / (1.0 + k);
    let want_l = (own_l + k * parent) / (1.0 + k);
    assert!((agent.tree().q(r)[0] - want_r).abs() < 1e-12);
    assert!((agent.tree().q(l)[0] - want_l).abs() < 1e-12);
    // Action 1 was never taken since the split: it stays at the parent's.
    assert_eq!(agent.tree().q(l)[1], agent.tree().q(r)[1]);
}

/// With values summed along the path, a step fits the root to the target
/// and the leaf's correction to what the root leaves; the sibling's value
/// moves with the root.
#[test]
fn path_values_fit_the_root_then_the_leaf() {
    let mut agent = fed(UTreeParams::new().path_values(true));
    let alpha = agent.params().alpha;
    let p0 = agent.tree().q(0)[0];
    assert_eq!(agent.process().unwrap(), 1);
    let (l, r) = (agent.tree().lookup(&[0.0]), agent.tree().lookup(&[1.0]));
    assert_eq!((agent.tree().q(l)[0], agent.tree().q(r)[0]), (p0, p0));
    let mut rng = rng_from_seed(4);
    agent.begin_episode(&[0.0], &mut rng);
    agent.observe(&[0.0], 0, Step::terminated(5.0), &[0.0], &mut rng);
    agent.end_episode(&mut rng).unwrap();
    let root = p0 + alpha * (5.0 - p0);
    let left = root + alpha * (5.0 - root);
    assert!((agent.tree().q(l)[0] - left).abs() < 1e-12);
    assert!(
        (agent.tree().q(r)[0] - root).abs() < 1e-12,
        "the sibling moves with the root"
    );
}

fn shared() -> UTree<Sands, UnbiasedStore> {
    shared_with(UTreeParams::new().parent_prior(5.0).child_backups(2))
}

fn shared_with(p: UTreeParams) -> UTree<Sands, UnbiasedStore> {
    let p = p
        .capacity(60)
        .min_leaf_samples(40)
        .threshold(0.001)
        .epsilon(constant_epsilon(0.3))
        .check()
        .unwrap();
    UTree::new(corridor().spec(), p, Sands::new(0.1).unwrap()).unwrap()
}

/// Sharing and backups are part of the seeded run: the same seed gives
/// the same learner, and a checkpoint resumes bit-identically.
#[test]
fn sharing_is_reproducible_and_survives_a_checkpoint() {
    check_replay(shared, "\"shared\"");
    check_replay(|| shared_with(UTreeParams::new().path_values(true)), "\"path\"");
}

fn check_replay(make: impl Fn() -> UTree<Sands, UnbiasedStore>, field: &str) {
    let run_once = || {
        let mut agent = make();
        Trainer::new(200).seed(9).run(&mut corridor(), &mut agent).unwrap();
        agent
    };
    let (mut agent, other) = (run_once(), run_once());
    assert!(agent.stats().leaves > 1, "the corridor's values differ along x");
    let saved = agent.to_json().unwrap();
    assert_eq!(saved, other.to_json().unwrap());
    assert!(saved.contains(field));
    let mut back: UTree<Sands, UnbiasedStore> = UTree::from_json(&saved).unwrap();
    assert_eq!(back.to_json().unwrap(), saved);
    Trainer::new(20).seed(10).run(&mut corridor(), &mut agent).unwrap();
    Trainer::new(20).seed(10).run(&mut corridor(), &mut back).unwrap();
    assert_eq!(agent.to_json().unwrap(), back.to_json().unwrap());
    // Without sharing the field is left out of the file.
    let plain = UTreeParams::new().check().unwrap();
    let fresh: UTree<Sands, UnbiasedStore> = UTree::new(corridor().spec(), plain, Sands::new(0.1).unwrap()).unwrap();
    assert!(!fresh.to_json().unwrap().contains(field));
}

#[test]
fn a_bad_prior_or_one_with_traces_is_refused() {
    for k in [-1.0, f64::NAN, f64::INFINITY] {
        let e = UTreeParams::new().parent_prior(k).check().unwrap_err().to_string();
        assert!(e.contains("parent_prior"), "{e}");
    }
    let e = UTreeParams::new()
        .parent_prior(5.0)
        .lambda(0.5)
        .check()
        .unwrap_err()
        .to_string();
    assert!(e.contains("one-step SARSA"), "{e}");
    assert!(UTreeParams::new().parent_prior(5.0).check().is_ok());
    let e = UTreeParams::new()
        .path_values(true)
        .parent_prior(5.0)
        .check()
        .unwrap_err()
        .to_string();
    assert!(e.contains("path_values"), "{e}");
}
