//! The model of one communication step: the device matrices with the virtual electrodes
//! ([`Mech`]), everything a step holds fixed ([`StepModel`], with the noise of one grid
//! interval, [`NoiseTerms`]), the small complex type of the envelope arithmetic, and the two
//! right-hand sides: the envelope fidelity's [`EnvelopeOde`] and the carrier fidelity's
//! [`CarrierLoopOde`] with its coefficients held over a segment ([`HeldMech`]).

use super::io::{Fidelity, Inputs};
use crate::device::{Eq2, Gyroscope, Setting};
use crate::electrodes::{planar_virtual, sense_direction};
use crate::electronics::{idx, nco_sin_cos, Loop};
use crate::noise_model::Held;
use solver::ode::OdeSystem;
use std::f64::consts::TAU;

/// State vector size of the envelope fidelity.
pub const ENVELOPE_DIM: usize = idx::MECH + 4;
/// State vector size of the carrier fidelity.
pub const CARRIER_DIM: usize = idx::MECH + 5;

/// State vector size of a fidelity.
pub(super) fn state_dim(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Envelope => ENVELOPE_DIM,
        Fidelity::Carrier => CARRIER_DIM,
    }
}

/// The mechanical part within a step, fixed-size: Eq. 2 with the virtual electrodes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Mech {
    pub(super) m: f64,
    pub(super) c: [[f64; 2]; 2],
    pub(super) g: [[f64; 2]; 2],
    pub(super) k: [[f64; 2]; 2],
    pub(super) kg: [[f64; 2]; 2],
    pub(super) b: [f64; 2],
    pub(super) cd: [f64; 2],
    pub(super) cs: [f64; 2],
    pub(super) k_fb: f64,
}

impl Mech {
    pub(super) fn new(eq: &Eq2, theta_deg: f64, s: &Setting) -> Mech {
        let u_in = planar_virtual(theta_deg, s.alpha_in);
        let u_out = planar_virtual(theta_deg, s.alpha_out);
        let s_out = sense_direction(u_out);
        let gk = s.tuning_gain * eq.k_ref;
        let kg =
            std::array::from_fn(|i| std::array::from_fn(|j| eq.k[i][j] - gk * u_in[i] * u_out[j]));
        Mech {
            m: eq.m,
            c: eq.c,
            g: eq.g,
            k: eq.k,
            kg,
            b: [eq.eta_d * u_in[0], eq.eta_d * u_in[1]],
            cd: [eq.eta_d * u_out[0], eq.eta_d * u_out[1]],
            cs: [eq.eta_s * s_out[0], eq.eta_s * s_out[1]],
            k_fb: gk / (eq.eta_d * eq.eta_d),
        }
    }

    /// Natural-frequency split of `M q'' + K_g q = 0` (Hz): eigenvalues of `K_g / m` in
    /// closed form (`K_g` is non-symmetric when `α_in ≠ α_out`; a complex pair has no split).
    pub(super) fn split_hz(&self) -> f64 {
        let a = self.kg;
        let tr = (a[0][0] + a[1][1]) / self.m;
        let half_gap2 = 0.25 * (a[0][0] - a[1][1]).powi(2) / (self.m * self.m)
            + a[0][1] * a[1][0] / (self.m * self.m);
        if half_gap2 <= 0.0 {
            return 0.0;
        }
        let h = half_gap2.sqrt();
        let (l1, l2) = (0.5 * tr - h, 0.5 * tr + h);
        if l1 <= 0.0 {
            return f64::NAN;
        }
        // sqrt(l2) − sqrt(l1) without cancellation.
        2.0 * h / (l2.sqrt() + l1.sqrt()) / TAU
    }
}

/// What the model needs inside one step besides the state.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepModel {
    pub(super) gyro: Gyroscope,
    pub(super) mech: Mech,
    pub(super) varying_mech: bool,
    pub(super) setting_fixed: Option<Setting>,
    pub(super) electronics: Loop,
    pub(super) inputs: Inputs,
    pub(super) d_inputs: Inputs,
    pub(super) phase_anchor: f64,
    pub(super) theta_deg: f64,
    /// `√(4 k_B T / h) L`, `L Lᵀ = C`: force envelope per unit deviate (zero without noise).
    pub(super) force_l: [[f64; 2]; 2],
    /// Noise held over the current grid interval (zero without noise).
    pub(super) noise: NoiseTerms,
}

/// The noise inputs of one grid interval in model units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct NoiseTerms {
    /// Force envelopes on the two coordinates (N).
    pub(super) force: [C; 2],
    /// Sense current envelope (A).
    pub(super) current: C,
    /// Flicker bias as an in-phase demodulator input (A).
    pub(super) bias_current: f64,
}

impl NoiseTerms {
    /// The noise of one grid interval in model units: force envelopes `L z` (`force_l` the
    /// scaled Cholesky factor of the damping), current envelope, bias current (the bias in
    /// rad/s times the scale factor).
    #[inline]
    pub(super) fn new(force_l: &[[f64; 2]; 2], held: &Held, scale_factor: f64) -> Self {
        let (l, z) = (force_l, held.force_z);
        NoiseTerms {
            force: [
                C::new(l[0][0] * z[0], l[0][0] * z[1]),
                C::new(
                    l[1][0] * z[0] + l[1][1] * z[2],
                    l[1][0] * z[1] + l[1][1] * z[3],
                ),
            ],
            current: C::new(held.current[0], held.current[1]),
            bias_current: held.bias * scale_factor,
        }
    }
}

impl StepModel {
    /// The noise of one grid interval in model units (force and current envelopes, bias) and
    /// the electronics with the sense demodulation rotated by `φ_s + φ_n`.
    pub(super) fn noise_terms(&self, held: &Held, scale_factor: f64) -> (NoiseTerms, Loop) {
        let terms = NoiseTerms::new(&self.force_l, held, scale_factor);
        let mut e = self.electronics;
        if held.phase != 0.0 {
            // cos(φ_s + φ_n), sin(φ_s + φ_n) by angle addition (the bank keeps sin, cos of φ_n).
            let (sn, cn) = held.phase_sin_cos;
            let (c, s) = (e.cos_ps, e.sin_ps);
            e.cos_ps = c * cn - s * sn;
            e.sin_ps = s * cn + c * sn;
        }
        (terms, e)
    }

    #[inline]
    pub(super) fn inputs_at(&self, tau: f64) -> Inputs {
        self.inputs.at(&self.d_inputs, tau)
    }

    #[inline]
    pub(super) fn mech_at(&self, u: &Inputs) -> Mech {
        if !self.varying_mech {
            return self.mech;
        }
        let s = self.setting_fixed.unwrap_or(Setting {
            alpha_in: u.alpha_in,
            alpha_out: u.alpha_out,
            tuning_gain: u.tuning_gain,
        });
        match self.gyro.eq2(u.temperature) {
            Ok(eq) => Mech::new(&eq, self.theta_deg, &s),
            // Inputs are validated at both ends of the step; a failure in between cannot
            // happen for linear interpolation, but keep the step's start model if it did.
            Err(_) => self.mech,
        }
    }
}

/// Envelope velocity phasor `jωQ + Q'` and `Q'` from `(2jωM + C + ΩG) Q' = r`.
#[inline]
pub(super) fn envelope_velocity(
    mech: &Mech,
    u: &Inputs,
    omega: f64,
    y: &[f64],
    f: [C; 2],
) -> ([C; 2], [C; 2]) {
    let q = [
        C::new(y[idx::MECH], y[idx::MECH + 1]),
        C::new(y[idx::MECH + 2], y[idx::MECH + 3]),
    ];
    let cr = |i: usize, j: usize| mech.c[i][j] + u.rate * mech.g[i][j];
    let mut b = [[C::ZERO; 2]; 2];
    let mut r = [
        C::new(mech.b[0] * u.drive_voltage, 0.0) + f[0],
        C::new(mech.b[1] * u.drive_voltage, 0.0) + f[1],
    ];
    for i in 0..2 {
        for j in 0..2 {
            let mij = if i == j { mech.m } else { 0.0 };
            b[i][j] = C::new(cr(i, j), if i == j { 2.0 * omega * mech.m } else { 0.0 });
            let d = C::new(mech.kg[i][j] - omega * omega * mij, omega * cr(i, j));
            r[i] = r[i] - d * q[j];
        }
    }
    let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    let inv = det.recip();
    let dq = [
        (b[1][1] * r[0] - b[0][1] * r[1]) * inv,
        (b[0][0] * r[1] - b[1][0] * r[0]) * inv,
    ];
    let vel = [
        C::new(0.0, omega) * q[0] + dq[0],
        C::new(0.0, omega) * q[1] + dq[1],
    ];
    (vel, dq)
}

/// A small complex number type for the fixed-size envelope arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct C {
    pub(super) re: f64,
    pub(super) im: f64,
}

impl C {
    pub(super) const ZERO: C = C { re: 0.0, im: 0.0 };
    #[inline]
    pub(super) fn new(re: f64, im: f64) -> C {
        C { re, im }
    }
    #[inline]
    pub(super) fn recip(self) -> C {
        let n = self.re * self.re + self.im * self.im;
        C::new(self.re / n, -self.im / n)
    }
    #[inline]
    pub(super) fn scale(self, s: f64) -> C {
        C::new(self.re * s, self.im * s)
    }
}

impl std::ops::Add for C {
    type Output = C;
    #[inline]
    fn add(self, o: C) -> C {
        C::new(self.re + o.re, self.im + o.im)
    }
}
impl std::ops::Sub for C {
    type Output = C;
    #[inline]
    fn sub(self, o: C) -> C {
        C::new(self.re - o.re, self.im - o.im)
    }
}
impl std::ops::Mul for C {
    type Output = C;
    #[inline]
    fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

pub(super) fn dot_c(a: [f64; 2], v: [C; 2]) -> C {
    v[0].scale(a[0]) + v[1].scale(a[1])
}

/// The envelope-fidelity ODE of one step with the noise of one grid interval (borrowing the
/// step's model: a substep copies only the noise terms).
#[derive(Debug, Clone, Copy)]
pub(super) struct EnvelopeOde<'a> {
    pub(super) m: &'a StepModel,
    pub(super) n: NoiseTerms,
    pub(super) e: Loop,
}

impl OdeSystem for EnvelopeOde<'_> {
    fn dim(&self) -> usize {
        ENVELOPE_DIM
    }

    fn rhs(&self, tau: f64, y: &[f64], dydt: &mut [f64]) {
        let (s, n, e) = (self.m, &self.n, &self.e);
        let u = s.inputs_at(tau);
        let mech = s.mech_at(&u);
        let theta = Loop::theta(y);
        let omega = e.omega_at(y, theta);
        s.envelope_rhs(&mech, &u, e, n, y, theta, omega, dydt);
    }
}

impl StepModel {
    /// The envelope right-hand side at `y` with the phase detector output `θ` and the NCO
    /// frequency `ω` given (for [`EnvelopeOde`] those of `y`; the held-coefficient fast path
    /// also evaluates it with `θ`, `ω` and the inputs apart, for its linearization).
    #[inline(always)]
    pub(super) fn envelope_rhs(
        &self,
        mech: &Mech,
        u: &Inputs,
        e: &Loop,
        n: &NoiseTerms,
        y: &[f64],
        theta: f64,
        omega: f64,
        dydt: &mut [f64],
    ) {
        let (vel, dq) = envelope_velocity(mech, u, omega, y, n.force);
        let d = dot_c(mech.cd, vel);
        let sv = dot_c(mech.cs, vel) + n.current;
        let (si, sq) = e.sense_rotate(sv.re, sv.im);
        e.rhs_at(y, [d.re, d.im, si + n.bias_current, sq], theta, dydt);
        dydt[idx::MECH] = dq[0].re;
        dydt[idx::MECH + 1] = dq[0].im;
        dydt[idx::MECH + 2] = dq[1].re;
        dydt[idx::MECH + 3] = dq[1].im;
    }
}

/// The carrier-fidelity ODE of one step.
#[derive(Debug, Clone, Copy)]
pub(super) struct CarrierLoopOde {
    pub(super) m: StepModel,
    /// The mechanical coefficients when they are constant over the segment (inputs held,
    /// device matrices fixed).
    pub(super) held: Option<HeldMech>,
    /// Whether any noise term is non-zero (without noise their products are skipped).
    pub(super) noisy: bool,
}

impl CarrierLoopOde {
    /// The carrier system of one segment with the model `m` held.
    pub(super) fn new(m: StepModel) -> Self {
        let noisy = m.noise != NoiseTerms::default();
        let held = (!m.varying_mech && m.d_inputs == Inputs::ZERO)
            .then(|| HeldMech::new(&m.mech, &m.inputs, &m.noise));
        CarrierLoopOde { m, held, noisy }
    }
}

impl OdeSystem for CarrierLoopOde {
    fn dim(&self) -> usize {
        CARRIER_DIM
    }

    fn rhs(&self, tau: f64, y: &[f64], dydt: &mut [f64]) {
        match (&self.held, self.noisy) {
            (Some(h), false) => self.rhs_with::<false>(h, tau, y, dydt),
            (Some(h), true) => self.rhs_with::<true>(h, tau, y, dydt),
            (None, _) => self.rhs_varying(tau, y, dydt),
        }
    }
}

impl CarrierLoopOde {
    /// The right-hand side when the inputs or the device matrices vary within the segment:
    /// the mechanical coefficients formed afresh at `τ` (out of line, so that the held case
    /// keeps its registers free).
    #[inline(never)]
    pub(super) fn rhs_varying(&self, tau: f64, y: &[f64], dydt: &mut [f64]) {
        let u = self.m.inputs_at(tau);
        let h = HeldMech::new(&self.m.mech_at(&u), &u, &self.m.noise);
        self.rhs_with::<true>(&h, tau, y, dydt);
    }

    /// The right-hand side with the mechanical coefficients `h`; `NOISY = false` skips the
    /// noise products (all zero).
    #[inline(always)]
    pub(super) fn rhs_with<const NOISY: bool>(
        &self,
        h: &HeldMech,
        tau: f64,
        y: &[f64],
        dydt: &mut [f64],
    ) {
        // Cut to the known length once (the integrator checks it), so that none of the
        // constant indices below carries its own bounds check.
        let y = &y[..CARRIER_DIM];
        let dydt = &mut dydt[..CARRIER_DIM];
        let e = &self.m.electronics;
        let n = &self.m.noise;
        let theta = Loop::theta(y);
        let (sp, cp) = nco_sin_cos(self.m.phase_anchor + e.omega_c * tau + y[idx::PSI]);
        let q = [y[idx::MECH], y[idx::MECH + 1]];
        let v = [y[idx::MECH + 2], y[idx::MECH + 3]];
        let w = y[idx::MECH + 4];
        let id = h.cd[0] * v[0] + h.cd[1] * v[1];
        // Band-limited noise currents and forces: Re(X e^{jφ}) of their envelopes.
        let mut is = h.cs[0] * v[0] + h.cs[1] * v[1];
        if NOISY {
            is += n.current.re * cp - n.current.im * sp;
        }
        // cos(φ + φ_s), sin(φ + φ_s).
        let (cps, sps) = (cp * e.cos_ps - sp * e.sin_ps, sp * e.cos_ps + cp * e.sin_ps);
        e.rhs_at(
            y,
            [
                2.0 * id * cp,
                -2.0 * id * sp,
                2.0 * is * cps + if NOISY { n.bias_current } else { 0.0 },
                -2.0 * is * sps,
            ],
            theta,
            dydt,
        );
        let acc: [f64; 2] = std::array::from_fn(|i| {
            // Everything but the drive term, which waits for the NCO, is formed first.
            let mut a = h.feedback[i] * w;
            if NOISY {
                a += h.force[i].re * cp - h.force[i].im * sp;
            }
            for j in 0..2 {
                a -= h.damping[i][j] * v[j] + h.stiffness[i][j] * q[j];
            }
            a + h.drive[i] * cp
        });
        dydt[idx::MECH..idx::MECH + 2].copy_from_slice(&v);
        dydt[idx::MECH + 2..idx::MECH + 4].copy_from_slice(&acc);
        dydt[idx::MECH + 4] = id;
    }
}

/// The mechanical coefficients of the carrier right-hand side at given inputs, divided by
/// the modal mass once (`M = m I`), so that `v' = (F_n + b (V_d cos φ + k_fb w) − (C + Ω G) v
/// − K q) / m` costs no division per evaluation.
#[derive(Debug, Clone, Copy)]
pub(super) struct HeldMech {
    /// `(C + Ω G) / m`.
    pub(super) damping: [[f64; 2]; 2],
    /// `K / m`.
    pub(super) stiffness: [[f64; 2]; 2],
    /// `b V_d / m`.
    pub(super) drive: [f64; 2],
    /// `b k_fb / m`.
    pub(super) feedback: [f64; 2],
    /// Noise force envelopes `/ m`.
    pub(super) force: [C; 2],
    pub(super) cd: [f64; 2],
    pub(super) cs: [f64; 2],
}

impl HeldMech {
    pub(super) fn new(mech: &Mech, u: &Inputs, noise: &NoiseTerms) -> Self {
        let inv_m = 1.0 / mech.m;
        HeldMech {
            damping: std::array::from_fn(|i| {
                std::array::from_fn(|j| (mech.c[i][j] + u.rate * mech.g[i][j]) * inv_m)
            }),
            stiffness: std::array::from_fn(|i| std::array::from_fn(|j| mech.k[i][j] * inv_m)),
            drive: std::array::from_fn(|i| mech.b[i] * u.drive_voltage * inv_m),
            feedback: std::array::from_fn(|i| mech.b[i] * mech.k_fb * inv_m),
            force: std::array::from_fn(|i| {
                C::new(noise.force[i].re * inv_m, noise.force[i].im * inv_m)
            }),
            cd: mech.cd,
            cs: mech.cs,
        }
    }
}
