//! The envelope fidelity's exponential propagation against the adaptive integrator of the
//! same equations, its fallback, and its allocation-free stepping.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod support;

use gyro::crosscheck::{Alignment, RateProfile, Scenario, SCENARIOS};
use gyro::{Fidelity, Gyro, GyroConfig, Inputs, Outputs};

/// Largest deviation of the demodulated outputs relative to their full scale (as the
/// crosscheck measures), between two output sequences.
fn rel_diff(a: &[Outputs], b: &[Outputs]) -> f64 {
    let fs = a
        .iter()
        .map(|o| o.i_sense_inphase.hypot(o.i_sense_quadrature))
        .fold(f64::MIN_POSITIVE, f64::max);
    let fd = a
        .iter()
        .map(|o| o.i_drive_amplitude)
        .fold(f64::MIN_POSITIVE, f64::max);
    support::max_rel_diff(a, b, fs, fd)
}

/// Each crosscheck scenario, exponential (rtol 1e-8; with and without the held-coefficient
/// fast path, whose accepted intervals keep their remainder within half a tolerance unit)
/// against the adaptive DOP853 at
/// rtol 1e-12: each accepted substep keeps its whole nonlinear correction within the 1e-8
/// tolerance (the neglected part is smaller still), so over 20 steps of a stable system the
/// deviation is at most 20 × 1e-8 of the state scales (measured: ≤ 2.3e-9).
#[test]
fn exponential_matches_the_adaptive_integrator_on_every_scenario() {
    let base = GyroConfig::default();
    let tight = GyroConfig {
        rtol: 1e-12,
        ..GyroConfig::default()
    };
    for (s, fast) in SCENARIOS.iter().flat_map(|s| [(s, false), (s, true)]) {
        let mut g = s.gyro(&base, Fidelity::Envelope).unwrap();
        g.set_fast_propagation(fast);
        let (exp, _) = s.run(g.clone(), 2.5e-4, 5e-3).unwrap();
        let mut r = s.gyro(&tight, Fidelity::Envelope).unwrap();
        r.set_exponential_propagation(false);
        let (reference, _) = s.run(r, 2.5e-4, 5e-3).unwrap();
        let d = rel_diff(&reference, &exp);
        // 20 steps, each with a weighted error ≤ 1 in the 1e-8 tolerance: ≤ 2e-7 of the
        // state scales (full scale of the outputs), if errors never cancel.
        assert!(d < 2e-7, "{} (fast path {fast}): {d:e}", s.name);
    }
}

/// The real-time scenario (1 ms step, 10 deg/s 1 Hz sine) over 0.2 s runs entirely on
/// exponential steps with one operator, and matches the adaptive reference (the exponential
/// path itself: the held-coefficient fast path, tested in `fast_path.rs`, is off).
#[test]
fn realtime_scenario_is_exponential_and_accurate() {
    let s = Scenario {
        name: "realtime",
        alignment: Alignment::Auto,
        rate: RateProfile::Sine { dps: 10.0, hz: 1.0 },
    };
    let mut g = s.gyro(&GyroConfig::default(), Fidelity::Envelope).unwrap();
    g.set_fast_propagation(false);
    let mut probe = g.clone();
    let (exp, _) = s.run(g, 1e-3, 0.2).unwrap();
    let mut r = s
        .gyro(
            &GyroConfig {
                rtol: 1e-12,
                ..GyroConfig::default()
            },
            Fidelity::Envelope,
        )
        .unwrap();
    r.set_exponential_propagation(false);
    let (reference, _) = s.run(r, 1e-3, 0.2).unwrap();
    let d = rel_diff(&reference, &exp);
    // The rate estimate itself is 1.6e-9 A full scale; 1e-6 relative is 1e-4 deg/s.
    assert!(d < 1e-6, "{d:e}");
    for _ in 0..50 {
        probe.advance(1e-3).unwrap();
    }
    let st = probe.propagator_stats();
    assert_eq!(st.exponential_steps, 50);
    assert_eq!(st.fallbacks, 0);
    assert_eq!(st.refreshes, 1);
}

/// Acquisition from rest is not locked: the adaptive integrator takes over.
#[test]
fn acquisition_falls_back_to_the_adaptive_integrator() {
    let mut c = GyroConfig::default();
    c.electronics.start_locked = false;
    let mut g = Gyro::new(c, Inputs::default()).unwrap();
    g.advance(5e-3).unwrap();
    let st = g.propagator_stats();
    assert_eq!(st.exponential_steps, 0);
    assert_eq!(st.fallbacks, 5);
}

/// `advance` allocates nothing in the envelope fidelity: not the first step (operator
/// refresh), not the steady steps, not a step size change, not the adaptive fallback.
#[test]
fn envelope_advance_allocates_nothing() {
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default()).unwrap();
    let mut u = *g.inputs();
    let before = alloc_count::count();
    for k in 0..20 {
        u.rate = 0.01 * k as f64;
        g.set_inputs(u).unwrap();
        g.advance(if k < 10 { 1e-3 } else { 2.5e-4 }).unwrap();
        std::hint::black_box(g.outputs());
    }
    g.set_exponential_propagation(false);
    g.advance(1e-3).unwrap();
    assert_eq!(alloc_count::count() - before, 0);
    // The counter counts: a Vec allocates.
    let v = std::hint::black_box(vec![1.0; 3]);
    assert!(alloc_count::count() > before && v.len() == 3);
}

/// Nor with every noise source on: not the fast path's first operator builds (a rate that
/// moves through several buckets), not its steady intervals on the 10 kHz grid, not steps
/// that split grid intervals (the exponential path), not the noise bank's draws and its
/// rollback copy.
#[test]
fn noisy_envelope_advance_allocates_nothing() {
    let cfg = GyroConfig {
        noise: gyro::NoiseConfig {
            enabled: true,
            ..gyro::NoiseConfig::default()
        },
        ..GyroConfig::default()
    };
    let mut g = Gyro::new(cfg, Inputs::default()).unwrap();
    let mut u = *g.inputs();
    let before = alloc_count::count();
    for k in 0..30 {
        u.rate = 0.02 * k as f64;
        g.set_inputs(u).unwrap();
        g.advance([1e-3, 5e-4, 2.5e-4][k % 3]).unwrap();
        std::hint::black_box(g.outputs());
    }
    assert_eq!(alloc_count::count() - before, 0);
    let st = g.fast_stats();
    assert!(st.builds >= 10 && st.fast_steps > 100, "{st:?}");
}
