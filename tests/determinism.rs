//! Determinism: equal seeds give bit-identical runs, and lockstep batches
//! give the runs of one at a time.

mod common;

use common::sands_agent;
use utree::prelude::*;
use utree::train::{run, RunConfig};
use utree_envs::grid::{GridFootball, Opponents};

#[test]
fn same_seed_gives_bit_identical_runs() {
    let run = |seed| {
        let mut env = GridFootball::with_opponents(Opponents::Midfielder);
        let mut a = sands_agent(&env, 0.01);
        let log = train(&mut env, &mut a, 1500, seed, 100, |_, _, _| {}).unwrap();
        (log, a.to_json().unwrap())
    };
    let (l1, t1) = run(7);
    let (l2, t2) = run(7);
    assert_eq!(l1, l2);
    assert_eq!(t1, t2);
    let (l3, _) = run(8);
    assert_ne!(l1.lengths, l3.lengths);
}

#[test]
fn lockstep_runs_are_bit_identical_to_runs_one_at_a_time() {
    // Flat SARSA (the case lockstep is for), a tree on each store, and a
    // run that stops early (stuck at the episode cap) beside runs that go
    // on: every run's result and agent match a run of its own.
    let kinds = [Opponents::Midfielder, Opponents::Offender, Opponents::Static];
    let cases: Vec<(Method, Vec<RunConfig>)> = vec![
        (
            Method::Sarsa,
            (0..3).map(|i| RunConfig::new(Method::Sarsa, 300, 10 + i)).collect(),
        ),
        (
            Method::Sands,
            (0..2).map(|i| RunConfig::new(Method::Sands, 200, 20 + i)).collect(),
        ),
        (Method::Ks, {
            let mut v: Vec<RunConfig> = (0..3).map(|i| RunConfig::new(Method::Ks, 200, 30 + i)).collect();
            v[1].threshold = Some(0.999);
            v[1].curve_every = 20;
            v[1].stop_above_moves = Some(500.0);
            for c in &mut v {
                c.curve_every = 20;
            }
            v
        }),
    ];
    for (m, cfgs) in cases {
        for kind in kinds {
            let mut envs: Vec<GridFootball> = cfgs.iter().map(|_| GridFootball::with_opponents(kind)).collect();
            let together = utree::train::run_lockstep(&mut envs, &cfgs).unwrap();
            assert_eq!(together.len(), cfgs.len());
            if m == Method::Ks {
                assert!(
                    together[1].0.stopped && !together[0].0.stopped,
                    "{kind}: the stuck run stops alone"
                );
            }
            for (cfg, (res, trained)) in cfgs.iter().zip(&together) {
                let mut env = GridFootball::with_opponents(kind);
                let (alone, alone_trained) = run(&mut env, cfg, |_, _| {}).unwrap();
                let strip = |r: &utree::train::RunResult| {
                    let mut r = r.clone();
                    r.wall_s = 0.0;
                    r
                };
                assert_eq!(strip(res), strip(&alone), "{m} vs {kind}, seed {}", cfg.seed);
                let probe = [
                    [1.0, 1.0, 5.0, 5.0, 0.0, 3.0, 2.0, 3.0, 4.0],
                    [4.0, 3.0, 4.0, 3.0, 1.0, 3.0, 2.0, 3.0, 4.0],
                ];
                for obs in probe {
                    assert_eq!(
                        trained.agent().greedy_action(&obs),
                        alone_trained.agent().greedy_action(&obs)
                    );
                }
            }
        }
    }
    // Mixed batches are refused with a message.
    let mut envs = vec![
        GridFootball::with_opponents(Opponents::Static),
        GridFootball::with_opponents(Opponents::Static),
    ];
    let mixed = [
        RunConfig::new(Method::Sarsa, 10, 1),
        RunConfig::new(Method::Sands, 10, 2),
    ];
    let e = utree::train::run_lockstep(&mut envs, &mixed).unwrap_err().to_string();
    assert!(e.contains("share the method"), "{e}");
}
