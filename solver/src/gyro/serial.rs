//! Byte-level helpers of the [`Gyro`](super::Gyro) state format (little-endian, no pointers).
//!
//! # Format (version 4: version 3 with the tuning-gain resolution and limit after
//! `alpha_resolution`; version 3 put the filter states in channel-pair order, see
//! `electronics::idx`; version 2 added the noise configuration and generator state)
//! ```text
//! magic    8 bytes  "EGYROST\0"
//! version  u32 LE   4
//! length   u64 LE   payload bytes
//! payload  length bytes (fields in the order of `Gyro::serialize`; f64 as IEEE bits LE,
//!          u64/u32 LE, bool and enum as one byte)
//! checksum u64 LE   FNV-1a 64 of every byte before it
//! ```
//! FNV-1a folds each byte in with a XOR and a multiplication by an odd constant, both
//! bijections of the running state, so a change in any single byte always changes the
//! checksum; other corruption is caught with probability `1 − 2⁻⁶⁴`.

use super::GyroError;

pub(crate) const MAGIC: [u8; 8] = *b"EGYROST\0";
pub(crate) const VERSION: u32 = 4;
const HEADER: usize = 8 + 4 + 8;

pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Appends fields to a payload.
#[derive(Debug, Default)]
pub(crate) struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    // Not inlined, like `Reader::take`: `serialize` appends hundreds of fields in a row.
    #[inline(never)]
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
    #[inline(never)]
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    #[inline(never)]
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    #[inline(never)]
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// Header, payload and checksum.
    pub fn finish(self) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER + self.buf.len() + 8);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.buf.len() as u64).to_le_bytes());
        out.extend_from_slice(&self.buf);
        let c = fnv1a(&out);
        out.extend_from_slice(&c.to_le_bytes());
        out
    }
}

/// Reads fields from a payload whose framing and checksum were verified.
#[derive(Debug)]
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

pub(crate) fn bad(offset: usize, reason: impl Into<String>) -> GyroError {
    GyroError::BadState {
        offset,
        reason: reason.into(),
    }
}

impl<'a> Reader<'a> {
    /// Check magic, version, length and checksum; a reader over the payload.
    pub fn open(bytes: &'a [u8]) -> Result<Reader<'a>, GyroError> {
        if bytes.len() < HEADER + 8 {
            return Err(bad(bytes.len(), "shorter than header and checksum"));
        }
        if bytes[..8] != MAGIC {
            return Err(bad(0, "not a gyro state (magic)"));
        }
        let mut v = [0u8; 4];
        v.copy_from_slice(&bytes[8..12]);
        let version = u32::from_le_bytes(v);
        if version != VERSION {
            return Err(bad(
                8,
                format!("format version {version}, this build reads {VERSION}"),
            ));
        }
        let mut l = [0u8; 8];
        l.copy_from_slice(&bytes[12..20]);
        let len = u64::from_le_bytes(l);
        let expected = (bytes.len() - HEADER - 8) as u64;
        if len != expected {
            return Err(bad(
                12,
                format!("payload length {len}, the buffer holds {expected}"),
            ));
        }
        let body = bytes.len() - 8;
        let mut c = [0u8; 8];
        c.copy_from_slice(&bytes[body..]);
        if u64::from_le_bytes(c) != fnv1a(&bytes[..body]) {
            return Err(bad(body, "checksum mismatch (corrupt state)"));
        }
        Ok(Reader {
            bytes: &bytes[..body],
            pos: HEADER,
        })
    }

    // Not inlined: `deserialize` reads hundreds of fields in a row, and inlined, the chain
    // of position updates is a dependency chain deep enough to overflow rustc's stack in
    // LLVM's scalar evolution under LTO (seen with rustc 1.95). Nothing here is hot.
    #[inline(never)]
    fn take<const K: usize>(&mut self) -> Result<[u8; K], GyroError> {
        let end = self.pos + K;
        if end > self.bytes.len() {
            return Err(bad(self.pos, "payload ends early"));
        }
        let mut a = [0u8; K];
        a.copy_from_slice(&self.bytes[self.pos..end]);
        self.pos = end;
        Ok(a)
    }
    pub fn offset(&self) -> usize {
        self.pos
    }
    pub fn f64(&mut self) -> Result<f64, GyroError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.take()?)))
    }
    /// A finite f64 (`what` names it in the error).
    pub fn finite(&mut self, what: &str) -> Result<f64, GyroError> {
        let at = self.pos;
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(at, format!("{what} = {v} is not finite")))
        }
    }
    pub fn u64(&mut self) -> Result<u64, GyroError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    pub fn u32(&mut self) -> Result<u32, GyroError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    pub fn u8(&mut self) -> Result<u8, GyroError> {
        Ok(self.take::<1>()?[0])
    }
    pub fn bool(&mut self, what: &str) -> Result<bool, GyroError> {
        let at = self.pos;
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(bad(at, format!("{what}: byte {b} is not a bool"))),
        }
    }
    /// Every byte consumed.
    pub fn end(&self) -> Result<(), GyroError> {
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(bad(self.pos, "trailing bytes in the payload"))
        }
    }
}
