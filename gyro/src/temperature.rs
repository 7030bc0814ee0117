//! The device against temperature (the paper's Fig. 6): each eigenmode's frequency and Q
//! and the drive mode's insertion loss over a temperature range, from the model's matrices
//! at each temperature, and the summary figures the paper quotes.
//!
//! # What is computed
//! At each temperature `T` the device model `(M, K(T), C(T))` of
//! [`params`](crate::params) ("Temperature, per eigenmode", "Damping") is built and
//!
//! - `f_drive`, `f_sense`: the natural frequencies of the gyroscopic pair (modal analysis
//!   of `(M, K)`, [`calibrate`](crate::calibrate::calibrate)),
//! - `split = (f_sense − f_drive)/f̄ · 1e6` (ppm of the mean, untuned, as Fig. 6 measures it),
//! - `Q_i = ω_i / (φ_iᵀ C φ_i)` with the mass-normalized mode shapes `φ_i` (the modal
//!   damping; exact for damping diagonal in the modal frame, the default),
//! - the insertion loss `IL = −20 log₁₀ |S₂₁|` drive to pickoff between 50 Ω ports
//!   ([`transmission`](crate::transmission)) at the drive mode's natural frequency, with the
//!   virtual electrodes on the eigenmodes and no tuning (how a network analyzer sees the
//!   drive mode).
//!
//! Summary: the TCF is the least-squares slope of the mean frequency `(f_drive + f_sense)/2`
//! against `T`, in ppm of its value at `T_ref` per K; `split_ppm_variation` is max − min of
//! the split; `q_variation_pct` the larger of the two modes' `(max − min)/mean` of Q;
//! `q_difference_pct_max` the largest `|Q_d − Q_s| / ((Q_d + Q_s)/2)`.

use crate::analysis::{Conditions, OperatingPoint};
use crate::calibrate::calibrate;
use crate::closed_loop::{Gyro, GyroConfig, Input, Inputs};
use crate::device::{Gyroscope, Setting};
use crate::error::GyroError;
use crate::params::T_REF;
use crate::transmission::transmission;
use solver::modal::Modes;

/// Offset of the Celsius scale (K).
pub const CELSIUS: f64 = 273.15;

/// The device at one temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperaturePoint {
    /// Temperature (°C).
    pub temperature_c: f64,
    /// Drive-mode natural frequency (Hz).
    pub f_drive_hz: f64,
    /// Sense-mode natural frequency (Hz).
    pub f_sense_hz: f64,
    /// `(f_sense − f_drive)` in ppm of their mean.
    pub split_ppm: f64,
    /// Drive-mode quality factor.
    pub q_drive: f64,
    /// Sense-mode quality factor.
    pub q_sense: f64,
    /// Drive-mode insertion loss between 50 Ω ports (dB, positive).
    pub insertion_loss_db: f64,
}

/// A temperature sweep and its summary (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TemperatureSweep {
    /// The points, in increasing temperature.
    pub points: Vec<TemperaturePoint>,
    /// Linear TCF of the mean frequency (ppm/K).
    pub tcf_ppm_per_k: f64,
    /// max − min of the split (ppm).
    pub split_ppm_variation: f64,
    /// Largest relative Q variation of a mode over the range (%).
    pub q_variation_pct: f64,
    /// Largest relative Q difference between the modes (%).
    pub q_difference_pct_max: f64,
    /// max − min of the insertion loss (dB).
    pub insertion_loss_variation_db: f64,
}

/// The device at temperature `t_kelvin` (module docs).
pub fn temperature_point(gyro: &Gyroscope, t_kelvin: f64) -> Result<TemperaturePoint, GyroError> {
    let model = gyro.model(t_kelvin)?;
    let cal = calibrate(&model)?;
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let omega = modes.omega()?;
    let shapes = modes.shapes();
    let c = model.damping();
    let n = model.dim();
    let q_of = |i: usize| {
        let mut d = 0.0;
        for r in 0..n {
            for s in 0..n {
                d += shapes[(r, i)] * c[(r, s)] * shapes[(s, i)];
            }
        }
        omega[i] / d
    };
    let [fd, fs] = cal.fabricated_hz;
    let eigen = Setting {
        tuning_gain: 0.0,
        ..cal.setting
    };
    let s21 = transmission(&model, &eigen, fd)?;
    Ok(TemperaturePoint {
        temperature_c: t_kelvin - CELSIUS,
        f_drive_hz: fd,
        f_sense_hz: fs,
        split_ppm: (fs - fd) / (0.5 * (fs + fd)) * 1e6,
        q_drive: q_of(cal.drive_mode),
        q_sense: q_of(cal.sense_mode),
        insertion_loss_db: -s21.drive_db(),
    })
}

/// The sweep over `[from_c, to_c]` (°C) in `points ≥ 2` equal steps, with its summary.
pub fn temperature_sweep(
    gyro: &Gyroscope,
    from_c: f64,
    to_c: f64,
    points: usize,
) -> Result<TemperatureSweep, GyroError> {
    GyroError::check_finite("from", from_c)?;
    GyroError::check_finite("to", to_c)?;
    if points < 2 || to_c <= from_c {
        return Err(GyroError::Inconsistent {
            name: "to",
            value: to_c,
            other: "from",
            other_value: from_c,
            rule: crate::error::Rule::IncreasingRange,
        });
    }
    let pts = (0..points)
        .map(|k| {
            let t = from_c + (to_c - from_c) * k as f64 / (points - 1) as f64;
            temperature_point(gyro, t + CELSIUS)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let reference = temperature_point(gyro, T_REF)?;
    let f_ref = 0.5 * (reference.f_drive_hz + reference.f_sense_hz);
    // Least-squares slope of the mean frequency against T.
    let n = pts.len() as f64;
    let xs: Vec<f64> = pts.iter().map(|p| p.temperature_c).collect();
    let ys: Vec<f64> = pts
        .iter()
        .map(|p| 0.5 * (p.f_drive_hz + p.f_sense_hz))
        .collect();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (x, y) in xs.iter().zip(&ys) {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
    }
    let span = |f: &dyn Fn(&TemperaturePoint) -> f64| {
        let (lo, hi) = pts
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        (lo, hi)
    };
    let rel_span = |f: &dyn Fn(&TemperaturePoint) -> f64| {
        let (lo, hi) = span(f);
        200.0 * (hi - lo) / (hi + lo)
    };
    let (split_lo, split_hi) = span(&|p| p.split_ppm);
    let (il_lo, il_hi) = span(&|p| p.insertion_loss_db);
    let q_difference_pct_max = pts
        .iter()
        .map(|p| 200.0 * (p.q_drive - p.q_sense).abs() / (p.q_drive + p.q_sense))
        .fold(0.0, f64::max);
    Ok(TemperatureSweep {
        tcf_ppm_per_k: sxy / sxx / f_ref * 1e6,
        split_ppm_variation: split_hi - split_lo,
        q_variation_pct: rel_span(&|p| p.q_drive).max(rel_span(&|p| p.q_sense)),
        q_difference_pct_max,
        insertion_loss_variation_db: il_hi - il_lo,
        points: pts,
    })
}

/// One sample of a temperature ramp of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampSample {
    /// Time (s).
    pub time: f64,
    /// Die temperature (°C).
    pub temperature_c: f64,
    /// Drive–sense split of the tuned device (ppm of `f₀`; the modal split, a magnitude).
    pub split_ppm: f64,
    /// Tuning gain in use.
    pub tuning_gain: f64,
    /// Step-averaged rate estimate (rad/s).
    pub rate_estimate_mean: f64,
}

/// A temperature ramp of the closed loop and its drifts.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramp {
    /// The samples, one per `record_every` steps.
    pub samples: Vec<RampSample>,
    /// Largest split over the ramp (ppm).
    pub split_ppm_max: f64,
    /// Change of the zero-rate output from the first to the last 5 % of the ramp (deg/h).
    pub bias_drift_dph: f64,
    /// Change of the scale factor at the operating point from the start to the end of the
    /// ramp, by analysis of the device at the end temperature with the setting then in use,
    /// relative to the calibrated one (%).
    pub scale_factor_drift_pct: f64,
}

/// Run `config` (zero rate) from `from_c` to `to_c` (°C) over `duration` seconds, the
/// temperature set at every communication step `h` (a staircase of `h`; the step sizes of
/// the PLL and filters are far below the ramp's), calibrated at `from_c`.
pub fn temperature_ramp(
    config: &GyroConfig,
    from_c: f64,
    to_c: f64,
    duration: f64,
    h: f64,
    record_every: usize,
) -> Result<Ramp, GyroError> {
    GyroError::check_positive("duration", duration)?;
    GyroError::check_positive("step", h)?;
    let t0 = from_c + CELSIUS;
    let inputs = Inputs {
        temperature: t0,
        ..Inputs::default()
    };
    let mut g = Gyro::new(config.clone(), inputs)?;
    let steps = (duration / h).round().max(1.0) as usize;
    let f0 = config.device.f0;
    let mut samples = Vec::with_capacity(steps / record_every.max(1) + 1);
    let mut split_max: f64 = 0.0;
    let edge = (steps / 20).max(1);
    let (mut first, mut last) = (0.0, 0.0);
    for k in 0..steps {
        let t = (k as f64 + 0.5) * h;
        let temp = t0 + (to_c - from_c) * (t / duration);
        g.set_input(Input::Temperature, temp)?;
        g.advance(h)?;
        let o = g.outputs();
        let split = o.frequency_split / f0 * 1e6;
        split_max = split_max.max(split.abs());
        if k < edge {
            first += o.rate_estimate_mean / edge as f64;
        }
        if k >= steps - edge {
            last += o.rate_estimate_mean / edge as f64;
        }
        if k % record_every.max(1) == 0 || k + 1 == steps {
            samples.push(RampSample {
                time: g.time(),
                temperature_c: temp - CELSIUS,
                split_ppm: split,
                tuning_gain: o.servo_tuning_gain,
                rate_estimate_mean: o.rate_estimate_mean,
            });
        }
    }
    // The scale factor the device has at the end with the setting in use.
    let end = to_c + CELSIUS;
    let model = Gyroscope::new(config.device)?.model(end)?;
    let cal = calibrate(&model)?;
    let op = OperatingPoint::new(&model, g.applied(), &cal)?;
    let cond = Conditions {
        temperature: end,
        sense_phase_deg: config.electronics.sense_phase_deg,
        ..Conditions::default()
    };
    let sf_end = op.scale_factor(&cond)?;
    let sf0 = g.calibration().scale_factor;
    Ok(Ramp {
        samples,
        split_ppm_max: split_max,
        bias_drift_dph: (last - first).to_degrees() * 3600.0,
        scale_factor_drift_pct: 100.0 * (sf_end / sf0 - 1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DeviceParams;

    /// The default device over −40…+100 °C shows Fig. 6's figures (the bands of the issue),
    /// and each follows its parameter: the split curve is the quadratic of `params`, the Q
    /// variation `|κ_Q| · 140 K` (relative to the mean).
    #[test]
    fn default_device_shows_fig6() {
        let g = Gyroscope::new(DeviceParams::default()).unwrap();
        let s = temperature_sweep(&g, -40.0, 100.0, 141).unwrap();
        assert!((s.tcf_ppm_per_k + 12.0).abs() < 0.5, "{}", s.tcf_ppm_per_k);
        assert!(
            (s.split_ppm_variation - 6.0).abs() < 1.5,
            "{}",
            s.split_ppm_variation
        );
        assert!(
            (s.q_variation_pct - 2.2).abs() < 0.5,
            "{}",
            s.q_variation_pct
        );
        assert!(s.q_difference_pct_max <= 3.2 + 1e-9 && s.q_difference_pct_max > 3.0);
        let p = g.params();
        for q in &s.points {
            let dt = q.temperature_c + CELSIUS - T_REF;
            let change = (p.split_tc_ppm_per_k + p.split_tc2_ppm_per_k2 * dt) * dt;
            let model = p.split_ppm + change;
            // The split relative to the mean frequency is s + σ(T)/(1 + TCF ΔT) (params
            // docs): the quadratic to the relative TCF ΔT of its change.
            let tol = 1.1 * change.abs() * (p.tcf_ppm_per_k * 1e-6 * dt).abs() + 1e-6;
            assert!(
                (q.split_ppm - model).abs() < tol,
                "{} vs {model}",
                q.split_ppm
            );
        }
        let expect_q = 100.0 * p.q_tc_ppm_per_k.abs() * 1e-6 * 140.0;
        // (max − min)/mean of a linear curve: 2 (a − b)/(a + b) = κ 140 K / (1 + κ ΔT_mid).
        assert!((s.q_variation_pct / expect_q - 1.0).abs() < 0.02);
        // R_m follows c_d/η², so the insertion loss moves by a fraction of a dB (the paper:
        // "almost constant").
        assert!(s.insertion_loss_variation_db > 0.0 && s.insertion_loss_variation_db < 0.5);
    }

    /// No temperature dependence but the mean TCF (the ideal device): the split and Q do
    /// not move, and the TCF is the parameter to the curvature of `1 + TCF ΔT`.
    #[test]
    fn ideal_device_is_flat_but_for_the_tcf() {
        let g = Gyroscope::new(DeviceParams::ideal()).unwrap();
        let s = temperature_sweep(&g, -40.0, 100.0, 15).unwrap();
        assert!((s.tcf_ppm_per_k + 12.0).abs() < 1e-2, "{}", s.tcf_ppm_per_k);
        assert!(s.q_variation_pct < 0.01, "{}", s.q_variation_pct);
        assert!(s.q_difference_pct_max < 0.02);
        // The split in ppm of the mean frequency is the same at every T to first order.
        assert!(s.split_ppm_variation < 0.01, "{}", s.split_ppm_variation);
        assert!(temperature_sweep(&g, 10.0, 0.0, 5).is_err());
    }
}
