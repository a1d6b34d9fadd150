//! Criterion -> split: the splitter walks every feature and every candidate
//! threshold of a leaf's samples, keeps the left side's per-action running
//! counts and value sums, and asks the criterion to score each candidate.
//!
//! Candidates are the midpoints between consecutive distinct values of the
//! feature among the leaf's samples; for a discrete feature the threshold is
//! `v + 0.5` with `v` the lower value (docs/rules/utree.md).
//! A coded (small discrete) feature is swept over its codes from the leaf's
//! code histogram, which the sample block keeps up to date; a continuous
//! one sample by sample after a sort: `O(m)` per feature after the sort.
//!
//! Criteria that read only the counts and sums (SANDS, SMGR) are scored in
//! batches: the sweep collects the leaf's valid candidates, the criterion
//! bounds them all at once ([`Criterion::upper_bounds`]), and only those
//! whose bound beats what the search needs (the threshold, with
//! [`Splitter::best_split_above`], and the feature's best so far) are scored
//! exactly. The result is the same as scoring every candidate.
//!
//! | file | what |
//! |---|---|
//! | this module | [`Splitter`], [`SplitParams`], [`Candidate`] |
//! | `criterion.rs` | [`Criterion`], [`CandidateStats`], [`Score`], [`Method`], [`AnyCriterion`] |
//! | `batch.rs` | [`CandidateBatch`]: a leaf's candidates side by side |
//! | `bound.rs` | the cheap upper bounds on SANDS and SMGR scores that let the splitter skip exact scores |
//! | `histogram.rs` | what the sweep reads of a leaf: code histograms, totals, value sums, sample orders |
//! | `holdout.rs` | [`Honest`]: a candidate chosen on half the samples, scored on the other half |
//! | `sands.rs` | SANDS (eq. 16) |
//! | `smgr.rs` | SMGR (eq. 18) |
//! | `ks.rs` | KS (section 3.2) |
//! | `igr.rs` | IGR (eqs. 3-5) |

mod batch;
mod bound;
mod criterion;
mod histogram;
mod holdout;
mod igr;
mod ks;
mod sands;
mod smgr;

pub use batch::CandidateBatch;
pub(crate) use criterion::{best_supported, softmax_supported};
pub use criterion::{AnyCriterion, CandidateStats, Criterion, Method, Score};
pub use holdout::{Honest, Null};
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
    /// Minimum share of the leaf's samples on each side of a candidate, in
    /// `[0, 0.5)`: a candidate with fewer than `ceil(min_share * m)` of the
    /// `m` samples on a side is not a split (a sliver). 0 (**default**, the
    /// paper's): only `min_side`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub min_share: f64,
}

impl Default for SplitParams {
    fn default() -> Self {
        SplitParams {
            min_side: 3,
            max_thresholds: None,
            min_share: 0.0,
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
    /// Code histogram of a block that keeps none.
    hist_count: Vec<u16>,
    hist_sum: Vec<f64>,
    /// `(feature, histogram offset)` of the coded features worth sweeping.
    coded_off: Vec<(usize, usize)>,
    left_count: Vec<u32>,
    total_count: Vec<u32>,
    left_sum: Vec<f64>,
    total_sum: Vec<f64>,
    supported: Vec<bool>,
    per_feature: Vec<Option<Candidate>>,
    /// The current feature's candidates, for criteria scored in batches.
    batch: CandidateBatch,
    bounds: Vec<f64>,
}

/// Score a candidate of `feature`; keep it in `best` when the score is
/// finite, above `above` and beats the best so far.
#[inline]
fn keep_if_better<C: Criterion + ?Sized>(
    best: &mut Option<Candidate>,
    above: f64,
    feature: usize,
    crit: &mut C,
    stats: &CandidateStats,
    threshold: impl FnOnce() -> f64,
) {
    if let Some(score) = crit.score(stats) {
        if score.value.is_finite() && score.value > above && best.is_none_or(|b| score.value > b.score.value) {
            *best = Some(Candidate {
                feature,
                threshold: threshold(),
                score,
                m_left: stats.m_left,
            });
        }
    }
}

/// Candidates a batch collects before they are bounded and scored.
const FLUSH_AT: usize = 256;

/// Per-sweep state shared by the two sweep kinds.
struct Sweep<'a> {
    m: u32,
    min_side: u32,
    /// Samples each side needs: `min_side`, or the `min_share` of `m`.
    min_count: u32,
    cap: Option<usize>,
    next_target: usize,
    feature: usize,
    /// Scores at or below this are not wanted.
    above: f64,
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

    /// Take one candidate if it is valid: score it and keep it when it beats
    /// the best so far, or, with a `batch`, add it there to be scored by
    /// [`Self::flush`].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn consider<C: Criterion + ?Sized>(
        sw: &mut Sweep,
        crit: &mut C,
        batch: Option<&mut CandidateBatch>,
        left_count: &[u32],
        total_count: &[u32],
        left_sum: &[f64],
        total_sum: &[f64],
        supported: &mut [bool],
        m_left: u32,
        threshold: impl FnOnce() -> f64,
    ) {
        if m_left < sw.min_count || sw.m - m_left < sw.min_count || !sw.eligible(m_left) {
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
        if let Some(batch) = batch {
            batch.push(sw.feature, left_count, left_sum, supported, m_left, threshold());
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
        keep_if_better(sw.best, sw.above, sw.feature, crit, &stats, threshold);
    }

    /// Score the batch in sweep order, skipping every candidate whose upper
    /// bound ([`Criterion::upper_bounds`]) is not above both `above` and its
    /// feature's best so far: such a candidate could not be kept.
    fn flush<C: Criterion + ?Sized>(
        crit: &mut C,
        batch: &CandidateBatch,
        bounds: &mut Vec<f64>,
        per_feature: &mut [Option<Candidate>],
        above: f64,
    ) {
        let n = batch.len();
        bounds.clear();
        bounds.resize(n, f64::INFINITY);
        // A single candidate with nothing to beat is scored anyway.
        if n > 1 || above > f64::NEG_INFINITY {
            crit.upper_bounds(batch, bounds);
        }
        for (k, &bound) in bounds.iter().enumerate() {
            let f = batch.feature(k);
            let best = &mut per_feature[f];
            let floor = best.map_or(above, |b| b.score.value.max(above));
            if bound <= floor {
                continue;
            }
            keep_if_better(best, above, f, crit, &batch.stats(k), || batch.threshold(k));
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
        self.search(spec, coder, params, crit, block, values, keep, f64::NEG_INFINITY)
    }

    /// [`Splitter::best_split`] if its score is above `above`, else `None`.
    /// Faster than the full search: a candidate whose
    /// [`Criterion::upper_bounds`] bound is not above `above` (or the best so far)
    /// is not scored. [`Splitter::per_feature`] then holds the features'
    /// best candidates above `above`.
    #[allow(clippy::too_many_arguments)]
    pub fn best_split_above<C: Criterion + ?Sized>(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        params: &SplitParams,
        crit: &mut C,
        block: &SampleBlock,
        values: &[f64],
        above: f64,
    ) -> Option<Candidate> {
        self.search(spec, coder, params, crit, block, values, |_| true, above)
    }

    /// The search behind the `best_split` methods.
    #[allow(clippy::too_many_arguments)]
    fn search<C: Criterion + ?Sized>(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        params: &SplitParams,
        crit: &mut C,
        block: &SampleBlock,
        values: &[f64],
        keep: impl Fn(usize) -> bool,
        above: f64,
    ) -> Option<Candidate> {
        let m = block.len();
        debug_assert_eq!(values.len(), m);
        let min_side = params.min_side.max(1) as u32;
        self.per_feature.clear();
        self.per_feature.resize(spec.n_features(), None);
        if m < 2 * min_side as usize {
            return None;
        }
        let mut scratch = std::mem::take(&mut self.hist_count);
        let counts = Self::code_counts(coder, block, &mut scratch);
        self.count_actions(coder, block, counts);
        // No action can be supported: nothing to do.
        let best = if self.total_count.iter().any(|&c| c >= 2 * min_side) {
            self.sum_values(spec, coder, block, values, counts, &keep);
            self.sweep_features(spec, coder, params, crit, block, values, counts, &keep, above)
        } else {
            None
        };
        self.hist_count = scratch;
        best
    }

    /// Sweep every feature `keep` selects and return the best candidate:
    /// coded features over their codes (from the histograms), the others
    /// sample by sample in sorted order.
    #[allow(clippy::too_many_arguments)]
    fn sweep_features<C: Criterion + ?Sized>(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        params: &SplitParams,
        crit: &mut C,
        block: &SampleBlock,
        values: &[f64],
        counts: &[u16],
        keep: &impl Fn(usize) -> bool,
        above: f64,
    ) -> Option<Candidate> {
        let m = block.len();
        let n_actions = coder.n_actions();
        let min_side = params.min_side.max(1) as u32;
        let actions = block.actions();
        self.left_count.resize(n_actions, 0);
        self.left_sum.resize(n_actions, 0.0);
        self.supported.resize(n_actions, false);
        let per_sample = crit.needs_updates();
        crit.init(n_actions, actions, values);
        let mut per_feature = std::mem::take(&mut self.per_feature);
        // Criteria that read only the counts and sums are scored in batches
        // (see `flush`).
        let batched = !per_sample;
        if batched {
            self.batch.start(&self.total_count, &self.total_sum, m as u32);
        }
        for (f, feat) in spec.features.iter().enumerate() {
            if batched && self.batch.len() >= FLUSH_AT {
                Self::flush(crit, &self.batch, &mut self.bounds, &mut per_feature, above);
                self.batch.clear();
            }
            if !keep(f) {
                continue;
            }
            let coded = coder.range(f) > 0;
            if coded && !self.coded_off.iter().any(|&(g, _)| g == f) {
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
                min_count: min_side.max((params.min_share * m as f64).ceil() as u32),
                cap: params.max_thresholds,
                next_target: 1,
                feature: f,
                above,
                best: &mut per_feature[f],
            };
            self.left_count.fill(0);
            self.left_sum.fill(0.0);
            if coded {
                // Histogram sweep over the feature's codes; criteria that
                // need samples get each code's samples from a counting sort.
                let r = coder.range(f);
                let base = coder.hist_offset(f);
                if per_sample {
                    self.bucket_by_feature(block, f, &counts[base..], r, n_actions);
                    crit.reset();
                }
                let mut m_left = 0u32;
                for c in 0..r - 1 {
                    let row = base + c * n_actions..base + (c + 1) * n_actions;
                    let n_c: u32 = counts[row.clone()].iter().map(|&n| u32::from(n)).sum();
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
                        self.left_count[a] += u32::from(counts[row.start + a]);
                        self.left_sum[a] += self.hist_sum[row.start + a];
                    }
                    m_left += n_c;
                    let t = coder.value(f, c) + 0.5;
                    Self::consider(
                        &mut sw,
                        crit,
                        batched.then_some(&mut self.batch),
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
                        batched.then_some(&mut self.batch),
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
        if batched {
            Self::flush(crit, &self.batch, &mut self.bounds, &mut per_feature, above);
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
}

/// Serde: a number at its default 0 (a share, a trace decay) is left out of
/// the file.
pub(crate) fn is_zero(x: &f64) -> bool {
    *x == 0.0
}
