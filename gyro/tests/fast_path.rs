//! The envelope fidelity's held-coefficient fast path (`closed_loop::fast`) against an
//! independent reference (the adaptive DOP853 at rtol 1e-12 on the same equations, with and
//! without noise), its step-pattern and save/restore determinism, where it must fall back
//! (acquisition, a rate step, a coefficient change, a temperature ramp), and its work
//! counters, pinned.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

mod support;

use gyro::closed_loop::FastStats;
use gyro::crosscheck::{Alignment, RateProfile, Scenario};
use gyro::{Fidelity, Gyro, GyroConfig, Input, Inputs, NoiseConfig, Outputs};

/// Largest deviation of the demodulated outputs relative to their full scale: the sense pair
/// against the scale factor (the current of 1 rad/s, the scale of the sense tolerances), the
/// drive amplitude against its calibrated value.
fn rel_diff(g: &Gyro, a: &[Outputs], b: &[Outputs]) -> f64 {
    let c = g.calibration();
    support::max_rel_diff(a, b, c.scale_factor.abs(), c.drive_amplitude)
}

fn all_noise(seed: u64) -> GyroConfig {
    GyroConfig {
        noise: NoiseConfig {
            enabled: true,
            seed,
            ..NoiseConfig::default()
        },
        ..GyroConfig::default()
    }
}

/// The adaptive reference of `g`'s configuration at rtol 1e-12.
fn reference(config: &GyroConfig, inputs: Inputs) -> Gyro {
    let mut r = Gyro::new(
        GyroConfig {
            rtol: 1e-12,
            ..config.clone()
        },
        inputs,
    )
    .unwrap();
    r.set_exponential_propagation(false);
    r
}

/// `steps` steps of `h` at the inputs as set, outputs after each.
fn run(g: &mut Gyro, h: f64, steps: usize) -> Vec<Outputs> {
    (0..steps)
        .map(|_| {
            g.advance(h).unwrap();
            g.outputs()
        })
        .collect()
}

/// The real-time scenario (1 ms steps, 10 deg/s 1 Hz sine, first-order hold) runs entirely
/// on the fast path, across seven rate buckets, and matches the adaptive reference. Each
/// accepted interval keeps its remainder bound within half a tolerance unit (rtol 1e-8 of
/// the scales), so 300 steps of a stable loop stay within 150 units (1.5e-6) if the errors
/// never cancelled; measured: 5e-12 (the exponential path: 1.4e-12).
#[test]
fn the_sine_scenario_is_fast_and_matches_the_adaptive_reference() {
    let s = Scenario {
        name: "realtime",
        alignment: Alignment::Auto,
        rate: RateProfile::Sine { dps: 10.0, hz: 1.0 },
    };
    let base = GyroConfig::default();
    let g = s.gyro(&base, Fidelity::Envelope).unwrap();
    let mut probe = g.clone();
    let (fast, _) = s.run(g.clone(), 1e-3, 0.3).unwrap();
    let r = reference(&base, *g.inputs());
    let (exact, _) = s.run(r, 1e-3, 0.3).unwrap();
    let d = rel_diff(&g, &exact, &fast);
    assert!(d < 1.5e-6, "{d:e}");
    assert!(d < 1e-10, "far above the measured 5e-12: {d:e}");
    // The counters of the same run.
    let h = 1e-3;
    for k in 0..300 {
        let t = k as f64 * h;
        let (r0, r1) = (s.rate.at(t), s.rate.at(t + h));
        probe.set_input(Input::Rate, r0).unwrap();
        probe
            .set_input_derivative(Input::Rate, (r1 - r0) / h)
            .unwrap();
        probe.advance(h).unwrap();
    }
    let st = probe.fast_stats();
    assert_eq!(
        st,
        FastStats {
            fast_steps: 300,
            fallbacks: 0,
            builds: 7,
            waits: 0,
        }
    );
    assert_eq!(probe.propagator_stats().exponential_steps, 0);
    assert_eq!(probe.stats().steps, 0);
}

/// With every noise source on (the 10 kHz grid: ten fast intervals a step) against the
/// adaptive reference with the same draws: within the same 0.5 unit per interval (1000
/// intervals: 5e-6); measured 1.0e-9 (the exponential path: 4.7e-10).
#[test]
fn with_all_noise_the_fast_path_matches_the_adaptive_reference() {
    let cfg = all_noise(3);
    let u = Inputs {
        rate: 0.35,
        ..Inputs::default()
    };
    let mut g = Gyro::new(cfg.clone(), u).unwrap();
    let mut r = reference(&cfg, u);
    let (a, b) = (run(&mut g, 1e-3, 100), run(&mut r, 1e-3, 100));
    let d = rel_diff(&g, &b, &a);
    assert!(d < 5e-6, "{d:e}");
    assert!(d < 1e-8, "far above the measured: {d:e}");
    assert_eq!(
        g.fast_stats(),
        FastStats {
            fast_steps: 1000,
            fallbacks: 0,
            builds: 1,
            waits: 0,
        }
    );
}

/// The outputs that come from the state alone, as bits.
fn state_bits(o: &Outputs) -> [u64; 6] {
    [
        o.rate_estimate.to_bits(),
        o.quadrature_estimate.to_bits(),
        o.i_drive_amplitude.to_bits(),
        o.i_sense_inphase.to_bits(),
        o.i_sense_quadrature.to_bits(),
        o.drive_frequency.to_bits(),
    ]
}

/// 20 ms with all noise on at a constant rate as 1 ms, 0.5 ms and 0.1 ms steps and as a
/// mixed pattern of grid multiples: the fast path's decisions and arithmetic depend only on
/// the state, the inputs and the grid interval, so the states agree bit for bit wherever the
/// patterns meet, and every pattern takes the same 200 fast intervals.
#[test]
fn every_step_pattern_over_the_grid_gives_the_same_bits() {
    let mixed: Vec<f64> = [1e-4, 4e-4, 5e-4, 1e-3, 2e-4, 8e-4]
        .iter()
        .cycle()
        .take(20)
        .copied()
        .collect();
    let patterns: [Vec<f64>; 4] = [vec![1e-3; 20], vec![5e-4; 40], vec![1e-4; 200], mixed];
    for rate in [0.0, 0.35] {
        let u = Inputs {
            rate,
            ..Inputs::default()
        };
        let mut series: Vec<Vec<(f64, [u64; 6])>> = Vec::new();
        for p in &patterns {
            let mut g = Gyro::new(all_noise(9), u).unwrap();
            let mut out = Vec::new();
            for &h in p {
                g.advance(h).unwrap();
                out.push((g.time(), state_bits(&g.outputs())));
            }
            let intervals = (g.time() / 1e-4).round() as u64;
            assert_eq!(g.fast_stats().fast_steps, intervals, "rate {rate}: {p:?}");
            assert_eq!(g.fast_stats().fallbacks, 0);
            series.push(out);
        }
        let mut compared = 0;
        for (t, bits) in &series[0] {
            for other in &series[1..] {
                if let Some((_, b)) = other.iter().find(|(to, _)| (to - t).abs() < 1e-9) {
                    assert_eq!(bits, b, "rate {rate}, t = {t}");
                    compared += 1;
                }
            }
        }
        assert!(compared >= 45, "{compared}");
    }
}

/// A saved state replays bit for bit on the fast path: the copy starts without the derived
/// operators and rebuilds the same ones.
#[test]
fn a_saved_state_replays_the_fast_path_bit_for_bit() {
    let mut g = Gyro::new(
        all_noise(4),
        Inputs {
            rate: 0.1,
            ..Inputs::default()
        },
    )
    .unwrap();
    for _ in 0..7 {
        g.advance(1e-3).unwrap();
    }
    let mut copy = Gyro::deserialize(&g.serialize()).unwrap();
    assert_eq!(copy.fast_stats(), FastStats::default());
    for k in 0..10 {
        g.advance(1e-3).unwrap();
        copy.advance(1e-3).unwrap();
        assert_eq!(g.outputs(), copy.outputs(), "step {k}");
    }
    assert_eq!(g.serialize(), copy.serialize());
    assert_eq!(copy.fast_stats().builds, 1);
    assert_eq!(copy.fast_stats().fast_steps, 100);
}

/// Acquisition from rest: the drive phasor is far from the locked reference, so every step
/// falls back (to the exponential path, which hands acquisition to the adaptive integrator).
#[test]
fn acquisition_falls_back() {
    let mut c = GyroConfig::default();
    c.electronics.start_locked = false;
    let mut g = Gyro::new(c, Inputs::default()).unwrap();
    run(&mut g, 1e-3, 5);
    assert_eq!(
        g.fast_stats(),
        FastStats {
            fast_steps: 0,
            fallbacks: 5,
            builds: 1,
            waits: 0,
        }
    );
    assert_eq!(g.propagator_stats().fallbacks, 5);
}

/// A 100 deg/s rate step on a locked gyro: the operator of the new rate is built (the
/// exponential path has none yet) and the bound declines while the sense transient and the
/// drive's Coriolis response are far from its reference; the exponential path, now with an
/// operator, takes the next 30 steps (the new key's run reaches the dwell of 32 eligible
/// intervals at the 32nd step), then the fast path takes over again, and the whole run
/// matches the adaptive reference.
#[test]
fn a_large_rate_step_falls_back_until_the_loop_settles() {
    let cfg = GyroConfig::default();
    let mut g = Gyro::new(cfg.clone(), Inputs::default()).unwrap();
    let mut r = reference(&cfg, Inputs::default());
    let mut a = run(&mut g, 1e-3, 5);
    let mut b = run(&mut r, 1e-3, 5);
    let before = g.fast_stats();
    assert_eq!(before.fast_steps, 5);
    let rate = 100f64.to_radians();
    g.set_input(Input::Rate, rate).unwrap();
    r.set_input(Input::Rate, rate).unwrap();
    a.extend(run(&mut g, 1e-3, 60));
    b.extend(run(&mut r, 1e-3, 60));
    let st = g.fast_stats();
    assert_eq!(st.builds, 2);
    assert!(st.fallbacks >= 1, "{st:?}");
    assert_eq!(st.waits, 30, "{st:?}");
    assert!(st.fast_steps > before.fast_steps + 10, "{st:?}");
    assert_eq!(st.fast_steps + st.fallbacks + st.waits, 65);
    let d = rel_diff(&g, &b, &a);
    assert!(d < 1e-8, "{d:e}");
}

/// A coefficient change: without `auto_align`, a new tuning gain is a new operator; while
/// the gain ramps (a derivative) the device matrices vary within the step and the fast path
/// does not apply at all (the adaptive integrator takes those steps).
#[test]
fn a_coefficient_change_builds_anew_and_a_ramp_is_not_fast() {
    let s = Scenario {
        name: "tuned",
        alignment: Alignment::AlignedTuned,
        rate: RateProfile::Constant(0.0),
    };
    let mut g = s.gyro(&GyroConfig::default(), Fidelity::Envelope).unwrap();
    run(&mut g, 1e-3, 3);
    assert_eq!(g.fast_stats().builds, 1);
    let k = g.inputs().tuning_gain;
    g.set_input(Input::TuningGain, k * (1.0 + 1e-3)).unwrap();
    run(&mut g, 1e-3, 3);
    assert_eq!(g.fast_stats().builds, 2);
    let held = g.fast_stats();
    let adaptive = g.stats().steps;
    g.set_input_derivative(Input::TuningGain, k * 0.1).unwrap();
    run(&mut g, 1e-3, 3);
    assert_eq!(g.fast_stats(), held);
    assert!(g.stats().steps > adaptive);
}

/// A temperature ramp varies the device matrices within the step: not the fast path.
#[test]
fn a_temperature_ramp_is_not_fast() {
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default()).unwrap();
    run(&mut g, 1e-3, 2);
    let held = g.fast_stats();
    g.set_input_derivative(Input::Temperature, 1.0).unwrap();
    run(&mut g, 1e-3, 3);
    assert_eq!(g.fast_stats(), held);
    // Held again at the new temperature: a new operator (the exponential path has none for
    // the step); the bound declines while the PLL follows the moved resonance (its time
    // constant 1/(2π · 50 Hz)), the exponential path (now with an operator) takes the steps
    // until the key has had 32 eligible intervals, then it is fast again.
    g.set_input_derivative(Input::Temperature, 0.0).unwrap();
    run(&mut g, 1e-3, 60);
    let st = g.fast_stats();
    assert_eq!(st.builds, held.builds + 1);
    assert!(st.fallbacks >= 1, "{st:?}");
    assert_eq!(st.waits, 32 - 1 - (st.fallbacks - held.fallbacks), "{st:?}");
    assert!(st.fast_steps > held.fast_steps + 10, "{st:?}");
}

/// A rate that sweeps through the rate buckets within milliseconds (crosscheck's 100 Hz,
/// 50 deg/s sine: up to 550 rad/s²) would build an operator every few steps: those steps take
/// the exponential path, and only the slow stretches at the sine's peaks are fast.
#[test]
fn a_fast_sweeping_rate_takes_the_exponential_path() {
    let s = Scenario {
        name: "sine_rate_100hz",
        alignment: Alignment::Auto,
        rate: RateProfile::Sine {
            dps: 50.0,
            hz: 100.0,
        },
    };
    let mut g = s.gyro(&GyroConfig::default(), Fidelity::Envelope).unwrap();
    let h = 1e-3;
    for k in 0..20 {
        let t = k as f64 * h;
        let (r0, r1) = (s.rate.at(t), s.rate.at(t + h));
        g.set_input(Input::Rate, r0).unwrap();
        g.set_input_derivative(Input::Rate, (r1 - r0) / h).unwrap();
        g.advance(h).unwrap();
    }
    let st = g.fast_stats();
    assert!(st.builds <= 2 && st.fast_steps <= 2, "{st:?}");
    assert!(g.propagator_stats().exponential_steps >= 18);
}

/// Switched off, the fast path is not tried and the exponential path runs as before.
#[test]
fn switched_off_it_is_the_exponential_path() {
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default()).unwrap();
    g.set_fast_propagation(false);
    run(&mut g, 1e-3, 4);
    assert_eq!(g.fast_stats(), FastStats::default());
    assert_eq!(g.propagator_stats().exponential_steps, 4);
}

/// The run of eligible intervals a key has had (which decides when the fast path takes over
/// from an exponential path holding an operator) is part of the saved state and does not
/// depend on the step pattern over the noise grid: after a rate step with all noise on, a
/// copy saved in the middle of the wait and the original stepped as 0.1 ms and as 1 ms steps
/// agree bit for bit, and take the same intervals on each path.
#[test]
fn the_wait_before_a_build_replays_and_ignores_the_step_pattern() {
    let start = |steps: &[f64]| {
        let mut g = Gyro::new(all_noise(6), Inputs::default()).unwrap();
        g.advance(1e-3).unwrap();
        g.set_input(Input::Rate, 60f64.to_radians()).unwrap();
        for &h in steps {
            g.advance(h).unwrap();
        }
        g
    };
    // 1.5 ms after the rate step: within the wait (dwell 32 intervals).
    let mut g = start(&[1e-3, 5e-4]);
    let mid = g.fast_stats();
    assert!(mid.waits > 0 && mid.builds == 2, "{mid:?}");
    let mut copy = Gyro::deserialize(&g.serialize()).unwrap();
    let mut fine = start(&[1e-4; 15]);
    for k in 0..20 {
        g.advance(1e-3).unwrap();
        copy.advance(1e-3).unwrap();
        for _ in 0..10 {
            fine.advance(1e-4).unwrap();
        }
        let b = state_bits(&g.outputs());
        assert_eq!(b, state_bits(&copy.outputs()), "copy, step {k}");
        assert_eq!(b, state_bits(&fine.outputs()), "0.1 ms steps, step {k}");
    }
    let (a, f) = (g.fast_stats(), fine.fast_stats());
    assert_eq!(
        (a.fast_steps, a.waits, a.fallbacks),
        (f.fast_steps, f.waits, f.fallbacks)
    );
    assert!(a.fast_steps > mid.fast_steps + 100, "{a:?}");
    assert_eq!(g.serialize(), copy.serialize());
}
