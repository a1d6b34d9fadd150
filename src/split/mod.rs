//! Criterion -> split: the splitter walks every feature and every candidate
//! threshold of a leaf's samples, keeps the left side's per-action running
//! counts and value sums, and asks the criterion to score each candidate.
//!
//! Candidates are the midpoints between consecutive distinct values of the
//! feature among the leaf's samples; for a discrete feature the threshold is
//! `v + 0.5` with `v` the lower value (docs/rules/utree.md).
//! Samples are ordered once per feature: a counting sort for discrete
//! features, a sort for continuous ones; the sweep is then `O(m)`.

//!
//! | file | what |
//! |---|---|
//! | this module | [`Splitter`], [`SplitParams`], [`Candidate`] |
//! | `criterion.rs` | [`Criterion`], [`CandidateStats`], [`Score`], [`Method`], [`AnyCriterion`] |
//! | `sands.rs` | SANDS (eq. 16) |
//! | `smgr.rs` | SMGR (eq. 18) |
//! | `ks.rs` | KS (section 3.2) |
//! | `igr.rs` | IGR (eqs. 3-5) |

mod criterion;
mod igr;
mod ks;
mod sands;
mod smgr;

pub(crate) use criterion::{best_supported, softmax_supported};
pub use criterion::{AnyCriterion, CandidateStats, Criterion, Method, Score};
pub use igr::Igr;
pub use ks::{kolmogorov_sf, ks_pvalue, ks_statistic, Ks};
pub use sands::Sands;
pub use smgr::Smgr;

use crate::env::EnvSpec;
use crate::tree::{Coder, SampleBlock};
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
    order: Vec<u32>,
    counts: Vec<u32>,
    cursor: Vec<u32>,
    pairs: Vec<(f64, u32)>,
    hist_count: Vec<u32>,
    hist_sum: Vec<f64>,
    hist_off: Vec<usize>,
    coded: Vec<usize>,
    /// `(feature, histogram offset)` of the coded features.
    coded_off: Vec<(usize, usize)>,
    left_count: Vec<u32>,
    total_count: Vec<u32>,
    left_sum: Vec<f64>,
    total_sum: Vec<f64>,
    supported: Vec<bool>,
    per_feature: Vec<Option<Candidate>>,
}

/// Per-sweep state shared by the two sweep kinds.
struct Sweep<'a> {
    m: u32,
    min_side: u32,
    cap: Option<usize>,
    next_target: usize,
    feature: usize,
    /// The best candidate of this feature.
    best: &'a mut Option<Candidate>,
}

impl Sweep<'_> {
    /// Whether the candidate with `m_left` samples on the left is scored
    /// under the threshold cap.
    #[inline]
    fn eligible(&mut self, m_left: u32) -> bool {
        let Some(cap) = self.cap else { return true };
        let pos = m_left as usize;
        let target = |k: usize| (k * self.m as usize).div_ceil(cap + 1);
        if self.next_target <= cap && pos >= target(self.next_target) {
            while self.next_target <= cap && target(self.next_target) <= pos {
                self.next_target += 1;
            }
            true
        } else {
            false
        }
    }
}

impl Splitter {
    /// An empty splitter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Score one candidate and keep it when it beats the best so far.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn consider<C: Criterion + ?Sized>(
        sw: &mut Sweep,
        crit: &mut C,
        left_count: &[u32],
        total_count: &[u32],
        left_sum: &[f64],
        total_sum: &[f64],
        supported: &mut [bool],
        m_left: u32,
        threshold: impl FnOnce() -> f64,
    ) {
        if m_left < sw.min_side || sw.m - m_left < sw.min_side || !sw.eligible(m_left) {
            return;
        }
        let mut any = false;
        for a in 0..total_count.len() {
            let l = left_count[a];
            let s = l >= sw.min_side && total_count[a] - l >= sw.min_side;
            supported[a] = s;
            any |= s;
        }
        if !any {
            return;
        }
        let stats = CandidateStats {
            left_count,
            total_count,
            left_sum,
            total_sum,
            m_left,
            m: sw.m,
            supported,
        };
        if let Some(score) = crit.score(&stats) {
            if score.value.is_finite() && sw.best.is_none_or(|b| score.value > b.score.value) {
                *sw.best = Some(Candidate {
                    feature: sw.feature,
                    threshold: threshold(),
                    score,
                    m_left,
                });
            }
        }
    }

    /// The best candidate over all features of the samples in `block` with
    /// values `values` (eq. 1), or `None` when no candidate is a valid split.
    /// Ties keep the first (lowest feature, lowest threshold).
    pub fn best_split<C: Criterion + ?Sized>(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        params: &SplitParams,
        crit: &mut C,
        block: &SampleBlock,
        values: &[f64],
    ) -> Option<Candidate> {
        self.best_split_where(spec, coder, params, crit, block, values, |_| true)
    }

    /// [`Splitter::best_split`] over the features `f` with `keep(f)` only.
    #[allow(clippy::too_many_arguments)]
    pub fn best_split_where<C: Criterion + ?Sized>(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        params: &SplitParams,
        crit: &mut C,
        block: &SampleBlock,
        values: &[f64],
        keep: impl Fn(usize) -> bool,
    ) -> Option<Candidate> {
        let m = block.len();
        debug_assert_eq!(values.len(), m);
        let n_actions = spec.n_actions();
        let min_side = params.min_side.max(1) as u32;
        if m < 2 * min_side as usize {
            return None;
        }
        let actions = block.actions();
        self.total_count.clear();
        self.total_count.resize(n_actions, 0);
        self.total_sum.clear();
        self.total_sum.resize(n_actions, 0.0);
        for (&a, &v) in actions.iter().zip(values) {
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
        let per_sample = crit.needs_updates();
        crit.init(n_actions, actions, values);
        // The (feature, code, action) histograms of all coded features:
        // counts from the block, value sums in one pass per feature.
        self.coded.clear();
        self.hist_off.clear();
        let mut total = 0;
        for f in 0..spec.n_features() {
            self.hist_off.push(total);
            // A feature with a single declared value is never split.
            if coder.range(f) > 1 && keep(f) {
                self.coded.push(f);
                total += coder.range(f) * n_actions;
            }
        }
        if !self.coded.is_empty() {
            self.hist_count.clear();
            self.hist_count.resize(total, 0);
            self.hist_sum.clear();
            self.hist_sum.resize(total, 0.0);
            // Counts: one pass over the samples' key rows for all coded
            // features at once (their histograms are independent, so the
            // increments do not queue behind each other).
            let d = coder.dim();
            self.coded_off.clear();
            self.coded_off.extend(self.coded.iter().map(|&f| (f, self.hist_off[f])));
            let cnt = &mut self.hist_count[..];
            for row in block.key_rows().chunks_exact(d) {
                for &(f, off) in &self.coded_off {
                    cnt[off + row[f] as usize] += 1;
                }
            }
            // Value sums, for the features with two codes or more in the
            // leaf (the others are dropped).
            let mut keep = 0;
            for i in 0..self.coded.len() {
                let f = self.coded[i];
                let off = self.hist_off[f];
                let len = coder.range(f) * n_actions;
                let present = self.hist_count[off..off + len]
                    .chunks_exact(n_actions)
                    .filter(|row| row.iter().any(|&n| n > 0))
                    .count();
                if present < 2 {
                    continue;
                }
                self.coded[keep] = f;
                keep += 1;
                let sum = &mut self.hist_sum[off..off + len];
                for (k, &v) in block.keys(f).zip(values) {
                    sum[k as usize] += v;
                }
            }
            self.coded.truncate(keep);
        }
        let mut per_feature = std::mem::take(&mut self.per_feature);
        per_feature.clear();
        per_feature.resize(spec.n_features(), None);
        for (f, feat) in spec.features.iter().enumerate() {
            if !keep(f) {
                continue;
            }
            let coded = coder.range(f) > 0;
            if coded && !self.coded.contains(&f) {
                continue;
            }
            if !coded {
                self.sort_by_feature(coder, block, f);
                if block.feature(coder, self.order[0] as usize, f)
                    == block.feature(coder, self.order[m - 1] as usize, f)
                {
                    continue;
                }
            }
            let mut sw = Sweep {
                m: m as u32,
                min_side,
                cap: params.max_thresholds,
                next_target: 1,
                feature: f,
                best: &mut per_feature[f],
            };
            self.left_count.fill(0);
            self.left_sum.fill(0.0);
            if coded {
                // Histogram sweep over the feature's codes; criteria that
                // need samples get each code's samples from a counting sort.
                let r = coder.range(f);
                if per_sample {
                    self.bucket_by_feature(block, f, r, n_actions);
                    crit.reset();
                }
                let base = self.hist_off[f];
                let mut m_left = 0u32;
                for c in 0..r - 1 {
                    let row = base + c * n_actions..base + (c + 1) * n_actions;
                    let n_c: u32 = self.hist_count[row.clone()].iter().sum();
                    if n_c == 0 {
                        continue;
                    }
                    if m_left + n_c == m as u32 {
                        break;
                    }
                    if per_sample {
                        for &j in &self.order[self.counts[c] as usize..self.counts[c + 1] as usize] {
                            crit.update(j as usize);
                        }
                    }
                    for a in 0..n_actions {
                        self.left_count[a] += self.hist_count[row.start + a];
                        self.left_sum[a] += self.hist_sum[row.start + a];
                    }
                    m_left += n_c;
                    let t = coder.value(f, c) + 0.5;
                    Self::consider(
                        &mut sw,
                        crit,
                        &self.left_count,
                        &self.total_count,
                        &self.left_sum,
                        &self.total_sum,
                        &mut self.supported,
                        m_left,
                        || t,
                    );
                }
                continue;
            }
            // Ordered sweep of a continuous feature, one sample at a time.
            crit.reset();
            let discrete = feat.is_discrete();
            let mut prev = f64::NAN;
            for pos in 0..m {
                let m_left = pos as u32;
                let j = self.order[pos] as usize;
                let v = block.feature(coder, j, f);
                if pos > 0 && v != prev {
                    Self::consider(
                        &mut sw,
                        crit,
                        &self.left_count,
                        &self.total_count,
                        &self.left_sum,
                        &self.total_sum,
                        &mut self.supported,
                        m_left,
                        || {
                            if discrete {
                                prev + 0.5
                            } else {
                                let t = prev + (v - prev) / 2.0;
                                if t >= v {
                                    prev
                                } else {
                                    t
                                }
                            }
                        },
                    );
                }
                let a = actions[j] as usize;
                self.left_count[a] += 1;
                self.left_sum[a] += values[j];
                crit.update(j);
                prev = v;
            }
        }
        // The best over the features; ties keep the lowest feature.
        let best = per_feature
            .iter()
            .flatten()
            .fold(None, |b: Option<&Candidate>, c| match b {
                Some(b) if c.score.value <= b.score.value => Some(b),
                _ => Some(c),
            })
            .copied();
        self.per_feature = per_feature;
        best
    }

    /// The best candidate of every feature in the last search (index =
    /// feature; `None` where the feature had no candidate or was not
    /// searched).
    pub fn per_feature(&self) -> &[Option<Candidate>] {
        &self.per_feature
    }

    /// Fill `order` with the sample indices sorted by coded feature `f`
    /// with `r` codes (counting sort); `counts[c]..counts[c + 1]` is then
    /// the slice of `order` holding code `c`.
    fn bucket_by_feature(&mut self, block: &SampleBlock, f: usize, r: usize, n_actions: usize) {
        let m = block.len();
        let keys = block.keys(f);
        // Bucket sizes come from the histogram counts.
        let base = self.hist_off[f];
        self.counts.clear();
        self.counts.push(0);
        for c in 0..r {
            let n: u32 = self.hist_count[base + c * n_actions..base + (c + 1) * n_actions]
                .iter()
                .sum();
            self.counts.push(self.counts[c] + n);
        }
        // Place by key (code * n_actions + action): one cursor per key, so
        // a bucket holds its samples grouped by action.
        self.cursor.clear();
        let mut start = 0;
        for k in 0..r * n_actions {
            self.cursor.push(start);
            start += self.hist_count[base + k];
        }
        self.order.clear();
        self.order.resize(m, 0);
        for (j, k) in keys.enumerate() {
            let c = &mut self.cursor[k as usize];
            self.order[*c as usize] = j as u32;
            *c += 1;
        }
    }

    /// Fill `order` with the sample indices sorted by feature `f`.
    fn sort_by_feature(&mut self, coder: &Coder, block: &SampleBlock, f: usize) {
        let m = block.len();
        self.pairs.clear();
        self.pairs
            .extend((0..m).map(|j| (block.feature(coder, j, f), j as u32)));
        self.pairs
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        self.order.clear();
        self.order.extend(self.pairs.iter().map(|p| p.1));
    }
}
