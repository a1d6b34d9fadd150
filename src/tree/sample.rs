//! Samples: the transitions `T = (s, a, r, s', done)` a U-Tree keeps in its
//! leaves (docs/rules/utree.md). Each leaf holds its samples in one
//! contiguous [`SampleBlock`] (structure of arrays), so that re-valuing and
//! splitting a leaf streams through its own memory.

use super::Coder;
use serde::{Deserialize, Serialize};

/// What a sample keeps besides its observations and action.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Meta {
    /// Reward, or discounted return over `steps` steps.
    reward: f64,
    /// The deepest node known to lie on the path to the leaf of `s'`.
    hint: u32,
    /// Bootstrap exponent: `V(T) = reward + gamma^steps max_a Q(leaf(s'), a)`;
    /// 0 when `s'` is terminal (`V(T) = reward`). 1 for the paper's samples.
    steps: u8,
}

/// A sample's meta in the binary form: reward, hint, steps (13 bytes).
impl super::raw::Raw for Meta {
    const WIDTH: usize = 13;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.reward.to_le_bytes());
        out.extend_from_slice(&self.hint.to_le_bytes());
        out.push(self.steps);
    }
    fn get(b: &[u8]) -> Self {
        Meta {
            reward: f64::from_le_bytes(b[..8].try_into().expect("8 bytes")),
            hint: u32::from_le_bytes(b[8..12].try_into().expect("4 bytes")),
            steps: b[12],
        }
    }
}

/// Structure-of-arrays storage of one leaf's samples. Slot `i` holds one
/// transition.
///
/// Compact by construction: a coded feature (see [`Coder`]) is stored only
/// as its 16-bit code, in `s` (inside the histogram key) and in `s'`; only
/// uncoded (continuous) features are kept as `f64`. A grid-football sample
/// takes 54 bytes (the per-slot record is padded to 16) instead of 177, so
/// big trees stay in cache and memory.
///
/// Besides the transition each sample keeps `hint`, the deepest node known
/// to lie on the path from the root to the leaf of `s'`. Trees only grow, so
/// the lookup of `leaf(s')` for `V(T)` resumes from there instead of the root.
///
/// A block whose code histogram (see [`Coder`]) is no larger than its key
/// column at full capacity keeps that histogram up to date as samples come
/// and go ([`code_counts`](Self::code_counts)), so that a split search does
/// not count the samples again.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleBlock {
    dim: usize,
    cap: usize,
    /// Uncoded features per sample.
    ncont: usize,
    /// Histogram keys `code * n_actions + action` of `s`, row-major:
    /// feature `f` of slot `i` at `i * dim + f` (for an uncoded feature the
    /// key is just the action).
    #[serde(with = "super::raw")]
    keys: Vec<u16>,
    /// Uncoded features of `s`, row-major (`ncont` per slot).
    #[serde(with = "super::raw")]
    cont: Vec<f64>,
    /// Codes of `s'` (`dim` per slot; 0 for uncoded features).
    #[serde(with = "super::raw")]
    next_codes: Vec<u16>,
    /// Uncoded features of `s'` (`ncont` per slot).
    #[serde(with = "super::raw")]
    next_cont: Vec<f64>,
    #[serde(with = "super::raw")]
    action: Vec<u16>,
    /// Reward, bootstrap exponent and node hint of each slot, side by side
    /// (an insertion touches one line for the three).
    #[serde(with = "super::raw")]
    meta: Vec<Meta>,
    /// The code histogram of the samples, when the block keeps one (empty
    /// otherwise; derived, not saved: [`recount`](Self::recount) rebuilds it).
    #[serde(skip)]
    counts: Vec<u16>,
}

impl SampleBlock {
    /// An empty block for at most `cap` samples of observations coded by `coder`.
    pub fn new(coder: &Coder, cap: usize) -> Self {
        let dim = coder.dim();
        let ncont = coder.n_cont;
        // Columns grow with the samples (doubling, never past `cap`): most
        // leaves of a large tree hold few samples, and reserving every
        // leaf's full capacity up front costs memory and page clearing.
        SampleBlock {
            dim,
            cap,
            ncont,
            keys: Vec::new(),
            cont: Vec::new(),
            next_codes: Vec::new(),
            next_cont: Vec::new(),
            action: Vec::new(),
            meta: Vec::new(),
            counts: if Self::keeps_counts(coder, cap) {
                vec![0; coder.hist_len()]
            } else {
                Vec::new()
            },
        }
    }

    /// Whether a block of capacity `cap` keeps its code histogram: there is
    /// one (a coded feature), it is no larger than the key column at full
    /// capacity, and a count fits 16 bits.
    fn keeps_counts(coder: &Coder, cap: usize) -> bool {
        let len = coder.hist_len();
        len > 0 && len <= cap.saturating_mul(coder.dim()) && cap <= u16::MAX as usize
    }

    /// The code histogram of the samples (see [`Coder`]), when the block
    /// keeps one.
    #[inline]
    pub fn code_counts(&self) -> Option<&[u16]> {
        (!self.counts.is_empty()).then_some(&self.counts[..])
    }

    /// Count the key rows `keys` (`dim` keys per slot) into `counts`, a
    /// code histogram.
    fn count_keys(coder: &Coder, keys: &[u16], counts: &mut [u16]) {
        for row in keys.chunks_exact(coder.dim()) {
            for (f, &k) in row.iter().enumerate() {
                if coder.range[f] > 0 {
                    counts[coder.hist_off[f] as usize + k as usize] += 1;
                }
            }
        }
    }

    /// Add the samples' keys to `counts`, a code histogram of
    /// [`Coder::hist_len`] entries (how a search counts a block that keeps
    /// none).
    pub fn count_codes(&self, coder: &Coder, counts: &mut [u16]) {
        Self::count_keys(coder, self.key_rows(), counts);
    }

    /// The code histogram of the keys, counted afresh.
    fn counted(&self, coder: &Coder) -> Vec<u16> {
        let mut counts = vec![0; coder.hist_len()];
        self.count_codes(coder, &mut counts);
        counts
    }

    /// Rebuild the code histogram from the keys (a block read from a file,
    /// once [`check`](Self::check) has passed).
    pub fn recount(&mut self, coder: &Coder) {
        self.counts = if Self::keeps_counts(coder, self.cap) {
            self.counted(coder)
        } else {
            Vec::new()
        };
    }

    /// Make room for one more sample: capacity doubles (from 8), capped at
    /// the block's capacity, and every column grows alike.
    #[inline]
    fn reserve_one(&mut self) {
        let n = self.action.len();
        if n < self.action.capacity() {
            return;
        }
        let target = (2 * n).max(8).min(self.cap).max(n + 1);
        let extra = target - n;
        let (d, c) = (self.dim, self.ncont);
        self.keys.reserve_exact(extra * d);
        self.next_codes.reserve_exact(extra * d);
        self.cont.reserve_exact(extra * c);
        self.next_cont.reserve_exact(extra * c);
        self.action.reserve_exact(extra);
        self.meta.reserve_exact(extra);
    }

    /// Capacity.
    #[inline]
    pub fn capacity(&self) -> usize {
        self.cap
    }

    /// Write slot `i` (which must exist).
    #[inline]
    fn write(&mut self, coder: &Coder, i: usize, obs: &[f64], action: usize, next_obs: &[f64], replace: bool) {
        let (d, c) = (self.dim, self.ncont);
        let keys = &mut self.keys[i * d..(i + 1) * d];
        let next = &mut self.next_codes[i * d..(i + 1) * d];
        let counting = !self.counts.is_empty();
        for f in 0..d {
            let code = coder.code(f, obs[f]);
            let k = code * coder.n_actions as u16 + action as u16;
            let old = std::mem::replace(&mut keys[f], k);
            next[f] = coder.code(f, next_obs[f]);
            if coder.range[f] == 0 {
                let col = coder.cont_col[f] as usize;
                self.cont[i * c + col] = obs[f];
                self.next_cont[i * c + col] = next_obs[f];
            } else if counting && !(replace && old == k) {
                // The code histogram follows: the old key out, the new in.
                let off = coder.hist_off[f] as usize;
                if replace {
                    self.counts[off + old as usize] -= 1;
                }
                self.counts[off + k as usize] += 1;
            }
        }
    }

    /// Number of samples.
    #[inline]
    pub fn len(&self) -> usize {
        self.action.len()
    }

    /// Whether the block is empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.action.is_empty()
    }

    /// Observation dimension.
    #[inline]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Append a sample. `steps` is the bootstrap exponent of `V(T)`: 1 for
    /// a one-step transition, `k` for a `k`-step return in `reward`, 0 when
    /// `next_obs` is terminal.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        coder: &Coder,
        obs: &[f64],
        action: usize,
        reward: f64,
        next_obs: &[f64],
        steps: u8,
        hint: u32,
    ) {
        assert!(self.len() < self.cap, "sample block is full ({} samples)", self.cap);
        self.reserve_one();
        let i = self.len();
        let (d, c) = (self.dim, self.ncont);
        self.keys.resize((i + 1) * d, 0);
        self.next_codes.resize((i + 1) * d, 0);
        self.cont.resize((i + 1) * c, 0.0);
        self.next_cont.resize((i + 1) * c, 0.0);
        self.write(coder, i, obs, action, next_obs, false);
        self.action.push(action as u16);
        self.meta.push(Meta { reward, hint, steps });
    }

    /// Hint into the cache the lines a [`push`](Self::push) writes (nothing
    /// when the block is full).
    #[inline]
    pub fn prefetch_append(&self) {
        let i = self.len();
        if i < self.action.capacity() {
            let d = self.dim;
            crate::mem::prefetch(self.keys.as_ptr().wrapping_add(i * d));
            crate::mem::prefetch(self.next_codes.as_ptr().wrapping_add(i * d));
            crate::mem::prefetch(self.action.as_ptr().wrapping_add(i));
            crate::mem::prefetch(self.meta.as_ptr().wrapping_add(i));
        }
    }

    /// Overwrite slot `i` with a new transition (sample replacement).
    #[allow(clippy::too_many_arguments)]
    pub fn overwrite(
        &mut self,
        coder: &Coder,
        i: usize,
        obs: &[f64],
        action: usize,
        reward: f64,
        next_obs: &[f64],
        steps: u8,
        hint: u32,
    ) {
        self.write(coder, i, obs, action, next_obs, true);
        self.action[i] = action as u16;
        self.meta[i] = Meta { reward, hint, steps };
    }

    /// Copy slot `i` of `other` (coded by `coder`, as this block is) to the
    /// end of this block.
    pub fn push_from(&mut self, coder: &Coder, other: &SampleBlock, i: usize) {
        let (d, c) = (self.dim, self.ncont);
        assert!(self.len() < self.cap, "sample block is full ({} samples)", self.cap);
        debug_assert_eq!((self.dim, self.ncont), (other.dim, other.ncont));
        self.reserve_one();
        self.keys.extend_from_slice(&other.keys[i * d..(i + 1) * d]);
        self.next_codes.extend_from_slice(&other.next_codes[i * d..(i + 1) * d]);
        self.cont.extend_from_slice(&other.cont[i * c..(i + 1) * c]);
        self.next_cont.extend_from_slice(&other.next_cont[i * c..(i + 1) * c]);
        self.action.push(other.action[i]);
        self.meta.push(other.meta[i]);
        if !self.counts.is_empty() {
            Self::count_keys(coder, &self.keys[(self.len() - 1) * d..], &mut self.counts);
        }
    }

    /// Feature `f` of the observation `s` of slot `i`.
    #[inline]
    pub fn feature(&self, coder: &Coder, i: usize, f: usize) -> f64 {
        if coder.range[f] > 0 {
            coder.base[f] + (self.keys[i * self.dim + f] / coder.n_actions as u16) as f64
        } else {
            self.cont[i * self.ncont + coder.cont_col[f] as usize]
        }
    }

    /// Feature `f` of the next observation `s'` of slot `i`.
    #[inline]
    pub fn next_feature(&self, coder: &Coder, i: usize, f: usize) -> f64 {
        if coder.range[f] > 0 {
            coder.base[f] + self.next_codes[i * self.dim + f] as f64
        } else {
            self.next_cont[i * self.ncont + coder.cont_col[f] as usize]
        }
    }

    /// The observation `s` of slot `i`.
    pub fn obs(&self, coder: &Coder, i: usize) -> Vec<f64> {
        (0..self.dim).map(|f| self.feature(coder, i, f)).collect()
    }

    /// The next observation `s'` of slot `i`.
    pub fn next_obs(&self, coder: &Coder, i: usize) -> Vec<f64> {
        (0..self.dim).map(|f| self.next_feature(coder, i, f)).collect()
    }

    /// Histogram keys of all slots, row-major (`dim` per slot).
    #[inline]
    pub fn key_rows(&self) -> &[u16] {
        &self.keys[..self.len() * self.dim]
    }

    /// Histogram keys `code * n_actions + action` of feature `f`, slot by
    /// slot (see [`Coder`]).
    #[inline]
    pub fn keys(&self, f: usize) -> impl ExactSizeIterator<Item = u16> + '_ {
        self.keys[f.min(self.dim)..]
            .iter()
            .step_by(self.dim.max(1))
            .take(self.len())
            .copied()
    }

    /// Actions of all slots.
    #[inline]
    pub fn actions(&self) -> &[u16] {
        &self.action
    }

    /// Action of slot `i`.
    #[inline]
    pub fn action(&self, i: usize) -> usize {
        self.action[i] as usize
    }

    /// Reward of slot `i`.
    #[inline]
    pub fn reward(&self, i: usize) -> f64 {
        self.meta[i].reward
    }

    /// Whether `s'` of slot `i` is terminal.
    #[inline]
    pub fn done(&self, i: usize) -> bool {
        self.meta[i].steps == 0
    }

    /// Bootstrap exponent of slot `i` (0 when `s'` is terminal).
    #[inline]
    pub fn steps(&self, i: usize) -> u8 {
        self.meta[i].steps
    }

    /// Node hint of slot `i`.
    #[inline]
    pub fn hint(&self, i: usize) -> u32 {
        self.meta[i].hint
    }

    /// Check a block read from a file against the coder of its tree, the
    /// leaf capacity and the number of nodes: the column lengths agree with
    /// the sample count, every code, action and node hint is in range and
    /// every value finite. Allocates nothing.
    pub fn check(&self, coder: &Coder, cap: usize, n_nodes: usize) -> Result<(), String> {
        let (d, c, n) = (self.dim, self.ncont, self.action.len());
        if d != coder.dim() || c != coder.n_cont || self.cap != cap {
            return Err(format!(
                "a sample block of dimension {d} ({c} uncoded), capacity {}, in a tree of dimension {} ({} uncoded), capacity {cap}",
                self.cap,
                coder.dim(),
                coder.n_cont
            ));
        }
        let lengths = [
            self.keys.len(),
            self.next_codes.len(),
            self.cont.len(),
            self.next_cont.len(),
            self.meta.len(),
        ];
        if n > cap || lengths != [n * d, n * d, n * c, n * c, n] {
            return Err(format!(
                "{n} samples (capacity {cap}) with columns of lengths {lengths:?}"
            ));
        }
        let na = coder.n_actions;
        for i in 0..n {
            let a = self.action[i] as usize;
            if a >= na {
                return Err(format!("sample {i} has action {a} of {na}"));
            }
            for f in 0..d {
                let (k, nc, r) = (
                    self.keys[i * d + f] as usize,
                    self.next_codes[i * d + f] as usize,
                    coder.range[f] as usize,
                );
                let ok = if r == 0 {
                    k == a && nc == 0
                } else {
                    k % na == a && k / na < r && nc < r
                };
                if !ok {
                    return Err(format!("sample {i} has a bad code for feature {f}"));
                }
            }
            let m = self.meta[i];
            if !m.reward.is_finite() || m.hint as usize >= n_nodes {
                return Err(format!("sample {i} has reward {} and node hint {}", m.reward, m.hint));
            }
        }
        if let Some(v) = self.cont.iter().chain(&self.next_cont).find(|v| !v.is_finite()) {
            return Err(format!("a sample holds the value {v}"));
        }
        Ok(())
    }

    /// Check that a block's code histogram, when it keeps one, counts its
    /// keys (a block read from a file keeps none until
    /// [`recount`](Self::recount)). Run after [`check`](Self::check).
    pub fn check_counts(&self, coder: &Coder) -> Result<(), String> {
        if self.counts.is_empty() {
            return Ok(());
        }
        if self.counted(coder) != self.counts {
            return Err("the code histogram does not count the samples' keys".into());
        }
        Ok(())
    }

    /// Set the node hint of slot `i`.
    #[inline]
    pub fn set_hint(&mut self, i: usize, node: u32) {
        self.meta[i].hint = node;
    }
}
