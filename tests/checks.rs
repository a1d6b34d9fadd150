//! Checks: what an environment returns and the parameters a learner gets
//! are validated, with messages that say what is wrong.

use utree::prelude::*;

/// An environment that misbehaves in a chosen way.
struct Faulty {
    spec: EnvSpec,
    fault: u8,
    t: usize,
}

impl Env for Faulty {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut Vec<f64>) {
        self.t = 0;
        obs.extend_from_slice(&[0.0, 0.5]);
    }
    fn step(&mut self, _a: usize, _rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        self.t += 1;
        let mut reward = -0.01;
        match (self.fault, self.t) {
            (1, 3) => obs.push(1.0),
            (2, 3) => obs.extend_from_slice(&[1.0, f64::NAN]),
            (3, 3) => obs.extend_from_slice(&[7.0, 0.0]),
            (4, 3) => obs.extend_from_slice(&[0.5, 0.0]),
            (5, 3) => {
                obs.extend_from_slice(&[1.0, 0.0]);
                reward = f64::INFINITY;
            }
            _ => obs.extend_from_slice(&[1.0, 0.25]),
        }
        Step {
            reward,
            status: if self.t >= 5 {
                Status::Terminated
            } else {
                Status::Running
            },
            success: false,
        }
    }
}

#[test]
fn bad_environment_output_is_a_clear_error() {
    let spec = EnvSpec {
        name: "faulty".into(),
        features: vec![Feature::discrete("k", 0, 3), Feature::continuous("x", 0.0, 1.0)],
        actions: vec!["a".into(), "b".into()],
    };
    let expect = [
        (1, "wrote 1 values but its spec declares 2"),
        (2, "`x` is NaN"),
        (3, "integer in 0..=3"),
        (4, "integer in 0..=3"),
        (5, "must be finite numbers within"),
    ];
    for (fault, msg) in expect {
        let mut env = Faulty {
            spec: spec.clone(),
            fault,
            t: 0,
        };
        let p = UTreeParams::new().capacity(20).min_leaf_samples(10).check().unwrap();
        let mut a: UTree<Sands, UnbiasedStore> = UTree::new(&spec, p, Sands::new(0.1).unwrap()).unwrap();
        let e = train(&mut env, &mut a, 3, 1, 1, |_, _, _| {}).unwrap_err();
        assert!(e.to_string().contains(msg), "fault {fault}: {e}");
    }
    // A good run of the same env works.
    let mut env = Faulty {
        spec: spec.clone(),
        fault: 0,
        t: 0,
    };
    let mut a = Sarsa::new(&spec, SarsaParams::new().check().unwrap()).unwrap();
    train(&mut env, &mut a, 3, 1, 1, |_, _, _| {}).unwrap();
}

#[test]
fn bad_specs_and_params_are_clear_errors() {
    let mut spec = EnvSpec {
        name: "s".into(),
        features: vec![],
        actions: vec!["a".into()],
    };
    assert!(spec
        .validate()
        .unwrap_err()
        .to_string()
        .contains("no observation features"));
    spec.features = vec![Feature::discrete("k", 3, 1)];
    assert!(spec.validate().unwrap_err().to_string().contains("empty range"));
    spec.features = vec![Feature::continuous("x", 0.0, f64::INFINITY)];
    assert!(spec.validate().unwrap_err().to_string().contains("finite bounds"));
    spec.features = vec![Feature::discrete("k", 0, 1), Feature::discrete("k", 0, 1)];
    assert!(spec.validate().unwrap_err().to_string().contains("used twice"));

    let e = UTreeParams::new().min_leaf_samples(400).check().unwrap_err();
    assert!(e.to_string().contains("min_leaf_samples"), "{e}");
    assert!(UTreeParams::new().alpha(0.0).check().is_err());
    assert!(
        UTreeParams::new().gamma(1.0).check().is_ok(),
        "a discount of 1 suits episodes bounded by a time limit"
    );
    assert!(UTreeParams::new().gamma(1.0 + 1e-9).check().is_err());
    assert!(UTreeParams::new().threshold(f64::NAN).check().is_err());
    assert!(UTreeParams::new().min_side(0).check().is_err());
    let e = UTreeParams::new().reevaluate_after(0).check().unwrap_err();
    assert!(e.to_string().contains("reevaluate_after"), "{e}");
    let e = UTreeParams::new().max_leaves(Some(0)).check().unwrap_err();
    assert!(e.to_string().contains("max_leaves"), "{e}");
    let e = UTreeParams::new().patience(Some(0)).check().unwrap_err();
    assert!(e.to_string().contains("patience"), "{e}");
    let paper = UTreeParams::paper();
    assert_eq!(paper.extensions.patience, None);
    assert_eq!(paper.extensions.noise_permutations, 0);
    assert_eq!(UTreeParams::for_budget(100_000), UTreeParams::default());
    assert_eq!(UTreeParams::for_budget(8_000).extensions.patience, Some(2_000));
    let eps = EpsilonSchedule {
        decay: 1.5,
        ..Default::default()
    };
    assert!(UTreeParams::new()
        .epsilon(eps)
        .check()
        .unwrap_err()
        .to_string()
        .contains("epsilon.decay"));
    assert!(SarsaParams::new().bins(0).check().is_err());
    assert!(Method::parse("ksx").unwrap_err().to_string().contains("sands"));
}
