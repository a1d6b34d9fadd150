//! The builder and push-style APIs: `Trainer` runs what `train` runs, and a
//! `ControlLoop` fed an environment's outputs learns exactly what `train`
//! learns on it; misuse is an error, not a panic.

mod common;

use common::sands_agent;
use utree::prelude::*;
use utree::rng::run_rngs;
use utree_envs::grid::{GridFootball, Opponents};

#[test]
fn the_trainer_runs_what_train_runs_and_stops_when_asked() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    let log_a = train(&mut env, &mut a, 500, 3, 50, |_, _, _| {}).unwrap();
    let mut b = sands_agent(&env, 0.01);
    let mut seen = 0;
    let log_b = Trainer::new(500)
        .seed(3)
        .size_every(50)
        .on_episode(|_, _| seen += 1)
        .run(&mut env, &mut b)
        .unwrap();
    assert_eq!(log_a, log_b);
    assert_eq!(seen, 500);
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
    let mut c = sands_agent(&env, 0.01);
    let log = Trainer::new(500)
        .stop_when(|ep, _| ep == 9)
        .run(&mut env, &mut c)
        .unwrap();
    assert_eq!(log.lengths.len(), 10);
    let e = Trainer::new(5).size_every(0).run(&mut env, &mut c).unwrap_err();
    assert!(e.to_string().contains("size_every"), "{e}");
}

#[test]
fn a_control_loop_fed_an_environment_learns_what_train_learns() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut trained = sands_agent(&env, 0.01);
    let log = train(&mut env, &mut trained, 400, 8, 100, |_, _, _| {}).unwrap();
    // The same environment driven by hand, its outputs pushed into a control loop.
    let spec = env.spec().clone();
    let mut pushed = sands_agent(&env, 0.01);
    let mut env_rng = run_rngs(8).0;
    let mut s = ControlLoop::new(&mut pushed, &spec, 8).unwrap();
    let (mut obs, mut lengths) = (Vec::new(), Vec::new());
    for _ in 0..400 {
        obs.clear();
        env.reset(&mut env_rng, &mut obs);
        let mut a = s.begin(&obs).unwrap();
        loop {
            obs.clear();
            let step = env.step(a, &mut env_rng, &mut obs);
            if step.status.is_done() {
                lengths.push(s.end(step, &obs).unwrap().length);
                break;
            }
            a = s.step(step.reward, &obs).unwrap();
        }
    }
    assert_eq!(lengths, log.lengths);
    assert_eq!(pushed.to_json().unwrap(), trained.to_json().unwrap());
}

#[test]
fn a_control_loop_refuses_misuse() {
    let env = GridFootball::with_opponents(Opponents::Static);
    let spec = env.spec().clone();
    let mut agent = sands_agent(&env, 0.01);
    let mut s = ControlLoop::new(&mut agent, &spec, 1).unwrap();
    let mut obs = Vec::new();
    env.clone().reset(&mut rng_from_seed(1), &mut obs);
    assert!(s.step(0.0, &obs).unwrap_err().to_string().contains("begin"));
    s.begin(&obs).unwrap();
    assert!(s.begin(&obs).unwrap_err().to_string().contains("end()"));
    assert!(s
        .step(f64::NAN, &obs)
        .unwrap_err()
        .to_string()
        .contains("must be finite numbers within"));
    assert!(s.step(0.0, &obs[1..]).is_err());
    assert!(s.end(Step::running(0.0), &obs).is_err());
    s.end(Step::truncated(0.0), &obs).unwrap();
}

#[test]
fn an_owned_control_loop_of_a_built_learner_learns_what_run_learns() {
    use utree::train::{run, RunConfig, Trained};
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let cfg = RunConfig::new(Method::Sands, 300, 5);
    let (result, by_run) = run(&mut env, &cfg, |_, _| {}).unwrap();
    let spec = env.spec().clone();
    let mut s = ControlLoop::new(Trained::new(&spec, &cfg).unwrap(), &spec, 5).unwrap();
    let mut env_rng = run_rngs(5).0;
    let mut obs = Vec::new();
    let mut lengths = Vec::new();
    for _ in 0..300 {
        obs.clear();
        env.reset(&mut env_rng, &mut obs);
        let mut a = s.begin(&obs).unwrap();
        loop {
            obs.clear();
            let step = env.step(a, &mut env_rng, &mut obs);
            if step.status.is_done() {
                lengths.push(s.end(step, &obs).unwrap().length as f64);
                break;
            }
            a = s.step(step.reward, &obs).unwrap();
        }
    }
    assert_eq!(s.agent().size(), result.leaves);
    assert_eq!(s.into_agent().to_json().unwrap(), by_run.to_json().unwrap());
    let n = lengths.len();
    let last: f64 = lengths[n - 30..].iter().sum::<f64>() / 30.0;
    assert_eq!(last, result.mean_length_last);
}

#[test]
fn an_abandoned_episode_keeps_what_it_learned_and_the_next_begins_afresh() {
    let env = GridFootball::with_opponents(Opponents::Static);
    let spec = env.spec().clone();
    let mut s = ControlLoop::new(sands_agent(&env, 0.01), &spec, 2).unwrap();
    let mut obs = Vec::new();
    env.clone().reset(&mut rng_from_seed(2), &mut obs);
    s.begin(&obs).unwrap();
    s.step(-1.0, &obs).unwrap();
    assert!(s.is_running());
    s.abandon();
    assert!(!s.is_running());
    assert!(s.step(0.0, &obs).unwrap_err().to_string().contains("begin"));
    s.begin(&obs).unwrap();
    let st = s.end(Step::truncated(0.0), &obs).unwrap();
    assert_eq!(st.length, 1);
}
