//! Columns of numbers as the binary form writes them: raw little-endian
//! bytes where the serializer is not human-readable (MessagePack, see
//! [`crate::policy::binary`]), the plain sequence in JSON (unchanged).
//! Used with `#[serde(with = "raw")]` on a sample block's columns, which
//! hold nearly all of a checkpoint.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::marker::PhantomData;

/// A value of fixed width in little-endian bytes.
pub(crate) trait Raw: Sized + Copy {
    /// Bytes per value.
    const WIDTH: usize;
    /// Append the value's bytes.
    fn put(self, out: &mut Vec<u8>);
    /// The value of `WIDTH` bytes.
    fn get(b: &[u8]) -> Self;
}

/// `Raw` for fixed-width numbers, in little-endian order.
macro_rules! raw {
    ($($t:ty),*) => {$(
        impl Raw for $t {
            const WIDTH: usize = std::mem::size_of::<$t>();
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(b: &[u8]) -> Self {
                <$t>::from_le_bytes(b.try_into().expect("WIDTH bytes"))
            }
        }
    )*};
}

raw!(f64, u16);

/// Serialize `v` as bytes (binary) or as a sequence (JSON).
pub(crate) fn serialize<T: Raw + Serialize, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
    if s.is_human_readable() {
        return v.serialize(s);
    }
    let mut out = Vec::with_capacity(v.len() * T::WIDTH);
    for &x in v {
        x.put(&mut out);
    }
    s.serialize_bytes(&out)
}

struct Bytes<T>(PhantomData<T>);

impl<T: Raw> Visitor<'_> for Bytes<T> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a column of {}-byte values", T::WIDTH)
    }
    fn visit_bytes<E: de::Error>(self, b: &[u8]) -> Result<Vec<T>, E> {
        if b.len() % T::WIDTH != 0 {
            return Err(E::custom(format!(
                "a column of {} bytes is not a whole number of {}-byte values",
                b.len(),
                T::WIDTH
            )));
        }
        Ok(b.chunks_exact(T::WIDTH).map(T::get).collect())
    }
}

/// Read what [`serialize`] wrote.
pub(crate) fn deserialize<'de, T: Raw + Deserialize<'de>, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    if d.is_human_readable() {
        return Vec::<T>::deserialize(d);
    }
    d.deserialize_bytes(Bytes(PhantomData))
}
