//! Device parameters, their defaults (the paper's simulated device), validation, and the
//! quantities derived from them.
//!
//! # Derived quantities
//! With `ω₀ = 2π f₀` at the reference temperature `T_ref = 300 K`:
//!
//! ```text
//! k = m ω₀²,   c = m ω₀ / Q,   η_d = sqrt(c / R_m),   η_s = r_s η_d
//! ```
//!
//! where `R_m` is the motional resistance of one electrode pair and `r_s` the sense coupling
//! ratio (two pairs read differentially: 2). The as-fabricated stiffness mismatch is given as
//! the split `s = (f₂ − f₁)/f₀` and the angle `ψ` of eigenmode 1 (the lower one) from electrode
//! axis `e_a`. With `r = sqrt(Δk² + k₁₂²)`, Eq. 5 gives `f₁,₂ = f₀ sqrt(1 ∓ r/k)`, so
//!
//! ```text
//! sqrt(1 + ρ) − sqrt(1 − ρ) = s   ⇔   ρ = r/k = s sqrt(1 − s²/4)
//! Δk = r cos 2ψ,   k₁₂ = −r sin 2ψ            (eigenvector of Eq. 6: φ₁ ∝ (cos ψ, sin ψ))
//! ```
//!
//! and back: `r = hypot(Δk, k₁₂)`, `ψ = −½ atan2(k₁₂, Δk)`, `s = sqrt(1+r/k) − sqrt(1−r/k)`.
//!
//! Damping: `Δc = c · q_mismatch / 2` (so that `(Q_b − Q_a)/Q ≈ q_mismatch` — axis `a` is the
//! better-damped one for a positive value; note `c₁₁ = c − Δc`) and `c₁₂ = c · cross_damping`,
//! both in the electrode frame of Eq. 2.
//!
//! Temperature: both natural frequencies scale by `1 + TCF (T − T_ref)`, so `K` scales by its
//! square; `Q` is held constant, so `c` scales by the same first power as the frequencies.

use crate::contract::Device;
use crate::error::{GyroError, Rule};

/// Reference temperature of the parameters (K).
pub const T_REF: f64 = 300.0;

/// Boltzmann constant (J/K).
pub const K_BOLTZMANN: f64 = 1.380_649e-23;

/// Physical description of the 2-DOF gyroscope (SI units unless the name says otherwise).
///
/// Field names are the FMU parameter names of the interface contract.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceParams {
    /// Nominal resonance frequency `f₀` (Hz) at `T_ref`.
    pub f0: f64,
    /// Quality factor `Q` of both modes.
    pub quality_factor: f64,
    /// As-fabricated split `(f₂ − f₁)/f₀` in ppm (≥ 0).
    pub split_ppm: f64,
    /// Angle of eigenmode 1 from electrode axis `e_a` in the modal plane (degrees).
    pub misalignment_deg: f64,
    /// Damping mismatch `2 Δc / c` in ppm.
    pub q_mismatch_ppm: f64,
    /// Cross-damping `c₁₂ / c` in ppm.
    pub cross_damping_ppm: f64,
    /// Angular gain `A_g` of the Coriolis coupling.
    pub angular_gain: f64,
    /// Effective (modal) mass `m` (kg).
    pub effective_mass: f64,
    /// Motional resistance `R_m` of one electrode pair (Ω).
    pub motional_resistance: f64,
    /// `η_s / η_d`.
    pub sense_coupling_ratio: f64,
    /// Angle `θ` between the two electrodes of a pair in the modal plane (degrees).
    pub electrode_pair_angle_deg: f64,
    /// Temperature coefficient of frequency (ppm/K).
    pub tcf_ppm_per_k: f64,
}

impl Default for DeviceParams {
    /// The paper's simulated device (DESIGN.md section 6): the start values of the
    /// contract table.
    fn default() -> Self {
        let mut p = DeviceParams {
            f0: 0.0,
            quality_factor: 0.0,
            split_ppm: 0.0,
            misalignment_deg: 0.0,
            q_mismatch_ppm: 0.0,
            cross_damping_ppm: 0.0,
            angular_gain: 0.0,
            effective_mass: 0.0,
            motional_resistance: 0.0,
            sense_coupling_ratio: 0.0,
            electrode_pair_angle_deg: 0.0,
            tcf_ppm_per_k: 0.0,
        };
        for f in Device::ALL {
            *p.field_mut(f) = f.start();
        }
        p
    }
}

/// Stiffness perturbation in the electrode frame: `K = k I + [[−Δk, k₁₂], [k₁₂, Δk]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessMismatch {
    /// `Δk` (N/m).
    pub dk: f64,
    /// `k₁₂` (N/m).
    pub k12: f64,
}

impl StiffnessMismatch {
    /// `Δk`, `k₁₂` from the split (ppm) and the angle of eigenmode 1 (degrees), for a nominal
    /// stiffness `k`.
    pub fn from_split(k: f64, split_ppm: f64, misalignment_deg: f64) -> Self {
        let s = split_ppm * 1e-6;
        let r = k * s * (1.0 - 0.25 * s * s).sqrt();
        let two_psi = 2.0 * misalignment_deg.to_radians();
        StiffnessMismatch {
            dk: r * two_psi.cos(),
            k12: -r * two_psi.sin(),
        }
    }

    /// Back to `(split_ppm, misalignment_deg)`; the angle lies in `(−90°, 90°]`.
    pub fn to_split(&self, k: f64) -> (f64, f64) {
        let rho = self.dk.hypot(self.k12) / k;
        let split = ((1.0 + rho).sqrt() - (1.0 - rho).sqrt()) * 1e6;
        let mut psi = -0.5 * self.k12.atan2(self.dk).to_degrees();
        if psi <= -90.0 {
            psi += 180.0;
        }
        (split, psi)
    }
}

/// Quantities derived from [`DeviceParams`] at a temperature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// `ω₀` at the temperature (rad/s).
    pub omega0: f64,
    /// `k = m ω₀²` (N/m).
    pub k: f64,
    /// `c = m ω₀ / Q` (N s/m).
    pub c: f64,
    /// Drive/pickoff transduction factor `η_d` (N/V = A s/m).
    pub eta_d: f64,
    /// Sense transduction factor `η_s`.
    pub eta_s: f64,
    /// Stiffness mismatch at the temperature.
    pub mismatch: StiffnessMismatch,
    /// Damping mismatch `Δc`.
    pub dc: f64,
    /// Cross-damping `c₁₂`.
    pub c12: f64,
}

impl DeviceParams {
    /// The value of one parameter.
    pub fn get(&self, f: Device) -> f64 {
        match f {
            Device::F0 => self.f0,
            Device::QualityFactor => self.quality_factor,
            Device::SplitPpm => self.split_ppm,
            Device::MisalignmentDeg => self.misalignment_deg,
            Device::QMismatchPpm => self.q_mismatch_ppm,
            Device::CrossDampingPpm => self.cross_damping_ppm,
            Device::AngularGain => self.angular_gain,
            Device::EffectiveMass => self.effective_mass,
            Device::MotionalResistance => self.motional_resistance,
            Device::SenseCouplingRatio => self.sense_coupling_ratio,
            Device::ElectrodePairAngleDeg => self.electrode_pair_angle_deg,
            Device::TcfPpmPerK => self.tcf_ppm_per_k,
        }
    }

    /// The field of one parameter.
    pub fn field_mut(&mut self, f: Device) -> &mut f64 {
        match f {
            Device::F0 => &mut self.f0,
            Device::QualityFactor => &mut self.quality_factor,
            Device::SplitPpm => &mut self.split_ppm,
            Device::MisalignmentDeg => &mut self.misalignment_deg,
            Device::QMismatchPpm => &mut self.q_mismatch_ppm,
            Device::CrossDampingPpm => &mut self.cross_damping_ppm,
            Device::AngularGain => &mut self.angular_gain,
            Device::EffectiveMass => &mut self.effective_mass,
            Device::MotionalResistance => &mut self.motional_resistance,
            Device::SenseCouplingRatio => &mut self.sense_coupling_ratio,
            Device::ElectrodePairAngleDeg => &mut self.electrode_pair_angle_deg,
            Device::TcfPpmPerK => &mut self.tcf_ppm_per_k,
        }
    }

    /// Check every parameter against its range in the contract table, then the rule
    /// between the two damping parameters; the error names the parameter, its value and
    /// the range or rule.
    pub fn validate(&self) -> Result<(), GyroError> {
        for f in Device::ALL {
            f.entry().check(self.get(f))?;
        }
        // Each mode's damping must stay positive.
        let qm = self.q_mismatch_ppm * 1e-6 / 2.0;
        let cx = self.cross_damping_ppm * 1e-6;
        if qm.abs() + cx.abs() >= 1.0 {
            return Err(GyroError::Inconsistent {
                name: "q_mismatch_ppm",
                value: self.q_mismatch_ppm,
                other: "cross_damping_ppm",
                other_value: self.cross_damping_ppm,
                rule: Rule::DampingDefinite,
            });
        }
        Ok(())
    }

    /// Frequency scale factor `1 + TCF (T − T_ref)` at temperature `t_kelvin`.
    pub fn frequency_factor(&self, t_kelvin: f64) -> f64 {
        1.0 + self.tcf_ppm_per_k * 1e-6 * (t_kelvin - T_REF)
    }

    /// Derived quantities at temperature `t_kelvin` (the caller validates).
    pub fn derived(&self, t_kelvin: f64) -> Derived {
        let m = self.effective_mass;
        let omega_ref = 2.0 * std::f64::consts::PI * self.f0;
        let c_ref = m * omega_ref / self.quality_factor;
        let eta_d = (c_ref / self.motional_resistance).sqrt();
        let ff = self.frequency_factor(t_kelvin);
        let omega0 = omega_ref * ff;
        let k = m * omega0 * omega0;
        let c = m * omega0 / self.quality_factor;
        Derived {
            omega0,
            k,
            c,
            eta_d,
            eta_s: self.sense_coupling_ratio * eta_d,
            mismatch: StiffnessMismatch::from_split(k, self.split_ppm, self.misalignment_deg),
            dc: c * self.q_mismatch_ppm * 1e-6 / 2.0,
            c12: c * self.cross_damping_ppm * 1e-6,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_round_trip() {
        let k = 1.0;
        for &(s, psi) in &[
            (107.0, 10.0),
            (0.5, -44.0),
            (1e4, 80.0),
            (3.0, 0.0),
            (250.0, 90.0),
        ] {
            let m = StiffnessMismatch::from_split(k, s, psi);
            let (s2, psi2) = m.to_split(k);
            // ρ is recovered to a few ulps; the split loses digits only through the
            // difference of two square roots near 1: relative error ~ eps / s.
            assert!((s2 - s).abs() <= 1e-9 * s.max(1.0), "split {s} -> {s2}");
            assert!((psi2 - psi).abs() < 1e-9, "angle {psi} -> {psi2}");
        }
    }

    #[test]
    fn defaults_are_valid_and_match_the_paper() {
        let p = DeviceParams::default();
        p.validate().unwrap();
        let d = p.derived(T_REF);
        // R_m = c / η² reproduces the parameter.
        assert!((d.c / (d.eta_d * d.eta_d) - 1082.0).abs() < 1e-9);
        assert!((d.eta_s / d.eta_d - 2.0).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_parameter() {
        let p = DeviceParams {
            electrode_pair_angle_deg: 180.0,
            ..Default::default()
        };
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("electrode_pair_angle_deg"), "{e}");
        let p = DeviceParams {
            f0: f64::NAN,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("f0"));
        let p = DeviceParams {
            quality_factor: -1.0,
            ..Default::default()
        };
        assert!(p.validate().is_err());
    }
}
