//! The saved format of frozen policies and learner checkpoints: one JSON
//! object `{"header": .., "body": ..}`. The [`Header`] says what the file
//! is (its [`FileKind`] and layout version), which utree wrote it, the
//! method and parameters, and the [`EnvSpec`] it was learned on; the body
//! is the policy or learner. Floats round-trip exactly: saving a loaded
//! file gives the same bytes. The header holds a CRC-32 of the body's
//! bytes, so a flipped bit or an edit is refused; remove `checksum` from a
//! header to load a file edited on purpose.

use crate::env::{EnvSpec, FeatureKind};
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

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
    /// CRC-32 of the body's bytes, as written (not checked when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checksum: Option<u32>,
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
            checksum: None,
        }
    }
}

#[derive(Deserialize)]
struct FileIn<'a> {
    header: Header,
    #[serde(borrow)]
    body: &'a RawValue,
}

fn not_a_file(e: serde_json::Error) -> Error {
    Error::Load(format!(
        "not a utree file ({e}); utree files are JSON objects with a `header` and a `body`"
    ))
}

/// Write a file: the header (with the body's checksum), then the body.
pub(crate) fn write<T: Serialize>(header: &Header, body: &T) -> Result<String> {
    let err = |e: serde_json::Error| Error::Load(format!("cannot save: {e}"));
    let body = serde_json::to_string(body).map_err(err)?;
    let mut header = header.clone();
    header.checksum = Some(crc32fast::hash(body.as_bytes()));
    let header = serde_json::to_string(&header).map_err(err)?;
    Ok(format!("{{\"header\":{header},\"body\":{body}}}"))
}

/// Split a file into its checked header (layout version, checksum) and
/// its body's text.
pub(crate) fn split(s: &str) -> Result<(Header, &str)> {
    let f: FileIn = serde_json::from_str(s).map_err(not_a_file)?;
    let h = f.header;
    if h.format != FORMAT {
        return Err(Error::Load(format!(
            "the file has layout version {} but this utree (version {}) reads version {FORMAT}; \
             load it with utree {} and save it again",
            h.format,
            env!("CARGO_PKG_VERSION"),
            h.utree
        )));
    }
    let body = f.body.get();
    if let Some(c) = h.checksum {
        let actual = crc32fast::hash(body.as_bytes());
        if actual != c {
            return Err(Error::Load(format!(
                "the body's checksum is {actual:08x}, not the {c:08x} the header holds: the file is damaged \
                 (or was edited; remove `checksum` from the header to load it anyway)"
            )));
        }
    }
    Ok((h, body))
}

/// Read the header of a saved file without building its body: what a tool
/// shows before it decides how to load the file. The layout version and
/// the checksum are checked.
pub fn peek(s: &str) -> Result<Header> {
    split(s).map(|(h, _)| h)
}

/// Build a file's body of `kind`, once its header is checked.
pub(crate) fn read_body<T: DeserializeOwned>(h: &Header, body: &str, kind: FileKind) -> Result<T> {
    if h.kind != kind {
        return Err(Error::Load(format!(
            "the file is {} (method `{}`), not {}",
            h.kind.describe(),
            h.method,
            kind.describe()
        )));
    }
    serde_json::from_str(body).map_err(|e| Error::Load(format!("{} with a corrupt body: {e}", kind.describe())))
}

/// An error naming the first difference between the spec a file was saved
/// with and an environment's ([`spec_difference`]), if any.
pub(crate) fn check_fits(saved: &EnvSpec, env: &EnvSpec) -> Result<()> {
    spec_difference(saved, env).map_or(Ok(()), |d| Err(Error::SpecMismatch(d)))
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
