//! The envelope's right-hand side with the phase detector output, the NCO frequency and the
//! rate given ([`Core`]), for the fast path's linearization (`fast.rs`): the locked steady
//! state at a rate, the Jacobian from the parts the right-hand side is affine in, and its
//! derivatives in the NCO frequency and the rate.

use super::io::Inputs;
use super::model::{Mech, NoiseTerms, StepModel, C, ENVELOPE_DIM};
use crate::electronics::{idx, phase_detector, Loop};
use solver::ode::exponential::Matrix;

const N: usize = ENVELOPE_DIM;
/// Noise inputs of an interval in the frame of its phase jitter `φ_n`:
/// `[Re F₁, Im F₁, Re F₂, Im F₂, Re N, Im N, Re b, Im b]`, `b = e^{jφ_n}` × the bias current.
pub(super) const NOISE_INPUTS: usize = 8;

/// The noise terms of the first seven noise inputs (the quadrature bias has no counterpart in
/// the model's terms; its column is formed from the in-phase one).
fn terms(n: &[f64; NOISE_INPUTS]) -> NoiseTerms {
    NoiseTerms {
        force: [C::new(n[0], n[1]), C::new(n[2], n[3])],
        current: C::new(n[4], n[5]),
        bias_current: n[6],
    }
}

/// The right-hand side with `θ`, `ω`, the rate and `φ_n` given (see [`StepModel::envelope_rhs`]).
pub(super) struct Core<'a> {
    pub(super) model: &'a StepModel,
    pub(super) mech: Mech,
    pub(super) inputs: Inputs,
    pub(super) omega_c: f64,
}

impl Core<'_> {
    pub(super) fn eval(
        &self,
        y: &[f64; N],
        n: &[f64; NOISE_INPUTS],
        theta: f64,
        omega: f64,
        rate: f64,
    ) -> [f64; N] {
        let u = Inputs {
            rate,
            ..self.inputs
        };
        let e = &self.model.electronics;
        let mut d = [0.0; N];
        self.model
            .envelope_rhs(&self.mech, &u, e, &terms(n), y, theta, omega, None, &mut d);
        d
    }

    /// The whole right-hand side (`θ`, `ω` those of `y`).
    pub(super) fn full(&self, y: &[f64; N], n: &[f64; NOISE_INPUTS], rate: f64) -> [f64; N] {
        let theta = Loop::theta(y);
        let omega = self.model.electronics.omega_at(y, theta);
        self.eval(y, n, theta, omega, rate)
    }

    /// `F` at `y` with `θ`, `ω` and the rate given, no noise.
    pub(super) fn held(&self, y: &[f64; N], theta: f64, omega: f64, rate: f64) -> [f64; N] {
        self.eval(y, &[0.0; NOISE_INPUTS], theta, omega, rate)
    }

    /// `∂F/∂ω` at `y` (θ and the rate held): Richardson's extrapolation of central differences
    /// at 1 and 2 rad/s. `F` is rational in `ω` on the scale of the resonance width (~10³
    /// rad/s), so the truncation is of order (1/10³)⁴; the rounding of `F` (the stiffness and
    /// inertia terms cancel to ~2e-9 of the phasor per second) divided by the step stays below
    /// 1e-8 relative.
    pub(super) fn omega_derivative(
        &self,
        y: &[f64; N],
        theta: f64,
        omega: f64,
        rate: f64,
    ) -> [f64; N] {
        let d = |e: f64| -> [f64; N] {
            let (a, b) = (
                self.held(y, theta, omega + e, rate),
                self.held(y, theta, omega - e, rate),
            );
            std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * e))
        };
        let (d1, d2) = (d(1.0), d(2.0));
        std::array::from_fn(|i| (4.0 * d1[i] - d2[i]) / 3.0)
    }

    /// `∂f/∂Ω` at the reference: the rate enters through `C + ΩG` only, `F` is linear in it but
    /// for the `ΩG` of the inverted `(2jωM + C + ΩG)` (relative 1e-8 per rad/s), so central
    /// differences at 0.25 rad/s with Richardson's step are exact to rounding over the step.
    pub(super) fn rate_derivative(&self, y: &[f64; N], omega: f64, rate: f64) -> [f64; N] {
        let theta = Loop::theta(y);
        let d = |e: f64| -> [f64; N] {
            let (a, b) = (
                self.held(y, theta, omega, rate + e),
                self.held(y, theta, omega, rate - e),
            );
            std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * e))
        };
        let (d1, d2) = (d(0.25), d(0.5));
        std::array::from_fn(|i| (4.0 * d1[i] - d2[i]) / 3.0)
    }

    /// The Jacobian of the whole right-hand side at `y_r` (`ω(y_r) = ω_r`), assembled from
    /// the parts it is exact in: with `θ` and `ω` held `F` is affine in the state (each column
    /// a difference over a whole scale `atol/rtol`, exact to rounding) and in `θ`; the phase
    /// detector's gradient is `(−Q_d, I_d)/r²`; `ω = ω_c + K_p θ + z` enters through
    /// [`omega_derivative`](Self::omega_derivative). Small-step differences of the whole
    /// right-hand side would lose ~1e-6 relative to the cancellation of stiffness and inertia
    /// in the mechanical rows, which the sense channel (tolerances of the rate signal, ~1e-3 of
    /// the drive's) would see.
    pub(super) fn jacobian(
        &self,
        y_r: &[f64; N],
        omega_r: f64,
        rate: f64,
        w: &[f64; N],
        rtol: f64,
    ) -> Matrix<N> {
        let theta = Loop::theta(y_r);
        let mut l: Matrix<N> = [[0.0; N]; N];
        for (j, col) in l.iter_mut().enumerate() {
            let s = w[j] / rtol;
            let (mut yp, mut ym) = (*y_r, *y_r);
            yp[j] += s;
            ym[j] -= s;
            let (fp, fm) = (
                self.held(&yp, theta, omega_r, rate),
                self.held(&ym, theta, omega_r, rate),
            );
            *col = std::array::from_fn(|i| (fp[i] - fm[i]) / (yp[j] - ym[j]));
        }
        let (ta, tb) = (
            self.held(y_r, theta + 1.0, omega_r, rate),
            self.held(y_r, theta - 1.0, omega_r, rate),
        );
        let f_theta: [f64; N] = std::array::from_fn(|i| (ta[i] - tb[i]) / 2.0);
        let f_omega = self.omega_derivative(y_r, theta, omega_r, rate);
        let kp = self.model.electronics.gains.kp;
        let (i_d, q_d) = (y_r[idx::DRIVE], y_r[idx::DRIVE + 1]);
        let r2 = i_d * i_d + q_d * q_d;
        for (j, g) in [(idx::DRIVE, -q_d / r2), (idx::DRIVE + 1, i_d / r2)] {
            for i in 0..N {
                l[j][i] += (f_theta[i] + kp * f_omega[i]) * g;
            }
        }
        for i in 0..N {
            l[idx::Z][i] += f_omega[i];
        }
        l
    }

    /// The locked steady state at `rate`: `ω` with a real positive pickoff current (Newton on
    /// its phase, from `omega0`) and the state there; `None` if Newton does not converge. The
    /// currents are the right-hand side's ([`Mech::envelope_currents`]: the motional current
    /// with the feedthrough of the drive pair, held `V_d`): a reference without the
    /// feedthrough is not the point the loop locks to, and every interval's remainder bound
    /// then refused it.
    pub(super) fn steady_state(&self, rate: f64, omega0: f64) -> Option<([f64; N], f64)> {
        let m = &self.mech;
        let vd = self.inputs.drive_voltage;
        let solve = |omega: f64| -> ([C; 2], (C, C)) {
            let d = |i: usize, j: usize| {
                let mij = if i == j { m.m } else { 0.0 };
                C::new(
                    m.kg[i][j] - omega * omega * mij,
                    omega * (m.c[i][j] + rate * m.g[i][j]),
                )
            };
            let (a, b, c, dd) = (d(0, 0), d(0, 1), d(1, 0), d(1, 1));
            let inv = (a * dd - b * c).recip();
            let r = [C::new(m.b[0] * vd, 0.0), C::new(m.b[1] * vd, 0.0)];
            let q = [(dd * r[0] - b * r[1]) * inv, (a * r[1] - c * r[0]) * inv];
            let jw = C::new(0.0, omega);
            (
                q,
                m.envelope_currents([jw * q[0], jw * q[1]], omega, vd, 0.0),
            )
        };
        let phase = |omega: f64| {
            let (_, (p, _)) = solve(omega);
            p.im / p.re
        };
        // The envelope's damping rate: the scale of the resonance in ω.
        let width = (m.c[0][0] / (2.0 * m.m)).abs().max(1e-9 * omega0.abs());
        let mut omega = omega0;
        let mut converged = false;
        for _ in 0..40 {
            let dw = 1e-3 * width;
            let slope = (phase(omega + dw) - phase(omega - dw)) / (2.0 * dw);
            let step = phase(omega) / slope;
            if !step.is_finite() {
                return None;
            }
            omega -= step;
            if step.abs() <= 1e-14 * omega.abs() {
                converged = true;
                break;
            }
        }
        let (q, (p, sv)) = solve(omega);
        if !converged || p.re.is_nan() || p.re <= 0.0 {
            return None;
        }
        let e = &self.model.electronics;
        let (si, sq) = e.sense_rotate(sv.re, sv.im);
        let mut y = [0.0; N];
        y[idx::DRIVE] = p.re;
        y[idx::DRIVE + 1] = p.im;
        y[idx::SENSE] = si;
        y[idx::SENSE + 1] = sq;
        let theta = phase_detector(p.im, p.re);
        y[idx::Z] = omega - self.omega_c - e.gains.kp * theta;
        y[idx::MECH] = q[0].re;
        y[idx::MECH + 1] = q[0].im;
        y[idx::MECH + 2] = q[1].re;
        y[idx::MECH + 3] = q[1].im;
        Some((y, omega))
    }
}
