//! The carrier-level time-domain model of the mechanical part, as an [`OdeSystem`].
//!
//! State `y = (q, v) ∈ ℝ²ᴺ`, drive voltage `V(t) = V_d cos(ω t + φ₀)`, rate `Ω(t)`:
//!
//! ```text
//! q' = v
//! v' = M⁻¹ (b_d V(t) − (C + Ω(t) G) v − K q)
//! i_d = (c_d · v + C_fp V'(t)) / (1 − ε),   i_s = c_s · v + C_fs (V'(t) + k_fb c_d · v) / (1 − ε)
//! ```
//!
//! with the feedthrough terms of the resonator (see [`device`](crate::device),
//! "Feedthrough"; all zero without port couplings).
//!
//! `M⁻¹` is applied once at construction (Cholesky of `M`), so the right-hand side is a few
//! fixed-size (`N × N`, nalgebra) products: the 3.15 MHz carrier needs millions of them.
//! The eigenmode coefficients, tuning gain and temperature enter through the
//! [`Resonator`] the model is built from.

use crate::device::{Feedthrough, Resonator};
use crate::error::GyroError;
use faer::{MatMut, Side};
use nalgebra::{SMatrix, SVector};
use solver::ode::OdeSystem;

/// Mechanical ODE of an `N`-DOF resonator with rate input `rate(t)` (rad/s).
#[derive(Clone)]
pub struct CarrierOde<const N: usize, R> {
    minv_k: SMatrix<f64, N, N>,
    minv_c: SMatrix<f64, N, N>,
    minv_g: SMatrix<f64, N, N>,
    minv_b: SVector<f64, N>,
    pickoff: SVector<f64, N>,
    sense: SVector<f64, N>,
    feedthrough: Feedthrough,
    /// Drive amplitude `V_d` (V).
    pub drive_voltage: f64,
    /// Drive frequency `ω` (rad/s).
    pub omega: f64,
    /// Drive phase at `t = 0` (rad).
    pub phase: f64,
    rate: R,
}

impl<const N: usize, R> std::fmt::Debug for CarrierOde<N, R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CarrierOde")
            .field("n", &N)
            .field("drive_voltage", &self.drive_voltage)
            .field("omega", &self.omega)
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl<const N: usize, R: Fn(f64) -> f64> CarrierOde<N, R> {
    /// Build from a resonator of dimension `N`, a drive amplitude and frequency, and a rate.
    pub fn new(
        res: &Resonator,
        drive_voltage: f64,
        omega: f64,
        rate: R,
    ) -> Result<Self, GyroError> {
        if res.dim() != N {
            return Err(GyroError::Dimension {
                what: "carrier ODE resonator",
                expected: N,
                got: res.dim(),
            });
        }
        for (name, v) in [("drive_voltage", drive_voltage), ("drive frequency", omega)] {
            GyroError::check_finite(name, v)?;
        }
        let llt = res.mass.llt(Side::Lower).map_err(|_| {
            GyroError::Modal(solver::modal::ModalError::MassNotPositiveDefinite {
                pivot: 0,
                dim: N,
            })
        })?;
        let apply = |a: &faer::Mat<f64>| -> SMatrix<f64, N, N> {
            let x = faer::linalg::solvers::Solve::solve(&llt, a);
            SMatrix::from_fn(|i, j| x[(i, j)])
        };
        let bmat = faer::Mat::from_fn(N, 1, |i, _| res.drive[i]);
        let b = faer::linalg::solvers::Solve::solve(&llt, &bmat);
        Ok(CarrierOde {
            minv_k: apply(&res.stiffness),
            minv_c: apply(&res.damping),
            minv_g: apply(&res.coriolis),
            minv_b: SVector::from_fn(|i, _| b[(i, 0)]),
            pickoff: SVector::from_fn(|i, _| res.pickoff[i]),
            sense: SVector::from_fn(|i, _| res.sense[i]),
            feedthrough: res.feedthrough,
            drive_voltage,
            omega,
            phase: 0.0,
            rate,
        })
    }

    /// Drive voltage at `t`.
    #[inline]
    pub fn voltage(&self, t: f64) -> f64 {
        self.drive_voltage * (self.omega * t + self.phase).cos()
    }

    /// `(i_d, i_s)` (A) for a state `y = (q, v)` at `t`, feedthrough included.
    pub fn currents(&self, t: f64, y: &[f64]) -> (f64, f64) {
        let v = SVector::<f64, N>::from_fn(|i, _| y[N + i]);
        let ft = &self.feedthrough;
        let dv = -self.drive_voltage * self.omega * (self.omega * t + self.phase).sin();
        let cd_v = self.pickoff.dot(&v);
        let id = (cd_v + ft.pickoff * dv) * ft.loop_gain;
        let is = self.sense.dot(&v) + ft.sense * (dv + ft.feedback * cd_v) * ft.loop_gain;
        (id, is)
    }
}

impl<const N: usize, R: Fn(f64) -> f64> OdeSystem for CarrierOde<N, R> {
    fn dim(&self) -> usize {
        2 * N
    }

    #[inline]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let q = SVector::<f64, N>::from_fn(|i, _| y[i]);
        let v = SVector::<f64, N>::from_fn(|i, _| y[N + i]);
        let rate = (self.rate)(t);
        let a = self.minv_b * self.voltage(t)
            - (self.minv_c + self.minv_g * rate) * v
            - self.minv_k * q;
        dydt[..N].copy_from_slice(&y[N..2 * N]);
        dydt[N..2 * N].copy_from_slice(a.as_slice());
    }

    fn jacobian(&self, t: f64, _y: &[f64], mut jac: MatMut<'_, f64>) -> bool {
        let rate = (self.rate)(t);
        for i in 0..N {
            for j in 0..N {
                jac[(i, j)] = 0.0;
                jac[(i, N + j)] = if i == j { 1.0 } else { 0.0 };
                jac[(N + i, j)] = -self.minv_k[(i, j)];
                jac[(N + i, N + j)] = -(self.minv_c[(i, j)] + rate * self.minv_g[(i, j)]);
            }
        }
        true
    }
}
