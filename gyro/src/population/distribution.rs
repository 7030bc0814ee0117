//! The distributions of a population spec, drawn by the inverse CDF from one uniform each,
//! with their closed-form means and variances (see the [module docs](super) for the forms).

use rand::RngCore;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// A parameter's distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// A fixed value (nothing is drawn).
    Fixed(f64),
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end (> low).
        high: f64,
    },
    /// Log-normal: `ln x` normal with mean `ln median` and standard deviation `sigma`.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// Standard deviation of `ln x` (> 0).
        sigma: f64,
    },
    /// Normal with mean and standard deviation, truncated to `[low, high]`.
    TruncatedNormal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal (> 0).
        sd: f64,
        /// Lower bound.
        low: f64,
        /// Upper bound (> low).
        high: f64,
    },
}

/// The spec's names of the distribution forms with their argument counts, in the order of
/// the messages.
pub const FORMS: [(&str, usize); 4] = [
    ("normal", 2),
    ("uniform", 2),
    ("lognormal", 2),
    ("truncated_normal", 4),
];

/// Why a distribution's arguments are impossible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DistributionError {
    /// An argument is NaN or infinite.
    #[error("arguments must be finite")]
    NotFinite,
    /// A standard deviation (or σ of ln x) is not positive.
    #[error("the standard deviation must be > 0")]
    Spread,
    /// The bounds are empty or reversed.
    #[error("needs low < high")]
    Bounds,
    /// A log-normal median is not positive.
    #[error("the median must be > 0")]
    Median,
    /// The truncation interval holds no probability in double precision.
    #[error("the interval [low, high] holds no probability of the normal (more than 37 standard deviations out)")]
    EmptyTruncation,
}

impl Distribution {
    /// Build the form `name` from its arguments, checking them. `name` is one of [`FORMS`];
    /// the caller has checked the argument count.
    pub fn from_form(name: &str, a: &[f64]) -> Option<Result<Distribution, DistributionError>> {
        let d = match (name, a) {
            ("normal", &[mean, sd]) => Distribution::Normal { mean, sd },
            ("uniform", &[low, high]) => Distribution::Uniform { low, high },
            ("lognormal", &[median, sigma]) => Distribution::LogNormal { median, sigma },
            ("truncated_normal", &[mean, sd, low, high]) => Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            },
            _ => return None,
        };
        Some(d.validate().map(|()| d))
    }

    /// Check the arguments.
    pub fn validate(&self) -> Result<(), DistributionError> {
        use DistributionError as E;
        // (arguments, spread, bounds, median) of each form.
        let (args, sd, bounds, median) = match *self {
            Distribution::Fixed(v) => ([v, 0.0, 0.0, 0.0], None, None, None),
            Distribution::Normal { mean, sd } => ([mean, sd, 0.0, 0.0], Some(sd), None, None),
            Distribution::Uniform { low, high } => {
                ([low, high, 0.0, 0.0], None, Some((low, high)), None)
            }
            Distribution::LogNormal { median, sigma } => {
                ([median, sigma, 0.0, 0.0], Some(sigma), None, Some(median))
            }
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => ([mean, sd, low, high], Some(sd), Some((low, high)), None),
        };
        if !args.iter().all(|x| x.is_finite()) {
            return Err(E::NotFinite);
        }
        if median.is_some_and(|m| m <= 0.0) {
            return Err(E::Median);
        }
        if sd.is_some_and(|s| s <= 0.0) {
            return Err(E::Spread);
        }
        if bounds.is_some_and(|(l, h)| l >= h) {
            return Err(E::Bounds);
        }
        if let Distribution::TruncatedNormal {
            mean,
            sd,
            low,
            high,
        } = *self
        {
            let (pa, pb) = lower_tail_interval((low - mean) / sd, (high - mean) / sd);
            if pb <= pa {
                return Err(E::EmptyTruncation);
            }
        }
        Ok(())
    }

    /// Whether drawing takes a value from the stream.
    pub fn is_random(&self) -> bool {
        !matches!(self, Distribution::Fixed(_))
    }

    /// Draw one value (one uniform from `rng` unless fixed).
    pub fn sample(&self, rng: &mut impl RngCore) -> f64 {
        match *self {
            Distribution::Fixed(v) => v,
            _ => self.quantile(uniform_open(rng.next_u64())),
        }
    }

    /// The value at probability `u ∈ (0, 1)` (the inverse CDF; the fixed value for
    /// [`Fixed`](Distribution::Fixed)).
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Fixed(v) => v,
            Distribution::Normal { mean, sd } => mean + sd * normal_quantile(u),
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::LogNormal { median, sigma } => {
                median * (sigma * normal_quantile(u)).exp()
            }
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                let (a, b) = ((low - mean) / sd, (high - mean) / sd);
                let mirrored = a > 0.0;
                let (pa, pb) = lower_tail_interval(a, b);
                let z = normal_quantile(pa + u * (pb - pa));
                let z = if mirrored { -z } else { z };
                (mean + sd * z).clamp(low, high)
            }
        }
    }

    /// The closed-form mean.
    pub fn mean(&self) -> f64 {
        self.moments().0
    }

    /// The closed-form variance.
    pub fn variance(&self) -> f64 {
        self.moments().1
    }

    /// Closed-form mean and variance. For the truncated normal, with the standardized bounds
    /// `α, β`, `Z = Φ(β) − Φ(α)` and `r = (φ(α) − φ(β))/Z`: mean `μ + σ r`, variance
    /// `σ² (1 + (α φ(α) − β φ(β))/Z − r²)`.
    fn moments(&self) -> (f64, f64) {
        match *self {
            Distribution::Fixed(v) => (v, 0.0),
            Distribution::Normal { mean, sd } => (mean, sd * sd),
            Distribution::Uniform { low, high } => {
                (0.5 * (low + high), (high - low).powi(2) / 12.0)
            }
            Distribution::LogNormal { median, sigma } => {
                let s2 = sigma * sigma;
                (
                    median * (0.5 * s2).exp(),
                    s2.exp_m1() * median * median * s2.exp(),
                )
            }
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => {
                let (a, b, z) = truncation(mean, sd, low, high);
                let (pa, pb) = (normal_pdf(a), normal_pdf(b));
                let r = (pa - pb) / z;
                (
                    mean + sd * r,
                    sd * sd * (1.0 + (a * pa - b * pb) / z - r * r),
                )
            }
        }
    }
}

/// Standardized bounds and the probability between them.
fn truncation(mean: f64, sd: f64, low: f64, high: f64) -> (f64, f64, f64) {
    let (a, b) = ((low - mean) / sd, (high - mean) / sd);
    let (pa, pb) = lower_tail_interval(a, b);
    (a, b, pb - pa)
}

/// `(Φ(a'), Φ(b'))` of `[a, b]` mirrored into the lower half when it lies above 0
/// (`[a', b'] = [−b, −a]`), where `Φ` keeps its relative accuracy.
fn lower_tail_interval(a: f64, b: f64) -> (f64, f64) {
    if a > 0.0 {
        (normal_cdf(-b), normal_cdf(-a))
    } else {
        (normal_cdf(a), normal_cdf(b))
    }
}

/// A uniform in `(0, 1)` from 64 random bits: the top 52 bits, offset by half a step, so
/// the extremes are `2⁻⁵³` and `1 − 2⁻⁵³` (both exact).
pub fn uniform_open(bits: u64) -> f64 {
    ((bits >> 12) as f64 + 0.5) * (1.0 / (1u64 << 52) as f64)
}

/// The standard normal density `φ(x)`.
pub fn normal_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// The standard normal CDF `Φ(x) = erfc(−x/√2)/2` (full relative accuracy in the lower tail).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x * FRAC_1_SQRT_2)
}

/// The standard normal quantile `Φ⁻¹(p)` for `p ∈ (0, 1)`: Acklam's rational approximation
/// (relative error < 1.2e-9) refined by one Halley step on `Φ(x) − p`, which makes it accurate
/// to a few ulp. `±∞` at `p = 0, 1`, NaN outside.
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383_577_518_672_69e2,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    };
    // Halley step on f(x) = Φ(x) − p, f' = φ(x), f'' = −x φ(x). In the upper half the
    // residual is formed from the upper tail, (1 − p) − Q(x) (1 − p is exact there), to keep
    // its relative accuracy.
    let e = if x <= 0.0 {
        normal_cdf(x) - p
    } else {
        (1.0 - p) - 0.5 * libm::erfc(x * FRAC_1_SQRT_2)
    };
    let u = e * (2.0 * PI).sqrt() * (0.5 * x * x).exp();
    if !u.is_finite() {
        // Beyond 37.5 standard deviations φ underflows: keep the approximation.
        return x;
    }
    x - u / (1.0 + 0.5 * x * u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::population::stream::device_rng;

    /// Quantile against the CDF across the range, both tails included.
    #[test]
    fn quantile_inverts_the_cdf() {
        let mut worst: f64 = 0.0;
        for k in 1..2000 {
            let x = -37.0 + 37.0 * k as f64 / 2000.0;
            let p = normal_cdf(x);
            let back = normal_quantile(p);
            worst = worst.max(((back - x) / x.abs().max(1.0)).abs());
        }
        for p in [
            1e-300,
            1e-100,
            1e-10,
            0.02425,
            0.3,
            0.5,
            0.7,
            0.97575,
            1.0 - 1e-12,
        ] {
            let x = normal_quantile(p);
            let rel = ((normal_cdf(x) - p) / p.min(1.0 - p)).abs();
            // One Halley step squares Acklam's 1e-9: what is left is the rounding of Φ.
            assert!(rel < 1e-13, "p {p}: Φ(Φ⁻¹(p)) off by {rel:e}");
        }
        assert!(worst < 1e-13, "{worst:e}");
        assert_eq!(normal_quantile(0.5), 0.0);
        assert!(normal_quantile(1.5).is_nan());
    }

    /// Sample mean and variance against the closed forms, within 5 standard errors of the
    /// sample size: the mean's `σ/√n`, the variance's `√((μ₄ − σ⁴)/n)` with the fourth central
    /// moment estimated from the same sample.
    #[test]
    fn sample_moments_match_the_closed_forms() {
        let cases = [
            Distribution::Normal {
                mean: 107.0,
                sd: 40.0,
            },
            Distribution::Uniform {
                low: 0.0,
                high: 45.0,
            },
            Distribution::LogNormal {
                median: 6300.0,
                sigma: 0.05,
            },
            Distribution::LogNormal {
                median: 1.0,
                sigma: 0.5,
            },
            Distribution::TruncatedNormal {
                mean: 0.0,
                sd: 20.0,
                low: -60.0,
                high: 60.0,
            },
            Distribution::TruncatedNormal {
                mean: 0.0,
                sd: 1.0,
                low: 0.5,
                high: 3.0,
            },
            // Far in the upper tail: drawn in the mirrored lower tail.
            Distribution::TruncatedNormal {
                mean: 0.0,
                sd: 1.0,
                low: 8.0,
                high: 9.0,
            },
        ];
        let n = 40_000;
        for (k, d) in cases.iter().enumerate() {
            d.validate().unwrap();
            let mut rng = device_rng(11, k as u64);
            let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut rng)).collect();
            let nf = n as f64;
            let m = xs.iter().sum::<f64>() / nf;
            let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (nf - 1.0);
            let m4 = xs.iter().map(|x| (x - m).powi(4)).sum::<f64>() / nf;
            let se_mean = (d.variance() / nf).sqrt();
            let se_var = ((m4 - v * v) / nf).sqrt();
            assert!(
                (m - d.mean()).abs() < 5.0 * se_mean,
                "{d:?}: mean {m} vs {} (se {se_mean:e})",
                d.mean()
            );
            assert!(
                (v - d.variance()).abs() < 5.0 * se_var,
                "{d:?}: variance {v} vs {} (se {se_var:e})",
                d.variance()
            );
            if let Distribution::TruncatedNormal { low, high, .. } = *d {
                assert!(xs.iter().all(|x| (low..=high).contains(x)), "{d:?}");
            }
        }
    }

    #[test]
    fn impossible_arguments_are_refused() {
        let bad = [
            ("normal", vec![0.0, 0.0], DistributionError::Spread),
            ("normal", vec![f64::NAN, 1.0], DistributionError::NotFinite),
            ("uniform", vec![1.0, 1.0], DistributionError::Bounds),
            ("lognormal", vec![-1.0, 0.1], DistributionError::Median),
            (
                "truncated_normal",
                vec![0.0, 1.0, 2.0, -2.0],
                DistributionError::Bounds,
            ),
            (
                "truncated_normal",
                vec![0.0, 1.0, 50.0, 60.0],
                DistributionError::EmptyTruncation,
            ),
        ];
        for (name, args, e) in bad {
            assert_eq!(Distribution::from_form(name, &args), Some(Err(e)), "{name}");
        }
        assert_eq!(Distribution::from_form("gaussian", &[0.0, 1.0]), None);
    }

    #[test]
    fn uniforms_stay_inside_the_open_interval() {
        assert_eq!(uniform_open(0), 0.5 / (1u64 << 52) as f64);
        assert_eq!(uniform_open(u64::MAX), 1.0 - 0.5 / (1u64 << 52) as f64);
    }
}
