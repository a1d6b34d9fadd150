//! Acting in a mode: greedy is `act`, softmax at a tiny temperature is
//! greedy where a row has one best value, epsilon-soft at 0 is greedy and
//! at 1 uniform, softmax draws follow the softmax's probabilities, the same
//! seed gives the same actions, modes survive saving, bad modes and draws
//! are refused with messages; evaluating modes on the same starts, and
//! picking the best.

mod common;

use common::{random_observations, sands_agent, Corridor};
use utree::policy::{ActMode, Frozen, FrozenTable, FrozenTree, Greedy, Policy};
use utree::prelude::*;
use utree::train::{best_mode, evaluate, evaluate_mode, evaluate_modes, Evaluation, ModeEvaluation};
use utree_envs::grid::{GridFootball, Opponents};

fn grid_tree(episodes: usize) -> (GridFootball, UTree<Sands, UnbiasedStore>) {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, episodes, 5, 100, |_, _, _| {}).unwrap();
    (env, a)
}

/// Pearson's chi-square of `counts` against the probabilities `p`.
fn chi_square(counts: &[usize], p: &[f64]) -> f64 {
    let n: usize = counts.iter().sum();
    counts
        .iter()
        .zip(p)
        .map(|(&c, &p)| {
            let e = p * n as f64;
            (c as f64 - e).powi(2) / e
        })
        .sum()
}

/// The 0.999 quantile of the chi-square distribution with `df` degrees of
/// freedom, for the few `df` the tests use.
fn chi_square_limit(df: usize) -> f64 {
    [10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12][df - 1]
}

#[test]
fn greedy_is_act_and_a_tiny_temperature_is_greedy_where_one_value_is_best() {
    let (env, a) = grid_tree(600);
    let f = a.freeze();
    let mut rng = rng_from_seed(3);
    let tiny = ActMode::Softmax { tau: 1e-12 };
    let mut untied = 0;
    for o in random_observations(env.spec(), 5000, 4) {
        let g = f.act(&o).unwrap();
        assert_eq!(f.act_with(&o, ActMode::Greedy, &mut rng).unwrap(), g);
        assert_eq!(
            f.act_with(&o, ActMode::EpsilonSoft { epsilon: 0.0 }, &mut rng).unwrap(),
            g
        );
        let q = f.action_values(&o).unwrap().unwrap();
        let mut sorted = q.to_vec();
        sorted.sort_by(|x, y| y.partial_cmp(x).unwrap());
        if sorted[0] - sorted[1] > 1e-9 {
            untied += 1;
            assert_eq!(f.act_with(&o, tiny, &mut rng).unwrap(), g, "{q:?}");
        }
    }
    assert!(untied > 1000, "only {untied} rows with one best value");
}

#[test]
fn epsilon_soft_at_one_is_uniform() {
    let (env, a) = grid_tree(300);
    let f = a.freeze();
    let n = env.spec().n_actions();
    let o = random_observations(env.spec(), 1, 5).remove(0);
    let mut rng = rng_from_seed(6);
    let mut counts = vec![0; n];
    for _ in 0..60_000 {
        counts[f.act_with(&o, ActMode::EpsilonSoft { epsilon: 1.0 }, &mut rng).unwrap()] += 1;
    }
    let chi = chi_square(&counts, &vec![1.0 / n as f64; n]);
    assert!(chi < chi_square_limit(n - 1), "{counts:?}: chi-square {chi}");
    // At 0.3, the greedy action's share is 0.7 + 0.3 / n.
    let g = f.act(&o).unwrap();
    let mut greedy = 0;
    for _ in 0..60_000 {
        greedy += (f.act_with(&o, ActMode::EpsilonSoft { epsilon: 0.3 }, &mut rng).unwrap() == g) as usize;
    }
    let p = 0.7 + 0.3 / n as f64;
    let chi = chi_square(&[greedy, 60_000 - greedy], &[p, 1.0 - p]);
    assert!(chi < chi_square_limit(1), "{greedy} greedy of 60000: chi-square {chi}");
}

#[test]
fn softmax_draws_follow_the_softmax_probabilities() {
    let (env, a) = grid_tree(600);
    let f = a.freeze();
    let n = env.spec().n_actions();
    // The observation of the most spread values, at a temperature of
    // their spread: every action has a fair share.
    let spread = |q: &[f64]| q.iter().fold(f64::MIN, |m, &v| m.max(v)) - q.iter().fold(f64::MAX, |m, &v| m.min(v));
    let o = random_observations(env.spec(), 2000, 7)
        .into_iter()
        .max_by(|x, y| {
            let (a, b) = (
                f.action_values(x).unwrap().unwrap(),
                f.action_values(y).unwrap().unwrap(),
            );
            spread(a).partial_cmp(&spread(b)).unwrap()
        })
        .unwrap();
    let q = f.action_values(&o).unwrap().unwrap().to_vec();
    let tau = spread(&q);
    assert!(tau > 0.0, "a row of distinct values");
    let mode = ActMode::softmax(tau).unwrap();
    let top = q.iter().fold(f64::MIN, |m, &v| m.max(v));
    let w: Vec<f64> = q.iter().map(|v| ((v - top) / tau).exp()).collect();
    let p: Vec<f64> = w.iter().map(|x| x / w.iter().sum::<f64>()).collect();
    let mut rng = rng_from_seed(8);
    let mut counts = vec![0; n];
    for _ in 0..60_000 {
        counts[f.act_with(&o, mode, &mut rng).unwrap()] += 1;
    }
    let chi = chi_square(&counts, &p);
    assert!(
        chi < chi_square_limit(n - 1),
        "{counts:?} against {p:?}: chi-square {chi}"
    );
}

#[test]
fn the_same_seed_gives_the_same_actions() {
    let (env, a) = grid_tree(300);
    let f = a.freeze();
    let obs = random_observations(env.spec(), 3000, 9);
    for mode in ActMode::defaults(0.05).unwrap() {
        let run = |seed| {
            let mut rng = rng_from_seed(seed);
            obs.iter()
                .map(|o| f.act_with(o, mode, &mut rng).unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(run(10), run(10), "{mode}");
        if mode.is_stochastic() {
            assert_ne!(run(10), run(11), "{mode} draws nothing");
        }
    }
    // act_with is act_with_uniforms of the generator's next two draws.
    let mode = ActMode::Softmax { tau: 0.05 };
    let (mut r1, mut r2) = (rng_from_seed(12), rng_from_seed(12));
    for o in obs.iter().take(500) {
        let (u1, u2): (f64, f64) = (r2.random(), r2.random());
        assert_eq!(
            f.act_with(o, mode, &mut r1).unwrap(),
            f.act_with_uniforms(o, mode, u1, u2).unwrap()
        );
    }
}

#[test]
fn modes_are_saved_with_both_frozen_kinds() {
    let (mut env, a) = grid_tree(300);
    let mode = ActMode::Softmax { tau: 0.25 };
    let t = a.freeze().with_mode(mode).unwrap();
    let back = FrozenTree::from_json(&t.to_json().unwrap()).unwrap();
    assert_eq!(back.mode(), mode);
    assert_eq!(back, t);
    let mut s = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    train(&mut env, &mut s, 100, 5, 100, |_, _, _| {}).unwrap();
    assert_eq!(s.freeze().mode(), ActMode::Greedy);
    let eps = ActMode::EpsilonSoft { epsilon: 0.1 };
    let table = s.freeze().with_mode(eps).unwrap();
    let json = table.to_json().unwrap();
    assert_eq!(FrozenTable::from_json(&json).unwrap().mode(), eps);
    let any = Frozen::from_any_json(&json).unwrap();
    assert_eq!(any.mode(), eps);
    // Acting in the recorded mode is act_with in it.
    let o = random_observations(env.spec(), 1, 13).remove(0);
    let (mut r1, mut r2) = (rng_from_seed(14), rng_from_seed(14));
    for _ in 0..200 {
        assert_eq!(
            table.act_in_mode(&o, &mut r1).unwrap(),
            table.act_with(&o, eps, &mut r2).unwrap()
        );
        assert_eq!(
            any.act_in_mode(&o, &mut r1).unwrap(),
            any.act_with(&o, eps, &mut r2).unwrap()
        );
        assert_eq!(
            t.act_in_mode(&o, &mut r1).unwrap(),
            t.act_with(&o, mode, &mut r2).unwrap()
        );
    }
    // A table file written before the modes loads as greedy.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    v["body"]["data"].as_object_mut().unwrap().remove("mode");
    assert_eq!(FrozenTable::from_json(&v.to_string()).unwrap().mode(), ActMode::Greedy);
    // A bad mode in a file is refused, and says so.
    v["body"]["data"]["mode"] = serde_json::json!({"kind": "softmax", "tau": -1.0});
    let e = FrozenTable::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("recommended mode") && e.contains("tau"), "{e}");
    let mut v: serde_json::Value = serde_json::from_str(&t.to_json().unwrap()).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    v["body"]["data"]["mode"] = serde_json::json!({"kind": "epsilon-soft", "epsilon": 2.0});
    let e = FrozenTree::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("recommended mode") && e.contains("epsilon"), "{e}");
    v["body"]["data"]["mode"] = serde_json::json!({"kind": "boltzmann"});
    assert!(FrozenTree::from_json(&v.to_string()).is_err());
}

#[test]
fn bad_modes_and_draws_are_refused() {
    let (env, a) = grid_tree(300);
    let f = a.freeze();
    let o = random_observations(env.spec(), 1, 15).remove(0);
    let mut rng = rng_from_seed(16);
    let e = f
        .clone()
        .with_mode(ActMode::Softmax { tau: 0.0 })
        .unwrap_err()
        .to_string();
    assert!(e.contains("`tau`"), "{e}");
    let e = f
        .act_with(&o, ActMode::EpsilonSoft { epsilon: -0.5 }, &mut rng)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`epsilon`"), "{e}");
    let e = f
        .act_with_uniforms(&o, ActMode::Greedy, 1.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`u1`") && e.contains("[0, 1)"), "{e}");
    let e = f
        .act_with_uniforms(&o, ActMode::EpsilonSoft { epsilon: 1.0 }, 0.5, f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`u2`"), "{e}");
    // An observation that does not fit is refused on the random branch too.
    let short = vec![0.0; env.spec().n_features() - 1];
    assert!(f
        .act_with_uniforms(&short, ActMode::EpsilonSoft { epsilon: 1.0 }, 0.0, 0.5)
        .is_err());
    // A policy without action values has no softmax; epsilon-soft works.
    let view = Greedy::new(&a, env.spec());
    let e = view
        .act_with(&o, ActMode::Softmax { tau: 1.0 }, &mut rng)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no action values"), "{e}");
    assert!(view
        .act_with(&o, ActMode::EpsilonSoft { epsilon: 0.5 }, &mut rng)
        .is_ok());
}

/// A corridor of 10 cells where `right` (+1) reaches the goal; `left` (-1)
/// and `stay` (0) cost a step each.
fn corridor() -> Corridor {
    Corridor::new(
        "corridor",
        Feature::discrete("x", 0, 9),
        &[("left", -1.0), ("stay", 0.0), ("right", 1.0)],
        -0.1,
    )
}

/// A one-leaf tree whose greedy action is `right`.
fn right_tree(env: &Corridor) -> FrozenTree {
    let mut t: Tree<BiasedStore> = Tree::new(env.spec(), 4).unwrap();
    t.set_q_row(0, &[0.0, 0.5, 1.0]);
    FrozenTree::from_tree(&t, "sands", serde_json::Value::Null)
}

#[test]
fn modes_are_evaluated_on_the_same_starts() {
    let mut env = corridor();
    let t = right_tree(&env);
    // Greedy in a mode is the greedy evaluation.
    let (mut e1, mut a1) = (rng_from_seed(1), rng_from_seed(2));
    let (mut e2, mut a2) = (rng_from_seed(1), rng_from_seed(2));
    let greedy = evaluate_mode(&mut env, &t, ActMode::Greedy, 20, &mut e1, &mut a1, 50).unwrap();
    assert_eq!(greedy, evaluate(&mut env, &t, 20, 0.0, &mut e2, &mut a2, 50).unwrap());
    assert_eq!((greedy.terminated, greedy.steps), (20, 20 * 9));
    assert!((greedy.mean_return() - (1.0 - 0.8)).abs() < 1e-12);
    // One mode listed twice plays the same episodes; greedy is best here.
    let modes = [
        ActMode::EpsilonSoft { epsilon: 0.5 },
        ActMode::Greedy,
        ActMode::Softmax { tau: 0.5 },
        ActMode::EpsilonSoft { epsilon: 0.5 },
    ];
    let evals = evaluate_modes(&mut env, &t, &modes, 30, 7, 50).unwrap();
    assert_eq!(evals.iter().map(|e| e.mode).collect::<Vec<_>>(), modes);
    assert_eq!(evals[0].eval, evals[3].eval);
    assert_eq!(evals[1].eval.episodes, 30);
    assert!(evals[0].eval.mean_return() < evals[1].eval.mean_return());
    assert!(evals[2].eval.mean_return() < evals[1].eval.mean_return());
    assert_eq!(best_mode(&evals).unwrap().mode, ActMode::Greedy);
    // Another seed plays other episodes.
    let other = evaluate_modes(&mut env, &t, &modes[..1], 30, 8, 50).unwrap();
    assert_ne!(other[0].eval, evals[0].eval);
    // Nothing to evaluate is refused.
    let e = evaluate_modes(&mut env, &t, &[], 30, 7, 50).unwrap_err().to_string();
    assert!(e.contains("`modes`"), "{e}");
    let e = evaluate_modes(&mut env, &t, &modes, 0, 7, 50).unwrap_err().to_string();
    assert!(e.contains("`episodes`"), "{e}");
    let e = evaluate_modes(&mut env, &t, &[ActMode::Softmax { tau: -1.0 }], 3, 7, 50).unwrap_err();
    assert!(e.to_string().contains("`tau`"), "{e}");
}

fn scored(mode: ActMode, ret: f64) -> ModeEvaluation {
    ModeEvaluation {
        mode,
        eval: Evaluation {
            episodes: 10,
            ret,
            ..Evaluation::default()
        },
    }
}

#[test]
fn the_best_mode_has_the_highest_mean_return_and_ties_go_to_the_simpler() {
    let soft = ActMode::Softmax { tau: 0.1 };
    let (e05, e10) = (
        ActMode::EpsilonSoft { epsilon: 0.05 },
        ActMode::EpsilonSoft { epsilon: 0.1 },
    );
    assert_eq!(best_mode(&[]), None);
    let b = best_mode(&[scored(ActMode::Greedy, 1.0), scored(soft, 2.0), scored(e05, 1.5)]).unwrap();
    assert_eq!(b.mode, soft);
    let b = best_mode(&[scored(soft, 2.0), scored(e10, 2.0), scored(e05, 2.0)]).unwrap();
    assert_eq!(b.mode, e05);
    let b = best_mode(&[scored(soft, 2.0), scored(ActMode::Greedy, 2.0), scored(e05, 2.0)]).unwrap();
    assert_eq!(b.mode, ActMode::Greedy);
}
