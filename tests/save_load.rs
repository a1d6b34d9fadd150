//! Saving and loading: a tree survives JSON, corrupt saves are refused, and
//! old run records parse under the new names.

mod common;

use common::sands_agent;
use utree::prelude::*;
use utree::train::run_greedy_episode;
use utree_envs::grid::{GridFootball, Opponents};

#[test]
fn tree_survives_save_and_load() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, 2000, 5, 100, |_, _, _| {}).unwrap();
    let json = a.to_json().unwrap();
    let b: UTree<Sands, UnbiasedStore> = UTree::from_json(&json).unwrap();
    assert_eq!(a.stats(), b.stats());
    // The loaded tree plays the same greedy episodes.
    let play = |agent: &UTree<Sands, UnbiasedStore>| {
        let mut rng = rng_from_seed(1);
        let mut buf = utree::train::Buffers::default();
        let mut env = GridFootball::with_opponents(Opponents::Offender);
        (0..20)
            .map(|_| {
                run_greedy_episode(&mut env, &agent.freeze(), &mut rng, &mut buf, 200)
                    .unwrap()
                    .length
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(play(&a), play(&b));
    // Same greedy action everywhere the tree was trained.
    let mut compared = 0;
    for leaf in b.tree().leaves() {
        for i in 0..leaf.samples.len() {
            let o = &leaf.samples.obs(b.tree().coder(), i);
            assert_eq!(a.greedy_action(o), b.greedy_action(o));
            compared += 1;
        }
    }
    assert!(compared > 0, "the loaded tree keeps its samples");
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["header"]["format"] = serde_json::json!(99);
    let bad = v.to_string();
    let e = UTree::<Sands, UnbiasedStore>::from_json(&bad).unwrap_err();
    assert!(e.to_string().contains("layout version 99"), "{e}");
    assert!(UTree::<Sands, UnbiasedStore>::from_json("{}").is_err());
    // A split whose children are not side by side is a corrupt save (the
    // lookup links need `right = left + 1`), not a silent mis-lookup.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    // (Re-serialised, the body's bytes change: drop the checksum.)
    v["header"].as_object_mut().unwrap().remove("checksum");
    let root = &mut v["body"]["data"]["tree"]["nodes"][0]["Split"];
    root["right"] = root["left"].clone();
    let e = UTree::<Sands, UnbiasedStore>::from_json(&v.to_string()).unwrap_err();
    assert!(e.to_string().contains("not adjacent"), "{e}");
}

/// Run records written before the renames (`moves_last`, `goal_rate_last`,
/// `moves_curve`, `goal_curve`) still parse as a `RunResult`, and a result
/// keeps its figures through JSON.
#[test]
fn old_run_records_parse_under_the_new_names() {
    let old = r#"{"method": "sands", "opponents": "static", "run": 0, "seed": 5, "episodes": 100000, "threshold": 0.01, "tau": 0.1, "moves_last": 11.5653, "leaves": 2452, "depth": 7, "goal_rate_last": 0.999, "evaluations": 3, "steps": 1394610, "wall_s": 0.1, "moves_curve": [133.912, 26.141], "goal_curve": [0.5, 1.0], "leaves_curve": [1122, 1122], "greedy_moves": 10.4, "stopped": false}"#;
    let r: utree::train::RunResult = serde_json::from_str(old).unwrap();
    assert_eq!(r.mean_length_last, 11.5653);
    assert_eq!(r.success_rate_last, 0.999);
    assert_eq!(r.length_curve, vec![133.912, 26.141]);
    assert_eq!(r.success_curve, vec![0.5, 1.0]);
    let back: utree::train::RunResult = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);
}
