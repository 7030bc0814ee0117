//! Time domain against frequency domain: the carrier-level ODE, integrated from rest with
//! DOP853 until the transient has died out, must reproduce the complex amplitudes of the
//! pickoff and sense currents that the frequency response predicts.
//!
//! Settling: every transient decays as `exp(−t/τ)`, `τ = 2Q/ω₀ = 0.64 ms` — at mode matching
//! the sense mode is driven at its own resonance by a decaying drive transient, a double pole,
//! so its transient is `(t/τ) exp(−t/τ)`. After `15 τ` that is `5e-6` of the steady state,
//! well below the `1e-4` the comparison asks for. The complex
//! amplitude of a current is then read over whole drive periods by the trapezoidal rule on
//! the dense output (exact for trigonometric polynomials of degree below the sample count).

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use faer::c64;
use gyro::analysis::OperatingPoint;
use gyro::carrier::CarrierOde;
use gyro::params::T_REF;
use gyro::{calibrate, DeviceParams, Gyroscope, Setting};
use solver::ode::{Dop853, Integrator, OdeSystem, Options, Tolerance};
use std::f64::consts::PI;

/// Integrate to `15 τ` and return the phasors of `(i_d, i_s)` per volt over the next 4
/// periods, with the frequency-domain prediction.
fn time_vs_frequency(
    setting_of: impl Fn(&gyro::Calibration) -> Setting,
    rate: f64,
) -> [(c64, c64); 2] {
    let g = Gyroscope::new(DeviceParams::default()).unwrap();
    let model = g.model(T_REF).unwrap();
    let cal = calibrate(&model).unwrap();
    let setting = setting_of(&cal);
    let op = OperatingPoint::new(&model, setting, &cal).unwrap();
    let w = op.omega_drive;
    let res = op.resonator.clone();
    let expect = res.response(w, rate).unwrap();
    let vd = 0.09;
    let ode = CarrierOde::<2, _>::new(&res, vd, w, |_| rate).unwrap();
    // Tolerances scaled to the steady amplitudes: q ~ |X| V_d, v ~ ω |X| V_d.
    let xq = expect
        .displacement
        .iter()
        .map(|x| x.norm())
        .fold(0.0, f64::max)
        * vd;
    let rtol = 1e-9;
    let atol = Tolerance::Vector(vec![rtol * xq, rtol * xq, rtol * xq * w, rtol * xq * w]);
    let mut integ = Dop853::new(
        4,
        Options {
            rtol,
            atol,
            ..Default::default()
        },
    )
    .unwrap();
    let tau = 2.0 * g.params().quality_factor / w;
    let period = 2.0 * PI / w;
    let t_settle = (15.0 * tau / period).ceil() * period;
    let mut t = 0.0;
    let mut y = vec![0.0; 4];
    integ.integrate(&ode, &mut t, &mut y, t_settle).unwrap();
    // Phasor of i(t) = Re(I e^{jωt}): I = (2/T) ∫ i(t) e^{−jωt} dt over whole periods.
    let periods = 4;
    let samples = 64 * periods;
    let t_end = t_settle + periods as f64 * period;
    let mut acc = [c64::new(0.0, 0.0); 2];
    let mut k = 0;
    let mut buf = [0.0; 4];
    integ
        .integrate_observed(&ode, &mut t, &mut y, t_end, &mut |d| {
            while k < samples {
                let ts = t_settle + k as f64 * (t_end - t_settle) / samples as f64;
                if ts > d.t_new() {
                    break;
                }
                d.eval(ts, &mut buf);
                let (id, is) = ode.currents(ts, &buf);
                let e = c64::new((w * ts).cos(), -(w * ts).sin());
                acc[0] += e * id;
                acc[1] += e * is;
                k += 1;
            }
        })
        .unwrap();
    assert_eq!(k, samples);
    let scale = 2.0 / (samples as f64 * vd);
    let got = (acc[0] * scale, acc[1] * scale);
    assert!(ode.dim() == 4);
    [got, (expect.pickoff, expect.sense)]
}

fn close(got: c64, want: c64, reference: f64, what: &str) {
    let err = (got - want).norm() / reference;
    assert!(
        err <= 1e-4,
        "{what}: got {got}, want {want}, relative error {err:e}"
    );
}

#[test]
fn fabricated_state_matches_frequency_response() {
    let [(d, s), (dw, sw)] = time_vs_frequency(|_| Setting::FABRICATED, 0.0);
    close(d, dw, dw.norm(), "pickoff");
    close(s, sw, sw.norm(), "sense (quadrature)");
}

#[test]
fn tuned_state_with_rate_matches_frequency_response() {
    let rate = 100f64.to_radians();
    let [(d, s), (dw, sw)] = time_vs_frequency(|c| c.setting, rate);
    close(d, dw, dw.norm(), "pickoff");
    close(s, sw, sw.norm(), "sense (Coriolis)");
}

#[test]
fn eigenmode_state_with_rate_matches_frequency_response() {
    let rate = 30f64.to_radians();
    let [(d, s), (dw, sw)] = time_vs_frequency(
        |c| Setting {
            tuning_gain: 0.0,
            ..c.setting
        },
        rate,
    );
    close(d, dw, dw.norm(), "pickoff");
    close(s, sw, sw.norm(), "sense (mismatched Coriolis)");
}
