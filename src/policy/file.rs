//! The saved format of frozen policies and learner checkpoints: one JSON
//! object `{"header": .., "body": ..}` (every field: `docs/format.md`). The
//! [`Header`] says what the file is (its [`FileKind`] and layout version),
//! which utree wrote it, the method and parameters, and the [`EnvSpec`] it
//! was learned on; the body names its kind, method and store again (a body
//! under another header is refused) and holds the policy or learner in
//! `data`. Floats round-trip exactly: saving a loaded file gives the same
//! bytes.
//!
//! The header's `checksum` is a CRC-32 of the file's canonical form: the
//! header without its checksum and the body, each as this library writes
//! them (compact, its own spelling of every number). A file another JSON
//! library read and wrote back unchanged (other spacing, `1e-07` for
//! `1e-7`) keeps its checksum; a flipped bit or an edit anywhere is
//! refused. Remove `checksum` from the header to load a file edited on
//! purpose. Layout 6 files (checksum over the body's bytes as written, no
//! identity in the body) still load.

use crate::env::{EnvSpec, FeatureKind};
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

/// Layout version of every file kind this utree writes.
pub const FORMAT: u32 = 7;

/// The oldest layout version this utree reads (layout 6: the checksum over
/// the body's bytes, no identity in the body).
pub const OLDEST_FORMAT: u32 = 6;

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
    /// CRC-32 of the file's canonical form (layout 7; of the body's bytes
    /// in layout 6); not checked when absent.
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

/// A body as layout 7 writes it: what it is, then the data.
#[derive(Serialize)]
pub(crate) struct BodyOut<'a, T> {
    pub(crate) kind: FileKind,
    pub(crate) method: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) store: Option<&'a str>,
    pub(crate) data: &'a T,
}

#[derive(Deserialize)]
struct BodyIn<'a> {
    kind: FileKind,
    method: String,
    #[serde(default)]
    store: Option<String>,
    #[serde(borrow)]
    data: &'a RawValue,
}

fn not_a_file(e: serde_json::Error) -> Error {
    Error::Load(format!(
        "not a utree file ({e}); utree files are JSON objects with a `header` and a `body`"
    ))
}

/// A [`std::io::Write`] that only hashes what it is given.
struct Crc(crc32fast::Hasher);

impl std::io::Write for Crc {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.update(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The layout 7 checksum: CRC-32 of the header without its checksum, as
/// this library writes it, then of `body` re-written by this library
/// (whatever its spacing and number spelling: a JSON value streamed
/// through, never built in memory).
/// The body's identity against the header's: an error naming both when
/// they differ.
pub(crate) fn check_identity(h: &Header, kind: FileKind, method: &str, store: Option<&str>) -> Result<()> {
    if kind != h.kind || method != h.method || store != h.store.as_deref() {
        let on = |s: Option<&str>| s.map(|s| format!(" on the {s} store")).unwrap_or_default();
        return Err(Error::Load(format!(
            "the body holds {} of method `{method}`{} but the header says {} of method `{}`{}: \
             the file was put together from two files",
            kind.describe(),
            on(store),
            h.kind.describe(),
            h.method,
            on(h.store.as_deref()),
        )));
    }
    Ok(())
}

/// The CRC-32 of the header without its checksum (as this library writes
/// it), then of `body`'s bytes.
pub(crate) fn checksum_of(header: &Header, body: &[u8]) -> Result<u32> {
    let mut h = header.clone();
    h.checksum = None;
    let mut crc = crc32fast::Hasher::new();
    crc.update(
        serde_json::to_string(&h)
            .map_err(|e| Error::Load(format!("cannot compute the checksum: {e}")))?
            .as_bytes(),
    );
    crc.update(body);
    Ok(crc.finalize())
}

fn checksum(header: &Header, body: &str) -> Result<u32> {
    let mut h = header.clone();
    h.checksum = None;
    let mut crc = Crc(crc32fast::Hasher::new());
    let err = |e: serde_json::Error| Error::Load(format!("cannot compute the checksum: {e}"));
    serde_json::to_writer(&mut crc, &h).map_err(err)?;
    let mut de = serde_json::Deserializer::from_str(body);
    serde_transcode::transcode(&mut de, &mut serde_json::Serializer::new(&mut crc)).map_err(err)?;
    Ok(crc.0.finalize())
}

/// Write a file: the header (with the file's checksum), then the body.
pub(crate) fn write<T: Serialize>(header: &Header, body: &T) -> Result<String> {
    let err = |e: serde_json::Error| Error::Load(format!("cannot save: {e}"));
    let body = serde_json::to_string(&BodyOut {
        kind: header.kind,
        method: &header.method,
        store: header.store.as_deref(),
        data: body,
    })
    .map_err(err)?;
    let mut header = header.clone();
    header.format = FORMAT;
    header.checksum = None;
    // The body is already in canonical form: hash the two texts.
    let mut crc = crc32fast::Hasher::new();
    crc.update(serde_json::to_string(&header).map_err(err)?.as_bytes());
    crc.update(body.as_bytes());
    header.checksum = Some(crc.finalize());
    let header = serde_json::to_string(&header).map_err(err)?;
    Ok(format!("{{\"header\":{header},\"body\":{body}}}"))
}

/// Split a file into its checked header (layout version, checksum, the
/// body's identity) and its body's data as text.
pub(crate) fn split(s: &str) -> Result<(Header, &str)> {
    let f: FileIn = serde_json::from_str(s).map_err(not_a_file)?;
    let h = f.header;
    if !(OLDEST_FORMAT..=FORMAT).contains(&h.format) {
        return Err(Error::Load(format!(
            "the file has layout version {} but this utree (version {}) reads versions {OLDEST_FORMAT} to {FORMAT}; \
             load it with utree {} and save it again",
            h.format,
            env!("CARGO_PKG_VERSION"),
            h.utree
        )));
    }
    let body = f.body.get();
    let damaged = |actual: u32, c: u32, what: &str| {
        Error::Load(format!(
            "the {what} checksum is {actual:08x}, not the {c:08x} the header holds: the file is damaged \
             (or was edited; remove `checksum` from the header to load it anyway)"
        ))
    };
    if h.format == 6 {
        if let Some(c) = h.checksum {
            let actual = crc32fast::hash(body.as_bytes());
            if actual != c {
                return Err(damaged(actual, c, "body's"));
            }
        }
        return Ok((h, body));
    }
    if let Some(c) = h.checksum {
        let actual = checksum(&h, body)?;
        if actual != c {
            return Err(damaged(actual, c, "file's"));
        }
    }
    let b: BodyIn = serde_json::from_str(body).map_err(|e| {
        Error::Load(format!(
            "{} whose body is not `{{\"kind\", \"method\", \"store\", \"data\"}}` ({e})",
            h.kind.describe()
        ))
    })?;
    check_identity(&h, b.kind, &b.method, b.store.as_deref())?;
    Ok((h, b.data.get()))
}

/// Read the header of a saved file without building its body: what a tool
/// shows before it decides how to load the file. The layout version and
/// the checksum are checked.
pub fn peek(s: &str) -> Result<Header> {
    split(s).map(|(h, _)| h)
}

/// The header's kind is `kind`, the one asked for.
pub(crate) fn check_kind(h: &Header, kind: FileKind) -> Result<()> {
    if h.kind != kind {
        return Err(Error::Load(format!(
            "the file is {} (method `{}`), not {}",
            h.kind.describe(),
            h.method,
            kind.describe()
        )));
    }
    Ok(())
}

/// Build a file's body of `kind`, once its header is checked.
pub(crate) fn read_body<T: DeserializeOwned>(h: &Header, body: &str, kind: FileKind) -> Result<T> {
    check_kind(h, kind)?;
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
