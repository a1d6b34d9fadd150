//! The candidates of one feature's sweep, side by side.
//!
//! For criteria that read only the running counts and sums (SANDS, SMGR),
//! the splitter first collects the valid candidates of the features here,
//! then asks the criterion for cheap upper bounds on all of them at once
//! ([`Criterion::upper_bounds`](super::Criterion::upper_bounds)) and scores
//! exactly, in sweep order, only those whose bound can beat what it needs.

use super::CandidateStats;

/// Valid candidates of a leaf in sweep order, feature after feature
/// (structure of arrays): candidate `k`'s per-action numbers sit at
/// `k * n_actions + a`.
#[derive(Debug, Clone, Default)]
pub struct CandidateBatch {
    n_actions: usize,
    total_count: Vec<u32>,
    total_sum: Vec<f64>,
    m: u32,
    left_count: Vec<u32>,
    left_sum: Vec<f64>,
    supported: Vec<bool>,
    m_left: Vec<u32>,
    threshold: Vec<f64>,
    feature: Vec<u32>,
}

impl CandidateBatch {
    /// Start a leaf's batch: `m` samples with these per-action totals.
    pub(crate) fn start(&mut self, total_count: &[u32], total_sum: &[f64], m: u32) {
        self.n_actions = total_count.len();
        self.total_count.clear();
        self.total_count.extend_from_slice(total_count);
        self.total_sum.clear();
        self.total_sum.extend_from_slice(total_sum);
        self.m = m;
        self.clear();
    }

    /// Drop the candidates (the leaf's totals stay).
    pub(crate) fn clear(&mut self) {
        self.feature.clear();
        self.left_count.clear();
        self.left_sum.clear();
        self.supported.clear();
        self.m_left.clear();
        self.threshold.clear();
    }

    /// Add a candidate of `feature`.
    pub(crate) fn push(
        &mut self,
        feature: usize,
        left_count: &[u32],
        left_sum: &[f64],
        supported: &[bool],
        m_left: u32,
        threshold: f64,
    ) {
        self.feature.push(feature as u32);
        self.left_count.extend_from_slice(left_count);
        self.left_sum.extend_from_slice(left_sum);
        self.supported.extend_from_slice(supported);
        self.m_left.push(m_left);
        self.threshold.push(threshold);
    }

    /// Number of candidates.
    #[inline]
    pub fn len(&self) -> usize {
        self.m_left.len()
    }

    /// Whether there are none.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.m_left.is_empty()
    }

    /// Number of actions.
    #[inline]
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Feature of candidate `k`.
    #[inline]
    pub fn feature(&self, k: usize) -> usize {
        self.feature[k] as usize
    }

    /// Threshold of candidate `k`.
    #[inline]
    pub fn threshold(&self, k: usize) -> f64 {
        self.threshold[k]
    }

    /// Candidate `k`'s statistics.
    #[inline]
    pub fn stats(&self, k: usize) -> CandidateStats<'_> {
        let n = self.n_actions;
        CandidateStats {
            left_count: &self.left_count[k * n..(k + 1) * n],
            total_count: &self.total_count,
            left_sum: &self.left_sum[k * n..(k + 1) * n],
            total_sum: &self.total_sum,
            m_left: self.m_left[k],
            m: self.m,
            supported: &self.supported[k * n..(k + 1) * n],
        }
    }
}
