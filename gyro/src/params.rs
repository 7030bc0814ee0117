//! Device parameters, their defaults (the paper's simulated device), validation, the two
//! presets of the paper's device, and the quantities derived from them at a temperature.
//!
//! # Stiffness
//! With `ω₀ = 2π f₀` at the reference temperature `T_ref = 300 K`, the as-fabricated
//! stiffness mismatch is given as the split `s = (f₂ − f₁)/f₀` and the angle `ψ` of eigenmode
//! 1 (the lower one) from electrode axis `e_a`. With `r = sqrt(Δk² + k₁₂²)`, Eq. 5 gives
//! `f₁,₂ = f₀ sqrt(1 ∓ r/k)`, so
//!
//! ```text
//! sqrt(1 + ρ) − sqrt(1 − ρ) = s   ⇔   ρ = r/k = s sqrt(1 − s²/4)
//! Δk = r cos 2ψ,   k₁₂ = −r sin 2ψ            (eigenvector of Eq. 6: φ₁ ∝ (cos ψ, sin ψ))
//! ```
//!
//! and back: `r = hypot(Δk, k₁₂)`, `ψ = −½ atan2(k₁₂, Δk)`, `s = sqrt(1+r/k) − sqrt(1−r/k)`.
//!
//! # Temperature, per eigenmode
//! The eigen axes stay where they are (the anisotropy that sets `ψ` is geometric) and each
//! eigenmode has its own frequency curve, `ΔT = T − T_ref`:
//!
//! ```text
//! ω_i(T) = ω_i(T_ref) (1 + a_i ΔT + b_i ΔT²),   a₁,₂ = TCF ∓ σ₁/2,   b₁,₂ = TCF₂ ∓ σ₂/2
//! K(T) = m R(ψ) diag(ω₁(T)², ω₂(T)²) R(ψ)ᵀ
//! ```
//!
//! with `TCF = tcf_ppm_per_K`, `TCF₂ = tcf2_ppm_per_K2`, `σ₁ = split_tc_ppm_per_K`,
//! `σ₂ = split_tc2_ppm_per_K2` (all ×1e-6), so that the split relative to the mean frequency
//! is `s(T) = s + σ₁ ΔT + σ₂ ΔT²` to first order in `TCF ΔT` (a relative error of ~1e-3 of
//! the change) and the mean frequency follows `1 + TCF ΔT + TCF₂ ΔT²`. `K(T)` is assembled
//! as `k I + [[−Δk, k₁₂], [k₁₂, Δk]]` with `k = m (ω₁² + ω₂²)/2`, `r = m (ω₂² − ω₁²)/2` (the
//! difference formed from `ω₂ − ω₁` without cancellation), `Δk = r cos 2ψ`, `k₁₂ = −r sin 2ψ`.
//!
//! # Damping
//! Each eigenmode has its own quality factor, `Q₁,₂(T) = Q (1 ± d/2)(1 + κ_Q ΔT)` with
//! `d = q_difference_pct/100` and `κ_Q = q_tc_ppm_per_K · 1e-6`, so `Q` is the mean of the two
//! and a positive `d` gives eigenmode 1 the higher Q. The modal dampings
//! `c_i = m ω_i(T)/Q_i(T)` act along axes at `ψ_c = ψ + damping_axis_offset_deg` (by default
//! the eigen axes: the Q difference is a property of the eigenmodes, and the damping stays
//! diagonal in the modal frame, i.e. proportional in the paper's sense), and the electrode-
//! frame terms of Eq. 2 are added on top:
//!
//! ```text
//! C = R(ψ_c) diag(c₁, c₂) R(ψ_c)ᵀ + [[−Δc, c₁₂], [c₁₂, Δc]],
//! Δc = c̄ · q_mismatch_ppm · 1e-6 / 2,   c₁₂ = c̄ · cross_damping_ppm · 1e-6,   c̄ = (c₁ + c₂)/2.
//! ```
//!
//! So `(Q_a − Q_b)/Q ≈ q_mismatch` along the electrode axes: a **positive** `q_mismatch_ppm`
//! gives axis `a` (`c₁₁ = c̄ − Δc`, the less damped one) the **higher** Q. A damping axis off the
//! eigen axes (`damping_axis_offset_deg ≠ 0` with `d ≠ 0`), like `q_mismatch_ppm` or
//! `cross_damping_ppm` on a misaligned device, is non-proportional damping: it leaves the
//! in-phase error that eigenmode operation cannot remove.
//!
//! # Transduction
//! `η_d = sqrt(c₁(T_ref) / R_m)`: `R_m` is the motional resistance of one electrode pair on
//! eigenmode 1 (the drive mode of the default device) at `T_ref` — what the drive port
//! measures — and `η_s = r_s η_d` with the sense coupling ratio `r_s` (two pairs read
//! differentially: 2). `η` does not follow the temperature (a piezoelectric coefficient's
//! drift is not modelled), so the motional resistance of mode `i` at `T` is `c_i(T)/η_d²`.
//!
//! # Electrical ports (Butterworth–Van Dyke)
//! Each electrode pair has a static capacitance `C₀` (`static_capacitance`) across it, and the
//! drive pair couples to the sense and pickoff inputs through the parasitic capacitances
//! `C_fs` (`feedthrough_sense`) and `C_fp` (`feedthrough_pickoff`). At a virtual-ground input
//! `C₀` carries no current; the feedthrough adds `C_f dV/dt` of the drive pair's voltage to
//! the current read (see [`device`](crate::device)). In a 50 Ω network-analyzer measurement
//! all three shape the transmission ([`transmission`](crate::transmission)).
//!
//! # Presets
//! [`Preset::PaperSimulated`] (the default) is the paper's simulated device (DESIGN.md
//! section 6); [`Preset::PaperMeasured`] changes what the paper measured differently: see
//! [`DeviceParams::preset`] (and [`DeviceParams::preset_of`] back).

use crate::contract::Device;
use crate::error::{GyroError, Rule};

/// Reference temperature of the parameters (K).
pub const T_REF: f64 = 300.0;

/// Boltzmann constant (J/K).
pub const K_BOLTZMANN: f64 = 1.380_649e-23;

/// Default `split_tc2_ppm_per_K2` (ppm/K²), fitted to Fig. 6: the split is largest at
/// `T_ref` (the paper: "the maximum frequency split ... is 107 ppm") and 6 ppm smaller at
/// +100 °C (the paper's 6 ppm variation over −40…+100 °C): `−6 / 73.15²`.
pub const DEFAULT_SPLIT_TC2: f64 = Device::SplitTc2PpmPerK2.start();

/// Default `q_tc_ppm_per_K` (ppm/K), fitted to Fig. 6: 2.2 % over the 140 K of −40…+100 °C.
/// The paper gives the size of the variation, not its sign; Q falling with temperature (as
/// thermoelastic and piezoelectric losses grow) is this model's assumption.
pub const DEFAULT_Q_TC: f64 = Device::QTcPpmPerK.start();

/// Default `q_difference_pct`, fitted to Fig. 6: the paper's largest difference between the
/// two modes' Q (3.2 %), held over the range (both modes share `q_tc_ppm_per_K`). Which mode
/// has the higher Q the paper does not say; eigenmode 1 (the drive mode) here.
pub const DEFAULT_Q_DIFFERENCE_PCT: f64 = Device::QDifferencePct.start();

/// Default `static_capacitance` (F): `ε₀ ε_r A / t` of one electrode pair, an estimate from
/// the paper's geometry — AlN `t` = 1.3 µm, `ε_r` = 10, two of the eight electrodes of the
/// 400/700 µm annulus at 80 % coverage, `A` = 0.21 mm² — not a measured value.
pub const DEFAULT_STATIC_CAPACITANCE: f64 = Device::StaticCapacitance.start();

/// Default `feedthrough_sense` (F): residual drive-to-sense capacitance after the two sense
/// pairs' differential cancellation, a stated level (the paper gives none).
pub const DEFAULT_FEEDTHROUGH_SENSE: f64 = Device::FeedthroughSense.start();

/// Default `feedthrough_pickoff` (F): drive-to-pickoff parasitic capacitance (board and
/// package, single-ended), a stated level (the paper gives none).
pub const DEFAULT_FEEDTHROUGH_PICKOFF: f64 = Device::FeedthroughPickoff.start();

/// `motional_resistance` of [`Preset::PaperMeasured`] (Ω): the paper's "~1300 Ω", read from
/// the −23 dB drive transmission at resonance of Fig. 4 (`S21 = 100/(100 + R_m)` between
/// 50 Ω ports gives −22.9 dB).
pub const MEASURED_MOTIONAL_RESISTANCE: f64 = 1300.0;

/// `sense_coupling_ratio` of [`Preset::PaperMeasured`], fitted so that the measured device's
/// scale factor is the paper's 1.57 nA/(deg/s) with `R_m` = 1300 Ω (a test checks it): with
/// the simulated ratio of 2 the larger `R_m` alone would give 1.33. The two differentially
/// read sense pairs of the fabricated device couple ~18 % more strongly than twice its drive
/// pair, or the drive port's 1300 Ω include series resistance of the routing; the paper's
/// data cannot tell these apart.
pub const MEASURED_SENSE_COUPLING_RATIO: f64 = 2.3675;

/// The device presets: the paper's simulated device and its measured device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// The simulated device of the paper (DESIGN.md section 6): `R_m` 1082 Ω (COMSOL), scale
    /// factor 1.62 nA/(deg/s) (simulated).
    #[default]
    PaperSimulated,
    /// The measured device: `R_m` 1300 Ω (Fig. 4's −23 dB) and the sense coupling fitted to
    /// the measured scale factor 1.57 nA/(deg/s); everything else as simulated.
    PaperMeasured,
}

impl Preset {
    /// The contract names, in the order of the variants (the enumeration's item indices).
    pub const ITEMS: &'static [&'static str] = &["paper_simulated", "paper_measured"];

    /// The item index (`paper_simulated` 0, `paper_measured` 1).
    pub fn index(self) -> u8 {
        match self {
            Preset::PaperSimulated => 0,
            Preset::PaperMeasured => 1,
        }
    }

    /// The preset of an item index.
    pub fn from_index(index: u8) -> Option<Preset> {
        match index {
            0 => Some(Preset::PaperSimulated),
            1 => Some(Preset::PaperMeasured),
            _ => None,
        }
    }
}

/// Physical description of the 2-DOF gyroscope (SI units unless the name says otherwise).
///
/// Field names are the FMU parameter names of the interface contract. Which defaults are
/// the paper's inputs, which are fitted to one of its figures and which are stated levels
/// is said on each field (see also the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceParams {
    /// Nominal resonance frequency `f₀` (Hz) at `T_ref` (input: the paper's 3.15 MHz).
    pub f0: f64,
    /// Mean quality factor `Q` of the two modes at `T_ref` (input: the paper's measured 6300).
    pub quality_factor: f64,
    /// As-fabricated split `(f₂ − f₁)/f₀` in ppm (≥ 0) at `T_ref` (input: 107 ppm).
    pub split_ppm: f64,
    /// Angle of eigenmode 1 from electrode axis `e_a` in the modal plane (degrees; input, 10).
    pub misalignment_deg: f64,
    /// Damping mismatch along the electrode axes, `2 Δc / c̄` in ppm: a positive value gives
    /// axis `a` the higher Q, `(Q_a − Q_b)/Q ≈ q_mismatch` (input, 0).
    pub q_mismatch_ppm: f64,
    /// Cross-damping along the electrode axes, `c₁₂ / c̄` in ppm (input, 0).
    pub cross_damping_ppm: f64,
    /// Angular gain `A_g` of the Coriolis coupling (input: the paper's FEM 0.876).
    pub angular_gain: f64,
    /// Effective (modal) mass `m` (kg); cancels out of the figures once `R_m` is fixed.
    pub effective_mass: f64,
    /// Motional resistance `R_m` of one electrode pair on eigenmode 1 at `T_ref` (Ω; input:
    /// the paper's simulated 1082).
    pub motional_resistance: f64,
    /// `η_s / η_d` (input: 2, two sense pairs read differentially).
    pub sense_coupling_ratio: f64,
    /// Angle `θ` between the two electrodes of a pair in the modal plane (degrees; 90).
    pub electrode_pair_angle_deg: f64,
    /// Mean linear temperature coefficient of frequency `TCF` (ppm/K; input: the paper's −12).
    pub tcf_ppm_per_k: f64,
    /// Mean quadratic temperature coefficient of frequency `TCF₂` (ppm/K²). Default 0: the
    /// paper reports a linear TCF only.
    pub tcf2_ppm_per_k2: f64,
    /// Linear temperature coefficient of the split `σ₁` (ppm of f₀ per K). Default 0: with
    /// the quadratic term below it fits Fig. 6 (107 ppm the largest split).
    pub split_tc_ppm_per_k: f64,
    /// Quadratic temperature coefficient of the split `σ₂` (ppm/K²). Default
    /// [`DEFAULT_SPLIT_TC2`], fitted to Fig. 6's 6 ppm variation.
    pub split_tc2_ppm_per_k2: f64,
    /// Temperature coefficient of both modes' Q `κ_Q` (ppm/K). Default [`DEFAULT_Q_TC`],
    /// fitted to Fig. 6's 2.2 % variation.
    pub q_tc_ppm_per_k: f64,
    /// Difference of the eigenmodes' Q, `(Q₁ − Q₂)/Q` in percent. Default
    /// [`DEFAULT_Q_DIFFERENCE_PCT`], fitted to Fig. 6's 3.2 %.
    pub q_difference_pct: f64,
    /// Angle of the modal damping axes from the eigen axes (degrees; 0: the damping follows
    /// the eigenmodes). Non-zero makes the Q difference a cross-damping (study parameter).
    pub damping_axis_offset_deg: f64,
    /// Static capacitance `C₀` of one electrode pair (F). Default
    /// [`DEFAULT_STATIC_CAPACITANCE`], estimated from the paper's geometry.
    pub static_capacitance: f64,
    /// Drive-to-sense feedthrough capacitance `C_fs` (F). Default
    /// [`DEFAULT_FEEDTHROUGH_SENSE`], a stated level.
    pub feedthrough_sense: f64,
    /// Drive-to-pickoff feedthrough capacitance `C_fp` (F). Default
    /// [`DEFAULT_FEEDTHROUGH_PICKOFF`], a stated level.
    pub feedthrough_pickoff: f64,
}

impl Default for DeviceParams {
    /// The paper's simulated device (DESIGN.md section 6, [`Preset::PaperSimulated`]): the
    /// start values of the contract table.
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
            tcf2_ppm_per_k2: 0.0,
            split_tc_ppm_per_k: 0.0,
            split_tc2_ppm_per_k2: 0.0,
            q_tc_ppm_per_k: 0.0,
            q_difference_pct: 0.0,
            damping_axis_offset_deg: 0.0,
            static_capacitance: 0.0,
            feedthrough_sense: 0.0,
            feedthrough_pickoff: 0.0,
        };
        for f in Device::ALL {
            *p.field_mut(f) = f.start();
        }
        p
    }
}

impl DeviceParams {
    /// The device of a preset: [`Default`] for [`Preset::PaperSimulated`]; for
    /// [`Preset::PaperMeasured`] `R_m` = [`MEASURED_MOTIONAL_RESISTANCE`] and
    /// `sense_coupling_ratio` = [`MEASURED_SENSE_COUPLING_RATIO`].
    pub fn preset(p: Preset) -> Self {
        DeviceParams::default().with_preset(p)
    }

    /// These parameters with the values a preset names replaced (the others kept).
    pub fn with_preset(self, p: Preset) -> Self {
        let d = DeviceParams::default();
        match p {
            Preset::PaperSimulated => DeviceParams {
                motional_resistance: d.motional_resistance,
                sense_coupling_ratio: d.sense_coupling_ratio,
                ..self
            },
            Preset::PaperMeasured => DeviceParams {
                motional_resistance: MEASURED_MOTIONAL_RESISTANCE,
                sense_coupling_ratio: MEASURED_SENSE_COUPLING_RATIO,
                ..self
            },
        }
    }

    /// The preset whose values these parameters carry: [`Preset::PaperMeasured`] when
    /// `motional_resistance` and `sense_coupling_ratio` are that preset's, else
    /// [`Preset::PaperSimulated`].
    pub fn preset_of(&self) -> Preset {
        if self.motional_resistance == MEASURED_MOTIONAL_RESISTANCE
            && self.sense_coupling_ratio == MEASURED_SENSE_COUPLING_RATIO
        {
            Preset::PaperMeasured
        } else {
            Preset::PaperSimulated
        }
    }

    /// The ideal device of the paper's simulation: equal Q, no temperature dependence but
    /// the mean TCF, no feedthrough — the defaults before the measured mechanisms of Fig. 6
    /// and the stated parasitics were added (for tests of a single mechanism).
    pub fn ideal() -> Self {
        DeviceParams {
            split_tc2_ppm_per_k2: 0.0,
            q_tc_ppm_per_k: 0.0,
            q_difference_pct: 0.0,
            static_capacitance: 0.0,
            feedthrough_sense: 0.0,
            feedthrough_pickoff: 0.0,
            ..DeviceParams::default()
        }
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
    /// Mean frequency `ω̄ = ω₀ (1 + TCF ΔT + TCF₂ ΔT²)` at the temperature (rad/s).
    pub omega0: f64,
    /// Mean stiffness `k = m (ω₁² + ω₂²)/2` (N/m).
    pub k: f64,
    /// Mean modal damping `c̄ = (c₁ + c₂)/2` (N s/m).
    pub c: f64,
    /// Drive/pickoff transduction factor `η_d` (N/V = A s/m).
    pub eta_d: f64,
    /// Sense transduction factor `η_s`.
    pub eta_s: f64,
    /// Stiffness mismatch at the temperature.
    pub mismatch: StiffnessMismatch,
    /// Damping mismatch `Δc` along the electrode axes.
    pub dc: f64,
    /// Cross-damping `c₁₂` along the electrode axes.
    pub c12: f64,
    /// Natural frequencies of eigenmodes 1 and 2 (rad/s, mode 1 the lower at `T_ref`).
    pub omega_modes: [f64; 2],
    /// Quality factors of eigenmodes 1 and 2.
    pub q_modes: [f64; 2],
    /// Modal dampings `c_i = m ω_i / Q_i` (N s/m).
    pub c_modes: [f64; 2],
}

/// Per-mode temperature factors at `ΔT`: `(f₁, f₂, q)` with `f_i = 1 + a_i ΔT + b_i ΔT²`
/// and `q = 1 + κ_Q ΔT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemperatureFactors {
    /// Frequency factors of eigenmodes 1 and 2.
    pub frequency: [f64; 2],
    /// Quality-factor factor (both modes).
    pub quality: f64,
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
            Device::Tcf2PpmPerK2 => self.tcf2_ppm_per_k2,
            Device::SplitTcPpmPerK => self.split_tc_ppm_per_k,
            Device::SplitTc2PpmPerK2 => self.split_tc2_ppm_per_k2,
            Device::QTcPpmPerK => self.q_tc_ppm_per_k,
            Device::QDifferencePct => self.q_difference_pct,
            Device::DampingAxisOffsetDeg => self.damping_axis_offset_deg,
            Device::StaticCapacitance => self.static_capacitance,
            Device::FeedthroughSense => self.feedthrough_sense,
            Device::FeedthroughPickoff => self.feedthrough_pickoff,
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
            Device::Tcf2PpmPerK2 => &mut self.tcf2_ppm_per_k2,
            Device::SplitTcPpmPerK => &mut self.split_tc_ppm_per_k,
            Device::SplitTc2PpmPerK2 => &mut self.split_tc2_ppm_per_k2,
            Device::QTcPpmPerK => &mut self.q_tc_ppm_per_k,
            Device::QDifferencePct => &mut self.q_difference_pct,
            Device::DampingAxisOffsetDeg => &mut self.damping_axis_offset_deg,
            Device::StaticCapacitance => &mut self.static_capacitance,
            Device::FeedthroughSense => &mut self.feedthrough_sense,
            Device::FeedthroughPickoff => &mut self.feedthrough_pickoff,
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
        if qm.abs() + cx.abs() >= 1.0 - 0.5 * self.q_difference_pct.abs() * 1e-2 {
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

    /// Mean frequency factor `1 + TCF ΔT + TCF₂ ΔT²` at temperature `t_kelvin`.
    pub fn frequency_factor(&self, t_kelvin: f64) -> f64 {
        let dt = t_kelvin - T_REF;
        1.0 + (self.tcf_ppm_per_k + self.tcf2_ppm_per_k2 * dt) * 1e-6 * dt
    }

    /// The per-mode factors at `t_kelvin` (see the module docs).
    pub fn temperature_factors(&self, t_kelvin: f64) -> TemperatureFactors {
        let dt = t_kelvin - T_REF;
        let mean = self.frequency_factor(t_kelvin);
        let half = 0.5e-6 * (self.split_tc_ppm_per_k + self.split_tc2_ppm_per_k2 * dt) * dt;
        TemperatureFactors {
            frequency: [mean - half, mean + half],
            quality: 1.0 + self.q_tc_ppm_per_k * 1e-6 * dt,
        }
    }

    /// The smallest of the frequency and Q factors at `t_kelvin` (positive where the model
    /// holds).
    pub fn smallest_factor(&self, t_kelvin: f64) -> f64 {
        let f = self.temperature_factors(t_kelvin);
        f.frequency[0].min(f.frequency[1]).min(f.quality)
    }

    /// Quality factors of eigenmodes 1 and 2 at `T_ref`.
    pub fn mode_quality_factors(&self) -> [f64; 2] {
        let h = 0.5e-2 * self.q_difference_pct;
        [
            self.quality_factor * (1.0 + h),
            self.quality_factor * (1.0 - h),
        ]
    }

    /// Natural frequencies of eigenmodes 1 and 2 at `T_ref` (rad/s): `ω₀ sqrt(1 ∓ ρ)`, and
    /// their difference and sum formed without cancellation, `ω₀ s` and `ω₀ sqrt(4 − s²)`.
    fn reference_modes(&self) -> ([f64; 2], f64, f64) {
        let w0 = 2.0 * std::f64::consts::PI * self.f0;
        let s = self.split_ppm * 1e-6;
        let sum = w0 * (4.0 - s * s).sqrt();
        let diff = w0 * s;
        ([0.5 * (sum - diff), 0.5 * (sum + diff)], diff, sum)
    }

    /// Derived quantities at temperature `t_kelvin` (the caller validates).
    pub fn derived(&self, t_kelvin: f64) -> Derived {
        let m = self.effective_mass;
        let tf = self.temperature_factors(t_kelvin);
        let [f1, f2] = tf.frequency;
        let (w_ref, diff_ref, sum_ref) = self.reference_modes();
        let q_ref = self.mode_quality_factors();
        // η from eigenmode 1 at T_ref: R_m is what the drive port measures.
        let c1_ref = m * w_ref[0] / q_ref[0];
        let eta_d = (c1_ref / self.motional_resistance).sqrt();
        let omega_modes = [w_ref[0] * f1, w_ref[1] * f2];
        // ω₂ − ω₁ = (ω₂ʳ − ω₁ʳ) f̄ + (ω₂ʳ + ω₁ʳ)(f₂ − f₁)/2 and ω₂ + ω₁ likewise, no
        // difference of nearly equal numbers.
        let fbar = 0.5 * (f1 + f2);
        let half_df = 0.5 * (f2 - f1);
        let wdiff = diff_ref * fbar + sum_ref * half_df;
        let wsum = sum_ref * fbar + diff_ref * half_df;
        let k = 0.25 * m * (wsum * wsum + wdiff * wdiff);
        let r = 0.5 * m * wdiff * wsum;
        let two_psi = 2.0 * self.misalignment_deg.to_radians();
        let q_modes = [q_ref[0] * tf.quality, q_ref[1] * tf.quality];
        let c_modes = [
            m * omega_modes[0] / q_modes[0],
            m * omega_modes[1] / q_modes[1],
        ];
        let c = 0.5 * (c_modes[0] + c_modes[1]);
        Derived {
            omega0: 2.0 * std::f64::consts::PI * self.f0 * self.frequency_factor(t_kelvin),
            k,
            c,
            eta_d,
            eta_s: self.sense_coupling_ratio * eta_d,
            mismatch: StiffnessMismatch {
                dk: r * two_psi.cos(),
                k12: -r * two_psi.sin(),
            },
            dc: c * self.q_mismatch_ppm * 1e-6 / 2.0,
            c12: c * self.cross_damping_ppm * 1e-6,
            omega_modes,
            q_modes,
            c_modes,
        }
    }
}

impl Derived {
    /// The damping matrix of Eq. 2 in the electrode frame for damping axes at `psi_c_deg`:
    /// `R(ψ_c) diag(c₁, c₂) R(ψ_c)ᵀ + [[−Δc, c₁₂], [c₁₂, Δc]]`.
    pub fn damping_matrix(&self, psi_c_deg: f64) -> [[f64; 2]; 2] {
        let half = 0.5 * (self.c_modes[1] - self.c_modes[0]);
        let (s2, c2) = (2.0 * psi_c_deg.to_radians()).sin_cos();
        [
            [self.c - half * c2 - self.dc, -half * s2 + self.c12],
            [-half * s2 + self.c12, self.c + half * c2 + self.dc],
        ]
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
        // R_m = c₁ / η² (eigenmode 1, the drive mode) reproduces the parameter.
        assert!((d.c_modes[0] / (d.eta_d * d.eta_d) - 1082.0).abs() < 1e-9);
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
