//! Leaf -> samples: the sample stores of section 3.3. A store is the
//! replacement policy of a leaf's bounded [`SampleBlock`](crate::tree::SampleBlock):
//! it decides whether a new sample is appended or which old one it replaces.

use crate::rng::Rng;
use crate::rng::RngExt;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// Where a new sample goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// There is room: append it (then call [`SampleStore::appended`]).
    Append,
    /// The store is full: overwrite this slot.
    Replace(usize),
}

/// Which of the paper's two stores a [`SampleStore`] is (section 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StoreKind {
    /// One list for all actions: [`BiasedStore`].
    Biased,
    /// One list per action: [`UnbiasedStore`]. A leaf needs at least one
    /// sample slot per action.
    Unbiased,
}

impl StoreKind {
    /// Short name for reports: "biased", "unbiased".
    pub fn name(self) -> &'static str {
        match self {
            StoreKind::Biased => "biased",
            StoreKind::Unbiased => "unbiased",
        }
    }
}

/// The replacement policy of a leaf's samples.
pub trait SampleStore: Clone + Debug + Send + Sync + Serialize + DeserializeOwned {
    /// Which store this is (per-action lists or one list).
    const KIND: StoreKind;
    /// A policy for an empty leaf of total capacity `capacity` and `n_actions` actions.
    fn new(capacity: usize, n_actions: usize) -> Self;
    /// Total capacity.
    fn capacity(&self) -> usize;
    /// Decide where a new sample of `action` goes, the leaf holding `len`
    /// samples (uniform replacement when full).
    fn admit(&mut self, len: usize, action: usize, rng: &mut Rng) -> Admit;
    /// A sample of `action` was appended at slot `slot`.
    fn appended(&mut self, slot: usize, action: usize);
    /// Hint into the cache what [`admit`](Self::admit) will read for a
    /// sample of `action` (a no-op by default).
    #[inline]
    fn prefetch(&self, _action: usize) {}
    /// A policy for a leaf that holds samples with these actions, in slot
    /// order (after a split). Same capacity as `self`.
    fn rebuilt(&self, actions: &[u16]) -> Self;
    /// Whether the store is the shape `new(capacity, n_actions)` makes
    /// (checked on a store read from a file before anything else).
    fn fits(&self, capacity: usize, n_actions: usize) -> bool;
    /// Check that a leaf holding samples with these actions respects the
    /// policy's capacity and bookkeeping.
    fn check(&self, actions: &[u16]) -> Result<(), String> {
        if actions.len() > self.capacity() {
            return Err(format!("{} samples over capacity {}", actions.len(), self.capacity()));
        }
        Ok(())
    }
}

/// The original U-Tree store: one list of capacity `k`; when full a
/// uniformly chosen old sample is replaced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BiasedStore {
    capacity: usize,
}

impl SampleStore for BiasedStore {
    const KIND: StoreKind = StoreKind::Biased;

    fn new(capacity: usize, _n_actions: usize) -> Self {
        BiasedStore { capacity }
    }
    fn capacity(&self) -> usize {
        self.capacity
    }
    #[inline]
    fn admit(&mut self, len: usize, _action: usize, rng: &mut Rng) -> Admit {
        if len < self.capacity {
            Admit::Append
        } else {
            Admit::Replace(rng.random_range(0..len))
        }
    }
    fn appended(&mut self, _slot: usize, _action: usize) {}
    fn fits(&self, capacity: usize, _n_actions: usize) -> bool {
        self.capacity == capacity
    }
    fn rebuilt(&self, _actions: &[u16]) -> Self {
        self.clone()
    }
}

/// The paper's unbiased store: `|A|` lists of capacity `k / |A|`, one per
/// action; a new sample of action `a` replaces a uniformly chosen old sample
/// of action `a`.
///
/// The lists live in one allocation, made on the first sample: the `|A|`
/// list lengths, then one region of `k / |A|` slot numbers per action, each
/// list in slot order. So a store needs one cache miss to its lengths and
/// one to its list, and [`prefetch`](SampleStore::prefetch) can hint both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnbiasedStore {
    /// `n_actions` lengths, then `n_actions` regions of `per_action` slots
    /// (empty until the first sample).
    lists: Vec<u16>,
    n_actions: usize,
    per_action: usize,
}

impl UnbiasedStore {
    /// Capacity of each action's list.
    pub fn per_action(&self) -> usize {
        self.per_action
    }
    /// Samples held for `action`.
    pub fn len_of(&self, action: usize) -> usize {
        self.lists.get(action).map_or(0, |&n| n as usize)
    }
    /// The slots holding the samples of `action`, in slot order.
    pub fn slots_of(&self, action: usize) -> &[u16] {
        let start = self.start(action);
        self.lists.get(start..start + self.len_of(action)).unwrap_or(&[])
    }
    /// Where the list of `action` starts in `lists`.
    #[inline]
    fn start(&self, action: usize) -> usize {
        self.n_actions + action * self.per_action
    }
}

impl SampleStore for UnbiasedStore {
    const KIND: StoreKind = StoreKind::Unbiased;

    fn new(capacity: usize, n_actions: usize) -> Self {
        let n = n_actions.max(1);
        UnbiasedStore {
            lists: Vec::new(),
            n_actions: n,
            per_action: (capacity / n).max(1),
        }
    }
    fn capacity(&self) -> usize {
        self.per_action * self.n_actions
    }
    #[inline]
    fn admit(&mut self, _len: usize, action: usize, rng: &mut Rng) -> Admit {
        let l = self.slots_of(action);
        if l.len() < self.per_action {
            Admit::Append
        } else {
            Admit::Replace(l[rng.random_range(0..l.len())] as usize)
        }
    }
    fn appended(&mut self, slot: usize, action: usize) {
        if self.lists.is_empty() {
            self.lists = vec![0; self.n_actions * (1 + self.per_action)];
        }
        let n = self.lists[action] as usize;
        assert!(n < self.per_action, "the list of action {action} is full");
        let at = self.start(action) + n;
        self.lists[at] = slot as u16;
        self.lists[action] += 1;
    }
    #[inline]
    fn prefetch(&self, action: usize) {
        if !self.lists.is_empty() {
            let p = self.lists.as_ptr();
            crate::mem::prefetch(p.wrapping_add(action));
            let start = self.start(action);
            // The list's first and last lines (at most two for the
            // default 48 slots per action).
            crate::mem::prefetch(p.wrapping_add(start));
            crate::mem::prefetch(p.wrapping_add(start + self.per_action - 1));
        }
    }
    fn fits(&self, capacity: usize, n_actions: usize) -> bool {
        let fresh = UnbiasedStore::new(capacity, n_actions);
        self.n_actions == fresh.n_actions
            && self.per_action == fresh.per_action
            && (self.lists.is_empty() || self.lists.len() == self.n_actions * (1 + self.per_action))
    }
    fn rebuilt(&self, actions: &[u16]) -> Self {
        let mut s = UnbiasedStore {
            lists: Vec::new(),
            n_actions: self.n_actions,
            per_action: self.per_action,
        };
        for (i, &a) in actions.iter().enumerate() {
            s.appended(i, a as usize);
        }
        s
    }
    fn check(&self, actions: &[u16]) -> Result<(), String> {
        let mut held = vec![0usize; self.n_actions];
        for &a in actions {
            match held.get_mut(a as usize) {
                Some(n) => *n += 1,
                None => return Err(format!("a sample has action {a} of {}", self.n_actions)),
            }
        }
        if let Some(a) = (0..self.n_actions).find(|&a| held[a] > self.per_action) {
            return Err(format!("action {a} holds {} samples over {}", held[a], self.per_action));
        }
        if *self != self.rebuilt(actions) {
            return Err("per-action slot lists do not match the samples".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    #[test]
    fn unbiased_lists_follow_appends_and_replacements() {
        let mut s = UnbiasedStore::new(6, 3);
        assert_eq!((s.capacity(), s.per_action()), (6, 2));
        s.prefetch(1); // nothing allocated yet: a no-op
        let mut rng = rng_from_seed(1);
        let mut actions = Vec::new();
        for a in [1u16, 0, 1, 2] {
            assert_eq!(s.admit(actions.len(), a as usize, &mut rng), Admit::Append);
            s.appended(actions.len(), a as usize);
            actions.push(a);
        }
        assert_eq!(
            (s.slots_of(0), s.slots_of(1), s.slots_of(2)),
            (&[1u16][..], &[0, 2][..], &[3][..])
        );
        // Action 1 is full: a new sample replaces one of its own slots.
        for _ in 0..20 {
            match s.admit(actions.len(), 1, &mut rng) {
                Admit::Replace(i) => assert!(i == 0 || i == 2),
                Admit::Append => panic!("action 1 is full"),
            }
        }
        assert_eq!(s.check(&actions), Ok(()));
        assert_eq!(s.rebuilt(&actions), s);
    }

    #[test]
    fn unbiased_check_reports_bad_lists_without_panicking() {
        let s = UnbiasedStore::new(4, 2).rebuilt(&[0, 1, 1]);
        assert!(s
            .check(&[0, 1, 1, 1])
            .unwrap_err()
            .contains("action 1 holds 3 samples over 2"));
        assert!(s.check(&[0, 5]).unwrap_err().contains("action 5"));
        assert!(s.check(&[1, 0, 1]).unwrap_err().contains("do not match"));
    }
}
