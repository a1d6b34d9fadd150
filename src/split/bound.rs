//! Cheap upper bounds on SANDS and SMGR scores, so that the splitter scores
//! exactly only the candidates that could matter.
//!
//! A leaf evaluation asks for the best candidate above the split threshold
//! ([`Splitter::best_split_above`](super::Splitter::best_split_above)), and
//! most candidates score far below it. For each candidate this module
//! computes the score (SANDS eq. 16, SMGR eq. 18) in `f32`, with a fast `exp` that lanes
//! of a vector unit can run side by side, and adds a margin that bounds the
//! error of that approximation (derived below). When that upper bound cannot
//! beat what the splitter needs, the exact `f64` score is never computed;
//! otherwise it is, as before. Trees are therefore the same, bit for bit,
//! as with every candidate scored exactly.
//!
//! ## The margin
//! Let `u = 2^-24` (the `f32` unit roundoff), `Q` the largest `|Qhat|` of
//! the candidate's sides, `n` the number of actions, `1/tau` the inverse
//! temperature and `e_x` the relative error of [`exp_f32`] on `[-87, 0]`
//! (checked in the tests to be below [`EXP_REL_ERR`]).
//! - Each side mean is one conversion and one division away from the exact
//!   one: relative error at most `3u`.
//! - A softmax argument `(q_a - max q) / tau` is then off by at most
//!   `8 u Q / tau` plus `2u` of itself, so each `exp` is off by a relative
//!   `e_x + 8 u Q / tau` plus an absolute `u` (`|x| e^x <= 1/e`). The sum `Z`
//!   is at least 1 (its largest term is `exp(0) = 1` exactly), so each
//!   probability is off by at most `eta = 2 e_x + 16 u Q / tau + (n + 2) u`.
//! - A SANDS term `sum_i rho_i (pi_i - pi)(q_i - V_i)` has factors
//!   `|q_i - V_i| <= 2Q` off by `(n + 6) u Q`, probability differences off
//!   by `eta + u`, and four roundings of at most `u` each. Summed over the
//!   two sides it is off by at most `2Q (eta + u) + (n + 14) u Q`.
//!
//! The bound adds twice that, which also covers the `f64` rounding of the
//! exact score.
//!
//! **SMGR** (eq. 18) uses the same softmaxes: its numerator
//! `-g(pi) + sum_i rho_i g(pi_i)` with `g(p) = p ln p`. A probability off by
//! `eta` moves `g` by at most `eta (1 + ln(1/eta))` (the slope `1 + ln p`
//! is unbounded only near 0), the `f32` logarithm adds at most
//! [`LN_ABS_ERR`] to `g` (checked in the tests), and the roundings a few `u`. The
//! split information is computed exactly, and the bound is twice the
//! numerator's error divided by it, added to the approximate score. Where `Q / tau` is large the margin grows and nothing is
//! skipped: the bound only ever costs time, never a different tree.

use super::{CandidateBatch, CandidateStats};

/// Candidates bounded side by side.
pub(crate) const LANES: usize = 8;

/// Relative error of [`exp_f32`] on `[-87, 0]` assumed by the margin (the
/// tests check the real error is well below it).
pub(crate) const EXP_REL_ERR: f64 = 1e-6;

/// `f32` unit roundoff `2^-24`.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// `exp(x)` for `x <= 0`, in `f32` (Cody-Waite reduction and the Cephes
/// polynomial); arguments below -87 give `exp(-87)`. Branch-free, so that
/// a loop of them vectorizes. `exp_f32(0.0) == 1.0` exactly.
#[inline(always)]
pub(crate) fn exp_f32(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // 1.5 * 2^23: adding and subtracting it rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 0.0);
    let t = x * LOG2E + ROUND;
    let k = t - ROUND;
    // The integer k, read off the bits of t (its last place is 1).
    let ki = t.to_bits() as i32 - ROUND.to_bits() as i32;
    let r = x - k * LN2_HI - k * LN2_LO;
    let mut p = 1.987_569_1e-4_f32;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_5e-1;
    p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    // 2^k for k in [-126, 0]: a normal number.
    let scale = f32::from_bits(((ki + 127) as u32) << 23);
    y * scale
}

/// `m = max(m, x)` where `mask` is 1. (Compare and select, which the
/// vector unit does in one step; a NaN `x` is passed over, and a NaN
/// anywhere makes the exact score non-finite, which is never kept.)
#[inline(always)]
fn masked_max(m: &mut Lane, x: &Lane, mask: &Lane) {
    for j in 0..LANES {
        let x = if mask[j] > 0.0 { x[j] } else { f32::NEG_INFINITY };
        m[j] = if x > m[j] { x } else { m[j] };
    }
}

/// `m = max(m, |x|)` (an infinite `x` makes `m` infinite: no bound).
#[inline(always)]
fn abs_max(m: &mut Lane, x: &Lane) {
    for j in 0..LANES {
        let x = x[j].abs();
        m[j] = if x > m[j] { x } else { m[j] };
    }
}

/// `s = s + x`.
#[inline(always)]
fn add(s: &mut [f32; LANES], x: &[f32; LANES]) {
    for j in 0..LANES {
        s[j] += x[j];
    }
}

/// `x * y`.
#[inline(always)]
fn mul(x: &[f32; LANES], y: &[f32; LANES]) -> [f32; LANES] {
    std::array::from_fn(|j| x[j] * y[j])
}

/// `1 / z` (a lane without any supported action has `z = 0`: any finite
/// value will do there).
#[inline(always)]
fn recip(z: &[f32; LANES]) -> [f32; LANES] {
    std::array::from_fn(|j| 1.0 / z[j].max(f32::MIN_POSITIVE))
}

/// `exp((q - m) / tau) * mask`; a lane whose `m` is not finite (no
/// supported action) gives 0.
#[inline(always)]
fn exp_lanes(q: &[f32; LANES], m: &[f32; LANES], mask: &[f32; LANES], inv_tau: f32) -> [f32; LANES] {
    std::array::from_fn(|j| {
        let m = if m[j] > -f32::MAX { m[j] } else { -f32::MAX };
        exp_f32((q[j] - m) * inv_tau) * mask[j]
    })
}

/// The SANDS term of one action in every lane (eq. 16, with the sides'
/// probabilities `pi1`, `pi2` and the baselines `v`).
#[inline(always)]
fn sands_terms(q1: &Lane, q2: &Lane, r1: &Lane, p: &Lane, pi1: &Lane, pi2: &Lane, (v1, v2): (&Lane, &Lane)) -> Lane {
    std::array::from_fn(|j| {
        r1[j] * (pi1[j] - p[j]) * (q1[j] - v1[j]) + (1.0 - r1[j]) * (pi2[j] - p[j]) * (q2[j] - v2[j])
    })
}

/// Largest number of actions the bounds handle (more: no bound).
pub(crate) const MAX_ACTIONS: usize = 16;

type Lane = [f32; LANES];

/// One chunk of [`LANES`] candidates, per action: side means `q1`, `q2`,
/// left share `r1`, parent probability `p`, `mask` (1 where supported) and
/// the two sides' softmax probabilities `pi1`, `pi2`; per lane `big`, the
/// largest `|Qhat|`.
struct Chunk {
    q1: [Lane; MAX_ACTIONS],
    q2: [Lane; MAX_ACTIONS],
    r1: [Lane; MAX_ACTIONS],
    p: [Lane; MAX_ACTIONS],
    mask: [Lane; MAX_ACTIONS],
    pi1: [Lane; MAX_ACTIONS],
    pi2: [Lane; MAX_ACTIONS],
    big: Lane,
}

/// Bound on the error of each approximate softmax probability: `eta` of
/// the module doc, for a largest `|Qhat|` of `q`.
fn prob_error(q: f64, tau: f64, n: usize) -> f64 {
    2.0 * EXP_REL_ERR + 16.0 * U * q / tau + (n as f64 + 2.0) * U
}

/// The softmax chunks of `batch` (see [`Chunk`]): `each(k0, chunk, out)`
/// for the candidates `k0..k0 + out.len()`, whose bounds go to `out`.
/// `parent(c)` is the parent's softmax over candidate `c`'s supported
/// actions (the exact one the score uses). With more than [`MAX_ACTIONS`]
/// actions there is no bound: every `out` is `f64::INFINITY`.
fn softmax_chunks(
    batch: &CandidateBatch,
    mut parent: impl FnMut(&CandidateStats) -> [f32; MAX_ACTIONS],
    tau: f64,
    out: &mut [f64],
    mut each: impl FnMut(usize, &Chunk, &mut [f64]),
) {
    let n = batch.n_actions();
    if n > MAX_ACTIONS {
        out.fill(f64::INFINITY);
        return;
    }
    let inv_tau = (1.0 / tau) as f32;
    let zero = [[0.0f32; LANES]; MAX_ACTIONS];
    let mut c = Chunk {
        q1: zero,
        q2: zero,
        r1: zero,
        p: zero,
        mask: zero,
        pi1: zero,
        pi2: zero,
        big: [0.0; LANES],
    };
    // Counts on the left and in all (then the softmax numerators).
    let (mut l, mut t) = (zero, zero);
    for k0 in (0..batch.len()).step_by(LANES) {
        let width = LANES.min(batch.len() - k0);
        // Gather the lanes: counts, sums and parent probabilities of the
        // supported actions; unsupported actions and padding lanes hold one
        // of two samples on the left and no value, and are masked out.
        for a in 0..n {
            l[a] = [1.0; LANES];
            t[a] = [2.0; LANES];
            c.q1[a] = [0.0; LANES];
            c.q2[a] = [0.0; LANES];
            c.p[a] = [0.0; LANES];
            c.mask[a] = [0.0; LANES];
        }
        for j in 0..width {
            let s = batch.stats(k0 + j);
            let pi = parent(&s);
            for a in 0..n {
                if s.supported[a] {
                    l[a][j] = s.left_count[a] as f32;
                    t[a][j] = s.total_count[a] as f32;
                    c.q1[a][j] = s.left_sum[a] as f32;
                    c.q2[a][j] = (s.total_sum[a] - s.left_sum[a]) as f32;
                    c.p[a][j] = pi[a];
                    c.mask[a][j] = 1.0;
                }
            }
        }
        let (mut m1, mut m2) = ([f32::NEG_INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        c.big = [0.0; LANES];
        for a in 0..n {
            // Means and shares, then maxima, lane by lane.
            let (la, ta) = (&l[a], &t[a]);
            c.q1[a] = std::array::from_fn(|j| c.q1[a][j] / la[j]);
            c.q2[a] = std::array::from_fn(|j| c.q2[a][j] / (ta[j] - la[j]));
            c.r1[a] = std::array::from_fn(|j| la[j] / ta[j]);
            masked_max(&mut m1, &c.q1[a], &c.mask[a]);
            masked_max(&mut m2, &c.q2[a], &c.mask[a]);
            abs_max(&mut c.big, &c.q1[a]);
            abs_max(&mut c.big, &c.q2[a]);
        }
        let (mut z1, mut z2) = ([0.0f32; LANES], [0.0f32; LANES]);
        // The softmax numerators go where the counts were.
        for a in 0..n {
            l[a] = exp_lanes(&c.q1[a], &m1, &c.mask[a], inv_tau);
            t[a] = exp_lanes(&c.q2[a], &m2, &c.mask[a], inv_tau);
            add(&mut z1, &l[a]);
            add(&mut z2, &t[a]);
        }
        let (i1, i2) = (recip(&z1), recip(&z2));
        for a in 0..n {
            c.pi1[a] = mul(&l[a], &i1);
            c.pi2[a] = mul(&t[a], &i2);
        }
        each(k0, &c, &mut out[k0..k0 + width]);
    }
}

/// Upper bounds on the SANDS scores of every candidate of `batch` into
/// `out` (see the module doc), [`LANES`] candidates at a time: `parent(c)`
/// is the parent's softmax over candidate `c`'s supported actions (the
/// exact one the score uses), `advantage` selects the advantage form.
/// `f64::INFINITY` where there is no bound (more than [`MAX_ACTIONS`]
/// actions, values too large for `f32`).
pub(crate) fn sands_upper_bounds(
    batch: &CandidateBatch,
    parent: impl FnMut(&CandidateStats) -> [f32; MAX_ACTIONS],
    tau: f64,
    advantage: bool,
    out: &mut [f64],
) {
    let n = batch.n_actions();
    softmax_chunks(batch, parent, tau, out, |_, c, out| {
        let (mut v1, mut v2) = ([0.0f32; LANES], [0.0f32; LANES]);
        if advantage {
            for a in 0..n {
                add(&mut v1, &mul(&c.p[a], &c.q1[a]));
                add(&mut v2, &mul(&c.p[a], &c.q2[a]));
            }
        }
        let mut best = [f32::NEG_INFINITY; LANES];
        for a in 0..n {
            let term = sands_terms(&c.q1[a], &c.q2[a], &c.r1[a], &c.p[a], &c.pi1[a], &c.pi2[a], (&v1, &v2));
            masked_max(&mut best, &term, &c.mask[a]);
        }
        for (j, out) in out.iter_mut().enumerate() {
            let q = f64::from(c.big[j]);
            *out = if q.is_finite() && best[j].is_finite() {
                let eta = prob_error(q, tau, n);
                let err = 2.0 * q * (eta + U) + (n as f64 + 14.0) * U * q;
                f64::from(best[j]) + 2.0 * err + 1e-300
            } else {
                f64::INFINITY
            };
        }
    });
}

/// Absolute error of `p ln p` with [`ln_f32`] (the product in `f32`
/// aside) on `[1e-30, 1]` assumed by the SMGR margin (the tests check the
/// real error is well below it).
pub(crate) const LN_ABS_ERR: f64 = 1e-6;

/// `ln(x)` for `x > 0` in `f32` (exponent split and the Cephes polynomial);
/// branch-free. Not for subnormal `x` ([`plogp_lanes`] never asks).
#[inline(always)]
pub(crate) fn ln_f32(x: f32) -> f32 {
    const SQRT_HALF: f32 = std::f32::consts::FRAC_1_SQRT_2;
    let bits = x.to_bits();
    // x = m * 2^e with m in [0.5, 1).
    let e = ((bits >> 23) & 0xff) as i32 - 126;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f00_0000);
    // Move m to [sqrt(1/2), sqrt(2)).
    let small = m < SQRT_HALF;
    let e = (if small { e - 1 } else { e }) as f32;
    let z = if small { m + m - 1.0 } else { m - 1.0 };
    let mut p = 7.037_683_6e-2_f32;
    p = p * z - 1.151_461e-1;
    p = p * z + 1.167_699_9e-1;
    p = p * z - 1.242_014_1e-1;
    p = p * z + 1.424_932_3e-1;
    p = p * z - 1.666_805_8e-1;
    p = p * z + 2.000_071_4e-1;
    p = p * z - 2.499_999_4e-1;
    p = p * z + 3.333_333e-1;
    let zz = z * z;
    let y = p * z * zz - 0.5 * zz;
    // ln 2 in two parts, as Cephes.
    z + y + e * -2.121_944_4e-4 + e * 0.693_359_4
}

/// `p ln p` lane by lane, 0 where `p < 1e-30` (there `|p ln p| < 1e-28`).
/// Every lane computes the logarithm (of 1 where `p` is that small), so
/// that the loop vectorizes.
#[inline(always)]
fn plogp_lanes(p: &Lane) -> Lane {
    let tiny: [bool; LANES] = std::array::from_fn(|j| p[j] < 1e-30);
    let safe: Lane = std::array::from_fn(|j| if tiny[j] { 1.0 } else { p[j] });
    let ln: Lane = std::array::from_fn(|j| ln_f32(safe[j]));
    std::array::from_fn(|j| if tiny[j] { 0.0 } else { p[j] * ln[j] })
}

/// The largest change of `p ln p` on `[0, 1]` over an interval of width
/// `eta`: `eta (1 + ln(1/eta))` (the slope `1 + ln p` is unbounded only
/// near 0, where the change is at most `eta ln(1/eta)`), and never more than
/// `2/e`.
fn plogp_change(eta: f64) -> f64 {
    if eta >= 1.0 / std::f64::consts::E {
        2.0 / std::f64::consts::E
    } else {
        eta * (1.0 - eta.ln())
    }
}

/// Upper bounds on the SMGR scores of every candidate of `batch` into
/// `out`, as [`sands_upper_bounds`] does for SANDS (see the module doc for
/// the margin).
pub(crate) fn smgr_upper_bounds(
    batch: &CandidateBatch,
    parent: impl FnMut(&CandidateStats) -> [f32; MAX_ACTIONS],
    tau: f64,
    out: &mut [f64],
) {
    let n = batch.n_actions();
    softmax_chunks(batch, parent, tau, out, |k0, c, out| {
        let mut best = [f32::NEG_INFINITY; LANES];
        for a in 0..n {
            let (g, g1, g2) = (plogp_lanes(&c.p[a]), plogp_lanes(&c.pi1[a]), plogp_lanes(&c.pi2[a]));
            let r1 = &c.r1[a];
            let num: Lane = std::array::from_fn(|j| -g[j] + r1[j] * g1[j] + (1.0 - r1[j]) * g2[j]);
            masked_max(&mut best, &num, &c.mask[a]);
        }
        for (j, out) in out.iter_mut().enumerate() {
            let si = super::Smgr::split_info(&batch.stats(k0 + j));
            let q = f64::from(c.big[j]);
            *out = if si <= 0.0 {
                // No split: the score is None, which is never kept.
                f64::NEG_INFINITY
            } else if q.is_finite() && best[j].is_finite() {
                let eta = prob_error(q, tau, n);
                let err = plogp_change(eta + U) + plogp_change(U) + 2.0 * LN_ABS_ERR + 8.0 * U + 1e-28;
                (f64::from(best[j]) + 2.0 * err) / si + 1e-300
            } else {
                f64::INFINITY
            };
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::split::{Criterion, Sands, Smgr};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// Every candidate's bound is at least its exact score, for both
        /// SANDS forms, over temperatures and value scales far from the
        /// defaults and any pattern of supported actions.
        #[test]
        fn bounds_are_never_below_the_exact_scores(
            n in 1usize..7,
            cands in prop::collection::vec(prop::collection::vec((3u32..40, 3u32..40, -1.0f64..1.0, -1.0f64..1.0, any::<bool>()), 6), 1..20),
            scale in prop_oneof![Just(1.0), Just(1e-4), Just(30.0), Just(1e4)],
            tau in prop_oneof![Just(0.1), Just(0.002), Just(1.0), Just(50.0)],
            advantage in any::<bool>(),
        ) {
            let mut batch = CandidateBatch::default();
            // Totals: each action's left and right counts and mean values.
            let first = &cands[0];
            let total_count: Vec<u32> = first[..n].iter().map(|c| c.0 + c.1).collect();
            let total_sum: Vec<f64> = first[..n].iter().map(|c| scale * (c.2 * f64::from(c.0) + c.3 * f64::from(c.1))).collect();
            let m = total_count.iter().sum();
            batch.start(&total_count, &total_sum, m);
            for c in &cands {
                // A left side of the same totals: counts up to the total.
                let lc: Vec<u32> = (0..n).map(|a| c[a].0.min(total_count[a] - 3).max(3)).collect();
                let ls: Vec<f64> = (0..n).map(|a| scale * c[a].2 * f64::from(lc[a])).collect();
                let mut sup: Vec<bool> = (0..n).map(|a| c[a].4 && total_count[a] - lc[a] >= 3).collect();
                sup[0] = total_count[0] - lc[0] >= 3;
                if !sup.iter().any(|&s| s) {
                    continue;
                }
                batch.push(0, &lc, &ls, &sup, lc.iter().sum(), 0.5);
            }
            let mut sands = Sands::new(tau).unwrap().with_advantage(advantage);
            let mut smgr = Smgr::new(tau).unwrap();
            let mut bounds = vec![0.0; batch.len()];
            sands.upper_bounds(&batch, &mut bounds);
            for (k, &b) in bounds.iter().enumerate() {
                if let Some(s) = sands.score(&batch.stats(k)) {
                    prop_assert!(b >= s.value, "SANDS candidate {k}: bound {b} below score {}", s.value);
                }
            }
            smgr.upper_bounds(&batch, &mut bounds);
            for (k, &b) in bounds.iter().enumerate() {
                match smgr.score(&batch.stats(k)) {
                    Some(s) => prop_assert!(b >= s.value, "SMGR candidate {k}: bound {b} below score {}", s.value),
                    None => prop_assert!(b == f64::NEG_INFINITY || b.is_finite() || b == f64::INFINITY),
                }
            }
        }
    }

    #[test]
    fn p_ln_p_with_ln_f32_is_within_its_assumed_error() {
        let mut worst = 0.0f64;
        // Log-spaced over [1e-30, 1], and dense near 1.
        for i in 0..=2_000_000 {
            let x = (10f64.powf(-30.0 * f64::from(i) / 2_000_000.0)) as f32;
            let y = (1.0 - f64::from(i) / 4_000_000.0) as f32;
            for x in [x, y] {
                let (xf, got) = (f64::from(x), f64::from(ln_f32(x)));
                worst = worst.max((xf * got - xf * xf.ln()).abs());
            }
        }
        assert!(worst < LN_ABS_ERR / 2.0, "worst absolute error of p ln p {worst}");
        assert_eq!(ln_f32(1.0), 0.0);
    }

    #[test]
    fn exp_f32_is_within_its_assumed_error() {
        let mut worst = 0.0f64;
        for i in 0..=2_000_000 {
            let x = -87.0 * f64::from(i) / 2_000_000.0;
            let got = f64::from(exp_f32(x as f32));
            let want = (x as f32 as f64).exp();
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst < EXP_REL_ERR / 2.0, "worst relative error {worst}");
        assert_eq!(exp_f32(0.0), 1.0);
    }
}
