//! The model of one communication step: the device matrices with the virtual electrodes
//! ([`Mech`]), everything a step holds fixed ([`StepModel`], with the noise of one grid
//! interval, [`NoiseTerms`]), the small complex type of the envelope arithmetic, and the two
//! right-hand sides: the envelope fidelity's [`EnvelopeOde`] and the carrier fidelity's
//! [`CarrierLoopOde`] with its coefficients held over a segment ([`HeldMech`]).

use super::io::{Fidelity, Inputs};
use crate::device::{Eq2, Gyroscope, Setting};
use crate::electrodes::{planar_orthogonal, planar_virtual, sense_direction};
use crate::electronics::{idx, nco_sin_cos, Loop};
use crate::noise_model::Held;
use solver::ode::OdeSystem;
use std::f64::consts::TAU;

/// State vector size of the envelope fidelity: the electronics (filters, PI, phase, step
/// integrals) and the two complex mechanical amplitudes.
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

/// The mechanical part within a step, fixed-size: Eq. 2 with the virtual electrodes, the
/// tuning feedback and the servo's pilot (as stiffnesses and forces, see
/// [`device`](crate::device)) and the feedthrough of the drive pair's voltage.
#[derive(Debug, Clone, Copy)]
pub(super) struct Mech {
    pub(super) m: f64,
    pub(super) c: [[f64; 2]; 2],
    pub(super) g: [[f64; 2]; 2],
    pub(super) k: [[f64; 2]; 2],
    /// `K − g k_ref u_in u_outᵀ / (1 − ε)`: the envelope's stiffness without the pilot.
    pub(super) kg: [[f64; 2]; 2],
    /// The pilot's stiffness at its amplitude `p₀`, `p₀ k_ref v_p u_outᵀ / (1 − ε)`.
    pub(super) kp: [[f64; 2]; 2],
    /// Drive force per volt of `V_d`, `η_d u_in / (1 − ε)` (envelope).
    pub(super) b: [f64; 2],
    /// The pilot's drive force per volt at `p₀` (its displacement signal carries
    /// `C_fp V_d`), `η_d k_p C_fp v_p / (1 − ε)`, `k_p = p₀ k_ref / η_d²`.
    pub(super) bp: [f64; 2],
    /// Drive force per volt on the drive pair, `η_d u_in` (carrier).
    pub(super) b_raw: [f64; 2],
    /// Force per coulomb of the integrated pickoff current `w`, `η_d k_fb u_in` (carrier; no
    /// pilot there).
    pub(super) fb: [f64; 2],
    pub(super) cd: [f64; 2],
    pub(super) cs: [f64; 2],
    /// `k_fb = g k_ref / η_d²` (V/C).
    pub(super) k_fb: f64,
    /// `C_fp`, `C_fs` (F).
    pub(super) cfp: f64,
    pub(super) cfs: f64,
    /// `1 / (1 − ε)`.
    pub(super) loop_gain: f64,
}

impl Mech {
    /// The step's mechanics for a setting and the pilot amplitude `pilot` (relative to
    /// `k_ref`, applied as `cos(ω_p t)` times it by the envelope right-hand side);
    /// `cfp`, `cfs` the feedthrough capacitances. The caller has checked `1 − ε > 0`
    /// ([`DeviceModel::feedthrough`](crate::device::DeviceModel::feedthrough)).
    pub(super) fn new(
        eq: &Eq2,
        theta_deg: f64,
        s: &Setting,
        pilot: f64,
        (cfp, cfs): (f64, f64),
    ) -> Mech {
        let u_in = planar_virtual(theta_deg, s.alpha_in);
        let u_out = planar_virtual(theta_deg, s.alpha_out);
        let v_p = planar_orthogonal(theta_deg, u_in);
        let s_out = sense_direction(u_out);
        let eta2 = eq.eta_d * eq.eta_d;
        let k_fb = s.tuning_gain * eq.k_ref / eta2;
        let k_p = pilot * eq.k_ref / eta2;
        let loop_gain = 1.0 / (1.0 - cfp * k_fb);
        let (gk, pk) = (
            s.tuning_gain * eq.k_ref * loop_gain,
            pilot * eq.k_ref * loop_gain,
        );
        let kg =
            std::array::from_fn(|i| std::array::from_fn(|j| eq.k[i][j] - gk * u_in[i] * u_out[j]));
        let kp = std::array::from_fn(|i| std::array::from_fn(|j| pk * v_p[i] * u_out[j]));
        let drive_p = k_p * cfp;
        Mech {
            m: eq.m,
            c: eq.c,
            g: eq.g,
            k: eq.k,
            kg,
            kp,
            b: std::array::from_fn(|i| eq.eta_d * u_in[i] * loop_gain),
            bp: std::array::from_fn(|i| eq.eta_d * drive_p * v_p[i] * loop_gain),
            b_raw: [eq.eta_d * u_in[0], eq.eta_d * u_in[1]],
            fb: std::array::from_fn(|i| eq.eta_d * k_fb * u_in[i]),
            cd: [eq.eta_d * u_out[0], eq.eta_d * u_out[1]],
            cs: [eq.eta_s * s_out[0], eq.eta_s * s_out[1]],
            k_fb,
            cfp,
            cfs,
            loop_gain,
        }
    }

    /// The envelope currents `(I_d, I_s)` of the velocity phasor `vel = jωQ + Q'` with the
    /// drive amplitude `V_d` and its derivative (device docs, "Feedthrough"):
    /// `I_d = (c_d·vel + C_fp (jω V_d + V_d'))/(1 − ε)`,
    /// `I_s = c_s·vel + C_fs (jω V_d + V_d' + k_fb c_d·vel)/(1 − ε)`.
    #[inline]
    pub(super) fn envelope_currents(&self, vel: [C; 2], omega: f64, vd: f64, dvd: f64) -> (C, C) {
        let cd_v = dot_c(self.cd, vel);
        let dv = C::new(dvd, omega * vd);
        let id = (cd_v + dv.scale(self.cfp)).scale(self.loop_gain);
        let is =
            dot_c(self.cs, vel) + (dv + cd_v.scale(self.k_fb)).scale(self.cfs * self.loop_gain);
        (id, is)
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
    /// The servo's pilot in this step (`None` without the servo).
    pub(super) pilot: Option<PilotStep>,
    /// `(C_fp, C_fs)` (F).
    pub(super) feedthrough: (f64, f64),
    /// `√(4 k_B T / h) L`, `L Lᵀ = C`: force envelope per unit deviate (zero without noise).
    pub(super) force_l: [[f64; 2]; 2],
    /// Noise held over the current grid interval (zero without noise).
    pub(super) noise: NoiseTerms,
}

/// The mode-matching servo's pilot and lock-in within one step ([`servo`](crate::servo)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PilotStep {
    /// Pilot amplitude `p₀` (the one [`Mech`] was built with).
    pub(super) amplitude: f64,
    /// `ω_p` (rad/s).
    pub(super) omega: f64,
    /// Pilot phase at the step's start, in `[0, 2π)`.
    pub(super) phase0: f64,
    /// Reference phase of the lock-in (rad).
    pub(super) ref_phase: f64,
    /// Corner of the lock-in's high-pass (rad/s).
    pub(super) omega_hp: f64,
}

impl PilotStep {
    /// The pilot phase at `τ` into the step.
    #[inline]
    pub(super) fn phase(&self, tau: f64) -> f64 {
        self.phase0 + self.omega * tau
    }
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

    /// The pilot amplitude (0 without the servo).
    pub(super) fn pilot_amplitude(&self) -> f64 {
        self.pilot.map_or(0.0, |p| p.amplitude)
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
            Ok(eq) => Mech::new(
                &eq,
                self.theta_deg,
                &s,
                self.pilot_amplitude(),
                self.feedthrough,
            ),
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
    pc: f64,
) -> ([C; 2], [C; 2]) {
    let q = [
        C::new(y[idx::MECH], y[idx::MECH + 1]),
        C::new(y[idx::MECH + 2], y[idx::MECH + 3]),
    ];
    let cr = |i: usize, j: usize| mech.c[i][j] + u.rate * mech.g[i][j];
    let mut b = [[C::ZERO; 2]; 2];
    // The servo's pilot at `pc = cos(ω_p t)` of its amplitude (0 without it).
    let (mut kg, mut bd) = (mech.kg, mech.b);
    if pc != 0.0 {
        for i in 0..2 {
            bd[i] += pc * mech.bp[i];
            for j in 0..2 {
                kg[i][j] -= pc * mech.kp[i][j];
            }
        }
    }
    let mut r = [
        C::new(bd[0] * u.drive_voltage, 0.0) + f[0],
        C::new(bd[1] * u.drive_voltage, 0.0) + f[1],
    ];
    for i in 0..2 {
        for j in 0..2 {
            let mij = if i == j { mech.m } else { 0.0 };
            b[i][j] = C::new(cr(i, j), if i == j { 2.0 * omega * mech.m } else { 0.0 });
            let d = C::new(kg[i][j] - omega * omega * mij, omega * cr(i, j));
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
        let phase = s.pilot.map(|p| p.phase(tau));
        s.envelope_rhs(&mech, &u, e, n, y, theta, omega, phase, dydt);
    }
}

impl StepModel {
    /// The envelope right-hand side at `y` with the phase detector output `θ`, the NCO
    /// frequency `ω` and the servo pilot's phase given (for [`EnvelopeOde`] those of `y`
    /// and `τ`; the held-coefficient fast path also evaluates it with `θ`, `ω` and the
    /// inputs apart, for its linearization, without a pilot: with the servo on it is not
    /// used).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn envelope_rhs(
        &self,
        mech: &Mech,
        u: &Inputs,
        e: &Loop,
        n: &NoiseTerms,
        y: &[f64],
        theta: f64,
        omega: f64,
        phase: Option<f64>,
        dydt: &mut [f64],
    ) {
        let pc = phase.map_or(0.0, f64::cos);
        let (vel, dq) = envelope_velocity(mech, u, omega, y, n.force, pc);
        let (d, sv) =
            mech.envelope_currents(vel, omega, u.drive_voltage, self.d_inputs.drive_voltage);
        let sv = sv + n.current;
        let (si, sq) = e.sense_rotate(sv.re, sv.im);
        e.rhs_at(y, [d.re, d.im, si + n.bias_current, sq], theta, dydt);
        // The servo's lock-in: high-pass the filtered in-phase channel, demodulate it.
        match (self.pilot, phase) {
            (Some(p), Some(ph)) => {
                let hp = y[idx::SENSE] - y[idx::HP];
                dydt[idx::HP] = p.omega_hp * hp;
                dydt[idx::LOCKIN] = hp * (ph + p.ref_phase).cos();
            }
            _ => {
                dydt[idx::HP] = 0.0;
                dydt[idx::LOCKIN] = 0.0;
            }
        }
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
            .then(|| HeldMech::new(&m.mech, &m.inputs, 0.0, &m.noise));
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
        let dvd = self.m.d_inputs.drive_voltage;
        let h = HeldMech::new(&self.m.mech_at(&u), &u, dvd, &self.m.noise);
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
        // The drive's voltage rate without the feedback, d(V_d cos φ)/dt, φ' = ω_c + ψ'; the
        // measured pickoff current w' = (c_d·v + C_fp dV/dt)/(1 − ε) and the sense current
        // with the feedthrough of the whole drive-pair voltage (device docs, "Feedthrough").
        let omega = e.omega_at(y, theta);
        let dv = h.dvd * cp - h.vd * omega * sp;
        let id = (h.cd[0] * v[0] + h.cd[1] * v[1] + h.cfp * dv) * h.loop_gain;
        // Band-limited noise currents and forces: Re(X e^{jφ}) of their envelopes.
        let mut is = h.cs[0] * v[0] + h.cs[1] * v[1] + h.cfs * (dv + h.k_fb * id);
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
        // No servo in the carrier fidelity (refused at initialization).
        dydt[idx::HP..idx::LOCKIN + 1].copy_from_slice(&[0.0, 0.0]);
    }
}

/// The mechanical coefficients of the carrier right-hand side at given inputs, divided by
/// the modal mass once (`M = m I`), so that `v' = (F_n + η_d u_in V_d cos φ + f_w w − (C + Ω G)
/// v − K q) / m` (`f_w = η_d k_fb u_in`) costs no division per evaluation.
#[derive(Debug, Clone, Copy)]
pub(super) struct HeldMech {
    /// `(C + Ω G) / m`.
    pub(super) damping: [[f64; 2]; 2],
    /// `K / m`.
    pub(super) stiffness: [[f64; 2]; 2],
    /// `η_d u_in V_d / m`.
    pub(super) drive: [f64; 2],
    /// `f_w / m`.
    pub(super) feedback: [f64; 2],
    /// Noise force envelopes `/ m`.
    pub(super) force: [C; 2],
    pub(super) cd: [f64; 2],
    pub(super) cs: [f64; 2],
    /// `V_d`, `V_d'`.
    pub(super) vd: f64,
    pub(super) dvd: f64,
    /// `C_fp`, `C_fs`, `k_fb`, `1/(1 − ε)`.
    pub(super) cfp: f64,
    pub(super) cfs: f64,
    pub(super) k_fb: f64,
    pub(super) loop_gain: f64,
}

impl HeldMech {
    pub(super) fn new(mech: &Mech, u: &Inputs, dvd: f64, noise: &NoiseTerms) -> Self {
        let inv_m = 1.0 / mech.m;
        HeldMech {
            damping: std::array::from_fn(|i| {
                std::array::from_fn(|j| (mech.c[i][j] + u.rate * mech.g[i][j]) * inv_m)
            }),
            stiffness: std::array::from_fn(|i| std::array::from_fn(|j| mech.k[i][j] * inv_m)),
            drive: std::array::from_fn(|i| mech.b_raw[i] * u.drive_voltage * inv_m),
            feedback: std::array::from_fn(|i| mech.fb[i] * inv_m),
            force: std::array::from_fn(|i| {
                C::new(noise.force[i].re * inv_m, noise.force[i].im * inv_m)
            }),
            cd: mech.cd,
            cs: mech.cs,
            vd: u.drive_voltage,
            dvd,
            cfp: mech.cfp,
            cfs: mech.cfs,
            k_fb: mech.k_fb,
            loop_gain: mech.loop_gain,
        }
    }
}
