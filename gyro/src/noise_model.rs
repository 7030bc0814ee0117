//! Noise of the closed-loop gyroscope: what it is, how it enters both fidelities, and how it is
//! discretized (DESIGN.md section 5).
//!
//! # Sources
//! All PSDs are **one-sided** (`∫₀^∞ S(f) df` is the variance); [`solver::noise`] and
//! [`solver::allan`] state the conversions to IEEE Std 952's two-sided coefficients.
//!
//! | source | parameter | model |
//! |---|---|---|
//! | Brownian (thermomechanical) force | `brownian_noise` (on with `noise`) | force `f(t)` on Eq. 2 with PSD matrix `4 k_B T C` (N²/Hz), `T` the die temperature, `C` the damping matrix (fluctuation–dissipation; `4 k_B T c` on each mode when `C` is diagonal); `T` and `C` are taken at the start of each communication step |
//! | sense-amplifier current noise | `sense_current_noise` `√S_i` (A/√Hz) | white current added to the sense current before demodulation |
//! | flicker bias | `bias_instability` `B` (rad/s) | 1/f noise of the sense channel's baseband (demodulator, ADC) referred to the rate: PSD `h₋₁/f` with `h₋₁ = B²/π`, whose Allan floor is `0.664 B` |
//! | NCO phase noise | `nco_phase_noise` `S_φ(1 Hz)` (rad²/Hz) | 1/f phase jitter `φ_n(t)` (PSD `S_φ(1 Hz)/f`) between the sense current and its demodulation reference |
//!
//! The drive loop locks the NCO to the pickoff phase, so a common phase error of drive and
//! reference is tracked out; what reaches the rate output is the jitter `φ_n` between the sense
//! signal and its reference (DAC and ADC clock paths): the demodulator sees the sense phasor
//! rotated by `φ_s + φ_n(t)`, so a residual quadrature `Ω_q` leaks into the rate output as
//! `Ω_q φ_n(t)`. That is a signal-dependent flicker, `B_φ = |Ω_q| √(π S_φ(1 Hz))`: zero for
//! exact eigenmode coefficients, growing with the quadrature that a finite `alpha_resolution`
//! leaves — the paper's explanation of its bias instability. With every coefficient exact
//! (`alpha_resolution = 0`, the default) the bias instability is the flicker bias `B`.
//!
//! # Envelope form
//! A band-pass process `x(t) = Re(X(t) e^{jφ(t)})` around the NCO phase `φ` with one-sided PSD
//! `S` near the carrier has a complex envelope `X = X_r + j X_i` whose parts are independent
//! baseband processes of one-sided PSD `2 S` each (the in-phase part carries half the power in
//! half the bandwidth). So the envelope equations of the closed loop (`closed_loop`) get the
//! force envelope `F`, `Re F` and `Im F` each of PSD matrix `8 k_B T C`, on the right-hand side of
//! `(2jωM + C + ΩG) Q' = …`, and the sense phasor gets `N`, parts of PSD `2 S_i`. The carrier
//! fidelity uses the same envelopes modulated onto the NCO phase, `f = Re(F e^{jφ})`,
//! `i_n = Re(N e^{jφ})`: band-limited white noise of the right PSD within `±f_n/2` of the carrier
//! (`f_n` the noise sampling rate, 10 kHz by default: 20 times the resonator's 500 Hz
//! bandwidth), so the two fidelities see the same noise realization and can be compared.
//! A 1/f rate noise `b(t)` is added to the in-phase demodulator input as the current
//! `SF · b(t)` (`SF` the scale factor), so it reaches `rate_estimate` as `b(t)`.
//!
//! # Discretization
//! The white sources are sampled on a fixed grid `t_k = k/f_n` (`noise_sample_rate`) and held on
//! each interval at their **interval average**: for a white process of one-sided PSD `S` that is
//! a Gaussian of variance `S/(2h)`, `h = 1/f_n`, independent between intervals. The integral of
//! the held input over every interval has exactly the continuous process's variance `S h / 2`,
//! so the noise angle (the integral of the noise rate) is exact on the grid whatever `h` is: the
//! discretization leaves the PSD exact at low frequency and shapes it by `sinc²(π f h)` only
//! (−0.2 % at the 250 Hz rate bandwidth for `h` = 0.1 ms, −3 % at the 1 kHz filter cutoff).
//! The integration steps end on every grid point, so each step sees one held value and the ODE
//! with the held input is integrated to the solver's tolerance — in the envelope fidelity by
//! the exponential propagator, exact for the linear part of the system with constant forcing.
//! The flicker sources are sums of Ornstein–Uhlenbeck processes updated exactly
//! ([`FlickerNoise`]) on a coarser grid (every `flicker_decimation` white samples, keeping the
//! band's top pole at least ten samples per period) over `[1 µHz, 100 Hz]`: the 1/f law holds
//! from `τ ≈ 2 ms` to `τ ≈ 10⁵ s` in the Allan deviation.
//!
//! # Determinism and state
//! Every source draws from its own stream of one seed (`seed`), and randomness is drawn per
//! grid sample, never per call: the same seed gives the same noise on any communication-step
//! pattern over the same time grid, and the whole generator state (RNG words and draw counts,
//! OU states) is part of the saved gyro state (`Gyro::serialize`).

use solver::noise::{FlickerBand, FlickerNoise, NoiseError, NoiseSource, WhiteNoise};

use crate::contract::Noise;
use crate::error::{GyroError, Range};
use crate::params::K_BOLTZMANN;

/// Default `sense_current_noise` (A/√Hz, one-sided), an **input fitted** to the paper's
/// measured ARW (no amplifier noise figure is given): with the Brownian noise of the paper's
/// ideal device (24.6 deg/h/√Hz one-sided, predicted) it gives the total ARW of 0.86 deg/√h
/// (0.87 on the default device, whose sense mode has 1.6 % less Q and scale factor):
/// `√S_i = SF · √(2 N² − S_B) / √2`, `N` = 0.86 deg/√h as `(deg/h)/√Hz` is `0.86 · 60`,
/// `S_B` the Brownian rate PSD, `SF` = 1.6192 nA/(deg/s) (checked by a test against the closed
/// forms [`brownian_rate_psd`] and [`current_noise_rate_psd`]).
pub const DEFAULT_SENSE_CURRENT_NOISE: f64 = Noise::SenseCurrentNoise.start();

/// Default `bias_instability` (rad/s), **fitted**: the remainder of the paper's measured
/// 125 deg/h that the named mechanisms do not explain — the excess noise of the discrete
/// electronics the paper names. On the default device the NCO phase noise turns the
/// residual quadrature of the 1/200 coefficient grid (18 deg/s) into 1.2 deg/h and the
/// temperature is held (`eigengyro noise-budget`), so the remainder
/// `√(125² − 1.2²)` = 124.99 deg/h is 125 deg/h to the figure's precision.
pub const DEFAULT_BIAS_INSTABILITY: f64 = Noise::BiasInstability.start();

/// Default `nco_phase_noise`: one-sided phase PSD at 1 Hz, `S_φ(1 Hz)` (rad²/Hz); `1e-10`
/// is `L(1 Hz) = −103 dBc/Hz`, a plain DDS/DAC at a few MHz.
pub const DEFAULT_NCO_PHASE_NOISE: f64 = Noise::NcoPhaseNoise.start();

/// Default `noise_sample_rate` (Hz).
pub const DEFAULT_NOISE_SAMPLE_RATE: f64 = Noise::SampleRate.start();

/// Band of the flicker sources (Hz).
pub const FLICKER_BAND: (f64, f64) = (1e-6, 100.0);

/// Noise parameters (DESIGN.md section 7 names in brackets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseConfig {
    /// Any noise at all (`noise`).
    pub enabled: bool,
    /// Seed of every source (`seed`).
    pub seed: u64,
    /// Brownian force noise on (`brownian_noise`; only with `enabled`).
    pub brownian: bool,
    /// Sense-amplifier current noise, one-sided (A/√Hz) (`sense_current_noise`).
    pub sense_current_noise: f64,
    /// Flicker bias, IEEE 952 bias-instability coefficient (rad/s) (`bias_instability`).
    pub bias_instability: f64,
    /// One-sided phase PSD at 1 Hz of the 1/f demodulation phase noise (rad²/Hz)
    /// (`nco_phase_noise`).
    pub nco_phase_noise: f64,
    /// Sampling rate of the white sources (Hz) (`noise_sample_rate`).
    pub sample_rate_hz: f64,
}

impl Default for NoiseConfig {
    /// The start values of the contract table.
    fn default() -> Self {
        let mut n = NoiseConfig {
            enabled: false,
            seed: 0,
            brownian: false,
            sense_current_noise: 0.0,
            bias_instability: 0.0,
            nco_phase_noise: 0.0,
            sample_rate_hz: 0.0,
        };
        for f in Noise::ALL {
            n.set(f, f.start());
        }
        n
    }
}

impl NoiseConfig {
    /// Largest accepted seed (`2⁵³`, so it travels exactly as an `f64`).
    pub const MAX_SEED: u64 = crate::contract::MAX_SEED as u64;

    /// The value of one parameter (a Boolean as 0 or 1, the seed as an exact `f64` up to
    /// [`MAX_SEED`](Self::MAX_SEED)).
    pub fn get(&self, f: Noise) -> f64 {
        match f {
            Noise::Enabled => f64::from(u8::from(self.enabled)),
            Noise::Seed => self.seed as f64,
            Noise::Brownian => f64::from(u8::from(self.brownian)),
            Noise::SenseCurrentNoise => self.sense_current_noise,
            Noise::BiasInstability => self.bias_instability,
            Noise::NcoPhaseNoise => self.nco_phase_noise,
            Noise::SampleRate => self.sample_rate_hz,
        }
    }

    /// Set one parameter (a Boolean is true for any value but 0; the seed is converted
    /// to a whole number, which is exact for the values its range accepts; checks happen
    /// in [`validate`](Self::validate)).
    pub fn set(&mut self, f: Noise, v: f64) {
        match f {
            Noise::Enabled => self.enabled = v != 0.0,
            Noise::Seed => self.seed = v as u64,
            Noise::Brownian => self.brownian = v != 0.0,
            Noise::SenseCurrentNoise => self.sense_current_noise = v,
            Noise::BiasInstability => self.bias_instability = v,
            Noise::NcoPhaseNoise => self.nco_phase_noise = v,
            Noise::SampleRate => self.sample_rate_hz = v,
        }
    }

    /// Check every value against its range in the contract table (also when `enabled` is
    /// off, so a bad value is caught early).
    pub fn validate(&self) -> Result<(), GyroError> {
        if self.seed > Self::MAX_SEED {
            return Err(GyroError::SeedTooLarge { value: self.seed });
        }
        for f in Noise::ALL {
            f.entry().check(self.get(f))?;
        }
        Ok(())
    }

    /// White-noise sample period `h = 1/f_n` (s).
    pub fn sample_period(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// White samples per flicker sample: the flicker grid is as coarse as keeps ten samples per
    /// period of the band's top pole.
    pub fn flicker_decimation(&self) -> u64 {
        ((self.sample_rate_hz / (10.0 * FLICKER_BAND.1)).floor() as u64).max(1)
    }
}

/// One-sided Brownian noise-equivalent rate PSD ((rad/s)²/Hz) of a mode-matched device in
/// closed form: the sense-mode force noise `4 k_B T c` against the Coriolis force
/// `2 m A_g ω X Ω` of a drive amplitude `X = η V_d/(c ω)`, doubled by in-phase demodulation;
/// with `Rm = c/η²` and `c = m ω/Q`:
/// `S_B = 2 · 4 k_B T Rm · (ω / (2 Q A_g V_d))²`.
pub fn brownian_rate_psd(
    temperature: f64,
    motional_resistance: f64,
    omega: f64,
    quality_factor: f64,
    angular_gain: f64,
    drive_voltage: f64,
) -> f64 {
    let g = omega / (2.0 * quality_factor * angular_gain * drive_voltage);
    8.0 * K_BOLTZMANN * temperature * motional_resistance * g * g
}

/// One-sided rate PSD ((rad/s)²/Hz) of a white sense current of one-sided PSD `s_i` (A²/Hz)
/// read through in-phase demodulation with scale factor `sf` (A per rad/s): `2 s_i / sf²`.
pub fn current_noise_rate_psd(s_i: f64, sf: f64) -> f64 {
    2.0 * s_i / (sf * sf)
}

/// The held noise values of one grid interval, in the units the model uses.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Held {
    /// Unit-variance deviates of the force envelope: `[Re F₁, Im F₁, Re F₂, Im F₂]` before
    /// scaling by `√(4 k_B T / h)` and the Cholesky factor of `C`.
    pub force_z: [f64; 4],
    /// Sense current envelope `[Re N, Im N]` (A).
    pub current: [f64; 2],
    /// Flicker bias (rad/s).
    pub bias: f64,
    /// Demodulation phase jitter (rad).
    pub phase: f64,
    /// `(sin φ_n, cos φ_n)`, computed when `φ_n` changes.
    pub phase_sin_cos: (f64, f64),
}

/// The seeded sources of one gyro and the sample they are at.
#[derive(Debug, PartialEq)]
pub(crate) struct NoiseBank {
    config: NoiseConfig,
    h: f64,
    decimation: u64,
    /// The first white-sample index of the next flicker sample (`(k/decimation + 1) ·
    /// decimation` for the current index `k`), so that a step within one flicker sample
    /// takes no division.
    next_flicker: u64,
    /// `[Re F₁, Im F₁, Re F₂, Im F₂, Re N, Im N]`; force parts unit variance, current in A.
    white: [WhiteNoise; 6],
    bias: Option<FlickerNoise>,
    phase: Option<FlickerNoise>,
    index: u64,
    /// Time elapsed in the current interval (s), in `[0, h)`.
    pub pos: f64,
    /// `(sin, cos)` of the current phase jitter.
    phase_sin_cos: (f64, f64),
}

impl Clone for NoiseBank {
    fn clone(&self) -> Self {
        NoiseBank {
            white: self.white.clone(),
            bias: self.bias.clone(),
            phase: self.phase.clone(),
            ..*self
        }
    }

    /// Field by field, so that the flicker sources copy only their poles in use (the
    /// roll-back copy is refreshed so every step).
    fn clone_from(&mut self, source: &Self) {
        self.config = source.config;
        self.h = source.h;
        self.decimation = source.decimation;
        self.next_flicker = source.next_flicker;
        self.white.clone_from(&source.white);
        self.bias.clone_from(&source.bias);
        self.phase.clone_from(&source.phase);
        self.index = source.index;
        self.pos = source.pos;
        self.phase_sin_cos = source.phase_sin_cos;
    }
}

impl NoiseBank {
    /// The sources of `config` (which must be enabled), at sample 0.
    pub fn new(config: NoiseConfig) -> Result<NoiseBank, GyroError> {
        config.validate()?;
        let h = config.sample_period();
        let seed = config.seed;
        // A PSD of 2h makes a held force sample a unit normal; each current envelope part has
        // one-sided PSD 2 S_i.
        let unit = if config.brownian { 2.0 * h } else { 0.0 };
        let s_i = config.sense_current_noise * config.sense_current_noise;
        let white = [
            WhiteNoise::new(unit, h, seed, 0)?,
            WhiteNoise::new(unit, h, seed, 1)?,
            WhiteNoise::new(unit, h, seed, 2)?,
            WhiteNoise::new(unit, h, seed, 3)?,
            WhiteNoise::new(2.0 * s_i, h, seed, 4)?,
            WhiteNoise::new(2.0 * s_i, h, seed, 5)?,
        ];
        let decimation = config.flicker_decimation();
        let hf = h * decimation as f64;
        let band = FlickerBand::new(FLICKER_BAND.0, FLICKER_BAND.1);
        let bias = (config.bias_instability > 0.0)
            .then(|| {
                FlickerNoise::from_bias_instability(config.bias_instability, band, hf, seed, 6)
            })
            .transpose()?;
        let phase = (config.nco_phase_noise > 0.0)
            .then(|| FlickerNoise::new(config.nco_phase_noise, band, hf, seed, 7))
            .transpose()?;
        let mut bank = NoiseBank {
            config,
            h,
            decimation,
            next_flicker: decimation,
            white,
            bias,
            phase,
            index: 0,
            pos: 0.0,
            phase_sin_cos: (0.0, 1.0),
        };
        bank.update_phase_trig();
        Ok(bank)
    }

    /// The configuration.
    pub fn config(&self) -> &NoiseConfig {
        &self.config
    }

    /// White-noise sample period (s).
    pub fn sample_period(&self) -> f64 {
        self.h
    }

    /// Move forward to sample `k` (drawing every sample in between): the reference
    /// [`next`](Self::next) is tested against.
    #[cfg(test)]
    pub fn advance_to(&mut self, k: u64) -> Result<(), GyroError> {
        if k < self.index {
            return Err(NoiseError::Rewind {
                current: self.index,
                requested: k,
            }
            .into());
        }
        if k == self.index {
            return Ok(());
        }
        for w in &mut self.white {
            w.advance_to(k)?;
        }
        if k < self.next_flicker {
            // Still within the current flicker sample.
            self.index = k;
            return Ok(());
        }
        let kf = k / self.decimation;
        self.next_flicker = (kf + 1) * self.decimation;
        if let Some(b) = &mut self.bias {
            b.advance_to(kf)?;
        }
        let moved = match &mut self.phase {
            Some(p) if p.index() != kf => {
                p.advance_to(kf)?;
                true
            }
            _ => false,
        };
        self.index = k;
        if moved {
            self.update_phase_trig();
        }
        Ok(())
    }

    fn update_phase_trig(&mut self) {
        self.phase_sin_cos = self
            .phase
            .as_ref()
            .map_or((0.0, 1.0), |p| p.value().sin_cos());
    }

    /// The values held on the current interval.
    pub fn held(&self) -> Held {
        let w = |i: usize| self.white[i].value();
        Held {
            force_z: [w(0), w(1), w(2), w(3)],
            current: [w(4), w(5)],
            bias: self.bias.as_ref().map_or(0.0, |f| f.value()),
            phase: self.phase.as_ref().map_or(0.0, |f| f.value()),
            phase_sin_cos: self.phase_sin_cos,
        }
    }

    /// Move to the next sample (the current interval is complete): what
    /// [`advance_to`](Self::advance_to)`(index + 1)` does, one draw of each source without
    /// its checks (the flicker sources when their next sample is due).
    pub fn next(&mut self) {
        for w in &mut self.white {
            w.next_sample();
        }
        self.index += 1;
        self.pos = 0.0;
        if self.index < self.next_flicker {
            return;
        }
        // The flicker sources are at sample `index / decimation − 1` (`next_flicker` is the
        // first white index of their next sample).
        self.next_flicker += self.decimation;
        if let Some(b) = &mut self.bias {
            b.next_sample();
        }
        if let Some(p) = &mut self.phase {
            p.next_sample();
            self.update_phase_trig();
        }
    }

    /// Every source's state words, in a fixed order.
    pub fn save(&self, out: &mut Vec<u64>) {
        out.push(self.index);
        out.push(self.pos.to_bits());
        for w in &self.white {
            w.save_state(out);
        }
        for f in [&self.bias, &self.phase].into_iter().flatten() {
            f.save_state(out);
        }
    }

    /// Words written by [`save`](Self::save).
    pub fn state_len(&self) -> usize {
        2 + self.white.iter().map(|w| w.state_len()).sum::<usize>()
            + [&self.bias, &self.phase]
                .into_iter()
                .flatten()
                .map(|f| f.state_len())
                .sum::<usize>()
    }

    /// Restore what [`save`](Self::save) wrote (on a bank of the same configuration).
    pub fn restore(&mut self, words: &[u64]) -> Result<(), GyroError> {
        if words.len() != self.state_len() {
            return Err(NoiseError::StateLength {
                expected: self.state_len(),
                got: words.len(),
            }
            .into());
        }
        let mut copy = self.clone();
        copy.index = words[0];
        copy.pos = f64::from_bits(words[1]);
        GyroError::check_range(
            "noise interval position",
            copy.pos,
            Range::closed_open(0.0, copy.h),
        )?;
        let mut at = 2;
        for w in &mut copy.white {
            let n = w.state_len();
            w.restore_state(&words[at..at + n])?;
            at += n;
        }
        for f in [&mut copy.bias, &mut copy.phase].into_iter().flatten() {
            let n = f.state_len();
            f.restore_state(&words[at..at + n])?;
            at += n;
        }
        let kf = copy.index / copy.decimation;
        copy.next_flicker = (kf + 1) * copy.decimation;
        let consistent = copy.white.iter().all(|w| w.index() == copy.index)
            && [&copy.bias, &copy.phase]
                .into_iter()
                .flatten()
                .all(|f| f.index() == kf);
        if !consistent {
            return Err(NoiseError::StateMismatch {
                what: "sample index of a source",
            }
            .into());
        }
        copy.update_phase_trig();
        *self = copy;
        Ok(())
    }
}

/// Scaling of the force deviates: `F = √(4 k_B T / h) L z` with `L Lᵀ = C` (2×2 Cholesky), so
/// each part of `F` has covariance `4 k_B T C / h` — the interval average of a process of
/// one-sided PSD matrix `8 k_B T C` (see the module docs). `None` if `C` is not positive
/// definite (no thermal noise model for a device that does not dissipate).
pub(crate) fn force_factor(c: &[[f64; 2]; 2], temperature: f64, h: f64) -> Option<[[f64; 2]; 2]> {
    let l00 = c[0][0].sqrt();
    if !(l00 > 0.0 && l00.is_finite()) {
        return None;
    }
    let l10 = 0.5 * (c[1][0] + c[0][1]) / l00;
    let d = c[1][1] - l10 * l10;
    if !(d > 0.0 && d.is_finite()) {
        return None;
    }
    let s = (4.0 * K_BOLTZMANN * temperature / h).sqrt();
    Some([[s * l00, 0.0], [s * l10, s * d.sqrt()]])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg_h(x: f64) -> f64 {
        x.to_degrees() * 3600.0
    }

    #[test]
    fn brownian_closed_form_is_the_papers_24_7() {
        // Default device: 3.15 MHz, Q 6300, A_g 0.876, Rm 1082, 90 mV, 300 K.
        let w = std::f64::consts::TAU * 3.15e6;
        let s = brownian_rate_psd(300.0, 1082.0, w, 6300.0, 0.876, 0.09);
        let ner = deg_h(s.sqrt());
        // 24.605 deg/h/√Hz from the numbers; the paper rounds to 24.7 (0.4 %).
        assert!((ner - 24.7).abs() / 24.7 < 0.005, "{ner}");
    }

    #[test]
    fn default_current_noise_gives_the_papers_arw() {
        let w = std::f64::consts::TAU * 3.15e6;
        let sb = brownian_rate_psd(300.0, 1082.0, w, 6300.0, 0.876, 0.09);
        // Scale factor of the default device (closed form, tested in `analysis`): 1.6192 nA/(deg/s).
        let sf = 1.6192e-9_f64.to_degrees();
        let si = current_noise_rate_psd(DEFAULT_SENSE_CURRENT_NOISE.powi(2), sf);
        // One-sided white rate PSD S ↔ ARW N = √(S/2); (deg/h)/√Hz → deg/√h is /60.
        let arw = deg_h(((sb + si) / 2.0).sqrt()) / 60.0;
        // The default is rounded to four digits: 0.86 within 0.1 %.
        assert!((arw - 0.86).abs() / 0.86 < 1e-3, "{arw}");
    }

    #[test]
    fn force_factor_reproduces_the_damping_matrix() {
        let c = [[3.0e-6, 0.4e-6], [0.4e-6, 2.0e-6]];
        let (t, h) = (300.0, 1e-4);
        let l = force_factor(&c, t, h).unwrap();
        let s2 = 4.0 * K_BOLTZMANN * t / h;
        for i in 0..2 {
            for j in 0..2 {
                let llt = l[i][0] * l[j][0] + l[i][1] * l[j][1];
                // Cholesky of a 2×2 SPD matrix: a few roundings.
                assert!((llt - s2 * c[i][j]).abs() <= 4.0 * f64::EPSILON * s2 * 3e-6);
            }
        }
        assert!(force_factor(&[[1.0, 2.0], [2.0, 1.0]], t, h).is_none());
        assert!(force_factor(&[[0.0, 0.0], [0.0, 1.0]], t, h).is_none());
    }

    #[test]
    fn bank_is_chunking_invariant_and_restores() {
        let cfg = NoiseConfig {
            enabled: true,
            seed: 42,
            ..NoiseConfig::default()
        };
        let mut a = NoiseBank::new(cfg).unwrap();
        let mut b = NoiseBank::new(cfg).unwrap();
        for k in 1..=100 {
            a.advance_to(k).unwrap();
        }
        b.advance_to(37).unwrap();
        let mut saved = Vec::new();
        b.save(&mut saved);
        assert_eq!(saved.len(), b.state_len());
        b.advance_to(100).unwrap();
        assert_eq!(a.held(), b.held());
        let mut c = NoiseBank::new(cfg).unwrap();
        c.restore(&saved).unwrap();
        c.advance_to(100).unwrap();
        assert_eq!(a.held(), c.held());
        assert!(a.advance_to(99).is_err());
        assert!(c.restore(&saved[1..]).is_err());
        // One sample at a time (`next`, crossing flicker samples every ten) is `advance_to`.
        let mut d = NoiseBank::new(cfg).unwrap();
        for _ in 0..100 {
            d.next();
        }
        assert_eq!(d, a);
        // The in-place copy (poles in use only) is a clone, from either side's pole count.
        let mut e = NoiseBank::new(NoiseConfig {
            bias_instability: 0.0,
            ..cfg
        })
        .unwrap();
        e.clone_from(&a);
        assert_eq!(e, a);
        assert_eq!(a.clone(), a);
        let other = NoiseBank::new(NoiseConfig { seed: 43, ..cfg }).unwrap();
        assert_ne!(other.held(), NoiseBank::new(cfg).unwrap().held());
    }

    #[test]
    fn bad_values_are_named() {
        for (name, cfg) in [
            (
                "sense_current_noise",
                NoiseConfig {
                    sense_current_noise: -1.0,
                    ..NoiseConfig::default()
                },
            ),
            (
                "noise_sample_rate",
                NoiseConfig {
                    sample_rate_hz: 10.0,
                    ..NoiseConfig::default()
                },
            ),
            (
                "seed",
                NoiseConfig {
                    seed: u64::MAX,
                    ..NoiseConfig::default()
                },
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
