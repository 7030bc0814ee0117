//! The random stream of one device: a PCG-64 generator derived from `(seed, index)` alone
//! by SplitMix64, so any device of a study can be recomputed by itself.

use rand_pcg::Pcg64;

/// One step of SplitMix64 (Steele, Lea and Flood 2014): the golden-ratio increment and the
/// finalizer of Stafford's "Mix13"; a bijection of `u64` with full avalanche.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of device `index` in a study seeded with `seed`: state and stream are the
/// four SplitMix64 outputs that follow `SplitMix64(seed) ⊕ index`.
pub fn device_rng(seed: u64, index: u64) -> Pcg64 {
    let mut x = splitmix64(seed) ^ index;
    let mut next = || {
        x = splitmix64(x);
        u128::from(x)
    };
    let state = (next() << 64) | next();
    let stream = (next() << 64) | next();
    Pcg64::new(state, stream)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn streams_depend_on_seed_and_index_only() {
        let first = |seed, i| device_rng(seed, i).next_u64();
        assert_eq!(first(7, 3), first(7, 3));
        let mut seen: Vec<u64> = (0..1000).map(|i| first(7, i)).collect();
        seen.extend((0..1000).map(|i| first(8, i)));
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 2000, "distinct first draws");
        // SplitMix64's published first output for state 0 (x + γ mixed).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
