//! Compaction of frozen trees: on random trees (random specs, random
//! splits, Q-values from a few levels so that sides often act alike) the
//! compacted policy acts as the tree on every observation tried, keeps no
//! split whose sides act alike, never grows, conserves visits, is
//! idempotent and survives saving; by hand, a merged leaf holds the
//! visit-weighted mean of its leaves and gets back their lowest id.

mod common;

use common::{random_observations, sands_agent};
use proptest::prelude::*;
use std::collections::BTreeSet;
use utree::policy::{ActMode, Frozen, FrozenTree, Policy};
use utree::prelude::*;
use utree::tree::{LeafId, Node, NodeId};
use utree_envs::grid::{GridFootball, Opponents};

/// A random spec: 1 to 3 features (continuous or discrete), 2 to 4 actions.
fn spec_strategy() -> impl Strategy<Value = EnvSpec> {
    (prop::collection::vec(prop::bool::ANY, 1..4), 2usize..5).prop_map(|(kinds, actions)| EnvSpec {
        name: "random".into(),
        features: kinds
            .iter()
            .enumerate()
            .map(|(i, &continuous)| {
                if continuous {
                    Feature::continuous(format!("c{i}"), -1.0, 1.0)
                } else {
                    Feature::discrete(format!("d{i}"), 0, 7)
                }
            })
            .collect(),
        actions: (0..actions).map(|a| format!("a{a}")).collect(),
    })
}

/// What a random tree is made of: splits (leaf pick, feature pick, where
/// in the range), and per leaf a Q-row pick and a visit count.
#[derive(Debug, Clone)]
struct Recipe {
    spec: EnvSpec,
    splits: Vec<(usize, usize, f64)>,
    rows: Vec<(Vec<u8>, u64)>,
}

fn recipe() -> impl Strategy<Value = Recipe> {
    (
        spec_strategy(),
        prop::collection::vec((0usize..64, 0usize..8, 0.05f64..0.95), 0..40),
        prop::collection::vec((prop::collection::vec(0u8..3, 4), 0u64..6), 41),
    )
        .prop_map(|(spec, splits, rows)| Recipe { spec, splits, rows })
}

/// The tree of a recipe, frozen without compaction. Q-values come from
/// three levels, so rows often share their greedy action (and tie).
fn build(r: &Recipe) -> FrozenTree {
    let mut t: Tree<BiasedStore> = Tree::new(&r.spec, 4).unwrap();
    for &(leaf, f, at) in &r.splits {
        let leaf = (leaf % t.n_leaves()) as LeafId;
        let f = f % r.spec.n_features();
        let threshold = match r.spec.features[f].kind {
            FeatureKind::Continuous { low, high } => low + at * (high - low),
            FeatureKind::Discrete { min, max } => (min as f64 + at * (max - min) as f64).floor() + 0.5,
        };
        t.split(leaf, f, threshold, 1.0, ChildQ::CopyParent).unwrap();
    }
    let a = r.spec.n_actions();
    for l in 0..t.n_leaves() {
        let (levels, visits) = &r.rows[l];
        let row: Vec<f64> = levels[..a].iter().map(|&v| f64::from(v) * 0.5 - 0.3).collect();
        t.set_q_row(l as LeafId, &row);
        for _ in 0..*visits {
            t.count_visit(l as LeafId);
        }
    }
    FrozenTree::from_tree(&t, "sands", serde_json::Value::Null)
}

/// The greedy actions of the leaves under `node`.
fn actions_under(t: &FrozenTree, node: NodeId, out: &mut BTreeSet<usize>) {
    match t.nodes()[node as usize] {
        Node::Leaf { leaf } => {
            out.insert(t.greedy(leaf));
        }
        Node::Split { left, right, .. } => {
            actions_under(t, left, out);
            actions_under(t, right, out);
        }
    }
}

fn total_visits(t: &FrozenTree) -> u64 {
    (0..t.n_leaves() as LeafId).map(|l| t.visits(l)).sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_compacted_tree_acts_alike_and_keeps_no_split_that_changes_nothing(r in recipe(), seed in 0u64..1000) {
        let t = build(&r);
        let c = t.compacted();
        // The same action, and values whose greedy action it is, everywhere.
        for o in random_observations(&r.spec, 500, seed) {
            let a = t.act(&o).unwrap();
            prop_assert_eq!(c.act(&o).unwrap(), a);
            prop_assert_eq!(utree::q::argmax(c.action_values(&o).unwrap().unwrap()), a);
        }
        // Every split left has two greedy actions below it, so no split
        // has two leaves of one action as children.
        for (n, node) in c.nodes().iter().enumerate() {
            if let Node::Split { left, right, .. } = *node {
                let mut acts = BTreeSet::new();
                actions_under(&c, n as NodeId, &mut acts);
                prop_assert!(acts.len() >= 2, "split {} has one action below it", n);
                if let (Node::Leaf { leaf: l }, Node::Leaf { leaf: rr }) = (c.nodes()[left as usize], c.nodes()[right as usize]) {
                    prop_assert_ne!(c.greedy(l), c.greedy(rr));
                }
            }
        }
        prop_assert!(c.n_leaves() <= t.n_leaves());
        prop_assert_eq!(c.nodes().len(), 2 * c.n_leaves() - 1);
        prop_assert_eq!(c.learned_leaves(), t.n_leaves());
        prop_assert_eq!(total_visits(&c), total_visits(&t));
        // Idempotent, and saved and loaded as it is.
        prop_assert_eq!(&c.compacted(), &c);
        let json = c.to_json().unwrap();
        let back = FrozenTree::from_json(&json).unwrap();
        prop_assert_eq!(&back, &c);
        prop_assert_eq!(back.to_json().unwrap(), json);
    }

    #[test]
    fn a_tree_of_one_greedy_action_compacts_to_one_leaf(r in recipe()) {
        let mut r = r;
        for (row, _) in &mut r.rows {
            row[1] = 3;
        }
        let t = build(&r);
        let c = t.compacted();
        prop_assert_eq!(c.n_leaves(), 1);
        prop_assert_eq!(c.greedy(0), 1);
        prop_assert_eq!(c.visits(0), total_visits(&t));
    }
}

/// A tree over `x` in [0, 4] with 2 actions: the root splits at 2; its
/// right side at 3, whose left side at 2.5. Leaf ids as the splits give
/// them (a left child keeps its parent's): 0 (x <= 2), 1 ((2, 2.5]), 2
/// (x > 3), 3 ((2.5, 3]).
fn hand_tree(rows: [[f64; 2]; 4], visits: [u64; 4]) -> FrozenTree {
    let spec = EnvSpec {
        name: "hand".into(),
        features: vec![Feature::continuous("x", 0.0, 4.0)],
        actions: vec!["left".into(), "right".into()],
    };
    let mut t: Tree<BiasedStore> = Tree::new(&spec, 4).unwrap();
    let (_, r) = t.split(0, 0, 2.0, 1.0, ChildQ::CopyParent).unwrap();
    let (rl, _) = t.split(r, 0, 3.0, 1.0, ChildQ::CopyParent).unwrap();
    t.split(rl, 0, 2.5, 1.0, ChildQ::CopyParent).unwrap();
    for (l, (row, v)) in rows.iter().zip(visits).enumerate() {
        t.set_q_row(l as LeafId, row);
        for _ in 0..v {
            t.count_visit(l as LeafId);
        }
    }
    FrozenTree::from_tree(&t, "sands", serde_json::Value::Null)
}

#[test]
fn a_merged_leaf_holds_the_visit_weighted_mean_and_the_sum_of_visits() {
    // Leaves 1, 2, 3 (x > 2) act `right`; leaf 0 acts `left`.
    let t = hand_tree([[1.0, 0.0], [0.0, 4.0], [0.0, 1.0], [2.0, 3.0]], [5, 1, 2, 1]);
    assert_eq!(t.n_leaves(), 4);
    let c = t.compacted();
    assert_eq!(c.n_leaves(), 2);
    assert_eq!(c.learned_leaves(), 4);
    // The root keeps its split; its right side is one leaf, id 1, the
    // lowest of the three it merges.
    assert!(matches!(c.nodes()[0], Node::Split { threshold: 2.0, .. }));
    assert_eq!(c.leaf(&[3.5]).unwrap(), 1);
    assert_eq!(c.leaf(&[1.0]).unwrap(), 0);
    assert_eq!(c.visits(1), 4);
    let (w1, w2, w3) = (0.25, 0.5, 0.25);
    let mean = [w1 * 0.0 + w2 * 0.0 + w3 * 2.0, w1 * 4.0 + w2 * 1.0 + w3 * 3.0];
    assert_eq!(c.action_values(&[3.5]).unwrap().unwrap(), &mean);
    // The unmerged leaf keeps its row and visits.
    assert_eq!(c.action_values(&[1.0]).unwrap().unwrap(), &[1.0, 0.0]);
    assert_eq!(c.visits(0), 5);
    // Without visits, the plain mean.
    let c = hand_tree([[1.0, 0.0], [0.0, 4.0], [0.0, 1.0], [2.0, 3.0]], [0; 4]).compacted();
    let third = 1.0 / 3.0;
    let mean = [
        third * 0.0 + third * 0.0 + third * 2.0,
        third * 4.0 + third * 1.0 + third * 3.0,
    ];
    assert_eq!(c.action_values(&[3.5]).unwrap().unwrap(), &mean);
}

#[test]
fn merging_stops_where_the_actions_differ() {
    // Leaves 1 and 3 act `right` and merge; leaf 2 beside them acts
    // `left`, so the split at 3 stays, and so does the root.
    let t = hand_tree([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, 1.0]], [1; 4]);
    let c = t.compacted();
    assert_eq!(c.n_leaves(), 3);
    assert_eq!(c.nodes().len(), 5);
    for x in [0.5, 2.2, 2.7, 3.5] {
        assert_eq!(c.act(&[x]).unwrap(), t.act(&[x]).unwrap());
    }
    // The merged leaf (2, 3] gets back id 1, the leaf it grew from; x > 3
    // keeps the next, 2.
    assert_eq!(c.leaf(&[2.2]).unwrap(), 1);
    assert_eq!(c.leaf(&[2.7]).unwrap(), 1);
    assert_eq!(c.leaf(&[3.5]).unwrap(), 2);
}

#[test]
fn a_tree_with_nothing_to_merge_compacts_to_itself() {
    // Leaves 1 and 3, the only siblings that are both leaves, differ.
    let t = hand_tree([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]], [1, 2, 3, 4]);
    assert_eq!(t.compacted(), t);
}

#[test]
fn freezing_a_learner_compacts_and_a_checkpoint_freezes_alike() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 1500, 5, 100, |_, _, _| {}).unwrap();
    let whole = FrozenTree::from_tree(a.tree(), "sands", serde_json::Value::Null);
    let frozen = a.freeze();
    assert_eq!(frozen.nodes(), whole.compacted().nodes());
    assert_eq!(frozen.learned_leaves(), a.tree().n_leaves());
    assert!(
        frozen.n_leaves() < a.tree().n_leaves(),
        "a learned grid tree has sides that act alike: {} leaves of {}",
        frozen.n_leaves(),
        a.tree().n_leaves()
    );
    eprintln!(
        "grid SANDS, 1500 episodes: {} leaves learned, {} after compaction",
        a.tree().n_leaves(),
        frozen.n_leaves()
    );
    match Frozen::from_any_json(&a.to_json().unwrap()).unwrap() {
        Frozen::Tree(t) => assert_eq!(t, frozen),
        Frozen::Table(_) => panic!("a tree checkpoint freezes to a tree"),
    }
}

#[test]
fn files_without_the_new_fields_still_load() {
    let t = hand_tree([[1.0, 0.0], [0.0, 4.0], [0.0, 1.0], [2.0, 3.0]], [5, 1, 2, 1]);
    let c = t.compacted().with_mode(ActMode::Softmax { tau: 0.5 }).unwrap();
    let json = c.to_json().unwrap();
    let back = FrozenTree::from_json(&json).unwrap();
    assert_eq!((back.learned_leaves(), back.mode()), (4, ActMode::Softmax { tau: 0.5 }));
    // The body as files before compaction and modes wrote it.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    let body = v["body"]["data"].as_object_mut().unwrap();
    body.remove("learned_leaves");
    body.remove("mode");
    let old = FrozenTree::from_json(&v.to_string()).unwrap();
    assert_eq!(old.learned_leaves(), old.n_leaves());
    assert_eq!(old.mode(), ActMode::Greedy);
    // A count of learned leaves below the tree's is refused.
    v["body"]["data"]["learned_leaves"] = serde_json::json!(1);
    let e = FrozenTree::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("learned with 1 leaves but holds 2"), "{e}");
}
