//! The device figures of DESIGN.md section 6 on the default device, and the physics behind
//! them, each against a closed form or an independent computation.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::analysis::{
    analyze, in_phase_error_closed_form, scale_factor_closed_form, sweep, zro_curve, Conditions,
    OperatingPoint, NA_PER_DPS,
};
use gyro::calibrate::{calibrate, calibrate_quantized};
use gyro::params::T_REF;
use gyro::{DeviceParams, Gyroscope, Setting};
use solver::modal::Modes;
use std::f64::consts::PI;

fn default_gyro() -> Gyroscope {
    Gyroscope::new(DeviceParams::default()).unwrap()
}

/// The paper's ideal simulated device (equal Q, no temperature curves but the mean TCF, no
/// port couplings): the closed forms of one mechanism at a time hold on it to rounding.
fn ideal_gyro() -> Gyroscope {
    Gyroscope::new(DeviceParams::ideal()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn ideal_device_reproduces_the_paper_figures_to_rounding() {
    let g = ideal_gyro();
    let c = Conditions::default();
    let f = analyze(&g, &c).unwrap();
    // Closed form 2 A_g Q V_d (η_s/η_d)/(ω₀ R_m) = 1.62 nA/(deg/s); the simulated value
    // differs only by the second-order effect of the drive on itself (≪ 1e-6).
    let closed = scale_factor_closed_form(&g, &c) * NA_PER_DPS;
    assert!((closed - 1.62).abs() < 0.005, "closed form {closed}");
    assert!(
        rel(f.scale_factor_na_per_dps, closed) < 1e-6,
        "{}",
        f.scale_factor_na_per_dps
    );
    assert!(rel(f.scale_factor_na_per_dps, 1.62) < 0.02);
    // f/2Q and f/Q of the sense and drive modes (c_i = m ω_i/Q: equal Q, so the damping
    // follows each mode's frequency, ±53.5 ppm from f₀); the mode-matched pair behaves as
    // one mode to the accuracy of the bisection (relative 1e-8).
    let fs = f.eigenfrequencies_hz[1];
    assert!(
        rel(f.bandwidth_hz, 250.0) < 0.03 && rel(f.bandwidth_hz, fs / (2.0 * 6300.0)) < 1e-6,
        "{}",
        f.bandwidth_hz
    );
    assert!(
        rel(f.mechanical_bandwidth_hz, f.eigenfrequencies_hz[0] / 6300.0) < 1e-6,
        "{}",
        f.mechanical_bandwidth_hz
    );
    assert!(
        rel(f.motional_resistance_ohm, 1082.0) < 1e-9,
        "{}",
        f.motional_resistance_ohm
    );
    assert!(rel(f.tcf_ppm_per_k, -12.0) < 1e-9, "{}", f.tcf_ppm_per_k);
    assert!(rel(f.split_ppm, 107.0) < 1e-9);
    assert!((f.eigen_axis_deg - 10.0).abs() < 1e-9);
    assert!(f.split_after_tuning_ppm < 1.0);
    assert!(
        f.quadrature_reduction_db >= 35.0,
        "{}",
        f.quadrature_reduction_db
    );
    // Proportional damping (the default): no in-phase error beyond rounding.
    assert!(f.in_phase_error_dps.abs() < 1e-6);
    // Mismatched by 107 ppm = 337 Hz, 1.35 rate bandwidths: the fabricated scale factor is
    // well below the matched one.
    assert!(f.scale_factor_fabricated_na_per_dps < 0.5 * f.scale_factor_na_per_dps);
    let w = [
        2.0 * PI * f.eigenfrequencies_hz[0],
        2.0 * PI * f.eigenfrequencies_hz[1],
    ];
    // Eq. 5: ω₁,₂ = ω₀ sqrt(1 ∓ ρ).
    let s: f64 = 107e-6;
    let rho = s * (1.0 - 0.25 * s * s).sqrt();
    let w0 = 2.0 * PI * 3.15e6;
    assert!(rel(w[0], w0 * (1.0 - rho).sqrt()) < 1e-14);
    assert!(rel(w[1], w0 * (1.0 + rho).sqrt()) < 1e-14);
}

/// The default device (Fig. 6's Q difference, the stated feedthrough) within the bands of
/// DESIGN.md section 6, each against the closed form of its mechanism.
#[test]
fn default_device_reproduces_the_paper_figures() {
    let g = default_gyro();
    let c = Conditions::default();
    let f = analyze(&g, &c).unwrap();
    let p = g.params();
    let d = p.derived(T_REF);
    // The sense mode's Q sets the scale factor: 2 A_g Q_s V_d (η_s/η_d)/(ω_s R_m); the
    // tuning loop's return through C_fp scales drive and readout by 1/(1 − ε) each
    // (|ε| ≈ 3e-4), the feedthrough adds nothing in phase to first order.
    let closed = scale_factor_closed_form(&g, &c) * NA_PER_DPS;
    assert!(
        rel(f.scale_factor_na_per_dps, closed) < 2e-3,
        "{} vs {closed}",
        f.scale_factor_na_per_dps
    );
    assert!(
        rel(f.scale_factor_na_per_dps, 1.62) < 0.02,
        "{}",
        f.scale_factor_na_per_dps
    );
    // Bandwidths: f/2Q_s and f/Q_d.
    let bw = 3.15e6 / (2.0 * d.q_modes[1]);
    assert!(
        rel(f.bandwidth_hz, bw) < 2e-3 && rel(f.bandwidth_hz, 250.0) < 0.03,
        "{}",
        f.bandwidth_hz
    );
    let mbw = 3.15e6 / d.q_modes[0];
    assert!(
        rel(f.mechanical_bandwidth_hz, mbw) < 2e-3,
        "{}",
        f.mechanical_bandwidth_hz
    );
    assert!(rel(f.mechanical_bandwidth_hz, 500.0) < 0.03);
    // R_m read through the closed tuning loop: (1 − ε)² of the parameter.
    assert!(
        rel(f.motional_resistance_ohm, 1082.0) < 2e-3,
        "{}",
        f.motional_resistance_ohm
    );
    assert!(rel(f.tcf_ppm_per_k, -12.0) < 1e-3, "{}", f.tcf_ppm_per_k);
    // The feedthrough's zero-rate output is in quadrature: ω C_fs V_d over the scale factor.
    let zq = 2.0 * PI * 3.15e6 * p.feedthrough_sense * c.drive_voltage
        / (f.scale_factor_na_per_dps / NA_PER_DPS);
    assert!(
        rel(f.quadrature_error_dps, zq.to_degrees()) < 0.02,
        "{} vs {}",
        f.quadrature_error_dps,
        zq.to_degrees()
    );
    // In phase: the feedthrough of the tuning feedback's voltage k_fb w, in quadrature with
    // the drive voltage, |V_fb/V_d| = |g| k_ref / (η_d² ω R_m) (≈ 1.3 at the matching gain).
    let model = g.model(T_REF).unwrap();
    let gain = model.effective_tuning_gain(f.tuning_gain_for_match).abs();
    let ratio = gain * model.k_ref() / (d.eta_d * d.eta_d * 2.0 * PI * 3.15e6 * 1082.0);
    assert!(
        rel((f.in_phase_error_dps / f.quadrature_error_dps).abs(), ratio) < 0.02,
        "{} / {} vs {ratio}",
        f.in_phase_error_dps,
        f.quadrature_error_dps
    );
}

#[test]
fn quantized_coefficients_limit_the_quadrature_reduction() {
    let g = default_gyro();
    let exact = analyze(&g, &Conditions::default()).unwrap();
    // A 1/200 potentiometer step leaves a residual angle of ~|Δα| · 1.3 rad.
    let coarse = analyze(
        &g,
        &Conditions {
            alpha_resolution: 0.02,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(coarse.quadrature_reduction_db < exact.quadrature_reduction_db);
    assert!(coarse.quadrature_reduction_db > 10.0 && coarse.quadrature_reduction_db < 60.0);
    assert_eq!(coarse.best_alpha_in, 0.86);
    // The tuning gain is recomputed for the quantized direction: still within a fraction of
    // the split of a perfect match.
    assert!(
        coarse.split_after_tuning_ppm < 5.0,
        "{}",
        coarse.split_after_tuning_ppm
    );
}

#[test]
fn zero_rate_output_is_smallest_at_the_closed_form_alpha() {
    let g = default_gyro();
    let model = g.model(T_REF).unwrap();
    let cal = calibrate(&model).unwrap();
    let a_best = cal.setting.alpha_in;
    let alphas: Vec<f64> = (0..=40).map(|k| 0.7 + 0.3 * k as f64 / 40.0).collect();
    let curve = zro_curve(&model, &cal, &alphas, &Conditions::default()).unwrap();
    let best = zro_curve(&model, &cal, &[a_best], &Conditions::default()).unwrap()[0];
    for p in &curve {
        assert!(p.magnitude() >= best.magnitude(), "alpha {}", p.alpha);
    }
    // |ZRO| grows monotonically away from the best alpha on either side.
    for w in curve.windows(2) {
        if w[1].alpha <= a_best {
            assert!(w[1].magnitude() <= w[0].magnitude());
        } else if w[0].alpha >= a_best {
            assert!(w[1].magnitude() >= w[0].magnitude());
        }
    }
    assert_eq!(curve.last().unwrap().alpha, 1.0);
}

#[test]
fn cross_damping_leaves_the_in_phase_error_of_the_closed_form() {
    // On the ideal device (equal Q, no feedthrough) the closed form is one mechanism's.
    let c = Conditions::default();
    for (psi, cross) in [(0.0, 100.0), (0.0, -40.0), (10.0, 100.0), (25.0, 60.0)] {
        let p = DeviceParams {
            misalignment_deg: psi,
            cross_damping_ppm: cross,
            ..DeviceParams::ideal()
        };
        let g = Gyroscope::new(p).unwrap();
        let f = analyze(&g, &c).unwrap();
        let model = g.model(T_REF).unwrap();
        let cal = calibrate(&model).unwrap();
        let closed = in_phase_error_closed_form(&model, &cal)
            .unwrap()
            .to_degrees();
        // The response couples the drive back (second order in the coupling, ~1e-4 here).
        assert!(
            rel(f.in_phase_error_dps, closed) < 1e-3,
            "ψ={psi}: {} vs {closed}",
            f.in_phase_error_dps
        );
        if psi == 0.0 {
            // Modes on the electrode axes: exactly c₁₂/(2 m A_g).
            let d = p.derived(T_REF);
            let paper = (d.c12 / (2.0 * p.effective_mass * p.angular_gain)).to_degrees();
            assert!(rel(closed, paper) < 1e-12, "{closed} vs {paper}");
        }
    }
    // A damping mismatch along the electrode axes is not proportional once the modes are
    // rotated: it too leaves an in-phase error; with ψ = 0 it is proportional and leaves none.
    for (psi, expect_error) in [(0.0, false), (10.0, true)] {
        let g = Gyroscope::new(DeviceParams {
            misalignment_deg: psi,
            q_mismatch_ppm: 200.0,
            ..DeviceParams::ideal()
        })
        .unwrap();
        let f = analyze(&g, &c).unwrap();
        assert_eq!(
            f.in_phase_error_dps.abs() > 1e-3,
            expect_error,
            "ψ={psi}: {}",
            f.in_phase_error_dps
        );
    }
}

#[test]
fn fig4_states_show_what_the_paper_shows() {
    // The ideal device: its drive port is the modal sum exactly (no C_fp, equal Q).
    let g = ideal_gyro();
    let model = g.model(T_REF).unwrap();
    let cal = calibrate(&model).unwrap();
    let f0 = 3.15e6;
    let fab = sweep(&model, &Setting::FABRICATED, f0 - 1000.0, f0 + 1000.0, 2001).unwrap();
    let eig_setting = Setting {
        tuning_gain: 0.0,
        ..cal.setting
    };
    let eig = sweep(&model, &eig_setting, f0 - 1000.0, f0 + 1000.0, 2001).unwrap();
    // On the eigenmode the drive port is a single mode, Y = jω η_d²/(m(ω₁² − ω²) + jωc),
    // to rounding; as fabricated the sense mode (sin² 10° of it) distorts it near f₂.
    let p = g.params();
    let d = p.derived(T_REF);
    let modes = Modes::new(model.mass(), model.stiffness()).unwrap();
    let w1 = modes.omega().unwrap()[0];
    let single = |f: f64| {
        let w = 2.0 * PI * f;
        let den = faer::c64::new(p.effective_mass * (w1 * w1 - w * w), w * d.c_modes[0]);
        (faer::c64::new(0.0, w * d.eta_d * d.eta_d) / den).norm()
    };
    for q in &eig {
        // Rounding of K − ω²M near resonance: relative ~ eps · ω²/|ω₁² − ω²| ≲ 1e-11.
        assert!(rel(q.drive.norm(), single(q.f_hz)) < 1e-9, "f = {}", q.f_hz);
    }
    // As fabricated (u = e_a, modes at ψ = 10° and 100°) the drive port is the modal sum
    // cos²ψ Y₁ + sin²ψ Y₂ exactly (M = m I, C diagonal in the modal frame): the sense mode shows in the drive
    // response with weight sin²ψ ≈ 3 %.
    let w2 = modes.omega().unwrap()[1];
    let mode = |wi: f64, ci: f64, f: f64| {
        let w = 2.0 * PI * f;
        let den = faer::c64::new(p.effective_mass * (wi * wi - w * w), w * ci);
        faer::c64::new(0.0, w * d.eta_d * d.eta_d) / den
    };
    let (sn, cs) = 10f64.to_radians().sin_cos();
    for q in &fab {
        let y =
            mode(w1, d.c_modes[0], q.f_hz) * (cs * cs) + mode(w2, d.c_modes[1], q.f_hz) * (sn * sn);
        assert!((q.drive - y).norm() < 1e-9 * y.norm(), "f = {}", q.f_hz);
    }
    let f2 = w2 / (2.0 * PI);
    let y2 = mode(w2, d.c_modes[1], f2).norm() * sn * sn;
    assert!(y2 > 0.04 * mode(w1, d.c_modes[0], f2).norm() * cs * cs);
    let max_sense =
        |pts: &[gyro::analysis::SweepPoint]| pts.iter().map(|p| p.sense.norm()).fold(0.0, f64::max);
    assert!(max_sense(&eig) < 1e-6 * max_sense(&fab));
    // Tuned: the sense-mode resonance sits on the drive resonance.
    let tuned = sweep(&model, &cal.setting, f0 - 1000.0, f0 + 1000.0, 20001).unwrap();
    let argmax = |pts: &[gyro::analysis::SweepPoint],
                  key: fn(&gyro::analysis::SweepPoint) -> f64| {
        pts.iter()
            .max_by(|a, b| key(a).total_cmp(&key(b)))
            .unwrap()
            .f_hz
    };
    let fd = argmax(&tuned, |p| p.drive.norm());
    let fs = argmax(&tuned, |p| p.sense_mode.norm());
    assert!((fd - fs).abs() <= 0.1, "drive peak {fd}, sense peak {fs}");
    // Untuned, the two peaks are the 337 Hz split apart; tuning moved the drive mode onto the
    // sense mode, which stayed where it was.
    let fd_untuned = argmax(&eig, |p| p.drive.norm());
    let fs_untuned = argmax(&eig, |p| p.sense_mode.norm());
    assert!(
        (fs_untuned - fd_untuned - 337.05).abs() < 1.0,
        "{fd_untuned} {fs_untuned}"
    );
    assert!((fs_untuned - fs).abs() <= 1.0);
}

#[test]
fn tuning_moves_only_the_aligned_mode_and_by_the_predicted_amount() {
    // The ideal device: the applied gain is the one that acts (no C_fp).
    let g = ideal_gyro();
    let model = g.model(T_REF).unwrap();
    let cal = calibrate(&model).unwrap();
    let modes = Modes::new(model.mass(), model.stiffness()).unwrap();
    let w = modes.omega().unwrap();
    for gain in [-3e-4, -1e-4, 5e-5, 2e-4] {
        let s = Setting {
            tuning_gain: gain,
            ..cal.setting
        };
        let k = model.tuned_stiffness(&s);
        let wt = Modes::new(model.mass(), k.as_ref())
            .unwrap()
            .omega()
            .unwrap();
        // Drive mode: ω² − g k_ref/m; the sense mode stays (rank-one update on an eigenvector).
        let m = g.params().effective_mass;
        let expect_d = (w[0] * w[0] - gain * model.k_ref() / m).sqrt();
        let mut got = wt.clone();
        got.sort_by(f64::total_cmp);
        let (dd, ss) = if (got[0] - expect_d).abs() < (got[1] - expect_d).abs() {
            (got[0], got[1])
        } else {
            (got[1], got[0])
        };
        assert!(rel(dd, expect_d) < 1e-13, "g={gain}");
        assert!(rel(ss, w[1]) < 1e-13, "g={gain}");
    }
}

#[test]
fn operating_point_phase_and_scale_factor_are_consistent_with_a_full_solve() {
    // The sideband scale factor (first order in Ω) against a central difference of the full
    // complex solve with Ω in the damping matrix.
    let g = default_gyro();
    let model = g.model(T_REF).unwrap();
    let cal = calibrate(&model).unwrap();
    let op = OperatingPoint::new(&model, cal.setting, &cal).unwrap();
    // Bisection to 4 ε in ω and a phase slope of 2Q/ω: phase error ≲ 2Q · 4ε ≈ 6e-12.
    assert!(op.pickoff.im.abs() < 2e-11 * op.pickoff.norm());
    let c = Conditions::default();
    let sf = op.scale_factor(&c).unwrap();
    let h = 1e-3;
    let sp = op.resonator.response(op.omega_drive, h).unwrap().sense;
    let sm = op.resonator.response(op.omega_drive, -h).unwrap().sense;
    let fd = c.drive_voltage * (sp.re - sm.re) / (2.0 * h);
    assert!(rel(sf, fd) < 1e-6, "{sf} vs {fd}");
}

#[test]
fn quantized_calibration_rejects_bad_resolution() {
    let model = default_gyro().model(T_REF).unwrap();
    assert!(calibrate_quantized(&model, -1.0).is_err());
    assert!(calibrate_quantized(&model, f64::NAN).is_err());
}

/// The quadrature reduction at a resolution is the RMS over the quantization cell: at the
/// default 1/200 the paper's ~35 dB (32..38), monotone in the resolution (6 dB per halving
/// to within the cell rule's O(r) terms), and the floating-point limit for exact
/// coefficients.
#[test]
fn quadrature_reduction_is_monotone_in_the_resolution() {
    let g = default_gyro();
    let qr = |r: f64| {
        analyze(
            &g,
            &Conditions {
                alpha_resolution: r,
                ..Default::default()
            },
        )
        .unwrap()
        .quadrature_reduction_db
    };
    let default = qr(gyro::electronics::DEFAULT_ALPHA_RESOLUTION);
    assert!((32.0..=38.0).contains(&default), "{default}");
    let steps = [0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125];
    let curve: Vec<f64> = steps.iter().map(|&r| qr(r)).collect();
    for w in curve.windows(2) {
        // Halving the step: E|Z|² ∝ r², +6.02 dB.
        assert!((w[1] - w[0] - 6.02).abs() < 0.5, "{curve:?}");
    }
    assert!(qr(0.0) > 200.0);
}

/// The `paper_measured` preset: the drive transmission at resonance within 1.5 dB of the
/// paper's −23 dB and the scale factor 1.57 ± 2 %; the `preset` parameter of the table
/// writes and reads it back.
#[test]
fn measured_preset_shows_the_measured_figures() {
    use gyro::params::Preset;
    let p = DeviceParams::preset(Preset::PaperMeasured);
    let f = analyze(&Gyroscope::new(p).unwrap(), &Conditions::default()).unwrap();
    assert!(
        (f.drive_s21_peak_db + 23.0).abs() < 1.5,
        "{}",
        f.drive_s21_peak_db
    );
    assert!(
        rel(f.scale_factor_na_per_dps, 1.57) < 0.02,
        "{}",
        f.scale_factor_na_per_dps
    );
    // The simulated preset: the 50 ohm formula for 1082 ohm, -21.5 dB.
    let s = analyze(&default_gyro(), &Conditions::default()).unwrap();
    assert!(
        (s.drive_s21_peak_db + 21.5).abs() < 0.1,
        "{}",
        s.drive_s21_peak_db
    );
    let mut c = gyro::Config::default();
    c.apply_assignment("preset=paper_measured").unwrap();
    assert_eq!(c.gyro.device, p);
    assert_eq!(c.get("preset").unwrap(), 1.0);
}

/// Each figure the report labels `predicted` moves when its inputs move, as the physics
/// says (the report's values come from these analyses or from closed-loop runs of the same
/// model): the scale factor with the drive voltage (linear system: exactly), the rate and
/// mechanical bandwidths with Q (1/Q), the Brownian noise-equivalent rate with R_m (√R_m),
/// the split after tuning with the coefficient grid, the drive S21 peak with R_m
/// (2 Z0/(2 Z0 + R_m)).
#[test]
fn predicted_figures_move_with_their_inputs() {
    let base = analyze(&default_gyro(), &Conditions::default()).unwrap();
    let v2 = analyze(
        &default_gyro(),
        &Conditions {
            drive_voltage: 0.18,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        rel(
            v2.scale_factor_na_per_dps,
            2.0 * base.scale_factor_na_per_dps
        ) < 1e-9
    );
    assert!(rel(v2.kinetic_energy, 4.0 * base.kinetic_energy) < 1e-9);
    let q2 = analyze(
        &Gyroscope::new(DeviceParams {
            quality_factor: 12600.0,
            ..DeviceParams::default()
        })
        .unwrap(),
        &Conditions::default(),
    )
    .unwrap();
    assert!(
        rel(q2.bandwidth_hz, 0.5 * base.bandwidth_hz) < 2e-3,
        "{}",
        q2.bandwidth_hz
    );
    assert!(
        rel(
            q2.mechanical_bandwidth_hz,
            0.5 * base.mechanical_bandwidth_hz
        ) < 2e-3
    );
    let budget = |p: DeviceParams| {
        let c = gyro::GyroConfig {
            device: p,
            ..Default::default()
        };
        gyro::budget::noise_budget(&c, &gyro::Inputs::default(), 0.0).unwrap()
    };
    let r2 = DeviceParams {
        motional_resistance: 2164.0,
        ..DeviceParams::default()
    };
    let (b1, b2) = (budget(DeviceParams::default()), budget(r2));
    let ratio = b2.used.brownian_ner_dph_rthz / b1.used.brownian_ner_dph_rthz;
    assert!((ratio - 2f64.sqrt()).abs() < 2e-3, "{ratio}");
    let coarse = analyze(
        &default_gyro(),
        &Conditions {
            alpha_resolution: 0.02,
            ..Default::default()
        },
    )
    .unwrap();
    let fine = analyze(
        &default_gyro(),
        &Conditions {
            alpha_resolution: 0.005,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(coarse.split_after_tuning_ppm > 10.0 * fine.split_after_tuning_ppm);
    let s21 = |r: f64| 20.0 * (100.0 / (100.0 + r)).log10();
    let m = analyze(&Gyroscope::new(r2).unwrap(), &Conditions::default()).unwrap();
    assert!(
        (m.drive_s21_peak_db - base.drive_s21_peak_db - (s21(2164.0) - s21(1082.0))).abs() < 0.05
    );
}
