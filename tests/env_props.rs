//! Property tests of the per-step fast paths against their plain
//! definitions: the compiled observation check ([`ObsCheck`]) against
//! [`EnvSpec::check_observation`], and the flat table's cell index against
//! the mixed-radix formula.

use proptest::prelude::*;
use utree::env::{EnvSpec, Feature, ObsCheck};
use utree::learn::Discretizer;

/// A value that is often valid, often just outside, sometimes not an
/// integer or not finite.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-12i64..12).prop_map(|v| v as f64),
        1 => -12.0f64..12.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(-0.0),
        1 => prop_oneof![Just(2f64.powi(51)), Just(-(2f64.powi(52))), Just(2f64.powi(60) + 2048.0), Just(0.5 + 2f64.powi(51))],
    ]
}

/// A spec of discrete (some with ranges past `+-2^51`) and continuous features.
fn spec() -> impl Strategy<Value = EnvSpec> {
    let feature = prop_oneof![
        (-10i64..10, 0i64..8).prop_map(|(min, w)| (min, min + w, false)),
        Just((-(1i64 << 60), 1i64 << 60, false)),
        Just((0i64, 1i64 << 52, false)),
        (-10.0f64..10.0, 0.1f64..5.0).prop_map(|(lo, w)| (lo as i64, (lo + w) as i64, true)),
    ];
    prop::collection::vec(feature, 1..6).prop_map(|fs| EnvSpec {
        name: "prop".into(),
        features: fs
            .into_iter()
            .enumerate()
            .map(|(i, (min, max, cont))| {
                if cont {
                    Feature::continuous(format!("c{i}"), min as f64, max as f64 + 1.0)
                } else {
                    Feature::discrete(format!("d{i}"), min, max)
                }
            })
            .collect(),
        actions: vec!["a".into()],
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn compiled_check_agrees_with_the_spec(
        spec in spec(),
        obs in prop::collection::vec(value(), 0..7),
    ) {
        let check = ObsCheck::new(&spec);
        let expected = spec.check_observation(&obs).is_ok();
        prop_assert_eq!(check.passes(&obs), expected, "{:?} on {:?}", obs, spec.features);
        prop_assert_eq!(check.check(&spec, &obs).is_ok(), expected);
        // A check prepared for another spec is rebuilt for this one.
        let mut other = ObsCheck::new(&EnvSpec {
            name: "other".into(),
            features: vec![Feature::discrete("z", 0, 1)],
            actions: vec!["a".into()],
        });
        other.prepare(&spec);
        prop_assert_eq!(&other, &check);
    }

    #[test]
    fn cell_index_is_the_mixed_radix_number(
        sizes in prop::collection::vec(1i64..6, 1..7),
        picks in prop::collection::vec(0.0f64..1.0, 7),
    ) {
        let spec = EnvSpec {
            name: "radix".into(),
            features: sizes.iter().enumerate().map(|(i, &n)| Feature::discrete(format!("f{i}"), -2, n - 3)).collect(),
            actions: vec!["a".into()],
        };
        let d = Discretizer::new(&spec, 4).unwrap();
        let digits: Vec<i64> = sizes.iter().zip(&picks).map(|(&n, &p)| ((p * n as f64) as i64).min(n - 1)).collect();
        let obs: Vec<f64> = digits.iter().map(|&k| (k - 2) as f64).collect();
        let expected = digits.iter().zip(&sizes).fold(0u64, |idx, (&k, &n)| idx * n as u64 + k as u64);
        prop_assert_eq!(d.index(&obs), expected);
        prop_assert!(d.index(&obs) < d.cells());
    }
}

/// The distractor wrapper adds k features in [0, 1] after the env's own,
/// names them, leaves rewards and statuses alone, and with k = 0 changes
/// nothing at all.
#[test]
fn distractors_add_irrelevant_features_and_nothing_else() {
    use utree::env::{Distractors, Env, Status};
    use utree::rng::rng_from_seed;
    use utree_envs::classic::CartPole;
    let run = |k: usize| {
        let mut env = Distractors::new(CartPole::new(), k);
        let mut rng = rng_from_seed(5);
        let mut obs = Vec::new();
        env.reset(&mut rng, &mut obs);
        let mut rows = vec![obs.clone()];
        let mut steps = Vec::new();
        for t in 0..30 {
            obs.clear();
            steps.push(env.step(t % 2, &mut rng, &mut obs));
            rows.push(obs.clone());
        }
        (env.spec().clone(), rows, steps)
    };
    let (spec0, rows0, steps0) = run(0);
    let mut plain = CartPole::new();
    assert_eq!(spec0.features, plain.spec().features);
    let mut rng = rng_from_seed(5);
    let mut obs = Vec::new();
    plain.reset(&mut rng, &mut obs);
    assert_eq!(obs, rows0[0], "k = 0 leaves the env as it is");
    let (spec, rows, steps) = run(5);
    let names: Vec<&str> = spec.features[4..].iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["noise_0", "drift_0", "noise_1", "drift_1", "noise_2"]);
    for r in &rows {
        assert_eq!(r.len(), 9);
        assert!(r[4..].iter().all(|v| (0.0..=1.0).contains(v)), "{r:?}");
    }
    // Drifts move slowly, noise does not.
    let jump = |f: usize| rows.windows(2).map(|w| (w[1][f] - w[0][f]).abs()).fold(0.0, f64::max);
    assert!(jump(5) <= 0.05 + 1e-12 && jump(7) <= 0.05 + 1e-12);
    assert!(jump(4) > 0.1);
    // The task itself is untouched: the cart draws its start first and
    // then no more, so its states, rewards and statuses are those of k = 0.
    let r: Vec<(f64, Status)> = steps.iter().map(|s| (s.reward, s.status)).collect();
    let r0: Vec<(f64, Status)> = steps0.iter().map(|s| (s.reward, s.status)).collect();
    assert_eq!(r, r0);
    for (a, b) in rows.iter().zip(&rows0) {
        assert_eq!(a[..4], b[..4]);
    }
}
