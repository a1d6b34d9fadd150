//! The saved format of frozen policies and learner checkpoints: one JSON
//! object `{"header": .., "body": ..}`. The [`Header`] says what the file
//! is (its [`FileKind`] and layout version), which utree wrote it, the
//! method and parameters, and the [`EnvSpec`] it was learned on; the body
//! is the policy or learner. Floats round-trip exactly: saving a loaded
//! file gives the same bytes.

use crate::env::{EnvSpec, FeatureKind};
use crate::error::{Error, Result};
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};

/// Layout version of every file kind this utree writes and reads.
pub const FORMAT: u32 = 6;

/// What a saved file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FileKind {
    /// A [`FrozenTree`](super::FrozenTree): a tree policy without samples.
    FrozenTree,
    /// A [`FrozenTable`](super::FrozenTable): a flat table policy.
    FrozenTable,
    /// A [`UTree`](crate::learn::UTree) with its samples, to resume training.
    TreeCheckpoint,
    /// A [`Sarsa`](crate::learn::Sarsa) table learner, to resume training.
    TableCheckpoint,
}

impl FileKind {
    /// How messages name the kind.
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::FrozenTree => "a frozen tree policy",
            FileKind::FrozenTable => "a frozen table policy",
            FileKind::TreeCheckpoint => "a U-Tree checkpoint",
            FileKind::TableCheckpoint => "a flat SARSA checkpoint",
        }
    }
}

/// The self-description at the top of every saved file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Layout version ([`FORMAT`] when written by this utree).
    pub format: u32,
    /// Version of the utree crate that wrote the file.
    pub utree: String,
    /// What the body is.
    pub kind: FileKind,
    /// The method: a criterion's name (`sands`, `smgr`, ...) or `sarsa`.
    pub method: String,
    /// The sample store of a tree checkpoint (`biased`, `unbiased`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub store: Option<String>,
    /// The learner's parameters, as it saved them.
    pub params: serde_json::Value,
    /// The features and actions the policy was learned on.
    pub spec: EnvSpec,
}

impl Header {
    /// A header of this utree's format.
    pub(crate) fn new(kind: FileKind, method: &str, params: serde_json::Value, spec: &EnvSpec) -> Self {
        Header {
            format: FORMAT,
            utree: env!("CARGO_PKG_VERSION").to_string(),
            kind,
            method: method.to_string(),
            store: None,
            params,
            spec: spec.clone(),
        }
    }

    /// Check that the file was made for `spec`: the first difference in
    /// features or actions is the error.
    pub fn check_spec(&self, spec: &EnvSpec) -> Result<()> {
        match spec_difference(&self.spec, spec) {
            None => Ok(()),
            Some(d) => Err(Error::SpecMismatch(d)),
        }
    }
}

#[derive(Serialize)]
struct FileOut<'a, T> {
    header: &'a Header,
    body: &'a T,
}

#[derive(Deserialize)]
struct FileIn<T> {
    header: Header,
    body: T,
}

#[derive(Deserialize)]
struct HeaderOnly {
    header: Header,
    #[allow(dead_code)]
    body: IgnoredAny,
}

/// Write a file.
pub(crate) fn write<T: Serialize>(header: &Header, body: &T) -> Result<String> {
    serde_json::to_string(&FileOut { header, body }).map_err(|e| Error::Load(format!("cannot save: {e}")))
}

/// Read the header of a saved file without building its body: what a tool
/// shows before it decides how to load the file.
pub fn peek(s: &str) -> Result<Header> {
    let h: HeaderOnly = serde_json::from_str(s).map_err(|e| {
        Error::Load(format!(
            "not a utree file ({e}); utree files are JSON objects with a `header` and a `body`"
        ))
    })?;
    if h.header.format != FORMAT {
        return Err(Error::Load(format!(
            "the file has layout version {} but this utree (version {}) reads version {FORMAT}; \
             load it with utree {} and save it again",
            h.header.format,
            env!("CARGO_PKG_VERSION"),
            h.header.utree
        )));
    }
    Ok(h.header)
}

/// Read a file of `kind`: the header is checked (layout version, kind)
/// before the body is built.
pub(crate) fn read<T: DeserializeOwned>(s: &str, kind: FileKind) -> Result<(Header, T)> {
    let h = peek(s)?;
    if h.kind != kind {
        return Err(Error::Load(format!(
            "the file is {} (method `{}`), not {}",
            h.kind.describe(),
            h.method,
            kind.describe()
        )));
    }
    let f: FileIn<T> =
        serde_json::from_str(s).map_err(|e| Error::Load(format!("{} with a corrupt body: {e}", kind.describe())))?;
    Ok((f.header, f.body))
}

fn kind_text(k: &FeatureKind) -> String {
    match *k {
        FeatureKind::Discrete { min, max } => format!("discrete {min}..={max}"),
        FeatureKind::Continuous { low, high } => format!("continuous [{low}, {high}]"),
    }
}

/// The first difference between the spec a file was saved with (`saved`)
/// and an environment's (`env`), in words; `None` when they agree on every
/// feature (name, kind, bounds, unit) and action. The environment's name is
/// not compared.
pub fn spec_difference(saved: &EnvSpec, env: &EnvSpec) -> Option<String> {
    for (i, (s, e)) in saved.features.iter().zip(&env.features).enumerate() {
        if s.name != e.name {
            return Some(format!(
                "feature {i} is `{}` in the file but `{}` in the environment",
                s.name, e.name
            ));
        }
        if s.kind != e.kind {
            return Some(format!(
                "feature {i} `{}` is {} in the file but {} in the environment",
                s.name,
                kind_text(&s.kind),
                kind_text(&e.kind)
            ));
        }
        if s.unit != e.unit {
            return Some(format!(
                "feature {i} `{}` is in `{}` in the file but in `{}` in the environment",
                s.name, s.unit, e.unit
            ));
        }
    }
    if saved.features.len() != env.features.len() {
        return Some(format!(
            "the file has {} features but the environment has {}",
            saved.features.len(),
            env.features.len()
        ));
    }
    for (i, (s, e)) in saved.actions.iter().zip(&env.actions).enumerate() {
        if s != e {
            return Some(format!("action {i} is `{s}` in the file but `{e}` in the environment"));
        }
    }
    if saved.actions.len() != env.actions.len() {
        return Some(format!(
            "the file has {} actions but the environment has {}",
            saved.actions.len(),
            env.actions.len()
        ));
    }
    None
}
