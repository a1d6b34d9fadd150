//! Saving and loading a U-Tree as JSON.

use super::UTree;
use crate::error::{Error, Result};
use crate::split::Criterion;
use crate::tree::SampleStore;
use serde::{Deserialize, Serialize};

impl<C: Criterion, S: SampleStore> UTree<C, S> {
    /// Save as JSON (with a format version).
    pub fn to_json(&self) -> Result<String>
    where
        C: Serialize,
    {
        serde_json::to_string(&Saved {
            format: FORMAT,
            model: self,
        })
        .map_err(|e| Error::Load(e.to_string()))
    }

    /// Load from [`UTree::to_json`]'s output.
    pub fn from_json(s: &str) -> Result<Self>
    where
        C: for<'de> Deserialize<'de>,
    {
        let v: Saved<Self> = serde_json::from_str(s).map_err(|e| Error::Load(format!("not a saved U-Tree: {e}")))?;
        if v.format != FORMAT {
            return Err(Error::Load(format!(
                "saved with format {} but this utree reads format {FORMAT}; re-save it with a matching utree version",
                v.format
            )));
        }
        let mut m = v.model;
        m.params = m.params.into_inner().check()?;
        m.tree
            .check_invariants()
            .map_err(|e| Error::Load(format!("corrupt tree: {e}")))?;
        Ok(m)
    }
}

/// Version of the saved layout (3: compact sample blocks; 4: fresh-sample
/// counts per leaf; 5: no per-leaf code histograms, the splitter counts).
const FORMAT: u32 = 5;

#[derive(Serialize, Deserialize)]
struct Saved<T> {
    format: u32,
    model: T,
}
