//! The container of a serialized FMU state, as the FMU layer's docs give it (written
//! here independently of that layer, to forge buffers in the tests and the fuzzer):
//! `magic(8) | format(4) | guid length(4) | guid | model version(4) | payload length(8) |
//! checksum(8) | payload`, the checksum FNV-1a 64 over everything but itself; the
//! payload starts with the FMI clock `state(1) | time(8) | ...`.

/// FNV-1a 64.
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Offsets into a serialized state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Where the checksum is.
    pub checksum_at: usize,
    /// Where the payload starts (its first byte is the FMI state, the next eight the time).
    pub payload_at: usize,
}

/// The offsets of `buf`, if its header is long enough to hold them.
pub fn layout(buf: &[u8]) -> Option<Layout> {
    let glen = u32::from_le_bytes(buf.get(12..16)?.try_into().ok()?) as usize;
    let checksum_at = 16 + glen + 4 + 8;
    let payload_at = checksum_at + 8;
    (buf.len() >= payload_at).then_some(Layout {
        checksum_at,
        payload_at,
    })
}

/// Recompute the checksum after a change, as a forger would (a buffer too short to have
/// a checksum is left as it is).
pub fn reseal(buf: &mut [u8]) {
    let Some(l) = layout(buf) else {
        return;
    };
    let mut all = buf[..l.checksum_at].to_vec();
    all.extend_from_slice(&buf[l.payload_at..]);
    let sum = fnv1a_64(&all);
    buf[l.checksum_at..l.payload_at].copy_from_slice(&sum.to_le_bytes());
}
