//! The device figures of the paper, computed from the model by modal analysis and complex
//! linear solves (see [`response`](super::response) for the equations).
//!
//! | figure | how |
//! |---|---|
//! | eigenfrequencies, eigen axis, split | modal analysis of `(M, K)` |
//! | best `α_in`, `α_out`, tuning gain, split after tuning | [`calibrate`](mod@super::calibrate) |
//! | quadrature reduction | motional `|Y_s|` at the drive resonance (no tuning, `Ω = 0`), `α = 1` against `α` off the closed form by the coefficient grid: RMS over the quantization cell (below) |
//! | scale factor | `V_d · H(0)`, the in-phase sense current per rad/s at the drive resonance |
//! | rate bandwidth | first `ω_m` with `|H(ω_m)| = |H(0)|/√2` |
//! | mechanical bandwidth | full width between the half-power points of `|Y_d|` |
//! | motional resistance | `1/|Y_d|` at the drive resonance |
//! | TCF | drive-mode frequency at `T ± 10 K` |
//! | in-phase error, quadrature error | in-phase and quadrature sense current at `Ω = 0` (feedthrough included), over the scale factor |
//! | drive S21 peak | [`transmission`](crate::transmission) at the calibrated drive resonance, 50 Ω ports |
//! | kinetic energy | drive-mode kinetic energy `¼ m ω² |X|²` (time average) at the operating point |
//!
//! Closed forms to compare with: the mode-matched scale factor
//! `2 A_g Q V_d (η_s/η_d) / (ω₀ R_m)`, bandwidths `f₀/2Q` and `f₀/Q`, and the in-phase error
//! `c_sd / g_sd` with the modal cross-damping `c_sd = φ_sᵀ C φ_d` and Coriolis coupling
//! `g_sd = φ_sᵀ G φ_d` (for the 2-DOF device `c₁₂/(2 m A_g)` when the modes lie on the
//! electrode axes).
//!
//! Closed forms to compare with for the default device: with `R_m` the drive mode's motional
//! resistance (`η_d² = c_d/R_m`), the mode-matched scale factor is
//! `2 A_g V_d (η_s/η_d) m η_d² / (c_d c_s) = 2 A_g Q_s V_d (η_s/η_d)/(ω_s R_m)` — the *sense*
//! mode's Q — and the bandwidths are `f/2Q_s` and `f/Q_d`.
//!
//! # Quadrature reduction at a coefficient resolution
//! The figure is a property of the interface's resolution `r`, not of one rounding: the
//! two potentiometers set `α_in`, `α_out` each somewhere in its quantization cell around the
//! closed-form value, so the figure is the ratio of the zero-rate output as fabricated to its
//! **RMS over the cell**, `α_in = α_in* + e_in`, `α_out = α_out* + e_out`, `e` independent and
//! uniform on `[−r/2, r/2]`:
//!
//! ```text
//! QR(r) = 10 log₁₀ ( |Z(α = 1)|² / E|Z(α* + e)|² ),
//! ```
//!
//! `E` by a 3 × 3 Gauss–Legendre rule (exact for `|Z|²` quadratic in `e`, which it is to
//! `O(e³)`). `Z` is the motional sense current: the feedthrough is an electrical coupling that
//! eigenmode operation does not address (reported on its own as part of the quadrature error).
//! `QR` grows as `r` shrinks (`E|Z|² ∝ r²`: 6 dB per halving) and at `r = 0` is the
//! floating-point limit (~250 dB): the calibrated virtual electrodes lie on the computed
//! eigenmodes to rounding. The device's own rounding (`quadrature_reduction_applied_db`) and
//! the exact figure (`quadrature_reduction_exact_db`) are reported beside it.
//!
//! # Kinetic energy
//! The drive-mode kinetic energy is reported as the **time average** `E = ¼ m ω² |X|²` of the
//! motion `q = Re(X e^{jωt})` (its peak `½ m ω² |X|²` is twice it). In those terms the
//! one-sided Brownian noise-equivalent rate is `S_B = k_B T ω / (2 Q_s A_g² E)`: the paper's
//! 0.593 nJ and 24.7 (deg/h)/√Hz agree only if its "maximum kinetic energy" is this time
//! average (as a peak, 0.593 nJ would give 34.9 (deg/h)/√Hz); the model's operating point
//! (90 mV, 1082 Ω, Q 6300) gives ≈ 0.6 nJ time-averaged, 1.2 nJ peak.

use crate::calibrate::{calibrate_for, Calibration, Resolution};
use crate::contract::{Electronic, Input, TUNING_GAIN_MAX};
use crate::device::{DeviceModel, Gyroscope, Ports, Resonator, Setting};
use crate::error::GyroError;
use crate::response::demodulate;
use crate::transmission::transmission;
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
    /// Quadrature zero-rate error at the calibrated point, feedthrough included (deg/s).
    pub quadrature_error_dps: f64,
    /// Quadrature reduction with exact coefficients (dB, the floating-point limit).
    pub quadrature_reduction_exact_db: f64,
    /// Quadrature reduction at this device's rounding of the coefficients (dB).
    pub quadrature_reduction_applied_db: f64,
    /// `|S₂₁|` drive to pickoff between 50 Ω ports at the calibrated drive resonance (dB).
    pub drive_s21_peak_db: f64,
    /// Drive-mode kinetic energy, time average `¼ m ω² |X|²` (J).
    pub kinetic_energy: f64,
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
    let sf = tuned.scale_factor(c)?;
    let qr = quadrature_reduction(model, cal, c.alpha_resolution)?;
    let (inphase, quadrature) = tuned.zero_rate_output(c);
    let peak = transmission(model, &cal.setting, tuned.omega_drive / (2.0 * PI))?;
    let kinetic = {
        let x = tuned
            .resonator
            .response(tuned.omega_drive, 0.0)?
            .displacement;
        let w = tuned.omega_drive * c.drive_voltage;
        let m = model.mass();
        let n = model.dim();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += m[(i, j)] * (x[i].conj() * x[j]).re;
            }
        }
        0.25 * w * w * e
    };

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
        quadrature_reduction_db: qr.rms_db,
        scale_factor_na_per_dps: sf * NA_PER_DPS,
        bandwidth_hz: tuned.rate_bandwidth_hz(c)?,
        scale_factor_fabricated_na_per_dps: fabricated.scale_factor(c)? * NA_PER_DPS,
        mechanical_bandwidth_hz: tuned.mechanical_bandwidth_hz()?,
        motional_resistance_ohm: 1.0 / tuned.pickoff.norm(),
        tcf_ppm_per_k: tcf,
        in_phase_error_dps: (inphase / sf).to_degrees(),
        quadrature_error_dps: (quadrature / sf).to_degrees(),
        quadrature_reduction_exact_db: qr.exact_db,
        quadrature_reduction_applied_db: qr.applied_db,
        drive_s21_peak_db: peak.drive_db(),
        kinetic_energy: kinetic,
    })
}

/// The quadrature reduction of a device at a coefficient resolution (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadratureReduction {
    /// RMS over the quantization cell (dB): the figure of the resolution.
    pub rms_db: f64,
    /// With exact coefficients (dB).
    pub exact_db: f64,
    /// At the calibration's own coefficients (dB).
    pub applied_db: f64,
}

/// The quadrature reduction of `model` (calibrated by `cal`, whose `alpha_exact` are the
/// closed-form coefficients) at `resolution` (module docs).
pub fn quadrature_reduction(
    model: &DeviceModel,
    cal: &Calibration,
    resolution: f64,
) -> Result<QuadratureReduction, GyroError> {
    GyroError::check_non_negative("alpha_resolution", resolution)?;
    // The motional sense current: no port couplings.
    let motional = model.clone().with_ports(Ports::default())?;
    let z = |alpha_in: f64, alpha_out: f64| -> Result<f64, GyroError> {
        let s = Setting {
            alpha_in,
            alpha_out,
            tuning_gain: 0.0,
        };
        Ok(OperatingPoint::new(&motional, s, cal)?.sense.norm())
    };
    let fab = z(1.0, 1.0)?;
    let [a_in, a_out] = cal.alpha_exact;
    let exact = z(a_in, a_out)?;
    let applied = z(cal.setting.alpha_in, cal.setting.alpha_out)?;
    let rms = if resolution > 0.0 {
        // 3-point Gauss–Legendre on [−r/2, r/2], weights normalized to a mean.
        let x = 0.5 * resolution * (0.6f64).sqrt();
        let nodes = [(-x, 5.0 / 18.0), (0.0, 8.0 / 18.0), (x, 5.0 / 18.0)];
        let mut mean2 = 0.0;
        for (ei, wi) in nodes {
            for (eo, wo) in nodes {
                let v = z(a_in + ei, a_out + eo)?;
                mean2 += wi * wo * v * v;
            }
        }
        mean2.sqrt()
    } else {
        exact
    };
    let ratio_db = |den: f64| 20.0 * (fab / den.max(f64::MIN_POSITIVE)).log10();
    Ok(QuadratureReduction {
        rms_db: ratio_db(rms),
        exact_db: ratio_db(exact),
        applied_db: ratio_db(applied),
    })
}

/// Closed-form mode-matched scale factor (A/(rad/s)) of the default roles (eigenmode 1
/// drives, eigenmode 2 senses): `2 A_g V_d (η_s/η_d) m η_d² / (c₁ c₂)`, which at `T_ref` is
/// `2 A_g Q₂ V_d (η_s/η_d)/(ω₂ R_m)` (module docs); with equal Q the paper's
/// `2 A_g Q V_d (η_s/η_d)/(ω₀ R_m)`.
pub fn scale_factor_closed_form(gyro: &Gyroscope, c: &Conditions) -> f64 {
    let p = gyro.params();
    let d = p.derived(c.temperature);
    2.0 * p.angular_gain
        * c.drive_voltage
        * p.sense_coupling_ratio
        * p.effective_mass
        * d.eta_d
        * d.eta_d
        / (d.c_modes[0] * d.c_modes[1])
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
