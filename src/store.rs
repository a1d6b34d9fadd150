//! Leaf -> samples: the sample stores of section 3.3. A store is the
//! replacement policy of a leaf's bounded [`SampleBlock`](crate::sample::SampleBlock):
//! it decides whether a new sample is appended or which old one it replaces.

use crate::rng::Rng;
use rand::RngExt;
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

/// The replacement policy of a leaf's samples.
pub trait SampleStore: Clone + Debug + Send + Sync + Serialize + DeserializeOwned {
    /// Short name for reports ("biased", "unbiased").
    const NAME: &'static str;
    /// A policy for an empty leaf of total capacity `capacity` and `n_actions` actions.
    fn new(capacity: usize, n_actions: usize) -> Self;
    /// Total capacity.
    fn capacity(&self) -> usize;
    /// Decide where a new sample of `action` goes, the leaf holding `len`
    /// samples (uniform replacement when full).
    fn admit(&mut self, len: usize, action: usize, rng: &mut Rng) -> Admit;
    /// A sample of `action` was appended at slot `slot`.
    fn appended(&mut self, slot: usize, action: usize);
    /// A policy for a leaf that holds samples with these actions, in slot
    /// order (after a split). Same capacity as `self`.
    fn rebuilt(&self, actions: &[u16]) -> Self;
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
    const NAME: &'static str = "biased";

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
    fn rebuilt(&self, _actions: &[u16]) -> Self {
        self.clone()
    }
}

/// The paper's unbiased store: `|A|` lists of capacity `k / |A|`, one per
/// action; a new sample of action `a` replaces a uniformly chosen old sample
/// of action `a`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnbiasedStore {
    slots: Vec<Vec<u16>>,
    per_action: usize,
}

impl UnbiasedStore {
    /// Capacity of each action's list.
    pub fn per_action(&self) -> usize {
        self.per_action
    }
    /// Samples held for `action`.
    pub fn len_of(&self, action: usize) -> usize {
        self.slots[action].len()
    }
}

impl SampleStore for UnbiasedStore {
    const NAME: &'static str = "unbiased";

    fn new(capacity: usize, n_actions: usize) -> Self {
        let n = n_actions.max(1);
        UnbiasedStore {
            slots: vec![Vec::new(); n],
            per_action: (capacity / n).max(1),
        }
    }
    fn capacity(&self) -> usize {
        self.per_action * self.slots.len()
    }
    #[inline]
    fn admit(&mut self, _len: usize, action: usize, rng: &mut Rng) -> Admit {
        let l = &self.slots[action];
        if l.len() < self.per_action {
            Admit::Append
        } else {
            Admit::Replace(l[rng.random_range(0..l.len())] as usize)
        }
    }
    fn appended(&mut self, slot: usize, action: usize) {
        self.slots[action].push(slot as u16);
    }
    fn rebuilt(&self, actions: &[u16]) -> Self {
        let mut s = UnbiasedStore {
            slots: vec![Vec::new(); self.slots.len()],
            per_action: self.per_action,
        };
        for (i, &a) in actions.iter().enumerate() {
            s.slots[a as usize].push(i as u16);
        }
        s
    }
    fn check(&self, actions: &[u16]) -> Result<(), String> {
        if *self != self.rebuilt(actions) {
            return Err("per-action slot lists do not match the samples".into());
        }
        if let Some(a) = self.slots.iter().position(|l| l.len() > self.per_action) {
            return Err(format!(
                "action {a} holds {} samples over {}",
                self.slots[a].len(),
                self.per_action
            ));
        }
        Ok(())
    }
}
