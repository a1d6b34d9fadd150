//! Frozen policies and checkpoints: a loaded frozen policy acts as the
//! learner's greedy policy on every observation tried, files round-trip to
//! the same bytes, training resumed from a checkpoint is bit-identical to
//! training never interrupted, and a file loaded against the wrong
//! environment, criterion or kind is refused with a message that names the
//! difference.

mod common;

use common::{random_observations, sands_agent};
use utree::policy::{FrozenTable, FrozenTree, Policy};
use utree::prelude::*;
use utree::rng::run_rngs;
use utree::train::{run_episode, Buffers};
use utree_envs::grid::{GridFootball, Opponents};
use utree_envs::physics::{ObsGroups, PhysicsConfig, PhysicsFootball};

/// How many of `obs` the policy and the agent act on alike.
fn agreement(policy: &dyn Policy, agent: &dyn Agent, obs: &[Vec<f64>]) -> usize {
    obs.iter()
        .filter(|o| policy.act(o).unwrap() == agent.greedy_action(o))
        .count()
}

fn trained_grid_tree(episodes: usize) -> (GridFootball, UTree<Sands, UnbiasedStore>) {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut a = sands_agent(&env, 0.01);
    train(&mut env, &mut a, episodes, 5, 100, |_, _, _| {}).unwrap();
    (env, a)
}

fn physics_env() -> PhysicsFootball {
    let cfg = PhysicsConfig::new(Opponents::Static)
        .obs(ObsGroups::Egocentric)
        .odometry(true);
    PhysicsFootball::new(cfg).unwrap()
}

#[test]
fn a_loaded_frozen_grid_tree_acts_as_the_learner_on_100000_observations() {
    let (env, a) = trained_grid_tree(3000);
    assert!(a.tree().n_leaves() > 10, "the tree learned splits");
    let json = a.freeze().to_json().unwrap();
    let frozen = FrozenTree::load_for(&json, env.spec()).unwrap();
    assert_eq!(frozen.learned_leaves(), a.tree().n_leaves());
    assert!(frozen.n_leaves() <= a.tree().n_leaves());
    let obs = random_observations(env.spec(), 100_000, 11);
    assert_eq!(agreement(&frozen, &a, &obs), obs.len());
    // Frozen without compaction, the Q-values too, bit for bit.
    let whole = FrozenTree::from_tree(a.tree(), "sands", serde_json::Value::Null);
    let whole = FrozenTree::load_for(&whole.to_json().unwrap(), env.spec()).unwrap();
    assert_eq!(whole.n_leaves(), a.tree().n_leaves());
    assert_eq!(agreement(&whole, &a, &obs), obs.len());
    for o in obs.iter().take(1000) {
        let leaf = a.tree().lookup(o);
        assert_eq!(whole.action_values(o).unwrap().unwrap(), a.tree().q(leaf));
    }
}

#[test]
fn a_loaded_frozen_physics_tree_acts_as_the_learner_on_100000_observations() {
    let mut env = physics_env();
    let mut p = UTreeParams::new().threshold(0.001);
    p.extensions.initial_bins = 3;
    let mut a: UTree<Sands, UnbiasedStore> =
        UTree::new(env.spec(), p.check().unwrap(), Sands::new(0.1).unwrap()).unwrap();
    train(&mut env, &mut a, 40, 3, 10, |_, _, _| {}).unwrap();
    let frozen = FrozenTree::load_for(&a.freeze().to_json().unwrap(), env.spec()).unwrap();
    let obs = random_observations(env.spec(), 100_000, 12);
    assert_eq!(agreement(&frozen, &a, &obs), obs.len());
}

#[test]
fn a_loaded_frozen_table_acts_as_flat_sarsa_on_100000_observations() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut s = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    train(&mut env, &mut s, 2000, 5, 100, |_, _, _| {}).unwrap();
    let t = FrozenTable::load_for(&s.freeze().to_json().unwrap(), env.spec()).unwrap();
    assert_eq!(t.n_cells(), s.visited());
    let obs = random_observations(env.spec(), 100_000, 13);
    assert_eq!(agreement(&t, &s, &obs), obs.len());
}

#[test]
fn saved_files_round_trip_to_the_same_bytes() {
    let (env, a) = trained_grid_tree(1500);
    let ckpt = a.to_json().unwrap();
    let back: UTree<Sands, UnbiasedStore> = UTree::from_json(&ckpt).unwrap();
    assert_eq!(back.to_json().unwrap(), ckpt);
    let frozen = a.freeze().to_json().unwrap();
    assert_eq!(FrozenTree::from_json(&frozen).unwrap().to_json().unwrap(), frozen);
    let mut env2 = env;
    let mut s = Sarsa::new(env2.spec(), SarsaParams::new().check().unwrap()).unwrap();
    train(&mut env2, &mut s, 300, 5, 100, |_, _, _| {}).unwrap();
    let sc = s.to_json().unwrap();
    assert_eq!(Sarsa::from_json(&sc).unwrap().to_json().unwrap(), sc);
    let st = s.freeze().to_json().unwrap();
    assert_eq!(FrozenTable::from_json(&st).unwrap().to_json().unwrap(), st);
    // A frozen tree is far smaller than its checkpoint (no samples).
    assert!(
        frozen.len() * 5 < ckpt.len(),
        "frozen {} bytes, checkpoint {}",
        frozen.len(),
        ckpt.len()
    );
}

/// Train `episodes` episodes on explicit generators (what a resumed run
/// keeps beside its checkpoint).
fn episodes(env: &mut GridFootball, agent: &mut dyn Agent, n: usize, rngs: &mut (Rng, Rng)) -> Vec<u32> {
    let mut buf = Buffers::default();
    (0..n)
        .map(|_| {
            run_episode(env, agent, &mut rngs.0, &mut rngs.1, &mut buf)
                .unwrap()
                .length
        })
        .collect()
}

#[test]
fn training_resumed_from_a_checkpoint_is_bit_identical() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let mut whole = sands_agent(&env, 0.01);
    let mut rngs = run_rngs(9);
    let mut lengths = episodes(&mut env, &mut whole, 2000, &mut rngs);
    // Interrupted after 1000 episodes, saved, loaded, resumed.
    let mut first = sands_agent(&env, 0.01);
    let mut rngs2 = run_rngs(9);
    let mut resumed_lengths = episodes(&mut env, &mut first, 1000, &mut rngs2);
    let mut resumed: UTree<Sands, UnbiasedStore> = UTree::from_json(&first.to_json().unwrap()).unwrap();
    resumed_lengths.extend(episodes(&mut env, &mut resumed, 1000, &mut rngs2));
    assert_eq!(resumed_lengths, lengths);
    assert_eq!(resumed.to_json().unwrap(), whole.to_json().unwrap());
    // Flat SARSA too.
    let mut s_whole = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    let mut r = run_rngs(4);
    lengths = episodes(&mut env, &mut s_whole, 600, &mut r);
    let mut s_first = Sarsa::new(env.spec(), SarsaParams::new().check().unwrap()).unwrap();
    let mut r2 = run_rngs(4);
    let mut l2 = episodes(&mut env, &mut s_first, 300, &mut r2);
    let mut s_resumed = Sarsa::from_json(&s_first.to_json().unwrap()).unwrap();
    l2.extend(episodes(&mut env, &mut s_resumed, 300, &mut r2));
    assert_eq!(l2, lengths);
    assert_eq!(s_resumed.to_json().unwrap(), s_whole.to_json().unwrap());
}

/// The same with the extensions that keep per-leaf state across episodes
/// (patience counters, the noise yardstick's cache): a resumed run is the
/// uninterrupted one, bit for bit.
#[test]
fn training_resumed_with_patience_and_the_yardstick_is_bit_identical() {
    let mut env = GridFootball::with_opponents(Opponents::Offender);
    let make = |env: &GridFootball| {
        let p = UTreeParams::new()
            .patience(Some(150))
            .noise_permutations(4)
            .check()
            .unwrap();
        UTree::<_, UnbiasedStore>::new(env.spec(), p, Sands::new(0.1).unwrap()).unwrap()
    };
    let mut whole = make(&env);
    let mut rngs = run_rngs(3);
    let lengths = episodes(&mut env, &mut whole, 1600, &mut rngs);
    assert!(
        whole.process_stats().noise_tests > 0,
        "the yardstick never ran: the test shows nothing"
    );
    let mut first = make(&env);
    let mut rngs2 = run_rngs(3);
    let mut resumed_lengths = episodes(&mut env, &mut first, 800, &mut rngs2);
    let mut resumed: UTree<Sands, UnbiasedStore> = UTree::from_json(&first.to_json().unwrap()).unwrap();
    resumed_lengths.extend(episodes(&mut env, &mut resumed, 800, &mut rngs2));
    assert_eq!(resumed_lengths, lengths);
    assert_eq!(resumed.to_json().unwrap(), whole.to_json().unwrap());
}

#[test]
fn a_file_for_another_environment_names_the_first_difference() {
    let (env, a) = trained_grid_tree(300);
    let frozen = a.freeze().to_json().unwrap();
    let physics = physics_env();
    let e = FrozenTree::load_for(&frozen, physics.spec()).unwrap_err();
    let (f0, p0) = (&env.spec().features[0].name, &physics.spec().features[0].name);
    assert_eq!(
        e.to_string(),
        format!(
            "the file does not fit this environment: feature 0 is `{f0}` in the file but `{p0}` in the environment"
        )
    );
    // One action renamed.
    let mut spec = env.spec().clone();
    spec.actions[2] = "jump".into();
    let e = FrozenTree::load_for(&frozen, &spec).unwrap_err();
    assert!(e.to_string().contains("action 2 is"), "{e}");
    // Narrowed bounds of one feature.
    let mut spec = env.spec().clone();
    if let FeatureKind::Discrete { max, .. } = &mut spec.features[1].kind {
        *max -= 1;
    }
    let e = FrozenTree::load_for(&frozen, &spec).unwrap_err();
    assert!(e.to_string().contains("feature 1"), "{e}");
    let ckpt = a.to_json().unwrap();
    let e = UTree::<Sands, UnbiasedStore>::load_for(&ckpt, physics.spec()).unwrap_err();
    assert!(e.to_string().contains("feature 0"), "{e}");
    // Evaluating a policy on another environment is refused too.
    let mut penv = physics_env();
    let (mut r1, mut r2) = (rng_from_seed(1), rng_from_seed(2));
    let e = utree::train::evaluate(&mut penv, &a.freeze(), 1, 0.0, &mut r1, &mut r2, 10).unwrap_err();
    assert!(e.to_string().contains("does not fit"), "{e}");
}

#[test]
fn a_file_of_another_kind_criterion_or_store_is_refused() {
    let (_, a) = trained_grid_tree(300);
    let ckpt = a.to_json().unwrap();
    let frozen = a.freeze().to_json().unwrap();
    let e = UTree::<Smgr, UnbiasedStore>::from_json(&ckpt).unwrap_err();
    assert!(e.to_string().contains("sands"), "{e}");
    let e = UTree::<Sands, BiasedStore>::from_json(&ckpt).unwrap_err();
    assert!(e.to_string().contains("unbiased store"), "{e}");
    let e = UTree::<Sands, UnbiasedStore>::from_json(&frozen).unwrap_err();
    assert!(e.to_string().contains("is a frozen tree policy"), "{e}");
    let e = FrozenTree::from_json(&ckpt).unwrap_err();
    assert!(e.to_string().contains("is a U-Tree checkpoint"), "{e}");
    let e = FrozenTable::from_json(&frozen).unwrap_err();
    assert!(e.to_string().contains("not a frozen table policy"), "{e}");
    let e = FrozenTree::from_json("[1, 2]").unwrap_err();
    assert!(e.to_string().contains("not a utree file"), "{e}");
}

#[test]
fn a_policy_refuses_an_observation_that_does_not_fit() {
    let (env, a) = trained_grid_tree(300);
    let f = a.freeze();
    let n = env.spec().n_features();
    assert!(f.act(&vec![0.0; n - 1]).is_err());
    let mut o = vec![0.0; n];
    o[0] = f64::NAN;
    assert!(f.act(&o).is_err());
}

#[test]
fn a_damaged_file_is_refused_by_its_checksum() {
    let (_, a) = trained_grid_tree(300);
    let json = a.freeze().to_json().unwrap();
    // Flip one digit of a Q-value inside the body: still valid JSON.
    let at = json.find("\"q\":[").unwrap() + 6;
    let mut bytes = json.clone().into_bytes();
    let i = (at..bytes.len())
        .find(|&i| bytes[i].is_ascii_digit() && bytes[i] != b'0')
        .unwrap();
    bytes[i] = if bytes[i] == b'9' { b'8' } else { bytes[i] + 1 };
    let damaged = String::from_utf8(bytes).unwrap();
    let e = FrozenTree::from_json(&damaged).unwrap_err();
    assert!(e.to_string().contains("checksum"), "{e}");
    // Without its checksum an edited file loads (on purpose), if what the
    // edit left still fits together: here a visit count.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["header"].as_object_mut().unwrap().remove("checksum");
    v["body"]["data"]["visits"][0] = serde_json::json!(12345);
    let edited = FrozenTree::from_json(&v.to_string()).unwrap();
    assert_eq!(edited.visits(0), 12345);
}
