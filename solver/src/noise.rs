//! # Seeded noise sources with exact discretization
//!
//! Three stationary (or stationary-increment) Gaussian sources that a simulation loop samples on a
//! fixed internal grid `t_k = k h`, each holding its value on `[k h, (k + 1) h)`:
//!
//! | source | continuous model | one-sided PSD | Allan deviation |
//! |---|---|---|---|
//! | [`WhiteNoise`] | white, interval-averaged | `S` (units²/Hz) | `sqrt(S / (2 τ))` |
//! | [`RandomWalk`] | `y = K W(t)`, `W` standard Brownian motion | `K² / (2 π² f²)` | `K sqrt(τ / 3)` |
//! | [`FlickerNoise`] | sum of Ornstein–Uhlenbeck processes | `h₋₁ / f` in `[f_lo, f_hi]` | `sqrt(2 ln 2 · h₋₁)` |
//!
//! All PSDs here are **one-sided** (`∫₀^∞ S(f) df` is the variance). IEEE Std 952 writes its
//! rate PSDs two-sided (`S_Ω = N²`, `B² / (2 π f)`, `K² / (4 π² f²)`); the one-sided values are twice
//! those. See [`crate::allan`] for the coefficient conventions (N, B, K).
//!
//! ## Discretizations (exact for every step `h`)
//! - **White.** The held value is the average of continuous white noise of one-sided PSD `S`
//!   (autocorrelation `(S/2) δ(t)`) over its interval, so it is Gaussian with variance
//!   `(1/h²) ∫∫ (S/2) δ(t − t') dt dt' = S / (2 h)`. Its integral over each interval (an angle
//!   increment, for a rate) has the continuous process's variance `S h / 2` exactly, so the Allan
//!   deviation at every `τ = m h` is exactly `sqrt(S / (2 τ))`; equivalently the held sequence has
//!   the flat one-sided PSD `S` over `[0, 1/(2h)]` (variance `S · 1/(2h)`).
//! - **Random walk.** `y = y₀ + K W(t)` (`Var[y(t + Δ) − y(t)] = K² Δ`), held, like the white
//!   source, as its exact average over each interval: the end point moves by `K sqrt(h) z₁` (exact
//!   Brownian increments) and the average is `start + K sqrt(h) (z₁/2 + z₂/sqrt(12))`, the joint
//!   Gaussian law of `(W(h), ∫₀ʰ W)`. An `m`-average of interval averages is the average over
//!   `τ = m h`, so the Allan variance is exactly the continuous `K² τ / 3` at every `m`.
//! - **Flicker.** `n` poles with log-spaced corner frequencies `f_i` from `f_lo` to `f_hi`
//!   (ratio `r = (f_hi/f_lo)^{1/(n−1)}`, `n = ceil(poles_per_decade · log10(f_hi/f_lo)) + 1`), each an
//!   OU process `dx = −x/τ_i dt + …` with `τ_i = 1/(2π f_i)` and variance `σ_i² = h₋₁ ln r`,
//!   updated exactly: `x ← a_i x + σ_i sqrt(1 − a_i²) z`, `a_i = exp(−h/τ_i)`. The output is `Σ x_i`,
//!   whose one-sided PSD is `Σ 4 σ_i² τ_i / (1 + (2π f τ_i)²)` ([`FlickerNoise::psd`]). Replacing the
//!   sum by an integral over `ln f_i` (each pole standing for `ln r` of it, so the integral runs
//!   over `[f_lo/√r, f_hi √r]`) gives `(h₋₁/f) · (2/π) [atan(f √r/f_lo) − atan(f/(f_hi √r))]`, times
//!   a ripple periodic in `log f`. At two poles per decade (the default) the computed PSD is `h₋₁/f`
//!   within 0.4 % in the band's interior and within 3.5 % from `10 f_lo` to `f_hi/10` (one pole per
//!   decade: ±3.5 % ripple). Below `f_lo` the PSD is flat, above `f_hi` it falls as `1/f²`. Since
//!   each OU update is exact, the grid samples are samples of the continuous process whatever `h`
//!   (their discrete-time spectrum is the continuous one aliased at `1/(2h)`).
//!   The initial state is drawn from the stationary distribution.
//!
//! ## Determinism and state
//! Each source owns a [`NoiseRng`]: a `rand_pcg` `Pcg64Mcg` whose 128-bit state is derived from
//! `(seed, stream)` by SplitMix64, plus a count of the 64-bit words drawn. Normal deviates come from
//! a 128-layer ziggurat ([`NoiseRng::standard_normal`]). Randomness is drawn **per internal sample**
//! (one sample per [`NoiseSource::next_sample`]), never per caller step, so any pattern of calls that
//! covers the same grid — `advance_to` in chunks of any size, or `value_at_time` on any
//! communication-step pattern — produces the same values bit for bit.
//!
//! The full state is a few `u64` words ([`NoiseSource::save_state`] / [`NoiseSource::restore_state`],
//! floats stored by `to_bits`): the generator is restored by re-seeding and jumping ahead by the
//! draw count (`Pcg64Mcg::advance`, O(log draws)), then the process state is copied. The words also
//! carry the source's parameters, and restoring onto a source built with other parameters is a
//! [`NoiseError::StateMismatch`]. Sampling never allocates.
//!
//! A source is piecewise constant on its grid: an ODE integrator that uses it as an input should
//! end its steps on grid points (or at least never step across one), so that each step sees one
//! held value and the integral of the input is exact.

use rand::RngCore;
use rand_pcg::Pcg64Mcg;
use std::f64::consts::{LN_10, PI};
use std::sync::OnceLock;

/// Why a noise source could not be built, advanced or restored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// A parameter that must be finite and strictly positive is not.
    #[error("noise parameter `{name}` = {value} must be finite and positive")]
    NotPositive { name: &'static str, value: f64 },
    /// A parameter that must be finite and non-negative is not.
    #[error("noise parameter `{name}` = {value} must be finite and non-negative")]
    Negative { name: &'static str, value: f64 },
    /// A parameter that must be finite is not.
    #[error("noise parameter `{name}` = {value} must be finite")]
    NonFinite { name: &'static str, value: f64 },
    /// The flicker band is empty.
    #[error("flicker band [{f_lo}, {f_hi}] Hz is empty: need 0 < f_lo < f_hi")]
    EmptyBand { f_lo: f64, f_hi: f64 },
    /// The flicker band needs more poles than a generator holds.
    #[error("the flicker band needs {needed} poles, more than the {max} a generator holds")]
    TooManyPoles { needed: usize, max: usize },
    /// A source can only move forward along its grid.
    #[error("cannot move a noise source back from sample {current} to sample {requested}")]
    Rewind { current: u64, requested: u64 },
    /// A time that maps to no sample index.
    #[error("time {t} s does not map to a sample index (sample period {h} s)")]
    InvalidTime { t: f64, h: f64 },
    /// A saved state has the wrong number of words.
    #[error("saved noise state has {got} words, expected {expected}")]
    StateLength { expected: usize, got: usize },
    /// A saved state belongs to another kind of source.
    #[error("saved noise state is tagged {got:#018x}, expected {expected:#018x} ({kind})")]
    StateKind {
        kind: &'static str,
        expected: u64,
        got: u64,
    },
    /// A saved state was made by a source with other parameters.
    #[error("saved noise state does not match this source: `{what}` differs")]
    StateMismatch { what: &'static str },
}

fn positive(name: &'static str, value: f64) -> Result<f64, NoiseError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(NoiseError::NotPositive { name, value })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<f64, NoiseError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(NoiseError::Negative { name, value })
    }
}

/// SplitMix64 finalizer (Steele, Lea & Flood 2014): a bijective 64-bit mix.
const fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 2^-53: the spacing of the 53-bit uniform grid.
const INV_2_53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// A seeded, restorable random generator: `Pcg64Mcg` plus the number of words drawn.
///
/// `(seed, stream)` picks the generator's 128-bit start state through SplitMix64, so different
/// streams of one seed are unrelated generators (use one stream per physical noise source).
/// Equality compares `(seed, stream, draws)`, which determines the generator state.
#[derive(Clone)]
pub struct NoiseRng {
    pcg: Pcg64Mcg,
    seed: u64,
    stream: u64,
    draws: u64,
}

impl std::fmt::Debug for NoiseRng {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NoiseRng")
            .field("seed", &self.seed)
            .field("stream", &self.stream)
            .field("draws", &self.draws)
            .finish()
    }
}

impl PartialEq for NoiseRng {
    fn eq(&self, other: &Self) -> bool {
        self.seed == other.seed && self.stream == other.stream && self.draws == other.draws
    }
}

impl NoiseRng {
    /// Words in [`NoiseRng::state`].
    pub const STATE_WORDS: usize = 3;

    /// The generator for `(seed, stream)`, before its first draw.
    pub fn new(seed: u64, stream: u64) -> Self {
        let lo = splitmix64(seed ^ splitmix64(stream));
        let hi = splitmix64(lo ^ 0xD1B5_4A32_D192_ED03);
        let state = (u128::from(hi) << 64) | u128::from(lo);
        Self {
            pcg: Pcg64Mcg::new(state),
            seed,
            stream,
            draws: 0,
        }
    }

    /// The seed this generator was built from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The stream this generator was built from.
    pub fn stream(&self) -> u64 {
        self.stream
    }

    /// Number of 64-bit words drawn so far.
    pub fn draws(&self) -> u64 {
        self.draws
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        // 2^64 draws would take millennia at 10^8 draws per second; wrapping is unreachable.
        self.draws = self.draws.wrapping_add(1);
        self.pcg.next_u64()
    }

    /// A uniform deviate on the 53-bit grid of `[0, 1)`.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * INV_2_53
    }

    /// A uniform deviate on `(0, 1]` (safe to take the logarithm of).
    #[inline]
    fn uniform_open_below(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * INV_2_53
    }

    /// A standard normal deviate: the Marsaglia–Tsang ziggurat with 128 layers (Doornik's
    /// variant, one 64-bit word per try: 7 bits pick the layer, 53 bits the abscissa) and
    /// Marsaglia's exact tail beyond `r = 3.4426`. About 99 % of calls take one word.
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        let z = ziggurat();
        loop {
            let bits = self.next_u64();
            let i = (bits & 0x7f) as usize;
            let u = 2.0 * ((bits >> 11) as f64 * INV_2_53) - 1.0;
            let x = u * z.x[i];
            if u.abs() < z.ratio[i] {
                return x;
            }
            if i == 0 {
                return self.normal_tail(u < 0.0);
            }
            // Wedge of layer i: uniform height between f(x_i) and f(x_{i+1}), accepted under f(x).
            let y = z.f[i] + self.uniform() * (z.f[i + 1] - z.f[i]);
            if y < (-0.5 * x * x).exp() {
                return x;
            }
        }
    }

    /// Marsaglia (1964): exact sampling of the normal tail `|x| > r`.
    fn normal_tail(&mut self, negative: bool) -> f64 {
        loop {
            let a = -self.uniform_open_below().ln() / ZIGGURAT_R;
            let b = -self.uniform_open_below().ln();
            if 2.0 * b > a * a {
                let x = ZIGGURAT_R + a;
                return if negative { -x } else { x };
            }
        }
    }

    /// The state as `[seed, stream, draws]`.
    pub fn state(&self) -> [u64; Self::STATE_WORDS] {
        [self.seed, self.stream, self.draws]
    }

    /// The generator in the given state: re-seeded, then advanced by `draws` words in
    /// O(log draws) (`Pcg64Mcg::advance`).
    pub fn from_state(state: [u64; Self::STATE_WORDS]) -> Self {
        let [seed, stream, draws] = state;
        let mut rng = Self::new(seed, stream);
        rng.pcg.advance(u128::from(draws));
        rng.draws = draws;
        rng
    }
}

/// Ziggurat constants for 128 layers (Marsaglia & Tsang 2000): the base-strip edge `r` and the
/// common layer area `v` of the unnormalized density `f(x) = exp(−x²/2)`.
const ZIGGURAT_R: f64 = 3.442_619_855_899;
const ZIGGURAT_V: f64 = 9.912_563_035_262_17e-3;
const ZIGGURAT_LAYERS: usize = 128;

/// Layer edges `x[i]` (decreasing, `x[0] = v / f(r)`, `x[1] = r`, `x[128] = 0`), `f[i] = f(x[i])`
/// and `ratio[i] = x[i+1] / x[i]` (the fully-inside fraction of layer `i`).
struct Ziggurat {
    x: [f64; ZIGGURAT_LAYERS + 1],
    f: [f64; ZIGGURAT_LAYERS + 1],
    ratio: [f64; ZIGGURAT_LAYERS],
}

fn ziggurat() -> &'static Ziggurat {
    static TABLE: OnceLock<Ziggurat> = OnceLock::new();
    TABLE.get_or_init(|| {
        let density = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0; ZIGGURAT_LAYERS + 1];
        x[0] = ZIGGURAT_V / density(ZIGGURAT_R);
        x[1] = ZIGGURAT_R;
        for i in 2..ZIGGURAT_LAYERS {
            // Layer i−1 spans heights f(x[i−1]) .. f(x[i]) with area v = x[i−1] (f(x[i]) − f(x[i−1])).
            x[i] = (-2.0 * (ZIGGURAT_V / x[i - 1] + density(x[i - 1])).ln()).sqrt();
        }
        x[ZIGGURAT_LAYERS] = 0.0;
        let mut f = [0.0; ZIGGURAT_LAYERS + 1];
        for i in 0..=ZIGGURAT_LAYERS {
            f[i] = density(x[i]);
        }
        let mut ratio = [0.0; ZIGGURAT_LAYERS];
        for i in 0..ZIGGURAT_LAYERS {
            ratio[i] = x[i + 1] / x[i];
        }
        Ziggurat { x, f, ratio }
    })
}

/// The sample index whose interval `[k h, (k+1) h)` contains `t`.
///
/// A time within a relative `1e-9` of a grid point counts as that grid point, so a time
/// accumulated by adding communication steps (`0.1 + 0.2 ≠ 0.3`) lands on the same sample
/// whatever the step pattern.
pub fn sample_index(t: f64, h: f64) -> Result<u64, NoiseError> {
    let invalid = NoiseError::InvalidTime { t, h };
    if !(h.is_finite() && h > 0.0 && t.is_finite() && t >= 0.0) {
        return Err(invalid);
    }
    let q = t / h;
    // 2^63: far beyond any reachable sample count, and exactly representable.
    if q >= 2f64.powi(63) {
        return Err(invalid);
    }
    let nearest = q.round();
    let k = if (q - nearest).abs() <= 1e-9 * nearest.max(1.0) {
        nearest
    } else {
        q.floor()
    };
    Ok(k as u64)
}

/// A noise source sampled on the fixed grid `t_k = k h`, holding `value()` on `[k h, (k+1) h)`.
pub trait NoiseSource {
    /// The internal sample period `h` (s).
    fn sample_period(&self) -> f64;
    /// The index `k` of the current sample.
    fn index(&self) -> u64;
    /// The current (held) value.
    fn value(&self) -> f64;
    /// Move to sample `k + 1` and return its value. Never allocates.
    fn next_sample(&mut self) -> f64;
    /// Words written by [`NoiseSource::save_state`].
    fn state_len(&self) -> usize;
    /// Append the full state (RNG, process, parameters) to `out`.
    fn save_state(&self, out: &mut Vec<u64>);
    /// Restore a state written by `save_state` on a source with the same parameters.
    fn restore_state(&mut self, words: &[u64]) -> Result<(), NoiseError>;

    /// Move forward to sample `index` (drawing every sample in between, so the cost is linear in
    /// the distance) and return its value.
    fn advance_to(&mut self, index: u64) -> Result<f64, NoiseError> {
        let current = self.index();
        if index < current {
            return Err(NoiseError::Rewind {
                current,
                requested: index,
            });
        }
        for _ in current..index {
            self.next_sample();
        }
        Ok(self.value())
    }

    /// The value held at time `t` ([`sample_index`]), moving forward as needed.
    fn value_at_time(&mut self, t: f64) -> Result<f64, NoiseError> {
        let k = sample_index(t, self.sample_period())?;
        self.advance_to(k)
    }

    /// The state as a new vector.
    fn state_words(&self) -> Vec<u64> {
        let mut out = Vec::with_capacity(self.state_len());
        self.save_state(&mut out);
        out
    }
}

/// Header shared by every saved state: `[tag, seed, stream, draws, index, value]`.
const HEADER_WORDS: usize = 2 + NoiseRng::STATE_WORDS + 1;

fn write_header(out: &mut Vec<u64>, tag: u64, rng: &NoiseRng, index: u64, value: f64) {
    out.push(tag);
    out.extend_from_slice(&rng.state());
    out.push(index);
    out.push(value.to_bits());
}

/// Check the tag, length and parameter words; return `(rng, index, value)`.
fn read_header(
    words: &[u64],
    kind: &'static str,
    tag: u64,
    expected_len: usize,
    params: &[(&'static str, u64)],
) -> Result<(NoiseRng, u64, f64), NoiseError> {
    if words.len() != expected_len {
        return Err(NoiseError::StateLength {
            expected: expected_len,
            got: words.len(),
        });
    }
    if words[0] != tag {
        return Err(NoiseError::StateKind {
            kind,
            expected: tag,
            got: words[0],
        });
    }
    for (i, &(what, bits)) in params.iter().enumerate() {
        if words[HEADER_WORDS + i] != bits {
            return Err(NoiseError::StateMismatch { what });
        }
    }
    let rng = NoiseRng::from_state([words[1], words[2], words[3]]);
    Ok((rng, words[4], f64::from_bits(words[5])))
}

/// White Gaussian noise of one-sided PSD `S`, held over each sample interval (variance `S/(2h)`).
#[derive(Debug, Clone, PartialEq)]
pub struct WhiteNoise {
    rng: NoiseRng,
    psd: f64,
    h: f64,
    sigma: f64,
    index: u64,
    value: f64,
}

impl WhiteNoise {
    const TAG: u64 = u64::from_be_bytes(*b"EGwhite1");
    const PARAMS: usize = 2;

    /// White noise of one-sided PSD `psd` (units²/Hz, ≥ 0) sampled every `h` seconds, with sample
    /// 0 already drawn.
    pub fn new(psd: f64, h: f64, seed: u64, stream: u64) -> Result<Self, NoiseError> {
        let psd = non_negative("psd", psd)?;
        let h = positive("sample_period", h)?;
        let sigma = (psd / (2.0 * h)).sqrt();
        let mut rng = NoiseRng::new(seed, stream);
        let value = sigma * rng.standard_normal();
        Ok(Self {
            rng,
            psd,
            h,
            sigma,
            index: 0,
            value,
        })
    }

    /// The one-sided PSD `S` (units²/Hz).
    pub fn psd(&self) -> f64 {
        self.psd
    }

    /// Standard deviation of one held sample, `sqrt(S / (2h))`.
    pub fn sample_std(&self) -> f64 {
        self.sigma
    }

    /// The generator.
    pub fn rng(&self) -> &NoiseRng {
        &self.rng
    }

    /// Exact Allan variance of the held sequence at `τ = m h`: `S / (2 m h)`.
    pub fn expected_allan_variance(&self, m: u64) -> f64 {
        self.psd / (2.0 * m as f64 * self.h)
    }

    fn params(&self) -> [(&'static str, u64); Self::PARAMS] {
        [
            ("psd", self.psd.to_bits()),
            ("sample_period", self.h.to_bits()),
        ]
    }
}

impl NoiseSource for WhiteNoise {
    fn sample_period(&self) -> f64 {
        self.h
    }
    fn index(&self) -> u64 {
        self.index
    }
    fn value(&self) -> f64 {
        self.value
    }
    #[inline]
    fn next_sample(&mut self) -> f64 {
        self.index += 1;
        self.value = self.sigma * self.rng.standard_normal();
        self.value
    }
    fn state_len(&self) -> usize {
        HEADER_WORDS + Self::PARAMS
    }
    fn save_state(&self, out: &mut Vec<u64>) {
        write_header(out, Self::TAG, &self.rng, self.index, self.value);
        out.extend(self.params().iter().map(|p| p.1));
    }
    fn restore_state(&mut self, words: &[u64]) -> Result<(), NoiseError> {
        let (rng, index, value) = read_header(
            words,
            "white noise",
            Self::TAG,
            self.state_len(),
            &self.params(),
        )?;
        self.rng = rng;
        self.index = index;
        self.value = value;
        Ok(())
    }
}

/// A random walk `y = y₀ + K W(t)`, held as its exact average over each sample interval.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomWalk {
    rng: NoiseRng,
    k: f64,
    h: f64,
    step_std: f64,
    /// `y((k + 1) h)`, the walk at the end of the current interval.
    end: f64,
    index: u64,
    value: f64,
}

impl RandomWalk {
    const TAG: u64 = u64::from_be_bytes(*b"EGrwalk2");
    const PARAMS: usize = 2;
    /// `1/sqrt(12)`: the part of an interval average independent of the end-point increment.
    const AVERAGE_RESIDUAL: f64 = 0.288_675_134_594_812_9;

    /// A random walk with coefficient `k` (units/√s: `Var[y(t+Δ) − y(t)] = k² Δ`; one-sided PSD
    /// `k² / (2 π² f²)`) starting at `y(0) = initial`, sampled every `h` seconds, with sample 0
    /// drawn.
    pub fn new(k: f64, h: f64, initial: f64, seed: u64, stream: u64) -> Result<Self, NoiseError> {
        let k = non_negative("rate_random_walk", k)?;
        let h = positive("sample_period", h)?;
        if !initial.is_finite() {
            return Err(NoiseError::NonFinite {
                name: "initial",
                value: initial,
            });
        }
        let mut walk = Self {
            rng: NoiseRng::new(seed, stream),
            k,
            h,
            step_std: k * h.sqrt(),
            end: initial,
            index: 0,
            value: initial,
        };
        walk.draw_interval();
        Ok(walk)
    }

    /// Draw the interval that starts at `self.end`: with `s = K sqrt(h)`, the end-point increment
    /// is `s z₁` and the interval average exceeds the start by `s (z₁/2 + z₂/sqrt(12))` (the
    /// Brownian bridge integral: `Var = h³/3`, `Cov(ΔW, ∫ W) = h²/2`).
    #[inline]
    fn draw_interval(&mut self) {
        let z1 = self.rng.standard_normal();
        let z2 = self.rng.standard_normal();
        let start = self.end;
        self.value = start + self.step_std * (0.5 * z1 + Self::AVERAGE_RESIDUAL * z2);
        self.end = start + self.step_std * z1;
    }

    /// The coefficient `K` (units/√s).
    pub fn coefficient(&self) -> f64 {
        self.k
    }

    /// The walk at the end of the current interval, `y((k + 1) h)`.
    pub fn end_value(&self) -> f64 {
        self.end
    }

    /// The generator.
    pub fn rng(&self) -> &NoiseRng {
        &self.rng
    }

    /// Exact Allan variance of the interval averages at `τ = m h`: `K² τ / 3`, the continuous
    /// process's value (an `m`-average of interval averages is the average over `τ`).
    pub fn expected_allan_variance(&self, m: u64) -> f64 {
        self.k * self.k * m as f64 * self.h / 3.0
    }

    fn params(&self) -> [(&'static str, u64); Self::PARAMS] {
        [
            ("rate_random_walk", self.k.to_bits()),
            ("sample_period", self.h.to_bits()),
        ]
    }
}

impl NoiseSource for RandomWalk {
    fn sample_period(&self) -> f64 {
        self.h
    }
    fn index(&self) -> u64 {
        self.index
    }
    fn value(&self) -> f64 {
        self.value
    }
    #[inline]
    fn next_sample(&mut self) -> f64 {
        self.index += 1;
        self.draw_interval();
        self.value
    }
    fn state_len(&self) -> usize {
        HEADER_WORDS + Self::PARAMS + 1
    }
    fn save_state(&self, out: &mut Vec<u64>) {
        write_header(out, Self::TAG, &self.rng, self.index, self.value);
        out.extend(self.params().iter().map(|p| p.1));
        out.push(self.end.to_bits());
    }
    fn restore_state(&mut self, words: &[u64]) -> Result<(), NoiseError> {
        let (rng, index, value) = read_header(
            words,
            "random walk",
            Self::TAG,
            self.state_len(),
            &self.params(),
        )?;
        self.end = f64::from_bits(words[HEADER_WORDS + Self::PARAMS]);
        self.rng = rng;
        self.index = index;
        self.value = value;
        Ok(())
    }
}

/// Most poles a [`FlickerNoise`] holds (13 decades at 3 poles per decade).
pub const MAX_FLICKER_POLES: usize = 40;

/// The band of a [`FlickerNoise`] and its pole density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlickerBand {
    /// Lowest corner frequency (Hz); below it the PSD is flat.
    pub f_lo: f64,
    /// Highest corner frequency (Hz); above it the PSD falls as `1/f²`.
    pub f_hi: f64,
    /// Poles per decade (2 keeps the ripple within 0.4 % of the PSD; 1 gives ±3.5 %).
    pub poles_per_decade: f64,
}

impl FlickerBand {
    /// The band `[f_lo, f_hi]` at two poles per decade.
    pub fn new(f_lo: f64, f_hi: f64) -> Self {
        Self {
            f_lo,
            f_hi,
            poles_per_decade: 2.0,
        }
    }
}

/// Flicker (1/f) noise of one-sided PSD `h₋₁ / f` over a band, as a sum of exactly discretized
/// Ornstein–Uhlenbeck processes (see the module docs).
#[derive(Debug, PartialEq)]
pub struct FlickerNoise {
    rng: NoiseRng,
    h_m1: f64,
    band: FlickerBand,
    h: f64,
    poles: usize,
    /// Corner frequencies `f_i` (Hz).
    corner: [f64; MAX_FLICKER_POLES],
    /// Per-step decay `a_i = exp(−2π f_i h)`.
    decay: [f64; MAX_FLICKER_POLES],
    /// Innovation standard deviation `σ_i sqrt(1 − a_i²)`.
    drive: [f64; MAX_FLICKER_POLES],
    /// Pole variance `σ_i² = h₋₁ ln r`.
    pole_variance: f64,
    state: [f64; MAX_FLICKER_POLES],
    index: u64,
    value: f64,
}

impl Clone for FlickerNoise {
    fn clone(&self) -> Self {
        let mut c = FlickerNoise {
            rng: self.rng.clone(),
            corner: [0.0; MAX_FLICKER_POLES],
            decay: [0.0; MAX_FLICKER_POLES],
            drive: [0.0; MAX_FLICKER_POLES],
            state: [0.0; MAX_FLICKER_POLES],
            ..*self
        };
        c.copy_poles(self, self.poles);
        c
    }

    /// Copies only the poles in use (the arrays are zero beyond them): a source refreshed in
    /// place every step (a roll-back copy) moves its 17 poles, not all
    /// [`MAX_FLICKER_POLES`].
    fn clone_from(&mut self, source: &Self) {
        let n = self.poles.max(source.poles);
        self.rng.clone_from(&source.rng);
        self.h_m1 = source.h_m1;
        self.band = source.band;
        self.h = source.h;
        self.poles = source.poles;
        self.pole_variance = source.pole_variance;
        self.index = source.index;
        self.value = source.value;
        self.copy_poles(source, n);
    }
}

impl FlickerNoise {
    const TAG: u64 = u64::from_be_bytes(*b"EGflick1");

    /// The first `n` entries of every per-pole array from `source`.
    fn copy_poles(&mut self, source: &Self, n: usize) {
        self.corner[..n].copy_from_slice(&source.corner[..n]);
        self.decay[..n].copy_from_slice(&source.decay[..n]);
        self.drive[..n].copy_from_slice(&source.drive[..n]);
        self.state[..n].copy_from_slice(&source.state[..n]);
    }

    const PARAMS: usize = 5;

    /// Flicker noise of one-sided PSD `h_m1 / f` (units², ≥ 0) over `band`, sampled every `h`
    /// seconds, with sample 0 drawn from the stationary distribution.
    pub fn new(
        h_m1: f64,
        band: FlickerBand,
        h: f64,
        seed: u64,
        stream: u64,
    ) -> Result<Self, NoiseError> {
        let h_m1 = non_negative("flicker_coefficient", h_m1)?;
        let h = positive("sample_period", h)?;
        let f_lo = positive("f_lo", band.f_lo)?;
        let f_hi = positive("f_hi", band.f_hi)?;
        let density = positive("poles_per_decade", band.poles_per_decade)?;
        if f_hi <= f_lo {
            return Err(NoiseError::EmptyBand { f_lo, f_hi });
        }
        let decades = (f_hi / f_lo).log10();
        let needed = (density * decades).ceil() + 1.0;
        if needed > MAX_FLICKER_POLES as f64 {
            return Err(NoiseError::TooManyPoles {
                needed: needed.min(usize::MAX as f64) as usize,
                max: MAX_FLICKER_POLES,
            });
        }
        let poles = (needed as usize).max(2);
        let ln_ratio = decades * LN_10 / (poles - 1) as f64;
        let pole_variance = h_m1 * ln_ratio;
        let sigma = pole_variance.sqrt();
        let mut corner = [0.0; MAX_FLICKER_POLES];
        let mut decay = [0.0; MAX_FLICKER_POLES];
        let mut drive = [0.0; MAX_FLICKER_POLES];
        for i in 0..poles {
            let f = f_lo * (ln_ratio * i as f64).exp();
            let rate = 2.0 * PI * f * h;
            corner[i] = f;
            decay[i] = (-rate).exp();
            // 1 − a² = −expm1(−2 rate): accurate for the slow poles where a ≈ 1.
            drive[i] = sigma * (-(-2.0 * rate).exp_m1()).sqrt();
        }
        let mut rng = NoiseRng::new(seed, stream);
        let mut state = [0.0; MAX_FLICKER_POLES];
        let mut value = 0.0;
        for x in state.iter_mut().take(poles) {
            *x = sigma * rng.standard_normal();
            value += *x;
        }
        Ok(Self {
            rng,
            h_m1,
            band,
            h,
            poles,
            corner,
            decay,
            drive,
            pole_variance,
            state,
            index: 0,
            value,
        })
    }

    /// Flicker noise for an IEEE 952 bias instability `b` (units): `h₋₁ = b² / π`, so that the Allan
    /// floor `sqrt(2 ln 2 · h₋₁)` is `0.664 b` ([`crate::allan::flicker_coefficient_from_bias_instability`]).
    pub fn from_bias_instability(
        b: f64,
        band: FlickerBand,
        h: f64,
        seed: u64,
        stream: u64,
    ) -> Result<Self, NoiseError> {
        let b = non_negative("bias_instability", b)?;
        Self::new(
            crate::allan::flicker_coefficient_from_bias_instability(b),
            band,
            h,
            seed,
            stream,
        )
    }

    /// The flicker coefficient `h₋₁` (one-sided PSD `h₋₁ / f`, units²).
    pub fn coefficient(&self) -> f64 {
        self.h_m1
    }

    /// The band.
    pub fn band(&self) -> FlickerBand {
        self.band
    }

    /// The corner frequencies `f_i` (Hz).
    pub fn corner_frequencies(&self) -> &[f64] {
        &self.corner[..self.poles]
    }

    /// The generator.
    pub fn rng(&self) -> &NoiseRng {
        &self.rng
    }

    /// The continuous process's one-sided PSD at `f` (Hz): `Σ 4 σ_i² τ_i / (1 + (2π f τ_i)²)`.
    pub fn psd(&self, f: f64) -> f64 {
        self.corner_frequencies()
            .iter()
            .map(|&fc| {
                let tau = 1.0 / (2.0 * PI * fc);
                let w = 2.0 * PI * f * tau;
                4.0 * self.pole_variance * tau / (1.0 + w * w)
            })
            .sum()
    }

    /// Exact Allan variance of the held grid samples at `τ = m h` (sum over the poles of the
    /// AR(1) result; O(m) per pole).
    ///
    /// With `ρ(l)` the autocorrelation of the Allan filter (`−1/m` on `m` samples, then `+1/m`):
    /// `ρ(l) = (2m − 3l)/m²` for `0 ≤ l ≤ m`, `−(2m − l)/m²` for `m ≤ l ≤ 2m`, and since
    /// `Σ ρ = 0`, `σ² = ½ Σ_l ρ(l) (R(l) − R(0)) = Σ_{l ≥ 1} ρ(l) σ_i² (a_i^l − 1)`, evaluated with
    /// `expm1` so the slow poles do not cancel.
    pub fn expected_allan_variance(&self, m: u64) -> f64 {
        let mf = m as f64;
        let mut total = 0.0;
        for &fc in self.corner_frequencies() {
            let ln_a = -2.0 * PI * fc * self.h;
            let mut sum = 0.0;
            for l in 1..2 * m {
                let lf = l as f64;
                let rho = if l <= m {
                    2.0 * mf - 3.0 * lf
                } else {
                    -(2.0 * mf - lf)
                };
                sum += rho * (lf * ln_a).exp_m1();
            }
            total += self.pole_variance * sum / (mf * mf);
        }
        total
    }

    fn params(&self) -> [(&'static str, u64); Self::PARAMS] {
        [
            ("flicker_coefficient", self.h_m1.to_bits()),
            ("f_lo", self.band.f_lo.to_bits()),
            ("f_hi", self.band.f_hi.to_bits()),
            ("poles_per_decade", self.band.poles_per_decade.to_bits()),
            ("sample_period", self.h.to_bits()),
        ]
    }
}

impl NoiseSource for FlickerNoise {
    fn sample_period(&self) -> f64 {
        self.h
    }
    fn index(&self) -> u64 {
        self.index
    }
    fn value(&self) -> f64 {
        self.value
    }
    #[inline]
    fn next_sample(&mut self) -> f64 {
        self.index += 1;
        let mut sum = 0.0;
        for i in 0..self.poles {
            let x = self.decay[i] * self.state[i] + self.drive[i] * self.rng.standard_normal();
            self.state[i] = x;
            sum += x;
        }
        self.value = sum;
        sum
    }
    fn state_len(&self) -> usize {
        HEADER_WORDS + Self::PARAMS + self.poles
    }
    fn save_state(&self, out: &mut Vec<u64>) {
        write_header(out, Self::TAG, &self.rng, self.index, self.value);
        out.extend(self.params().iter().map(|p| p.1));
        out.extend(self.state[..self.poles].iter().map(|x| x.to_bits()));
    }
    fn restore_state(&mut self, words: &[u64]) -> Result<(), NoiseError> {
        let (rng, index, value) = read_header(
            words,
            "flicker noise",
            Self::TAG,
            self.state_len(),
            &self.params(),
        )?;
        let start = HEADER_WORDS + Self::PARAMS;
        for (x, &w) in self.state[..self.poles].iter_mut().zip(&words[start..]) {
            *x = f64::from_bits(w);
        }
        self.rng = rng;
        self.index = index;
        self.value = value;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ziggurat_layers_close_at_the_top() {
        // The recursion must end with the top layer reaching f(0) = 1 with area v:
        // x[127] (1 − f(x[127])) = v. The 126-step recursion amplifies the rounding of the
        // published 13-digit r to ~1e-9 relative; a probability-mass error of that size is far
        // below anything a test of the deviates could see.
        let z = ziggurat();
        let top = z.x[127] * (1.0 - z.f[127]);
        assert!(
            (top - ZIGGURAT_V).abs() < 1e-8 * ZIGGURAT_V,
            "top area {top}"
        );
        // Base strip: the rectangle [0, r] × [0, f(r)] plus the tail ∫_r^∞ f must also be v.
        // Composite Simpson on [r, r + 10] (the rest is below e^-50): error bound
        // dx⁴ · 10 · max|f⁗| / 180 ≈ 3.9e-11 · 10 · 0.19 / 180 = 4e-13, i.e. 4e-11 of v.
        let n = 4000;
        let dx = 10.0 / n as f64;
        let f = |x: f64| (-0.5 * x * x).exp();
        let mut tail = f(ZIGGURAT_R) + f(ZIGGURAT_R + 10.0);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            tail += w * f(ZIGGURAT_R + i as f64 * dx);
        }
        tail *= dx / 3.0;
        let base = ZIGGURAT_R * z.f[1] + tail;
        assert!(
            (base - ZIGGURAT_V).abs() < 5e-11 * ZIGGURAT_V,
            "base area {base}"
        );
    }

    /// The in-place copy moves only the poles in use and is a clone whichever side has more.
    #[test]
    fn flicker_clone_from_is_a_clone() {
        let wide = FlickerNoise::new(1e-3, FlickerBand::new(1e-6, 100.0), 1e-3, 5, 1).unwrap();
        let narrow = FlickerNoise::new(2e-3, FlickerBand::new(1.0, 100.0), 1e-3, 6, 2).unwrap();
        assert!(wide.poles > narrow.poles);
        for (a, b) in [(&wide, &narrow), (&narrow, &wide)] {
            let mut c = a.clone();
            assert_eq!(&c, a);
            c.next_sample();
            c.clone_from(b);
            assert_eq!(&c, b);
            assert_eq!(c.state, b.state);
            assert_eq!(c.next_sample().to_bits(), b.clone().next_sample().to_bits());
        }
    }

    #[test]
    fn advance_matches_sequential_draws() {
        let mut a = NoiseRng::new(7, 3);
        for _ in 0..1000 {
            a.next_u64();
        }
        let mut b = NoiseRng::from_state(a.state());
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn sample_index_snaps_accumulated_times() {
        let mut t = 0.0;
        for _ in 0..3 {
            t += 0.1;
        }
        // 0.1 + 0.1 + 0.1 = 0.30000000000000004 and 0.3 / 0.1 = 2.9999999999999996.
        assert_eq!(sample_index(t, 0.1), Ok(3));
        assert_eq!(sample_index(0.3, 0.1), Ok(3));
        assert_eq!(sample_index(0.35, 0.1), Ok(3));
        assert!(sample_index(-1.0, 0.1).is_err());
        assert!(sample_index(f64::NAN, 0.1).is_err());
        assert!(sample_index(1e300, 0.1).is_err());
    }
}
