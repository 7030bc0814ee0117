//! The device description: N-DOF matrices with electrode pairs, and the 2-DOF gyroscope.
//!
//! A [`DeviceModel`] holds `M`, `C`, `G` (Coriolis matrix per unit rate, so the damping at
//! rate `Ω` is `C + Ω G`), `K`, the transduction factors and the three electrode pairs
//! (drive, pickoff, sense). A [`Setting`] — the eigenmode coefficients `α_in`, `α_out` and the
//! tuning gain `g` — turns it into a [`Resonator`]: a linear system with one force vector
//! and two readout vectors,
//!
//! ```text
//! b_d = η_d u_in(α_in),   c_d = η_d u_out(α_out),   c_s = η_s s_out(α_out),
//! K_g = K − g k_ref u_in u_outᵀ .
//! ```
//!
//! # Tuning sign convention
//! The pickoff current integrated is `∫ i_d dt = η_d u_out · q` (from rest), a displacement
//! signal. Fed back to the drive as `V_fb = g (k_ref / η_d²) ∫ i_d dt`, it applies the force
//! `η_d V_fb u_in = g k_ref u_in u_outᵀ q`, i.e. the stiffness `−g k_ref u_in u_outᵀ`.
//! **Positive `g` softens** the direction it acts on (lowers the drive-mode frequency); with
//! the virtual electrodes on an eigenmode it moves exactly that mode's `ω²` by `−g k_ref/m`.
//! `k_ref = m (2π f₀)²` at the reference temperature: the feedback is electronic and does not
//! follow the TCF.
//!
//! # Feedthrough ([`Ports`])
//! The drive pair carries the voltage `V_D = V_d cos φ + V_fb` (NCO drive plus tuning
//! feedback). Through the parasitic capacitances `C_fp` (to the pickoff input) and `C_fs` (to
//! the sense input) the virtual-ground amplifiers read `C dV_D/dt` beside the motional
//! currents:
//!
//! ```text
//! i_d = η_d u_out · q' + C_fp V_D',    i_s = η_s s_out · q' + C_fs V_D' .
//! ```
//!
//! The tuning integrator integrates the pickoff current it reads, `w' = i_d`, so with
//! `V_fb = k_fb w`, `k_fb = g k_ref / η_d²`, the loop closes through `C_fp`:
//! `w = (η_d u_out · q + C_fp V_d cos φ) / (1 − ε)`, `ε = C_fp k_fb`. The force on the modes is
//! then that of the drive `η_d u_in V_d/(1 − ε)` and of the stiffness
//! `−(g/(1 − ε)) k_ref u_in u_outᵀ`: the feedthrough scales the drive and the tuning gain by
//! `1/(1 − ε)` (`ε` ≈ −3e-4 for the default 10 fF at the matching gain), and the currents
//! become, as phasors of a response `X` to a drive phasor `V`,
//!
//! ```text
//! I_d = jω (c_d · X + C_fp V) / (1 − ε),    I_s = jω c_s · X + jω C_fs (V + k_fb c_d · X) / (1 − ε)
//! ```
//!
//! (`c_d = η_d u_out`, `c_s = η_s s_out`). At the drive resonance the motional currents are in
//! phase with `V`: `jω C_fs V` is a zero-rate output in quadrature with the Coriolis current,
//! `jω C_fs k_fb c_d·X` (the feedthrough of the displacement feedback, in phase with the drive
//! velocity) one in phase with it. The static capacitance `C₀` carries no current into a
//! virtual ground; it enters only the 50 Ω transmission ([`transmission`](crate::transmission)).
//!
//! # Servo pilot
//! [`DeviceModel::resonator_with_pilot`] adds the pilot of the mode-matching servo
//! ([`closed_loop`](crate::closed_loop)): the same displacement signal `w`, scaled by
//! `p k_ref / η_d²`, applied through the drive pair along `v_p`, the direction of the pair's
//! plane orthogonal to `u_in`; its stiffness is `−(p/(1 − ε)) k_ref v_p u_outᵀ`, a quadrature
//! force on the sense mode that leaves both natural frequencies alone when `u_in`, `u_out` lie
//! on the drive mode (the stiffness stays triangular in the modal frame). The pilot's own
//! feedthrough is not modelled (a second, ~1e-4 times smaller signal on its own DAC).

use crate::electrodes::ElectrodePair;
use crate::error::{GyroError, Rule};
use crate::params::{DeviceParams, T_REF};
use faer::{Mat, MatRef};

/// Eigenmode coefficients and tuning gain: what the electronics set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// Drive-pair coefficient `α_in`.
    pub alpha_in: f64,
    /// Pickoff- and sense-pair coefficient `α_out`.
    pub alpha_out: f64,
    /// Displacement-feedback gain `g` (relative to `k_ref`; positive softens).
    pub tuning_gain: f64,
}

impl Setting {
    /// The device as fabricated: `α = 1` (physical electrodes `e_a`), no tuning.
    pub const FABRICATED: Setting = Setting {
        alpha_in: 1.0,
        alpha_out: 1.0,
        tuning_gain: 0.0,
    };

    /// Check the values are finite.
    pub fn validate(&self) -> Result<(), GyroError> {
        for (name, v) in [
            ("alpha_in", self.alpha_in),
            ("alpha_out", self.alpha_out),
            ("tuning_gain", self.tuning_gain),
        ] {
            GyroError::check_finite(name, v)?;
        }
        Ok(())
    }
}

/// The ports' electrical couplings beside the motional branch (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ports {
    /// Static capacitance `C₀` of one electrode pair (F).
    pub static_capacitance: f64,
    /// Drive-to-sense feedthrough `C_fs` (F).
    pub feedthrough_sense: f64,
    /// Drive-to-pickoff feedthrough `C_fp` (F).
    pub feedthrough_pickoff: f64,
}

impl Ports {
    /// Check the capacitances (finite, `>= 0`).
    pub fn validate(&self) -> Result<(), GyroError> {
        for (name, v) in [
            ("static_capacitance", self.static_capacitance),
            ("feedthrough_sense", self.feedthrough_sense),
            ("feedthrough_pickoff", self.feedthrough_pickoff),
        ] {
            GyroError::check_non_negative(name, v)?;
        }
        Ok(())
    }
}

/// The feedthrough terms of the currents at one tuning gain (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feedthrough {
    /// `C_fs` (F).
    pub sense: f64,
    /// `C_fp` (F).
    pub pickoff: f64,
    /// `k_fb = g k_ref / η_d²` (V per coulomb of integrated pickoff current).
    pub feedback: f64,
    /// `1 / (1 − ε)`, `ε = C_fp k_fb`.
    pub loop_gain: f64,
}

impl Feedthrough {
    /// No feedthrough (the motional currents only).
    pub const NONE: Feedthrough = Feedthrough {
        sense: 0.0,
        pickoff: 0.0,
        feedback: 0.0,
        loop_gain: 1.0,
    };
}

/// N-DOF device: structural matrices, transduction, electrode pairs, port couplings.
#[derive(Debug, Clone)]
pub struct DeviceModel {
    mass: Mat<f64>,
    damping: Mat<f64>,
    coriolis: Mat<f64>,
    stiffness: Mat<f64>,
    k_ref: f64,
    eta_d: f64,
    eta_s: f64,
    drive: ElectrodePair,
    pickoff: ElectrodePair,
    sense: ElectrodePair,
    ports: Ports,
}

/// The parts of a [`DeviceModel`], for [`DeviceModel::new`].
#[derive(Debug, Clone)]
pub struct DeviceParts {
    /// Mass matrix `M` (symmetric positive definite).
    pub mass: Mat<f64>,
    /// Damping matrix `C` at zero rate.
    pub damping: Mat<f64>,
    /// Coriolis matrix `G` (damping per rad/s of rate).
    pub coriolis: Mat<f64>,
    /// Stiffness matrix `K`.
    pub stiffness: Mat<f64>,
    /// Stiffness scale of the tuning gain (N/m).
    pub k_ref: f64,
    /// Drive/pickoff transduction `η_d`.
    pub eta_d: f64,
    /// Sense transduction `η_s`.
    pub eta_s: f64,
    /// Drive electrode pair.
    pub drive: ElectrodePair,
    /// Pickoff electrode pair.
    pub pickoff: ElectrodePair,
    /// Sense electrode pair (read differentially).
    pub sense: ElectrodePair,
}

fn check_matrix(name: &'static str, m: &Mat<f64>, n: usize) -> Result<(), GyroError> {
    if m.nrows() != n || m.ncols() != n {
        return Err(GyroError::Dimension {
            what: name,
            expected: n,
            got: if m.nrows() != n { m.nrows() } else { m.ncols() },
        });
    }
    for j in 0..n {
        for i in 0..n {
            if !m[(i, j)].is_finite() {
                return Err(GyroError::MatrixEntry {
                    matrix: name,
                    row: i,
                    col: j,
                    value: m[(i, j)],
                });
            }
        }
    }
    Ok(())
}

impl DeviceModel {
    /// Build and check a device (sizes agree, entries finite, scalars positive).
    pub fn new(parts: DeviceParts) -> Result<Self, GyroError> {
        let n = parts.mass.nrows();
        if n == 0 {
            return Err(GyroError::Dimension {
                what: "mass matrix",
                expected: 1,
                got: 0,
            });
        }
        check_matrix("mass matrix", &parts.mass, n)?;
        check_matrix("damping matrix", &parts.damping, n)?;
        check_matrix("coriolis matrix", &parts.coriolis, n)?;
        check_matrix("stiffness matrix", &parts.stiffness, n)?;
        for (what, pair) in [
            ("drive electrode pair", &parts.drive),
            ("pickoff electrode pair", &parts.pickoff),
            ("sense electrode pair", &parts.sense),
        ] {
            if pair.dim() != n {
                return Err(GyroError::Dimension {
                    what,
                    expected: n,
                    got: pair.dim(),
                });
            }
        }
        for (name, v) in [
            ("k_ref", parts.k_ref),
            ("eta_d", parts.eta_d),
            ("eta_s", parts.eta_s),
        ] {
            GyroError::check_positive(name, v)?;
        }
        Ok(DeviceModel {
            mass: parts.mass,
            damping: parts.damping,
            coriolis: parts.coriolis,
            stiffness: parts.stiffness,
            k_ref: parts.k_ref,
            eta_d: parts.eta_d,
            eta_s: parts.eta_s,
            drive: parts.drive,
            pickoff: parts.pickoff,
            sense: parts.sense,
            ports: Ports::default(),
        })
    }

    /// The same device with the port couplings `ports` (checked; none by default).
    pub fn with_ports(mut self, ports: Ports) -> Result<Self, GyroError> {
        ports.validate()?;
        self.ports = ports;
        Ok(self)
    }

    /// The port couplings.
    pub fn ports(&self) -> &Ports {
        &self.ports
    }

    /// The feedthrough terms at tuning gain `g`; an error when the tuning loop closed through
    /// `C_fp` has no positive return difference (`1 − ε ≤ 0`).
    pub fn feedthrough(&self, tuning_gain: f64) -> Result<Feedthrough, GyroError> {
        let k_fb = tuning_gain * self.k_ref / (self.eta_d * self.eta_d);
        let one_minus = 1.0 - self.ports.feedthrough_pickoff * k_fb;
        if !(one_minus > 0.0 && one_minus.is_finite()) {
            return Err(GyroError::Inconsistent {
                name: "tuning_gain",
                value: tuning_gain,
                other: "feedthrough_pickoff",
                other_value: self.ports.feedthrough_pickoff,
                rule: Rule::FeedbackLoopStable,
            });
        }
        Ok(Feedthrough {
            sense: self.ports.feedthrough_sense,
            pickoff: self.ports.feedthrough_pickoff,
            feedback: k_fb,
            loop_gain: 1.0 / one_minus,
        })
    }

    /// The stiffness the applied tuning gain `g` acts with: `g / (1 − ε)` (`g` itself without
    /// pickoff feedthrough).
    pub fn effective_tuning_gain(&self, tuning_gain: f64) -> f64 {
        let k_fb = tuning_gain * self.k_ref / (self.eta_d * self.eta_d);
        tuning_gain / (1.0 - self.ports.feedthrough_pickoff * k_fb)
    }

    /// The tuning gain to apply for an effective gain `g_eff` (inverse of
    /// [`effective_tuning_gain`](Self::effective_tuning_gain)): `g_eff / (1 + g_eff κ)`,
    /// `κ = C_fp k_ref / η_d²`.
    pub fn applied_tuning_gain(&self, effective: f64) -> f64 {
        let kappa = self.ports.feedthrough_pickoff * self.k_ref / (self.eta_d * self.eta_d);
        effective / (1.0 + effective * kappa)
    }

    /// Number of degrees of freedom.
    pub fn dim(&self) -> usize {
        self.mass.nrows()
    }
    /// `M`.
    pub fn mass(&self) -> MatRef<'_, f64> {
        self.mass.as_ref()
    }
    /// `C` at zero rate.
    pub fn damping(&self) -> MatRef<'_, f64> {
        self.damping.as_ref()
    }
    /// `G`.
    pub fn coriolis(&self) -> MatRef<'_, f64> {
        self.coriolis.as_ref()
    }
    /// `K` without tuning.
    pub fn stiffness(&self) -> MatRef<'_, f64> {
        self.stiffness.as_ref()
    }
    /// Stiffness scale of the tuning gain.
    pub fn k_ref(&self) -> f64 {
        self.k_ref
    }
    /// `η_d`.
    pub fn eta_d(&self) -> f64 {
        self.eta_d
    }
    /// `η_s`.
    pub fn eta_s(&self) -> f64 {
        self.eta_s
    }
    /// Drive pair.
    pub fn drive_pair(&self) -> &ElectrodePair {
        &self.drive
    }
    /// Pickoff pair.
    pub fn pickoff_pair(&self) -> &ElectrodePair {
        &self.pickoff
    }
    /// Sense pair.
    pub fn sense_pair(&self) -> &ElectrodePair {
        &self.sense
    }

    /// The tuned stiffness `K − g_eff k_ref u_in u_outᵀ` for a setting (`g_eff` the
    /// [effective](Self::effective_tuning_gain) gain).
    pub fn tuned_stiffness(&self, s: &Setting) -> Mat<f64> {
        let u_in = self.drive.virtual_electrode(s.alpha_in);
        let u_out = self.pickoff.virtual_electrode(s.alpha_out);
        let g = self.effective_tuning_gain(s.tuning_gain) * self.k_ref;
        let n = self.dim();
        Mat::from_fn(n, n, |i, j| self.stiffness[(i, j)] - g * u_in[i] * u_out[j])
    }

    /// The linear system for a setting.
    pub fn resonator(&self, s: &Setting) -> Result<Resonator, GyroError> {
        self.resonator_with_pilot(s, 0.0)
    }

    /// The linear system for a setting with the servo's pilot of gain `pilot` (relative to
    /// `k_ref`, see the module docs).
    pub fn resonator_with_pilot(&self, s: &Setting, pilot: f64) -> Result<Resonator, GyroError> {
        s.validate()?;
        GyroError::check_finite("pilot", pilot)?;
        let ft = self.feedthrough(s.tuning_gain)?;
        let u_in = self.drive.virtual_electrode(s.alpha_in);
        let u_out = self.pickoff.virtual_electrode(s.alpha_out);
        let s_out = self.sense.virtual_electrode(s.alpha_out);
        let v_p = self.drive.orthogonal_in_plane(&u_in);
        let mut stiffness = self.tuned_stiffness(s);
        let n = self.dim();
        let p = pilot * self.k_ref * ft.loop_gain;
        if p != 0.0 {
            for j in 0..n {
                for i in 0..n {
                    stiffness[(i, j)] -= p * v_p[i] * u_out[j];
                }
            }
        }
        // The pilot's displacement signal carries C_fp V_d too (w's feedthrough part).
        let k_p = pilot * self.k_ref / (self.eta_d * self.eta_d);
        let drive_p = k_p * ft.pickoff;
        Ok(Resonator {
            mass: self.mass.clone(),
            damping: self.damping.clone(),
            coriolis: self.coriolis.clone(),
            stiffness,
            drive: (0..n)
                .map(|i| self.eta_d * (u_in[i] + drive_p * v_p[i]) * ft.loop_gain)
                .collect(),
            pickoff: u_out.iter().map(|x| self.eta_d * x).collect(),
            sense: s_out.iter().map(|x| self.eta_s * x).collect(),
            feedthrough: ft,
        })
    }
}

/// A linear resonator with one drive input and two current outputs:
/// `M q'' + (C + Ω G) q' + K q = b_d V`, `i_d = c_d · q'`, `i_s = c_s · q'`.
#[derive(Debug, Clone)]
pub struct Resonator {
    /// `M`.
    pub mass: Mat<f64>,
    /// `C` at zero rate.
    pub damping: Mat<f64>,
    /// `G` (per rad/s).
    pub coriolis: Mat<f64>,
    /// `K` including tuning.
    pub stiffness: Mat<f64>,
    /// Force per drive volt `b_d` (N/V).
    pub drive: Vec<f64>,
    /// Pickoff current per velocity `c_d` (A s/m).
    pub pickoff: Vec<f64>,
    /// Sense current per velocity `c_s` (A s/m).
    pub sense: Vec<f64>,
    /// The feedthrough terms of the currents (see the module docs).
    pub feedthrough: Feedthrough,
}

impl Resonator {
    /// Number of degrees of freedom.
    pub fn dim(&self) -> usize {
        self.mass.nrows()
    }
}

/// Eq. 2 of the 2-DOF device as fixed-size arrays: `M = m I`, `C`, `G` (per rad/s), `K`
/// (untuned), in the electrode frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eq2 {
    /// Effective mass `m`.
    pub m: f64,
    /// Damping `C` at zero rate.
    pub c: [[f64; 2]; 2],
    /// Coriolis matrix `G = 2 m A_g [[0, −1], [1, 0]]`.
    pub g: [[f64; 2]; 2],
    /// Stiffness `K` without tuning.
    pub k: [[f64; 2]; 2],
    /// Stiffness scale of the tuning gain, `m (2π f₀)²` at `T_ref`.
    pub k_ref: f64,
    /// `η_d`.
    pub eta_d: f64,
    /// `η_s`.
    pub eta_s: f64,
}

/// The 2-DOF gyroscope of the paper, built from [`DeviceParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyroscope {
    params: DeviceParams,
}

impl Gyroscope {
    /// A gyroscope from validated parameters.
    pub fn new(params: DeviceParams) -> Result<Self, GyroError> {
        params.validate()?;
        Ok(Gyroscope { params })
    }

    /// The parameters.
    pub fn params(&self) -> &DeviceParams {
        &self.params
    }

    /// Check a die temperature (K): finite, positive, and keeping every mode's frequency and
    /// Q positive.
    pub fn check_temperature(&self, t_kelvin: f64) -> Result<(), GyroError> {
        GyroError::check_positive("temperature", t_kelvin)?;
        let positive = self.params.smallest_factor(t_kelvin) > 0.0;
        if !positive {
            return Err(GyroError::Inconsistent {
                name: "temperature",
                value: t_kelvin,
                other: "tcf_ppm_per_K",
                other_value: self.params.tcf_ppm_per_k,
                rule: Rule::FrequencyPositive,
            });
        }
        Ok(())
    }

    /// The electrode pairs: drive and pickoff `(e_a, e_b)` at angle `θ`, sense the same pair
    /// rotated by −90° in the modal plane.
    pub fn electrode_pairs(&self) -> Result<[ElectrodePair; 3], GyroError> {
        let theta = self.params.electrode_pair_angle_deg;
        Ok([
            ElectrodePair::planar(theta, 0.0)?,
            ElectrodePair::planar(theta, 0.0)?,
            ElectrodePair::planar(theta, -90.0)?,
        ])
    }

    /// Eq. 2 at a die temperature as fixed-size matrices (no allocation): the one place the
    /// 2-DOF matrices are assembled.
    pub fn eq2(&self, t_kelvin: f64) -> Result<Eq2, GyroError> {
        self.check_temperature(t_kelvin)?;
        let p = &self.params;
        let d = p.derived(t_kelvin);
        let m = p.effective_mass;
        let (dk, k12) = (d.mismatch.dk, d.mismatch.k12);
        let omega_ref = 2.0 * std::f64::consts::PI * p.f0;
        let gc = 2.0 * m * p.angular_gain;
        Ok(Eq2 {
            m,
            c: d.damping_matrix(p.misalignment_deg + p.damping_axis_offset_deg),
            g: [[0.0, -gc], [gc, 0.0]],
            k: [[d.k - dk, k12], [k12, d.k + dk]],
            k_ref: m * omega_ref * omega_ref,
            eta_d: d.eta_d,
            eta_s: d.eta_s,
        })
    }

    /// The N-DOF description (n = 2) at a die temperature (Eq. 2).
    pub fn model(&self, t_kelvin: f64) -> Result<DeviceModel, GyroError> {
        let e = self.eq2(t_kelvin)?;
        let [drive, pickoff, sense] = self.electrode_pairs()?;
        let mat = |a: [[f64; 2]; 2]| Mat::from_fn(2, 2, |i, j| a[i][j]);
        DeviceModel::new(DeviceParts {
            mass: Mat::from_fn(2, 2, |i, j| if i == j { e.m } else { 0.0 }),
            damping: mat(e.c),
            coriolis: mat(e.g),
            stiffness: mat(e.k),
            k_ref: e.k_ref,
            eta_d: e.eta_d,
            eta_s: e.eta_s,
            drive,
            pickoff,
            sense,
        })?
        .with_ports(self.ports())
    }

    /// The port couplings of the parameters.
    pub fn ports(&self) -> Ports {
        let p = &self.params;
        Ports {
            static_capacitance: p.static_capacitance,
            feedthrough_sense: p.feedthrough_sense,
            feedthrough_pickoff: p.feedthrough_pickoff,
        }
    }

    /// The model at the reference temperature.
    pub fn model_at_reference(&self) -> Result<DeviceModel, GyroError> {
        self.model(T_REF)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fabricated_matrices_follow_eq2() {
        let g = Gyroscope::new(DeviceParams::default()).unwrap();
        let dm = g.model(T_REF).unwrap();
        let p = g.params();
        let d = p.derived(T_REF);
        assert_eq!(dm.mass()[(0, 1)], 0.0);
        assert_eq!(dm.stiffness()[(0, 1)], d.mismatch.k12);
        assert_eq!(
            dm.coriolis()[(1, 0)],
            2.0 * p.effective_mass * p.angular_gain
        );
        let r = dm.resonator(&Setting::FABRICATED).unwrap();
        // α = 1: drive and pickoff on e_a, sense on (0, −1) after the −90° rotation.
        assert!((r.drive[0] - d.eta_d).abs() < 1e-18 && r.drive[1] == 0.0);
        assert!((r.sense[1] + d.eta_s).abs() < 1e-18 && r.sense[0].abs() < 1e-18);
    }

    #[test]
    fn positive_tuning_gain_softens_along_the_virtual_electrode() {
        // Without pickoff feedthrough the applied gain is the one that acts.
        let g = Gyroscope::new(DeviceParams::ideal()).unwrap();
        let dm = g.model(T_REF).unwrap();
        let s = Setting {
            tuning_gain: 1e-4,
            ..Setting::FABRICATED
        };
        let k = dm.tuned_stiffness(&s);
        // u_in = u_out = e_a: only K₁₁ changes, by −g k_ref.
        let dk11 = k[(0, 0)] - dm.stiffness()[(0, 0)];
        assert!((dk11 + 1e-4 * dm.k_ref()).abs() <= 1e-12 * dm.k_ref());
        assert_eq!(k[(1, 1)], dm.stiffness()[(1, 1)]);
    }

    #[test]
    fn bad_temperature_is_an_error() {
        let g = Gyroscope::new(DeviceParams::default()).unwrap();
        assert!(g.model(f64::NAN).is_err());
        assert!(g.model(-1.0).is_err());
    }
}
