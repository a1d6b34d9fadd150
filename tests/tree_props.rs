//! Property tests of the tree's invariants: leaves partition the space,
//! every sample is in exactly one leaf, stores never exceed capacity.

use proptest::prelude::*;
use utree::env::{EnvSpec, Feature};
use utree::rng::rng_from_seed;
use utree::tree::{BiasedStore, SampleStore, UnbiasedStore};
use utree::tree::{ChildQ, Node, Tree, TreeView};

fn spec() -> EnvSpec {
    EnvSpec {
        name: "prop".into(),
        features: vec![
            Feature::discrete("d", 0, 9),
            Feature::continuous("c", -1.0, 1.0),
            Feature::discrete("b", 0, 1),
        ],
        actions: (0..3).map(|a| format!("a{a}")).collect(),
    }
}

fn obs_strategy() -> impl Strategy<Value = Vec<f64>> {
    (0i64..10, -1.0f64..1.0, 0i64..2).prop_map(|(d, c, b)| vec![d as f64, c, b as f64])
}

fn grow<S: SampleStore>(
    samples: &[(Vec<f64>, usize)],
    splits: &[(usize, usize)],
    capacity: usize,
    seed: u64,
) -> Tree<S> {
    let spec = spec();
    let mut tree: Tree<S> = Tree::new(&spec, capacity).unwrap();
    let mut rng = rng_from_seed(seed);
    let mut si = 0;
    for (k, (o, a)) in samples.iter().enumerate() {
        let leaf = tree.lookup(o);
        tree.add_sample(leaf, o, *a, -0.01, o, false, 0, &mut rng);
        // Interleave splits with insertions.
        if k % 7 == 6 && si < splits.len() {
            let (f, pick) = splits[si];
            si += 1;
            let leaf = tree.lookup(o);
            let block = &tree.leaf(leaf).samples;
            if !block.is_empty() {
                let v = block.feature(tree.coder(), pick % block.len(), f);
                let t = if f == 1 { v } else { v + 0.5 };
                tree.split(leaf, f, t, 1.0, ChildQ::CopyParent).unwrap();
            }
        }
    }
    tree
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn leaves_partition_the_space_and_hold_their_samples(
        samples in prop::collection::vec((obs_strategy(), 0usize..3), 1..400),
        splits in prop::collection::vec((0usize..3, 0usize..1000), 0..40),
        probes in prop::collection::vec(obs_strategy(), 1..50),
        seed in 0u64..1000,
    ) {
        let tree = grow::<UnbiasedStore>(&samples, &splits, 30, seed);
        prop_assert_eq!(tree.check_invariants(), Ok(()));
        prop_assert_eq!(tree.nodes().len(), 2 * tree.n_leaves() - 1);
        // Every probe lies in the region of exactly one leaf, the one lookup finds.
        for p in &probes {
            let inside: Vec<usize> = (0..tree.n_leaves())
                .filter(|&l| {
                    let r = tree.region(tree.leaf(l as u32).node);
                    p.iter().zip(&r).all(|(&x, &(lo, hi))| x > lo && x <= hi)
                })
                .collect();
            prop_assert_eq!(inside, vec![tree.lookup(p) as usize]);
        }
        let tree = grow::<BiasedStore>(&samples, &splits, 30, seed);
        prop_assert_eq!(tree.check_invariants(), Ok(()));
    }

    #[test]
    fn splits_conserve_samples(
        samples in prop::collection::vec((obs_strategy(), 0usize..3), 1..200),
        f in 0usize..3,
        pick in 0usize..1000,
    ) {
        let spec = spec();
        let mut tree: Tree<UnbiasedStore> = Tree::new(&spec, 3000).unwrap();
        let mut rng = rng_from_seed(1);
        for (o, a) in &samples {
            tree.add_sample(0, o, *a, 0.0, o, true, 0, &mut rng);
        }
        let before = tree.stats().samples;
        let v = tree.leaf(0).samples.feature(tree.coder(), pick % before, f);
        let (l, r) = tree.split(0, f, v, 0.5, ChildQ::CopyParent).unwrap();
        prop_assert_eq!(tree.leaf(l).samples.len() + tree.leaf(r).samples.len(), before);
        prop_assert_eq!(tree.check_invariants(), Ok(()));
        let root_split = matches!(tree.nodes()[0], Node::Split { .. });
        prop_assert!(root_split);
        prop_assert_eq!(tree.q(l), tree.q(r));
    }

    #[test]
    fn stores_never_exceed_capacity(
        actions in prop::collection::vec(0usize..3, 1..2000),
        capacity in 3usize..100,
        seed in 0u64..100,
    ) {
        let spec = spec();
        let mut rng = rng_from_seed(seed);
        let mut b: Tree<BiasedStore> = Tree::new(&spec, capacity).unwrap();
        let mut u: Tree<UnbiasedStore> = Tree::new(&spec, capacity).unwrap();
        let o = [1.0, 0.0, 0.0];
        for &a in &actions {
            b.add_sample(0, &o, a, 0.0, &o, false, 0, &mut rng);
            u.add_sample(0, &o, a, 0.0, &o, false, 0, &mut rng);
            prop_assert!(b.leaf(0).samples.len() <= capacity);
            prop_assert!(u.leaf(0).samples.len() <= capacity);
        }
        prop_assert_eq!(b.leaf(0).samples.len(), actions.len().min(capacity));
        let per = capacity / 3;
        for a in 0..3 {
            let n = actions.iter().filter(|&&x| x == a).count();
            prop_assert_eq!(u.leaf(0).store.len_of(a), n.min(per));
            // The action's list: exactly its slots, in slot order.
            let block = &u.leaf(0).samples;
            let held: Vec<u16> = (0..block.len()).filter(|&i| block.action(i) == a).map(|i| i as u16).collect();
            prop_assert_eq!(u.leaf(0).store.slots_of(a), &held[..]);
        }
        prop_assert_eq!(u.check_invariants(), Ok(()));
    }
}

#[test]
fn replacement_is_uniform_over_old_samples_of_the_same_action() {
    // Unbiased store, 2 slots per action: after many inserts of action 0 the
    // action-1 samples are untouched and both action-0 slots get replaced.
    let spec = spec();
    let mut t: Tree<UnbiasedStore> = Tree::new(&spec, 6).unwrap();
    let mut rng = rng_from_seed(3);
    t.add_sample(0, &[9.0, 0.0, 1.0], 1, 7.0, &[0.0, 0.0, 0.0], true, 0, &mut rng);
    let mut hits = [0usize; 2];
    for k in 0..2000 {
        t.add_sample(
            0,
            &[k as f64 % 10.0, 0.0, 0.0],
            0,
            k as f64,
            &[0.0, 0.0, 0.0],
            true,
            0,
            &mut rng,
        );
        let b = &t.leaf(0).samples;
        if k >= 2 {
            for (slot, h) in [(1usize, 0usize), (2, 1)] {
                if b.reward(slot) == k as f64 {
                    hits[h] += 1;
                }
            }
        }
    }
    let b = &t.leaf(0).samples;
    assert_eq!((b.action(0), b.reward(0)), (1, 7.0));
    assert!(hits.iter().all(|&h| h > 850 && h < 1150), "{hits:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The compact block gives back exactly the transitions put in, through
    /// insertions, replacements and splits.
    #[test]
    fn stored_samples_round_trip(
        samples in prop::collection::vec((obs_strategy(), obs_strategy(), 0usize..3, -1.0f64..1.0), 1..300),
        seed in 0u64..1000,
    ) {
        let spec = spec();
        let mut tree: Tree<BiasedStore> = Tree::new(&spec, 64).unwrap();
        let mut rng = rng_from_seed(seed);
        for (o, n, a, r) in &samples {
            tree.add_sample(0, o, *a, *r, n, false, 0, &mut rng);
        }
        if tree.leaf(0).samples.len() > 8 {
            let v = tree.leaf(0).samples.feature(tree.coder(), 0, 1);
            tree.split(0, 1, v, 1.0, ChildQ::CopyParent).unwrap();
        }
        for leaf in tree.leaves() {
            let b = &leaf.samples;
            for i in 0..b.len() {
                let (o, n) = (b.obs(tree.coder(), i), b.next_obs(tree.coder(), i));
                let found = samples.iter().any(|(so, sn, sa, sr)| {
                    *so == o && *sn == n && *sa == b.action(i) && sr.to_bits() == b.reward(i).to_bits()
                });
                prop_assert!(found, "slot {} holds ({:?}, {:?}) that was never inserted", i, o, n);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// A tree started from the flat table's grid (`initial_bins`) is that
    /// grid: two observations share a leaf exactly when they share a cell,
    /// also outside the declared bounds (both clamp to the end bins).
    #[test]
    fn a_grid_start_is_the_flat_tables_partition(
        bins in 1usize..6,
        obs in prop::collection::vec((0i64..10, -1.5f64..1.5, 0i64..2), 2..60),
    ) {
        use utree::split::Sands;
        use utree::learn::{UTree, UTreeParams};
        use utree::learn::Discretizer;
        let spec = spec();
        let p = UTreeParams::new().initial_bins(bins).check().unwrap();
        let t = UTree::<_, UnbiasedStore>::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
        let grid = Discretizer::new(&spec, bins).unwrap();
        prop_assert_eq!(t.tree().n_leaves() as u64, grid.cells());
        prop_assert_eq!(t.grid_splits() as u64, grid.cells() - 1);
        prop_assert_eq!(t.learned_split_counts(), vec![0, 0, 0]);
        prop_assert_eq!(t.tree().split_counts(), vec![9, 10 * (bins - 1), 10 * bins]);
        t.tree().check_invariants().unwrap();
        let obs: Vec<Vec<f64>> = obs.iter().map(|&(d, c, b)| vec![d as f64, c, b as f64]).collect();
        for o in &obs {
            for p in &obs {
                prop_assert_eq!(t.tree().lookup(o) == t.tree().lookup(p), grid.index(o) == grid.index(p));
            }
        }
    }
}

#[test]
fn a_grid_start_too_large_for_the_tree_is_an_error() {
    use utree::learn::{UTree, UTreeParams};
    use utree::split::Sands;
    let spec = EnvSpec {
        name: "wide".into(),
        features: (0..8).map(|i| Feature::continuous(format!("x{i}"), 0.0, 1.0)).collect(),
        actions: vec!["a".into(), "b".into()],
    };
    let p = UTreeParams::new().initial_bins(8).check().unwrap();
    let e = UTree::<_, UnbiasedStore>::new(&spec, p, Sands::new(0.1).unwrap()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("initial_bins") && msg.contains("fewer bins"), "{msg}");
    // A wide discrete feature (one cell per value) is refused before its
    // cuts are listed.
    let wide = EnvSpec {
        name: "wide-discrete".into(),
        features: vec![Feature::discrete("w", 0, 1 << 40)],
        actions: vec!["a".into(), "b".into()],
    };
    let p = UTreeParams::new().initial_bins(2).check().unwrap();
    assert!(UTree::<_, UnbiasedStore>::new(&wide, p, Sands::new(0.1).unwrap()).is_err());
}
