//! Edge cases end in clear errors, never a hang, an abort or a panic: an
//! env that never ends, huge rewards, full-range discrete features, huge
//! table limits, parameters read from JSON, curve intervals of 0, episode
//! counts past what memory holds, the exact solver's discount.

mod common;

use common::Corridor;
use utree::checked::Checked;
use utree::exact::Mdp;
use utree::prelude::*;
use utree::split::Method;
use utree::train::{run, RunConfig, MAX_EPISODES};
use utree_envs::grid::{GridConfig, GridModel, Opponents};
use utree_envs::physics::PhysicsConfig;

/// A corridor whose only action stays put: an episode never ends.
fn endless() -> Corridor {
    Corridor::new("endless", Feature::discrete("x", 0, 3), &[("stay", 0.0)], -0.01)
}

#[test]
fn an_env_that_never_ends_trips_the_step_guard() {
    let mut env = endless();
    let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    let e = Trainer::new(3)
        .max_episode_steps(5_000)
        .run(&mut env, &mut a)
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("5000 steps without ending") && msg.contains("TimeLimit"),
        "{msg}"
    );
    // Wrapped in a time limit it trains.
    let mut env = TimeLimit::new(endless(), 50);
    let log = Trainer::new(3).run(&mut env, &mut a).unwrap();
    assert_eq!(log.lengths, vec![50, 50, 50]);
}

/// Rewards of `reward` at every step.
struct Paying(Corridor, f64);

impl Env for Paying {
    fn spec(&self) -> &EnvSpec {
        self.0.spec()
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.0.reset(rng, obs)
    }
    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let s = self.0.step(action, rng, obs);
        Step { reward: self.1, ..s }
    }
}

#[test]
fn huge_rewards_are_refused_before_they_overflow_q() {
    for r in [f64::MAX, -1e13, f64::INFINITY] {
        let mut env = TimeLimit::new(Paying(endless(), r), 20);
        let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
        let e = Trainer::new(2).run(&mut env, &mut a).unwrap_err();
        assert!(e.to_string().contains("within ±1e12"), "{e}");
    }
    let mut env = TimeLimit::new(Paying(endless(), 1e12), 20);
    let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    Trainer::new(2).run(&mut env, &mut a).unwrap();
}

#[test]
fn a_full_range_discrete_feature_is_refused() {
    let spec = EnvSpec {
        name: "wide".into(),
        features: vec![Feature::discrete("k", i64::MIN, i64::MAX)],
        actions: vec!["a".into()],
    };
    let e = spec.validate().unwrap_err();
    assert!(e.to_string().contains("wider than 2^53"), "{e}");
    assert!(Sarsa::new(&spec, SarsaParams::new().check().unwrap()).is_err());
    let p = UTreeParams::new().check().unwrap();
    assert!(UTree::<Sands, UnbiasedStore>::new(&spec, p, Sands::new(0.1).unwrap()).is_err());
}

#[test]
fn parameters_out_of_range_are_refused_wherever_they_come_from() {
    let mut p = SarsaParams::new();
    p.dense_limit = u64::MAX;
    assert!(p.check().unwrap_err().to_string().contains("dense_limit"));
    for tau in [1e-310, 0.0, -1.0, f64::NAN, 1e9] {
        assert!(Sands::new(tau).is_err(), "tau {tau}");
        assert!(Smgr::new(tau).is_err(), "tau {tau}");
    }
    // Checked parameters read from JSON run the same check.
    let good = serde_json::to_value(UTreeParams::new()).unwrap();
    for (key, bad) in [
        ("alpha", serde_json::json!(-1.0)),
        ("capacity", serde_json::json!(0)),
        ("gamma", serde_json::json!(1.5)),
    ] {
        let mut v = good.clone();
        v[key] = bad;
        let e = serde_json::from_value::<Checked<UTreeParams>>(v).unwrap_err();
        assert!(e.to_string().contains(key), "{key}: {e}");
    }
    assert!(serde_json::from_value::<Checked<UTreeParams>>(good).is_ok());
    let mut s = serde_json::to_value(SarsaParams::new()).unwrap();
    s["bins"] = serde_json::json!(0);
    assert!(serde_json::from_value::<Checked<SarsaParams>>(s).is_err());
}

#[test]
fn a_run_checks_its_settings_before_it_trains() {
    let mut env = TimeLimit::new(endless(), 10);
    let mut cfg = RunConfig::new(Method::Sarsa, 10, 1);
    cfg.curve_every = 0;
    let e = run(&mut env, &cfg, |_, _| panic!("no episode may run")).unwrap_err();
    assert!(e.to_string().contains("curve_every"), "{e}");
    let cfg = RunConfig::new(Method::Sarsa, MAX_EPISODES + 1, 1);
    let e = run(&mut env, &cfg, |_, _| panic!("no episode may run")).unwrap_err();
    assert!(e.to_string().contains("14 bytes per episode"), "{e}");
    let mut a = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    assert!(Trainer::new(usize::MAX).run(&mut env, &mut a).is_err());
}

#[test]
fn the_exact_solver_refuses_a_discount_it_cannot_converge_on() {
    let model = GridModel::new(GridConfig::new(Opponents::Static)).unwrap();
    let mdp = Mdp::build(&model).unwrap();
    for g in [1.0, f64::NAN, -0.1] {
        let e = mdp.optimum(g, 0.1, 100).unwrap_err();
        assert!(e.to_string().contains("gamma"), "{e}");
    }
    assert!(mdp.optimum(0.95, 1.5, 100).is_err());
}

#[test]
fn the_physics_config_checks_its_drive() {
    let mut cfg = PhysicsConfig::new(Opponents::Static);
    for v in [f64::NAN, -1.0, 0.0] {
        cfg.drive.max_accel = v;
        let e = cfg.validate().unwrap_err();
        assert!(e.to_string().contains("drive.max_accel"), "{e}");
    }
}
