//! The binary form of a file, for checkpoints of a useful size: the same
//! header (JSON) and checks, the body as MessagePack (structs as maps, so
//! every field keeps its name and optional fields stay optional),
//! compressed with zstd. Lossless: a checkpoint loaded from its binary form
//! saves to the same JSON bytes.
//!
//! Layout: the 8 bytes `UTREEBIN`, the header's length (`u32`,
//! little-endian), the header's JSON (layout 7, its `checksum` the CRC-32
//! of the header without it and of the uncompressed MessagePack body), then
//! one zstd frame of the body `{kind, method, store, data}`.

use super::file::{check_identity, check_kind, checksum_of, BodyOut, FileKind, Header, FORMAT};
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::Read;

/// The first bytes of a binary file.
pub const MAGIC: &[u8; 8] = b"UTREEBIN";

/// The zstd level binary files are written at: one of zstd's fast
/// (negative) levels, since saving speed matters as much as size here
/// (the measurements: docs/format.md).
const LEVEL: i32 = -5;

/// The most a body may take once decompressed (a bound against a
/// corrupt or hostile frame): 64 GiB.
const MAX_BODY: u64 = 64 << 30;

/// Whether `bytes` are a binary utree file.
pub fn is_binary(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

fn load_err(what: impl std::fmt::Display) -> Error {
    Error::Load(format!("not a binary utree file: {what}"))
}

/// Write `body` under `header` in the binary form.
pub(crate) fn write<T: Serialize>(header: &Header, body: &T) -> Result<Vec<u8>> {
    let out = BodyOut {
        kind: header.kind,
        method: &header.method,
        store: header.store.as_deref(),
        data: body,
    };
    let packed = rmp_serde::to_vec_named(&out).map_err(|e| Error::Load(format!("cannot save: {e}")))?;
    let mut h = header.clone();
    h.format = FORMAT;
    h.checksum = Some(checksum_of(&h, &packed)?);
    let head = serde_json::to_vec(&h).map_err(|e| Error::Load(format!("cannot save: {e}")))?;
    let frame = zstd::bulk::compress(&packed, LEVEL).map_err(|e| Error::Load(format!("cannot compress: {e}")))?;
    let mut file = Vec::with_capacity(12 + head.len() + frame.len());
    file.extend_from_slice(MAGIC);
    file.extend_from_slice(&(head.len() as u32).to_le_bytes());
    file.extend_from_slice(&head);
    file.extend_from_slice(&frame);
    Ok(file)
}

/// The checked header and the uncompressed body of a binary file.
pub(crate) fn split(bytes: &[u8]) -> Result<(Header, Vec<u8>)> {
    if !is_binary(bytes) {
        return Err(load_err("it does not start with UTREEBIN"));
    }
    let len = bytes
        .get(8..12)
        .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize)
        .ok_or_else(|| load_err("it ends inside its header's length"))?;
    let head = bytes
        .get(12..12 + len)
        .ok_or_else(|| load_err(format!("its header claims {len} bytes, past the file's end")))?;
    let h: Header = serde_json::from_slice(head).map_err(|e| load_err(format!("its header: {e}")))?;
    if h.format != FORMAT {
        return Err(Error::Load(format!(
            "a binary file of layout version {}; this utree reads binary files of version {FORMAT}",
            h.format
        )));
    }
    let mut body = Vec::new();
    zstd::stream::read::Decoder::new(&bytes[12 + len..])
        .map_err(load_err)?
        .take(MAX_BODY)
        .read_to_end(&mut body)
        .map_err(|e| Error::Load(format!("a binary file whose body does not decompress: {e}")))?;
    if let Some(c) = h.checksum {
        let actual = checksum_of(&h, &body)?;
        if actual != c {
            return Err(Error::Load(format!(
                "the file's checksum is {actual:08x}, not the {c:08x} the header holds: the file is damaged"
            )));
        }
    }
    Ok((h, body))
}

/// The checked header of a binary file (layout version, checksum), without
/// building its learner.
pub fn peek(bytes: &[u8]) -> Result<Header> {
    split(bytes).map(|(h, _)| h)
}

#[derive(Deserialize)]
struct BodyIn<T> {
    kind: FileKind,
    method: String,
    #[serde(default)]
    store: Option<String>,
    data: T,
}

/// Build a binary file's body of `kind`.
pub(crate) fn read_body<T: DeserializeOwned>(h: &Header, body: &[u8], kind: FileKind) -> Result<T> {
    check_kind(h, kind)?;
    let b: BodyIn<T> = rmp_serde::from_slice(body)
        .map_err(|e| Error::Load(format!("{} with a corrupt binary body: {e}", kind.describe())))?;
    check_identity(h, b.kind, &b.method, b.store.as_deref())?;
    Ok(b.data)
}
