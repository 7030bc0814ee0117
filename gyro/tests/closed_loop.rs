//! The closed-loop gyroscope: its figures on the default device, and the two fidelities
//! against each other.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::analysis::{Conditions, OperatingPoint};
use gyro::crosscheck::SCENARIOS;
use gyro::params::T_REF;
use gyro::{
    calibrate, DeviceParams, Fidelity, Gyro, GyroConfig, Gyroscope, Inputs, Outputs, Setting,
};
use std::f64::consts::{PI, TAU};

const DPS: f64 = PI / 180.0;

fn config(fidelity: Fidelity) -> GyroConfig {
    GyroConfig {
        fidelity,
        ..Default::default()
    }
}

/// The zero-rate output `(rate, quadrature)` estimates of the frequency-domain operating
/// point of a gyro's setting (rad/s): the feedthrough's share of the default device.
fn predicted_zro(g: &Gyro) -> (f64, f64) {
    let model = Gyroscope::new(g.config().device)
        .unwrap()
        .model(T_REF)
        .unwrap();
    let cal = calibrate(&model).unwrap();
    let op = OperatingPoint::new(&model, g.calibration().setting, &cal).unwrap();
    let cond = Conditions::default();
    let (zi, zq) = op.zero_rate_output(&cond);
    let sf = g.calibration().scale_factor;
    (zi / sf, zq / sf)
}

fn best_setting() -> Setting {
    let model = Gyroscope::new(DeviceParams::default())
        .unwrap()
        .model(T_REF)
        .unwrap();
    calibrate(&model).unwrap().setting
}

/// Run a closed loop with `h`-spaced communication points, the rate given per point with
/// its slope (linear interpolation within the step), and collect the outputs.
fn run(mut g: Gyro, h: f64, steps: usize, rate: impl Fn(f64) -> f64) -> Vec<(f64, Outputs)> {
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = g.time();
        let mut u = *g.inputs();
        u.rate = rate(t);
        g.set_inputs(u).unwrap();
        let mut d = Inputs {
            rate: (rate(t + h) - rate(t)) / h,
            ..Inputs::ZERO
        };
        d.rate = if d.rate.is_finite() { d.rate } else { 0.0 };
        g.set_input_derivatives(d).unwrap();
        g.advance(h).unwrap();
        out.push((g.time(), g.outputs()));
    }
    out
}

// ---------------------------------------------------------------- fidelities agree

/// Scenario `k` of the library's cross-validation list in both fidelities, 3 ms on a
/// 0.1 ms grid: the demodulated outputs agree within 1e-3 of full scale.
fn check_scenario(k: usize) {
    let s = SCENARIOS[k];
    let r = s.compare(&GyroConfig::default(), 1e-4, 3e-3).unwrap();
    assert!(
        r.max_rel_diff < 1e-3,
        "{}: relative difference {:e}",
        s.name,
        r.max_rel_diff
    );
    // The PLL frequency agrees to a small fraction of its 50 Hz bandwidth.
    assert!(
        r.max_frequency_diff_hz < 0.05,
        "{}: {} Hz",
        s.name,
        r.max_frequency_diff_hz
    );
}

#[test]
fn fidelities_agree_mode_matched_rate_step() {
    check_scenario(0);
}

#[test]
fn fidelities_agree_107ppm_split_untuned() {
    check_scenario(1);
}

#[test]
fn fidelities_agree_misaligned_with_quadrature() {
    check_scenario(2);
}

#[test]
fn fidelities_agree_tuned_and_aligned() {
    check_scenario(3);
}

#[test]
fn fidelities_agree_100hz_sinusoidal_rate() {
    check_scenario(4);
}

// ---------------------------------------------------------------- closed-loop figures

#[test]
fn starts_locked_at_the_operating_point() {
    let g = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    let o = g.outputs();
    assert!(o.pll_locked);
    let cal = g.calibration();
    assert!((o.drive_frequency - cal.omega_lock / TAU).abs() < 1e-6);
    // Mode matched: split below 1 ppm of f0.
    assert!(o.frequency_split < 1e-6 * 3.15e6, "{}", o.frequency_split);
    // The zero-rate output is the one the frequency domain predicts: its in-phase part is
    // the bias the interface trims at initialization, its quadrature part stays.
    let (zi, zq) = predicted_zro(&g);
    assert!((g.calibration().bias_current / g.calibration().scale_factor - zi).abs() < 1e-12);
    assert!(o.rate_estimate.abs() < 1e-9 && (o.quadrature_estimate - zq).abs() < 1e-9);
    // Scale factor at the matched point: the closed form with the sense mode's Q.
    let sf = cal.scale_factor;
    let closed = gyro::analysis::scale_factor_closed_form(
        &Gyroscope::new(DeviceParams::default()).unwrap(),
        &Conditions::default(),
    );
    assert!((sf / closed - 1.0).abs() < 1e-3, "{sf} vs {closed}");
}

#[test]
fn rate_step_time_constant_is_2q_over_w0() {
    let h = 2e-5;
    let omega = 100.0 * DPS;
    let g = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    let zro = g.outputs().rate_estimate;
    let out = run(g, h, 500, |t| if t > 0.0 { omega } else { 0.0 });
    // The sense mode's time constant 2 Q_s / ω.
    let q_s = DeviceParams::default().derived(T_REF).q_modes[1];
    let tau0 = 2.0 * q_s / (TAU * 3.15e6);
    // The tail 1 − y/y∞ ∝ exp(−t/τ) once the filter (poles at ω_f/√2 = 4443 /s, 2.8× faster)
    // has settled; least-squares slope of its logarithm over 3τ…6τ.
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (t, o) in &out {
        if *t >= 3.0 * tau0 && *t <= 6.0 * tau0 {
            let e = (1.0 - (o.rate_estimate - zro) / omega).ln();
            sx += t;
            sy += e;
            sxx += t * t;
            sxy += t * e;
            n += 1.0;
        }
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let tau = -1.0 / slope;
    assert!((tau / tau0 - 1.0).abs() < 0.03, "tau {tau} vs {tau0}");
    assert!((tau0 - 0.627e-3).abs() < 1e-6, "{tau0}");
}

/// Gain of the rate estimate for a sinusoidal rate at `f` (Hz), by a DFT over whole periods
/// after 8 τ of settling.
fn rate_gain(f: f64) -> f64 {
    let h = 2e-5;
    let w = TAU * f;
    let omega = 10.0 * DPS;
    let periods = (f * 4e-3).ceil().max(2.0);
    let settle = 8.0 * 0.637e-3;
    let span = settle + periods / f;
    let g = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    let out = run(g, h, (span / h).ceil() as usize, |t| omega * (w * t).sin());
    let (mut re, mut im, mut n) = (0.0, 0.0, 0.0);
    for (t, o) in &out {
        if *t > span - periods / f + 0.5 * h {
            re += o.rate_estimate * (w * t).sin();
            im += o.rate_estimate * (w * t).cos();
            n += 1.0;
        }
    }
    2.0 * re.hypot(im) / n / omega
}

#[test]
fn closed_loop_rate_bandwidth_is_250_hz() {
    // Bisection on the −3 dB point of the simulated gain; the 2nd-order 1 kHz filter takes
    // ~0.2 % off the gain at 250 Hz.
    let target = std::f64::consts::FRAC_1_SQRT_2;
    let (mut lo, mut hi) = (150.0, 400.0);
    assert!(rate_gain(lo) > target && rate_gain(hi) < target);
    for _ in 0..7 {
        let mid = 0.5 * (lo + hi);
        if rate_gain(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let bw = 0.5 * (lo + hi);
    assert!((bw / 250.0 - 1.0).abs() < 0.03, "bandwidth {bw} Hz");
}

#[test]
fn rate_estimate_is_linear_from_1_to_1000_dps() {
    for dps in [1.0, 10.0, 100.0, 300.0, 1000.0] {
        // Calibrated at zero rate, then the rate applied as a step.
        let mut g = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
        let zro = g.outputs().rate_estimate;
        g.set_inputs(Inputs {
            rate: dps * DPS,
            ..Inputs::default()
        })
        .unwrap();
        g.advance(15.0 * 0.637e-3).unwrap();
        let est = (g.outputs().rate_estimate - zro) / DPS;
        assert!((est / dps - 1.0).abs() < 5e-3, "{dps} deg/s read {est}");
    }
}

#[test]
fn quadrature_estimate_zero_when_aligned_and_as_predicted_when_not() {
    // Aligned with exact coefficients: only the feedthrough's quadrature (module docs of
    // `device`), as predicted.
    let mut exact = config(Fidelity::Envelope);
    exact.electronics.alpha_resolution = 0.0;
    let g = Gyro::new(exact, Inputs::default()).unwrap();
    let zq = predicted_zro(&g).1;
    assert!((g.outputs().quadrature_estimate - zq).abs() < 1e-9 * zq.abs().max(1.0));
    let c_fs = g.config().device.feedthrough_sense;
    let expect = TAU * g.outputs().drive_frequency * c_fs * 0.09 / g.calibration().scale_factor;
    assert!((zq / expect - 1.0).abs() < 0.02, "{zq} vs {expect}");
    // Misaligned (α = 1, no tuning): the steady quadrature equals the frequency-domain
    // zero-rate output over the scale factor.
    let mut c = config(Fidelity::Envelope);
    c.electronics.auto_align = false;
    let mut g = Gyro::new(c, Inputs::default()).unwrap();
    g.advance(20e-3).unwrap();
    let model = Gyroscope::new(DeviceParams::default())
        .unwrap()
        .model(T_REF)
        .unwrap();
    let cal = calibrate(&model).unwrap();
    let op = OperatingPoint::new(&model, Setting::FABRICATED, &cal).unwrap();
    let cond = Conditions::default();
    let (zi, zq) = op.zero_rate_output(&cond);
    let sf = op.scale_factor(&cond).unwrap();
    let o = g.outputs();
    assert!(
        ((o.quadrature_estimate - zq / sf) / (zq / sf)).abs() < 1e-4,
        "{} vs {}",
        o.quadrature_estimate,
        zq / sf
    );
    // The in-phase part is trimmed at initialization (the bias calibration at the setting
    // in use), as predicted.
    let trimmed = g.calibration().bias_current;
    assert!((trimmed - zi).abs() < 1e-4 * zq.abs(), "{trimmed} vs {zi}");
    assert!(o.rate_estimate.abs() < 1e-4 * (zq / sf).abs());
    assert!(o.quadrature_estimate.abs() > 10.0 * DPS);
}

#[test]
fn tuning_moves_the_locked_drive_frequency_as_the_stiffness_predicts() {
    let s = best_setting();
    let m = DeviceParams::default().effective_mass;
    let model = Gyroscope::new(DeviceParams::default())
        .unwrap()
        .model(T_REF)
        .unwrap();
    let w1 = solver::modal::Modes::new(model.mass(), model.stiffness())
        .unwrap()
        .omega()
        .unwrap()[0];
    for gain in [-2e-4, -1e-4, 0.0, 1e-4] {
        let mut c = config(Fidelity::Envelope);
        c.electronics.auto_align = false;
        let u = Inputs {
            alpha_in: s.alpha_in,
            alpha_out: s.alpha_out,
            tuning_gain: 0.0,
            ..Default::default()
        };
        // Start untuned and switch the gain on: the PLL must follow.
        let mut g = Gyro::new(c, u).unwrap();
        g.set_inputs(Inputs {
            tuning_gain: gain,
            ..u
        })
        .unwrap();
        g.advance(60e-3).unwrap();
        let o = g.outputs();
        assert!(o.pll_locked);
        // Positive g softens: ω_d² = ω₁² − g_eff k_ref / m, with the gain that acts
        // through the pickoff feedthrough.
        let ge = model.effective_tuning_gain(gain);
        let expect = (w1 * w1 - ge * model.k_ref() / m).sqrt() / TAU;
        // The PLL locks where the pickoff current, feedthrough included, is in phase with
        // the drive: the frequency-domain resonance, which the feedthrough's
        // ω C_fp V_d / (V_d / R_m) ≈ 2e-4 rad of phase moves by ≈ f/(2Q) · 2e-4 ≈ 0.05 Hz
        // from the natural frequency.
        // The setting in use: the coefficients and the gain on their grids.
        let setting = g.applied();
        let cal = calibrate(&model).unwrap();
        let op = OperatingPoint::new(&model, setting, &cal).unwrap();
        let lock = op.omega_drive / TAU;
        assert!(
            (o.drive_frequency - lock).abs() < 2e-3,
            "g={gain}: {} vs {lock}",
            o.drive_frequency
        );
        assert!((lock - expect).abs() < 0.08, "g={gain}: {lock} vs {expect}");
    }
}

#[test]
fn acquires_lock_from_rest() {
    let mut c = config(Fidelity::Envelope);
    c.electronics.start_locked = false;
    let mut g = Gyro::new(c, Inputs::default()).unwrap();
    assert!(!g.outputs().pll_locked);
    g.advance(0.1).unwrap();
    let o = g.outputs();
    assert!(o.pll_locked);
    assert!((o.drive_frequency - g.calibration().omega_lock / TAU).abs() < 0.01);
    assert!((o.i_drive_amplitude / g.calibration().drive_amplitude - 1.0).abs() < 1e-4);
}

// ---------------------------------------------------------------- robustness

#[test]
fn bad_inputs_are_typed_errors_and_leave_the_state() {
    let mut g = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    g.advance(1e-3).unwrap();
    let before = g.clone();
    for (name, u) in [
        (
            "rate",
            Inputs {
                rate: f64::NAN,
                ..Inputs::default()
            },
        ),
        (
            "alpha_in",
            Inputs {
                alpha_in: f64::INFINITY,
                ..Inputs::default()
            },
        ),
        (
            "tuning_gain",
            Inputs {
                tuning_gain: 2.0,
                ..Inputs::default()
            },
        ),
        (
            "temperature",
            Inputs {
                temperature: -5.0,
                ..Inputs::default()
            },
        ),
        (
            "drive_voltage",
            Inputs {
                drive_voltage: f64::NAN,
                ..Inputs::default()
            },
        ),
    ] {
        let e = g.set_inputs(u).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(g.advance(h).is_err());
    }
    // A derivative that would leave the range within the step is refused before stepping.
    let mut d = *g.input_derivatives();
    d.temperature = -1e6;
    g.set_input_derivatives(d).unwrap();
    assert!(g
        .advance(1e-3)
        .unwrap_err()
        .to_string()
        .contains("temperature"));
    assert_eq!(g.outputs(), before.outputs());
    assert_eq!(g.time(), before.time());
    assert!(Gyro::new(
        config(Fidelity::Envelope),
        Inputs {
            drive_voltage: 0.0,
            ..Inputs::default()
        }
    )
    .is_err());
}

#[test]
fn a_copy_continues_bit_for_bit() {
    for f in [Fidelity::Envelope, Fidelity::Carrier] {
        let mut g = Gyro::new(
            config(f),
            Inputs {
                rate: 0.3,
                ..Inputs::default()
            },
        )
        .unwrap();
        g.advance(2e-4).unwrap();
        let mut copy = g.clone();
        for _ in 0..3 {
            g.advance(1e-4).unwrap();
            copy.advance(1e-4).unwrap();
        }
        assert_eq!(g.outputs(), copy.outputs());
    }
}

#[test]
fn interpolated_inputs_match_finely_held_inputs() {
    // A rate ramp over 2 ms: one step with the derivative against 200 held sub-steps.
    let ramp = 400.0 * DPS / 2e-3;
    let mut a = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    let mut d = *a.input_derivatives();
    d.rate = ramp;
    a.set_input_derivatives(d).unwrap();
    a.advance(2e-3).unwrap();
    let mut b = Gyro::new(config(Fidelity::Envelope), Inputs::default()).unwrap();
    let n = 200;
    for k in 0..n {
        let mut u = *b.inputs();
        u.rate = ramp * (k as f64 + 0.5) * 2e-3 / n as f64;
        b.set_inputs(u).unwrap();
        b.advance(2e-3 / n as f64).unwrap();
    }
    let (ea, eb) = (a.outputs().rate_estimate, b.outputs().rate_estimate);
    // Midpoint-held steps of 10 µs: O((ramp h)²)-free, error ~ filtering of the 10 µs stairs.
    assert!((ea - eb).abs() < 1e-4 * ea.abs(), "{ea} vs {eb}");
    assert!((a.inputs().rate - 400.0 * DPS).abs() < 1e-9);
}
