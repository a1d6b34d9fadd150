//! Conservative Q-Improvement as a method of its own: it learns, grows only
//! when a split is worth the bar, replays bit for bit, and its checkpoints
//! resume and are checked like every other file.

mod common;

use common::continuous_corridor as corridor;
use utree::policy::Frozen;
use utree::prelude::*;
use utree::train::{run, RunConfig, Trained};

fn learner() -> Cqi {
    let p = CqiParams::for_budget(300).check().unwrap();
    Cqi::new(corridor().spec(), p).unwrap()
}

#[test]
fn cqi_learns_the_corridor_and_grows_by_the_bar() {
    let mut agent = learner();
    let log = Trainer::new(300).seed(3).run(&mut corridor(), &mut agent).unwrap();
    assert!(agent.splits() > 0, "the corridor's first states are worth splitting");
    assert_eq!(agent.tree().n_leaves() as u64, agent.splits() + 1);
    let last: f64 = log.lengths[250..].iter().map(|&l| f64::from(l)).sum::<f64>() / 50.0;
    assert!(last < 30.0, "mean length of the last 50 episodes {last}");
    let policy = agent.freeze();
    for x in [0.0, 3.0, 7.5] {
        assert_eq!(policy.act(&[x]).unwrap(), 1, "right at x = {x}");
    }
}

#[test]
fn a_huge_bar_keeps_one_leaf() {
    let p = CqiParams {
        bar_reset: 1e12,
        bar_decay: 1.0,
        ..CqiParams::for_budget(100)
    }
    .check()
    .unwrap();
    let mut agent = Cqi::new(corridor().spec(), p).unwrap();
    Trainer::new(100).seed(1).run(&mut corridor(), &mut agent).unwrap();
    assert_eq!(agent.tree().n_leaves(), 1);
}

#[test]
fn with_traces_it_learns_and_a_checkpoint_resumes_bit_for_bit() {
    let traced = || {
        let p = CqiParams {
            lambda: 0.9,
            ..CqiParams::for_budget(300)
        };
        Cqi::new(corridor().spec(), p.check().unwrap()).unwrap()
    };
    let (mut a, mut b) = (traced(), traced());
    Trainer::new(150).seed(4).run(&mut corridor(), &mut a).unwrap();
    Trainer::new(150).seed(4).run(&mut corridor(), &mut b).unwrap();
    let mut b = Cqi::from_json(&b.to_json().unwrap()).unwrap();
    assert_eq!(b.params().lambda, 0.9);
    let log = Trainer::new(150).seed(5).run(&mut corridor(), &mut a).unwrap();
    Trainer::new(150).seed(5).run(&mut corridor(), &mut b).unwrap();
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
    let last: f64 = log.lengths[100..].iter().map(|&l| f64::from(l)).sum::<f64>() / 50.0;
    assert!(last < 30.0, "mean length of the last 50 episodes {last}");
    // One-step CQI's parameters name no lambda, as before the option, and
    // such parameters read as one-step CQI.
    let v = serde_json::to_value(CqiParams::default()).unwrap();
    assert!(v.get("lambda").is_none(), "{v}");
    let p: CqiParams = serde_json::from_value(v).unwrap();
    assert_eq!(p, CqiParams::default());
    assert_eq!(serde_json::to_value(a.params()).unwrap()["lambda"], 0.9);
}

#[test]
fn a_checkpoint_resumes_bit_for_bit_and_loads_as_a_frozen_tree() {
    let mut whole = learner();
    Trainer::new(200).seed(9).run(&mut corridor(), &mut whole).unwrap();
    // The same run saved after 100 episodes and resumed. The trainer's
    // streams are seeded per call, so both halves use their own seeds in
    // both runs.
    let mut a = learner();
    Trainer::new(100).seed(9).run(&mut corridor(), &mut a).unwrap();
    let mut b = learner();
    Trainer::new(100).seed(9).run(&mut corridor(), &mut b).unwrap();
    let mut b = Cqi::from_json(&b.to_json().unwrap()).unwrap();
    Trainer::new(100).seed(10).run(&mut corridor(), &mut a).unwrap();
    Trainer::new(100).seed(10).run(&mut corridor(), &mut b).unwrap();
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
    match Frozen::from_any_json(&a.to_json().unwrap()).unwrap() {
        Frozen::Tree(t) => assert_eq!(t, a.freeze()),
        Frozen::Table(_) => panic!("a CQI checkpoint freezes to a tree"),
    }
    // A U-Tree loader refuses it, and a CQI loader refuses a U-Tree's.
    assert!(UTree::<Sands, UnbiasedStore>::from_json(&a.to_json().unwrap()).is_err());
    let mut u = common::sands_agent(
        &utree_envs::grid::GridFootball::with_opponents(utree_envs::grid::Opponents::Static),
        0.01,
    );
    Trainer::new(2)
        .seed(1)
        .run(
            &mut utree_envs::grid::GridFootball::with_opponents(utree_envs::grid::Opponents::Static),
            &mut u,
        )
        .unwrap();
    assert!(Cqi::from_json(&u.to_json().unwrap()).is_err());
}

#[test]
fn a_corrupt_checkpoint_is_refused() {
    let mut agent = learner();
    Trainer::new(100).seed(4).run(&mut corridor(), &mut agent).unwrap();
    let json = agent.to_json().unwrap();
    // Re-serialised, the body's bytes change: drop the checksum, so that
    // the checks behind it are what refuses the file.
    let corrupt = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["header"].as_object_mut().unwrap().remove("checksum");
        edit(&mut v["body"]["data"]);
        Cqi::from_json(&v.to_string()).unwrap_err().to_string()
    };
    let e = corrupt(&|b| b["bar"] = serde_json::json!(-1.0));
    assert!(e.contains("bar"), "{e}");
    let e = corrupt(&|b| b["cur_leaf"] = serde_json::json!(1_000_000));
    assert!(e.contains("current leaf"), "{e}");
    let e = corrupt(&|b| b["leaves"].as_array_mut().unwrap().clear());
    assert!(e.contains("leaves"), "{e}");
    // Unchanged but re-serialised, it loads.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    assert!(Cqi::from_json(&v.to_string()).is_ok());
}

#[test]
fn cqi_runs_through_the_experiment_glue() {
    assert_eq!(Method::parse("cqi").unwrap(), Method::Cqi);
    let cfg = RunConfig::new(Method::Cqi, 100, 2);
    let (r, trained) = run(&mut corridor(), &cfg, |_, _| {}).unwrap();
    assert_eq!(r.method, Method::Cqi);
    assert!(matches!(trained, Trained::Cqi(_)));
    assert_eq!(r.leaves, trained.agent().size());
    assert_eq!(r.threshold, Some(cfg.cqi.bar_reset));
    let (again, _) = run(&mut corridor(), &cfg, |_, _| {}).unwrap();
    assert_eq!(r.length_curve, again.length_curve);
}

/// CQI runs on the U-Tree's learning rate, discount, exploration and leaf
/// cap; a CQI copy of one of them set to something else would be unused,
/// so the run is refused by name instead of ignoring it.
#[test]
fn cqi_follows_the_utree_settings_and_refuses_its_own_copies() {
    let base = RunConfig::new(Method::Cqi, 200, 2);
    let capped = RunConfig {
        utree: base.utree.clone().max_leaves(Some(3)),
        ..base.clone()
    };
    assert_eq!(capped.cqi_params().unwrap().max_leaves, Some(3));
    let (r, _) = run(&mut corridor(), &capped, |_, _| {}).unwrap();
    assert!(r.leaves <= 3, "{} leaves under a cap of 3", r.leaves);

    let mut own_gamma = base.clone();
    own_gamma.cqi.gamma = 0.5;
    let e = run(&mut corridor(), &own_gamma, |_, _| {}).unwrap_err().to_string();
    assert!(e.contains("cqi.gamma") && e.contains("utree.gamma"), "{e}");
    let mut own_alpha = base.clone();
    own_alpha.cqi.alpha = 0.3;
    assert!(own_alpha.cqi_params().unwrap_err().to_string().contains("cqi.alpha"));
    let mut own_eps = base.clone();
    own_eps.cqi.epsilon.start = 0.9;
    assert!(own_eps.cqi_params().unwrap_err().to_string().contains("cqi.epsilon"));

    // Set alike on both, as a suite that sets every learner does, it runs.
    let mut alike = base.clone();
    alike.cqi.gamma = 0.9;
    alike.utree.gamma = 0.9;
    assert_eq!(alike.cqi_params().unwrap().gamma, 0.9);

    let mut disagree = capped.clone();
    disagree.cqi.max_leaves = Some(5);
    let e = disagree.cqi_params().unwrap_err().to_string();
    assert!(
        e.contains("cqi.max_leaves") && e.contains("utree.max_leaves is 3"),
        "{e}"
    );
}
