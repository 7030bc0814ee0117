//! Frequency-domain analysis of a [`Resonator`].
//!
//! # Harmonic response
//! For a drive voltage `V(t) = Re(V̂ e^{jωt})` at a constant rate `Ω`, the steady state is
//! `q = Re(X e^{jωt})` with
//!
//! ```text
//! D(ω, Ω) X = b_d V̂,    D(ω, Ω) = K − ω² M + jω (C + Ω G)
//! ```
//!
//! and the currents per volt are `Y_d = jω c_d·X`, `Y_s = jω c_s·X` (admittances, A/V),
//! plus the feedthrough terms of [`device`](crate::device) ("Feedthrough"):
//! `Y_d = jω (c_d·X + C_fp)/(1 − ε)`, `Y_s = jω c_s·X + jω C_fs (1 + k_fb c_d·X)/(1 − ε)`
//! (`b_d` then already carries the `1/(1 − ε)`).
//! Demodulating a current phasor `S` against the drive with the phase shift `φ` gives the
//! in-phase and quadrature components `I + jQ = S e^{−jφ}`.
//!
//! # Drive resonance
//! The drive loop keeps the pickoff current in phase with the drive voltage, so the drive
//! (operating) frequency is the root of `Im Y_d(ω) = 0` with `Re Y_d > 0` next to the drive
//! mode; for a single mode `Y_d = jω η²/(k − mω² + jωc)` this is `ω = sqrt(k/m)`, the peak of
//! `|Y_d|`. The mechanical bandwidth is the full width between the half-power points of
//! `|Y_d|`, `≈ ω₀/Q` for a single mode.
//!
//! # Rate response (sidebands)
//! A sinusoidal rate `Ω(t) = Ω₀ cos ω_m t` acting on the drive motion `Re(X₀ e^{jωt})`
//! produces the Coriolis force `−Ω(t) G q'`, whose components at `ω ± ω_m` are
//! `F± = −(Ω₀/2) jω G X₀`. To first order in `Ω₀` the responses are
//! `X± = D(ω ± ω_m, 0)⁻¹ F±`, the sense current has the phasors `S± = j(ω ± ω_m) c_s·X±`,
//! and the demodulated in-phase output is `Re(H(ω_m) Ω₀ e^{jω_m t})` with
//!
//! ```text
//! H(ω_m) = (S₊ e^{−jφ} + conj(S₋) e^{jφ}) / Ω₀ .
//! ```
//!
//! `H(0)` is the (open-loop) scale factor in A/(rad/s) per volt of drive; the rate bandwidth
//! is the first `ω_m` where `|H(ω_m)| = |H(0)|/√2` (`ω₀/2Q` at mode matching).

use crate::device::Resonator;
use crate::error::GyroError;
use faer::dyn_stack::MemStack;
use faer::linalg::lu::partial_pivoting::{factor, solve as lu_solve};
use faer::linalg::solvers::Solve;
use faer::{c64, Conj, Mat, MatMut, MatRef};
use std::mem::MaybeUninit;

/// Largest number of modes [`Resonator::solve`] factors in stack buffers.
const SMALL: usize = 4;
/// Bytes of stack scratch offered to faer's LU (it needs none for such sizes; more, and the
/// solve takes the heap path).
const SCRATCH_BYTES: usize = 512;

/// `max |d_ij|`.
fn max_norm(d: MatRef<'_, c64>) -> f64 {
    let mut scale = 0.0f64;
    for j in 0..d.ncols() {
        for i in 0..d.nrows() {
            scale = scale.max(d[(i, j)].norm());
        }
    }
    scale
}

/// Every pivot (the diagonal of `u`) finite and above rounding of `scale`, else singular.
fn pivots_ok(u: MatRef<'_, c64>, scale: f64, omega: f64) -> Result<(), GyroError> {
    let n = u.nrows();
    for i in 0..n {
        let p = u[(i, i)].norm();
        if !(p.is_finite() && p > 16.0 * f64::EPSILON * scale * n as f64) {
            return Err(GyroError::Singular { omega });
        }
    }
    Ok(())
}

/// Steady-state response to one volt of drive at one frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct PortResponse {
    /// Displacement phasor `X` (m per V).
    pub displacement: Vec<c64>,
    /// Pickoff admittance `Y_d = i_d / V` (A/V).
    pub pickoff: c64,
    /// Sense transadmittance `Y_s = i_s / V` (A/V).
    pub sense: c64,
}

/// In-phase and quadrature components `I + jQ = S e^{−jφ}` of a phasor `S`.
pub fn demodulate(s: c64, phase_rad: f64) -> (f64, f64) {
    let z = s * c64::new(phase_rad.cos(), -phase_rad.sin());
    (z.re, z.im)
}

fn dot_c(a: &[f64], x: &[c64]) -> c64 {
    a.iter()
        .zip(x)
        .fold(c64::new(0.0, 0.0), |acc, (p, q)| acc + *q * *p)
}

impl Resonator {
    /// `D(ω, Ω) = K − ω² M + jω (C + Ω G)`.
    pub fn dynamic_stiffness(&self, omega: f64, rate: f64) -> Mat<c64> {
        let n = self.dim();
        Mat::from_fn(n, n, |i, j| self.stiffness_entry(omega, rate, i, j))
    }

    /// Solve `D(ω, Ω) X = f`, with a pivot check (singular within rounding is an error).
    ///
    /// faer's LU with partial pivoting; for up to [`SMALL`] modes (every device here has
    /// two) factored in place in buffers on the stack, the same routines and arithmetic as
    /// `Mat::partial_piv_lu` without its heap allocations (the calibration's bisection of the
    /// drive resonance solves some forty of these).
    pub fn solve(&self, omega: f64, rate: f64, force: &[c64]) -> Result<Vec<c64>, GyroError> {
        let n = self.dim();
        if force.len() != n {
            return Err(GyroError::Dimension {
                what: "force phasor",
                expected: n,
                got: force.len(),
            });
        }
        if n <= SMALL {
            if let Some(x) = self.solve_small(omega, rate, force) {
                return x;
            }
        }
        self.solve_heap(omega, rate, force)
    }

    /// [`solve`](Self::solve) with faer's owned LU (any size; `force` of length `n`).
    fn solve_heap(&self, omega: f64, rate: f64, force: &[c64]) -> Result<Vec<c64>, GyroError> {
        let n = self.dim();
        let d = self.dynamic_stiffness(omega, rate);
        let scale = max_norm(d.as_ref());
        let lu = d.partial_piv_lu();
        pivots_ok(lu.U(), scale, omega)?;
        let mut x = Mat::from_fn(n, 1, |i, _| force[i]);
        lu.solve_in_place(x.as_mut());
        Ok((0..n).map(|i| x[(i, 0)]).collect())
    }

    /// [`solve`](Self::solve) for `n ≤ SMALL` in stack buffers (`None` if faer asked for more
    /// scratch than the buffer holds: then the general path).
    fn solve_small(
        &self,
        omega: f64,
        rate: f64,
        force: &[c64],
    ) -> Option<Result<Vec<c64>, GyroError>> {
        let n = self.dim();
        let mut a = [c64::new(0.0, 0.0); SMALL * SMALL];
        let mut d = MatMut::from_column_major_slice_mut(&mut a[..n * n], n, n);
        for j in 0..n {
            for i in 0..n {
                d[(i, j)] = self.stiffness_entry(omega, rate, i, j);
            }
        }
        let scale = max_norm(d.as_ref());
        let par = faer::get_global_parallelism();
        let factor_req = factor::lu_in_place_scratch::<usize, c64>(n, n, par, Default::default());
        let solve_req = lu_solve::solve_in_place_scratch::<usize, c64>(n, 1, par);
        let mut scratch = [MaybeUninit::<u8>::uninit(); SCRATCH_BYTES];
        if factor_req.unaligned_bytes_required() > SCRATCH_BYTES
            || solve_req.unaligned_bytes_required() > SCRATCH_BYTES
        {
            return None;
        }
        let (mut fwd, mut bwd) = ([0usize; SMALL], [0usize; SMALL]);
        let (_, perm) = factor::lu_in_place(
            d.as_mut(),
            &mut fwd[..n],
            &mut bwd[..n],
            par,
            MemStack::new(&mut scratch),
            Default::default(),
        );
        if let Err(e) = pivots_ok(d.as_ref(), scale, omega) {
            return Some(Err(e));
        }
        let mut x = [c64::new(0.0, 0.0); SMALL];
        x[..n].copy_from_slice(force);
        let rhs = MatMut::from_column_major_slice_mut(&mut x[..n], n, 1);
        // The factors in place: the unit lower solve reads the strict lower part, the upper
        // solve the upper part and the diagonal, as of `split_LU`'s separate factors.
        lu_solve::solve_in_place_with_conj(
            d.as_ref(),
            d.as_ref(),
            perm,
            Conj::No,
            rhs,
            par,
            MemStack::new(&mut scratch),
        );
        Some(Ok(x[..n].to_vec()))
    }

    /// Entry `(i, j)` of `D(ω, Ω)`.
    #[inline]
    fn stiffness_entry(&self, omega: f64, rate: f64, i: usize, j: usize) -> c64 {
        c64::new(
            self.stiffness[(i, j)] - omega * omega * self.mass[(i, j)],
            omega * (self.damping[(i, j)] + rate * self.coriolis[(i, j)]),
        )
    }

    /// Response to one volt of drive at `ω` (rad/s) and constant rate `Ω` (rad/s).
    pub fn response(&self, omega: f64, rate: f64) -> Result<PortResponse, GyroError> {
        let f: Vec<c64> = self.drive.iter().map(|&b| c64::new(b, 0.0)).collect();
        let x = self.solve(omega, rate, &f)?;
        let (pickoff, sense) = self.currents(omega, &x, 1.0);
        Ok(PortResponse {
            displacement: x,
            pickoff,
            sense,
        })
    }

    /// The pickoff and sense current phasors of a displacement phasor `x` at `ω` with the
    /// drive voltage phasor `v` (real here: the drive's phase reference), feedthrough included
    /// (module docs).
    pub fn currents(&self, omega: f64, x: &[c64], v: f64) -> (c64, c64) {
        let jw = c64::new(0.0, omega);
        let ft = &self.feedthrough;
        let cd_x = dot_c(&self.pickoff, x);
        let pickoff = jw * (cd_x + c64::new(ft.pickoff * v, 0.0)) * ft.loop_gain;
        let fb = (cd_x * ft.feedback + c64::new(v, 0.0)) * (ft.sense * ft.loop_gain);
        let sense = jw * (dot_c(&self.sense, x) + fb);
        (pickoff, sense)
    }

    /// The drive resonance next to `omega_guess`: the root of `Im Y_d(ω) = 0` with
    /// `Re Y_d > 0`, searched in `omega_guess · (1 ± w)` for `w = rel_width` and widened up to
    /// 64-fold, solved by bisection to a relative `4 ε`.
    pub fn drive_resonance(
        &self,
        omega_guess: f64,
        rel_width: f64,
        rate: f64,
    ) -> Result<f64, GyroError> {
        let im = |w: f64| -> Result<(f64, f64), GyroError> {
            let y = self.response(w, rate)?.pickoff;
            Ok((y.im, y.re))
        };
        let mut width = rel_width;
        for _ in 0..7 {
            let lo = omega_guess * (1.0 - width);
            let hi = omega_guess * (1.0 + width);
            let (f_lo, _) = im(lo)?;
            let (f_hi, _) = im(hi)?;
            // Below a resonance the admittance leads (Im > 0), above it lags.
            if f_lo > 0.0 && f_hi < 0.0 {
                let root = bisect(lo, hi, |w| im(w).map(|v| v.0))?;
                if im(root)?.1 > 0.0 {
                    return Ok(root);
                }
            }
            width *= 2.0;
        }
        Err(GyroError::NotFound {
            what: "drive resonance (pickoff in phase with drive)",
            lo: omega_guess * (1.0 - width),
            hi: omega_guess * (1.0 + width),
        })
    }

    /// Half-power points `(ω_lo, ω_hi)` of `|Y_d|` around a peak at `omega_peak`.
    pub fn half_power_points(&self, omega_peak: f64) -> Result<(f64, f64), GyroError> {
        let mag2 = |w: f64| self.response(w, 0.0).map(|r| r.pickoff.norm_sqr());
        let half = 0.5 * mag2(omega_peak)?;
        let g = |w: f64| mag2(w).map(|m| m - half);
        let mut side = [0.0; 2];
        for (k, dir) in [-1.0f64, 1.0].into_iter().enumerate() {
            let mut step = 1e-6 * omega_peak;
            let mut far = omega_peak + dir * step;
            let mut found = false;
            for _ in 0..60 {
                if g(far)? < 0.0 {
                    found = true;
                    break;
                }
                step *= 2.0;
                far = omega_peak + dir * step;
            }
            if !found {
                return Err(GyroError::NotFound {
                    what: "half-power point",
                    lo: omega_peak,
                    hi: far,
                });
            }
            let (a, b) = if dir < 0.0 {
                (far, omega_peak)
            } else {
                (omega_peak, far)
            };
            side[k] = bisect(a, b, g)?;
        }
        Ok((side[0], side[1]))
    }

    /// Rate transfer `H(ω_m)` (A per rad/s, per volt of drive) of the demodulated in-phase
    /// sense current, for a drive at `omega` and demodulation phase `phase_rad`.
    pub fn rate_transfer(
        &self,
        omega: f64,
        omega_m: f64,
        phase_rad: f64,
    ) -> Result<c64, GyroError> {
        let f = self.coriolis_sideband_force(omega)?;
        self.rate_transfer_for(omega, omega_m, phase_rad, &f)
    }

    /// The sideband force `F± = −(1/2) jω G X₀` per unit rate amplitude of the drive motion
    /// `X₀` at `omega` (the part of [`rate_transfer`](Self::rate_transfer) that does not
    /// depend on `ω_m`).
    fn coriolis_sideband_force(&self, omega: f64) -> Result<Vec<c64>, GyroError> {
        let x0 = self.response(omega, 0.0)?.displacement;
        let n = self.dim();
        Ok((0..n)
            .map(|i| {
                let gx = (0..n).fold(c64::new(0.0, 0.0), |acc, j| {
                    acc + x0[j] * self.coriolis[(i, j)]
                });
                gx * c64::new(0.0, -0.5 * omega)
            })
            .collect())
    }

    /// [`rate_transfer`](Self::rate_transfer) from its sideband force `f`.
    fn rate_transfer_for(
        &self,
        omega: f64,
        omega_m: f64,
        phase_rad: f64,
        f: &[c64],
    ) -> Result<c64, GyroError> {
        // No drive at the sidebands: the sense current of the sideband motion only.
        let side = |w: f64| -> Result<c64, GyroError> {
            let x = self.solve(w, 0.0, f)?;
            Ok(self.currents(w, &x, 0.0).1)
        };
        let s_plus = side(omega + omega_m)?;
        let s_minus = side(omega - omega_m)?;
        let rot = c64::new(phase_rad.cos(), -phase_rad.sin());
        Ok(s_plus * rot + s_minus.conj() * rot.conj())
    }

    /// First `ω_m > 0` where `|H(ω_m)| = |H(0)|/√2`, searched up to `omega_m_max`.
    pub fn rate_bandwidth(
        &self,
        omega: f64,
        phase_rad: f64,
        omega_m_max: f64,
    ) -> Result<f64, GyroError> {
        // The drive motion and its sideband force are the same at every ω_m: formed once.
        let f = self.coriolis_sideband_force(omega)?;
        let h0 = self.rate_transfer_for(omega, 0.0, phase_rad, &f)?.norm();
        let g = |wm: f64| {
            self.rate_transfer_for(omega, wm, phase_rad, &f)
                .map(|h| h.norm() - h0 * std::f64::consts::FRAC_1_SQRT_2)
        };
        // March up on a geometric grid to the first sign change, then bisect.
        let mut prev = 0.0;
        let mut wm = omega_m_max * 1e-4;
        while wm <= omega_m_max {
            if g(wm)? < 0.0 {
                return bisect(prev, wm, g);
            }
            prev = wm;
            wm *= 1.05;
        }
        Err(GyroError::NotFound {
            what: "rate bandwidth (-3 dB of the rate transfer)",
            lo: 0.0,
            hi: omega_m_max,
        })
    }
}

/// Bisection for a sign change of `f` on `[a, b]` to a relative width `4 ε` (at most 200
/// halvings). `f(a)` and `f(b)` must differ in sign.
pub(crate) fn bisect<F>(mut a: f64, mut b: f64, f: F) -> Result<f64, GyroError>
where
    F: Fn(f64) -> Result<f64, GyroError>,
{
    let mut fa = f(a)?;
    let fb = f(b)?;
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.signum() == fb.signum() {
        return Err(GyroError::NotFound {
            what: "bracketed root",
            lo: a,
            hi: b,
        });
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (b - a) <= 4.0 * f64::EPSILON * m.abs() || m == a || m == b {
            return Ok(m);
        }
        let fm = f(m)?;
        if fm == 0.0 {
            return Ok(m);
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Ok(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::{Gyroscope, Setting};
    use crate::params::DeviceParams;

    /// The stack path of `solve` is faer's owned LU to the bit: the default device at the
    /// fabricated and at a tuned, rotated setting, over frequencies around and at its
    /// resonances, rates, and forces on either mode; and a singular `D` is the same error.
    #[test]
    fn stack_solve_is_the_owned_lu() {
        let g = Gyroscope::new(DeviceParams::default()).expect("device");
        let model = g.model(300.0).expect("model");
        let tuned = Setting {
            alpha_in: 0.9,
            alpha_out: 1.1,
            tuning_gain: 0.01,
        };
        for setting in [Setting::FABRICATED, tuned] {
            let r = model.resonator(&setting).expect("resonator");
            let w0 = (r.stiffness[(0, 0)] / r.mass[(0, 0)]).sqrt();
            let forces = [
                vec![c64::new(1.0, 0.0), c64::new(0.0, 0.0)],
                vec![c64::new(0.3, -0.2), c64::new(-1.5, 0.7)],
            ];
            for k in -50..=50 {
                let w = w0 * (1.0 + k as f64 * 2e-5);
                for rate in [0.0, 0.37, -2.0] {
                    for f in &forces {
                        let a = r.solve_small(w, rate, f).expect("stack path taken");
                        let b = r.solve_heap(w, rate, f);
                        match (a, b) {
                            (Ok(a), Ok(b)) => {
                                let bits = |v: &[c64]| -> Vec<(u64, u64)> {
                                    v.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect()
                                };
                                assert_eq!(bits(&a), bits(&b), "w {w}, rate {rate}");
                            }
                            (a, b) => panic!("w {w}, rate {rate}: {a:?} vs {b:?}"),
                        }
                    }
                }
            }
        }
        let mut r = model.resonator(&Setting::FABRICATED).expect("resonator");
        r.stiffness.fill(0.0);
        r.mass.fill(0.0);
        r.damping.fill(0.0);
        r.coriolis.fill(0.0);
        let f = [c64::new(1.0, 0.0), c64::new(0.0, 0.0)];
        let small = r.solve_small(1.0, 0.0, &f).expect("stack path taken");
        assert!(
            matches!(small, Err(GyroError::Singular { .. })),
            "{small:?}"
        );
        assert!(matches!(
            r.solve_heap(1.0, 0.0, &f),
            Err(GyroError::Singular { .. })
        ));
    }
}
