//! Criterion values computed by hand or from a reference implementation
//! (SciPy 1.x, `scipy.stats.kstwobign.sf`), and the eq. 19 identity.

use utree::env::{EnvSpec, Feature};
use utree::split::{kolmogorov_sf, ks_pvalue, ks_statistic};
use utree::split::{CandidateStats, Criterion, Igr, Ks, Sands, Smgr};
use utree::split::{SplitParams, Splitter};
use utree::tree::{Coder, SampleBlock};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn kolmogorov_survival_matches_scipy() {
    // scipy.stats.kstwobign.sf(l)
    let reference = [
        (0.1, 1.0),
        (0.3, 0.9999906941986655),
        (0.5, 0.9639452436648751),
        (0.8, 0.5441424115741981),
        (1.0, 0.26999967167735456),
        (1.2, 0.11224966667072497),
        (1.5, 0.022217962616525127),
        (2.0, 0.0006709252557796953),
        (3.0, 3.045995948942526e-08),
    ];
    for (l, p) in reference {
        assert!(
            close(kolmogorov_sf(l), p, 1e-10),
            "lambda {l}: {} vs {p}",
            kolmogorov_sf(l)
        );
    }
}

#[test]
fn two_sample_ks_matches_scipy() {
    let a = [0.1, 0.4, 0.4, 0.9, 1.3, 2.0, 2.2];
    let b = [0.5, 0.6, 1.4, 1.5, 2.5, 3.0, 3.1, 3.3];
    // scipy.stats.ks_2samp(a, b).statistic == 0.5;
    // kstwobign.sf(sqrt(7*8/15) * 0.5) == 0.3081329677736096
    assert!(close(ks_statistic(&a, &b), 0.5, 1e-15));
    assert!(close(ks_pvalue(0.5, 7, 8), 0.3081329677736096, 1e-10));
}

/// A one-feature block: `left` values at x = 0, `right` values at x = 1,
/// each `(action, value)`.
type Fixture = (EnvSpec, Coder, SampleBlock, Vec<f64>);

fn block(feature: Feature, n_actions: usize, left: &[(usize, f64)], right: &[(usize, f64)], xs: (f64, f64)) -> Fixture {
    let spec = EnvSpec {
        name: "t".into(),
        features: vec![feature],
        actions: (0..n_actions).map(|a| format!("a{a}")).collect(),
    };
    let coder = Coder::new(&spec);
    let mut b = SampleBlock::new(&coder, 1000);
    let mut values = Vec::new();
    for (x, side) in [(xs.0, left), (xs.1, right)] {
        for &(a, v) in side {
            b.push(&coder, &[x], a, 0.0, &[x], 0, 0);
            values.push(v);
        }
    }
    (spec, coder, b, values)
}

fn best<C: Criterion>(
    c: &mut C,
    spec: &EnvSpec,
    coder: &Coder,
    b: &SampleBlock,
    v: &[f64],
) -> Option<utree::split::Candidate> {
    Splitter::new().best_split(spec, coder, &SplitParams::default(), c, b, v)
}

type Side = Vec<(usize, f64)>;

fn mirrored() -> (Side, Side) {
    let left = vec![(0, 1.0), (0, 1.0), (0, 1.0), (1, 0.0), (1, 0.0), (1, 0.0)];
    let right = vec![(0, 0.0), (0, 0.0), (0, 0.0), (1, 1.0), (1, 1.0), (1, 1.0)];
    (left, right)
}

#[test]
fn sands_by_hand() {
    // Action 0 is worth 1 on the left and 0 on the right, action 1 the
    // reverse; tau = 1. Parent means 0.5/0.5, so pi = (1/2, 1/2); on the
    // left pi_1 = (e/(e+1), 1/(e+1)); rho = 1/2. SANDS = 1/2 (e/(e+1) - 1/2).
    let (l, r) = mirrored();
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 2, &l, &r, (0.0, 1.0));
    let e = std::f64::consts::E;
    let expect = 0.5 * (e / (e + 1.0) - 0.5);
    let c = best(&mut Sands::new(1.0).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert!(close(c.score.value, expect, 1e-12), "{} vs {expect}", c.score.value);
    assert_eq!(c.threshold, 0.5);
    assert_eq!(c.m_left, 6);
}

#[test]
fn smgr_by_hand() {
    let (l, r) = mirrored();
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 2, &l, &r, (0.0, 1.0));
    let e = std::f64::consts::E;
    let p1 = e / (e + 1.0);
    let p2 = 1.0 / (e + 1.0);
    let num = -0.5 * 0.5f64.ln() + 0.5 * p1 * p1.ln() + 0.5 * p2 * p2.ln();
    let expect = num / 2f64.ln();
    let c = best(&mut Smgr::new(1.0).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert!(close(c.score.value, expect, 1e-12), "{} vs {expect}", c.score.value);
}

#[test]
fn igr_by_hand() {
    // Left: four values 0 and two values 1; right: six values 1.
    // H(S) = H(1/3), H(S1) = H(1/3), H(S2) = 0, split info 1 bit:
    // IGR = H(1/3) / 2.
    let left = [(0, 0.0), (0, 0.0), (0, 0.0), (0, 0.0), (0, 1.0), (0, 1.0)];
    let right = [(0, 1.0); 6];
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 1, &left, &right, (0.0, 1.0));
    let h = -(1.0 / 3.0 * (1.0f64 / 3.0).log2() + 2.0 / 3.0 * (2.0f64 / 3.0).log2());
    let c = best(&mut Igr::new(10).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert!(close(c.score.value, h / 2.0, 1e-12), "{} vs {}", c.score.value, h / 2.0);
    assert!(close(c.score.statistic, h / 2.0, 1e-12));
}

#[test]
fn ks_criterion_matches_the_reference_test() {
    let a = [0.1, 0.4, 0.4, 0.9, 1.3, 2.0, 2.2];
    let bv = [0.5, 0.6, 1.4, 1.5, 2.5, 3.0, 3.1, 3.3];
    let left: Vec<_> = a.iter().map(|&v| (0, v)).collect();
    let right: Vec<_> = bv.iter().map(|&v| (0, v)).collect();
    // Continuous feature: the threshold is the midpoint 0.4 of 0.2 and 0.6.
    let (spec, coder, b, v) = block(Feature::continuous("x", 0.0, 1.0), 1, &left, &right, (0.2, 0.6));
    let c = best(&mut Ks::new(), &spec, &coder, &b, &v).unwrap();
    assert!(close(c.score.statistic, 0.5, 1e-15));
    assert!(close(c.score.value, 1.0 - 0.3081329677736096, 1e-10));
    assert!(close(c.threshold, 0.4, 1e-15));
}

#[test]
fn min_side_and_supported_actions() {
    // Action 1 has only 2 samples on the left: unsupported, so only action 0
    // counts; with min_side 7 no side is big enough.
    let left = [(0, 1.0), (0, 1.0), (0, 1.0), (1, 5.0), (1, 5.0)];
    let right = [(0, 0.0), (0, 0.0), (0, 0.0), (1, -5.0), (1, -5.0), (1, -5.0)];
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 2, &left, &right, (0.0, 1.0));
    let c = best(&mut Sands::new(0.5).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert_eq!(c.score.action, Some(0));
    let p = SplitParams {
        min_side: 7,
        ..SplitParams::default()
    };
    assert!(Splitter::new()
        .best_split(&spec, &coder, &p, &mut Sands::new(0.5).unwrap(), &b, &v)
        .is_none());
    // No action with min_side samples on both sides: no split.
    let left = [(0, 1.0), (1, 1.0), (0, 1.0)];
    let right = [(1, 0.0), (0, 0.0), (1, 0.0), (0, 0.0)];
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 2, &left, &right, (0.0, 1.0));
    assert!(best(&mut Sands::new(0.5).unwrap(), &spec, &coder, &b, &v).is_none());
}

#[test]
fn equal_values_score_zero_the_start_up_barrier() {
    // All samples worth the same: SANDS and SMGR see no gain.
    let left = [(0, -0.3); 8];
    let right = [(0, -0.3); 8];
    let (spec, coder, b, v) = block(Feature::discrete("x", 0, 1), 1, &left, &right, (0.0, 1.0));
    let s = best(&mut Sands::new(0.1).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert!(s.score.value.abs() < 1e-15);
    let s = best(&mut Smgr::new(0.1).unwrap(), &spec, &coder, &b, &v).unwrap();
    assert!(s.score.value.abs() < 1e-12);
    let s = best(&mut Ks::new(), &spec, &coder, &b, &v).unwrap();
    assert_eq!(s.score.statistic, 0.0);
}

#[test]
fn histogram_and_sorted_sweeps_agree() {
    // The same data as a coded discrete feature (histogram sweep) and as a
    // continuous one (sorted sweep) gives the same best score.
    let mut state = 12345u64;
    let mut next = || {
        state = utree::rng::splitmix64(state);
        state
    };
    let spec_d = EnvSpec {
        name: "d".into(),
        features: vec![Feature::discrete("x", 0, 6), Feature::discrete("y", 0, 3)],
        actions: (0..4).map(|a| a.to_string()).collect(),
    };
    let mut spec_c = spec_d.clone();
    spec_c.features = vec![Feature::continuous("x", 0.0, 6.0), Feature::continuous("y", 0.0, 3.0)];
    let (cd, cc) = (Coder::new(&spec_d), Coder::new(&spec_c));
    let (mut bd, mut bc) = (SampleBlock::new(&cd, 300), SampleBlock::new(&cc, 300));
    let mut values = Vec::new();
    for _ in 0..300 {
        let x = (next() % 7) as f64;
        let y = (next() % 4) as f64;
        let a = (next() % 4) as usize;
        bd.push(&cd, &[x, y], a, 0.0, &[x, y], 0, 0);
        bc.push(&cc, &[x, y], a, 0.0, &[x, y], 0, 0);
        values.push(x * 0.1 * a as f64 - y * 0.05 + (next() % 100) as f64 * 0.001);
    }
    for tau in [0.05, 0.3] {
        let d = best(&mut Sands::new(tau).unwrap(), &spec_d, &cd, &bd, &values).unwrap();
        let c = best(&mut Sands::new(tau).unwrap(), &spec_c, &cc, &bc, &values).unwrap();
        assert_eq!((d.feature, d.threshold, d.m_left), (c.feature, c.threshold, c.m_left));
        assert!(close(d.score.value, c.score.value, 1e-12));
        let d = best(&mut Smgr::new(tau).unwrap(), &spec_d, &cd, &bd, &values).unwrap();
        let c = best(&mut Smgr::new(tau).unwrap(), &spec_c, &cc, &bc, &values).unwrap();
        assert_eq!((d.feature, d.threshold), (c.feature, c.threshold));
        assert!(close(d.score.value, c.score.value, 1e-12));
    }
}

fn stats<'a>(lc: &'a [u32], tc: &'a [u32], ls: &'a [f64], ts: &'a [f64], sup: &'a [bool]) -> CandidateStats<'a> {
    CandidateStats {
        left_count: lc,
        total_count: tc,
        left_sum: ls,
        total_sum: ts,
        m_left: lc.iter().sum(),
        m: tc.iter().sum(),
        supported: sup,
    }
}

#[test]
fn equation_19_identity_holds() {
    // With rho_i^a = rho_i for every action (1/3 of each action's samples on
    // the left), sum_a SMGR-numerator(a) = SANDS_sum / tau + log sum_a prod_i pi_i(a)^rho_i.
    let tau = 0.37;
    let (lc, tc, q1, q2) = EVEN_RHO;
    let (ls, ts) = shifted(&lc, &tc, &q1, &q2, 0.0);
    let sup = [true; 4];
    let c = stats(&lc, &tc, &ls, &ts, &sup);
    let sands: f64 = Sands::new(tau).unwrap().terms(&c).iter().sum();
    let smgr: f64 = Smgr::new(tau).unwrap().numerators(&c).iter().sum();
    let softmax = |q: &[f64; 4]| {
        let z: f64 = q.iter().map(|v| (v / tau).exp()).sum();
        q.map(|v| (v / tau).exp() / z)
    };
    let (p1, p2) = (softmax(&q1), softmax(&q2));
    let rho = 1.0 / 3.0;
    let penalty = (0..4)
        .map(|a| p1[a].powf(rho) * p2[a].powf(1.0 - rho))
        .sum::<f64>()
        .ln();
    assert!(
        close(smgr, sands / tau + penalty, 1e-12),
        "{smgr} vs {}",
        sands / tau + penalty
    );
}

#[test]
fn smgr_numerator_decomposes_per_action() {
    // General rho_i^a: numerator(a) = SANDS_a / tau + pi(a) log Z - sum_i rho_i^a pi_i(a) log Z_i
    // with Z, Z_i the softmax normalisers of Qhat(S, .), Qhat(S_i, .).
    let tau = 0.2;
    let lc = [3u32, 17, 8, 25, 5];
    let tc = [20u32, 30, 11, 40, 9];
    let ls = [0.6, -1.1, 2.0, 0.3, -0.4];
    let ts = [1.0, -2.5, 2.4, 1.7, -0.1];
    let sup = [true, true, true, true, false];
    let c = stats(&lc, &tc, &ls, &ts, &sup);
    let sands = Sands::new(tau).unwrap().terms(&c);
    let smgr = Smgr::new(tau).unwrap().numerators(&c);
    let logz = |q: &dyn Fn(usize) -> f64| (0..5).filter(|&a| sup[a]).map(|a| (q(a) / tau).exp()).sum::<f64>().ln();
    let (lz, lz1, lz2) = (
        logz(&|a| c.q_parent(a)),
        logz(&|a| c.q_left(a)),
        logz(&|a| c.q_right(a)),
    );
    for a in 0..4 {
        let pi = ((c.q_parent(a) / tau) - lz).exp();
        let pi1 = ((c.q_left(a) / tau) - lz1).exp();
        let pi2 = ((c.q_right(a) / tau) - lz2).exp();
        let r1 = c.rho_left(a);
        let expect = sands[a] / tau + pi * lz - r1 * pi1 * lz1 - (1.0 - r1) * pi2 * lz2;
        assert!(close(smgr[a], expect, 1e-10), "action {a}: {} vs {expect}", smgr[a]);
    }
    assert!(smgr[4].is_nan() && sands[4].is_nan());
}

#[test]
fn parent_estimate_is_the_weighted_mean_of_the_children() {
    let lc = [4u32, 6];
    let tc = [10u32, 9];
    let ls = [2.0, -3.0];
    let ts = [5.0, -1.0];
    let sup = [true, true];
    let c = stats(&lc, &tc, &ls, &ts, &sup);
    for a in 0..2 {
        let r = c.rho_left(a);
        assert!(close(c.q_parent(a), r * c.q_left(a) + (1.0 - r) * c.q_right(a), 1e-14));
    }
}

#[test]
fn bad_criterion_parameters_are_rejected() {
    assert!(Sands::new(0.0).unwrap_err().to_string().contains("tau"));
    assert!(Smgr::new(f64::NAN).is_err());
    assert!(Igr::new(1).unwrap_err().to_string().contains("bins"));
}

/// A 4-action candidate with a third of every action's samples on the left
/// (`rho_i^a = rho_i`): left counts, total counts, left and right means.
const EVEN_RHO: ([u32; 4], [u32; 4], [f64; 4], [f64; 4]) = (
    [10, 20, 30, 40],
    [30, 60, 90, 120],
    [0.3, -0.2, 0.9, 0.1],
    [-0.5, 0.4, 0.2, 0.6],
);

/// Stats of a 4-action candidate with side means `q1`, `q2` shifted by `c`.
fn shifted(lc: &[u32; 4], tc: &[u32; 4], q1: &[f64; 4], q2: &[f64; 4], c: f64) -> (Vec<f64>, Vec<f64>) {
    let ls: Vec<f64> = (0..4).map(|a| (q1[a] + c) * lc[a] as f64).collect();
    let ts: Vec<f64> = (0..4).map(|a| ls[a] + (q2[a] + c) * (tc[a] - lc[a]) as f64).collect();
    (ls, ts)
}

#[test]
fn sands_advantage_form_ignores_the_level_of_the_values_and_the_paper_form_does_not() {
    let tau = 0.1;
    let lc = [12u32, 20, 9, 30];
    let tc = [40u32, 50, 30, 60];
    let q1 = [0.05, -0.02, 0.11, 0.0];
    let q2 = [-0.04, 0.08, 0.01, 0.03];
    let sup = [true; 4];
    let (ls0, ts0) = shifted(&lc, &tc, &q1, &q2, 0.0);
    let (ls, ts) = shifted(&lc, &tc, &q1, &q2, -10.0);
    let (c0, c) = (stats(&lc, &tc, &ls0, &ts0, &sup), stats(&lc, &tc, &ls, &ts, &sup));
    let mut adv = Sands::new(tau).unwrap().with_advantage(true);
    let (a0, a) = (adv.terms(&c0), adv.terms(&c));
    for k in 0..4 {
        assert!(close(a0[k], a[k], 1e-9), "action {k}: {} vs {}", a0[k], a[k]);
    }
    assert!(close(adv.score(&c0).unwrap().value, adv.score(&c).unwrap().value, 1e-9));
    // The paper's per-action terms move with the shift: by
    // c * sum_i rho_i^a (pi_i(a) - pi(a)), far more than the gain itself.
    let mut paper = Sands::new(tau).unwrap();
    let (p0, p) = (paper.terms(&c0), paper.terms(&c));
    let moved = (0..4).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max);
    let gain = a0.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(
        moved > 10.0 * gain,
        "shift moved the paper's terms by {moved}, gain {gain}"
    );
}

#[test]
fn sands_forms_sum_to_the_same_gain() {
    // With rho_i^a the same for every action the baselines cancel in the sum
    // over actions: both forms give the expected gain of the children's
    // softmax policies over the leaf's.
    let tau = 0.25;
    let (lc, tc, q1, q2) = EVEN_RHO;
    let sup = [true; 4];
    let (ls, ts) = shifted(&lc, &tc, &q1, &q2, 0.0);
    let c = stats(&lc, &tc, &ls, &ts, &sup);
    let paper: f64 = Sands::new(tau).unwrap().terms(&c).iter().sum();
    let adv: f64 = Sands::new(tau).unwrap().with_advantage(true).terms(&c).iter().sum();
    assert!(close(paper, adv, 1e-12), "{paper} vs {adv}");
    // By hand: sum_i rho_i sum_a (pi_i(a) - pi(a)) Qhat(S_i, a).
    let softmax = |q: &[f64]| {
        let z: f64 = q.iter().map(|v| (v / tau).exp()).sum();
        q.iter().map(|v| (v / tau).exp() / z).collect::<Vec<_>>()
    };
    let qp: Vec<f64> = (0..4).map(|a| c.q_parent(a)).collect();
    let (p, p1, p2) = (softmax(&qp), softmax(&q1), softmax(&q2));
    let rho = 1.0 / 3.0;
    let gain: f64 = (0..4)
        .map(|a| rho * (p1[a] - p[a]) * q1[a] + (1.0 - rho) * (p2[a] - p[a]) * q2[a])
        .sum();
    assert!(close(adv, gain, 1e-12), "{adv} vs {gain}");
}

/// A block that keeps its code histogram and one that does not (its
/// histogram would be larger than its keys) give the same search, and the
/// kept histogram follows replacements and splits.
#[test]
fn kept_and_counted_histograms_give_the_same_search() {
    let spec = EnvSpec {
        name: "h".into(),
        features: vec![Feature::discrete("x", 0, 199), Feature::discrete("y", 0, 3)],
        actions: (0..3).map(|a| a.to_string()).collect(),
    };
    let coder = Coder::new(&spec);
    // 200 * 3 + 4 * 3 codes and actions: kept at capacity 400, not at 100.
    let (mut kept, mut counted) = (SampleBlock::new(&coder, 400), SampleBlock::new(&coder, 100));
    assert!(kept.code_counts().is_some() && counted.code_counts().is_none());
    let mut state = 7u64;
    let mut next = || {
        state = utree::rng::splitmix64(state);
        state
    };
    let mut values = Vec::new();
    for i in 0..160 {
        let (x, y, a) = ((next() % 200) as f64, (next() % 4) as f64, (next() % 3) as usize);
        let v = (x / 200.0) * a as f64 - 0.1 * y + (next() % 100) as f64 * 0.001;
        if i < 100 {
            kept.push(&coder, &[x, y], a, 0.0, &[x, y], 0, 0);
            counted.push(&coder, &[x, y], a, 0.0, &[x, y], 0, 0);
            values.push(v);
        } else {
            let slot = (next() % 100) as usize;
            kept.overwrite(&coder, slot, &[x, y], a, 0.0, &[x, y], 0, 0);
            counted.overwrite(&coder, slot, &[x, y], a, 0.0, &[x, y], 0, 0);
            values[slot] = v;
        }
    }
    assert_eq!(kept.check_counts(&coder), Ok(()));
    let a = best(&mut Sands::new(0.1).unwrap(), &spec, &coder, &kept, &values).unwrap();
    let b = best(&mut Sands::new(0.1).unwrap(), &spec, &coder, &counted, &values).unwrap();
    assert_eq!(a, b);
    let a = best(&mut Ks::new(), &spec, &coder, &kept, &values);
    let b = best(&mut Ks::new(), &spec, &coder, &counted, &values);
    assert_eq!(a, b);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

    /// The splitter's batch bounds never fall below the exact scores, for
    /// both SANDS forms, over temperatures and value scales far from the
    /// defaults; so skipping candidates by them never changes a search.
    #[test]
    fn sands_bounds_are_never_below_the_scores(
        rows in proptest::collection::vec((0u32..7, 0usize..5, -1.0f64..1.0), 40..300),
        scale in proptest::prop_oneof![proptest::strategy::Just(1.0), proptest::strategy::Just(1e-3), proptest::strategy::Just(50.0)],
        tau in proptest::prop_oneof![proptest::strategy::Just(0.1), proptest::strategy::Just(0.003), proptest::strategy::Just(3.0)],
        advantage in proptest::bool::ANY,
    ) {
        let spec = EnvSpec {
            name: "b".into(),
            features: vec![Feature::discrete("x", 0, 6)],
            actions: (0..5).map(|a| a.to_string()).collect(),
        };
        let coder = Coder::new(&spec);
        let mut block = SampleBlock::new(&coder, 300);
        let mut values = Vec::new();
        for &(x, a, v) in &rows {
            block.push(&coder, &[f64::from(x)], a, 0.0, &[f64::from(x)], 0, 0);
            values.push(v * scale + 0.3 * scale * a as f64 * f64::from(x) / 6.0);
        }
        let params = SplitParams::default();
        let mut sands = Sands::new(tau).unwrap().with_advantage(advantage);
        let mut sp = Splitter::new();
        let full = sp.best_split(&spec, &coder, &params, &mut sands, &block, &values);
        // Every threshold below the best: the pruned search finds the best.
        if let Some(best) = full {
            let b = best.score.value;
            let half = if b > 0.0 { b * 0.5 } else { b * 2.0 - 1e-12 };
            for above in [b - 1e-9 * (1.0 + b.abs()), half, f64::MIN] {
                let pruned = sp.best_split_above(&spec, &coder, &params, &mut sands, &block, &values, above);
                proptest::prop_assert_eq!(pruned, Some(best));
            }
            let none = sp.best_split_above(&spec, &coder, &params, &mut sands, &block, &values, best.score.value);
            proptest::prop_assert_eq!(none, None);
        }
    }
}
