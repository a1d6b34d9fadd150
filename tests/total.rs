//! Every public constructor and loader takes arbitrary input without a
//! panic: it builds, or returns an error. Specs and features, the
//! parameter checks, the criteria's constructors, every `from_json` /
//! `load_for`, `from_bytes`, `Frozen::from_any_json` and `peek`, the discretiser, and
//! the helpers `q::argmax`, `epsilon_greedy` and `epsilon_z_greedy`, and
//! the `path=value` overrides of the suite's `--set` and Python's `config=`.

use proptest::prelude::*;
use utree::learn::{epsilon_greedy, epsilon_z_greedy, Discretizer, Held};
use utree::policy::peek;
use utree::prelude::*;
use utree::q::argmax;
use utree::train::RunConfig;
use utree_lab::overrides;

/// One of `items`, as an owned string.
fn one_of(items: &[&'static str]) -> impl Strategy<Value = String> {
    prop::sample::select(items.to_vec()).prop_map(String::from)
}

/// A `path=value` override: a real path of the run configuration or a
/// made-up one, and a value of any JSON kind, in range or far out of it.
fn any_override() -> impl Strategy<Value = String> {
    let paths = prop_oneof![
        one_of(&[
            "utree.alpha",
            "utree.gamma",
            "utree.capacity",
            "utree.min_leaf_samples",
            "utree.sample_steps",
            "utree.initial_bins",
            "utree.max_leaves",
            "utree.lambda",
            "utree.child_q",
            "utree.epsilon",
            "utree.epsilon.hold",
            "utree.split.min_side",
            "utree.split.min_share",
            "utree.split.max_thresholds",
            "utree.gate",
            "utree.novelty",
            "sarsa.bins",
            "sarsa.lambda",
            "sarsa.epsilon.start",
            "cqi.reservoir",
            "cqi.splits_per_feature",
            "cqi.bar_decay",
            "cqi.gamma",
            "cqi.max_leaves",
            "tau",
            "threshold",
            "igr_bins",
            "method",
            "episodes",
            "curve_every",
            "sands_advantage",
        ]),
        "[a-z_]{0,6}(\\.[a-z_]{0,6}){0,2}",
    ];
    let values = prop_oneof![
        one_of(&[
            "-1",
            "0",
            "1",
            "2",
            "3",
            "64",
            "65536",
            "1e12",
            "0.5",
            "-0.5",
            "1e308",
            "true",
            "null",
            "\"Zero\"",
            "\"SampleMean\"",
            "sands",
            "{}",
            "[]",
            "{\"reset\":1,\"decay\":0.9}",
            "{\"beta\":0.1,\"bins\":10}",
        ]),
        "\\PC{0,12}",
    ];
    (paths, values).prop_map(|(p, v)| format!("{p}={v}"))
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1e308),
        Just(0.0),
        -10.0f64..10.0,
    ]
}

fn any_feature() -> impl Strategy<Value = Feature> {
    prop_oneof![
        (any::<i64>(), any::<i64>(), "[a-z]{0,3}").prop_map(|(a, b, n)| Feature::discrete(n, a, b)),
        (-5i64..5, -5i64..5, "[a-z]{0,3}").prop_map(|(a, b, n)| Feature::discrete(n, a, b)),
        (any_f64(), any_f64(), "[a-z]{0,3}").prop_map(|(a, b, n)| Feature::continuous(n, a, b)),
    ]
}

fn any_spec() -> impl Strategy<Value = EnvSpec> {
    (
        proptest::collection::vec(any_feature(), 0..4),
        proptest::collection::vec("[a-z]{0,2}", 0..4),
    )
        .prop_map(|(features, actions)| EnvSpec {
            name: "any".into(),
            features,
            actions,
        })
}

/// Arbitrary text, and text near a real file: a valid file cut or spliced.
fn any_text() -> impl Strategy<Value = String> {
    let valid = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/v7/tree-checkpoint.json"
    ))
    .unwrap();
    let n = valid.len();
    prop_oneof![
        "\\PC{0,200}",
        "\\{\"header\":\\{.{0,80}\\},\"body\":.{0,40}\\}",
        (0..n, 0..n, "\\PC{0,20}").prop_map(move |(a, b, s)| {
            let (a, b) = (a.min(b), a.max(b));
            let (a, b) = (floor(&valid, a), floor(&valid, b));
            format!("{}{s}{}", &valid[..a], &valid[b..])
        }),
    ]
}

fn floor(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn specs_features_and_discretisers_never_panic(spec in any_spec(), bins in 0usize..100) {
        let ok = spec.validate().is_ok();
        for f in &spec.features {
            let _ = (f.cardinality(), f.label(), f.is_discrete());
        }
        let d = Discretizer::new(&spec, bins);
        prop_assert!(ok || d.is_err());
        let obs: Vec<f64> = spec.features.iter().map(|_| 0.5).collect();
        let _ = (spec.check_observation(&obs), spec.check_within_bounds(&obs));
        if let Ok(d) = d {
            let _ = d.index(&obs);
        }
    }

    #[test]
    fn parameter_checks_and_criteria_never_panic(
        alpha in any_f64(), gamma in any_f64(), start in any_f64(), decay in any_f64(), floor_ in any_f64(),
        capacity in any::<usize>(), min_leaf in any::<usize>(), threshold in any_f64(), bins in any::<usize>(),
        tau in any_f64(), igr_bins in any::<usize>(), spec in any_spec(), hold in proptest::option::of(any_f64()),
    ) {
        let epsilon = EpsilonSchedule { start, decay, min: floor_, hold };
        let mut p = UTreeParams::for_budget(100);
        p.alpha = alpha;
        p.gamma = gamma;
        p.epsilon = epsilon;
        p.capacity = capacity % 100_000;
        p.min_leaf_samples = min_leaf % 100_000;
        p.threshold = Some(threshold);
        let up = p.check();
        let sp = SarsaParams { alpha, gamma, epsilon, bins: bins % 1_000_000, ..SarsaParams::default() }.check();
        let (s, m, i) = (Sands::new(tau), Smgr::new(tau), Igr::new(igr_bins));
        let _ = Ks::new();
        if let (Ok(up), Ok(s)) = (up, s) {
            let _ = UTree::<Sands, UnbiasedStore>::new(&spec, up, s);
        }
        if let Ok(sp) = sp {
            let _ = Sarsa::new(&spec, sp);
        }
        let _ = (m, i);
    }

    #[test]
    fn overrides_apply_or_refuse_and_their_learners_build_or_refuse(
        sets in proptest::collection::vec(any_override(), 0..4), spec in any_spec(),
    ) {
        let base = RunConfig::new(Method::Sands, 50, 1);
        let Ok(sets) = sets.iter().map(|s| overrides::parse(s)).collect::<Result<Vec<_>, _>>() else {
            return Ok(());
        };
        if let Ok(cfg) = overrides::apply(&base, &sets) {
            let _ = cfg.validate();
            let _ = cfg.criterion();
            let _ = cfg.tree_learner::<UnbiasedStore>(&spec);
            if let Ok(p) = cfg.cqi_params().and_then(|p| p.check()) {
                let _ = Cqi::new(&spec, p);
            }
            if let Ok(p) = cfg.sarsa.clone().check() {
                let _ = Sarsa::new(&spec, p);
            }
        }
    }

    #[test]
    fn every_loader_refuses_or_loads_any_text(text in any_text(), spec in any_spec()) {
        let _ = peek(&text);
        let _ = Frozen::from_any_json(&text);
        let _ = FrozenTree::from_json(&text);
        let _ = FrozenTree::load_for(&text, &spec);
        let _ = FrozenTable::from_json(&text);
        let _ = FrozenTable::load_for(&text, &spec);
        let _ = UTree::<AnyCriterion, UnbiasedStore>::from_json(&text);
        let _ = UTree::<AnyCriterion, BiasedStore>::load_for(&text, &spec);
        let _ = UTree::<Sands, UnbiasedStore>::from_json(&text);
        let _ = Sarsa::from_json(&text);
        let _ = Sarsa::load_for(&text, &spec);
        let _ = Cqi::from_json(&text);
    }

    #[test]
    fn binary_loaders_refuse_or_load_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..300), cut in 0usize..2000, flip in any::<usize>()) {
        let _ = UTree::<AnyCriterion, UnbiasedStore>::from_bytes(&bytes);
        let _ = Sarsa::from_bytes(&bytes);
        let _ = Frozen::from_any_bytes(&bytes);
        // A real binary checkpoint cut or with a flipped byte.
        let valid = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/v7/tree-checkpoint.json")).unwrap();
        let mut real = UTree::<AnyCriterion, UnbiasedStore>::from_json(&valid).unwrap().to_bytes().unwrap();
        let _ = UTree::<AnyCriterion, UnbiasedStore>::from_bytes(&real[..cut.min(real.len())]);
        let i = flip % real.len();
        real[i] ^= 0x5a;
        let _ = UTree::<AnyCriterion, UnbiasedStore>::from_bytes(&real);
    }

    #[test]
    fn the_helpers_are_total(q in proptest::collection::vec(any_f64(), 0..6), eps in any_f64(), seed in any::<u64>()) {
        let a = argmax(&q);
        prop_assert!(a < q.len().max(1));
        let mut rng = rng_from_seed(seed);
        let b = epsilon_greedy(&q, eps, &mut rng);
        prop_assert!(b < q.len().max(1));
    }

    #[test]
    fn held_exploration_always_picks_an_action_of_the_row(
        rows in proptest::collection::vec(proptest::collection::vec(any_f64(), 0..6), 1..40),
        eps in any_f64(), hold in proptest::option::of(any_f64()), seed in any::<u64>(),
    ) {
        // Rows of changing length (a learner whose held action is not in
        // the next row) never give an action outside the row.
        let (mut rng, mut held) = (rng_from_seed(seed), Held::default());
        for q in &rows {
            let a = epsilon_z_greedy(q, eps, hold, &mut held, &mut rng);
            prop_assert!(a < q.len().max(1));
        }
    }
}
