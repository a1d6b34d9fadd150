//! Held exploratory actions (`EpsilonSchedule::hold`, epsilon-z-greedy):
//! every learner holds them, a run stays reproducible, and a saved learner
//! keeps the setting.

use utree::learn::{Cqi, EpsilonSchedule, Sarsa};
use utree::prelude::*;
use utree::train::{run, RunConfig, Trained};
use utree_envs::classic::MountainCar;

const EPISODES: usize = 40;

fn config(method: Method, hold: Option<f64>) -> RunConfig {
    RunConfig::new(method, EPISODES, 3).epsilon(EpsilonSchedule {
        hold,
        ..EpsilonSchedule::for_budget(EPISODES)
    })
}

fn learn(method: Method, hold: Option<f64>) -> (String, String) {
    let (mut result, trained) = run(&mut MountainCar::new(), &config(method, hold), |_, _| {}).unwrap();
    result.wall_s = 0.0;
    (serde_json::to_string(&result).unwrap(), trained.to_json().unwrap())
}

#[test]
fn every_learner_holds_reproducibly() {
    for m in [Method::Sarsa, Method::Sands, Method::Smgr, Method::Cqi] {
        let held = learn(m, Some(2.0));
        assert!(held == learn(m, Some(2.0)), "{m}: same seed, same run");
        assert!(held.0 != learn(m, None).0, "{m}: holding changes the run");
    }
}

#[test]
fn a_saved_learner_keeps_its_hold_and_goes_on_alike() {
    for m in [Method::Sarsa, Method::Sands, Method::Cqi] {
        let (_, trained) = run(&mut MountainCar::new(), &config(m, Some(2.0)), |_, _| {}).unwrap();
        let json = trained.to_json().unwrap();
        assert!(json.contains("\"hold\":2.0"), "{m}");
        let go_on = |mut t: Trained| {
            Trainer::new(10)
                .seed(9)
                .run(&mut MountainCar::new(), t.agent_mut())
                .unwrap();
            t.to_json().unwrap()
        };
        let reloaded = match trained {
            Trained::Sarsa(_) => Trained::Sarsa(Sarsa::from_json(&json).unwrap()),
            Trained::Cqi(_) => Trained::Cqi(Cqi::from_json(&json).unwrap()),
            Trained::Unbiased(_) => Trained::Unbiased(UTree::from_json(&json).unwrap()),
            Trained::Biased(_) => Trained::Biased(UTree::from_json(&json).unwrap()),
        };
        assert!(reloaded.to_json().unwrap() == json, "{m}: the round trip");
        assert!(go_on(reloaded) == go_on(trained), "{m}: learning after a reload");
    }
}

#[test]
fn an_invalid_hold_is_refused_by_every_learner() {
    for m in [Method::Sarsa, Method::Sands, Method::Cqi] {
        let e = run(&mut MountainCar::new(), &config(m, Some(1.0)), |_, _| {}).unwrap_err();
        assert!(e.to_string().contains("epsilon.hold"), "{m}: {e}");
    }
}
