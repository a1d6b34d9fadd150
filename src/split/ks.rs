//! KS: the two-sample Kolmogorov-Smirnov test of the original U-Tree
//! (paper section 3.2). For each supported action, the values `V(T)` of
//! that action's samples in `S1` and in `S2` are compared; the score is
//! `max_a (1 - p_a)` with the asymptotic Kolmogorov p-value, so the
//! threshold is a confidence such as 0.999. [`Score::statistic`] is `D`.
//!
//! Running state: per action, the distinct values are ranked once per leaf
//! ([`Criterion::init`]); moving a sample left increments one rank count;
//! scoring walks the ranks of each supported action, `O(m)` per candidate.

use super::{CandidateStats, Criterion, Score};
use serde::{Deserialize, Serialize};

/// The KS criterion (paper section 3.2, see the module doc; no parameters;
/// UKS is KS on the unbiased store).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Ks {
    #[serde(skip)]
    st: State,
}

#[derive(Debug, Clone, Default, PartialEq)]
struct State {
    /// Flat slot of each sample: `offset[action] + rank`.
    slot: Vec<u32>,
    /// `offset[a]..offset[a+1]` are the distinct values of action `a`.
    offset: Vec<u32>,
    total: Vec<u32>,
    left: Vec<u32>,
    /// Bucket bounds of the actions in `scratch` (see `init`).
    cursor: Vec<u32>,
    scratch: Vec<(f64, u32)>,
}

/// Survival function of the Kolmogorov distribution,
/// `Q(lambda) = 2 sum_{j>=1} (-1)^(j-1) exp(-2 j^2 lambda^2)`
/// (for small `lambda` the equivalent theta-function series is used).
pub fn kolmogorov_sf(lambda: f64) -> f64 {
    if lambda <= 0.0 {
        return 1.0;
    }
    if lambda < 1.0 {
        // K(l) = sqrt(2 pi)/l sum_{j>=1} exp(-(2j-1)^2 pi^2 / (8 l^2))
        let x = -std::f64::consts::PI.powi(2) / (8.0 * lambda * lambda);
        let mut s = 0.0;
        for j in 1..=6 {
            let k = (2 * j - 1) as f64;
            s += (k * k * x).exp();
        }
        (1.0 - (2.0 * std::f64::consts::PI).sqrt() / lambda * s).clamp(0.0, 1.0)
    } else {
        let mut s = 0.0;
        let mut sign = 1.0;
        for j in 1..=100 {
            let t = (-2.0 * (j * j) as f64 * lambda * lambda).exp();
            s += sign * t;
            if t < 1e-17 {
                break;
            }
            sign = -sign;
        }
        (2.0 * s).clamp(0.0, 1.0)
    }
}

/// Asymptotic two-sample KS p-value for statistic `d` between samples of
/// sizes `n1` and `n2`: `Q(sqrt(n1 n2 / (n1 + n2)) d)`.
pub fn ks_pvalue(d: f64, n1: usize, n2: usize) -> f64 {
    let ne = (n1 * n2) as f64 / (n1 + n2) as f64;
    kolmogorov_sf(ne.sqrt() * d)
}

/// Two-sample KS statistic `D = sup |F1 - F2|` of two samples (reference
/// implementation used in tests; the criterion computes it incrementally).
pub fn ks_statistic(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let v = a[i].min(b[j]);
        while i < a.len() && a[i] == v {
            i += 1;
        }
        while j < b.len() && b[j] == v {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

impl Ks {
    /// The KS criterion.
    pub fn new() -> Self {
        Ks::default()
    }
}

impl Ks {
    /// Default split threshold, a confidence `1 - p` (tuned on the grid
    /// football, for KS and UKS alike).
    pub const DEFAULT_THRESHOLD: f64 = 0.85;
}

impl Criterion for Ks {
    fn default_threshold(&self, _store: crate::tree::StoreKind) -> f64 {
        Self::DEFAULT_THRESHOLD
    }
    fn name(&self) -> &'static str {
        "ks"
    }

    fn init(&mut self, n_actions: usize, actions: &[u16], values: &[f64]) {
        let st = &mut self.st;
        st.slot.clear();
        st.slot.resize(actions.len(), 0);
        st.offset.clear();
        st.total.clear();
        st.offset.push(0);
        // Bucket the samples by action (one pass), then rank each bucket.
        // `cursor[a]` starts as bucket a's first slot and, as its write head,
        // ends as bucket a + 1's first slot.
        st.cursor.clear();
        st.cursor.resize(n_actions + 1, 0);
        for &a in actions {
            st.cursor[a as usize + 1] += 1;
        }
        for a in 0..n_actions {
            st.cursor[a + 1] += st.cursor[a];
        }
        st.scratch.clear();
        st.scratch.resize(actions.len(), (0.0, 0));
        for (j, (&a, &v)) in actions.iter().zip(values).enumerate() {
            let c = &mut st.cursor[a as usize];
            st.scratch[*c as usize] = (v, j as u32);
            *c += 1;
        }
        for a in 0..n_actions {
            let start = if a == 0 { 0 } else { st.cursor[a - 1] as usize };
            let bucket = &mut st.scratch[start..st.cursor[a] as usize];
            bucket.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let base = *st.offset.last().unwrap();
            let mut rank = 0u32;
            for (k, &(v, j)) in bucket.iter().enumerate() {
                if k > 0 && v != bucket[k - 1].0 {
                    rank += 1;
                }
                if k == 0 || v != bucket[k - 1].0 {
                    st.total.push(0);
                }
                st.slot[j as usize] = base + rank;
                *st.total.last_mut().unwrap() += 1;
            }
            st.offset.push(st.total.len() as u32);
        }
        st.left.clear();
        st.left.resize(st.total.len(), 0);
    }

    fn reset(&mut self) {
        self.st.left.fill(0);
    }

    #[inline]
    fn update(&mut self, j: usize) {
        self.st.left[self.st.slot[j] as usize] += 1;
    }

    fn score(&mut self, c: &CandidateStats) -> Option<Score> {
        // The p-value falls with lambda = sqrt(n1 n2 / (n1 + n2)) D, so the
        // max over actions of 1 - p is attained at the largest lambda: one
        // survival-function call per candidate.
        let st = &self.st;
        let mut best: Option<(f64, usize, f64)> = None;
        for a in 0..c.n_actions() {
            if !c.supported[a] {
                continue;
            }
            let n1 = c.left_count[a] as f64;
            let n2 = c.right_count(a) as f64;
            let (inv1, inv2) = (1.0 / n1, 1.0 / n2);
            let (mut cl, mut ct, mut d) = (0u32, 0u32, 0.0f64);
            for s in st.offset[a] as usize..st.offset[a + 1] as usize {
                cl += st.left[s];
                ct += st.total[s];
                d = d.max((cl as f64 * inv1 - (ct - cl) as f64 * inv2).abs());
            }
            let lambda = (n1 * n2 / (n1 + n2)).sqrt() * d;
            if best.is_none_or(|(l, _, _)| lambda > l) {
                best = Some((lambda, a, d));
            }
        }
        best.map(|(lambda, a, d)| Score {
            value: 1.0 - kolmogorov_sf(lambda),
            action: Some(a),
            statistic: d,
        })
    }
}
