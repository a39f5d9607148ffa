//! The byte codec of cache payloads: little-endian scalars and slices written one after
//! the other, read back with every length checked.
//!
//! The cache checksums a payload as a whole (`data.bin`'s blake3), so a reader sees only
//! bytes some writer produced; the checks here catch a payload of another layout or
//! version (an entry written by other code under the same key) and report it as
//! [`Error::Cache`] naming the payload, what was wanted and where, instead of misreading
//! it. Every stage that caches keeps its own layout (documented where it is written) and
//! its own format version; this module only moves the bytes.

use serde::{de::DeserializeOwned, Serialize};

use crate::{Error, Result};

/// Appends little-endian values to a byte buffer.
#[derive(Debug, Default)]
pub struct Writer {
    bytes: Vec<u8>,
}

impl Writer {
    /// An empty buffer with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            bytes: Vec::with_capacity(capacity),
        }
    }

    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }

    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A count or index, as `u64`.
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }

    pub fn f32(&mut self, v: f32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// The values one after the other, without their count.
    pub fn f64s(&mut self, v: &[f64]) {
        self.bytes.reserve(8 * v.len());
        for x in v {
            self.f64(*x);
        }
    }

    /// The values one after the other, without their count.
    pub fn i16s(&mut self, v: &[i16]) {
        self.bytes.reserve(2 * v.len());
        for x in v {
            self.bytes.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// `u32` length, then the bytes.
    pub fn sized_bytes(&mut self, b: &[u8]) {
        let n = u32::try_from(b.len()).expect("a cached text is shorter than 4 GiB");
        self.u32(n);
        self.bytes.extend_from_slice(b);
    }

    /// `u32` length, then the JSON text of `v`.
    pub fn json<T: Serialize + ?Sized>(&mut self, v: &T) {
        let text = serde_json::to_vec(v).expect("a cached record serialises to JSON");
        self.sized_bytes(&text);
    }

    /// Raw bytes (another writer's output).
    pub fn raw(&mut self, b: &[u8]) {
        self.bytes.extend_from_slice(b);
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// Reads what a [`Writer`] wrote, in the same order; every error names `what` (the
/// payload's kind, e.g. "contact table").
#[derive(Debug)]
pub struct Reader<'a> {
    what: &'static str,
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8], what: &'static str) -> Self {
        Self { what, bytes, at: 0 }
    }

    /// A cache error about this payload.
    pub fn error(&self, why: impl std::fmt::Display) -> Error {
        Error::Cache(format!("{}: {why}", self.what))
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.error(format_args!(
                "truncated: {n} bytes wanted at byte {}, {} left",
                self.at,
                self.remaining()
            )));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        Ok(self.take(N)?.try_into().expect("take returns N bytes"))
    }

    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }

    pub fn u32(&mut self) -> Result<u32> {
        self.array().map(u32::from_le_bytes)
    }

    pub fn u64(&mut self) -> Result<u64> {
        self.array().map(u64::from_le_bytes)
    }

    /// A count written by [`Writer::usize`], at most the number of items of `item_bytes`
    /// bytes (at least 1) that the rest of the payload could hold.
    pub fn count(&mut self, item_bytes: usize) -> Result<usize> {
        let n = self.u64()?;
        let room = (self.remaining() / item_bytes.max(1)) as u64;
        if n > room {
            return Err(self.error(format_args!(
                "a count of {n} at byte {} exceeds the {room} items the rest can hold",
                self.at - 8
            )));
        }
        Ok(n as usize)
    }

    pub fn f32(&mut self) -> Result<f32> {
        self.array().map(f32::from_le_bytes)
    }

    pub fn f64(&mut self) -> Result<f64> {
        self.array().map(f64::from_le_bytes)
    }

    /// `n` values.
    pub fn f64s(&mut self, n: usize) -> Result<Vec<f64>> {
        let raw = self.take(checked_len(n, 8, self)?)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }

    /// `n` values (decoded in parallel, in blocks of 2¹⁶ whose loop the compiler
    /// vectorises: a Green's set holds ~10⁸).
    pub fn i16s(&mut self, n: usize) -> Result<Vec<i16>> {
        use rayon::prelude::*;
        const BLOCK: usize = 1 << 16;
        let raw = self.take(checked_len(n, 2, self)?)?;
        let mut out = vec![0i16; n];
        out.par_chunks_mut(BLOCK)
            .zip(raw.par_chunks(2 * BLOCK))
            .for_each(|(values, bytes)| {
                for (v, c) in values.iter_mut().zip(bytes.chunks_exact(2)) {
                    *v = i16::from_le_bytes([c[0], c[1]]);
                }
            });
        Ok(out)
    }

    /// What [`Writer::sized_bytes`] wrote.
    pub fn sized_bytes(&mut self) -> Result<&'a [u8]> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    /// What [`Writer::json`] wrote.
    pub fn json<T: DeserializeOwned>(&mut self) -> Result<T> {
        let text = self.sized_bytes()?;
        serde_json::from_slice(text).map_err(|e| self.error(e))
    }

    /// Reads a `u32` format version and checks it.
    pub fn version(&mut self, expected: u32) -> Result<()> {
        match self.u32()? {
            v if v == expected => Ok(()),
            v => Err(self.error(format_args!("format {v}, expected {expected}"))),
        }
    }

    /// Checks that every byte was read.
    pub fn finish(self) -> Result<()> {
        match self.remaining() {
            0 => Ok(()),
            n => Err(self.error(format_args!("{n} trailing bytes"))),
        }
    }
}

fn checked_len(n: usize, size: usize, r: &Reader) -> Result<usize> {
    n.checked_mul(size)
        .ok_or_else(|| r.error(format_args!("{n} items of {size} bytes overflow")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut w = Writer::default();
        w.u32(7);
        w.u8(1);
        w.usize(3);
        w.f64s(&[1.5, -0.0, f64::MAX]);
        w.f32(0.25);
        w.i16s(&[-3, 4]);
        w.json(&serde_json::json!({"a": 1}));
        w.into_bytes()
    }

    #[test]
    fn round_trip_in_little_endian() {
        let b = sample();
        assert_eq!(&b[..5], &[7, 0, 0, 0, 1]);
        assert_eq!(b.len(), 4 + 1 + 8 + 24 + 4 + 4 + 4 + 7);
        let mut r = Reader::new(&b, "sample");
        r.version(7).unwrap();
        assert_eq!(r.u8().unwrap(), 1);
        let n = r.count(8).unwrap();
        let v = r.f64s(n).unwrap();
        assert_eq!(v[0], 1.5);
        assert!(v[1] == 0.0 && v[1].is_sign_negative());
        assert_eq!(v[2], f64::MAX);
        assert_eq!(r.f32().unwrap(), 0.25);
        assert_eq!(r.i16s(2).unwrap(), vec![-3, 4]);
        assert_eq!(r.json::<serde_json::Value>().unwrap()["a"], 1);
        r.finish().unwrap();
    }

    #[test]
    fn many_i16s_across_decode_blocks_round_trip() {
        // Not a multiple of the block: the last block is short; extremes and signs.
        let v: Vec<i16> = (0..(3 << 16) + 17)
            .map(|i: i32| match i % 5 {
                0 => i16::MIN,
                1 => i16::MAX,
                _ => (i.wrapping_mul(7919) % 65_536 - 32_768) as i16,
            })
            .collect();
        let mut w = Writer::default();
        w.i16s(&v);
        w.u8(9);
        let b = w.into_bytes();
        let mut r = Reader::new(&b, "many");
        assert_eq!(r.i16s(v.len()).unwrap(), v);
        assert_eq!(r.u8().unwrap(), 9);
        r.finish().unwrap();
    }

    #[test]
    fn truncation_trailing_bytes_and_versions_are_errors() {
        let b = sample();
        let read_all = |b: &[u8]| -> Result<()> {
            let mut r = Reader::new(b, "sample");
            r.version(7)?;
            r.u8()?;
            let n = r.count(8)?;
            r.f64s(n)?;
            r.f32()?;
            r.i16s(2)?;
            r.json::<serde_json::Value>()?;
            r.finish()
        };
        for cut in 0..b.len() {
            let e = read_all(&b[..cut]).unwrap_err();
            assert!(e.to_string().starts_with("cache: sample: "), "{e}");
        }
        let mut longer = b.clone();
        longer.push(0);
        assert_eq!(
            read_all(&longer).unwrap_err().to_string(),
            "cache: sample: 1 trailing bytes"
        );
        let e = Reader::new(&b, "sample").version(8).unwrap_err();
        assert_eq!(e.to_string(), "cache: sample: format 7, expected 8");
        let e = Reader::new(&b[..3], "sample").u32().unwrap_err();
        assert_eq!(
            e.to_string(),
            "cache: sample: truncated: 4 bytes wanted at byte 0, 3 left"
        );
    }

    #[test]
    fn a_count_larger_than_the_payload_is_refused_before_allocating() {
        let mut w = Writer::default();
        w.u64(u64::MAX);
        w.f64(1.0);
        let b = w.into_bytes();
        let e = Reader::new(&b, "sample").count(8).unwrap_err();
        assert!(e.to_string().contains("exceeds"), "{e}");
        assert_eq!(Reader::new(&b, "sample").count(8).ok(), None);
        let mut r = Reader::new(&b[8..], "sample");
        assert!(r.f64s(usize::MAX).is_err());
    }
}
