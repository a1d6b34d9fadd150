//! What an action rests on (`Policy::act_checked`), the strict bounds, and
//! the checks that turn the last silent cases into errors.

use utree::learn::MAX_BINS;
use utree::policy::{Decision, Strict, Support};
use utree::prelude::*;
use utree::tree::LeafId;
use utree_envs::classic::{CartPole, CliffWalking};

fn table() -> FrozenTable {
    let mut env = CliffWalking::new();
    let mut a = Sarsa::new(env.spec(), SarsaParams::default().check().unwrap()).unwrap();
    train(&mut env, &mut a, 30, 1, 100, |_, _, _| {}).unwrap();
    a.freeze()
}

#[test]
fn a_table_says_where_it_never_was() {
    let t = table();
    // Row 0 at the far right is far from the start: never visited in 30 episodes.
    let mut none = 0;
    for r in 0..4 {
        for c in 0..12 {
            let o = [r as f64, c as f64];
            let d = t.act_checked(&o).unwrap();
            assert_eq!(d.action, t.act(&o).unwrap());
            match d.support {
                Support::NoVisits => {
                    assert!(!t.visited(&o).unwrap());
                    assert_eq!(d.action, 0);
                    assert!(t.action_values(&o).unwrap().unwrap().iter().all(|&v| v == 0.0));
                    none += 1;
                }
                Support::Learned { visits } => assert!(t.visited(&o).unwrap() && visits.is_none()),
                Support::Tie => assert!(t.visited(&o).unwrap()),
            }
        }
    }
    assert!(none > 0 && none < 48, "{none} unvisited cells");
    // Through Frozen and references, the same answers.
    let f = Frozen::Table(t.clone());
    assert_eq!(
        f.act_checked(&[0.0, 11.0]).unwrap(),
        t.act_checked(&[0.0, 11.0]).unwrap()
    );
}

#[test]
fn a_tree_counts_its_leaves_visits_and_ties() {
    let spec = EnvSpec {
        name: "hand".into(),
        features: vec![Feature::continuous("x", 0.0, 4.0)],
        actions: vec!["left".into(), "right".into()],
    };
    let mut t: Tree<BiasedStore> = Tree::new(&spec, 4).unwrap();
    let (l, r) = t.split(0, 0, 2.0, 1.0, ChildQ::CopyParent).unwrap();
    let (rl, rr) = t.split(r, 0, 3.0, 1.0, ChildQ::CopyParent).unwrap();
    let _ = (l, rl, rr);
    t.set_q_row(0, &[1.0, 0.0]);
    t.set_q_row(1, &[0.5, 0.5]);
    t.set_q_row(2, &[0.0, 2.0]);
    for (leaf, n) in [(0 as LeafId, 3), (1, 2)] {
        for _ in 0..n {
            t.count_visit(leaf);
        }
    }
    let f = FrozenTree::from_tree(&t, "sands", serde_json::Value::Null);
    let at = |x: f64| f.act_checked(&[x]).unwrap();
    assert_eq!(
        at(1.0),
        Decision {
            action: 0,
            support: Support::Learned { visits: Some(3) }
        }
    );
    assert_eq!(
        at(2.5),
        Decision {
            action: 0,
            support: Support::Tie
        }
    );
    assert_eq!(
        at(3.5),
        Decision {
            action: 1,
            support: Support::NoVisits
        }
    );
    assert_eq!(f.visits_at(&[3.5]).unwrap(), Some(0));
}

#[test]
fn strict_bounds_refuse_what_nominal_bounds_accept() {
    let t = table();
    let spec = EnvSpec {
        name: "bounded".into(),
        features: vec![Feature::continuous("v", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    };
    assert!(spec.check_observation(&[2.0]).is_ok());
    let e = spec.check_within_bounds(&[2.0]).unwrap_err().to_string();
    assert!(e.contains("outside its declared bounds [0, 1]"), "{e}");
    // A discrete feature's range is always enforced; Strict adds the continuous bounds.
    assert!(Strict(&t).act(&[3.0, 11.0]).is_ok());
    assert!(Strict(&t).act(&[4.0, 11.0]).is_err());
    // Training with strict bounds stops at CartPole's first velocity past its nominal ±3 m/s... or
    // at a pole past its declared angle, whichever comes first; without, it runs.
    let mut env = CartPole::new();
    let params = SarsaParams::default().check().unwrap();
    let mut a = Sarsa::new(env.spec(), params).unwrap();
    assert!(Trainer::new(200).seed(1).run(&mut env, &mut a).is_ok());
    let mut b = Sarsa::new(env.spec(), params_again()).unwrap();
    let e = Trainer::new(200)
        .seed(1)
        .strict_bounds()
        .run(&mut env, &mut b)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside its declared bounds"), "{e}");
}

fn params_again() -> Checked<SarsaParams> {
    SarsaParams::default().check().unwrap()
}

#[test]
fn checkpoints_with_impossible_counts_or_values_are_refused() {
    let mut env = CliffWalking::new();
    let params = UTreeParams::for_budget(20).check().unwrap();
    let mut a: UTree<Sands, UnbiasedStore> = UTree::new(env.spec(), params, Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut a, 20, 1, 100, |_, _, _| {}).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&a.to_json().unwrap()).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    let mut e = v.clone();
    e["body"]["data"]["episodes"] = u64::MAX.into();
    let err = UTree::<Sands, UnbiasedStore>::from_json(&e.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("episode count"), "{err}");
    let mut e = v.clone();
    // Leaf 0's whole row, and its cached maximum, at -1e308 (a consistent tree).
    for a in 0..4 {
        e["body"]["data"]["tree"]["q"][a] = (-1e308).into();
    }
    e["body"]["data"]["tree"]["vmax"][0] = (-1e308).into();
    let err = UTree::<Sands, UnbiasedStore>::from_json(&e.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("beyond what rewards within"), "{err}");
    // A table checkpoint likewise.
    let mut s = Sarsa::new(env.spec(), params_again()).unwrap();
    train(&mut env, &mut s, 5, 1, 100, |_, _, _| {}).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&s.to_json().unwrap()).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    v["body"]["data"]["table"]["Dense"]["q"]["data"][0] = (-1e308).into();
    let err = Sarsa::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(err.contains("beyond what rewards within"), "{err}");
}

#[test]
fn a_criterion_read_from_a_file_is_checked_by_the_tree() {
    let sands: Sands = serde_json::from_str(r#"{"tau": 0.0}"#).unwrap_or_else(|_| {
        // The criterion's serde form may hold more fields; build it from a valid one.
        let mut v = serde_json::to_value(Sands::new(0.1).unwrap()).unwrap();
        v["tau"] = 0.0.into();
        serde_json::from_value(v).unwrap()
    });
    let env = CliffWalking::new();
    let params = UTreeParams::for_budget(20).check().unwrap();
    let e = UTree::<Sands, UnbiasedStore>::new(env.spec(), params, sands)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("tau"), "{e}");
}

#[test]
fn full_range_features_and_huge_bin_counts_are_named() {
    assert_eq!(Feature::discrete("all", i64::MIN, i64::MAX).cardinality(), None);
    assert_eq!(Feature::discrete("byte", 0, 255).cardinality(), Some(256));
    assert_eq!(Feature::discrete("none", 1, 0).cardinality(), None);
    assert_eq!(Feature::continuous("x", 0.0, 1.0).cardinality(), None);
    let e = SarsaParams {
        bins: MAX_BINS + 1,
        ..SarsaParams::default()
    }
    .check()
    .unwrap_err()
    .to_string();
    assert!(e.contains("bins"), "{e}");
    let spec = CartPole::new().spec().clone();
    let e = FrozenTable::new(spec, serde_json::Value::Null, 1_000_000_000_000, vec![], vec![])
        .unwrap_err()
        .to_string();
    assert!(e.contains("bins"), "{e}");
}
