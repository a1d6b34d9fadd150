//! Samples: the transitions `T = (s, a, r, s', done)` a U-Tree keeps in its
//! leaves (criteria spec, "Samples"). They live in one arena, addressed by
//! [`SampleId`]; leaves hold ids through their [`SampleStore`](crate::store::SampleStore).

use serde::{Deserialize, Serialize};

/// Index of a sample in the [`SampleArena`].
pub type SampleId = u32;

/// Structure-of-arrays storage of all samples of a tree.
///
/// Besides the transition itself each sample keeps `hint`, the deepest node
/// known to lie on the path from the root to the leaf of `s'`. Trees only
/// grow, so the lookup of `leaf(s')` for `V(T)` resumes from there instead
/// of the root.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleArena {
    dim: usize,
    obs: Vec<f64>,
    next_obs: Vec<f64>,
    action: Vec<u16>,
    reward: Vec<f64>,
    done: Vec<bool>,
    hint: Vec<u32>,
}

impl SampleArena {
    /// An empty arena for observations of `dim` features.
    pub fn new(dim: usize) -> Self {
        SampleArena {
            dim,
            ..Default::default()
        }
    }

    /// Number of samples ever stored (slots; evicted samples are overwritten in place).
    pub fn len(&self) -> usize {
        self.action.len()
    }

    /// Whether no sample was stored.
    pub fn is_empty(&self) -> bool {
        self.action.is_empty()
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Append a sample, returning its id.
    pub fn push(&mut self, obs: &[f64], action: usize, reward: f64, next_obs: &[f64], done: bool, hint: u32) -> SampleId {
        let id = self.action.len() as SampleId;
        self.obs.extend_from_slice(obs);
        self.next_obs.extend_from_slice(next_obs);
        self.action.push(action as u16);
        self.reward.push(reward);
        self.done.push(done);
        self.hint.push(hint);
        id
    }

    /// Overwrite sample `id` with a new transition (sample replacement).
    #[allow(clippy::too_many_arguments)]
    pub fn overwrite(&mut self, id: SampleId, obs: &[f64], action: usize, reward: f64, next_obs: &[f64], done: bool, hint: u32) {
        let i = id as usize;
        let d = self.dim;
        self.obs[i * d..(i + 1) * d].copy_from_slice(obs);
        self.next_obs[i * d..(i + 1) * d].copy_from_slice(next_obs);
        self.action[i] = action as u16;
        self.reward[i] = reward;
        self.done[i] = done;
        self.hint[i] = hint;
    }

    /// Observation `s` of sample `id`.
    #[inline]
    pub fn obs(&self, id: SampleId) -> &[f64] {
        let i = id as usize;
        &self.obs[i * self.dim..(i + 1) * self.dim]
    }

    /// Next observation `s'` of sample `id`.
    #[inline]
    pub fn next_obs(&self, id: SampleId) -> &[f64] {
        let i = id as usize;
        &self.next_obs[i * self.dim..(i + 1) * self.dim]
    }

    /// Action of sample `id`.
    #[inline]
    pub fn action(&self, id: SampleId) -> usize {
        self.action[id as usize] as usize
    }

    /// Reward of sample `id`.
    #[inline]
    pub fn reward(&self, id: SampleId) -> f64 {
        self.reward[id as usize]
    }

    /// Whether `s'` of sample `id` is terminal.
    #[inline]
    pub fn done(&self, id: SampleId) -> bool {
        self.done[id as usize]
    }

    /// Node hint of sample `id`.
    #[inline]
    pub fn hint(&self, id: SampleId) -> u32 {
        self.hint[id as usize]
    }

    /// Set the node hint of sample `id`.
    #[inline]
    pub fn set_hint(&mut self, id: SampleId, node: u32) {
        self.hint[id as usize] = node;
    }
}
