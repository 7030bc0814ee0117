//! The envelope fidelity's held-coefficient fast path ([`FastPath`]): while the device
//! matrices, the drive voltage and the noise of an interval are held and the loop is near its
//! locked operating point, each interval is one precomputed exact transition of the system
//! linearized there, checked by an a-priori bound on the neglected second-order remainder;
//! otherwise the caller integrates the interval with the exponential/adaptive path.
//!
//! # Linearization
//! For a key `(temperature, setting, V_d, Ω_r, h)` the reference `y_r` is the locked steady
//! state of the envelope equations at the rate `Ω_r`: the NCO frequency `ω_r` at which the
//! steady pickoff phasor `η_d u_out·(jω Q)`, `D(ω, Ω_r) Q = b V_d`, has zero phase (Newton),
//! the filters at their DC values, `z_r = ω_r − ω_c`. With `J` the Jacobian there (central
//! differences, as the exponential propagator's), `f_r = f(y_r)` (zero but for `ψ' = ω_r − ω_c`),
//! `f_Ω = ∂f/∂Ω` and `N` the map of the interval's noise
//! `n = [Re F₁, Im F₁, Re F₂, Im F₂, Re N, Im N, bias, φ_n]`, the system
//!
//! ```text
//! y' = f_r + J (y − y_r) + f_Ω (Ω(τ) − Ω_r) + N n + R
//! ```
//!
//! with the rate linear in time over the interval and `n` held is stepped exactly
//! ([`Discretization`]): `y₁ = y_r + Φ (y₀ − y_r) + P₁ f_r + P₁ f_Ω δΩ₀ + P₂ f_Ω (δΩ₁ − δΩ₀) + P₁ N n`.
//! `Ω_r` is the rate rounded to [`RATE_BUCKET`], so a slowly varying rate moves between a few
//! cached keys.
//!
//! # The remainder and its bound
//! Nothing but the remainder `R` is neglected. The right-hand side is affine in the state and
//! the noise for fixed `p = (ω, Ω, φ_n)` and phase detector output `θ`, and `p` acts only on the
//! mechanical columns, so to second order
//!
//! ```text
//! R = Σᵢ δpᵢ (∂ₚᵢ F_Q δQ + ∂ₚᵢ F_n n) + ½ Σᵢⱼ ∂²F/∂pᵢ∂pⱼ δpᵢ δpⱼ + (F_θ + K_p F_ω) e_θ,
//! ```
//!
//! `δω = K_p δθ + δz`, `e_θ` the curvature error of `atan2` (`|e_θ| ≤ 2 |δ(I_d, Q_d)|² / |(I_d, Q_d)_r|²`
//! while the drive phasor is within half its length of the reference). The norms of these
//! derivatives in the tolerance-weighted max norm (`w = atol`) are computed by differences at
//! the build; per interval the bound
//!
//! ```text
//! E = ‖P₁‖_w · ( Σᵢ |δpᵢ| (cᵢ ‖δQ‖_w + dᵢ ‖F‖) + c_φ |φ_n| ‖N‖ + ½ Σᵢⱼ cᵢⱼ |δpᵢ δpⱼ| + c_θ e_θ )
//! ```
//!
//! (a few dozen flops) is evaluated at both ends of the interval, and the step is accepted when
//! both are at most [`ACCEPT`] (half the tolerance unit the exponential step's error test
//! allows, for the variation of the remainder between the ends). Third-order terms are smaller
//! by the relative deviations (≲ 1e-3 where the bound passes). A rejected interval is left to
//! the caller, from the same state: the decision and the arithmetic depend only on the state,
//! the inputs and the interval (never on how the communication steps cover the noise grid).
//!
//! # Cost
//! A step is one 14×14 product, an 8-column noise product (with noise) and the two bounds.
//! A build is ~220 right-hand-side evaluations (reference, Jacobian, bound constants) and one
//! `φ` computation; keys are cached ([`SLOTS`]) and a key whose build failed is remembered.
//! The cache is derived data: it is rebuilt, bit for bit, from the key (not serialized).

use super::io::Inputs;
use super::model::{dot_c, Mech, NoiseTerms, StepModel, C, ENVELOPE_DIM};
use crate::device::Setting;
use crate::electronics::{idx, phase_detector, Loop};
use solver::ode::exponential::{matvec, Discretization, Matrix};

const N: usize = ENVELOPE_DIM;
/// Noise inputs of an interval in the frame of its phase jitter `φ_n`:
/// `[Re F₁, Im F₁, Re F₂, Im F₂, Re N, Im N, Re b, Im b]`, `b = e^{jφ_n}` × the bias current.
pub(super) const NOISE_INPUTS: usize = 8;

/// The noise held over one grid interval, for the fast path.
#[derive(Debug, Clone, Copy)]
pub(super) struct IntervalNoise {
    /// The inputs ([`NOISE_INPUTS`]).
    pub(super) n: [f64; NOISE_INPUTS],
    /// `(sin φ_n, cos φ_n)`.
    pub(super) phase: (f64, f64),
}

impl IntervalNoise {
    /// From the model's noise terms and the jitter's `(sin, cos)`.
    pub(super) fn new(t: &NoiseTerms, phase: (f64, f64)) -> Self {
        let (sn, cn) = phase;
        IntervalNoise {
            n: [
                t.force[0].re,
                t.force[0].im,
                t.force[1].re,
                t.force[1].im,
                t.current.re,
                t.current.im,
                t.bias_current * cn,
                t.bias_current * sn,
            ],
            phase,
        }
    }
}
/// Cached operators per gyro.
pub(super) const SLOTS: usize = 16;
/// Rate quantum of the reference points (rad/s, 1.8 deg/s).
pub(super) const RATE_BUCKET: f64 = 1.0 / 32.0;
/// Largest accepted remainder bound at either end of an interval, in tolerance units.
pub(super) const ACCEPT: f64 = 0.5;
/// Relative perturbation of the difference Jacobian (as the exponential propagator's).
const FD_REL: f64 = 6e-6;
/// The components the Jacobian depends on: the drive phasor (through the phase detector), the
/// PI integrator (the NCO frequency) and the mechanical phasors (their products with `ω` and
/// `Ω`). The filters' derivatives, the sense pair and `ψ` enter linearly with constant
/// coefficients.
const NONLINEAR: [usize; 7] = [
    idx::DRIVE,
    idx::DRIVE + 1,
    idx::Z,
    idx::MECH,
    idx::MECH + 1,
    idx::MECH + 2,
    idx::MECH + 3,
];

/// Work counters of the fast path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FastStats {
    /// Intervals propagated by a precomputed transition.
    pub fast_steps: u64,
    /// Eligible intervals whose remainder bound exceeded [`ACCEPT`] (integrated by the
    /// exponential/adaptive path instead).
    pub fallbacks: u64,
    /// Operators built.
    pub builds: u64,
}

/// What an operator is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Key {
    pub(super) temperature: f64,
    pub(super) setting: Setting,
    pub(super) drive_voltage: f64,
    pub(super) rate_ref: f64,
    pub(super) h: f64,
}

/// The bound's reference values and constants (module docs): for each second-order term, the
/// size `‖P₁ v‖_w` of its effect over the interval per unit of its scalar factor (`v` the
/// term's derivative vector, or a column of one).
#[derive(Debug, Clone, Copy)]
struct Bound {
    theta_r: f64,
    kp: f64,
    drive_r2: f64,
    /// `s = dy*/dΩ`: the tangent of the locked steady states at `Ω_r`.
    tangent: [f64; N],
    /// Along the steady states: `½ D²f[t, t]`, `t = (s, 1)`, per `δΩ²`.
    a_tt: f64,
    /// The Jacobian's change along `t`, per column `j` of [`NONLINEAR`], per unit of
    /// `|δΩ| |dⱼ|/wⱼ`.
    a_t: [f64; 7],
    /// `∂_ω` of the mechanical columns, per unit of `|δω| |dⱼ|/wⱼ`.
    a_q: [f64; 4],
    /// `½ ∂²f/∂ω²` per `δω²`.
    a_ww: f64,
    /// `∂ₚ` of the force columns, `p = (ω, Ω)`, per unit of `|δp| |Fⱼ|` (N).
    a_force: [[f64; 4]; 2],
    /// Per radian of the phase detector's curvature error `e_θ`.
    a_theta: f64,
    /// `1 / atol` of the [`NONLINEAR`] components.
    inv_w: [f64; 7],
}

/// One cached operator.
#[derive(Debug, Clone)]
pub(super) struct Slot {
    key: Key,
    y_ref: [f64; N],
    phi: Matrix<N>,
    /// `P₁ f_r`.
    c: [f64; N],
    /// `P₁ f_Ω`, `P₂ f_Ω`.
    g0: [f64; N],
    g1: [f64; N],
    /// `P₁ N` by columns.
    gamma: [[f64; N]; NOISE_INPUTS],
    bound: Bound,
}

/// The fast path of one gyro: its cached operators and counters.
#[derive(Debug, Clone)]
pub(super) struct FastPath {
    pub(super) enabled: bool,
    slots: Vec<Slot>,
    /// The slot used last (searched first).
    last: usize,
    next: usize,
    failed: Option<Key>,
    /// The state part of the bound at the end of the last fast interval, with its slot and
    /// rate: an interval that continues from that state (the caller says so) does not compute
    /// it again. A pure function of the state, slot and rate, so results never depend on
    /// whether it is used.
    memo: Option<Memo>,
    pub(super) stats: FastStats,
}

#[derive(Debug, Clone, Copy)]
struct Memo {
    slot: usize,
    rate: u64,
    part: StatePart,
}

/// The state-dependent part of the bound at one state and rate: the terms without noise and
/// the factors `|δω|`, `|δΩ|` the force terms are multiplied by.
#[derive(Debug, Clone, Copy)]
struct StatePart {
    e: f64,
    dw: f64,
    dr: f64,
}

/// What a build needs besides the key: the step's model (device matrices, electronics), the
/// calibrated lock frequency (Newton's start), the tolerances.
pub(super) struct Context<'a> {
    pub(super) model: &'a StepModel,
    pub(super) omega_lock: f64,
    pub(super) atol: &'a [f64; N],
    pub(super) rtol: f64,
}

impl FastPath {
    /// Enabled, with room for [`SLOTS`] operators (allocated once, here).
    pub(super) fn new() -> Self {
        FastPath {
            enabled: true,
            slots: Vec::with_capacity(SLOTS),
            last: 0,
            next: 0,
            failed: None,
            memo: None,
            stats: FastStats::default(),
        }
    }

    /// The reference rate of a rate (rounded to [`RATE_BUCKET`]).
    pub(super) fn rate_ref(rate: f64) -> f64 {
        // Round to the nearest integer (ties to even) by adding and removing 1.5 · 2⁵² (exact
        // for |x| < 2⁵¹; rates are far below); no libm call.
        const ROUND: f64 = 6_755_399_441_055_744.0;
        let x = rate / RATE_BUCKET;
        if x.abs() < 4.0e15 {
            ((x + ROUND) - ROUND) * RATE_BUCKET
        } else {
            x.round() * RATE_BUCKET
        }
    }

    /// Whether the operator of `key` is cached, or known not to build (then
    /// [`step`](Self::step) declines without trying again).
    pub(super) fn has(&mut self, key: &Key) -> bool {
        match self.find(key) {
            Some(i) => {
                self.last = i;
                true
            }
            None => self.failed == Some(*key),
        }
    }

    fn find(&self, key: &Key) -> Option<usize> {
        if self.slots.get(self.last).is_some_and(|s| s.key == *key) {
            return Some(self.last);
        }
        self.slots.iter().position(|s| s.key == *key)
    }

    /// Build and cache the operator of `key` (remembering the key if it cannot be built),
    /// replacing the oldest when all [`SLOTS`] are in use.
    pub(super) fn build(&mut self, key: &Key, cx: &Context) {
        self.stats.builds += 1;
        let Some(s) = Slot::build(key, cx) else {
            self.failed = Some(*key);
            return;
        };
        let i = if self.slots.len() < SLOTS {
            self.slots.push(s);
            self.slots.len() - 1
        } else {
            let i = self.next;
            self.slots[i] = s;
            self.next = (i + 1) % SLOTS;
            i
        };
        self.memo = None;
        self.last = i;
    }

    /// One interval `[τ₀, τ₀ + h]` from `y` with the rate going from `rate0` to `rate1` and the
    /// noise held (`None`: no noise): `true` with `y` advanced if the fast step was taken,
    /// `false` with `y` untouched if the caller must integrate the interval. `continues`:
    /// `y` is exactly the state the previous call left (a fast step, nothing changed since).
    pub(super) fn step(
        &mut self,
        key: &Key,
        continues: bool,
        y: &mut [f64; N],
        rate0: f64,
        rate1: f64,
        noise: Option<&IntervalNoise>,
    ) -> bool {
        let Some(i) = self.find(key) else {
            self.stats.fallbacks += 1;
            return false;
        };
        let s = &self.slots[i];
        let coef = noise.map_or((0.0, 0.0), |z| s.bound.noise_factors(&z.n));
        let start = match self.memo {
            Some(m) if continues && m.slot == i && m.rate == rate0.to_bits() => m.part,
            _ => s.state_part(y, rate0),
        };
        if !accepted(start.bound(coef)) {
            self.stats.fallbacks += 1;
            return false;
        }
        let y1 = s.propagate(y, rate0, rate1, noise);
        let end = s.state_part(&y1, rate1);
        if !accepted(end.bound(coef)) {
            self.stats.fallbacks += 1;
            return false;
        }
        self.memo = Some(Memo {
            slot: i,
            rate: rate1.to_bits(),
            part: end,
        });
        *y = y1;
        self.stats.fast_steps += 1;
        true
    }
}

/// Whether a remainder bound is within [`ACCEPT`] (false for NaN).
#[inline]
fn accepted(e: f64) -> bool {
    e <= ACCEPT
}

/// Multiply the sense pairs (filter output and its derivative, each `I + jQ`) by `e^{±jφ}`
/// (`sign` ±1) given `(sin φ, cos φ)`.
#[inline]
fn rotate_sense(y: &mut [f64; N], (sn, cn): (f64, f64), sign: f64) {
    let s = sign * sn;
    for base in [idx::SENSE, idx::SENSE + 2] {
        let (re, im) = (y[base], y[base + 1]);
        y[base] = re * cn - im * s;
        y[base + 1] = im * cn + re * s;
    }
}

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
struct Core<'a> {
    model: &'a StepModel,
    mech: Mech,
    inputs: Inputs,
    omega_c: f64,
}

impl Core<'_> {
    fn eval(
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
            .envelope_rhs(&self.mech, &u, e, &terms(n), y, theta, omega, &mut d);
        d
    }

    /// The whole right-hand side (`θ`, `ω` those of `y`).
    fn full(&self, y: &[f64; N], n: &[f64; NOISE_INPUTS], rate: f64) -> [f64; N] {
        let theta = Loop::theta(y);
        let omega = self.model.electronics.omega_at(y, theta);
        self.eval(y, n, theta, omega, rate)
    }

    /// The locked steady state at `rate`: `ω` with a real positive pickoff phasor (Newton on
    /// its phase, from `omega0`) and the state there; `None` if Newton does not converge.
    fn steady_state(&self, rate: f64, omega0: f64) -> Option<([f64; N], f64)> {
        let m = &self.mech;
        let vd = self.inputs.drive_voltage;
        let solve = |omega: f64| -> ([C; 2], C) {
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
            (q, dot_c(m.cd, [jw * q[0], jw * q[1]]))
        };
        let phase = |omega: f64| {
            let (_, p) = solve(omega);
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
        let (q, p) = solve(omega);
        if !converged || p.re.is_nan() || p.re <= 0.0 {
            return None;
        }
        let e = &self.model.electronics;
        let jw = C::new(0.0, omega);
        let sv = dot_c(m.cs, [jw * q[0], jw * q[1]]);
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

impl Slot {
    /// Build the operator of `key` (module docs); `None` if the reference or the `φ`s cannot
    /// be computed.
    fn build(key: &Key, cx: &Context) -> Option<Slot> {
        let model = cx.model;
        let inputs = Inputs {
            rate: key.rate_ref,
            drive_voltage: key.drive_voltage,
            temperature: key.temperature,
            ..model.inputs
        };
        let core = Core {
            model,
            mech: model.mech,
            inputs,
            omega_c: model.electronics.omega_c,
        };
        let w = cx.atol;
        let (y_r, omega_r) = core.steady_state(key.rate_ref, cx.omega_lock)?;
        let zero = [0.0; NOISE_INPUTS];
        let rate = key.rate_ref;
        let f_r = core.full(&y_r, &zero, rate);
        // Jacobian by central differences.
        let mut l: Matrix<N> = [[0.0; N]; N];
        for j in 0..N {
            let dj = FD_REL * w[j] / cx.rtol;
            let (mut yp, mut ym) = (y_r, y_r);
            yp[j] += dj;
            ym[j] -= dj;
            let (fp, fm) = (core.full(&yp, &zero, rate), core.full(&ym, &zero, rate));
            for i in 0..N {
                l[j][i] = (fp[i] - fm[i]) / (yp[j] - ym[j]);
            }
        }
        let d_rate = 1e-4;
        let fo = core.full(&y_r, &zero, rate + d_rate);
        let fu = core.full(&y_r, &zero, rate - d_rate);
        let f_rate: [f64; N] = std::array::from_fn(|i| (fo[i] - fu[i]) / (2.0 * d_rate));
        // Noise columns: the right-hand side is affine in the force, current and bias (unit
        // differences, exact up to rounding). The bias of the quadrature channel enters the
        // sense filter's second lane as the in-phase bias enters its first (the filter is the
        // same on both).
        let mut ncol = [[0.0; N]; NOISE_INPUTS];
        for (j, col) in ncol.iter_mut().enumerate().take(NOISE_INPUTS - 1) {
            let mut np = zero;
            np[j] = 1.0;
            let fp = core.full(&y_r, &np, rate);
            let f0 = core.full(&y_r, &zero, rate);
            *col = std::array::from_fn(|i| fp[i] - f0[i]);
        }
        ncol[7][idx::SENSE + 2] = ncol[6][idx::SENSE + 2];
        ncol[7][idx::SENSE + 3] = 0.0;
        let d = Discretization::new(&l, key.h, w)?;
        let c = matvec(&d.p1, &f_r);
        let g0 = matvec(&d.p1, &f_rate);
        let g1 = matvec(&d.p2, &f_rate);
        let gamma = std::array::from_fn(|j| matvec(&d.p1, &ncol[j]));
        let bound = Bound::new(&core, &y_r, omega_r, rate, w, cx.rtol, &d.p1)?;
        let finite = d.phi.iter().flatten().all(|v| v.is_finite())
            && [c, g0, g1].iter().flatten().all(|v| v.is_finite())
            && gamma.iter().flatten().all(|v| v.is_finite());
        finite.then_some(Slot {
            key: *key,
            y_ref: y_r,
            phi: d.phi,
            c,
            g0,
            g1,
            gamma,
            bound,
        })
    }

    /// The exact step of the linearized system (module docs). The sense filter sees its input
    /// rotated by the interval's `e^{−jφ_n}` and feeds nothing back, and it is the same filter
    /// on both lanes, so in the frame `e^{jφ_n}` × its state it is the system without jitter:
    /// the step rotates the sense pairs in, steps the `φ_n = 0` system, and rotates them back.
    #[inline]
    fn propagate(
        &self,
        y: &[f64; N],
        rate0: f64,
        rate1: f64,
        noise: Option<&IntervalNoise>,
    ) -> [f64; N] {
        let mut y0 = *y;
        let jitter = noise.filter(|z| z.phase.0 != 0.0);
        if let Some(z) = jitter {
            rotate_sense(&mut y0, z.phase, 1.0);
        }
        let x: [f64; N] = std::array::from_fn(|i| y0[i] - self.y_ref[i]);
        let mut y1 = matvec(&self.phi, &x);
        let (d0, dd) = (rate0 - self.key.rate_ref, rate1 - rate0);
        for i in 0..N {
            y1[i] += self.c[i] + self.g0[i] * d0 + self.g1[i] * dd;
        }
        if let Some(z) = noise {
            for (g, &v) in self.gamma.iter().zip(&z.n) {
                for i in 0..N {
                    y1[i] += g[i] * v;
                }
            }
        }
        for i in 0..N {
            y1[i] += self.y_ref[i];
        }
        if let Some(z) = jitter {
            rotate_sense(&mut y1, z.phase, -1.0);
        }
        y1
    }

    /// The state part of the remainder bound `E` at the state `y` and rate `rate` (module
    /// docs): infinite where the drive phasor is not within a tenth of its length of the
    /// reference; a NaN fails `E ≤ ACCEPT`. The sense pairs do not enter.
    #[inline(always)]
    fn state_part(&self, y: &[f64; N], rate: f64) -> StatePart {
        let b = &self.bound;
        let r = &self.y_ref;
        let dr = rate - self.key.rate_ref;
        // The deviation from the steady state at `rate` (to first order in δΩ).
        let d: [f64; 7] = std::array::from_fn(|k| {
            let i = NONLINEAR[k];
            y[i] - r[i] - b.tangent[i] * dr
        });
        let (di, dq) = (d[0], d[1]);
        let near = di * di + dq * dq <= 0.01 * b.drive_r2;
        if !near {
            return StatePart {
                e: f64::INFINITY,
                dw: 0.0,
                dr: 0.0,
            };
        }
        // atan(q/i) − its linearization is −q δi / r² within 12 % for |δ| ≤ r/10; the cubic of
        // the series adds at most 0.46 |q/r|³.
        let inv_r2 = 1.0 / b.drive_r2;
        let q = y[idx::DRIVE + 1].abs();
        let e_theta = (1.12 * q * di.abs() + 0.46 * q * q * q * inv_r2.sqrt()) * inv_r2;
        let theta = phase_detector(y[idx::DRIVE + 1], y[idx::DRIVE]);
        let dtheta = b.kp * (theta - b.theta_r);
        let dw = dtheta + (y[idx::Z] - r[idx::Z]);
        let dw_d = dtheta + d[2];
        let dn: [f64; 7] = std::array::from_fn(|k| (d[k] * b.inv_w[k]).abs());
        let mut along = 0.0;
        for k in 0..7 {
            along += b.a_t[k] * dn[k];
        }
        let mut omega = 0.0;
        for k in 0..4 {
            omega += b.a_q[k] * dn[3 + k];
        }
        StatePart {
            e: b.a_tt * dr * dr
                + dr.abs() * along
                + dw_d.abs() * omega
                + b.a_ww * dw_d * dw_d
                + b.a_theta * e_theta,
            dw: dw.abs(),
            dr: dr.abs(),
        }
    }
}

impl StatePart {
    /// `E` with the force terms of an interval (`noise_factors`).
    #[inline]
    fn bound(&self, (n_w, n_r): (f64, f64)) -> f64 {
        self.e + self.dw * n_w + self.dr * n_r
    }
}

impl Bound {
    /// The constants at the reference (differences of the right-hand side with `θ` and `ω`
    /// apart, and along the steady states; steps of 1 % of the envelope's damping rate in
    /// `ω` and 0.01 rad/s in the rate). `None` if the neighbouring steady states cannot be
    /// found.
    #[allow(clippy::too_many_arguments)]
    fn new(
        core: &Core,
        y_r: &[f64; N],
        omega_r: f64,
        rate_r: f64,
        w: &[f64; N],
        rtol: f64,
        p1: &Matrix<N>,
    ) -> Option<Bound> {
        let theta_r = phase_detector(y_r[idx::DRIVE + 1], y_r[idx::DRIVE]);
        let m = &core.mech;
        let width = (m.c[0][0] / (2.0 * m.m)).abs();
        let (ew, er) = (1e-2 * width, 1e-2);
        let zero = [0.0; NOISE_INPUTS];
        // ‖P₁ v‖_w: the effect over the interval of a remainder v held over it.
        let effect = |v: &[f64; N]| -> f64 {
            let pv = matvec(p1, v);
            pv.iter()
                .zip(w)
                .map(|(a, b)| a.abs() / b)
                .fold(0.0, f64::max)
        };
        // The tangent of the steady states.
        let (yp, _) = core.steady_state(rate_r + er, omega_r)?;
        let (ym, _) = core.steady_state(rate_r - er, omega_r)?;
        let tangent: [f64; N] = std::array::from_fn(|i| (yp[i] - ym[i]) / (2.0 * er));
        let on = |sigma: f64| -> [f64; N] { std::array::from_fn(|i| y_r[i] + tangent[i] * sigma) };
        let f0 = core.full(y_r, &zero, rate_r);
        let (fp, fm) = (
            core.full(&on(er), &zero, rate_r + er),
            core.full(&on(-er), &zero, rate_r - er),
        );
        let vtt: [f64; N] =
            std::array::from_fn(|i| 0.5 * (fp[i] - 2.0 * f0[i] + fm[i]) / (er * er));
        let a_tt = effect(&vtt);
        // The Jacobian along t, column by column (central differences at both neighbours).
        let (yp, ym) = (on(er), on(-er));
        let mut a_t = [0.0; 7];
        for (&j, a) in NONLINEAR.iter().zip(a_t.iter_mut()) {
            let dj = FD_REL * w[j] / rtol;
            let col = |y: &[f64; N], rate: f64| -> [f64; N] {
                let (mut u, mut l) = (*y, *y);
                u[j] += dj;
                l[j] -= dj;
                let (fu, fl) = (core.full(&u, &zero, rate), core.full(&l, &zero, rate));
                std::array::from_fn(|i| (fu[i] - fl[i]) / (u[j] - l[j]))
            };
            let (cp, cm) = (col(&yp, rate_r + er), col(&ym, rate_r - er));
            let v: [f64; N] = std::array::from_fn(|i| (cp[i] - cm[i]) / (2.0 * er) * w[j]);
            *a = effect(&v);
        }
        // F at ω_r + δω, rate_r + δΩ with the state, noise and θ given.
        let at = |y: &[f64; N], n: &[f64; NOISE_INPUTS], dw: f64, dr: f64, theta: f64| {
            core.eval(y, n, theta, omega_r + dw, rate_r + dr)
        };
        let mut a_q = [0.0; 4];
        for (k, a) in a_q.iter_mut().enumerate() {
            let j = idx::MECH + k;
            let dj = FD_REL * w[j] / rtol;
            let (mut yu, mut yl) = (*y_r, *y_r);
            yu[j] += dj;
            yl[j] -= dj;
            let col = |dw: f64| -> [f64; N] {
                let (u, l) = (
                    at(&yu, &zero, dw, 0.0, theta_r),
                    at(&yl, &zero, dw, 0.0, theta_r),
                );
                std::array::from_fn(|i| (u[i] - l[i]) / (yu[j] - yl[j]))
            };
            let (cu, cl) = (col(ew), col(-ew));
            let v: [f64; N] = std::array::from_fn(|i| (cu[i] - cl[i]) / (2.0 * ew) * w[j]);
            *a = effect(&v);
        }
        let (wu, wl) = (
            at(y_r, &zero, ew, 0.0, theta_r),
            at(y_r, &zero, -ew, 0.0, theta_r),
        );
        let vww: [f64; N] =
            std::array::from_fn(|i| 0.5 * (wu[i] - 2.0 * f0[i] + wl[i]) / (ew * ew));
        let a_ww = effect(&vww);
        let mut a_force = [[0.0; 4]; 2];
        for (p, row) in a_force.iter_mut().enumerate() {
            let (dw, dr) = if p == 0 { (ew, 0.0) } else { (0.0, er) };
            let e = if p == 0 { ew } else { er };
            let (bu, bl) = (
                at(y_r, &zero, dw, dr, theta_r),
                at(y_r, &zero, -dw, -dr, theta_r),
            );
            for (k, a) in row.iter_mut().enumerate() {
                let mut nk = zero;
                nk[k] = 1.0;
                let (u, l) = (
                    at(y_r, &nk, dw, dr, theta_r),
                    at(y_r, &nk, -dw, -dr, theta_r),
                );
                let v: [f64; N] =
                    std::array::from_fn(|i| ((u[i] - bu[i]) - (l[i] - bl[i])) / (2.0 * e));
                *a = effect(&v);
            }
        }
        let kp = core.model.electronics.gains.kp;
        let dt = 1e-6;
        let (ta, tb) = (
            at(y_r, &zero, 0.0, 0.0, theta_r + dt),
            at(y_r, &zero, 0.0, 0.0, theta_r - dt),
        );
        let v: [f64; N] = std::array::from_fn(|i| {
            (ta[i] - tb[i]) / (2.0 * dt) + kp * (wu[i] - wl[i]) / (2.0 * ew)
        });
        let a_theta = effect(&v);
        let drive_r2 = y_r[idx::DRIVE].powi(2) + y_r[idx::DRIVE + 1].powi(2);
        let bound = Bound {
            theta_r,
            kp,
            drive_r2,
            tangent,
            a_tt,
            a_t,
            a_q,
            a_ww,
            a_force,
            a_theta,
            inv_w: std::array::from_fn(|k| 1.0 / w[NONLINEAR[k]]),
        };
        bound.is_finite().then_some(bound)
    }

    /// The force terms' factors of an interval's noise: `Σⱼ a_force[p][j] |Fⱼ|` for `p = ω, Ω`.
    #[inline]
    fn noise_factors(&self, n: &[f64; NOISE_INPUTS]) -> (f64, f64) {
        let (mut w, mut r) = (0.0, 0.0);
        for k in 0..4 {
            w += self.a_force[0][k] * n[k].abs();
            r += self.a_force[1][k] * n[k].abs();
        }
        (w, r)
    }

    fn is_finite(&self) -> bool {
        let v = [
            self.theta_r,
            self.drive_r2,
            self.a_tt,
            self.a_ww,
            self.a_theta,
        ];
        v.iter()
            .chain(&self.tangent)
            .chain(&self.a_t)
            .chain(&self.a_q)
            .chain(self.a_force.iter().flatten())
            .chain(&self.inv_w)
            .all(|x| x.is_finite())
            && self.drive_r2 > 0.0
    }
}
