//! The closed-form noise budget a designer reads before simulating: the angle-random-walk
//! and bias-instability contributions of each named source at the operating point of a
//! configuration (the CLI's `eigengyro noise-budget`).
//!
//! # Angle random walk
//! All PSDs one-sided. The Brownian force on the sense mode (PSD `4 k_B T c_s`) and the
//! Coriolis force `2 m A_g Ω v_d` (`v_d` the drive velocity amplitude) reach the sense
//! current through the same transfer, and the in-phase demodulation keeps half of the
//! band-pass power in twice its density, so the noise-equivalent rate is
//!
//! ```text
//! S_B = 8 k_B T c_s / (2 m A_g v_d)²,    S_i→Ω = 2 S_i / SF²      ((rad/s)²/Hz)
//! ```
//!
//! (the first is the paper's `8 k_B T R_m (ω/(2 Q A_g V_d))²` for equal Q; `S_i` the
//! sense-amplifier current noise, an input solved from the paper's 0.86 deg/√h). A white
//! rate of one-sided PSD `S` is an ARW of `√(S/2)` (IEEE Std 952's two-sided coefficient),
//! printed in deg/√h.
//!
//! # Bias instability
//! Each flicker source as its IEEE 952 coefficient `B` (Allan floor `0.664 B`), added in
//! variance:
//!
//! - NCO phase noise: the residual quadrature `Ω_q` at the operating point (coefficient
//!   rounding and feedthrough) rotated by the phase jitter, `B_φ = |Ω_q| √(π S_φ(1 Hz))`
//!   ([`noise_model`](crate::noise_model));
//! - temperature drift: the zero-rate output's temperature coefficient `∂Ω₀/∂T` (by
//!   analysis at `T ± 1 K` with the setting held, the split drifting with Fig. 6's curve)
//!   times a temperature flicker coefficient `B_T` (K) — 0 at a held temperature, which is
//!   what the closed loop simulates unless the temperature input moves;
//! - excess electronics flicker `bias_instability`: the remainder the named mechanisms do not
//!   explain (the paper: "limited by the excess noise of the discrete electronics").

use crate::analysis::{Conditions, OperatingPoint};
use crate::calibrate::calibrate_for;
use crate::closed_loop::{GyroConfig, Inputs};
use crate::device::Gyroscope;
use crate::error::GyroError;
use crate::params::K_BOLTZMANN;

/// deg/h per rad/s.
const DPH: f64 = 180.0 / std::f64::consts::PI * 3600.0;

/// The budget (module docs); rates in deg/h, ARW in deg/√h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseBudget {
    /// ARW of the Brownian force noise (deg/√h).
    pub arw_brownian: f64,
    /// ARW of the sense-amplifier current noise (deg/√h).
    pub arw_sense_amplifier: f64,
    /// Root sum of squares (deg/√h).
    pub arw_total: f64,
    /// Bias instability from the NCO phase noise on the residual quadrature (deg/h).
    pub bi_phase_noise: f64,
    /// Bias instability from a temperature flicker of `temperature_flicker_k` (deg/h).
    pub bi_temperature_drift: f64,
    /// The excess electronics flicker `bias_instability` (deg/h).
    pub bi_excess_flicker: f64,
    /// Root sum of squares (deg/h).
    pub bi_total: f64,
    /// What they were computed from.
    pub used: BudgetInputs,
}

/// The values a [`NoiseBudget`] used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetInputs {
    /// Die temperature (K).
    pub temperature: f64,
    /// Sense mode damping `c_s` (N s/m).
    pub sense_damping: f64,
    /// Drive velocity amplitude (m/s).
    pub drive_velocity: f64,
    /// Scale factor (A s/rad).
    pub scale_factor: f64,
    /// `sense_current_noise` (A/√Hz).
    pub sense_current_noise: f64,
    /// Residual quadrature at the operating point (deg/s).
    pub quadrature_dps: f64,
    /// `nco_phase_noise` (rad²/Hz at 1 Hz).
    pub nco_phase_noise: f64,
    /// Temperature coefficient of the zero-rate output (deg/h per K).
    pub bias_tc_dph_per_k: f64,
    /// Temperature flicker coefficient (K).
    pub temperature_flicker_k: f64,
    /// `bias_instability` (deg/h).
    pub bias_instability_dph: f64,
    /// Brownian noise-equivalent rate, one-sided (deg/h/√Hz).
    pub brownian_ner_dph_rthz: f64,
}

/// ARW (deg/√h) of a white rate of one-sided PSD `s` ((rad/s)²/Hz).
pub fn arw_deg_rt_h(s: f64) -> f64 {
    (0.5 * s).sqrt() * DPH / 60.0
}

/// The budget of `config` at the operating point of `inputs` (auto-aligned or as the inputs
/// set it, coefficients on their grids), with a temperature flicker `temperature_flicker_k`.
pub fn noise_budget(
    config: &GyroConfig,
    inputs: &Inputs,
    temperature_flicker_k: f64,
) -> Result<NoiseBudget, GyroError> {
    GyroError::check_non_negative("temperature_flicker_K", temperature_flicker_k)?;
    config.noise.validate()?;
    let gyro = Gyroscope::new(config.device)?;
    let el = &config.electronics;
    let t = inputs.temperature;
    let cond = inputs.conditions(el);
    let at = |temp: f64| -> Result<(OperatingPoint, f64), GyroError> {
        let model = gyro.model(temp)?;
        let cal = calibrate_for(&model, &el.resolution())?;
        let setting = el.applied_setting(cal.setting, inputs.requested_setting());
        let c = Conditions {
            temperature: temp,
            ..cond
        };
        let op = OperatingPoint::new(&model, setting, &cal)?;
        let sf = op.scale_factor(&c)?;
        Ok((op, sf))
    };
    let (op, sf) = at(t)?;
    let p = gyro.params();
    let d = p.derived(t);
    let x = op.resonator.response(op.omega_drive, 0.0)?.displacement;
    let drive_velocity =
        op.omega_drive * inputs.drive_voltage * x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let c_s = d.c_modes[1];
    let coriolis = 2.0 * p.effective_mass * p.angular_gain * drive_velocity;
    let s_b = 8.0 * K_BOLTZMANN * t * c_s / (coriolis * coriolis);
    let s_i = config.noise.sense_current_noise;
    let s_a = 2.0 * s_i * s_i / (sf * sf);
    let zq = op.zero_rate_output(&cond).1;
    let quad = zq / sf;
    let b_phi = quad.abs() * (std::f64::consts::PI * config.noise.nco_phase_noise).sqrt();
    // ∂Ω₀/∂T with the setting held (the calibration at T, the device at T ± 1 K).
    let tc = {
        let model = |temp: f64| gyro.model(temp);
        let zro = |temp: f64| -> Result<f64, GyroError> {
            let m = model(temp)?;
            let cal = calibrate_for(&m, &el.resolution())?;
            let o = OperatingPoint::new(&m, op.setting, &cal)?;
            let c = Conditions {
                temperature: temp,
                ..cond
            };
            Ok(o.zero_rate_output(&c).0 / sf)
        };
        (zro(t + 1.0)? - zro(t - 1.0)?) / 2.0
    };
    // The sources at their configured levels whether `noise` is on or not (what a run with
    // noise on would show); `brownian_noise = false` removes the Brownian term.
    let arw_b = if config.noise.brownian {
        arw_deg_rt_h(s_b)
    } else {
        0.0
    };
    let arw_a = arw_deg_rt_h(s_a);
    let bi_phi = b_phi * DPH;
    let bi_t = tc.abs() * temperature_flicker_k * DPH;
    let bi_x = config.noise.bias_instability * DPH;
    Ok(NoiseBudget {
        arw_brownian: arw_b,
        arw_sense_amplifier: arw_a,
        arw_total: arw_b.hypot(arw_a),
        bi_phase_noise: bi_phi,
        bi_temperature_drift: bi_t,
        bi_excess_flicker: bi_x,
        bi_total: (bi_phi * bi_phi + bi_t * bi_t + bi_x * bi_x).sqrt(),
        used: BudgetInputs {
            temperature: t,
            sense_damping: c_s,
            drive_velocity,
            scale_factor: sf,
            sense_current_noise: s_i,
            quadrature_dps: quad.to_degrees(),
            nco_phase_noise: config.noise.nco_phase_noise,
            bias_tc_dph_per_k: tc * DPH,
            temperature_flicker_k,
            bias_instability_dph: config.noise.bias_instability * DPH,
            brownian_ner_dph_rthz: s_b.sqrt() * DPH,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise_model::brownian_rate_psd;
    use crate::params::DeviceParams;

    fn noisy(device: DeviceParams) -> GyroConfig {
        GyroConfig {
            device,
            ..GyroConfig::default()
        }
    }

    /// On the ideal device (equal Q, no feedthrough) the Brownian term is the paper's closed
    /// form `8 k_B T R_m (ω/(2 Q A_g V_d))²` (24.6 deg/h/√Hz) to the ~1e-4 of the matched
    /// pair's drive frequency against `ω₀`.
    #[test]
    fn brownian_term_is_the_closed_form_on_the_ideal_device() {
        let b = noise_budget(&noisy(DeviceParams::ideal()), &Inputs::default(), 0.0).unwrap();
        let w = std::f64::consts::TAU * 3.15e6;
        let s = brownian_rate_psd(300.0, 1082.0, w, 6300.0, 0.876, 0.09);
        let ner = s.sqrt() * DPH;
        assert!(
            (b.used.brownian_ner_dph_rthz / ner - 1.0).abs() < 2e-4,
            "{}",
            b.used.brownian_ner_dph_rthz
        );
        assert!((b.arw_brownian - ner / 2f64.sqrt() / 60.0).abs() < 1e-3);
    }

    /// The default device: the ARW near the paper's 0.86 (the sense-amplifier noise was
    /// solved from it), the bias instability the excess flicker's 125 deg/h with the phase
    /// noise's share on the residual quadrature; both move as the physics says.
    #[test]
    fn default_budget_and_its_sensitivities() {
        let cfg = noisy(DeviceParams::default());
        let b = noise_budget(&cfg, &Inputs::default(), 0.0).unwrap();
        assert!((b.arw_total / 0.86 - 1.0).abs() < 0.1, "{}", b.arw_total);
        assert!((b.bi_total / 125.0 - 1.0).abs() < 0.01, "{}", b.bi_total);
        assert!(b.bi_phase_noise > 0.0 && b.bi_temperature_drift == 0.0);
        // Phase noise 100× → B_φ 10×.
        let mut loud = cfg.clone();
        loud.noise.nco_phase_noise *= 100.0;
        let l = noise_budget(&loud, &Inputs::default(), 0.0).unwrap();
        assert!((l.bi_phase_noise / b.bi_phase_noise - 10.0).abs() < 1e-9);
        // Exact coefficients: only the feedthrough's quadrature is left to convert.
        let mut exact = cfg.clone();
        exact.electronics.alpha_resolution = 0.0;
        let e = noise_budget(&exact, &Inputs::default(), 0.0).unwrap();
        assert!(e.bi_phase_noise < b.bi_phase_noise);
        // A temperature flicker turns the zero-rate output's temperature coefficient into BI.
        let t = noise_budget(&cfg, &Inputs::default(), 0.1).unwrap();
        assert!((t.bi_temperature_drift - 0.1 * t.used.bias_tc_dph_per_k.abs()).abs() < 1e-9);
        assert!(t.used.bias_tc_dph_per_k != 0.0);
    }
}
