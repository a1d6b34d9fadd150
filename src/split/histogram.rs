//! Samples -> histograms: what the sweep reads of a leaf. The code
//! histogram's counts (kept by the block, or counted here), the per-action
//! totals, the value sums of the features worth sweeping, and the orders of
//! the samples by a feature.

use super::Splitter;
use crate::env::EnvSpec;
use crate::tree::{Coder, SampleBlock};

impl Splitter {
    /// The block's code histogram, counted into `scratch` when the block
    /// keeps none (see [`SampleBlock::code_counts`]).
    pub(super) fn code_counts<'a>(coder: &Coder, block: &'a SampleBlock, scratch: &'a mut Vec<u16>) -> &'a [u16] {
        if let Some(c) = block.code_counts() {
            return c;
        }
        scratch.clear();
        scratch.resize(coder.hist_len(), 0);
        block.count_codes(coder, scratch);
        scratch
    }

    /// `total_count`: the samples of each action, read off the code
    /// histogram of the first coded feature, or counted.
    pub(super) fn count_actions(&mut self, coder: &Coder, block: &SampleBlock, counts: &[u16]) {
        let n_actions = coder.n_actions();
        self.total_count.clear();
        self.total_count.resize(n_actions, 0);
        if let Some(f) = (0..coder.dim()).find(|&f| coder.range(f) > 0) {
            let off = coder.hist_offset(f);
            for row in counts[off..off + coder.range(f) * n_actions].chunks_exact(n_actions) {
                for (t, &n) in self.total_count.iter_mut().zip(row) {
                    *t += u32::from(n);
                }
            }
        } else {
            for &a in block.actions() {
                self.total_count[a as usize] += 1;
            }
        }
    }

    /// `total_sum` and the value sums of the code histogram, for the coded
    /// features worth sweeping (`keep`, two codes or more in the leaf), listed in `coded_off`.
    /// One pass over the rows: consecutive additions go to different bins,
    /// so they do not wait for each other, and each bin sums its samples in
    /// slot order.
    pub(super) fn sum_values(
        &mut self,
        spec: &EnvSpec,
        coder: &Coder,
        block: &SampleBlock,
        values: &[f64],
        counts: &[u16],
        keep: &impl Fn(usize) -> bool,
    ) {
        let n_actions = coder.n_actions();
        self.coded_off.clear();
        for f in 0..spec.n_features() {
            // A feature with a single declared value is never split.
            let r = coder.range(f);
            if r < 2 || !keep(f) {
                continue;
            }
            let off = coder.hist_offset(f);
            let present = counts[off..off + r * n_actions]
                .chunks_exact(n_actions)
                .filter(|row| row.iter().any(|&n| n > 0))
                .count();
            if present >= 2 {
                self.coded_off.push((f, off));
            }
        }
        self.total_sum.clear();
        self.total_sum.resize(n_actions, 0.0);
        self.hist_sum.resize(coder.hist_len(), 0.0);
        for &(f, off) in &self.coded_off {
            self.hist_sum[off..off + coder.range(f) * n_actions].fill(0.0);
        }
        let (sum, total) = (&mut self.hist_sum[..], &mut self.total_sum[..]);
        let rows = block.key_rows().chunks_exact(coder.dim());
        let actions = block.actions();
        // The common small numbers of features get a loop of their own, with
        // their offsets in registers.
        let cols = &self.coded_off;
        match cols.len() {
            0 => sum_rows::<0>(rows, values, actions, cols, sum, total),
            1 => sum_rows::<1>(rows, values, actions, cols, sum, total),
            2 => sum_rows::<2>(rows, values, actions, cols, sum, total),
            3 => sum_rows::<3>(rows, values, actions, cols, sum, total),
            4 => sum_rows::<4>(rows, values, actions, cols, sum, total),
            5 => sum_rows::<5>(rows, values, actions, cols, sum, total),
            6 => sum_rows::<6>(rows, values, actions, cols, sum, total),
            7 => sum_rows::<7>(rows, values, actions, cols, sum, total),
            8 => sum_rows::<8>(rows, values, actions, cols, sum, total),
            _ => {
                for ((row, &v), &a) in rows.zip(values).zip(actions) {
                    total[a as usize] += v;
                    for &(f, off) in cols {
                        sum[off + row[f] as usize] += v;
                    }
                }
            }
        }
    }

    /// Fill `order` with the sample indices sorted by coded feature `f`
    /// with `r` codes, whose counts are `hist` from the feature's offset
    /// (counting sort); `counts[c]..counts[c + 1]` is then the slice of
    /// `order` holding code `c`.
    pub(super) fn bucket_by_feature(
        &mut self,
        block: &SampleBlock,
        f: usize,
        hist: &[u16],
        r: usize,
        n_actions: usize,
    ) {
        let m = block.len();
        let keys = block.keys(f);
        // Bucket sizes come from the histogram counts.
        self.counts.clear();
        self.counts.push(0);
        for c in 0..r {
            let n: u32 = hist[c * n_actions..(c + 1) * n_actions]
                .iter()
                .map(|&n| u32::from(n))
                .sum();
            self.counts.push(self.counts[c] + n);
        }
        // Place by key (code * n_actions + action): one cursor per key, so
        // a bucket holds its samples grouped by action.
        self.cursor.clear();
        let mut start = 0;
        for &n in &hist[..r * n_actions] {
            self.cursor.push(start);
            start += u32::from(n);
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
    pub(super) fn sort_by_feature(&mut self, coder: &Coder, block: &SampleBlock, f: usize) {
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

/// The per-action totals and the code histogram sums of `K` features
/// (`cols`: feature and histogram offset), one row at a time.
#[inline]
fn sum_rows<const K: usize>(
    rows: std::slice::ChunksExact<'_, u16>,
    values: &[f64],
    actions: &[u16],
    cols: &[(usize, usize)],
    sum: &mut [f64],
    total: &mut [f64],
) {
    let f: [usize; K] = std::array::from_fn(|i| cols[i].0);
    let off: [usize; K] = std::array::from_fn(|i| cols[i].1);
    for ((row, &v), &a) in rows.zip(values).zip(actions) {
        total[a as usize] += v;
        for i in 0..K {
            sum[off[i] + row[f[i]] as usize] += v;
        }
    }
}
