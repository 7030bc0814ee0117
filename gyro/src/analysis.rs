//! The device figures of the paper, computed from the model by modal analysis and complex
//! linear solves (see [`response`](super::response) for the equations).
//!
//! | figure | how |
//! |---|---|
//! | eigenfrequencies, eigen axis, split | modal analysis of `(M, K)` |
//! | best `α_in`, `α_out`, tuning gain, split after tuning | [`calibrate`](mod@super::calibrate) |
//! | quadrature reduction | `|Y_s|` at the drive resonance, `α = 1` against the calibrated `α` (no tuning, `Ω = 0`) |
//! | scale factor | `V_d · H(0)`, the in-phase sense current per rad/s at the drive resonance |
//! | rate bandwidth | first `ω_m` with `|H(ω_m)| = |H(0)|/√2` |
//! | mechanical bandwidth | full width between the half-power points of `|Y_d|` |
//! | motional resistance | `1/|Y_d|` at the drive resonance |
//! | TCF | drive-mode frequency at `T ± 10 K` |
//! | in-phase error | in-phase sense current at `Ω = 0`, over the scale factor |
//!
//! Closed forms to compare with: the mode-matched scale factor
//! `2 A_g Q V_d (η_s/η_d) / (ω₀ R_m)`, bandwidths `f₀/2Q` and `f₀/Q`, and the in-phase error
//! `c_sd / g_sd` with the modal cross-damping `c_sd = φ_sᵀ C φ_d` and Coriolis coupling
//! `g_sd = φ_sᵀ G φ_d` (for the 2-DOF device `c₁₂/(2 m A_g)` when the modes lie on the
//! electrode axes).
//!
//! With exact coefficients (`alpha_resolution = 0`) the calibrated virtual electrodes lie on
//! the computed eigenmodes to rounding, so the quadrature reduction is limited only by
//! floating point (≈ 250 dB); a finite `alpha_resolution` gives the figure that a real
//! potentiometer or DAC of that step achieves.

use crate::calibrate::{calibrate_for, Calibration, Resolution};
use crate::contract::{Electronic, Input, TUNING_GAIN_MAX};
use crate::device::{DeviceModel, Gyroscope, Resonator, Setting};
use crate::error::GyroError;
use crate::response::demodulate;
use faer::c64;
use solver::modal::Modes;
use std::f64::consts::PI;

/// A/(rad/s) to nA/(deg/s).
pub const NA_PER_DPS: f64 = 1e9 * PI / 180.0;

/// Operating conditions of an analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Drive amplitude (V, peak).
    pub drive_voltage: f64,
    /// Die temperature (K).
    pub temperature: f64,
    /// Demodulation phase shift of the sense channel (degrees).
    pub sense_phase_deg: f64,
    /// Step of the eigenmode coefficients (`0` = exact), as the paper's potentiometers.
    pub alpha_resolution: f64,
    /// Step of the applied tuning gain (`0` = exact).
    pub tuning_gain_resolution: f64,
    /// Largest applicable `|tuning gain|`.
    pub tuning_gain_limit: f64,
}

impl Default for Conditions {
    fn default() -> Self {
        Conditions {
            drive_voltage: 0.09,
            temperature: crate::params::T_REF,
            sense_phase_deg: 0.0,
            alpha_resolution: 0.0,
            tuning_gain_resolution: 0.0,
            tuning_gain_limit: TUNING_GAIN_MAX,
        }
    }
}

impl Conditions {
    /// Check the values against their ranges in the contract table, and that the drive
    /// is on (the figures are those of the driven device).
    pub fn validate(&self) -> Result<(), GyroError> {
        Input::DriveVoltage.check(self.drive_voltage)?;
        if self.drive_voltage == 0.0 {
            return Err(GyroError::NoDriveAtStart {
                value: self.drive_voltage,
            });
        }
        Input::Temperature.check(self.temperature)?;
        Electronic::SensePhaseDeg
            .entry()
            .check(self.sense_phase_deg)?;
        self.resolution().validate()
    }

    /// What the interface applies: coefficient step, tuning-gain step and range.
    pub fn resolution(&self) -> Resolution {
        Resolution::new(
            self.alpha_resolution,
            self.tuning_gain_resolution,
            self.tuning_gain_limit,
        )
    }
}

/// The device at one setting, driven at its drive resonance.
#[derive(Debug, Clone)]
pub struct OperatingPoint {
    /// The setting.
    pub setting: Setting,
    /// The linear system.
    pub resonator: Resonator,
    /// Drive (PLL lock) frequency (rad/s).
    pub omega_drive: f64,
    /// Pickoff admittance at the drive frequency (A/V).
    pub pickoff: c64,
    /// Sense transadmittance at the drive frequency, zero rate (A/V).
    pub sense: c64,
}

impl OperatingPoint {
    /// The drive resonance of `model` at `setting`, found next to the natural frequency of the
    /// drive mode (its first-order shifted eigenvalue under tuning, see
    /// [`calibrate`](fn@super::calibrate::calibrate)).
    pub fn new(
        model: &DeviceModel,
        setting: Setting,
        cal: &Calibration,
    ) -> Result<Self, GyroError> {
        let resonator = model.resonator(&setting)?;
        let modes = Modes::new(model.mass(), model.stiffness())?;
        let d = cal.drive_mode;
        let phi: Vec<f64> = (0..model.dim()).map(|i| modes.shapes()[(i, d)]).collect();
        let u_in = model.drive_pair().virtual_electrode(setting.alpha_in);
        let u_out = model.pickoff_pair().virtual_electrode(setting.alpha_out);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let lam = modes.eigenvalues()[d]
            - setting.tuning_gain * model.k_ref() * dot(&phi, &u_in) * dot(&phi, &u_out);
        let guess = lam.max(0.0).sqrt();
        let omega_drive = resonator.drive_resonance(guess, 1e-4, 0.0)?;
        let r = resonator.response(omega_drive, 0.0)?;
        Ok(OperatingPoint {
            setting,
            pickoff: r.pickoff,
            sense: r.sense,
            resonator,
            omega_drive,
        })
    }

    /// Scale factor `V_d H(0)` in A/(rad/s) (signed: the in-phase sense current per rate).
    pub fn scale_factor(&self, c: &Conditions) -> Result<f64, GyroError> {
        let h0 =
            self.resonator
                .rate_transfer(self.omega_drive, 0.0, c.sense_phase_deg.to_radians())?;
        Ok(c.drive_voltage * h0.re)
    }

    /// Open-loop rate bandwidth (Hz).
    pub fn rate_bandwidth_hz(&self, c: &Conditions) -> Result<f64, GyroError> {
        // The mechanical bandwidth bounds the search from above by a wide margin.
        let (lo, hi) = self.resonator.half_power_points(self.omega_drive)?;
        let w = self.resonator.rate_bandwidth(
            self.omega_drive,
            c.sense_phase_deg.to_radians(),
            20.0 * (hi - lo),
        )?;
        Ok(w / (2.0 * PI))
    }

    /// Mechanical bandwidth (Hz): full half-power width of the drive admittance.
    pub fn mechanical_bandwidth_hz(&self) -> Result<f64, GyroError> {
        let (lo, hi) = self.resonator.half_power_points(self.omega_drive)?;
        Ok((hi - lo) / (2.0 * PI))
    }

    /// Zero-rate sense current components `(I, Q)` (A) at the drive voltage.
    pub fn zero_rate_output(&self, c: &Conditions) -> (f64, f64) {
        let (i, q) = demodulate(self.sense, c.sense_phase_deg.to_radians());
        (c.drive_voltage * i, c.drive_voltage * q)
    }
}

/// One point of the zero-rate output against `α` (`α_in = α_out = α`, no tuning).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZroPoint {
    /// The coefficient.
    pub alpha: f64,
    /// Drive resonance (Hz).
    pub drive_hz: f64,
    /// In-phase zero-rate sense current (A).
    pub inphase: f64,
    /// Quadrature zero-rate sense current (A).
    pub quadrature: f64,
}

impl ZroPoint {
    /// `|I + jQ|` (A).
    pub fn magnitude(&self) -> f64 {
        self.inphase.hypot(self.quadrature)
    }
}

/// Zero-rate output at the drive resonance for each `α` (same `α` in and out, no tuning).
pub fn zro_curve(
    model: &DeviceModel,
    cal: &Calibration,
    alphas: &[f64],
    c: &Conditions,
) -> Result<Vec<ZroPoint>, GyroError> {
    alphas
        .iter()
        .map(|&alpha| {
            let s = Setting {
                alpha_in: alpha,
                alpha_out: alpha,
                tuning_gain: 0.0,
            };
            let op = OperatingPoint::new(model, s, cal)?;
            let (inphase, quadrature) = op.zero_rate_output(c);
            Ok(ZroPoint {
                alpha,
                drive_hz: op.omega_drive / (2.0 * PI),
                inphase,
                quadrature,
            })
        })
        .collect()
}

/// Modal-frame closed form of the in-phase error (rad/s): `c_sd / g_sd`.
pub fn in_phase_error_closed_form(
    model: &DeviceModel,
    cal: &Calibration,
) -> Result<f64, GyroError> {
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let n = model.dim();
    let sh = modes.shapes();
    let (d, s) = (cal.drive_mode, cal.sense_mode);
    let bilinear = |a: faer::MatRef<'_, f64>| -> f64 {
        let mut acc = 0.0;
        for i in 0..n {
            for j in 0..n {
                acc += sh[(i, s)] * a[(i, j)] * sh[(j, d)];
            }
        }
        acc
    };
    Ok(bilinear(model.damping()) / bilinear(model.coriolis()))
}

/// The device figures reported by `eigengyro analyze`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// Natural frequencies as fabricated, ascending (Hz).
    pub eigenfrequencies_hz: [f64; 2],
    /// Angle of eigenmode 1 from electrode axis `e_a` (degrees, in (−90, 90]).
    pub eigen_axis_deg: f64,
    /// As-fabricated split `(f₂ − f₁)/f₀` (ppm, `f₀` at the temperature).
    pub split_ppm: f64,
    /// Closed-form `α_in`.
    pub best_alpha_in: f64,
    /// Closed-form `α_out`.
    pub best_alpha_out: f64,
    /// Tuning gain that matches the frequencies.
    pub tuning_gain_for_match: f64,
    /// Split after tuning (ppm).
    pub split_after_tuning_ppm: f64,
    /// Zero-rate output at `α = 1` over that at the best `α`, in dB.
    pub quadrature_reduction_db: f64,
    /// Scale factor at the calibrated, mode-matched point (nA/(deg/s)).
    pub scale_factor_na_per_dps: f64,
    /// Rate bandwidth at the calibrated point (Hz).
    pub bandwidth_hz: f64,
    /// Scale factor as fabricated: `α = 1`, no tuning (nA/(deg/s)).
    pub scale_factor_fabricated_na_per_dps: f64,
    /// Mechanical bandwidth at the calibrated point (Hz).
    pub mechanical_bandwidth_hz: f64,
    /// `1/|Y_d|` at the calibrated drive resonance (Ω).
    pub motional_resistance_ohm: f64,
    /// Temperature coefficient of the drive-mode frequency (ppm/K).
    pub tcf_ppm_per_k: f64,
    /// In-phase (rate-like) zero-rate error at the calibrated point (deg/s).
    pub in_phase_error_dps: f64,
}

/// Compute every [`Figures`] entry for a gyroscope under `c`, calibrated as the interface
/// of `c` applies it ([`calibrate_for`]).
pub fn analyze(gyro: &Gyroscope, c: &Conditions) -> Result<Figures, GyroError> {
    c.validate()?;
    let model = gyro.model(c.temperature)?;
    let cal = calibrate_for(&model, &c.resolution())?;
    analyze_calibrated(gyro, &model, &cal, c)
}

/// Every [`Figures`] entry of `model` (the gyroscope `gyro` at `c.temperature`) operated at
/// the calibration `cal` (from [`calibrate_for`], or any setting completed by
/// [`calibration_at`](super::calibrate::calibration_at)): its coefficients and tuning gain
/// are the "best" ones the figures report.
pub fn analyze_calibrated(
    gyro: &Gyroscope,
    model: &DeviceModel,
    cal: &Calibration,
    c: &Conditions,
) -> Result<Figures, GyroError> {
    c.validate()?;
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let w = modes.omega()?;
    let sh = modes.shapes();
    let f0_t = gyro.params().f0 * gyro.params().frequency_factor(c.temperature);
    let to_hz = 1.0 / (2.0 * PI);
    let mut axis = sh[(1, 0)].atan2(sh[(0, 0)]).to_degrees();
    if axis <= -90.0 {
        axis += 180.0;
    } else if axis > 90.0 {
        axis -= 180.0;
    }

    let tuned = OperatingPoint::new(model, cal.setting, cal)?;
    let fabricated = OperatingPoint::new(model, Setting::FABRICATED, cal)?;
    let eigen_only = OperatingPoint::new(
        model,
        Setting {
            tuning_gain: 0.0,
            ..cal.setting
        },
        cal,
    )?;
    let sf = tuned.scale_factor(c)?;
    let zro_fab = {
        let (i, q) = fabricated.zero_rate_output(c);
        i.hypot(q)
    };
    let zro_best = {
        let (i, q) = eigen_only.zero_rate_output(c);
        i.hypot(q)
    };
    let (inphase, _) = tuned.zero_rate_output(c);

    let tcf = {
        let dt = 10.0;
        let f = |t: f64| -> Result<f64, GyroError> {
            let m = gyro.model(t)?;
            Ok(Modes::new(m.mass(), m.stiffness())?.omega()?[cal.drive_mode])
        };
        (f(c.temperature + dt)? - f(c.temperature - dt)?) / (2.0 * dt * f(c.temperature)?) * 1e6
    };

    Ok(Figures {
        eigenfrequencies_hz: [w[0] * to_hz, w[1] * to_hz],
        eigen_axis_deg: axis,
        split_ppm: (w[1] - w[0]) * to_hz / f0_t * 1e6,
        best_alpha_in: cal.setting.alpha_in,
        best_alpha_out: cal.setting.alpha_out,
        tuning_gain_for_match: cal.setting.tuning_gain,
        split_after_tuning_ppm: (cal.tuned_hz[1] - cal.tuned_hz[0]).abs() / f0_t * 1e6,
        quadrature_reduction_db: 20.0 * (zro_fab / zro_best).log10(),
        scale_factor_na_per_dps: sf * NA_PER_DPS,
        bandwidth_hz: tuned.rate_bandwidth_hz(c)?,
        scale_factor_fabricated_na_per_dps: fabricated.scale_factor(c)? * NA_PER_DPS,
        mechanical_bandwidth_hz: tuned.mechanical_bandwidth_hz()?,
        motional_resistance_ohm: 1.0 / tuned.pickoff.norm(),
        tcf_ppm_per_k: tcf,
        in_phase_error_dps: (inphase / sf).to_degrees(),
    })
}

/// Closed-form mode-matched scale factor `2 A_g Q V_d (η_s/η_d)/(ω₀ R_m)` (A/(rad/s)).
pub fn scale_factor_closed_form(gyro: &Gyroscope, c: &Conditions) -> f64 {
    let p = gyro.params();
    let w0 = 2.0 * PI * p.f0 * p.frequency_factor(c.temperature);
    2.0 * p.angular_gain * p.quality_factor * c.drive_voltage * p.sense_coupling_ratio
        / (w0 * p.motional_resistance)
}

/// One point of a frequency sweep: admittances per drive volt (A/V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Frequency (Hz).
    pub f_hz: f64,
    /// Drive pickoff `i_d / V_d`.
    pub drive: c64,
    /// Sense `i_s / V_d` (zero rate).
    pub sense: c64,
    /// Sense-mode transmission: driven and read along the sense direction (`i_s / V`).
    pub sense_mode: c64,
}

/// Frequency response over `n ≥ 2` equally spaced frequencies in `[f_lo, f_hi]` (Hz).
pub fn sweep(
    model: &DeviceModel,
    setting: &Setting,
    f_lo: f64,
    f_hi: f64,
    n: usize,
) -> Result<Vec<SweepPoint>, GyroError> {
    if !(f_lo.is_finite() && f_hi.is_finite() && f_lo > 0.0 && f_hi > f_lo) || n < 2 {
        return Err(GyroError::BadSweep {
            f_lo,
            f_hi,
            points: n,
        });
    }
    let r = model.resonator(setting)?;
    // Sense-mode port: force along the sense direction with the drive transduction.
    let s_dir = model.sense_pair().virtual_electrode(setting.alpha_out);
    let f_sense: Vec<c64> = s_dir
        .iter()
        .map(|&x| c64::new(model.eta_d() * x, 0.0))
        .collect();
    (0..n)
        .map(|k| {
            let f = f_lo + (f_hi - f_lo) * k as f64 / (n - 1) as f64;
            let w = 2.0 * PI * f;
            let resp = r.response(w, 0.0)?;
            let xs = r.solve(w, 0.0, &f_sense)?;
            let vs = xs
                .iter()
                .zip(&r.sense)
                .fold(c64::new(0.0, 0.0), |acc, (x, cs)| acc + *x * *cs);
            Ok(SweepPoint {
                f_hz: f,
                drive: resp.pickoff,
                sense: resp.sense,
                sense_mode: c64::new(0.0, w) * vs,
            })
        })
        .collect()
}
