//! IGR: Information Gain Ratio (paper eqs. 3-5). The entropy is that of the
//! sample values `V(T)` of all samples pooled (eq. 3), the values cut into
//! `bins` equal-width bins over the leaf's value range (**default** 10):
//!
//! `IGR = [H(S) - sum_i (m_i/m) H(S_i)] / [-sum_i (m_i/m) log2 (m_i/m)]`
//!
//! Running state: each sample's bin is computed once per leaf; moving a
//! sample left moves one bin count; scoring costs `O(bins)`.
//! [`Score::statistic`] is the information gain.

use super::{CandidateStats, Criterion, Score};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The IGR criterion (paper eqs. 3-5, see the module doc; UIGR is IGR on
/// the unbiased store).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Igr {
    /// Number of equal-width value bins, at least 2.
    bins: usize,
    #[serde(skip)]
    st: State,
}

#[derive(Debug, Clone, Default, PartialEq)]
struct State {
    bin: Vec<u16>,
    total: Vec<u32>,
    left: Vec<u32>,
    h_parent: f64,
    /// `xlogx[c] = c log2 c` for the counts of this leaf.
    xlogx: Vec<f64>,
}

/// Entropy in bits of a histogram with `n` entries:
/// `H = log2 n - (1/n) sum_c c log2 c`, from the table `xlogx`.
#[inline]
fn entropy(counts: impl Iterator<Item = u32>, n: u32, xlogx: &[f64]) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let s: f64 = counts.map(|c| xlogx[c as usize]).sum();
    (xlogx[n as usize] - s) / n as f64
}

impl Igr {
    /// The number of value bins.
    pub fn bins(&self) -> usize {
        self.bins
    }
    /// IGR with `bins` value bins.
    pub fn new(bins: usize) -> Result<Self> {
        if !(2..=u16::MAX as usize).contains(&bins) {
            return Err(Error::param(
                "igr_bins",
                bins,
                "use between 2 and 65535 value bins (default 10)",
            ));
        }
        Ok(Igr {
            bins,
            st: State::default(),
        })
    }
}

impl Igr {
    /// Default split threshold on a store of kind `store` (tuned on the grid
    /// football): 0.1 for IGR (biased store), 0.08 for UIGR (unbiased).
    pub fn default_threshold_for(store: crate::tree::StoreKind) -> f64 {
        match store {
            crate::tree::StoreKind::Biased => 0.1,
            crate::tree::StoreKind::Unbiased => 0.08,
        }
    }
}

impl Criterion for Igr {
    fn validate(&self) -> Result<()> {
        Igr::new(self.bins).map(|_| ())
    }
    fn default_threshold(&self, store: crate::tree::StoreKind) -> f64 {
        Self::default_threshold_for(store)
    }
    fn name(&self) -> &'static str {
        "igr"
    }

    fn init(&mut self, _n_actions: usize, _actions: &[u16], values: &[f64]) {
        let st = &mut self.st;
        // The value range, in four independent min/max chains.
        let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
        let mut quads = values.chunks_exact(4);
        for q in &mut quads {
            for k in 0..4 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        for &v in quads.remainder() {
            lo[0] = lo[0].min(v);
            hi[0] = hi[0].max(v);
        }
        let lo = lo[0].min(lo[1]).min(lo[2].min(lo[3]));
        let hi = hi[0].max(hi[1]).max(hi[2].max(hi[3]));
        let width = hi - lo;
        st.bin.clear();
        if width > 0.0 {
            // `floor(min(x, bins - 1))`: the same bin as clamping the
            // integer, without a checked conversion per value.
            let (nb, top) = (self.bins as f64, (self.bins - 1) as f64);
            st.bin.extend(values.iter().map(|&v| {
                let x = (v - lo) / width * nb;
                (if x >= top { top } else { x }) as u16
            }));
        } else {
            st.bin.resize(values.len(), 0);
        }
        // Bin counts in two interleaved copies: equal bins back to back
        // would otherwise wait for each other's increment.
        st.total.clear();
        st.total.resize(2 * self.bins, 0);
        let (even, odd) = st.total.split_at_mut(self.bins);
        let mut pairs = st.bin.chunks_exact(2);
        for p in &mut pairs {
            even[p[0] as usize] += 1;
            odd[p[1] as usize] += 1;
        }
        for &b in pairs.remainder() {
            even[b as usize] += 1;
        }
        for (e, &o) in even.iter_mut().zip(odd.iter()) {
            *e += o;
        }
        st.total.truncate(self.bins);
        st.left.clear();
        st.left.resize(self.bins, 0);
        if st.xlogx.len() <= values.len() {
            st.xlogx = (0..=values.len())
                .map(|c| if c == 0 { 0.0 } else { c as f64 * (c as f64).log2() })
                .collect();
        }
        st.h_parent = entropy(st.total.iter().copied(), values.len() as u32, &st.xlogx);
    }

    fn reset(&mut self) {
        self.st.left.fill(0);
    }

    #[inline]
    fn update(&mut self, j: usize) {
        self.st.left[self.st.bin[j] as usize] += 1;
    }

    fn score(&mut self, c: &CandidateStats) -> Option<Score> {
        let st = &self.st;
        let (m1, m) = (c.m_left, c.m);
        let m2 = m - m1;
        let h1 = entropy(st.left.iter().copied(), m1, &st.xlogx);
        let h2 = entropy(st.total.iter().zip(&st.left).map(|(t, l)| t - l), m2, &st.xlogx);
        let r1 = m1 as f64 / m as f64;
        let r2 = 1.0 - r1;
        let gain = st.h_parent - r1 * h1 - r2 * h2;
        let split_info = -(r1 * r1.log2() + r2 * r2.log2());
        if split_info.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        Some(Score {
            value: gain / split_info,
            action: None,
            statistic: gain,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;
    use crate::rng::RngExt;

    /// The bins and bin counts of the plain definition (one min/max chain,
    /// the integer clamped after the conversion, one count per value).
    fn reference(bins: usize, values: &[f64]) -> (Vec<u16>, Vec<u32>) {
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        let width = hi - lo;
        let bin: Vec<u16> = values
            .iter()
            .map(|&v| {
                if width > 0.0 {
                    (((v - lo) / width * bins as f64) as usize).min(bins - 1) as u16
                } else {
                    0
                }
            })
            .collect();
        let mut total = vec![0u32; bins];
        for &b in &bin {
            total[b as usize] += 1;
        }
        (bin, total)
    }

    #[test]
    fn init_bins_values_as_the_plain_definition() {
        let mut rng = rng_from_seed(11);
        for case in 0..400 {
            let n = rng.random_range(1..50usize);
            let bins = rng.random_range(2..13usize);
            // Few distinct values (ties, bin edges, the maximum itself),
            // signed zeros, or a spread.
            let values: Vec<f64> = (0..n)
                .map(|_| match case % 4 {
                    0 => rng.random_range(0..4u32) as f64 * 0.25 - 0.2,
                    1 => [0.0, -0.0, 1.0][rng.random_range(0..3usize)],
                    2 => -0.2 + 0.01 * rng.random_range(0..21u32) as f64,
                    _ => rng.random_range(-1.0..1.0),
                })
                .collect();
            let mut igr = Igr::new(bins).unwrap();
            igr.init(1, &vec![0; n], &values);
            let (bin, total) = reference(bins, &values);
            assert_eq!(igr.st.bin, bin, "{values:?}");
            assert_eq!(igr.st.total, total);
        }
    }
}
