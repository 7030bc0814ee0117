//! The interface electronics of the paper's Fig. 8: NCO, drive loop (PLL), demodulators,
//! low-pass filters — shared by both fidelities of the closed loop.
//!
//! # NCO and demodulation
//! The NCO phase is `φ(τ) = φ_a + ω_c τ + ψ(τ)` within a communication step (`τ` the time
//! since the step began, `φ_a` the phase at its start, wrapped to `[0, 2π)`, `ω_c` the fixed
//! centre frequency); the state `ψ` integrates `ψ' = ω − ω_c` and is folded into `φ_a` after
//! every step, so no state grows with time. The drive voltage is `V_d cos φ`.
//! A current `i` is demodulated into `I = LPF[2 i cos φ]`, `Q = LPF[−2 i sin φ]`: for
//! `i = Re(Î e^{jφ})` that is `I + jQ = Î` once the `2ω` terms are filtered out. The sense
//! channel demodulates against `φ + φ_s` (`sense_phase_deg`), giving `Ŝ e^{−jφ_s}`.
//!
//! # Low-pass filters
//! Second-order Butterworth, `x'' + √2 ω_f x' + ω_f² x = ω_f² u`, `ω_f = 2π lpf_cutoff_hz`, on
//! each of the four channels (drive I/Q, sense I/Q). At the `2ω₀` ripple it attenuates by
//! `(f_c / 2f₀)² ≈ 2.5e-8` for the defaults, so the carrier fidelity's filtered outputs carry
//! no visible ripple and the envelope fidelity (which has none) agrees with it.
//!
//! # PLL design rule
//! Near resonance, the pickoff phase `θ` (relative to the drive) responds to an NCO frequency
//! offset `Δω` like the envelope of the drive mode: `θ(s) = −τ/(1 + sτ) Δω(s)`, with
//! `τ = 2Q/ω₀` (below resonance the pickoff leads, `θ > 0`). The PI controller
//! `Δω = K_p θ + K_i ∫θ` with `K_i = K_p / τ` cancels that pole: `θ = d / (1 + K_p/s)` for a
//! disturbance `d`, a first-order closed loop whose −3 dB bandwidth is `K_p` rad/s. Hence `K_p = 2π pll_bandwidth_hz`, `K_i = K_p/τ`. The phase detector is
//! `θ = atan2(Q_d, I_d)` of the filtered drive demodulator (range ±π, amplitude-independent);
//! the filters add a lag of `≈ √2 ω/ω_f` rad at `ω`, a few degrees of phase margin at the
//! default 50 Hz / 1 kHz.
//!
//! # Evaluation of the phase detector and the NCO
//! Both run at every right-hand-side evaluation of the carrier fidelity (12 per DOP853 step,
//! ~3.6e5 per simulated millisecond), so they have cheap paths that agree with the library
//! functions to rounding (tests in this module):
//!
//! - **Phase detector.** With `I > 0` and `|Q/I| < 2⁻⁸` (`PHASE_SERIES_MAX`; the loop in
//!   lock), `θ = atan x`, `x = Q/I`, is the alternating series
//!   `x − x³/3 + x⁵/5 − x⁷/7`, whose truncation error `≤ |x|⁹/9` is below `2⁻⁶⁴ |θ|`; for
//!   `|x| < 2⁻¹⁴` (`PHASE_CUBIC_MAX`) `x − x³/3` alone has error `≤ |x|⁵/5 < 2⁻⁵⁸ |θ|`. Both
//!   are below half an ulp, so the result is `atan2` to the rounding of `Q/I` and of the
//!   final addition (measured: within 1 ulp). Everything else (acquisition, `I ≤ 0`, zeros,
//!   non-finite values) is `f64::atan2` itself.
//! - **NCO sine and cosine.** `φ` is reduced to `r = φ − n π/2 ∈ [−π/4, π/4]` with
//!   `n = round(2φ/π)` (read, with `n mod 4`, from the bits of `2φ/π + 1.5 · 2⁵²`) and `π/2`
//!   split Cody–Waite style into a 33-bit head (so `n · head` is
//!   exact for `|n| < 2²⁰`, i.e. `|φ| < 1e6` rad, `NCO_REDUCTION_MAX`) and its 53-bit tail;
//!   `sin r`, `cos r` are fdlibm's minimax polynomials (error < 1 ulp on `[−π/4, π/4]`),
//!   evaluated in Estrin's form, and the quadrant `n mod 4` swaps and negates them with
//!   bit masks (no branch: the quadrant changes every quarter carrier period). The
//!   absolute error against `f64::sin_cos` is below `ε/2` measured, `3ε` asserted — far
//!   below the rounding of the argument itself (`ulp(φ)` = 3.6e-12 rad at `φ` = 2e4 rad,
//!   the end of a 1 ms step). Longer phases and non-finite ones use `f64::sin_cos`.
//!
//! # Lock detection
//! `pll_locked` when `|θ| < 0.1 rad` and the drive amplitude `|I_d + jQ_d|` exceeds half of
//! its calibrated steady value.

use crate::calibrate::{quantize, Resolution};
use crate::contract::Electronic;
use crate::device::Setting;
use crate::error::{GyroError, Rule};

/// Electronics parameters (DESIGN.md section 7 names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Electronics {
    /// Closed-loop bandwidth of the drive PLL (Hz).
    pub pll_bandwidth_hz: f64,
    /// Cutoff of the demodulator low-pass filters (Hz).
    pub lpf_cutoff_hz: f64,
    /// Phase shift of the sense demodulation (degrees).
    pub sense_phase_deg: f64,
    /// Start at the steady operating point (PLL locked, envelopes settled).
    pub start_locked: bool,
    /// Apply the closed-form eigenmode coefficients and tuning gain at initialization.
    pub auto_align: bool,
    /// Step of the eigenmode coefficients (0 = exact). Default
    /// [`DEFAULT_ALPHA_RESOLUTION`], fitted to the paper's quadrature reduction.
    pub alpha_resolution: f64,
    /// Step of the applied tuning gain (0 = exact). Default
    /// [`DEFAULT_TUNING_GAIN_RESOLUTION`], a stated level.
    pub tuning_gain_resolution: f64,
    /// Largest `|tuning gain|` the interface can apply (at most the `tuning_gain` input's
    /// range, [`TUNING_GAIN_MAX`](crate::contract::TUNING_GAIN_MAX)).
    pub tuning_gain_limit: f64,
}

/// Default `alpha_resolution`, **fitted**: 1/200, the step at which the default device's
/// quadrature reduction (RMS over the quantization cell, [`analysis`](crate::analysis)) is
/// 35.7 dB, the paper's "~35 dB" — the resolution of the paper's potentiometers is not
/// given, this is what its figure implies. Finer steps give more (6 dB per halving).
pub const DEFAULT_ALPHA_RESOLUTION: f64 = Electronic::AlphaResolution.start();

/// Default `tuning_gain_resolution`, a **stated level**: a 28-bit signed coefficient over
/// the ±0.5 range of the `tuning_gain` input, `2⁻²⁷` ≈ 7.5e-9, which leaves at most
/// `2⁻²⁸` ≈ 0.002 ppm of split (`Δf/f = Δg/2`). The paper's FPGA word length is not given.
pub const DEFAULT_TUNING_GAIN_RESOLUTION: f64 = Electronic::TuningGainResolution.start();

impl Default for Electronics {
    /// The start values of the contract table.
    fn default() -> Self {
        let mut e = Electronics {
            pll_bandwidth_hz: 0.0,
            lpf_cutoff_hz: 0.0,
            sense_phase_deg: 0.0,
            start_locked: false,
            auto_align: false,
            alpha_resolution: 0.0,
            tuning_gain_resolution: 0.0,
            tuning_gain_limit: 0.0,
        };
        for f in Electronic::ALL {
            e.set(f, f.start());
        }
        e
    }
}

impl Electronics {
    /// The value of one parameter (a Boolean as 0 or 1).
    pub fn get(&self, f: Electronic) -> f64 {
        match f {
            Electronic::PllBandwidthHz => self.pll_bandwidth_hz,
            Electronic::LpfCutoffHz => self.lpf_cutoff_hz,
            Electronic::SensePhaseDeg => self.sense_phase_deg,
            Electronic::StartLocked => f64::from(u8::from(self.start_locked)),
            Electronic::AutoAlign => f64::from(u8::from(self.auto_align)),
            Electronic::AlphaResolution => self.alpha_resolution,
            Electronic::TuningGainResolution => self.tuning_gain_resolution,
            Electronic::TuningGainLimit => self.tuning_gain_limit,
        }
    }

    /// Set one parameter (a Boolean is true for any value but 0; checks happen in
    /// [`validate`](Self::validate)).
    pub fn set(&mut self, f: Electronic, v: f64) {
        match f {
            Electronic::PllBandwidthHz => self.pll_bandwidth_hz = v,
            Electronic::LpfCutoffHz => self.lpf_cutoff_hz = v,
            Electronic::SensePhaseDeg => self.sense_phase_deg = v,
            Electronic::StartLocked => self.start_locked = v != 0.0,
            Electronic::AutoAlign => self.auto_align = v != 0.0,
            Electronic::AlphaResolution => self.alpha_resolution = v,
            Electronic::TuningGainResolution => self.tuning_gain_resolution = v,
            Electronic::TuningGainLimit => self.tuning_gain_limit = v,
        }
    }

    /// Check the values against their ranges in the contract table and a device of
    /// nominal frequency `f0` (Hz).
    pub fn validate(&self, f0: f64) -> Result<(), GyroError> {
        for f in Electronic::ALL {
            f.entry().check(self.get(f))?;
        }
        // The demodulators must separate baseband from the 2 f0 products.
        if self.lpf_cutoff_hz > 0.05 * f0 {
            return Err(GyroError::Inconsistent {
                name: "lpf_cutoff_hz",
                value: self.lpf_cutoff_hz,
                other: "f0",
                other_value: f0,
                rule: Rule::CutoffBelowCarrier,
            });
        }
        // The resolution's three values were checked in the loop.
        Ok(())
    }

    /// The setting the interface applies at initialization: the calibrated one with
    /// `auto_align`, else the `requested` coefficients and gain on their grids (the gain
    /// within its limit).
    pub fn applied_setting(&self, calibrated: Setting, requested: Setting) -> Setting {
        if self.auto_align {
            calibrated
        } else {
            Setting {
                alpha_in: quantize(requested.alpha_in, self.alpha_resolution),
                alpha_out: quantize(requested.alpha_out, self.alpha_resolution),
                tuning_gain: self.resolution().tuning_gain(requested.tuning_gain),
            }
        }
    }

    /// What the interface can apply: coefficient step, tuning-gain step and range.
    pub fn resolution(&self) -> Resolution {
        Resolution::new(
            self.alpha_resolution,
            self.tuning_gain_resolution,
            self.tuning_gain_limit,
        )
    }
}

/// PI gains of the drive loop (see the module docs for the rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PllGains {
    /// Proportional gain (rad/s per rad).
    pub kp: f64,
    /// Integral gain (rad/s² per rad).
    pub ki: f64,
}

impl PllGains {
    /// `K_p = 2π B`, `K_i = K_p/τ` for the envelope time constant `τ = 2Q/ω₀`.
    pub fn design(bandwidth_hz: f64, tau: f64) -> Self {
        let kp = 2.0 * std::f64::consts::PI * bandwidth_hz;
        PllGains { kp, ki: kp / tau }
    }
}

/// Indices of the electronics part of the closed-loop state (both fidelities).
///
/// The two demodulator channels of a filter pair sit side by side, `[I, Q, I', Q']`, so that
/// the filter's right-hand side is the same operation on both lanes and each derivative
/// pair is formed and stored as one 2-lane vector (which the integrator's vector loads of
/// the stage then read without waiting for two separate stores to retire).
pub(crate) mod idx {
    /// First filter state: the drive pair, then the sense pair.
    pub const LPF: usize = 0;
    /// Filtered drive channel: `I_d, Q_d` at `DRIVE, DRIVE + 1`, their derivatives at
    /// `DRIVE + 2, DRIVE + 3`.
    pub const DRIVE: usize = LPF;
    /// Filtered sense channel, laid out as [`DRIVE`].
    pub const SENSE: usize = LPF + 4;
    /// PI integrator (rad/s).
    pub const Z: usize = 8;
    /// NCO phase deviation `ψ` within the step (rad).
    pub const PSI: usize = 9;
    /// Integrals over the current communication step of the filtered sense channel,
    /// `∫ I_s dτ` at `INT`, `∫ Q_s dτ` at `INT + 1` (reset at every communication point):
    /// the exact step means of the rate and quadrature estimates.
    pub const INT: usize = 10;
    /// The mode-matching servo's lock-in (zero derivatives without the servo): the low-pass
    /// part of the in-phase sense current (the high-pass input is `I_s` minus it), and the
    /// integral over the current communication step of the demodulated high-pass signal.
    pub const HP: usize = 12;
    /// See [`HP`].
    pub const LOCKIN: usize = 13;
    /// First mechanical state.
    pub const MECH: usize = 14;
}

/// The electronics constants inside one step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Loop {
    pub wf: f64,
    pub gains: PllGains,
    pub omega_c: f64,
    pub cos_ps: f64,
    pub sin_ps: f64,
}

impl Loop {
    /// Phase detector output `θ = atan2(Q_d, I_d)` from the filtered drive channel
    /// (evaluated by [`phase_detector`]).
    #[inline]
    pub fn theta(y: &[f64]) -> f64 {
        phase_detector(y[idx::DRIVE + 1], y[idx::DRIVE])
    }

    /// NCO frequency `ω = ω_c + K_p θ + z` for the phase detector output `θ` computed from `y`.
    #[inline]
    pub fn omega_at(&self, y: &[f64], theta: f64) -> f64 {
        self.omega_c + self.gains.kp * theta + y[idx::Z]
    }

    /// Electronics derivatives for the demodulator inputs `u = [I_d, Q_d, I_s, Q_s]`
    /// (before filtering), writing filter, PI, phase and step-integral derivatives; `θ` is that of `y`
    /// ([`theta`](Self::theta)), computed once by the caller. The phase derivative is
    /// `ψ' = ω − ω_c = K_p θ + z`, formed without `ω_c`.
    #[inline(always)]
    pub fn rhs_at(&self, y: &[f64], u: [f64; 4], theta: f64, dydt: &mut [f64]) {
        let w2 = self.wf * self.wf;
        let damp = std::f64::consts::SQRT_2 * self.wf;
        for (base, uc) in [(idx::DRIVE, [u[0], u[1]]), (idx::SENSE, [u[2], u[3]])] {
            let x = [y[base], y[base + 1]];
            let xd = [y[base + 2], y[base + 3]];
            // ω_f² (u − x) − √2 ω_f x', grouped so that u, the last input to be ready,
            // enters through one product and one difference.
            let xdd: [f64; 2] = std::array::from_fn(|c| w2 * uc[c] - (w2 * x[c] + damp * xd[c]));
            dydt[base..base + 2].copy_from_slice(&xd);
            dydt[base + 2..base + 4].copy_from_slice(&xdd);
        }
        // z' = K_i θ, ψ' = ω − ω_c = K_p θ + z, as one 2-lane operation (`+ 0` leaves K_i θ
        // as it is, but for the sign of a zero).
        let (gain, offset) = ([self.gains.ki, self.gains.kp], [0.0, y[idx::Z]]);
        let zpsi: [f64; 2] = std::array::from_fn(|c| gain[c] * theta + offset[c]);
        dydt[idx::Z..idx::Z + 2].copy_from_slice(&zpsi);
        // The step integrals of the filtered sense pair.
        dydt[idx::INT] = y[idx::SENSE];
        dydt[idx::INT + 1] = y[idx::SENSE + 1];
    }

    /// Rotate a sense phasor by `e^{−jφ_s}`.
    #[inline]
    pub fn sense_rotate(&self, re: f64, im: f64) -> (f64, f64) {
        (
            re * self.cos_ps + im * self.sin_ps,
            im * self.cos_ps - re * self.sin_ps,
        )
    }
}

/// Largest `|Q/I|` (with `I > 0`) for which [`phase_detector`] uses its series.
pub(crate) const PHASE_SERIES_MAX: f64 = 1.0 / 256.0;

/// Largest `|Q/I|` for which [`phase_detector`]'s series stops after the cubic term.
pub(crate) const PHASE_CUBIC_MAX: f64 = 1.0 / 16384.0;

/// `atan2(q, i)`, the phase detector, at the cost of a division and a short polynomial in
/// the locked regime (see "Phase detector" in the module docs); `f64::atan2` otherwise.
#[inline]
pub(crate) fn phase_detector(q: f64, i: f64) -> f64 {
    // Strict `<`: false for NaN, for i ≤ 0 and for q = ±∞, which all go to atan2, as does
    // q = ±0 (the series would return +0 for −0). The locked loop (|x| < 2⁻¹⁴) takes the
    // cubic inline; the rest is out of line.
    if q.abs() < PHASE_CUBIC_MAX * i && q != 0.0 {
        let x = q / i;
        let z = x * x;
        x + x * z * (-1.0 / 3.0)
    } else {
        phase_detector_wide(q, i)
    }
}

/// [`phase_detector`] outside the locked regime: `atan x = x − x³/3 + x⁵/5 − x⁷/7 + …`
/// truncated after `x⁷` for `2⁻¹⁴ ≤ |x| < 2⁻⁸`, `f64::atan2` otherwise.
#[inline(never)]
fn phase_detector_wide(q: f64, i: f64) -> f64 {
    if q != 0.0 && q.abs() < PHASE_SERIES_MAX * i {
        let x = q / i;
        let z = x * x;
        x + x * z * (-1.0 / 3.0 + z * (1.0 / 5.0 + z * (-1.0 / 7.0)))
    } else {
        q.atan2(i)
    }
}

/// Largest `|φ|` (rad) that [`nco_sin_cos`] reduces itself: the quadrant count `n` stays
/// below 2²⁰, so `n · π/2`'s 33-bit head is exact.
pub(crate) const NCO_REDUCTION_MAX: f64 = 1.0e6;

/// `(sin φ, cos φ)` of the NCO phase: Cody–Waite reduction to `r ∈ [−π/4, π/4]` and the
/// fdlibm minimax kernels (see "NCO sine and cosine" in the module docs); `f64::sin_cos`
/// beyond [`NCO_REDUCTION_MAX`] and for non-finite `φ`.
#[inline]
pub(crate) fn nco_sin_cos(phi: f64) -> (f64, f64) {
    // π/2 = P1 + P1T: P1 its first 33 bits (so n · P1 is exact for n < 2²⁰), P1T the rest.
    const P1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const P1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    // Adding and subtracting 1.5 · 2⁵² rounds to the nearest integer (|φ · 2/π| < 2⁵¹).
    const ROUND: f64 = 6_755_399_441_055_744.0;
    // fdlibm k_sin.c / k_cos.c (|error| < 1 ulp on [−π/4, π/4]), as their published bit
    // patterns: sin r = r + r z Σ Sₖ zᵏ, cos r = 1 − z/2 + z² Σ Cₖ zᵏ, z = r².
    const S: [f64; 6] = [
        f64::from_bits(0xBFC5_5555_5555_5549), // −1.66666666666666324348e-1
        f64::from_bits(0x3F81_1111_1110_F8A6), // 8.33333333332248946124e-3
        f64::from_bits(0xBF2A_01A0_19C1_61D5), // −1.98412698298579493134e-4
        f64::from_bits(0x3EC7_1DE3_57B1_FE7D), // 2.75573137070700676789e-6
        f64::from_bits(0xBE5A_E5E6_8A2B_9CEB), // −2.50507602534068634195e-8
        f64::from_bits(0x3DE5_D93A_5ACF_D57C), // 1.58969099521155010221e-10
    ];
    const C: [f64; 6] = [
        f64::from_bits(0x3FA5_5555_5555_554C), // 4.16666666666666019037e-2
        f64::from_bits(0xBF56_C16C_16C1_5177), // −1.38888888888741095749e-3
        f64::from_bits(0x3EFA_01A0_19CB_1590), // 2.48015872894767294178e-5
        f64::from_bits(0xBE92_7E4F_809C_52AD), // −2.75573143513906633035e-7
        f64::from_bits(0x3E21_EE9E_BDB4_B1C4), // 2.08757232129817482790e-9
        f64::from_bits(0xBDA8_FAE9_BE88_38D4), // −1.13596475577881948265e-11
    ];
    // Non-finite phases (NaN, ±∞) go to libm as well.
    if phi.is_nan() || phi.abs() >= NCO_REDUCTION_MAX {
        return phi.sin_cos();
    }
    // t = 1.5 · 2⁵² + n: its low mantissa bits are n in two's complement (|n| < 2²⁰), so
    // n mod 4 is read from them (no float-to-integer conversion).
    let t = phi * INV_PIO2 + ROUND;
    let n = t - ROUND;
    // Exact (Sterbenz) and then one rounding: |error| ≤ ulp(r)/2 + |n| · 2⁻¹⁰⁸.
    let r = (phi - n * P1) - n * P1T;
    let z = r * r;
    let z2 = z * z;
    // Σₖ Sₖ zᵏ and Σₖ Cₖ zᵏ (k = 0…5) in Estrin's form: half the dependent operations of
    // Horner's, the kernels' accuracy unchanged (the terms are far below ulp(1) beyond k = 1).
    let estrin =
        |a: [f64; 6]| (a[0] + z * a[1]) + z2 * ((a[2] + z * a[3]) + z2 * (a[4] + z * a[5]));
    let sin_r = r + z * r * estrin(S);
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos_r = w + (((1.0 - w) - hz) + z2 * estrin(C));
    // Quadrant n mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s) for 0, 1, 2, 3. The
    // quadrant changes every quarter carrier period, so it is applied with bit masks rather
    // than a branch the predictor would miss.
    let q = t.to_bits();
    let swap = (q & 1).wrapping_neg();
    let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
    let sin_bits = (sb & !swap) | (cb & swap);
    let cos_bits = (cb & !swap) | (sb & swap);
    let sin_sign = (q & 2) << 62;
    let cos_sign = (q.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(sin_bits ^ sin_sign),
        f64::from_bits(cos_bits ^ cos_sign),
    )
}

/// Largest phase (rad) that [`nco_phase_wrap`] reduces itself: `k = φ/2π < 2¹⁷`, so `k`
/// times either part of `2π` is exact. A 1 ms step adds `ω_c h` ≈ 2e4 rad to the anchor.
const WRAP_MAX: f64 = 524_288.0;

/// `φ.rem_euclid(2π)`, bit for bit, for the NCO phase at the end of a step (`0 ≤ φ <`
/// [`WRAP_MAX`]) without `fmod`'s bit-by-bit division; `rem_euclid` elsewhere. With
/// `2π = T_hi + T_lo` (`T_hi` the first 36 bits of the `f64` 2π, `T_lo` the rest) and `k`
/// the nearest integer to `φ/2π`, `φ − k T_hi` is exact (both multiples of `ulp(φ)` or of
/// 2⁻³³, the difference below 4 in magnitude, or Sterbenz for `k = 1`) and so is the
/// subtraction of `k T_lo` (a multiple of 2⁻⁵⁰ below 4); the remainder in `[−π, π]` is
/// moved into `[0, 2π)` by one exact addition (the sum is the exact remainder, which `fmod`
/// returns, so it is representable).
#[inline]
pub(crate) fn nco_phase_wrap(phi: f64) -> f64 {
    const T: f64 = std::f64::consts::TAU;
    const T_HI: f64 = f64::from_bits(std::f64::consts::TAU.to_bits() & !((1 << 17) - 1));
    const T_LO: f64 = T - T_HI;
    // Adding and subtracting 1.5 · 2⁵² rounds to the nearest integer.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    if !(0.0..WRAP_MAX).contains(&phi) {
        return phi.rem_euclid(T);
    }
    let k = (phi * (1.0 / T) + ROUND) - ROUND;
    let r = (phi - k * T_HI) - k * T_LO;
    if r < 0.0 {
        r + T
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// Distance in units in the last place (same sign; both finite).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// The series branch agrees with `atan2` to 2 ulp: 1/2 ulp from rounding `q/i`, 1/2 from
    /// the final addition, truncation below 2⁻⁵⁸ relative (module docs), and `atan2`'s own
    /// error of at most 1 ulp. Sampled over the whole branch (log-uniform `|q/i|` down to
    /// 1e-12, both signs, magnitudes of `i` over 20 decades) and at the edges of both tiers.
    #[test]
    fn phase_detector_matches_atan2_to_two_ulp() {
        let mut rng = Pcg64::seed_from_u64(0x5eed_a7a2);
        let mut worst = 0;
        for _ in 0..200_000 {
            let i = 10f64.powf(rng.random_range(-15.0..5.0));
            let r = 10f64.powf(rng.random_range(-12.0..PHASE_SERIES_MAX.log10()));
            let q = if rng.random_bool(0.5) { r * i } else { -r * i };
            worst = worst.max(ulps(phase_detector(q, i), q.atan2(i)));
        }
        for edge in [PHASE_SERIES_MAX, PHASE_CUBIC_MAX] {
            for q in [edge, -edge, edge * (1.0 - 4.0 * f64::EPSILON)] {
                for q in [q, -q] {
                    worst = worst.max(ulps(phase_detector(q, 1.0), q.atan2(1.0)));
                }
            }
        }
        assert!(worst <= 2, "worst {worst} ulp");
    }

    /// Outside the series branch it is `atan2` exactly, signed zeros and non-finite
    /// values included.
    #[test]
    fn phase_detector_is_atan2_elsewhere() {
        let cases = [
            (1.0, 1.0),
            (0.5, -1.0),
            (-0.5, -1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::INFINITY),
            (f64::INFINITY, f64::INFINITY),
            (PHASE_SERIES_MAX, 1.0),
        ];
        for (q, i) in cases {
            let (a, b) = (phase_detector(q, i), f64::atan2(q, i));
            assert_eq!(a.to_bits(), b.to_bits(), "atan2({q}, {i}): {a} vs {b}");
        }
        assert!(phase_detector(f64::NAN, 1.0).is_nan());
        assert!(phase_detector(0.0, f64::NAN).is_nan());
        // Signed zeros with i > 0.
        assert_eq!(phase_detector(0.0, 1.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(phase_detector(-0.0, 1.0).to_bits(), (-0.0f64).to_bits());
    }

    /// The NCO sine and cosine agree with `f64::sin_cos` to 3 ε absolute: each kernel and
    /// libm are within 1 ulp (≤ ε for values of magnitude ≤ 1), the reduction adds at most
    /// ulp(r)/2 ≤ ε/2. Sampled uniformly over the reduced range (both signs), over small
    /// phases, near multiples of π/2, and at the range edge.
    #[test]
    fn nco_sin_cos_matches_libm() {
        let mut rng = Pcg64::seed_from_u64(0x0c05_5105);
        let mut worst: f64 = 0.0;
        let mut check = |phi: f64| {
            let (s, c) = nco_sin_cos(phi);
            let (s0, c0) = phi.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        };
        for _ in 0..200_000 {
            check(rng.random_range(-NCO_REDUCTION_MAX..NCO_REDUCTION_MAX));
            check(rng.random_range(-10.0..10.0));
            let k = rng.random_range(-1000i32..1000) as f64;
            check(k * std::f64::consts::FRAC_PI_2 + rng.random_range(-1e-6..1e-6));
        }
        for phi in [0.0, -0.0, 1e-300, NCO_REDUCTION_MAX * (1.0 - f64::EPSILON)] {
            check(phi);
        }
        assert!(worst <= 3.0 * f64::EPSILON, "worst {worst:e}");
    }

    /// The phase wrap is `rem_euclid(2π)` to the bit: the split of 2π is exact, and over
    /// the whole range (uniform, near multiples of 2π and of π, small, at the edges) and
    /// outside it (libm) every result is the same.
    #[test]
    fn nco_phase_wrap_is_rem_euclid() {
        const T: f64 = std::f64::consts::TAU;
        let hi = f64::from_bits(T.to_bits() & !((1 << 17) - 1));
        // The rest has at most 17 significant bits, so k T_lo is exact for k < 2¹⁷ too.
        let lo = T - hi;
        assert_eq!(hi + lo, T);
        assert!(lo.to_bits().trailing_zeros() >= 52 - 17);
        let mut rng = Pcg64::seed_from_u64(0x5eed_0a9c);
        let check = |phi: f64| {
            let (a, b) = (nco_phase_wrap(phi), phi.rem_euclid(T));
            assert_eq!(a.to_bits(), b.to_bits(), "{phi:e}: {a:e} vs {b:e}");
        };
        for _ in 0..200_000 {
            check(rng.random_range(0.0..WRAP_MAX));
            check(rng.random_range(0.0..40.0));
            check(rng.random_range(1.9e4..2.1e4));
            let k = rng.random_range(0..83_000) as f64;
            for m in [k * T, k * T + std::f64::consts::PI, (k + 0.5) * T] {
                let u = m.to_bits();
                for d in 0..4 {
                    check(f64::from_bits(u + d));
                    check(f64::from_bits(u.saturating_sub(d)));
                }
            }
        }
        for phi in [
            0.0,
            -0.0,
            1e-300,
            T,
            WRAP_MAX * (1.0 - f64::EPSILON),
            WRAP_MAX,
            -1.0,
        ] {
            check(phi);
            check(-phi);
        }
        assert!(nco_phase_wrap(f64::NAN).is_nan());
    }

    /// Beyond the reduction range and for non-finite phases it is `f64::sin_cos` exactly.
    #[test]
    fn nco_sin_cos_falls_back_to_libm() {
        for phi in [NCO_REDUCTION_MAX, -NCO_REDUCTION_MAX, 3.7e9, -1e300] {
            let (a, b) = (nco_sin_cos(phi), phi.sin_cos());
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits())
            );
        }
        for phi in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = nco_sin_cos(phi);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
