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
//!
//! # Quantized coefficients: what the interface does
//! With `α` on a grid of step `r` (`alpha_resolution`), the virtual electrodes sit off the
//! drive mode by angles `δ_in`, `δ_out` (`δ ≈ 1.34 Δα` for the default pair). Then no tuning
//! gain matches the first-order eigenvalue formula's promise: in the modal frame the tuned
//! stiffness is `diag(λ_d, λ_s) − γ (c_in c_out, c_in s_out; s_in c_out, s_in s_out)`
//! (`c = cos δ`, `s = sin δ`, `γ = g k_ref`), and the gap of its eigenvalues is
//! `2 sqrt(Δ(γ))` with the quadratic
//!
//! ```text
//! Δ(γ) = ((K₁₁ − K₂₂)/2 − γ (u₁w₁ − u₂w₂)/2)² + (K₁₂ − γ u₁w₂)(K₂₁ − γ u₂w₁)     (u = u_in, w = u_out)
//! ```
//!
//! For `δ_in`, `δ_out` of the same sign (both `α` rounded the same way, as the same grid
//! rounds one `α`) the last product stays positive: an avoided crossing whose smallest gap is
//! `≈ 2 |λ_d − λ_s| |δ|` — 0.6 ppm of split at `r` = 0.008, whatever the gain (the closed-form
//! gain is within `O(δ²)` of the minimizer: minimizing moves the split by ~1e-5 ppm). For
//! `δ_in`, `δ_out` of opposite signs the product turns negative near the crossing, `Δ`
//! reaches zero and the pair locks (split 0) — but then the two in-phase zero-rate terms of
//! the matched device, the drive force's leak into the sense mode `∝ δ_in / c_s` and the
//! readout's leak of the drive motion `∝ −δ_out / c_d`, add instead of cancelling: a
//! zero-rate output of ~1000 deg/s at `r` = 0.008 against ~400 deg/s.
//!
//! The paper tunes by "iterative adjustment of the factor α" until "the sense-mode response
//! is minimized" and matches the frequencies by the displacement feedback, so
//! [`calibrate_quantized`] does what that interface does: it tries both grid neighbours of
//! each closed-form `α`, takes for each pair the gain minimizing `Δ` (`γ* = −a₁/(2a₂)` of
//! `Δ = a₂γ² + a₁γ + a₀`), and keeps the pair whose zero-rate sense admittance at the tuned
//! drive frequency is smallest. The residual split of a quantized device is therefore the
//! avoided-crossing gap; only a second actuator that nulls the quadrature coupling (the
//! mode-matching servo's quadrature loop, [`closed_loop`](crate::closed_loop)) removes it.
//! With exact coefficients the gain is the closed form above. For an N-DOF model the
//! first-order gain is used (the 2×2 discriminant is the 2-DOF case).
//!
//! The gain found is the *effective* gain; the one applied is
//! [`DeviceModel::applied_tuning_gain`] of it (the pickoff feedthrough scales the tuning by
//! `1/(1 − ε)`, see [`device`](crate::device)).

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
    /// The closed-form `(α_in, α_out)` before rounding to the coefficient grid.
    pub alpha_exact: [f64; 2],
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

/// As [`calibrate`], with `α_in`, `α_out` on the grid of step `alpha_resolution` (`0` =
/// exact) as the interface sets them ("Quantized coefficients" in the module docs).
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

/// The grid neighbours `(below, above)` of `alpha` on the grid of step `resolution` (both
/// `alpha` itself when it lies on the grid or the resolution is 0).
pub fn grid_neighbours(alpha: f64, resolution: f64) -> [f64; 2] {
    if resolution > 0.0 {
        let lo = (alpha / resolution).floor() * resolution;
        let hi = (alpha / resolution).ceil() * resolution;
        [lo, hi]
    } else {
        [alpha, alpha]
    }
}

/// Closed-form coefficients `(α_in, α_out)` and the gyroscopic pair `(drive, sense)`.
type Alignment = ((f64, f64), (usize, usize));

/// The closed-form `(α_in, α_out)` and the gyroscopic pair `(drive, sense)` of a device.
fn exact_alignment(model: &DeviceModel, modes: &Modes) -> Result<Alignment, GyroError> {
    let (mut d, mut s) = gyroscopic_pair(model, modes)?;
    let shapes = modes.shapes();
    for _ in 0..2 {
        let phi_d = column(shapes, d);
        let phi_s = column(shapes, s);
        let a_in = model.drive_pair().alpha_orthogonal_to(&phi_s);
        let a_out = model.sense_pair().alpha_orthogonal_to(&phi_d);
        if let (Some(a_in), Some(a_out)) = (a_in, a_out) {
            return Ok(((a_in, a_out), (d, s)));
        }
        std::mem::swap(&mut d, &mut s);
    }
    Err(GyroError::Unreachable { pair: "drive" })
}

/// The effective tuning gain (relative to `k_ref`) that minimizes the tuned split of the
/// 2-DOF stiffness for the virtual electrodes `u_in`, `u_out` (module docs), or `None` when
/// the discriminant is not a proper quadratic (then the first-order gain stands).
fn split_minimizing_gain(k: MatRef<'_, f64>, k_ref: f64, u: &[f64], w: &[f64]) -> Option<f64> {
    // In units of k_ref: γ = g k_ref.
    let p0 = 0.5 * (k[(0, 0)] - k[(1, 1)]) / k_ref;
    let p1 = 0.5 * (u[0] * w[0] - u[1] * w[1]);
    let (k12, k21) = (k[(0, 1)] / k_ref, k[(1, 0)] / k_ref);
    let a2 = p1 * p1 + u[0] * u[1] * w[0] * w[1];
    let a1 = -2.0 * p0 * p1 - (k12 * u[1] * w[0] + k21 * u[0] * w[1]);
    (a2 > 0.0 && a2.is_finite() && a1.is_finite()).then(|| -a1 / (2.0 * a2))
}

/// Closed-form alignment and tuning as an interface of resolution `r` applies them
/// ("What the interface applies", "Quantized coefficients" in the module docs): `α` on its
/// grid, the split-minimizing gain for it, applied on the gain's grid within its limit
/// ([`Resolution::tuning_gain`]).
pub fn calibrate_for(model: &DeviceModel, r: &Resolution) -> Result<Calibration, GyroError> {
    r.validate()?;
    let alpha_resolution = r.alpha;
    let applied = |g: f64| r.tuning_gain(g);
    let modes = Modes::new(model.mass(), model.stiffness())?;
    let ((a_in, a_out), (d, s)) = exact_alignment(model, &modes)?;
    let phi_d = column(modes.shapes(), d);
    let lam = modes.eigenvalues();
    let n = model.dim();
    let mut best: Option<(f64, Calibration)> = None;
    let ins = grid_neighbours(a_in, alpha_resolution);
    let outs = grid_neighbours(a_out, alpha_resolution);
    for (i, &alpha_in) in ins.iter().enumerate() {
        for (j, &alpha_out) in outs.iter().enumerate() {
            // Equal neighbours (exact α or α on the grid): one candidate.
            if (i == 1 && ins[0] == ins[1]) || (j == 1 && outs[0] == outs[1]) {
                continue;
            }
            let u_in = model.drive_pair().virtual_electrode(alpha_in);
            let u_out = model.pickoff_pair().virtual_electrode(alpha_out);
            let gain_den = model.k_ref() * dot(&phi_d, &u_in) * dot(&phi_d, &u_out);
            if gain_den == 0.0 || !gain_den.is_finite() {
                continue;
            }
            let first_order = (lam[d] - lam[s]) / gain_den;
            let effective = if n == 2 && alpha_resolution > 0.0 {
                split_minimizing_gain(model.stiffness(), model.k_ref(), &u_in, &u_out)
                    .unwrap_or(first_order)
            } else {
                first_order
            };
            let setting = Setting {
                alpha_in,
                alpha_out,
                tuning_gain: applied(model.applied_tuning_gain(effective)),
            };
            let cal = Calibration {
                alpha_exact: [a_in, a_out],
                ..calibration_at(model, &modes, (d, s), setting)?
            };
            let zro = zero_rate_admittance(model, &setting, cal.tuned_hz[0])?;
            if best.as_ref().is_none_or(|(bz, _)| zro < *bz) {
                best = Some((zro, cal));
            }
        }
    }
    best.map(|b| b.1)
        .ok_or(GyroError::Unreachable { pair: "pickoff" })
}

/// `|Y_s|`, the zero-rate sense admittance at `f_hz` (A/V): what the interface minimizes.
fn zero_rate_admittance(model: &DeviceModel, s: &Setting, f_hz: f64) -> Result<f64, GyroError> {
    let r = model.resonator(s)?;
    Ok(r.response(2.0 * std::f64::consts::PI * f_hz, 0.0)?
        .sense
        .norm())
}

/// The [`Calibration`] of `setting` on a device whose modes are `modes` and whose
/// gyroscopic pair is `(drive, sense)`: the fabricated and tuned frequencies of the pair and
/// the residual coupling at that setting; `alpha_exact` the setting's own coefficients
/// ([`calibrate_for`] puts the closed-form ones there).
pub fn calibration_at(
    model: &DeviceModel,
    modes: &Modes,
    (d, s): (usize, usize),
    setting: Setting,
) -> Result<Calibration, GyroError> {
    let u_in = model.drive_pair().virtual_electrode(setting.alpha_in);
    let fabricated = modes.omega()?;
    let k_tuned = model.tuned_stiffness(&setting);
    let tuned = natural_frequencies(model.mass(), k_tuned.as_ref())?;
    let s_out = model.sense_pair().virtual_electrode(setting.alpha_out);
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
        alpha_exact: [setting.alpha_in, setting.alpha_out],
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
        // The gain that acts is −2ρ; the one applied is corrected for the pickoff
        // feedthrough's 1/(1 − ε) (device docs, "Feedthrough").
        let effective = model.effective_tuning_gain(cal.setting.tuning_gain);
        assert!((effective + 2.0 * rho).abs() < 1e-9 * rho, "{effective}");
        let ideal = Gyroscope::new(DeviceParams::ideal()).unwrap();
        let cal0 = calibrate(&ideal.model_at_reference().unwrap()).unwrap();
        assert!((cal0.setting.tuning_gain + 2.0 * rho).abs() < 1e-9 * rho);
        assert!(cal.setting.tuning_gain != cal0.setting.tuning_gain);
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
