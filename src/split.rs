//! Criterion -> split: the splitter walks every feature and every candidate
//! threshold of a leaf's samples, keeps the left side's per-action running
//! counts and value sums, and asks the criterion to score each candidate.
//!
//! Candidates are the midpoints between consecutive distinct values of the
//! feature among the leaf's samples; for a discrete feature the threshold is
//! `v + 0.5` with `v` the lower value (criteria spec, "Candidate splits").
//! Samples are ordered once per feature: a counting sort for discrete
//! features, a sort for continuous ones; the sweep is then `O(m)`.

use crate::criterion::{CandidateStats, Criterion, Score};
use crate::env::{EnvSpec, FeatureKind};
use serde::{Deserialize, Serialize};

/// Splitter settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SplitParams {
    /// Minimum samples of an action on both sides for it to be supported,
    /// and minimum samples on each side for a candidate (**default** 3).
    pub min_side: usize,
    /// Cap on evaluated thresholds per feature: when set, only the first
    /// candidate at or after each of `max_thresholds` evenly spaced sample
    /// quantiles is scored (for continuous features with many distinct
    /// values). `None` (**default**) scores every candidate.
    pub max_thresholds: Option<usize>,
}

impl Default for SplitParams {
    fn default() -> Self {
        SplitParams {
            min_side: 3,
            max_thresholds: None,
        }
    }
}

/// The best candidate of a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Feature index.
    pub feature: usize,
    /// Threshold (`s_f <= threshold` goes left).
    pub threshold: f64,
    /// Its score.
    pub score: Score,
    /// Samples on the left.
    pub m_left: u32,
}

/// Scratch space and the sweep. Reused across evaluations: no allocation
/// once warm.
#[derive(Debug, Clone, Default)]
pub struct Splitter {
    dim: usize,
    x: Vec<f64>,
    actions: Vec<u16>,
    values: Vec<f64>,
    order: Vec<u32>,
    counts: Vec<u32>,
    pairs: Vec<(f64, u32)>,
    left_count: Vec<u32>,
    total_count: Vec<u32>,
    left_sum: Vec<f64>,
    total_sum: Vec<f64>,
    supported: Vec<bool>,
}

impl Splitter {
    /// An empty splitter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Start loading the samples of a leaf with `dim` features.
    pub fn clear(&mut self, dim: usize) {
        self.dim = dim;
        self.x.clear();
        self.actions.clear();
        self.values.clear();
    }

    /// Add one sample: its observation, action and value `V(T)`.
    #[inline]
    pub fn push(&mut self, obs: &[f64], action: usize, value: f64) {
        debug_assert_eq!(obs.len(), self.dim);
        self.x.extend_from_slice(obs);
        self.actions.push(action as u16);
        self.values.push(value);
    }

    /// Number of loaded samples.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether no sample is loaded.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Values `V(T)` of the loaded samples.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The best candidate over all features, or `None` when no candidate is
    /// a valid split. Ties keep the first (lowest feature, lowest threshold).
    pub fn best_split<C: Criterion + ?Sized>(&mut self, spec: &EnvSpec, params: &SplitParams, crit: &mut C) -> Option<Candidate> {
        let m = self.len();
        let n_actions = spec.n_actions();
        let min_side = params.min_side.max(1) as u32;
        if m < 2 * min_side as usize {
            return None;
        }
        self.total_count.clear();
        self.total_count.resize(n_actions, 0);
        self.total_sum.clear();
        self.total_sum.resize(n_actions, 0.0);
        for (&a, &v) in self.actions.iter().zip(&self.values) {
            self.total_count[a as usize] += 1;
            self.total_sum[a as usize] += v;
        }
        // No action can be supported: nothing to do.
        if !self.total_count.iter().any(|&c| c >= 2 * min_side) {
            return None;
        }
        self.left_count.resize(n_actions, 0);
        self.left_sum.resize(n_actions, 0.0);
        self.supported.resize(n_actions, false);
        crit.init(n_actions, &self.actions, &self.values);
        let mut best: Option<Candidate> = None;
        for (f, feat) in spec.features.iter().enumerate() {
            if !self.order_by(f, feat.kind) {
                continue;
            }
            let discrete = feat.is_discrete();
            crit.reset();
            self.left_count.fill(0);
            self.left_sum.fill(0.0);
            let dim = self.dim;
            let mut m_left = 0u32;
            let mut prev = f64::NAN;
            let mut next_target = 1usize;
            for pos in 0..m {
                let j = self.order[pos] as usize;
                let v = self.x[j * dim + f];
                if pos > 0 && v != prev {
                    let eligible = match params.max_thresholds {
                        None => true,
                        Some(cap) => {
                            let target = |k: usize| (k * m).div_ceil(cap + 1);
                            if next_target <= cap && pos >= target(next_target) {
                                while next_target <= cap && target(next_target) <= pos {
                                    next_target += 1;
                                }
                                true
                            } else {
                                false
                            }
                        }
                    };
                    if eligible && m_left >= min_side && (m as u32 - m_left) >= min_side {
                        let mut any = false;
                        for a in 0..n_actions {
                            let l = self.left_count[a];
                            let s = l >= min_side && self.total_count[a] - l >= min_side;
                            self.supported[a] = s;
                            any |= s;
                        }
                        if any {
                            let stats = CandidateStats {
                                left_count: &self.left_count,
                                total_count: &self.total_count,
                                left_sum: &self.left_sum,
                                total_sum: &self.total_sum,
                                m_left,
                                m: m as u32,
                                supported: &self.supported,
                            };
                            if let Some(score) = crit.score(&stats) {
                                if score.value.is_finite() && best.is_none_or(|b| score.value > b.score.value) {
                                    let threshold = if discrete {
                                        prev + 0.5
                                    } else {
                                        let t = prev + (v - prev) / 2.0;
                                        if t >= v {
                                            prev
                                        } else {
                                            t
                                        }
                                    };
                                    best = Some(Candidate {
                                        feature: f,
                                        threshold,
                                        score,
                                        m_left,
                                    });
                                }
                            }
                        }
                    }
                }
                let a = self.actions[j] as usize;
                self.left_count[a] += 1;
                self.left_sum[a] += self.values[j];
                m_left += 1;
                crit.update(j);
                prev = v;
            }
        }
        best
    }

    /// Fill `order` with the sample indices sorted by feature `f`. Returns
    /// false when the feature has a single value (no candidate).
    fn order_by(&mut self, f: usize, kind: FeatureKind) -> bool {
        let m = self.len();
        let dim = self.dim;
        let x = &self.x;
        let (lo, hi) = (0..m).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), j| {
            let v = x[j * dim + f];
            (l.min(v), h.max(v))
        });
        if lo >= hi {
            return false;
        }
        self.order.clear();
        match kind {
            FeatureKind::Discrete { .. } if hi - lo < 4096.0 => {
                let r = (hi - lo) as usize + 1;
                self.counts.clear();
                self.counts.resize(r + 1, 0);
                for j in 0..m {
                    self.counts[(x[j * dim + f] - lo) as usize + 1] += 1;
                }
                for k in 1..=r {
                    self.counts[k] += self.counts[k - 1];
                }
                self.order.resize(m, 0);
                for j in 0..m {
                    let b = (x[j * dim + f] - lo) as usize;
                    self.order[self.counts[b] as usize] = j as u32;
                    self.counts[b] += 1;
                }
            }
            _ => {
                self.pairs.clear();
                self.pairs.extend((0..m).map(|j| (x[j * dim + f], j as u32)));
                self.pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                self.order.extend(self.pairs.iter().map(|p| p.1));
            }
        }
        true
    }
}
