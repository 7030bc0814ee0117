//! Zero-rate noise runs of the closed loop and their Allan-deviation reads: how the report
//! and the population studies turn a noisy [`Gyro`] into an angle random walk and a bias
//! instability.
//!
//! **Sampling.** The gyro is stepped at [`STEP`] = 0.1 ms and each sample of the rate series
//! is the mean of [`BLOCK`] = 10 outputs, so the series is sampled every [`TAU0`] = 1 ms.
//! Point samples every 1 ms would alias the 1 kHz output filter's band into low frequencies
//! (the sense-current part of the ADEV comes out about √2 too high); the block mean is a
//! low-pass with its first zero at 1 kHz, so the series has the rate's PSD below a few
//! hundred Hz, which is all the reads use (τ ≥ [`TAU_MIN_READ`]).
//!
//! **Reads.** The overlapping Allan deviation at about four averaging factors per octave
//! ([`factors`]); ARW and bias instability are the coefficients `N`, `B` of the three-term
//! fit `σ²(τ) = N²/τ + (0.6643 B)² + K²τ/3` over τ ≥ [`TAU_MIN_READ`]
//! ([`AllanDeviation::fit_noise_model`], points with edf ≥ 10).

use crate::closed_loop::Gyro;
use crate::error::GyroError;
use solver::allan::{self, AllanDeviation, AllanError, AllanOptions, NoiseFit, ReadOptions};

/// Integration (communication) step of a noisy run (s).
pub const STEP: f64 = 1e-4;
/// Outputs averaged into one sample of the rate series.
pub const BLOCK: usize = 10;
/// Sample interval of the rate series (s).
pub const TAU0: f64 = STEP * BLOCK as f64;

/// Shortest τ used by the ARW and noise-model reads (s). The sense mode's envelope pole
/// (`τ_c = 2Q/ω₀` = 0.64 ms) and the 1 kHz output filter pull σ below `N/√τ` by a relative
/// `≈ 1.5 τ_c/τ`: 0.4 % at 0.25 s, well inside the 5 % Brownian tolerance, and above it
/// nothing but the noise terms shapes the curve.
pub const TAU_MIN_READ: f64 = 0.25;

/// Step `gyro` for `duration` seconds at [`STEP`] with its inputs held and return the rate
/// estimate averaged over blocks of [`BLOCK`] outputs, one sample per [`TAU0`] (rad/s).
/// `progress` is called with the whole simulated seconds done, once per second.
pub fn rate_series(
    gyro: &mut Gyro,
    duration: f64,
    mut progress: impl FnMut(u64),
) -> Result<Vec<f64>, GyroError> {
    let n = (duration / TAU0).round() as usize;
    let per_second = (1.0 / TAU0).round() as usize;
    let mut rate = Vec::with_capacity(n);
    for k in 0..n {
        let mut acc = 0.0;
        for _ in 0..BLOCK {
            gyro.advance(STEP)?;
            acc += gyro.outputs().rate_estimate;
        }
        rate.push(acc / BLOCK as f64);
        if (k + 1) % per_second == 0 {
            progress(((k + 1) / per_second) as u64);
        }
    }
    Ok(rate)
}

/// Averaging factors about four per octave from 1 to `samples/2`.
pub fn factors(samples: usize) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    let mut x = 1.0f64;
    while (x.round() as usize) <= samples / 2 {
        let m = x.round() as usize;
        if out.last() != Some(&m) {
            out.push(m);
        }
        x *= 2f64.powf(0.25);
    }
    out
}

/// Overlapping ADEV of a rate series sampled every [`TAU0`], at [`factors`].
pub fn adev(rate: &[f64]) -> Result<AllanDeviation, AllanError> {
    allan::overlapping_adev(rate, TAU0, &factors(rate.len()), &AllanOptions::default())
}

/// The curve without its points below `tau_min`.
pub fn from_tau(ad: &AllanDeviation, tau_min: f64) -> AllanDeviation {
    AllanDeviation {
        points: ad
            .points
            .iter()
            .filter(|p| p.tau >= tau_min * (1.0 - 1e-9))
            .copied()
            .collect(),
        ..ad.clone()
    }
}

/// The three-term noise model fitted to `ad` over τ ≥ [`TAU_MIN_READ`]: its `arw` (rad/√s)
/// and `bias_instability` (rad/s) are the headline reads.
pub fn fit(ad: &AllanDeviation) -> Result<NoiseFit, AllanError> {
    from_tau(ad, TAU_MIN_READ).fit_noise_model(ReadOptions::default().line_min_edf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_are_increasing_and_bounded() {
        let f = factors(1000);
        assert_eq!(f[0], 1);
        assert!(f.windows(2).all(|w| w[1] > w[0]));
        assert!(*f.last().unwrap_or(&0) <= 500);
        // About four per octave once rounding no longer merges them.
        let big = factors(1 << 20);
        assert!(big.len() > 70 && big.len() < 82, "{}", big.len());
    }

    #[test]
    fn white_rate_reads_its_arw() {
        // White rate noise of standard deviation s at interval TAU0: N = s √TAU0.
        use rand::SeedableRng;
        use rand_pcg::Pcg64;
        let mut rng = Pcg64::seed_from_u64(9);
        let normal = rand::distr::StandardUniform;
        let s = 1e-3;
        let rate: Vec<f64> = (0..200_000)
            .map(|_| {
                // Box–Muller from two uniforms in (0, 1].
                let u1: f64 = 1.0 - rand::Rng::sample::<f64, _>(&mut rng, normal);
                let u2: f64 = rand::Rng::sample::<f64, _>(&mut rng, normal);
                s * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect();
        let fit = fit(&adev(&rate).unwrap()).unwrap();
        let n = s * TAU0.sqrt();
        // Within four of the fit's nominal standard uncertainties.
        let tol = 4.0 * fit.rel_std[0];
        assert!(tol < 0.1, "{tol}");
        assert!(
            (fit.arw / n - 1.0).abs() < tol,
            "{} vs {n} (tol {tol})",
            fit.arw
        );
    }
}
