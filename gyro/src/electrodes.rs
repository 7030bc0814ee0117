//! Electrode pairs and virtual (eigenmode) electrodes.
//!
//! An electrode is a unit vector `e` in configuration space (for the 2-DOF gyroscope: the
//! modal plane). A voltage `V` on it applies the generalized force `η V e`; the current it
//! delivers to a virtual-ground amplifier is `η e · q'`.
//!
//! A **pair** `(e_a, e_b)` with `cos θ = e_a · e_b`, driven (or read) with the coefficients
//! `α` and `1 − α`, acts as one **virtual electrode**
//!
//! ```text
//! u(α) = (α e_a + (1 − α) e_b) / N(α),     N(α) = sqrt(2 α (α − 1)(1 − cos θ) + 1)
//! ```
//!
//! since `|α e_a + (1 − α) e_b|² = 1 − 2 α (1 − α)(1 − cos θ) = N(α)²`: the virtual electrode
//! has unit length for every real `α`, and `α` sweeps its direction along the line through
//! `e_a` and `e_b` (α = 1 is `e_a`, α = 0 is `e_b`). Every direction in the pair's plane except
//! `±(e_a − e_b)/|e_a − e_b|` is reached by exactly one `α` (up to sign).

use crate::contract::Device;
use crate::error::GyroError;

/// Two electrodes used with the coefficients `α`, `1 − α`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElectrodePair {
    a: Vec<f64>,
    b: Vec<f64>,
    cos_theta: f64,
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(p, q)| p * q).sum()
}

impl ElectrodePair {
    /// A pair from two electrode vectors of equal dimension (normalized to unit length).
    ///
    /// Fails for mismatched or empty dimensions, non-finite entries, zero vectors, and
    /// parallel electrodes (the angle must lie strictly between 0 and 180 degrees).
    pub fn new(a: &[f64], b: &[f64]) -> Result<Self, GyroError> {
        if a.is_empty() || a.len() != b.len() {
            return Err(GyroError::Dimension {
                what: "electrode pair",
                expected: a.len(),
                got: b.len(),
            });
        }
        if let Some(&x) = a.iter().chain(b).find(|x| !x.is_finite()) {
            return Err(GyroError::NotFinite {
                name: "electrode vector",
                value: x,
            });
        }
        let na = dot(a, a).sqrt();
        let nb = dot(b, b).sqrt();
        if na == 0.0 || nb == 0.0 {
            return Err(GyroError::ZeroElectrode {
                which: if na == 0.0 { "a" } else { "b" },
            });
        }
        let a: Vec<f64> = a.iter().map(|x| x / na).collect();
        let b: Vec<f64> = b.iter().map(|x| x / nb).collect();
        let cos_theta = dot(&a, &b).clamp(-1.0, 1.0);
        // Parallel within rounding: the pair spans a line, not a plane.
        if 1.0 - cos_theta.abs() <= 1e-12 {
            return Err(GyroError::ParallelElectrodes {
                angle_deg: cos_theta.acos().to_degrees(),
            });
        }
        Ok(ElectrodePair { a, b, cos_theta })
    }

    /// The planar pair `e_a = (1, 0)`, `e_b = (cos θ, sin θ)`, rotated by `rotation_deg`.
    pub fn planar(theta_deg: f64, rotation_deg: f64) -> Result<Self, GyroError> {
        Device::ElectrodePairAngleDeg.entry().check(theta_deg)?;
        let (sr, cr) = rotation_deg.to_radians().sin_cos();
        let (sb, cb) = (theta_deg + rotation_deg).to_radians().sin_cos();
        let mut p = ElectrodePair::new(&[cr, sr], &[cb, sb])?;
        // Exact in the common case θ = 90°: keep the analytic cosine.
        p.cos_theta = theta_deg.to_radians().cos();
        Ok(p)
    }

    /// Dimension of the configuration space.
    pub fn dim(&self) -> usize {
        self.a.len()
    }

    /// Electrode `e_a` (coefficient `α`).
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Electrode `e_b` (coefficient `1 − α`).
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// `cos θ = e_a · e_b`.
    pub fn cos_theta(&self) -> f64 {
        self.cos_theta
    }

    /// The normalization `N(α)`.
    pub fn normalization(&self, alpha: f64) -> f64 {
        (2.0 * alpha * (alpha - 1.0) * (1.0 - self.cos_theta) + 1.0).sqrt()
    }

    /// The virtual electrode `u(α)` into `out` (length [`dim`](Self::dim)).
    pub fn virtual_electrode_into(&self, alpha: f64, out: &mut [f64]) {
        let n = self.normalization(alpha);
        let (wa, wb) = (alpha / n, (1.0 - alpha) / n);
        for ((o, a), b) in out.iter_mut().zip(&self.a).zip(&self.b) {
            *o = wa * a + wb * b;
        }
    }

    /// The virtual electrode `u(α)`.
    pub fn virtual_electrode(&self, alpha: f64) -> Vec<f64> {
        let mut u = vec![0.0; self.dim()];
        self.virtual_electrode_into(alpha, &mut u);
        u
    }

    /// The unit vector of the pair's plane orthogonal to `u` (a vector of that plane), on
    /// the side of `e_b` (Gram–Schmidt of `e_b` against `u`; of `e_a` when `e_b ∥ u`).
    pub fn orthogonal_in_plane(&self, u: &[f64]) -> Vec<f64> {
        let uu = dot(u, u).max(f64::MIN_POSITIVE);
        let reject = |e: &[f64]| -> Vec<f64> {
            let k = dot(e, u) / uu;
            e.iter().zip(u).map(|(x, y)| x - k * y).collect()
        };
        let mut v = reject(&self.b);
        if dot(&v, &v) < 1e-24 {
            v = reject(&self.a);
        }
        let n = dot(&v, &v).sqrt();
        v.iter().map(|x| x / n).collect()
    }

    /// The `α` for which `u(α) · v = 0`, if one exists.
    ///
    /// `u(α)·v ∝ α (e_a·v) + (1 − α)(e_b·v)` is linear in `α`; it has one root unless
    /// `e_a·v = e_b·v` (then either every `α` or none works, and `None` is returned).
    pub fn alpha_orthogonal_to(&self, v: &[f64]) -> Option<f64> {
        let pa = dot(&self.a, v);
        let pb = dot(&self.b, v);
        let denom = pb - pa;
        let scale = pa.abs().max(pb.abs());
        if scale == 0.0 || denom.abs() <= 1e-12 * scale {
            return None;
        }
        Some(pb / denom)
    }
}

/// The virtual electrode `u(α)` of the planar pair `e_a = (1, 0)`, `e_b = (cos θ, sin θ)`,
/// without allocation (the closed loop evaluates it on every step).
pub fn planar_virtual(theta_deg: f64, alpha: f64) -> [f64; 2] {
    let (sb, cb) = theta_deg.to_radians().sin_cos();
    let n = (2.0 * alpha * (alpha - 1.0) * (1.0 - cb) + 1.0).sqrt();
    [(alpha + (1.0 - alpha) * cb) / n, (1.0 - alpha) * sb / n]
}

/// [`ElectrodePair::orthogonal_in_plane`] of the planar pair without allocation: `u` rotated
/// by +90° when `e_b` lies on that side of it (always for `θ = 90°` and `α` in `(0, 1]`), by
/// −90° otherwise.
pub fn planar_orthogonal(theta_deg: f64, u: [f64; 2]) -> [f64; 2] {
    let (sb, cb) = theta_deg.to_radians().sin_cos();
    let v = [-u[1], u[0]];
    let side = v[0] * cb + v[1] * sb;
    if side > 0.0 || (side == 0.0 && v[0] > 0.0) {
        v
    } else {
        [u[1], -u[0]]
    }
}

/// The sense direction of a pickoff direction `u`: `u` rotated by −90° in the modal plane,
/// `(u_y, −u_x)` (the sense pairs of the 2-DOF gyroscope).
pub fn sense_direction(u: [f64; 2]) -> [f64; 2] {
    [u[1], -u[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virtual_electrode_has_unit_length_for_every_alpha() {
        for theta in [10.0, 45.0, 90.0, 135.0, 170.0] {
            let p = ElectrodePair::planar(theta, 0.0).unwrap();
            for alpha in [-3.0, -0.5, 0.0, 0.3, 0.5, 1.0, 1.7, 10.0] {
                let u = p.virtual_electrode(alpha);
                let len = dot(&u, &u).sqrt();
                // Rounding of α e_a + (1−α) e_b is relative to |α| + |1−α|, not to the
                // (possibly much shorter) result N(α): the bound carries that amplification.
                let amp = (alpha.abs() + (1.0 - alpha).abs()) / p.normalization(alpha);
                assert!(
                    (len - 1.0).abs() < 4.0 * amp * f64::EPSILON,
                    "θ={theta} α={alpha}"
                );
            }
            assert_eq!(p.virtual_electrode(1.0), vec![1.0, 0.0]);
        }
    }

    #[test]
    fn alpha_orthogonal_to_hits_the_direction() {
        let p = ElectrodePair::planar(90.0, 0.0).unwrap();
        for psi in [-80.0f64, -10.0, 0.0, 10.0, 30.0, 60.0] {
            // A direction at angle ψ; the normal to it is at ψ + 90°.
            let (s, c) = psi.to_radians().sin_cos();
            let alpha = p.alpha_orthogonal_to(&[-s, c]).unwrap();
            let u = p.virtual_electrode(alpha);
            // u ∥ (cos ψ, sin ψ): cross product zero to rounding.
            assert!((u[0] * s - u[1] * c).abs() < 1e-14, "ψ={psi}");
        }
        // θ = 90°: direction of e_a − e_b (−45°) cannot be reached.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!(p.alpha_orthogonal_to(&[s, s]).is_none());
    }

    #[test]
    fn planar_helpers_agree_with_the_pair() {
        for theta in [30.0, 90.0, 150.0] {
            let p = ElectrodePair::planar(theta, 0.0).unwrap();
            let s = ElectrodePair::planar(theta, -90.0).unwrap();
            for alpha in [-1.0, 0.2, 0.85, 1.0, 3.0] {
                let u = p.virtual_electrode(alpha);
                let v = planar_virtual(theta, alpha);
                let w = s.virtual_electrode(alpha);
                let sd = sense_direction(v);
                for i in 0..2 {
                    assert!((u[i] - v[i]).abs() < 1e-15 && (w[i] - sd[i]).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn orthogonal_direction_is_unit_in_plane_and_matches_planar() {
        for theta in [30.0, 90.0, 150.0] {
            let p = ElectrodePair::planar(theta, 0.0).unwrap();
            for alpha in [-1.0, 0.0, 0.2, 0.85, 1.0, 3.0] {
                let u = p.virtual_electrode(alpha);
                let v = p.orthogonal_in_plane(&u);
                assert!(dot(&u, &v).abs() < 1e-15 && (dot(&v, &v) - 1.0).abs() < 1e-15);
                let w = planar_orthogonal(theta, [u[0], u[1]]);
                assert!(
                    (w[0] - v[0]).abs() < 1e-15 && (w[1] - v[1]).abs() < 1e-15,
                    "θ={theta} α={alpha}"
                );
            }
        }
    }

    #[test]
    fn bad_pairs_are_errors() {
        assert!(ElectrodePair::planar(0.0, 0.0).is_err());
        assert!(ElectrodePair::planar(180.0, 0.0).is_err());
        assert!(ElectrodePair::new(&[1.0, 0.0], &[2.0, 0.0]).is_err());
        assert!(ElectrodePair::new(&[1.0, 0.0], &[1.0]).is_err());
        assert!(ElectrodePair::new(&[0.0, 0.0], &[1.0, 0.0]).is_err());
    }
}
