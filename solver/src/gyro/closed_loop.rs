//! The closed-loop gyroscope ([`Gyro`]): device, drive PLL, displacement-feedback tuning,
//! sense demodulation and rate estimate, in two fidelities from one set of parameters.
//!
//! # Carrier fidelity
//! The full real-valued model at the 3.15 MHz carrier, state `(q, v, w)` plus the electronics
//! of [`electronics`](super::electronics):
//!
//! ```text
//! m q'' = η_d u_in (V_d cos φ + k_fb w) − (C + Ω G) q' − K q,     w' = i_d = η_d u_out · q'
//! ```
//!
//! `w` is the integrated pickoff current (the paper's displacement signal) and
//! `k_fb = g k_ref / η_d²` the tuning feedback gain, so that the feedback force is exactly the
//! stiffness `−g k_ref u_in u_outᵀ` of [`device`](super::device) (`w = η_d u_out · q` holds for
//! all time because it holds at the start and both sides have the same derivative).
//! Integrated with [`Dop853`].
//!
//! The right-hand side runs ~3.6e5 times per simulated millisecond, so it avoids work that
//! does not change the equations: when the inputs are held over the segment (no input
//! derivatives, fixed device matrices) its mechanical coefficients are formed once per
//! segment, already divided by `m` (`(C + Ω G)/m`, `K/m`, `b V_d/m`, `b k_fb/m`), and without
//! noise the noise products are skipped; otherwise they are formed at each `τ` from the
//! interpolated inputs (a test checks both paths agree to the bit). The phase detector and
//! the NCO sine/cosine take the cheap paths of [`electronics`](super::electronics) (equal
//! to `atan2` and `sin_cos` to rounding). The state slices are cut to their length once so
//! that constant indices carry no bounds checks, and the derivatives are written in pairs
//! (`idx`: `[I, Q, I', Q']` per filter, `(z, ψ)`, `q`, `v`) that each leave as one 16-byte
//! store — the integrator reads the stage back with 16-byte loads, which would otherwise
//! wait for two 8-byte stores to retire (the pairs took ~8 % off a step).
//!
//! # Envelope fidelity
//! Writing `q = Re(Q e^{jφ})` in the frame of the NCO (`φ' = ω`) and dropping `Q''` (first-
//! order averaging; relative error of order `(envelope rate / 2ω)`, ~1e-5 here) turns Eq. 2
//! into an ODE for the complex amplitudes `Q ∈ ℂ²`, derived from the same matrices:
//!
//! ```text
//! (2jω M + C + Ω G) Q' = η_d u_in V_d − (K_g − ω² M + jω (C + Ω G)) Q,
//! i_d = Re(η_d u_out · (jωQ + Q') e^{jφ}),   i_s likewise with η_s s_out,
//! ```
//!
//! with the tuned stiffness `K_g`. The demodulators see the phasors `η_d u_out·(jωQ + Q')`
//! and `η_s s_out·(jωQ + Q') e^{−jφ_s}` directly (their `2ω` products are what the filters
//! remove in the carrier fidelity). The carrier is gone: the step size is set by the
//! mismatch, filter and loop dynamics.
//!
//! The envelope system is linear except for the PLL and the bilinear `Ω G` terms, so it is
//! propagated exponentially ([`propagator`]): each communication step is
//! split into `⌈h / 1 ms⌉` equal substeps, each an exponential Rosenbrock–Euler step with
//! a cached linear operator (the Jacobian at an earlier state, recomputed when the substep
//! size changes or the step's error test fails) and a nonlinear correction whose size is
//! the error test. The equations are the same; only the propagation differs. When the PLL
//! is not locked (acquisition), when the exponential step fails after recomputing the
//! operator, or when the device matrices vary within the step (temperature or coefficient
//! derivatives), the substep is integrated with [`Dop853`] instead (not stiff: its fastest
//! eigenvalue is the filter's `ω_f`).
//!
//! # Initialization
//! At construction the device is calibrated at the initial inputs: with `auto_align` the
//! closed-form `α_in`, `α_out`, tuning gain are applied (then the corresponding inputs are
//! ignored; [`Gyro::applied`] tells what is in use); `α` is quantized to `alpha_resolution`,
//! the tuning gain to `tuning_gain_resolution` and clipped to `tuning_gain_limit`
//! ([`calibrate_for`](super::calibrate::calibrate_for), as the population studies calibrate).
//! The scale factor is computed at that operating point ([`OperatingPoint`]) and the drive
//! resonance found. With `start_locked` the state starts at the steady operating point: the
//! mechanical phasor of the frequency response, the filters at their DC values, the PI
//! integrator at the lock frequency. The NCO centre frequency is `f₀ (1 + TCF ΔT)`.
//!
//! # Inputs over a step
//! [`Gyro::advance`] integrates over one communication step with the inputs held, or varying
//! linearly with the derivatives given by [`Gyro::set_input_derivatives`]. A failed step
//! (bad input, integration error) leaves the state exactly as it was.

use super::analysis::{Conditions, OperatingPoint};
use super::calibrate::{calibrate_for, quantize, TUNING_GAIN_MAX};
use super::device::{Eq2, Gyroscope, Setting};
use super::electrodes::{planar_virtual, sense_direction};
use super::electronics::{idx, nco_sin_cos, Electronics, Loop, PllGains};
use super::noise_model::{force_factor, Held, NoiseBank, NoiseConfig};
use super::params::DeviceParams;
use super::propagator::{self, Attempt, Cache, Propagator, PropagatorStats};
use super::serial::{bad, Reader, Writer};
use super::GyroError;
use crate::ode::{Dop853, Integrator, OdeError, OdeSystem, Options, StepMemory, Tolerance};
use std::f64::consts::TAU;

/// State vector size of the envelope fidelity.
pub const ENVELOPE_DIM: usize = idx::MECH + 4;
/// State vector size of the carrier fidelity.
pub const CARRIER_DIM: usize = idx::MECH + 5;

/// Longest exponential substep of the envelope fidelity (s).
const ENVELOPE_SUBSTEP_MAX: f64 = 1e-3;

/// Which model of the resonator the closed loop integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fidelity {
    /// Averaged complex amplitudes in the NCO frame (fast; the default).
    #[default]
    Envelope,
    /// The full real model at the carrier frequency.
    Carrier,
}

impl Fidelity {
    /// The contract name (`envelope`, `carrier`).
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Envelope => "envelope",
            Fidelity::Carrier => "carrier",
        }
    }
}

impl std::str::FromStr for Fidelity {
    type Err = GyroError;
    fn from_str(s: &str) -> Result<Self, GyroError> {
        match s {
            "envelope" => Ok(Fidelity::Envelope),
            "carrier" => Ok(Fidelity::Carrier),
            _ => Err(GyroError::Parameter {
                name: "fidelity".into(),
                value: f64::NAN,
                reason: format!("`{s}` is not one of envelope, carrier"),
            }),
        }
    }
}

/// Everything fixed at initialization.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroConfig {
    /// The device.
    pub device: DeviceParams,
    /// The electronics.
    pub electronics: Electronics,
    /// Resonator model.
    pub fidelity: Fidelity,
    /// Relative tolerance of the integration.
    pub rtol: f64,
    /// Noise sources ([`noise_model`](super::noise_model); off by default).
    pub noise: NoiseConfig,
}

impl Default for GyroConfig {
    fn default() -> Self {
        GyroConfig {
            device: DeviceParams::default(),
            electronics: Electronics::default(),
            fidelity: Fidelity::Envelope,
            rtol: 1e-8,
            noise: NoiseConfig::default(),
        }
    }
}

/// The inputs (DESIGN.md section 7), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Rotation rate about the sensitive axis (rad/s).
    pub rate: f64,
    /// Drive-pair coefficient.
    pub alpha_in: f64,
    /// Pickoff/sense-pair coefficient.
    pub alpha_out: f64,
    /// Displacement-feedback gain.
    pub tuning_gain: f64,
    /// Die temperature (K).
    pub temperature: f64,
    /// Drive amplitude (V, peak).
    pub drive_voltage: f64,
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            rate: 0.0,
            alpha_in: 1.0,
            alpha_out: 1.0,
            tuning_gain: 0.0,
            temperature: super::params::T_REF,
            drive_voltage: 0.09,
        }
    }
}

/// One of the inputs, in the order of [`INPUT_RANGES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Input {
    /// `rate`.
    Rate,
    /// `alpha_in`.
    AlphaIn,
    /// `alpha_out`.
    AlphaOut,
    /// `tuning_gain`.
    TuningGain,
    /// `temperature`.
    Temperature,
    /// `drive_voltage`.
    DriveVoltage,
}

impl Inputs {
    /// Every field 0: no input derivatives (what a set input leaves for its derivative).
    pub const ZERO: Inputs = Inputs {
        rate: 0.0,
        alpha_in: 0.0,
        alpha_out: 0.0,
        tuning_gain: 0.0,
        temperature: 0.0,
        drive_voltage: 0.0,
    };

    /// The field of one input.
    pub fn field_mut(&mut self, which: Input) -> &mut f64 {
        match which {
            Input::Rate => &mut self.rate,
            Input::AlphaIn => &mut self.alpha_in,
            Input::AlphaOut => &mut self.alpha_out,
            Input::TuningGain => &mut self.tuning_gain,
            Input::Temperature => &mut self.temperature,
            Input::DriveVoltage => &mut self.drive_voltage,
        }
    }

    /// The value of one input.
    pub fn get(&self, which: Input) -> f64 {
        self.values()[which as usize]
    }
}

/// Accepted input ranges: `(name, min, max)`.
pub const INPUT_RANGES: [(&str, f64, f64); 6] = [
    ("rate", -1000.0, 1000.0),
    ("alpha_in", -1000.0, 1000.0),
    ("alpha_out", -1000.0, 1000.0),
    ("tuning_gain", -TUNING_GAIN_MAX, TUNING_GAIN_MAX),
    ("temperature", 1.0, 1000.0),
    ("drive_voltage", 0.0, 100.0),
];

impl Inputs {
    fn values(&self) -> [f64; 6] {
        [
            self.rate,
            self.alpha_in,
            self.alpha_out,
            self.tuning_gain,
            self.temperature,
            self.drive_voltage,
        ]
    }

    fn from_values(v: [f64; 6]) -> Self {
        Inputs {
            rate: v[0],
            alpha_in: v[1],
            alpha_out: v[2],
            tuning_gain: v[3],
            temperature: v[4],
            drive_voltage: v[5],
        }
    }

    /// Check each input is finite and in [`INPUT_RANGES`]; the error names it.
    pub fn validate(&self) -> Result<(), GyroError> {
        for ((name, lo, hi), v) in INPUT_RANGES.iter().zip(self.values()) {
            if !v.is_finite() {
                return Err(GyroError::parameter(name, v, "input must be finite"));
            }
            if v < *lo || v > *hi {
                return Err(GyroError::Parameter {
                    name: (*name).to_owned(),
                    value: v,
                    reason: format!("input out of range [{lo}, {hi}]"),
                });
            }
        }
        Ok(())
    }

    /// `self + d · τ` componentwise.
    fn at(&self, d: &Inputs, tau: f64) -> Inputs {
        let (a, b) = (self.values(), d.values());
        Inputs::from_values(std::array::from_fn(|i| a[i] + b[i] * tau))
    }
}

/// The outputs (DESIGN.md section 7), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Calibrated rate estimate `I_s / SF` (rad/s).
    pub rate_estimate: f64,
    /// Quadrature in rate units `Q_s / SF` (rad/s).
    pub quadrature_estimate: f64,
    /// Instantaneous pickoff current (A).
    pub i_drive: f64,
    /// Instantaneous sense current (A).
    pub i_sense: f64,
    /// Demodulated, filtered pickoff amplitude (A).
    pub i_drive_amplitude: f64,
    /// Demodulated, filtered in-phase sense current (A).
    pub i_sense_inphase: f64,
    /// Demodulated, filtered quadrature sense current (A).
    pub i_sense_quadrature: f64,
    /// NCO frequency (Hz).
    pub drive_frequency: f64,
    /// Drive–sense natural frequency split of the tuned device (Hz).
    pub frequency_split: f64,
    /// Drive loop locked.
    pub pll_locked: bool,
}

/// The mechanical part within a step, fixed-size: Eq. 2 with the virtual electrodes.
#[derive(Debug, Clone, Copy)]
struct Mech {
    m: f64,
    c: [[f64; 2]; 2],
    g: [[f64; 2]; 2],
    k: [[f64; 2]; 2],
    kg: [[f64; 2]; 2],
    b: [f64; 2],
    cd: [f64; 2],
    cs: [f64; 2],
    k_fb: f64,
}

impl Mech {
    fn new(eq: &Eq2, theta_deg: f64, s: &Setting) -> Mech {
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
    fn split_hz(&self) -> f64 {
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
struct StepModel {
    gyro: Gyroscope,
    mech: Mech,
    varying_mech: bool,
    setting_fixed: Option<Setting>,
    electronics: Loop,
    inputs: Inputs,
    d_inputs: Inputs,
    phase_anchor: f64,
    theta_deg: f64,
    /// `√(4 k_B T / h) L`, `L Lᵀ = C`: force envelope per unit deviate (zero without noise).
    force_l: [[f64; 2]; 2],
    /// Noise held over the current grid interval (zero without noise).
    noise: NoiseTerms,
}

/// The noise inputs of one grid interval in model units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct NoiseTerms {
    /// Force envelopes on the two coordinates (N).
    force: [C; 2],
    /// Sense current envelope (A).
    current: C,
    /// Flicker bias as an in-phase demodulator input (A).
    bias_current: f64,
}

impl StepModel {
    /// This step's model with the noise of one grid interval ([`noise_terms`](Self::noise_terms)).
    fn with_noise(&self, held: &Held, scale_factor: f64) -> StepModel {
        let (noise, electronics) = self.noise_terms(held, scale_factor);
        StepModel {
            noise,
            electronics,
            ..*self
        }
    }

    /// The noise of one grid interval in model units (force and current envelopes, bias) and
    /// the electronics with the sense demodulation rotated by `φ_s + φ_n`.
    fn noise_terms(&self, held: &Held, scale_factor: f64) -> (NoiseTerms, Loop) {
        let (l, z) = (self.force_l, held.force_z);
        let terms = NoiseTerms {
            force: [
                C::new(l[0][0] * z[0], l[0][0] * z[1]),
                C::new(
                    l[1][0] * z[0] + l[1][1] * z[2],
                    l[1][0] * z[1] + l[1][1] * z[3],
                ),
            ],
            current: C::new(held.current[0], held.current[1]),
            bias_current: held.bias * scale_factor,
        };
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
    fn inputs_at(&self, tau: f64) -> Inputs {
        self.inputs.at(&self.d_inputs, tau)
    }

    #[inline]
    fn mech_at(&self, u: &Inputs) -> Mech {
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

    /// Envelope velocity phasor `jωQ + Q'` and `Q'` from `(2jωM + C + ΩG) Q' = r`.
    #[inline]
    fn envelope_velocity(
        &self,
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
}

/// A small complex number type for the fixed-size envelope arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    const ZERO: C = C { re: 0.0, im: 0.0 };
    #[inline]
    fn new(re: f64, im: f64) -> C {
        C { re, im }
    }
    #[inline]
    fn recip(self) -> C {
        let n = self.re * self.re + self.im * self.im;
        C::new(self.re / n, -self.im / n)
    }
    #[inline]
    fn scale(self, s: f64) -> C {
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

fn dot_c(a: [f64; 2], v: [C; 2]) -> C {
    v[0].scale(a[0]) + v[1].scale(a[1])
}

/// The envelope-fidelity ODE of one step with the noise of one grid interval (borrowing the
/// step's model: a substep copies only the noise terms).
#[derive(Debug, Clone, Copy)]
struct EnvelopeOde<'a> {
    m: &'a StepModel,
    n: NoiseTerms,
    e: Loop,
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
        let (vel, dq) = s.envelope_velocity(&mech, &u, omega, y, n.force);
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
struct CarrierLoopOde {
    m: StepModel,
    /// The mechanical coefficients when they are constant over the segment (inputs held,
    /// device matrices fixed).
    held: Option<HeldMech>,
    /// Whether any noise term is non-zero (without noise their products are skipped).
    noisy: bool,
}

impl CarrierLoopOde {
    /// The carrier system of one segment with the model `m` held.
    fn new(m: StepModel) -> Self {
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
    fn rhs_varying(&self, tau: f64, y: &[f64], dydt: &mut [f64]) {
        let u = self.m.inputs_at(tau);
        let h = HeldMech::new(&self.m.mech_at(&u), &u, &self.m.noise);
        self.rhs_with::<true>(&h, tau, y, dydt);
    }

    /// The right-hand side with the mechanical coefficients `h`; `NOISY = false` skips the
    /// noise products (all zero).
    #[inline(always)]
    fn rhs_with<const NOISY: bool>(&self, h: &HeldMech, tau: f64, y: &[f64], dydt: &mut [f64]) {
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
struct HeldMech {
    /// `(C + Ω G) / m`.
    damping: [[f64; 2]; 2],
    /// `K / m`.
    stiffness: [[f64; 2]; 2],
    /// `b V_d / m`.
    drive: [f64; 2],
    /// `b k_fb / m`.
    feedback: [f64; 2],
    /// Noise force envelopes `/ m`.
    force: [C; 2],
    cd: [f64; 2],
    cs: [f64; 2],
}

impl HeldMech {
    fn new(mech: &Mech, u: &Inputs, noise: &NoiseTerms) -> Self {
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

/// Values fixed at initialization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibrated {
    /// The eigenmode coefficients and tuning gain in use at initialization (with
    /// `auto_align`, for the whole run).
    pub setting: Setting,
    /// Scale factor: in-phase sense current per rad/s (A s/rad).
    pub scale_factor: f64,
    /// Drive resonance at initialization (rad/s).
    pub omega_lock: f64,
    /// NCO centre frequency (rad/s).
    pub omega_center: f64,
    /// PLL gains.
    pub gains: PllGains,
    /// Steady pickoff amplitude at initialization (A).
    pub drive_amplitude: f64,
}

/// The closed-loop gyroscope: parameters, state, and both fidelities.
#[derive(Debug, Clone)]
pub struct Gyro {
    config: GyroConfig,
    gyro: Gyroscope,
    cal: Calibrated,
    inputs: Inputs,
    d_inputs: Inputs,
    time: f64,
    phase_anchor: f64,
    state: [f64; CARRIER_DIM],
    integrator: Dop853,
    propagator: Propagator,
    exponential: bool,
    noise: Option<NoiseSlot>,
    /// The step's device matrices for the last temperature and setting seen by
    /// [`advance`](Self::advance) (derived data: not serialized, rebuilt on demand).
    mech_cache: Option<MechCache>,
}

/// The noise generator and a copy of it for rolling back a failed step. Boxed, so a step
/// moves two pointers rather than the generator, and the copy is refreshed in place (no
/// allocation per step).
#[derive(Debug, Clone)]
struct NoiseSlot {
    bank: Box<NoiseBank>,
    backup: Box<NoiseBank>,
}

impl NoiseSlot {
    fn new(bank: NoiseBank) -> Self {
        NoiseSlot {
            backup: Box::new(bank.clone()),
            bank: Box::new(bank),
        }
    }
}

/// Device matrices (and the Brownian force factor) at one temperature and setting.
#[derive(Debug, Clone, Copy)]
struct MechCache {
    temperature: f64,
    setting: Setting,
    mech: Mech,
    force_l: [[f64; 2]; 2],
}

impl Gyro {
    /// Initialize at time 0 with the given inputs (see the module docs).
    pub fn new(config: GyroConfig, inputs: Inputs) -> Result<Gyro, GyroError> {
        let gyro = Gyroscope::new(config.device)?;
        config.electronics.validate(config.device.f0)?;
        config.noise.validate()?;
        if !(config.rtol.is_finite() && config.rtol >= 1e-14 && config.rtol <= 1e-2) {
            return Err(GyroError::parameter(
                "rtol",
                config.rtol,
                "must lie in [1e-14, 1e-2]",
            ));
        }
        inputs.validate()?;
        if inputs.drive_voltage <= 0.0 {
            return Err(GyroError::parameter(
                "drive_voltage",
                inputs.drive_voltage,
                "must be > 0 at initialization to calibrate the scale factor",
            ));
        }
        let el = config.electronics;
        let model = gyro.model(inputs.temperature)?;
        let cal = calibrate_for(&model, &el.resolution())?;
        let setting = if el.auto_align {
            cal.setting
        } else {
            Setting {
                alpha_in: quantize(inputs.alpha_in, el.alpha_resolution),
                alpha_out: quantize(inputs.alpha_out, el.alpha_resolution),
                tuning_gain: inputs.tuning_gain,
            }
        };
        let op = OperatingPoint::new(&model, setting, &cal)?;
        let cond = Conditions {
            drive_voltage: inputs.drive_voltage,
            temperature: inputs.temperature,
            sense_phase_deg: el.sense_phase_deg,
            alpha_resolution: el.alpha_resolution,
            tuning_gain_resolution: el.tuning_gain_resolution,
            tuning_gain_limit: el.tuning_gain_limit,
        };
        let scale_factor = op.scale_factor(&cond)?;
        if !(scale_factor.is_finite() && scale_factor != 0.0) {
            return Err(GyroError::parameter(
                "scale factor",
                scale_factor,
                "the sense channel does not see the rate at this operating point",
            ));
        }
        let p = gyro.params();
        let omega_center = TAU * p.f0 * p.frequency_factor(inputs.temperature);
        let tau = 2.0 * p.quality_factor / omega_center;
        let gains = PllGains::design(el.pll_bandwidth_hz, tau);
        let drive_amplitude = op.pickoff.norm() * inputs.drive_voltage;
        let cal_out = Calibrated {
            setting,
            scale_factor,
            omega_lock: op.omega_drive,
            omega_center,
            gains,
            drive_amplitude,
        };

        // Steady operating point (also the scale of every state for the tolerances).
        let vd = inputs.drive_voltage;
        let resp = op.resonator.response(op.omega_drive, inputs.rate)?;
        let x: Vec<(f64, f64)> = resp
            .displacement
            .iter()
            .map(|z| (z.re * vd, z.im * vd))
            .collect();
        let w = op.omega_drive;
        let dphasor = (resp.pickoff.re * vd, resp.pickoff.im * vd);
        let (sr, si) = {
            let (c, s) = (
                el.sense_phase_deg.to_radians().cos(),
                el.sense_phase_deg.to_radians().sin(),
            );
            let (a, b) = (resp.sense.re * vd, resp.sense.im * vd);
            (a * c + b * s, b * c - a * s)
        };
        let mut state = [0.0; CARRIER_DIM];
        if el.start_locked {
            state[idx::DRIVE] = dphasor.0;
            state[idx::DRIVE + 1] = dphasor.1;
            state[idx::SENSE] = sr;
            state[idx::SENSE + 1] = si;
            state[idx::Z] = w - omega_center;
            match config.fidelity {
                Fidelity::Envelope => {
                    state[idx::MECH] = x[0].0;
                    state[idx::MECH + 1] = x[0].1;
                    state[idx::MECH + 2] = x[1].0;
                    state[idx::MECH + 3] = x[1].1;
                }
                Fidelity::Carrier => {
                    // q = Re(X e^{jφ}), v = Re(jωX e^{jφ}) at φ = 0.
                    state[idx::MECH] = x[0].0;
                    state[idx::MECH + 1] = x[1].0;
                    state[idx::MECH + 2] = -w * x[0].1;
                    state[idx::MECH + 3] = -w * x[1].1;
                    let u_out = planar_virtual(p.electrode_pair_angle_deg, setting.alpha_out);
                    let eta = p.derived(inputs.temperature).eta_d;
                    state[idx::MECH + 4] = eta * (u_out[0] * x[0].0 + u_out[1] * x[1].0);
                }
            }
        }

        let xs = x
            .iter()
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let ids = drive_amplitude.max(f64::MIN_POSITIVE);
        // Sense full scale: the current of 1 rad/s.
        let iss = scale_factor.abs();
        let wf = TAU * el.lpf_cutoff_hz;
        let rtol = config.rtol;
        // In the order of `idx`: the drive pair and its derivatives, the sense pair and its
        // derivatives, the PI integrator, the NCO phase.
        let mut scales = vec![
            ids,
            ids,
            wf * ids,
            wf * ids,
            iss,
            iss,
            wf * iss,
            wf * iss,
            TAU,
            1.0,
        ];
        match config.fidelity {
            Fidelity::Envelope => scales.extend([xs; 4]),
            Fidelity::Carrier => {
                let eta = p.derived(inputs.temperature).eta_d;
                scales.extend([xs, xs, w * xs, w * xs, eta * xs]);
            }
        }
        let env_atol: [f64; propagator::N] = std::array::from_fn(|i| rtol * scales[i]);
        let atol = Tolerance::Vector(scales.iter().map(|s| rtol * s).collect());
        let noise = if config.noise.enabled {
            if config.noise.brownian {
                let eq = gyro.eq2(inputs.temperature)?;
                let h = config.noise.sample_period();
                if force_factor(&eq.c, inputs.temperature, h).is_none() {
                    return Err(GyroError::parameter(
                        "cross_damping_ppm",
                        config.device.cross_damping_ppm,
                        "the damping matrix must be positive definite for Brownian noise",
                    ));
                }
            }
            Some(NoiseSlot::new(NoiseBank::new(config.noise)?))
        } else {
            None
        };
        let n = scales.len();
        let integrator = Dop853::new(
            n,
            Options {
                rtol,
                atol,
                ..Options::default()
            },
        )?;
        Ok(Gyro {
            config,
            gyro,
            cal: cal_out,
            inputs,
            d_inputs: Inputs::ZERO,
            time: 0.0,
            phase_anchor: 0.0,
            state,
            integrator,
            propagator: Propagator::new(env_atol, rtol),
            exponential: true,
            noise,
            mech_cache: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GyroConfig {
        &self.config
    }

    /// Values fixed at initialization.
    pub fn calibration(&self) -> &Calibrated {
        &self.cal
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The inputs as set.
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Set the inputs (validated; on error nothing changes). Clears input derivatives, as
    /// setting an input does in FMI.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), GyroError> {
        inputs.validate()?;
        self.inputs = inputs;
        self.d_inputs = Inputs::ZERO;
        Ok(())
    }

    /// Set one input (validated against [`INPUT_RANGES`]; on error nothing changes) and
    /// clear its derivative only, as setting an input does in FMI.
    pub fn set_input(&mut self, which: Input, value: f64) -> Result<(), GyroError> {
        let (name, lo, hi) = INPUT_RANGES[which as usize];
        if !value.is_finite() {
            return Err(GyroError::parameter(name, value, "input must be finite"));
        }
        if value < lo || value > hi {
            return Err(GyroError::Parameter {
                name: name.to_owned(),
                value,
                reason: format!("input out of range [{lo}, {hi}]"),
            });
        }
        *self.inputs.field_mut(which) = value;
        *self.d_inputs.field_mut(which) = 0.0;
        Ok(())
    }

    /// Set the first time derivative of one input (finite), leaving the others.
    pub fn set_input_derivative(&mut self, which: Input, value: f64) -> Result<(), GyroError> {
        if !value.is_finite() {
            return Err(GyroError::parameter(
                INPUT_RANGES[which as usize].0,
                value,
                "input derivative must be finite",
            ));
        }
        *self.d_inputs.field_mut(which) = value;
        Ok(())
    }

    /// First time derivatives of the inputs for the next steps (linear interpolation).
    pub fn set_input_derivatives(&mut self, d: Inputs) -> Result<(), GyroError> {
        for ((name, _, _), v) in INPUT_RANGES.iter().zip(d.values()) {
            if !v.is_finite() {
                return Err(GyroError::parameter(
                    name,
                    v,
                    "input derivative must be finite",
                ));
            }
        }
        self.d_inputs = d;
        Ok(())
    }

    /// The input derivatives in use.
    pub fn input_derivatives(&self) -> &Inputs {
        &self.d_inputs
    }

    /// The eigenmode coefficients and tuning gain in effect for the current inputs.
    pub fn applied(&self) -> Setting {
        self.setting_for(&self.inputs)
    }

    fn setting_for(&self, u: &Inputs) -> Setting {
        if self.config.electronics.auto_align {
            self.cal.setting
        } else {
            let r = self.config.electronics.alpha_resolution;
            Setting {
                alpha_in: quantize(u.alpha_in, r),
                alpha_out: quantize(u.alpha_out, r),
                tuning_gain: u.tuning_gain,
            }
        }
    }

    /// The noise generator, when noise is on.
    fn bank(&self) -> Option<&NoiseBank> {
        self.noise.as_ref().map(|s| &*s.bank)
    }

    /// Device matrices and Brownian force factor at the inputs `u`: from the cache when the
    /// temperature and setting are those it holds, else computed.
    fn mech_for(&self, u: &Inputs) -> Result<MechCache, GyroError> {
        let setting = self.setting_for(u);
        if let Some(c) = &self.mech_cache {
            if c.temperature == u.temperature && c.setting == setting {
                return Ok(*c);
            }
        }
        let eq = self.gyro.eq2(u.temperature)?;
        let theta = self.gyro.params().electrode_pair_angle_deg;
        let mech = Mech::new(&eq, theta, &setting);
        let force_l = match self.bank() {
            Some(b) if b.config().brownian => force_factor(&eq.c, u.temperature, b.sample_period())
                .ok_or_else(|| {
                    GyroError::parameter(
                        "cross_damping_ppm",
                        self.config.device.cross_damping_ppm,
                        "the damping matrix must be positive definite for Brownian noise",
                    )
                })?,
            _ => [[0.0; 2]; 2],
        };
        Ok(MechCache {
            temperature: u.temperature,
            setting,
            mech,
            force_l,
        })
    }

    fn step_model(&self) -> Result<StepModel, GyroError> {
        let el = &self.config.electronics;
        let u = self.inputs;
        let d = self.d_inputs;
        let theta = self.gyro.params().electrode_pair_angle_deg;
        let MechCache { mech, force_l, .. } = self.mech_for(&u)?;
        let aligned = el.auto_align;
        let varying_mech = d.temperature != 0.0
            || (!aligned && (d.alpha_in != 0.0 || d.alpha_out != 0.0 || d.tuning_gain != 0.0));
        let r = el.alpha_resolution;
        if varying_mech && r > 0.0 && !aligned && (d.alpha_in != 0.0 || d.alpha_out != 0.0) {
            return Err(GyroError::parameter(
                "alpha_resolution",
                r,
                "quantized coefficients cannot be interpolated within a step; set alpha derivatives to 0",
            ));
        }
        let ps = el.sense_phase_deg.to_radians();
        Ok(StepModel {
            gyro: self.gyro,
            mech,
            varying_mech,
            setting_fixed: aligned.then_some(self.cal.setting),
            electronics: Loop {
                wf: TAU * el.lpf_cutoff_hz,
                gains: self.cal.gains,
                omega_c: self.cal.omega_center,
                cos_ps: ps.cos(),
                sin_ps: ps.sin(),
            },
            inputs: u,
            d_inputs: d,
            phase_anchor: self.phase_anchor,
            theta_deg: theta,
            force_l,
            noise: NoiseTerms::default(),
        })
    }

    /// Integrate the closed loop over `[t, t + h]`. On error the state is unchanged.
    pub fn advance(&mut self, h: f64) -> Result<(), GyroError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(GyroError::parameter(
                "step size",
                h,
                "must be finite and > 0",
            ));
        }
        self.inputs.at(&self.d_inputs, h).validate()?;
        self.mech_cache = Some(self.mech_for(&self.inputs)?);
        let model = self.step_model()?;
        let memory: StepMemory = self.integrator.memory();
        let (cooldown0, stats0) = (self.propagator.cooldown, self.propagator.stats);
        let mut saved: Option<Cache> = None;
        let mut slot = self.noise.take();
        if let Some(s) = &mut slot {
            s.backup.clone_from(&s.bank);
        }
        let mut y = self.state;
        let bank = slot.as_mut().map(|s| &mut *s.bank);
        let result = self.integrate_step(&model, h, &mut y, bank, &mut saved);
        if let Err(e) = result {
            self.integrator.restore(memory);
            let p = &mut self.propagator;
            p.cooldown = cooldown0;
            p.stats = stats0;
            if let Some(c) = saved {
                p.cache = c;
            }
            if let Some(s) = &mut slot {
                std::mem::swap(&mut s.bank, &mut s.backup);
            }
            self.noise = slot;
            return Err(e);
        }
        self.noise = slot;
        // Fold the phase deviation into the anchor; ψ restarts at 0.
        let phi = self.phase_anchor + self.cal.omega_center * h + y[idx::PSI];
        self.phase_anchor = phi.rem_euclid(TAU);
        y[idx::PSI] = 0.0;
        self.state = y;
        self.time += h;
        if self.d_inputs != Inputs::ZERO {
            self.inputs = self.inputs.at(&self.d_inputs, h);
        }
        Ok(())
    }

    /// The step `[0, h]` as segments: without noise one segment; with noise one per grid
    /// interval it touches, each with the noise held on that interval. A segment that covers
    /// a whole interval has length `h_n` exactly (not `t_{k+1} − t_k` in floating point), so
    /// every step pattern over the same grid takes the same substeps from the same states.
    fn integrate_step(
        &mut self,
        model: &StepModel,
        h: f64,
        y: &mut [f64; CARRIER_DIM],
        bank: Option<&mut NoiseBank>,
        saved: &mut Option<Cache>,
    ) -> Result<(), GyroError> {
        let Some(b) = bank else {
            let terms = (model.noise, model.electronics);
            return self.segment(model, terms, 0.0, h, h, y, saved);
        };
        let hn = b.sample_period();
        // Relative 1e-9 of the grid: far above the rounding of a sum of communication steps,
        // far below any step a user means.
        let tol = 1e-9 * hn;
        let sf = self.cal.scale_factor;
        let mut tau0 = 0.0;
        loop {
            let to_end = hn - b.pos;
            let rem = h - tau0;
            let last = rem <= to_end + tol;
            let (tau1, hs, completes) = if last {
                let completes = (rem - to_end).abs() <= tol;
                let hs = if b.pos == 0.0 && completes { hn } else { rem };
                (h, hs, completes)
            } else {
                let hs = if b.pos == 0.0 { hn } else { to_end };
                (tau0 + hs, hs, true)
            };
            let terms = model.noise_terms(&b.held(), sf);
            self.segment(model, terms, tau0, tau1, hs, y, saved)?;
            if completes {
                b.next()?;
            } else {
                b.pos += hs;
            }
            if last {
                return Ok(());
            }
            tau0 = tau1;
        }
    }

    /// Integrate `[τ₀, τ₁]` (length `hs`) with the inputs of `model` and the noise `terms` held.
    #[allow(clippy::too_many_arguments)]
    fn segment(
        &mut self,
        model: &StepModel,
        terms: (NoiseTerms, Loop),
        tau0: f64,
        tau1: f64,
        hs: f64,
        y: &mut [f64; CARRIER_DIM],
        saved: &mut Option<Cache>,
    ) -> Result<(), GyroError> {
        let mut tau = tau0;
        match self.config.fidelity {
            Fidelity::Envelope => {
                let sys = EnvelopeOde {
                    m: model,
                    n: terms.0,
                    e: terms.1,
                };
                if model.varying_mech || !self.exponential {
                    self.integrator
                        .integrate(&sys, &mut tau, &mut y[..ENVELOPE_DIM], tau1)?;
                } else {
                    let mut ye: [f64; ENVELOPE_DIM] = std::array::from_fn(|i| y[i]);
                    let n = (hs / ENVELOPE_SUBSTEP_MAX).ceil().max(1.0);
                    let hss = hs / n;
                    for k in 0..n as usize {
                        self.envelope_substep(&sys, tau0 + k as f64 * hss, hss, &mut ye, saved)?;
                    }
                    y[..ENVELOPE_DIM].copy_from_slice(&ye);
                }
            }
            Fidelity::Carrier => {
                let sys = CarrierLoopOde::new(StepModel {
                    noise: terms.0,
                    electronics: terms.1,
                    ..*model
                });
                self.integrator.integrate(&sys, &mut tau, y, tau1)?;
            }
        }
        Ok(())
    }

    /// One exponential substep `[t₀, t₀ + hs]` of the envelope fidelity (see the module docs),
    /// falling back to the adaptive integrator. Before its first change to the propagator's
    /// operator cache in a communication step, the cache is saved in `saved` so the caller
    /// can roll back.
    fn envelope_substep(
        &mut self,
        sys: &EnvelopeOde,
        t0: f64,
        hs: f64,
        y: &mut [f64; ENVELOPE_DIM],
        saved: &mut Option<Cache>,
    ) -> Result<(), OdeError> {
        let amp_min = 0.5 * self.cal.drive_amplitude;
        let time_varying = sys.m.d_inputs != Inputs::ZERO;
        let p = &mut self.propagator;
        let locked = Loop::theta(y).abs() < 0.1 && y[idx::DRIVE].hypot(y[idx::DRIVE + 1]) > amp_min;
        let mut accepted = None;
        if p.cooldown > 0 {
            p.cooldown -= 1;
        } else if locked {
            let mut refreshed = false;
            if p.cache.h != hs {
                saved.get_or_insert_with(|| p.cache.clone());
                p.refresh(sys, t0, y, hs);
                refreshed = true;
            }
            loop {
                if p.cache.h == hs {
                    if let Attempt::Accepted(y1) = p.attempt(sys, t0, y, time_varying) {
                        accepted = Some(y1);
                        break;
                    }
                }
                if refreshed {
                    p.cooldown = propagator::COOLDOWN;
                    break;
                }
                saved.get_or_insert_with(|| p.cache.clone());
                p.refresh(sys, t0, y, hs);
                refreshed = true;
            }
        }
        match accepted {
            Some(y1) => {
                *y = y1;
                p.stats.exponential_steps += 1;
            }
            None => {
                p.stats.fallbacks += 1;
                let mut tau = t0;
                self.integrator.integrate(sys, &mut tau, y, t0 + hs)?;
            }
        }
        Ok(())
    }

    /// Choose how the envelope fidelity is propagated: exponentially where the error test
    /// allows (`true`, the default) or always with the adaptive integrator (`false`, the
    /// reference the exponential propagation is checked against). No effect on the carrier.
    pub fn set_exponential_propagation(&mut self, on: bool) {
        self.exponential = on;
    }

    /// Work counters of the envelope fidelity's exponential propagation.
    pub fn propagator_stats(&self) -> PropagatorStats {
        self.propagator.stats
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> Outputs {
        let y = &self.state;
        let sf = self.cal.scale_factor;
        let (id_i, id_q) = (y[idx::DRIVE], y[idx::DRIVE + 1]);
        let (is_i, is_q) = (y[idx::SENSE], y[idx::SENSE + 1]);
        let amp = id_i.hypot(id_q);
        let theta = Loop::theta(y);
        let mut out = Outputs {
            rate_estimate: is_i / sf,
            quadrature_estimate: is_q / sf,
            i_drive_amplitude: amp,
            i_sense_inphase: is_i,
            i_sense_quadrature: is_q,
            pll_locked: theta.abs() < 0.1 && amp > 0.5 * self.cal.drive_amplitude,
            ..Outputs::default()
        };
        let Ok(mut model) = self.step_model() else {
            return out;
        };
        if let Some(b) = self.bank() {
            model = model.with_noise(&b.held(), sf);
        }
        let omega = model.electronics.omega(y);
        out.drive_frequency = omega / TAU;
        out.frequency_split = model.mech.split_hz();
        match self.config.fidelity {
            Fidelity::Envelope => {
                let (vel, _) =
                    model.envelope_velocity(&model.mech, &self.inputs, omega, y, model.noise.force);
                let (s, c) = self.phase_anchor.sin_cos();
                let rot = C::new(c, s);
                out.i_drive = (dot_c(model.mech.cd, vel) * rot).re;
                out.i_sense = ((dot_c(model.mech.cs, vel) + model.noise.current) * rot).re;
            }
            Fidelity::Carrier => {
                let v = [y[idx::MECH + 2], y[idx::MECH + 3]];
                let (sp, cp) = self.phase_anchor.sin_cos();
                let n = model.noise.current;
                out.i_drive = model.mech.cd[0] * v[0] + model.mech.cd[1] * v[1];
                out.i_sense =
                    model.mech.cs[0] * v[0] + model.mech.cs[1] * v[1] + (n.re * cp - n.im * sp);
            }
        }
        out
    }

    /// The NCO phase at the current time (rad, in `[0, 2π)`).
    pub fn nco_phase(&self) -> f64 {
        self.phase_anchor
    }

    /// Work counters of the integrator.
    pub fn stats(&self) -> crate::ode::Stats {
        *self.integrator.stats()
    }

    /// The whole state as bytes (for `fmi2SerializeFMUstate`): configuration, calibration,
    /// inputs and their derivatives, time, NCO phase anchor, state vector, the adaptive
    /// integrator's step-size memory and tolerances, and the exponential propagator's
    /// operator, `φ`s and counters — everything a continuation depends on, so continuing a
    /// [`deserialize`](Self::deserialize)d copy is bit-identical. Format: see
    /// `gyro/serial.rs` (magic, version, length, little-endian fields, FNV-1a checksum).
    /// Work counters of the adaptive integrator are not saved (they restart at zero).
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = Writer::default();
        let d = &self.config.device;
        w.f64s(&[
            d.f0,
            d.quality_factor,
            d.split_ppm,
            d.misalignment_deg,
            d.q_mismatch_ppm,
            d.cross_damping_ppm,
            d.angular_gain,
            d.effective_mass,
            d.motional_resistance,
            d.sense_coupling_ratio,
            d.electrode_pair_angle_deg,
            d.tcf_ppm_per_k,
        ]);
        let e = &self.config.electronics;
        w.f64s(&[e.pll_bandwidth_hz, e.lpf_cutoff_hz, e.sense_phase_deg]);
        w.u8(u8::from(e.start_locked));
        w.u8(u8::from(e.auto_align));
        w.f64s(&[
            e.alpha_resolution,
            e.tuning_gain_resolution,
            e.tuning_gain_limit,
        ]);
        w.u8(match self.config.fidelity {
            Fidelity::Envelope => 0,
            Fidelity::Carrier => 1,
        });
        w.f64(self.config.rtol);
        let nz = &self.config.noise;
        w.u8(u8::from(nz.enabled));
        w.u64(nz.seed);
        w.u8(u8::from(nz.brownian));
        w.f64s(&[
            nz.sense_current_noise,
            nz.bias_instability,
            nz.nco_phase_noise,
            nz.sample_rate_hz,
        ]);
        let c = &self.cal;
        w.f64s(&[
            c.setting.alpha_in,
            c.setting.alpha_out,
            c.setting.tuning_gain,
            c.scale_factor,
            c.omega_lock,
            c.omega_center,
            c.gains.kp,
            c.gains.ki,
            c.drive_amplitude,
        ]);
        w.f64s(&self.inputs.values());
        w.f64s(&self.d_inputs.values());
        w.f64(self.time);
        w.f64(self.phase_anchor);
        w.f64s(&self.state);
        let m = self.integrator.memory();
        w.u8(u8::from(m.h_next.is_some()));
        w.f64(m.h_next.unwrap_or(0.0));
        w.f64(m.h_prev);
        w.f64(m.err_prev);
        let n = self.dim();
        let atol = &self.integrator.options().atol;
        for i in 0..n {
            w.f64(atol.get(i));
        }
        w.u8(u8::from(self.exponential));
        let p = &self.propagator;
        w.f64s(&p.atol);
        w.f64(p.rtol);
        w.u32(p.cooldown);
        w.u64(p.stats.exponential_steps);
        w.u64(p.stats.refreshes);
        w.u64(p.stats.fallbacks);
        w.f64(p.cache.h);
        for m in [&p.cache.l, &p.cache.p1, &p.cache.p2] {
            for col in m.iter() {
                w.f64s(col);
            }
        }
        if let Some(b) = self.bank() {
            let mut words = Vec::with_capacity(b.state_len());
            b.save(&mut words);
            w.u32(words.len() as u32);
            for x in words {
                w.u64(x);
            }
        }
        w.finish()
    }

    fn dim(&self) -> usize {
        match self.config.fidelity {
            Fidelity::Envelope => ENVELOPE_DIM,
            Fidelity::Carrier => CARRIER_DIM,
        }
    }

    /// Restore a state written by [`serialize`](Self::serialize). A foreign, truncated,
    /// corrupt or other-version buffer, or one whose values are out of their domains, is
    /// [`GyroError::BadState`] (or the parameter error of the value); nothing panics.
    pub fn deserialize(bytes: &[u8]) -> Result<Gyro, GyroError> {
        let mut r = Reader::open(bytes)?;
        let f = |r: &mut Reader<'_>, what: &str| r.finite(what);
        let device = DeviceParams {
            f0: f(&mut r, "f0")?,
            quality_factor: f(&mut r, "quality_factor")?,
            split_ppm: f(&mut r, "split_ppm")?,
            misalignment_deg: f(&mut r, "misalignment_deg")?,
            q_mismatch_ppm: f(&mut r, "q_mismatch_ppm")?,
            cross_damping_ppm: f(&mut r, "cross_damping_ppm")?,
            angular_gain: f(&mut r, "angular_gain")?,
            effective_mass: f(&mut r, "effective_mass")?,
            motional_resistance: f(&mut r, "motional_resistance")?,
            sense_coupling_ratio: f(&mut r, "sense_coupling_ratio")?,
            electrode_pair_angle_deg: f(&mut r, "electrode_pair_angle_deg")?,
            tcf_ppm_per_k: f(&mut r, "tcf_ppm_per_k")?,
        };
        let electronics = Electronics {
            pll_bandwidth_hz: f(&mut r, "pll_bandwidth_hz")?,
            lpf_cutoff_hz: f(&mut r, "lpf_cutoff_hz")?,
            sense_phase_deg: f(&mut r, "sense_phase_deg")?,
            start_locked: r.bool("start_locked")?,
            auto_align: r.bool("auto_align")?,
            alpha_resolution: f(&mut r, "alpha_resolution")?,
            tuning_gain_resolution: f(&mut r, "tuning_gain_resolution")?,
            tuning_gain_limit: f(&mut r, "tuning_gain_limit")?,
        };
        let at = r.offset();
        let fidelity = match r.u8()? {
            0 => Fidelity::Envelope,
            1 => Fidelity::Carrier,
            b => return Err(bad(at, format!("fidelity byte {b}"))),
        };
        let rtol = f(&mut r, "rtol")?;
        let noise = NoiseConfig {
            enabled: r.bool("noise")?,
            seed: r.u64()?,
            brownian: r.bool("brownian_noise")?,
            sense_current_noise: f(&mut r, "sense_current_noise")?,
            bias_instability: f(&mut r, "bias_instability")?,
            nco_phase_noise: f(&mut r, "nco_phase_noise")?,
            sample_rate_hz: f(&mut r, "noise_sample_rate")?,
        };
        noise.validate()?;
        let config = GyroConfig {
            device,
            electronics,
            fidelity,
            rtol,
            noise,
        };
        let gyro = Gyroscope::new(device)?;
        electronics.validate(device.f0)?;
        if !(1e-14..=1e-2).contains(&rtol) {
            return Err(GyroError::parameter(
                "rtol",
                rtol,
                "must lie in [1e-14, 1e-2]",
            ));
        }
        let setting = Setting {
            alpha_in: f(&mut r, "alpha_in")?,
            alpha_out: f(&mut r, "alpha_out")?,
            tuning_gain: f(&mut r, "tuning_gain")?,
        };
        let cal = Calibrated {
            setting,
            scale_factor: f(&mut r, "scale_factor")?,
            omega_lock: f(&mut r, "omega_lock")?,
            omega_center: f(&mut r, "omega_center")?,
            gains: PllGains {
                kp: f(&mut r, "kp")?,
                ki: f(&mut r, "ki")?,
            },
            drive_amplitude: f(&mut r, "drive_amplitude")?,
        };
        let mut vals = [0.0; 6];
        for v in vals.iter_mut() {
            *v = f(&mut r, "input")?;
        }
        let inputs = Inputs::from_values(vals);
        inputs.validate()?;
        for v in vals.iter_mut() {
            *v = f(&mut r, "input derivative")?;
        }
        let d_inputs = Inputs::from_values(vals);
        let time = f(&mut r, "time")?;
        let phase_anchor = f(&mut r, "phase_anchor")?;
        let mut state = [0.0; CARRIER_DIM];
        for v in state.iter_mut() {
            *v = f(&mut r, "state")?;
        }
        let has_next = r.bool("h_next flag")?;
        let h_next = f(&mut r, "h_next")?;
        let memory = StepMemory {
            h_next: has_next.then_some(h_next),
            h_prev: f(&mut r, "h_prev")?,
            err_prev: f(&mut r, "err_prev")?,
        };
        let n = match fidelity {
            Fidelity::Envelope => ENVELOPE_DIM,
            Fidelity::Carrier => CARRIER_DIM,
        };
        let mut atol = Vec::with_capacity(n);
        for _ in 0..n {
            atol.push(f(&mut r, "atol")?);
        }
        let at = r.offset();
        let mut integrator = Dop853::new(
            n,
            Options {
                rtol,
                atol: Tolerance::Vector(atol),
                ..Options::default()
            },
        )
        .map_err(|e| bad(at, format!("integrator tolerances: {e}")))?;
        integrator.restore(memory);
        let exponential = r.bool("exponential")?;
        let mut patol = [0.0; propagator::N];
        for v in patol.iter_mut() {
            *v = f(&mut r, "propagator atol")?;
        }
        let mut propagator = Propagator::new(patol, f(&mut r, "propagator rtol")?);
        propagator.cooldown = r.u32()?;
        propagator.stats = PropagatorStats {
            exponential_steps: r.u64()?,
            refreshes: r.u64()?,
            fallbacks: r.u64()?,
        };
        let mut cache = Cache::empty();
        cache.h = f(&mut r, "substep")?;
        for m in [&mut cache.l, &mut cache.p1, &mut cache.p2] {
            for col in m.iter_mut() {
                for v in col.iter_mut() {
                    *v = f(&mut r, "propagator matrix")?;
                }
            }
        }
        propagator.cache = cache;
        let bank = if noise.enabled {
            let mut bank = NoiseBank::new(noise)?;
            let at = r.offset();
            let len = r.u32()? as usize;
            if len != bank.state_len() {
                return Err(bad(
                    at,
                    format!("{len} noise state words, expected {}", bank.state_len()),
                ));
            }
            let mut words = Vec::with_capacity(len);
            for _ in 0..len {
                words.push(r.u64()?);
            }
            bank.restore(&words)
                .map_err(|e| bad(at, format!("noise state: {e}")))?;
            Some(NoiseSlot::new(bank))
        } else {
            None
        };
        r.end()?;
        Ok(Gyro {
            config,
            gyro,
            cal,
            inputs,
            d_inputs,
            time,
            phase_anchor,
            state,
            integrator,
            propagator,
            exponential,
            noise: bank,
            mech_cache: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The carrier right-hand side with the coefficients held over the segment (and the
    /// noise products skipped when there is no noise) is the general path, which forms the
    /// coefficients afresh at each `τ` from the interpolated inputs, to the bit: with zero
    /// input derivatives both evaluate the same expressions.
    #[test]
    fn carrier_rhs_held_path_is_the_general_path() {
        let cfg = GyroConfig {
            fidelity: Fidelity::Carrier,
            ..GyroConfig::default()
        };
        let inputs = Inputs {
            rate: 0.3,
            ..Inputs::default()
        };
        let g = Gyro::new(cfg, inputs).expect("gyro");
        let quiet = g.step_model().expect("step model");
        let noisy = StepModel {
            noise: NoiseTerms {
                force: [C::new(3e-12, -2e-12), C::new(1e-12, 4e-12)],
                current: C::new(2e-12, -1e-12),
                bias_current: 5e-13,
            },
            ..quiet
        };
        let mut x: u64 = 0x2545_f491_4f6c_dd1d; // xorshift64, fixed seed
        let mut unit = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (m, with_noise) in [(quiet, false), (noisy, true)] {
            let held = CarrierLoopOde::new(m);
            assert!(held.held.is_some());
            assert_eq!(held.noisy, with_noise);
            let general = CarrierLoopOde { held: None, ..held };
            for k in 0..200 {
                let tau = k as f64 * 5e-6;
                let y: [f64; CARRIER_DIM] =
                    std::array::from_fn(|i| g.state[i] * (1.0 + 1e-3 * unit()) + 1e-9 * unit());
                let (mut a, mut b) = ([0.0; CARRIER_DIM], [0.0; CARRIER_DIM]);
                held.rhs(tau, &y, &mut a);
                general.rhs(tau, &y, &mut b);
                assert_eq!(a, b, "noise {with_noise}, tau {tau}");
            }
        }
    }
}
