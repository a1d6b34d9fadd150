//! [`Frozen::from_any_json`]: the frozen policy of any utree file, whatever
//! its kind: a frozen tree or table as it is, a checkpoint's learner frozen
//! as its `freeze` freezes it.

use super::file::{read_body, split as file_split, FileKind, Header};
use super::{Frozen, FrozenTable, FrozenTree};
use crate::error::{Error, Result};
use crate::learn::{Cqi, Sarsa};
use crate::tree::SampleStore;
use serde::Deserialize;

/// The tree of a checkpoint, whatever its criterion (the other fields of
/// the learner are skipped).
#[derive(Deserialize)]
#[serde(bound(deserialize = "S: SampleStore"))]
struct TreeOnly<S> {
    tree: crate::tree::Tree<S>,
}

fn frozen_from_checkpoint<S: SampleStore>(h: Header, body: &str) -> Result<FrozenTree> {
    // The tree is checked as it is read.
    let b: TreeOnly<S> = read_body(&h, body, FileKind::TreeCheckpoint)?;
    Ok(FrozenTree::from_tree(&b.tree, &h.method, h.params).compacted())
}

impl Frozen {
    /// The frozen policy of any utree file: a frozen tree or table as it
    /// is, a checkpoint's learner frozen as its `freeze` freezes it (the
    /// greedy policy it had when it was saved; a tree compacted). What a
    /// tool that reads every kind calls.
    pub fn from_any_json(s: &str) -> Result<Self> {
        // The file is scanned once: its header, then the body as its kind.
        let (h, body) = file_split(s)?;
        Ok(match h.kind {
            FileKind::FrozenTree => Frozen::Tree(FrozenTree::from_parts(h, body)?),
            FileKind::FrozenTable => Frozen::Table(FrozenTable::from_parts(h, body)?),
            FileKind::TableCheckpoint => Frozen::Table(read_body::<Sarsa>(&h, body, h.kind)?.freeze()),
            FileKind::TreeCheckpoint if h.store.as_deref() == Some(crate::learn::CQI_CHECKPOINT_STORE) => {
                Frozen::Tree(read_body::<Cqi>(&h, body, h.kind)?.freeze())
            }
            FileKind::TreeCheckpoint => Frozen::Tree(match h.store.as_deref() {
                Some("biased") => frozen_from_checkpoint::<crate::tree::BiasedStore>(h, body)?,
                Some("unbiased") => frozen_from_checkpoint::<crate::tree::UnbiasedStore>(h, body)?,
                other => {
                    return Err(Error::Load(format!(
                        "a U-Tree checkpoint with an unknown sample store {other:?}; expected `biased` or `unbiased`"
                    )))
                }
            }),
        })
    }

    /// The frozen policy of any utree file, JSON or binary
    /// ([`binary`](super::binary): a U-Tree or flat SARSA checkpoint,
    /// frozen as its `freeze` freezes it).
    pub fn from_any_bytes(bytes: &[u8]) -> Result<Self> {
        if !super::binary::is_binary(bytes) {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| Error::Load(format!("not a utree file: neither binary nor UTF-8 JSON ({e})")))?;
            return Self::from_any_json(text);
        }
        use crate::learn::UTree;
        use crate::split::AnyCriterion;
        use crate::tree::{BiasedStore, UnbiasedStore};
        let (h, _) = super::binary::split(bytes)?;
        Ok(match (h.kind, h.store.as_deref()) {
            (FileKind::TableCheckpoint, _) => Frozen::Table(Sarsa::from_bytes(bytes)?.freeze()),
            (FileKind::TreeCheckpoint, Some("biased")) => {
                Frozen::Tree(UTree::<AnyCriterion, BiasedStore>::from_bytes(bytes)?.freeze())
            }
            (FileKind::TreeCheckpoint, Some("unbiased")) => {
                Frozen::Tree(UTree::<AnyCriterion, UnbiasedStore>::from_bytes(bytes)?.freeze())
            }
            (kind, store) => {
                return Err(Error::Load(format!(
                    "a binary file of {}{}: binary files hold U-Tree and flat SARSA checkpoints",
                    kind.describe(),
                    store.map(|s| format!(" on the {s} store")).unwrap_or_default()
                )))
            }
        })
    }
}
