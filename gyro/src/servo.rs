//! The mode-matching servo (beyond the paper, which tuned by hand): a pilot tone on the
//! sense mode and a lock-in on the rate channel keep the drive and sense eigenfrequencies
//! matched while the temperature moves, by adjusting the displacement-feedback gain.
//!
//! # Method
//! The pilot-tone method of Ezekwe and Boser (C. D. Ezekwe, B. E. Boser, "A Mode-Matching
//! ΣΔ Closed-Loop Vibratory Gyroscope Readout Interface With a 0.004°/s/√Hz Noise Floor Over
//! a 50 Hz Band", IEEE JSSC 43(12), 2008): two tones placed symmetrically about the drive
//! frequency on the sense mode respond with equal amplitude only when the sense resonance
//! sits on the drive frequency. Here the two tones are the sidebands `ω ± ω_p` of a pilot
//! force amplitude-modulated at `ω_p = 2π servo_pilot_hz`, applied through the drive pair
//! along `v_p`, the direction orthogonal to `u_in` (on the sense mode when aligned), in phase
//! with the drive *displacement* (the displacement signal `w` of the tuning loop, see
//! [`device`](crate::device), "Servo pilot"):
//!
//! ```text
//! f_p(t) = −p(t) k_ref v_p (u_out · q),   p(t) = p₀ cos(ω_p t),   p₀ = servo_pilot_amplitude
//! ```
//!
//! At mode matching the sense envelope `A` obeys `A' = −σA + F/(2jωm)` (`σ = ω/2Q_s`): the
//! response to a force of fixed phase stays on one line, the quadrature channel (the force
//! follows the displacement, 90° from the Coriolis force) — the rate channel sees nothing of
//! the pilot. A detuning `Δ = ω_s − ω` rotates part of it into the in-phase channel,
//! `A₁ = −jΔ A₀/(s + σ)`: a tone at `ω_p` in the rate channel, proportional to `Δ` with its
//! sign, shaped by `H(s) = σ²/(s + σ)²` and the output filter. A lock-in demodulates the
//! in-phase sense current (high-passed at `ω_p/4` to remove the rate and bias) against
//! `cos(ω_p t + arg H)`, and an integrator moves the tuning gain against the result:
//!
//! ```text
//! e = mean over the step of HP[I_s](τ) · cos(ω_p t + arg H(jω_p)),    δg' = −K e
//! ```
//!
//! The loop gain: a gain change `δg` moves the drive mode (`Δω/ω = δg/2`) and the in-phase
//! tone by `S δg` (`S = ∂I_s/∂g` at the pilot amplitude, computed in the frequency domain at
//! initialization, sign included), so `e = ½ S |H| δg` and `K = 2π servo_bandwidth_hz · 2 /
//! (S |H|)` makes the servo a first-order loop of that bandwidth. `δg` (the servo state) is
//! added to the calibrated (or input) gain and quantized with `tuning_gain_resolution`, as
//! the interface applies it; it is updated at every communication point from the step's
//! lock-in integral (exact over the step: an ODE state), so the servo is independent of how
//! the steps are cut, to the one-step delay of a digital controller.
//!
//! It works with exact coefficients (no quadrature needed: the pilot is the measured signal).
//! With quantized `α` the null of the lock-in is the avoided crossing's smallest split
//! (see [`calibrate`](crate::calibrate)). Costs: the pilot appears in the quadrature
//! channel (`p₀ ω/(2 A_g)` in rate units, 65 deg/s at the default), and rate content near
//! `servo_pilot_hz` disturbs the lock-in. A quadrature-nulling loop on `α` is not modelled.
//! Envelope fidelity only (the carrier fidelity refuses `servo`).

use crate::analysis::OperatingPoint;
use crate::calibrate::Calibration;
use crate::contract::Numeric;
use crate::device::{DeviceModel, Setting};
use crate::error::{Expected, GyroError, Rule};
use crate::response::demodulate;
use faer::c64;
use std::f64::consts::TAU;

/// Whether the servo runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ModeMatching {
    /// The tuning gain stays where calibration (or the input) put it (the paper's device).
    #[default]
    Off,
    /// The pilot-tone servo of the module docs.
    Servo,
}

impl ModeMatching {
    /// The contract names, in the order of the variants (the enumeration's item indices).
    pub const ITEMS: &'static [&'static str] = &["off", "servo"];

    /// The item index (`off` 0, `servo` 1).
    pub fn index(self) -> u8 {
        match self {
            ModeMatching::Off => 0,
            ModeMatching::Servo => 1,
        }
    }

    /// The mode of an item index.
    pub fn from_index(index: u8) -> Option<ModeMatching> {
        match index {
            0 => Some(ModeMatching::Off),
            1 => Some(ModeMatching::Servo),
            _ => None,
        }
    }
}

impl std::str::FromStr for ModeMatching {
    type Err = GyroError;
    fn from_str(s: &str) -> Result<Self, GyroError> {
        match s {
            "off" => Ok(ModeMatching::Off),
            "servo" => Ok(ModeMatching::Servo),
            _ => Err(GyroError::Unparsable {
                name: "mode_matching",
                text: s.to_owned(),
                expected: Expected::OneOf(ModeMatching::ITEMS),
            }),
        }
    }
}

/// The servo's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoConfig {
    /// Off or servo.
    pub mode: ModeMatching,
    /// Pilot modulation frequency `f_p` (Hz).
    pub pilot_hz: f64,
    /// Pilot amplitude `p₀` (relative to `k_ref`).
    pub pilot_amplitude: f64,
    /// Closed-loop bandwidth of the servo (Hz), below `f_p / 4`.
    pub bandwidth_hz: f64,
}

impl Default for ServoConfig {
    /// The start values of the contract table: off; when on, a 20 Hz pilot of `1e-7`
    /// (65 deg/s in the quadrature channel) and a 2 Hz loop (stated levels: a slow pilot
    /// keeps `H` near 1, the loop follows a 0.4 K/s temperature ramp to < 0.1 ppm).
    fn default() -> Self {
        ServoConfig {
            mode: ModeMatching::from_index(Numeric::ModeMatching.start() as u8).unwrap_or_default(),
            pilot_hz: Numeric::ServoPilotHz.start(),
            pilot_amplitude: Numeric::ServoPilotAmplitude.start(),
            bandwidth_hz: Numeric::ServoBandwidthHz.start(),
        }
    }
}

impl ServoConfig {
    /// Check the values against the contract table, then (with the servo on) the bandwidth
    /// against the pilot.
    pub fn validate(&self) -> Result<(), GyroError> {
        for (f, v) in [
            (Numeric::ServoPilotHz, self.pilot_hz),
            (Numeric::ServoPilotAmplitude, self.pilot_amplitude),
            (Numeric::ServoBandwidthHz, self.bandwidth_hz),
        ] {
            f.entry().check(v)?;
        }
        // The lock-in averages over the pilot's periods: the loop must be slower (a rule,
        // when the servo runs).
        if self.active() && self.bandwidth_hz >= 0.25 * self.pilot_hz {
            return Err(GyroError::Inconsistent {
                name: "servo_bandwidth_hz",
                value: self.bandwidth_hz,
                other: "servo_pilot_hz",
                other_value: self.pilot_hz,
                rule: Rule::ServoBelowPilot,
            });
        }
        Ok(())
    }

    /// Whether the servo runs.
    pub fn active(&self) -> bool {
        self.mode == ModeMatching::Servo
    }
}

/// The servo's constants, fixed at initialization (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoDesign {
    /// `ω_p` (rad/s).
    pub omega_p: f64,
    /// `p₀`.
    pub amplitude: f64,
    /// Reference phase `arg H(jω_p)` of the lock-in (rad).
    pub ref_phase: f64,
    /// Corner of the lock-in's input high-pass, `ω_p / 4` (rad/s).
    pub omega_hp: f64,
    /// Integrator gain `K` (1 per ampere-second).
    pub gain: f64,
}

/// The in-phase channel's transfer from the pilot's detuning tone: the sense mode's double
/// pole `σ²/(s + σ)²`, the lock-in high-pass `s/(s + ω_h)` and the output filter (module
/// docs), at `s = jω_p`.
fn tone_transfer(omega_p: f64, sigma: f64, omega_hp: f64, omega_f: f64) -> c64 {
    let one = c64::new(1.0, 0.0);
    let s = c64::new(0.0, omega_p);
    let mech = c64::new(sigma, 0.0) / (s + sigma);
    let hp = s / (s + omega_hp);
    let lpf = c64::new(omega_f * omega_f, 0.0)
        / c64::new(
            omega_f * omega_f - omega_p * omega_p,
            2f64.sqrt() * omega_f * omega_p,
        );
    mech * mech * hp * lpf * one
}

/// The servo's constants for a device at its operating `setting` (module docs): the
/// in-phase slope `S` by a central difference of the frequency-domain response to the pilot
/// (step `1e-8` of gain, ~0.005 ppm, where the tone is linear in `δg` to ~1e-4), the sense
/// mode's `σ` from its natural frequency and Q (`q_sense`).
pub fn design(
    model: &DeviceModel,
    cal: &Calibration,
    setting: Setting,
    cfg: &ServoConfig,
    drive_voltage: f64,
    sense_phase_deg: f64,
    lpf_cutoff_hz: f64,
    q_sense: f64,
) -> Result<ServoDesign, GyroError> {
    cfg.validate()?;
    let dg = 1e-8;
    let inphase = |g: f64| -> Result<f64, GyroError> {
        let s = Setting {
            tuning_gain: g,
            ..setting
        };
        let op = OperatingPoint::new(model, s, cal)?;
        let r = model.resonator_with_pilot(&s, cfg.pilot_amplitude)?;
        let x = r.response(op.omega_drive, 0.0)?;
        Ok(drive_voltage * demodulate(x.sense, sense_phase_deg.to_radians()).0)
    };
    let g = setting.tuning_gain;
    let slope = (inphase(g + dg)? - inphase(g - dg)?) / (2.0 * dg);
    let omega_p = TAU * cfg.pilot_hz;
    let omega_s = TAU * cal.fabricated_hz[1];
    let sigma = omega_s / (2.0 * q_sense);
    let omega_hp = 0.25 * omega_p;
    let h = tone_transfer(omega_p, sigma, omega_hp, TAU * lpf_cutoff_hz);
    let gain = TAU * cfg.bandwidth_hz * 2.0 / (slope * h.norm());
    if !(gain.is_finite() && gain != 0.0) {
        return Err(GyroError::NoServoSignal { slope });
    }
    Ok(ServoDesign {
        omega_p,
        amplitude: cfg.pilot_amplitude,
        ref_phase: h.arg(),
        omega_hp,
        gain,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tone transfer is 1 at DC without the high-pass and the filter, and its phase is
    /// the double pole's `−2 atan(ω/σ)` alone when the other two are far away.
    #[test]
    fn tone_transfer_limits() {
        let sigma = 1571.0;
        let h = tone_transfer(1e-9, sigma, 1e-21, 1e12);
        assert!((h.norm() - 1.0).abs() < 1e-9 && h.arg().abs() < 1e-9);
        let w = 2.0 * std::f64::consts::PI * 20.0;
        let h = tone_transfer(w, sigma, 1e-12 * w, 1e12);
        assert!(
            (h.arg() + 2.0 * (w / sigma).atan()).abs() < 1e-9,
            "{}",
            h.arg()
        );
        assert!((h.norm() - 1.0 / (1.0 + (w / sigma).powi(2))).abs() < 1e-9);
    }

    #[test]
    fn names_and_bad_values() {
        assert_eq!(
            "servo".parse::<ModeMatching>().unwrap(),
            ModeMatching::Servo
        );
        assert!("on".parse::<ModeMatching>().is_err());
        for i in 0..2 {
            assert_eq!(ModeMatching::from_index(i).unwrap().index(), i);
        }
        let bad = ServoConfig {
            bandwidth_hz: 10.0,
            mode: ModeMatching::Servo,
            ..ServoConfig::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("servo_bandwidth_hz"));
    }
}
