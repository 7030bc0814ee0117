//! Byte-level helpers of the saved gyro state format (`Gyro::serialize`; little-endian, no
//! pointers).
//!
//! # Format (version 6: version 5 with the device's temperature curves, Q difference,
//! damping axis and port capacitances, the servo's configuration, constants and state, the
//! bias trim, the step means and the step-integral and lock-in states; version 5 added the
//! fast path's run of eligible intervals; version 4 the tuning-gain resolution and limit
//! after `alpha_resolution`; version 3 put the filter states in channel-pair order, see
//! `electronics::idx`; version 2 added the noise configuration and generator state)
//! ```text
//! magic    8 bytes  "EGYROST\0"
//! version  u32 LE   6
//! length   u64 LE   payload bytes
//! payload  length bytes (fields in the order of `Gyro::serialize`; f64 as IEEE bits LE,
//!          u64/u32 LE, bool and enum as one byte)
//! checksum u64 LE   FNV-1a 64 of every byte before it
//! ```
//! FNV-1a folds each byte in with a XOR and a multiplication by an odd constant, both
//! bijections of the running state, so a change in any single byte always changes the
//! checksum; other corruption is caught with probability `1 − 2⁻⁶⁴`.

use crate::error::{GyroError, StateFault};

pub(crate) const MAGIC: [u8; 8] = *b"EGYROST\0";
pub(crate) const VERSION: u32 = 6;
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

/// A [`GyroError::BadState`] at byte `offset`.
pub(crate) fn bad(offset: usize, fault: StateFault) -> GyroError {
    GyroError::BadState { offset, fault }
}

impl<'a> Reader<'a> {
    /// Check magic, version, length and checksum; a reader over the payload.
    pub fn open(bytes: &'a [u8]) -> Result<Reader<'a>, GyroError> {
        if bytes.len() < HEADER + 8 {
            return Err(bad(bytes.len(), StateFault::TooShort { len: bytes.len() }));
        }
        if bytes[..8] != MAGIC {
            return Err(bad(0, StateFault::BadMagic));
        }
        let mut v = [0u8; 4];
        v.copy_from_slice(&bytes[8..12]);
        let version = u32::from_le_bytes(v);
        if version != VERSION {
            return Err(bad(
                8,
                StateFault::Version {
                    found: version,
                    expected: VERSION,
                },
            ));
        }
        let mut l = [0u8; 8];
        l.copy_from_slice(&bytes[12..20]);
        let len = u64::from_le_bytes(l);
        let actual = (bytes.len() - HEADER - 8) as u64;
        if len != actual {
            return Err(bad(
                12,
                StateFault::Length {
                    declared: len,
                    actual,
                },
            ));
        }
        let body = bytes.len() - 8;
        let mut c = [0u8; 8];
        c.copy_from_slice(&bytes[body..]);
        let (stored, computed) = (u64::from_le_bytes(c), fnv1a(&bytes[..body]));
        if stored != computed {
            return Err(bad(body, StateFault::Checksum { stored, computed }));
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
    fn take<const K: usize>(&mut self, field: &'static str) -> Result<[u8; K], GyroError> {
        let end = self.pos + K;
        if end > self.bytes.len() {
            return Err(bad(self.pos, StateFault::Truncated { field }));
        }
        let mut a = [0u8; K];
        a.copy_from_slice(&self.bytes[self.pos..end]);
        self.pos = end;
        Ok(a)
    }
    pub fn offset(&self) -> usize {
        self.pos
    }
    /// A finite f64 (`field` names it in the error).
    pub fn finite(&mut self, field: &'static str) -> Result<f64, GyroError> {
        let at = self.pos;
        let value = f64::from_bits(u64::from_le_bytes(self.take(field)?));
        if value.is_finite() {
            Ok(value)
        } else {
            Err(bad(at, StateFault::NotFinite { field, value }))
        }
    }
    pub fn u64(&mut self, field: &'static str) -> Result<u64, GyroError> {
        Ok(u64::from_le_bytes(self.take(field)?))
    }
    pub fn u32(&mut self, field: &'static str) -> Result<u32, GyroError> {
        Ok(u32::from_le_bytes(self.take(field)?))
    }
    /// A byte that must be one of `0..count` (a Boolean: 2; an enumeration: its items).
    pub fn index(&mut self, field: &'static str, count: u8) -> Result<u8, GyroError> {
        let at = self.pos;
        let byte = self.take::<1>(field)?[0];
        if byte < count {
            Ok(byte)
        } else {
            Err(bad(at, StateFault::BadByte { field, byte }))
        }
    }
    pub fn bool(&mut self, field: &'static str) -> Result<bool, GyroError> {
        Ok(self.index(field, 2)? == 1)
    }
    /// Every byte consumed.
    pub fn end(&self) -> Result<(), GyroError> {
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(bad(
                self.pos,
                StateFault::Trailing {
                    count: self.bytes.len() - self.pos,
                },
            ))
        }
    }
}
