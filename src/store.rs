//! Leaf -> samples: the per-leaf sample stores of section 3.3. A store only
//! decides which sample ids a leaf keeps; the data is in the
//! [`SampleArena`](crate::sample::SampleArena).

use crate::rng::Rng;
use crate::sample::SampleId;
use rand::RngExt;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// Where a new sample goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// There is room: append a new sample and [`SampleStore::push`] its id.
    Push,
    /// The store is full: overwrite this sample, which stays in the store.
    Replace(SampleId),
}

/// A leaf's bounded list of samples.
pub trait SampleStore: Clone + Debug + Send + Sync + Serialize + DeserializeOwned {
    /// Short name for reports ("biased", "unbiased").
    const NAME: &'static str;
    /// An empty store of total capacity `capacity` for `n_actions` actions.
    fn new(capacity: usize, n_actions: usize) -> Self;
    /// Total capacity.
    fn capacity(&self) -> usize;
    /// Number of samples held.
    fn len(&self) -> usize;
    /// Whether the store is empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Decide where a new sample of `action` goes (uniform replacement when full).
    fn admit(&mut self, action: usize, rng: &mut Rng) -> Admit;
    /// Record a new id after [`Admit::Push`].
    fn push(&mut self, id: SampleId, action: usize);
    /// Append all ids to `out`.
    fn collect_ids(&self, out: &mut Vec<SampleId>);
    /// Split into two stores of the same capacity: `goes_left(id, action)`
    /// tells each sample's side. No sample is lost.
    fn split(&self, goes_left: impl FnMut(SampleId, usize) -> bool, action_of: impl Fn(SampleId) -> usize) -> (Self, Self);
}

/// The original U-Tree store: one list of capacity `k`; when full a
/// uniformly chosen old sample is replaced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BiasedStore {
    ids: Vec<SampleId>,
    capacity: usize,
}

impl SampleStore for BiasedStore {
    const NAME: &'static str = "biased";

    fn new(capacity: usize, _n_actions: usize) -> Self {
        BiasedStore {
            ids: Vec::with_capacity(capacity),
            capacity,
        }
    }
    fn capacity(&self) -> usize {
        self.capacity
    }
    fn len(&self) -> usize {
        self.ids.len()
    }
    fn admit(&mut self, _action: usize, rng: &mut Rng) -> Admit {
        if self.ids.len() < self.capacity {
            Admit::Push
        } else {
            Admit::Replace(self.ids[rng.random_range(0..self.ids.len())])
        }
    }
    fn push(&mut self, id: SampleId, _action: usize) {
        debug_assert!(self.ids.len() < self.capacity);
        self.ids.push(id);
    }
    fn collect_ids(&self, out: &mut Vec<SampleId>) {
        out.extend_from_slice(&self.ids);
    }
    fn split(&self, mut goes_left: impl FnMut(SampleId, usize) -> bool, action_of: impl Fn(SampleId) -> usize) -> (Self, Self) {
        let mut l = BiasedStore::new(self.capacity, 0);
        let mut r = BiasedStore::new(self.capacity, 0);
        for &id in &self.ids {
            if goes_left(id, action_of(id)) {
                l.ids.push(id)
            } else {
                r.ids.push(id)
            }
        }
        (l, r)
    }
}

/// The paper's unbiased store: `|A|` lists of capacity `k / |A|`, one per
/// action; a new sample of action `a` replaces a uniformly chosen old sample
/// of action `a`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnbiasedStore {
    lists: Vec<Vec<SampleId>>,
    per_action: usize,
}

impl UnbiasedStore {
    /// Capacity of each action's list.
    pub fn per_action(&self) -> usize {
        self.per_action
    }
    /// Samples held for `action`.
    pub fn len_of(&self, action: usize) -> usize {
        self.lists[action].len()
    }
}

impl SampleStore for UnbiasedStore {
    const NAME: &'static str = "unbiased";

    fn new(capacity: usize, n_actions: usize) -> Self {
        let n = n_actions.max(1);
        let per_action = (capacity / n).max(1);
        UnbiasedStore {
            lists: vec![Vec::new(); n],
            per_action,
        }
    }
    fn capacity(&self) -> usize {
        self.per_action * self.lists.len()
    }
    fn len(&self) -> usize {
        self.lists.iter().map(Vec::len).sum()
    }
    fn admit(&mut self, action: usize, rng: &mut Rng) -> Admit {
        let l = &self.lists[action];
        if l.len() < self.per_action {
            Admit::Push
        } else {
            Admit::Replace(l[rng.random_range(0..l.len())])
        }
    }
    fn push(&mut self, id: SampleId, action: usize) {
        debug_assert!(self.lists[action].len() < self.per_action);
        self.lists[action].push(id);
    }
    fn collect_ids(&self, out: &mut Vec<SampleId>) {
        for l in &self.lists {
            out.extend_from_slice(l);
        }
    }
    fn split(&self, mut goes_left: impl FnMut(SampleId, usize) -> bool, _action_of: impl Fn(SampleId) -> usize) -> (Self, Self) {
        let n = self.lists.len();
        let mut l = UnbiasedStore {
            lists: vec![Vec::new(); n],
            per_action: self.per_action,
        };
        let mut r = l.clone();
        for (a, list) in self.lists.iter().enumerate() {
            for &id in list {
                if goes_left(id, a) {
                    l.lists[a].push(id)
                } else {
                    r.lists[a].push(id)
                }
            }
        }
        (l, r)
    }
}
