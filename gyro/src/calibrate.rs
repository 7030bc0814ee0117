//! Closed-form mode matching: eigenmode coefficients from the modal analysis, then the
//! tuning gain that matches the frequencies.
//!
//! # Alignment
//! With the mass-normalized modes `φ_d` (drive) and `φ_s` (sense) of `K φ = ω² M φ`, the
//! modal forces of the drive are `φᵀ b_d`; the drive excites no sense-mode motion when
//! `φ_sᵀ u_in(α_in) = 0`, and the sense readout sees no drive-mode motion when
//! `s_out(α_out) · φ_d = 0`. Each condition is linear in its `α`
//! ([`ElectrodePair::alpha_orthogonal_to`](crate::electrodes::ElectrodePair::alpha_orthogonal_to)):
//!
//! ```text
//! α = (e_b·v) / (e_b·v − e_a·v),     v = φ_s (drive pair) or φ_d (sense pair).
//! ```
//!
//! For the 2-DOF gyroscope with `M = m I` the modes are orthogonal directions, so both give
//! the `α` that puts `u` on `φ_d` (the paper's "rotation of the transduction directions").
//! The drive mode is the one of the gyroscopic pair closest to the as-fabricated drive axis
//! `e_a` (largest `|φ·e_a|/|φ|`); if no `α` reaches the condition for that choice (the
//! needed direction is `e_a − e_b`, which no finite `α` gives), the roles are swapped.
//!
//! For an N-DOF model the gyroscopic pair is the two modes with the largest participation
//! `((φ·e_a)² + (φ·e_b)²)/|φ|²` in the drive pair's plane.
//!
//! # Tuning
//! The rank-one stiffness `−g k_ref u_in u_outᵀ` shifts the drive mode's eigenvalue by
//! `−g k_ref (φ_d·u_in)(φ_d·u_out)`, exactly when the virtual electrodes lie on the mode
//! (then `u ⊥ φ_s` in the `M`-inner product and the other eigenvalue is untouched), to
//! first order otherwise. Matching `λ_d − g k_ref (φ_d·u_in)(φ_d·u_out) = λ_s` gives
//!
//! ```text
//! g = (λ_d − λ_s) / (k_ref (φ_d·u_in)(φ_d·u_out)).
//! ```
//!
//! The split after tuning is then computed again by a modal analysis of the tuned
//! stiffness (symmetric when `u_in = u_out`, otherwise the general eigenvalues of `M⁻¹K`).
//!
//! # What the interface applies
//! A [`Resolution`] says what the interface can set: `α` in steps of `alpha_resolution`
//! (rounded before the tuning gain is computed for the rounded `α`), and the tuning gain in
//! steps of `r = tuning_gain_resolution` within `±L`, `L = tuning_gain_limit`: the closed-form
//! `g` is rounded to the nearest multiple of `r`, then clipped to the largest applicable
//! magnitude `L_r = r ⌊L/r⌋` (`L` itself for `r = 0`), so the applied gain is always one the
//! interface can represent ([`Resolution::tuning_gain`]). The split after tuning is that of the
//! applied gain. The closed loop's `auto_align` and the population studies both calibrate
//! through [`calibrate_for`].

use crate::contract::Electronic;
use crate::device::{DeviceModel, Setting};
use crate::error::GyroError;
use faer::{Mat, MatRef, Side};
use solver::modal::Modes;

/// The result of closed-form mode matching.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Coefficients and tuning gain that match the modes.
    pub setting: Setting,
    /// Index (ascending frequency) of the drive mode.
    pub drive_mode: usize,
    /// Index of the sense mode.
    pub sense_mode: usize,
    /// Natural frequencies of the drive and sense modes as fabricated (Hz).
    pub fabricated_hz: [f64; 2],
    /// Natural frequencies of the drive and sense modes after tuning (Hz).
    pub tuned_hz: [f64; 2],
    /// Residual quadrature coupling after calibration: `s_outᵀ K_g u_in / k_ref` with unit
    /// virtual electrodes (dimensionless).
    pub residual_coupling: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn column(m: MatRef<'_, f64>, j: usize) -> Vec<f64> {
    (0..m.nrows()).map(|i| m[(i, j)]).collect()
}

/// Pick the gyroscopic mode pair `(drive, sense)` of `modes` for the model's drive pair.
fn gyroscopic_pair(model: &DeviceModel, modes: &Modes) -> Result<(usize, usize), GyroError> {
    let n = modes.len();
    if n < 2 {
        return Err(GyroError::Dimension {
            what: "gyroscope needs at least two modes",
            expected: 2,
            got: n,
        });
    }
    let pair = model.drive_pair();
    let shapes = modes.shapes();
    let mut score: Vec<(usize, f64, f64)> = (0..n)
        .map(|j| {
            let phi = column(shapes, j);
            let len2 = dot(&phi, &phi);
            let pa = dot(pair.a(), &phi);
            let pb = dot(pair.b(), &phi);
            (j, (pa * pa + pb * pb) / len2, pa.abs() / len2.sqrt())
        })
        .collect();
    score.sort_by(|x, y| y.1.total_cmp(&x.1));
    let (m1, m2) = (score[0], score[1]);
    // Drive: closest to e_a; ties go to the lower index (mode 1 of the paper).
    let (d, s) = if m1.2 > m2.2 || (m1.2 == m2.2 && m1.0 < m2.0) {
        (m1.0, m2.0)
    } else {
        (m2.0, m1.0)
    };
    Ok((d, s))
}

/// Natural frequencies (rad/s, ascending) of `M q'' + K q = 0` for a possibly non-symmetric
/// `K` (tuning with `u_in ≠ u_out`): eigenvalues of `L⁻¹ K L⁻ᵀ` after scaling by its
/// largest diagonal entry, so the eigensolver works on an O(1) matrix.
pub fn natural_frequencies(m: MatRef<'_, f64>, k: MatRef<'_, f64>) -> Result<Vec<f64>, GyroError> {
    let n = m.nrows();
    let symmetric = (0..n).all(|i| (0..n).all(|j| k[(i, j)] == k[(j, i)]));
    if symmetric {
        return Ok(Modes::new(m, k)?.omega()?);
    }
    let l = m
        .llt(Side::Lower)
        .map_err(|_| solver::modal::ModalError::MassNotPositiveDefinite { pivot: 0, dim: n })?;
    let l = l.L().to_owned();
    let mut x = k.to_owned();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut a = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(a.as_mut());
    // a = L⁻¹ Kᵀ L⁻ᵀ has the eigenvalues of M⁻¹K (transposition keeps the spectrum).
    let scale = (0..n)
        .map(|i| a[(i, i)].abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let a = Mat::from_fn(n, n, |i, j| a[(i, j)] / scale);
    let ev = a
        .eigenvalues()
        .map_err(|_| solver::modal::ModalError::EigenFailed {
            reason: "general eigensolver did not converge",
        })?;
    let mut w: Vec<f64> = ev.iter().map(|z| (z.re * scale).max(0.0).sqrt()).collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// `α` rounded to the nearest multiple of `resolution` (unchanged for `resolution = 0`), as
/// a potentiometer or a DAC with that step would set it.
pub fn quantize(alpha: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        (alpha / resolution).round() * resolution
    } else {
        alpha
    }
}

/// What the interface can apply (see "What the interface applies" in the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Step of the eigenmode coefficients (`0` = exact).
    pub alpha: f64,
    /// Step of the tuning gain (`0` = exact).
    pub tuning_gain: f64,
    /// Largest applicable `|tuning gain|`.
    pub tuning_gain_limit: f64,
}

impl Resolution {
    /// Exact coefficients and an exact, unlimited tuning gain.
    pub const EXACT: Resolution = Resolution {
        alpha: 0.0,
        tuning_gain: 0.0,
        tuning_gain_limit: f64::INFINITY,
    };

    /// The interface of coefficient step `alpha`, tuning-gain step `tuning_gain` and limit
    /// `tuning_gain_limit`.
    pub const fn new(alpha: f64, tuning_gain: f64, tuning_gain_limit: f64) -> Self {
        Resolution {
            alpha,
            tuning_gain,
            tuning_gain_limit,
        }
    }

    /// Check the values against the ranges of `alpha_resolution`,
    /// `tuning_gain_resolution` and `tuning_gain_limit` in the contract table (the limit
    /// may also be unlimited, as in [`EXACT`](Self::EXACT)).
    pub fn validate(&self) -> Result<(), GyroError> {
        Electronic::AlphaResolution.entry().check(self.alpha)?;
        Electronic::TuningGainResolution
            .entry()
            .check(self.tuning_gain)?;
        if self.tuning_gain_limit != f64::INFINITY {
            Electronic::TuningGainLimit
                .entry()
                .check(self.tuning_gain_limit)?;
        }
        Ok(())
    }

    /// The tuning gain the interface applies for the wanted `g`: rounded to a multiple of
    /// the step, then clipped to the largest applicable magnitude `r ⌊L/r⌋` (`L` for an
    /// exact gain).
    pub fn tuning_gain(&self, g: f64) -> f64 {
        let r = self.tuning_gain;
        let limit = if r > 0.0 && self.tuning_gain_limit.is_finite() {
            (self.tuning_gain_limit / r).floor() * r
        } else {
            self.tuning_gain_limit
        };
        quantize(g, r).clamp(-limit, limit)
    }
}

/// Closed-form alignment and tuning for a device (see the module docs), with exact
/// coefficients.
pub fn calibrate(model: &DeviceModel) -> Result<Calibration, GyroError> {
    calibrate_quantized(model, 0.0)
}

/// As [`calibrate`], with `α_in`, `α_out` rounded to multiples of `alpha_resolution`
/// (`0` = exact) before the tuning gain is computed for them.
pub fn calibrate_quantized(
    model: &DeviceModel,
    alpha_resolution: f64,
) -> Result<Calibration, GyroError> {
    calibrate_for(
        model,
        &Resolution {
            alpha: alpha_resolution,
            ..Resolution::EXACT
        },
    )
}

/// Closed-form alignment and tuning as an interface of resolution `r` applies them: `α`
/// quantized, the tuning gain computed for the quantized `α`, then quantized and clipped
/// ([`Resolution::tuning_gain`]).
pub fn calibrate_for(model: &DeviceModel, r: &Resolution) -> Result<Calibration, GyroError> {
    r.validate()?;
    let alpha_resolution = r.alpha;
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let (mut d, mut s) = gyroscopic_pair(model, &modes)?;
    let shapes = modes.shapes();
    let mut alphas = None;
    for _ in 0..2 {
        let phi_d = column(shapes, d);
        let phi_s = column(shapes, s);
        let a_in = model.drive_pair().alpha_orthogonal_to(&phi_s);
        let a_out = model.sense_pair().alpha_orthogonal_to(&phi_d);
        if let (Some(a_in), Some(a_out)) = (a_in, a_out) {
            alphas = Some((a_in, a_out));
            break;
        }
        std::mem::swap(&mut d, &mut s);
    }
    let (alpha_in, alpha_out) = alphas.ok_or(GyroError::Unreachable { pair: "drive" })?;
    let (alpha_in, alpha_out) = (
        quantize(alpha_in, alpha_resolution),
        quantize(alpha_out, alpha_resolution),
    );
    let phi_d = column(shapes, d);
    let u_in = model.drive_pair().virtual_electrode(alpha_in);
    let u_out = model.pickoff_pair().virtual_electrode(alpha_out);
    let lam = modes.eigenvalues();
    let gain_den = model.k_ref() * dot(&phi_d, &u_in) * dot(&phi_d, &u_out);
    if gain_den == 0.0 || !gain_den.is_finite() {
        return Err(GyroError::Unreachable { pair: "pickoff" });
    }
    let tuning_gain = r.tuning_gain((lam[d] - lam[s]) / gain_den);
    let setting = Setting {
        alpha_in,
        alpha_out,
        tuning_gain,
    };
    calibration_at(model, &modes, (d, s), setting)
}

/// The [`Calibration`] of `setting` on a device whose modes are `modes` and whose
/// gyroscopic pair is `(drive, sense)`: the fabricated and tuned frequencies of the pair and
/// the residual coupling at that setting.
pub fn calibration_at(
    model: &DeviceModel,
    modes: &Modes,
    (d, s): (usize, usize),
    setting: Setting,
) -> Result<Calibration, GyroError> {
    let (alpha_in, alpha_out) = (setting.alpha_in, setting.alpha_out);
    let u_in = model.drive_pair().virtual_electrode(alpha_in);
    let fabricated = modes.omega()?;
    let k_tuned = model.tuned_stiffness(&setting);
    let tuned = natural_frequencies(model.mass(), k_tuned.as_ref())?;
    let s_out = model.sense_pair().virtual_electrode(alpha_out);
    let n = model.dim();
    let mut ku = vec![0.0; n];
    for i in 0..n {
        ku[i] = (0..n).map(|j| k_tuned[(i, j)] * u_in[j]).sum();
    }
    let to_hz = 1.0 / (2.0 * std::f64::consts::PI);
    // The tuned pair: after matching, the drive mode moves onto the sense mode; for n = 2
    // these are the only two frequencies.
    let (td, ts) = if n == 2 {
        (tuned[0], tuned[1])
    } else {
        // N-DOF: the two tuned frequencies closest to the sense-mode frequency.
        let target = fabricated[s];
        let mut idx: Vec<usize> = (0..n).collect();
        idx.sort_by(|&a, &b| {
            (tuned[a] - target)
                .abs()
                .total_cmp(&(tuned[b] - target).abs())
        });
        (tuned[idx[0]], tuned[idx[1]])
    };
    Ok(Calibration {
        setting,
        drive_mode: d,
        sense_mode: s,
        fabricated_hz: [fabricated[d] * to_hz, fabricated[s] * to_hz],
        tuned_hz: [td * to_hz, ts * to_hz],
        residual_coupling: dot(&s_out, &ku) / model.k_ref(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::Gyroscope;
    use crate::params::DeviceParams;

    #[test]
    fn default_device_aligns_on_mode_one_and_matches() {
        let g = Gyroscope::new(DeviceParams::default()).unwrap();
        let model = g.model_at_reference().unwrap();
        let cal = calibrate(&model).unwrap();
        assert_eq!((cal.drive_mode, cal.sense_mode), (0, 1));
        // θ = 90°: α e_a + (1−α) e_b ∥ (cos 10°, sin 10°) ⇒ (1−α)/α = tan 10°.
        let expect = 1.0 / (1.0 + 10f64.to_radians().tan());
        assert!(
            (cal.setting.alpha_in - expect).abs() < 1e-10,
            "{}",
            cal.setting.alpha_in
        );
        assert!((cal.setting.alpha_out - expect).abs() < 1e-10);
        // Matching the lower drive mode to the upper sense mode needs stiffening (g < 0):
        // g = (ω₁² − ω₂²)/ω₀² = −2ρ with ρ = s sqrt(1 − s²/4).
        let s: f64 = 107e-6;
        let rho = s * (1.0 - 0.25 * s * s).sqrt();
        assert!((cal.setting.tuning_gain + 2.0 * rho).abs() < 1e-9 * rho);
        let f0 = g.params().f0;
        let split_after = (cal.tuned_hz[1] - cal.tuned_hz[0]).abs() / f0 * 1e6;
        assert!(split_after < 1e-3, "split after tuning {split_after} ppm");
        assert!(cal.residual_coupling.abs() < 1e-10);
    }

    #[test]
    fn any_pair_angle_reaches_a_mode() {
        for theta in [30.0, 60.0, 90.0, 120.0, 150.0] {
            for psi in [-70.0, -20.0, 0.0, 10.0, 45.0, 80.0] {
                let p = DeviceParams {
                    electrode_pair_angle_deg: theta,
                    misalignment_deg: psi,
                    ..Default::default()
                };
                let model = Gyroscope::new(p).unwrap().model_at_reference().unwrap();
                let cal = calibrate(&model).unwrap();
                let u = model.drive_pair().virtual_electrode(cal.setting.alpha_in);
                let modes = Modes::new(model.mass(), model.stiffness()).unwrap();
                let phi = column(modes.shapes(), cal.drive_mode);
                let len = dot(&phi, &phi).sqrt();
                let cross = (u[0] * phi[1] - u[1] * phi[0]) / len;
                // The eigenvector of a 107 ppm split carries error ~ eps/1e-4 ~ 1e-12.
                assert!(cross.abs() < 1e-10, "θ={theta} ψ={psi}: {cross}");
                assert!(cal.residual_coupling.abs() < 1e-9, "θ={theta} ψ={psi}");
            }
        }
    }
}
