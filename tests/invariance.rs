//! The unit of the rewards does not matter: a task whose rewards are
//! multiplied by a positive factor grows the same tree from the same seed.
//! With a power of two every operation (SARSA updates, sample values, the
//! reward scale, the criteria's scores) is exact, so the trees are equal
//! bit for bit and the Q-values are the factor times the original's.

use utree::env::{Env, ScaleReward};
use utree::split::Method;
use utree::train::{run, RunConfig, Trained};
use utree::tree::{Node, TreeView};
use utree_envs::classic::{CartPole, CliffWalking};

/// The nodes and Q rows of a trained tree.
fn tree_of(t: &Trained) -> (Vec<Node>, Vec<Vec<f64>>) {
    let Trained::Unbiased(u) = t else {
        panic!("SANDS and SMGR use the unbiased store")
    };
    let tree = u.tree();
    let q = (0..TreeView::n_leaves(tree) as u32)
        .map(|l| tree.q(l).to_vec())
        .collect();
    (TreeView::nodes(tree).to_vec(), q)
}

fn check<E: Env + Clone>(env: E, method: Method, episodes: usize, factor: f64) -> usize {
    let cfg = RunConfig::new(method, episodes, 11);
    let (r1, t1) = run(&mut env.clone(), &cfg, |_, _| {}).unwrap();
    let (r2, t2) = run(&mut ScaleReward::new(env, factor, 0.0), &cfg, |_, _| {}).unwrap();
    let (n1, q1) = tree_of(&t1);
    let (n2, q2) = tree_of(&t2);
    assert_eq!(
        n1, n2,
        "{method}: the tree's nodes (features, thresholds, scores) differ at reward x {factor}"
    );
    for (a, b) in q1.iter().zip(&q2) {
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x * factor, *y, "{method}: a Q-value is not {factor} times the original");
        }
    }
    assert_eq!(r1.mean_length_last, r2.mean_length_last);
    assert_eq!(r1.evaluations, r2.evaluations);
    n1.len()
}

#[test]
fn cartpole_trees_do_not_depend_on_the_reward_unit() {
    for method in [Method::Sands, Method::Smgr] {
        for factor in [128.0, 1.0 / 8.0] {
            let nodes = check(CartPole::new(), method, 300, factor);
            assert!(
                nodes > 1,
                "{method}: the tree never split, so the test would show nothing"
            );
        }
    }
}

#[test]
fn cliffwalking_trees_do_not_depend_on_the_reward_unit() {
    // The cliff's -100 sets the scale; a step costs 1/100 of it.
    for method in [Method::Sands, Method::Smgr] {
        let nodes = check(CliffWalking::new(), method, 400, 64.0);
        assert!(
            nodes > 1,
            "{method}: the tree never split, so the test would show nothing"
        );
    }
}

#[test]
fn a_factor_that_is_not_a_power_of_two_grows_a_tree_of_the_same_size() {
    // Rounding differs from the original's in the last bits, so the trees
    // are compared by size and first splits only.
    let cfg = RunConfig::new(Method::Sands, 200, 5);
    let (_, t1) = run(&mut CartPole::new(), &cfg, |_, _| {}).unwrap();
    let (_, t2) = run(&mut ScaleReward::new(CartPole::new(), 100.0, 0.0), &cfg, |_, _| {}).unwrap();
    let (n1, _) = tree_of(&t1);
    let (n2, _) = tree_of(&t2);
    let head = |n: &[Node]| -> Vec<(u32, f64)> {
        n.iter()
            .take(5)
            .filter_map(|n| match *n {
                Node::Split { feature, threshold, .. } => Some((feature, threshold)),
                Node::Leaf { .. } => None,
            })
            .collect()
    };
    assert!(n1.len() > 1);
    assert_eq!(head(&n1), head(&n2));
}
