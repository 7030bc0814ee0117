//! The report's numbers: the device analysis, the simulations and their reads.
//!
//! Every number here comes from the model — by modal analysis and linear solves
//! ([`gyro::analysis`]) or by running the closed-loop [`Gyro`] — never from the
//! paper. The paper's values only appear in the comparison table
//! ([`super::results::table`]).
//!
//! **Sampling for the Allan deviation.** Every noisy run is stepped and read as
//! [`gyro::zero_rate`] says (0.1 ms steps averaged in blocks of ten into a 1 ms
//! series; the three-term fit over τ ≥ [`TAU_MIN_READ`]), the same as the population studies.

use std::f64::consts::{PI, TAU};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use gyro::analysis::{sweep, zro_curve, OperatingPoint, SweepPoint, ZroPoint};
use gyro::calibrate::{calibrate_quantized, quantize};
use gyro::noise_model::brownian_rate_psd;
use gyro::transmission::transmission;
use gyro::zero_rate;
use gyro::{analyze, Figures, Gyro, GyroConfig, Gyroscope, Input, Inputs, NoiseConfig, Setting};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use solver::allan::{self, AllanDeviation, NoiseFit, ReadOptions};

use super::error::ReportError;

pub use gyro::zero_rate::{from_tau, BLOCK, STEP, TAU0, TAU_MIN_READ};

/// Shortest τ of the phase-noise study's reads (s): there the only term is flicker, which
/// the output chain leaves untouched from a few time constants (a few ms) on.
pub const TAU_MIN_STUDY: f64 = 0.02;

/// Run lengths of one report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Short runs for tests; the tolerances are not claimed.
    pub quick: bool,
    /// Seed of every noisy run.
    pub seed: u64,
    /// Simulated length of the Brownian-only and the all-noise runs (s).
    pub long_s: f64,
    /// Simulated length of each run of the bias-instability study (s).
    pub study_s: f64,
    /// Duration multiplier of the Fig. 5b rate sequence (1 = the full sequence).
    pub sequence_scale: f64,
    /// Frequencies of each Fig. 4 sweep.
    pub sweep_points: usize,
    /// Duration of the −40 → +85 °C ramps with and without the servo (s).
    pub ramp_s: f64,
}

impl Plan {
    /// The full report: one hour per long run, a minute per study run.
    pub fn full(seed: u64) -> Self {
        Plan {
            quick: false,
            seed,
            long_s: 3600.0,
            study_s: 60.0,
            sequence_scale: 1.0,
            sweep_points: 1601,
            ramp_s: 300.0,
        }
    }

    /// The quick report (seconds in a debug build).
    pub fn quick(seed: u64) -> Self {
        Plan {
            quick: true,
            seed,
            long_s: 3.0,
            study_s: 0.6,
            sequence_scale: 1.0 / 24.0,
            sweep_points: 201,
            ramp_s: 20.0,
        }
    }
}

/// One noisy run at zero rate.
#[derive(Debug, Clone)]
pub struct NoiseRun {
    /// Shown on its progress bar.
    pub label: String,
    /// The gyro.
    pub config: GyroConfig,
    /// Simulated length (s).
    pub duration: f64,
}

/// What a [`NoiseRun`] produced.
#[derive(Debug, Clone)]
pub struct NoiseSeries {
    /// Rate estimate averaged over [`BLOCK`] outputs, every [`TAU0`] (rad/s).
    pub rate: Vec<f64>,
    /// The steady quadrature estimate of the same gyro without noise (rad/s).
    pub quadrature: f64,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

fn style(bar: &ProgressBar) {
    if let Ok(s) =
        ProgressStyle::with_template("{prefix:>28} [{bar:36}] {percent:>3}%  {msg}  eta {eta}")
    {
        bar.set_style(s.progress_chars("=> "));
    }
}

/// Run `run`, reporting simulated seconds on `bar`.
pub fn run_noise(run: &NoiseRun, bar: &ProgressBar) -> Result<NoiseSeries, ReportError> {
    let started = Instant::now();
    let quadrature = {
        let mut clean = run.config.clone();
        clean.noise.enabled = false;
        Gyro::new(clean, Inputs::default())?
            .outputs()
            .quadrature_estimate
    };
    let mut g = Gyro::new(run.config.clone(), Inputs::default())?;
    let rate = zero_rate::rate_series(&mut g, run.duration, |s| bar.set_position(s))?;
    bar.set_position(bar.length().unwrap_or(0));
    Ok(NoiseSeries {
        rate,
        quadrature,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Run every job on the machine's cores (work queue; results in job order).
pub fn run_parallel(
    runs: &[NoiseRun],
    progress: &MultiProgress,
) -> Result<Vec<NoiseSeries>, ReportError> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, runs.len().max(1));
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<Result<NoiseSeries, ReportError>>>> =
        runs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(run) = runs.get(i) else { break };
                let bar = progress.add(ProgressBar::new(run.duration.ceil() as u64));
                style(&bar);
                bar.set_prefix(run.label.clone());
                bar.set_message(format!("{:.0} s simulated", run.duration));
                let r = run_noise(run, &bar);
                bar.finish();
                if let Ok(mut slot) = results[i].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .unwrap_or(Err(ReportError::Worker))
        })
        .collect()
}

/// Overlapping ADEV of a rate series sampled every [`TAU0`].
pub fn adev(rate: &[f64]) -> Result<AllanDeviation, ReportError> {
    Ok(zero_rate::adev(rate)?)
}

/// Rad/s·√s (ARW) to the one-sided density (deg/h)/√Hz: `√S = √2 N`.
pub fn arw_to_density_deg_h_rthz(n: f64) -> f64 {
    allan::units::rad_per_s_to_deg_per_h(allan::white_psd_from_arw(n).sqrt())
}

/// The Brownian-only run's read.
#[derive(Debug, Clone)]
pub struct BrownianRead {
    /// The whole curve.
    pub adev: AllanDeviation,
    /// The −1/2 line through τ ≥ [`TAU_MIN_READ`].
    pub line: allan::LineRead,
    /// Noise-equivalent rate density, one-sided ((deg/h)/√Hz).
    pub density_deg_h_rthz: f64,
    /// The closed form [`brownian_rate_psd`] as a density ((deg/h)/√Hz).
    pub closed_form_deg_h_rthz: f64,
    /// Simulated seconds.
    pub duration_s: f64,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Read the Brownian noise-equivalent rate from its run.
pub fn read_brownian(
    s: &NoiseSeries,
    config: &GyroConfig,
    duration_s: f64,
) -> Result<BrownianRead, ReportError> {
    let ad = adev(&s.rate)?;
    let line = from_tau(&ad, TAU_MIN_READ).angle_random_walk(&ReadOptions::default())?;
    let d = config.device;
    let psd = brownian_rate_psd(
        Inputs::default().temperature,
        d.motional_resistance,
        TAU * d.f0,
        d.quality_factor,
        d.angular_gain,
        Inputs::default().drive_voltage,
    );
    Ok(BrownianRead {
        density_deg_h_rthz: arw_to_density_deg_h_rthz(line.value),
        closed_form_deg_h_rthz: allan::units::rad_per_s_to_deg_per_h(psd.sqrt()),
        line,
        adev: ad,
        duration_s,
        wall_s: s.wall_s,
    })
}

/// The all-noise run's reads.
#[derive(Debug, Clone)]
pub struct AllNoiseRead {
    /// The whole curve.
    pub adev: AllanDeviation,
    /// The three-term fit over τ ≥ [`TAU_MIN_READ`] (the headline reads).
    pub fit: NoiseFit,
    /// The plain −1/2 line read over the whole curve (library defaults), for comparison.
    pub line: allan::LineRead,
    /// The plain flat-minimum read (library defaults), for comparison.
    pub floor: allan::FloorRead,
    /// Fitted ARW (deg/√h).
    pub arw_deg_rth: f64,
    /// Fitted bias instability (deg/h).
    pub bi_deg_h: f64,
    /// Simulated seconds.
    pub duration_s: f64,
    /// Wall time (s).
    pub wall_s: f64,
}

/// Read ARW and bias instability from the all-noise run.
pub fn read_all_noise(s: &NoiseSeries, duration_s: f64) -> Result<AllNoiseRead, ReportError> {
    let ad = adev(&s.rate)?;
    let fit = zero_rate::fit(&ad)?;
    let line = ad.angle_random_walk(&ReadOptions::default())?;
    let floor = ad.bias_instability(&ReadOptions::default())?;
    Ok(AllNoiseRead {
        arw_deg_rth: allan::units::arw_rad_per_rts_to_deg_per_rth(fit.arw),
        bi_deg_h: allan::units::rad_per_s_to_deg_per_h(fit.bias_instability),
        fit,
        line,
        floor,
        adev: ad,
        duration_s,
        wall_s: s.wall_s,
    })
}

/// One run of the bias-instability study (phase noise the only source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyPoint {
    /// `alpha_resolution`.
    pub alpha_resolution: f64,
    /// `nco_phase_noise` `S_φ(1 Hz)` (rad²/Hz).
    pub phase_noise: f64,
    /// Coefficient error `quantize(α, resolution) − α` of the closed-form α.
    pub alpha_error: f64,
    /// Residual quadrature `Ω_q` (rad/s).
    pub quadrature: f64,
    /// Quadrature reduction at that resolution (dB, analysis).
    pub quadrature_reduction_db: f64,
    /// Simulated bias instability (deg/h), from the noise-model fit.
    pub simulated_deg_h: f64,
    /// `|Ω_q| √(π S_φ)` (deg/h).
    pub closed_form_deg_h: f64,
}

/// The study's resolutions.
pub const RESOLUTIONS: [f64; 6] = [0.0, 0.001, 0.002, 0.004, 0.008, 0.016];
/// The study's phase-noise levels (rad²/Hz at 1 Hz).
pub const PHASE_NOISES: [f64; 4] = [1e-11, 1e-10, 1e-9, 1e-8];
/// The resolution of the phase-noise sweep.
pub const PHASE_SWEEP_RESOLUTION: f64 = 0.008;

/// The default device with every default noise source on, seeded with `seed`.
pub fn all_noise_config(seed: u64) -> GyroConfig {
    GyroConfig {
        noise: NoiseConfig {
            enabled: true,
            seed,
            ..NoiseConfig::default()
        },
        ..GyroConfig::default()
    }
}

/// Phase noise the only source, at `resolution` and `s_phi`.
pub fn study_config(resolution: f64, s_phi: f64, seed: u64) -> GyroConfig {
    let mut c = GyroConfig::default();
    c.electronics.alpha_resolution = resolution;
    c.noise = NoiseConfig {
        enabled: true,
        seed,
        brownian: false,
        sense_current_noise: 0.0,
        bias_instability: 0.0,
        nco_phase_noise: s_phi,
        ..NoiseConfig::default()
    };
    c
}

/// Read a study run.
pub fn read_study(
    s: &NoiseSeries,
    config: &GyroConfig,
    reduction_db: f64,
    best_alpha: f64,
) -> Result<StudyPoint, ReportError> {
    let ad = from_tau(&adev(&s.rate)?, TAU_MIN_STUDY);
    // With exact coefficients there is (to rounding) no quadrature to convert: σ is zero or
    // at the rounding level, and a zero curve has no point to fit.
    let b = if ad.points.iter().any(|p| p.adev > 0.0) {
        ad.fit_noise_model(ReadOptions::default().line_min_edf)?
            .bias_instability
    } else {
        0.0
    };
    let s_phi = config.noise.nco_phase_noise;
    Ok(StudyPoint {
        alpha_resolution: config.electronics.alpha_resolution,
        alpha_error: quantize(best_alpha, config.electronics.alpha_resolution) - best_alpha,
        phase_noise: s_phi,
        quadrature: s.quadrature,
        quadrature_reduction_db: reduction_db,
        simulated_deg_h: allan::units::rad_per_s_to_deg_per_h(b),
        closed_form_deg_h: allan::units::rad_per_s_to_deg_per_h(
            s.quadrature.abs() * (PI * s_phi).sqrt(),
        ),
    })
}

/// One point of the simulated scale-factor line (Fig. 5a).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SfPoint {
    /// Applied rate (deg/s).
    pub rate_dps: f64,
    /// Settled in-phase sense current (nA).
    pub current_na: f64,
}

/// The scale-factor line: points and the least-squares fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleFactorLine {
    /// The points.
    pub points: Vec<SfPoint>,
    /// Slope (nA/(deg/s)).
    pub slope: f64,
    /// Intercept (nA).
    pub intercept: f64,
    /// Largest residual over the full-scale current (relative).
    pub nonlinearity: f64,
}

/// Least squares `y = a + b x`: `(b, a)`.
pub fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let b = sxy / sxx;
    (b, my - b * mx)
}

/// Rates of the scale-factor line (deg/s).
pub const SF_RATES: [f64; 11] = [
    -100.0, -80.0, -60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0, 80.0, 100.0,
];

/// Apply each rate in [`SF_RATES`] to a fresh, noiseless gyro (started at zero rate), let
/// it settle for 50 ms (80 rate-channel time constants of 0.64 ms) and average the
/// in-phase sense current over the next 10 ms.
pub fn scale_factor_line() -> Result<ScaleFactorLine, ReportError> {
    let mut points = Vec::new();
    for &r in &SF_RATES {
        let mut g = Gyro::new(GyroConfig::default(), Inputs::default())?;
        g.set_input(Input::Rate, r.to_radians())?;
        for _ in 0..50 {
            g.advance(1e-3)?;
        }
        let mut acc = 0.0;
        for _ in 0..10 {
            g.advance(1e-3)?;
            acc += g.outputs().i_sense_inphase;
        }
        points.push(SfPoint {
            rate_dps: r,
            current_na: acc / 10.0 * 1e9,
        });
    }
    let x: Vec<f64> = points.iter().map(|p| p.rate_dps).collect();
    let y: Vec<f64> = points.iter().map(|p| p.current_na).collect();
    let (slope, intercept) = line_fit(&x, &y);
    let full = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let nonlinearity = points
        .iter()
        .map(|p| (p.current_na - (intercept + slope * p.rate_dps)).abs())
        .fold(0.0f64, f64::max)
        / full;
    Ok(ScaleFactorLine {
        points,
        slope,
        intercept,
        nonlinearity,
    })
}

/// The closed-loop rate-frequency response: gains of a simulated sweep and the −3 dB
/// frequency found by bisection on simulated gains.
#[derive(Debug, Clone, PartialEq)]
pub struct RateSweep {
    /// `(modulation frequency (Hz), gain of rate_estimate / rate)`.
    pub points: Vec<(f64, f64)>,
    /// Where the simulated gain crosses `1/√2` (Hz).
    pub bandwidth_hz: f64,
}

/// Gain of the noiseless envelope closed loop's `rate_estimate` for a 10 deg/s sinusoidal
/// rate at `f` (Hz): 20 µs steps, 8 rate-channel time constants (5.1 ms) of settling, then a
/// single-bin DFT over whole periods (at least two, and at least 4 ms).
pub fn rate_gain(f: f64) -> Result<f64, ReportError> {
    let h = 2e-5;
    let w = TAU * f;
    let amp = 10f64.to_radians();
    let periods = (f * 4e-3).ceil().max(2.0);
    let settle = 8.0 * 0.637e-3;
    let span = settle + periods / f;
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default())?;
    let steps = (span / h).ceil() as usize;
    let (mut re, mut im, mut n) = (0.0, 0.0, 0.0);
    for k in 0..steps {
        let t = k as f64 * h;
        g.set_input(Input::Rate, amp * (w * t).sin())?;
        g.advance(h)?;
        let t1 = t + h;
        if t1 > span - periods / f + 0.5 * h {
            let y = g.outputs().rate_estimate;
            re += y * (w * t1).sin();
            im += y * (w * t1).cos();
            n += 1.0;
        }
    }
    Ok(2.0 * re.hypot(im) / n / amp)
}

/// A simulated sweep at log-spaced frequencies from 10 Hz to 2 kHz, and the −3 dB point by
/// bisection between 150 and 400 Hz (eight halvings: ±0.5 Hz).
pub fn rate_sweep() -> Result<RateSweep, ReportError> {
    let mut points = Vec::new();
    for k in 0..12 {
        let f = 10.0 * 200f64.powf(k as f64 / 11.0);
        points.push((f, rate_gain(f)?));
    }
    let target = std::f64::consts::FRAC_1_SQRT_2;
    let (mut lo, mut hi) = (150.0, 400.0);
    for _ in 0..8 {
        let mid = 0.5 * (lo + hi);
        if rate_gain(mid)? > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(RateSweep {
        points,
        bandwidth_hz: 0.5 * (lo + hi),
    })
}

/// One segment of the paper's rate sequence: `A sin(2π f (t − t₀))` for `cycles` periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Amplitude (deg/s).
    pub amplitude_dps: f64,
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Duration (s).
    pub duration_s: f64,
}

/// The Fig. 5b sequence over the paper's 70 s: 20, 40, 60, 80 deg/s at 1 Hz for 12 s each,
/// then 40, 20 deg/s at 2 Hz for 11 s each; [`Plan::sequence_scale`] shortens it to whole
/// periods, at least one per segment.
pub fn sequence(scale: f64) -> Vec<Segment> {
    [
        (20.0, 1.0, 12.0),
        (40.0, 1.0, 12.0),
        (60.0, 1.0, 12.0),
        (80.0, 1.0, 12.0),
        (40.0, 2.0, 22.0),
        (20.0, 2.0, 22.0),
    ]
    .iter()
    .map(|&(a, f, periods)| Segment {
        amplitude_dps: a,
        frequency_hz: f,
        duration_s: (periods * scale).round().max(1.0) / f,
    })
    .collect()
}

/// The response to the sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeResponse {
    /// Sample times (s), the centre of each 1 ms block.
    pub time: Vec<f64>,
    /// Applied rate, block mean (deg/s).
    pub input_dps: Vec<f64>,
    /// Rate estimate, block mean (deg/s).
    pub output_dps: Vec<f64>,
    /// Per segment: the segment, the fitted output amplitude over the input's (gain), and
    /// the output's phase lag (deg).
    pub segments: Vec<(Segment, f64, f64)>,
    /// RMS of output − input over the run (deg/s).
    pub rms_error_dps: f64,
}

/// Run the sequence with every noise source on (rate input linear within each 0.1 ms step,
/// from the sinusoid's value and slope).
pub fn time_response(plan: &Plan) -> Result<TimeResponse, ReportError> {
    let mut g = Gyro::new(all_noise_config(plan.seed), Inputs::default())?;
    let (mut time, mut input, mut output) = (Vec::new(), Vec::new(), Vec::new());
    let mut ranges = Vec::new();
    let mut t = 0.0;
    for seg in sequence(plan.sequence_scale) {
        let start = time.len();
        let blocks = (seg.duration_s / TAU0).round() as usize;
        let w = TAU * seg.frequency_hz;
        let a = seg.amplitude_dps.to_radians();
        for b in 0..blocks {
            let (mut acc_in, mut acc_out) = (0.0, 0.0);
            for k in 0..BLOCK {
                let ts = (b * BLOCK + k) as f64 * STEP;
                g.set_input(Input::Rate, a * (w * ts).sin())?;
                g.set_input_derivative(Input::Rate, a * w * (w * ts).cos())?;
                g.advance(STEP)?;
                let te = ts + STEP;
                // The mean over the step of the linear input is its midpoint value.
                acc_in += a * ((w * ts).sin() + (w * te).sin()) / 2.0;
                acc_out += g.outputs().rate_estimate;
            }
            time.push(t + (b as f64 + 0.5) * TAU0);
            input.push((acc_in / BLOCK as f64).to_degrees());
            output.push((acc_out / BLOCK as f64).to_degrees());
        }
        t += blocks as f64 * TAU0;
        ranges.push((seg, start, time.len(), t - blocks as f64 * TAU0));
    }
    let segments = ranges
        .iter()
        .map(|&(seg, lo, hi, t0)| {
            let w = TAU * seg.frequency_hz;
            let fit = |v: &[f64]| {
                // Projection on sin and cos over whole periods.
                let (mut s, mut c) = (0.0, 0.0);
                for (k, y) in v.iter().enumerate() {
                    let tt = time[lo + k] - t0;
                    s += y * (w * tt).sin();
                    c += y * (w * tt).cos();
                }
                (s, c)
            };
            let (si, ci) = fit(&input[lo..hi]);
            let (so, co) = fit(&output[lo..hi]);
            let gain = so.hypot(co) / si.hypot(ci);
            let lag = (ci.atan2(si) - co.atan2(so)).to_degrees();
            (seg, gain, lag)
        })
        .collect();
    let rms_error_dps = (input
        .iter()
        .zip(&output)
        .map(|(i, o)| (o - i) * (o - i))
        .sum::<f64>()
        / input.len().max(1) as f64)
        .sqrt();
    Ok(TimeResponse {
        time,
        input_dps: input,
        output_dps: output,
        segments,
        rms_error_dps,
    })
}

/// The three Fig. 4 states.
pub const STATES: [&str; 3] = ["as fabricated", "eigenmode operation", "eigenmode + tuning"];

/// One state's sweep, normalized to the drive admittance at its drive resonance.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSweep {
    /// State name.
    pub name: &'static str,
    /// The setting.
    pub setting: Setting,
    /// Offsets from the nominal frequency (Hz).
    pub offset_hz: Vec<f64>,
    /// Drive response (dB).
    pub drive_db: Vec<f64>,
    /// Sense response, zero rate (dB).
    pub sense_db: Vec<f64>,
    /// Absolute transmission drive → pickoff between 50 Ω ports (dB).
    pub drive_s21_db: Vec<f64>,
    /// Absolute transmission drive → sense between 50 Ω ports (dB).
    pub sense_s21_db: Vec<f64>,
}

/// Coefficient step of the Fig. 4 sweeps: the default `alpha_resolution` (1/200, fitted to
/// the paper's ≈ 35 dB; with exact coefficients the zero-rate sense response vanishes).
pub const FIG4_RESOLUTION: f64 = gyro::electronics::DEFAULT_ALPHA_RESOLUTION;

/// The Fig. 4 triple over ±1 kHz, coefficients quantized to `resolution`.
pub fn fig4(points: usize, resolution: f64) -> Result<Vec<StateSweep>, ReportError> {
    let gyro = Gyroscope::new(GyroConfig::default().device)?;
    let t = Inputs::default().temperature;
    let model = gyro.model(t)?;
    let cal = calibrate_quantized(&model, resolution)?;
    let fc = gyro.params().f0 * gyro.params().frequency_factor(t);
    let settings = [
        Setting::FABRICATED,
        Setting {
            tuning_gain: 0.0,
            ..cal.setting
        },
        cal.setting,
    ];
    let db = |x: f64| 20.0 * x.max(1e-300).log10();
    STATES
        .iter()
        .zip(settings)
        .map(|(&name, setting)| {
            let op = OperatingPoint::new(&model, setting, &cal)?;
            let norm = op.pickoff.norm();
            let pts: Vec<SweepPoint> = sweep(&model, &setting, fc - 1000.0, fc + 1000.0, points)?;
            let s21 = pts
                .iter()
                .map(|p| transmission(&model, &setting, p.f_hz))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(StateSweep {
                name,
                setting,
                offset_hz: pts.iter().map(|p| p.f_hz - fc).collect(),
                drive_db: pts.iter().map(|p| db(p.drive.norm() / norm)).collect(),
                sense_db: pts.iter().map(|p| db(p.sense.norm() / norm)).collect(),
                drive_s21_db: s21.iter().map(|t| t.drive_db()).collect(),
                sense_s21_db: s21.iter().map(|t| t.sense_db()).collect(),
            })
        })
        .collect()
}

/// Zero-rate output against α (same α in and out, no tuning), with the closed-form α.
#[derive(Debug, Clone, PartialEq)]
pub struct ZroCurve {
    /// The points.
    pub points: Vec<ZroPoint>,
    /// The closed-form α.
    pub best_alpha: f64,
}

/// ZRO over α ∈ [0.6, 1.1].
pub fn zro() -> Result<ZroCurve, ReportError> {
    let gyro = Gyroscope::new(GyroConfig::default().device)?;
    let model = gyro.model(Inputs::default().temperature)?;
    let cal = calibrate_quantized(&model, 0.0)?;
    let alphas: Vec<f64> = (0..=500).map(|k| 0.6 + 0.5 * k as f64 / 500.0).collect();
    let points = zro_curve(
        &model,
        &cal,
        &alphas,
        &gyro::analysis::Conditions::default(),
    )?;
    Ok(ZroCurve {
        points,
        best_alpha: cal.setting.alpha_in,
    })
}

/// The device against temperature (Fig. 6), from [`gyro::temperature`].
#[derive(Debug, Clone, PartialEq)]
pub struct Thermal {
    /// Temperatures (°C).
    pub celsius: Vec<f64>,
    /// Natural frequencies of the drive and sense modes as fabricated (Hz).
    pub modes_hz: Vec<[f64; 2]>,
    /// Split as fabricated (ppm of the mean frequency).
    pub split_ppm: Vec<f64>,
    /// Split after tuning at each temperature (ppm).
    pub tuned_split_ppm: Vec<f64>,
    /// Quality factors of the drive and sense modes.
    pub q: Vec<[f64; 2]>,
    /// Drive-mode insertion loss between 50 Ω ports (dB).
    pub insertion_loss_db: Vec<f64>,
    /// The sweep's summary: TCF (ppm/K), split variation (ppm), Q variation (%), largest Q
    /// difference (%).
    pub summary: gyro::temperature::TemperatureSweep,
}

/// The device from −40 to 100 °C every 5 K; at each temperature the device is also
/// recalibrated (closed-form α and tuning gain) and the tuned split reported.
pub fn thermal() -> Result<Thermal, ReportError> {
    let gyro = Gyroscope::new(GyroConfig::default().device)?;
    let summary = gyro::temperature::temperature_sweep(&gyro, -40.0, 100.0, 29)?;
    let mut tuned = Vec::new();
    for p in &summary.points {
        let model = gyro.model(p.temperature_c + gyro::temperature::CELSIUS)?;
        let cal = calibrate_quantized(&model, 0.0)?;
        let mean = 0.5 * (p.f_drive_hz + p.f_sense_hz);
        tuned.push((cal.tuned_hz[1] - cal.tuned_hz[0]).abs() / mean * 1e6);
    }
    let pts = &summary.points;
    Ok(Thermal {
        celsius: pts.iter().map(|p| p.temperature_c).collect(),
        modes_hz: pts.iter().map(|p| [p.f_drive_hz, p.f_sense_hz]).collect(),
        split_ppm: pts.iter().map(|p| p.split_ppm).collect(),
        tuned_split_ppm: tuned,
        q: pts.iter().map(|p| [p.q_drive, p.q_sense]).collect(),
        insertion_loss_db: pts.iter().map(|p| p.insertion_loss_db).collect(),
        summary,
    })
}

/// The closed loop through a −40 → +85 °C ramp with the servo off and on.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramps {
    /// Ramp duration (s).
    pub duration_s: f64,
    /// Fixed tuning gain.
    pub off: gyro::temperature::Ramp,
    /// With the mode-matching servo.
    pub on: gyro::temperature::Ramp,
}

/// Run both ramps over `duration_s`.
pub fn ramps(duration_s: f64) -> Result<Ramps, ReportError> {
    let run = |mode: gyro::servo::ModeMatching| {
        let mut c = GyroConfig::default();
        c.servo.mode = mode;
        gyro::temperature::temperature_ramp(&c, -40.0, 85.0, duration_s, 1e-3, 100)
    };
    Ok(Ramps {
        duration_s,
        off: run(gyro::servo::ModeMatching::Off)?,
        on: run(gyro::servo::ModeMatching::Servo)?,
    })
}

/// Resolutions of the quadrature-reduction curve.
pub const QR_RESOLUTIONS: [f64; 9] = [
    0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125, 0.000625, 0.0003125, 0.00015625,
];

/// The quadrature reduction (RMS over the quantization cell) at each of
/// [`QR_RESOLUTIONS`].
pub fn reduction_curve() -> Result<Vec<(f64, f64)>, ReportError> {
    QR_RESOLUTIONS
        .iter()
        .map(|&r| Ok((r, reduction_at(r)?)))
        .collect()
}

/// The device figures at the default conditions, and at each study resolution.
pub fn device_figures() -> Result<Figures, ReportError> {
    let cfg = gyro::Config::default();
    let gyro = Gyroscope::new(*cfg.device())?;
    Ok(analyze(&gyro, &cfg.conditions())?)
}

/// Quadrature reduction (dB) at a coefficient resolution.
pub fn reduction_at(resolution: f64) -> Result<f64, ReportError> {
    let cfg = gyro::Config::default();
    let gyro = Gyroscope::new(*cfg.device())?;
    let mut c = cfg.conditions();
    c.alpha_resolution = resolution;
    Ok(analyze(&gyro, &c)?.quadrature_reduction_db)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_fit_recovers_a_line() {
        let x = [1.0, 2.0, 3.0, 4.0];
        let y: Vec<f64> = x.iter().map(|v| 0.5 + 2.0 * v).collect();
        let (b, a) = line_fit(&x, &y);
        assert!((b - 2.0).abs() < 1e-12 && (a - 0.5).abs() < 1e-12);
    }

    #[test]
    fn arw_density_conversion() {
        // N = 1 deg/√h is 60 (deg/h)·√s; the one-sided density is √2 · 60 (deg/h)/√Hz.
        let n = allan::units::arw_deg_per_rth_to_rad_per_rts(1.0);
        let d = arw_to_density_deg_h_rthz(n);
        assert!((d - 60.0 * 2f64.sqrt()).abs() < 1e-9, "{d}");
    }
}
