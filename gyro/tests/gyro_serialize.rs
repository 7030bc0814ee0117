//! `Gyro::serialize` / `Gyro::deserialize`: bit-identical continuation in both fidelities,
//! and typed errors (never a panic) for foreign, truncated, corrupt or other-version bytes.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::{Fidelity, Gyro, GyroConfig, GyroError, Inputs};

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Replace the trailing checksum so that only the intended change is tested.
fn reseal(b: &mut [u8]) {
    let n = b.len() - 8;
    let c = fnv1a(&b[..n]);
    b[n..].copy_from_slice(&c.to_le_bytes());
}

/// A gyro that has run a little with a rate ramp (exponential operator, integrator memory,
/// input derivatives and phase anchor all non-trivial).
fn running(fidelity: Fidelity) -> Gyro {
    let mut g = Gyro::new(
        GyroConfig {
            fidelity,
            ..GyroConfig::default()
        },
        Inputs {
            rate: 0.2,
            ..Inputs::default()
        },
    )
    .unwrap();
    let mut d = *g.input_derivatives();
    d.rate = 50.0;
    g.set_input_derivatives(d).unwrap();
    let h = match fidelity {
        Fidelity::Envelope => 1e-3,
        Fidelity::Carrier => 2e-5,
    };
    for _ in 0..3 {
        g.advance(h).unwrap();
    }
    g
}

#[test]
fn a_deserialized_gyro_continues_bit_for_bit() {
    for f in [Fidelity::Envelope, Fidelity::Carrier] {
        let mut g = running(f);
        let bytes = g.serialize();
        let mut copy = Gyro::deserialize(&bytes).unwrap();
        assert_eq!(copy.serialize(), bytes, "{f:?}: round trip");
        let h = match f {
            Fidelity::Envelope => 7e-4, // a new substep size: the operator is recomputed
            Fidelity::Carrier => 1e-5,
        };
        for k in 0..4 {
            if k == 2 {
                let mut u = *g.inputs();
                u.rate = -0.4;
                g.set_inputs(u).unwrap();
                copy.set_inputs(u).unwrap();
            }
            g.advance(h).unwrap();
            copy.advance(h).unwrap();
            assert_eq!(g.outputs(), copy.outputs(), "{f:?} step {k}");
            assert_eq!(g.time().to_bits(), copy.time().to_bits());
        }
        // Everything saved, including the propagator and integrator memory, agrees.
        assert_eq!(g.serialize(), copy.serialize(), "{f:?}");
        assert_eq!(g.propagator_stats(), copy.propagator_stats());
    }
}

fn is_bad_state(r: Result<Gyro, GyroError>) -> bool {
    matches!(r, Err(GyroError::BadState { .. }))
}

#[test]
fn truncated_and_foreign_buffers_are_typed_errors() {
    let bytes = running(Fidelity::Envelope).serialize();
    for n in 0..bytes.len() {
        assert!(is_bad_state(Gyro::deserialize(&bytes[..n])), "prefix {n}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(is_bad_state(Gyro::deserialize(&longer)));
    assert!(is_bad_state(Gyro::deserialize(b"")));
    assert!(is_bad_state(Gyro::deserialize(&[0u8; 64])));
    let foreign: Vec<u8> = (0..bytes.len()).map(|i| (i * 31 % 251) as u8).collect();
    assert!(is_bad_state(Gyro::deserialize(&foreign)));
}

#[test]
fn bit_flips_are_detected() {
    let bytes = running(Fidelity::Carrier).serialize();
    // Every bit of the header and the checksum, and a seeded sample of the payload.
    let n = bytes.len();
    let mut positions: Vec<usize> = (0..20 * 8).chain((n - 8) * 8..n * 8).collect();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15; // xorshift64, fixed seed
    for _ in 0..1500 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        positions.push((x % (n as u64 * 8)) as usize);
    }
    for bit in positions {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        assert!(is_bad_state(Gyro::deserialize(&b)), "bit {bit}");
    }
}

#[test]
fn wrong_version_and_invalid_values_are_rejected() {
    let bytes = running(Fidelity::Envelope).serialize();
    // Versions 3, 4 and 5 (before the tuning-gain grid, the fast path's run of eligible
    // intervals, the second wave's device, servo and step means) and a future version 7.
    for version in [3u32, 4, 5, 7] {
        let mut other = bytes.clone();
        other[8..12].copy_from_slice(&version.to_le_bytes());
        reseal(&mut other);
        let e = Gyro::deserialize(&other).unwrap_err().to_string();
        assert!(e.contains(&format!("version {version}")), "{e}");
    }
    // A NaN in the state vector, correctly sealed: refused, naming the field.
    // Layout: header 20, device 21×8, electronics 3×8 + 2 + 3×8, fidelity 1, rtol 8,
    // noise configuration 1 + 8 + 1 + 4×8, servo configuration 1 + 3×8, calibration 10×8
    // (servo off: no servo constants), inputs 6×8, derivatives 6×8, time 8, anchor 8, step
    // means 2×8, servo state 3×8, then the state.
    let state_at = 20 + 168 + 24 + 2 + 24 + 1 + 8 + 42 + 25 + 80 + 48 + 48 + 8 + 8 + 16 + 24;
    let mut nan = bytes.clone();
    nan[state_at..state_at + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
    reseal(&mut nan);
    let e = Gyro::deserialize(&nan).unwrap_err().to_string();
    assert!(e.contains("state"), "{e}");
    // An out-of-range input (rate, the first input), sealed: the input's own error.
    let rate_at = 20 + 168 + 24 + 2 + 24 + 1 + 8 + 42 + 25 + 80;
    let mut fast = bytes.clone();
    fast[rate_at..rate_at + 8].copy_from_slice(&1e9f64.to_bits().to_le_bytes());
    reseal(&mut fast);
    let e = Gyro::deserialize(&fast).unwrap_err().to_string();
    assert!(e.contains("rate"), "{e}");
    // A bool that is not 0 or 1 (start_locked), sealed.
    let mut b = bytes.clone();
    b[20 + 168 + 24] = 7;
    reseal(&mut b);
    assert!(is_bad_state(Gyro::deserialize(&b)));
}
