//! `eigengyro bench [--json]`: the envelope closed loop's cost per 1 ms communication step
//! against its exact-LTI limit, measured in one process.
//!
//! Kernels (each step: set the rate of a 1 Hz sine with its first derivative, advance 1 ms,
//! read the outputs):
//! - `envelope_step_ns`: the default `Gyro` without noise;
//! - `envelope_noise_step_ns`: with every noise source on (10 kHz grid: ten intervals a step);
//! - `lti_limit_step_ns`: the same state size propagated by one precomputed transition matrix
//!   a step (plus the input's two first-order-hold columns and one output read);
//! - `lti_limit_noise_step_ns`: ten such products a step, each with its interval's noise
//!   vector, and the same number of normal deviates from the same generator
//!   ([`NoiseRng::standard_normal`]) as the noise bank draws over the step.
//!
//! The four kernels run in chunks of steps, interleaved (which kernel starts a round
//! rotates), so that load on a shared machine falls on all of them alike; each figure is the
//! median over the rounds and each ratio the median of the per-round ratios. Also measured:
//! the set-up (`Gyro::new` through the end of its first step), the FMI layer (the packaged
//! FMU's `fmi2SetReal`/`fmi2DoStep`/`fmi2GetReal` through `fmi-host` against the same calls
//! on `Gyro`, alternating chunks) and the memory of one instance.

use super::CmdResult;
use gyro::noise_model::FLICKER_BAND;
use gyro::{Gyro, GyroConfig, Input, Inputs, NoiseConfig};
use serde_json::json;
use solver::noise::{FlickerBand, FlickerNoise, NoiseRng};
use solver::ode::exponential::{matvec, Matrix};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

/// Communication step of every kernel (s).
const STEP: f64 = 1e-3;
/// Amplitude of the rate sine (rad/s): 10 deg/s, as `crosscheck`'s real-time measurement.
const RATE_AMPLITUDE: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// State size of the envelope fidelity.
const N: usize = gyro::closed_loop::ENVELOPE_DIM;
/// Noise inputs of one grid interval in the limit kernel: four force deviates, two current
/// parts, the bias and the phase jitter.
const NOISE_INPUTS: usize = 8;

/// Arguments of `bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Rounds of interleaved kernel chunks (medians are taken over them).
    #[arg(long, default_value_t = 31)]
    rounds: usize,
    /// Communication steps per kernel chunk.
    #[arg(long, default_value_t = 1000)]
    chunk: usize,
    /// The packaged FMU for the FMI-layer overhead (made by `cargo xtask fmu`).
    #[arg(long, default_value = "target/fmu/EigenGyro.fmu")]
    fmu: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The rate sine at `t` (rad/s).
fn rate_at(t: f64) -> f64 {
    RATE_AMPLITUDE * (TAU * t).sin()
}

/// A gyro kernel: one communication step of the 1 Hz rate sine (first-order hold), outputs
/// read.
struct GyroKernel {
    gyro: Gyro,
    k: u64,
}

impl GyroKernel {
    fn new(config: GyroConfig) -> Result<Self, gyro::GyroError> {
        Ok(GyroKernel {
            gyro: Gyro::new(config, Inputs::default())?,
            k: 0,
        })
    }

    /// `steps` steps; wall seconds per step.
    fn run(&mut self, steps: usize) -> Result<f64, gyro::GyroError> {
        let start = Instant::now();
        let mut acc = 0.0;
        for _ in 0..steps {
            let t = self.k as f64 * STEP;
            let (r0, r1) = (rate_at(t), rate_at(t + STEP));
            self.gyro.set_input(Input::Rate, r0)?;
            self.gyro
                .set_input_derivative(Input::Rate, (r1 - r0) / STEP)?;
            self.gyro.advance(STEP)?;
            acc += black_box(self.gyro.outputs()).rate_estimate;
            self.k += 1;
        }
        black_box(acc);
        Ok(start.elapsed().as_secs_f64() / steps as f64)
    }
}

/// xorshift64: fixed pseudo-random entries for the limit kernel's matrices.
fn unit_sequence(mut x: u64) -> impl FnMut() -> f64 {
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// The exact-LTI limit of one step: `y ← Φ y + g₀ u₀ + g₁ (u₁ − u₀)` per interval (a dense
/// contraction `Φ`, so the state stays bounded), with the noise kernel's interval vector
/// `Γ n` formed from fresh normal deviates.
struct LimitKernel {
    phi: Matrix<N>,
    gamma: [[f64; N]; NOISE_INPUTS],
    g0: [f64; N],
    g1: [f64; N],
    y: [f64; N],
    k: u64,
    /// Intervals per step (1 without noise, 10 on the 10 kHz grid).
    intervals: usize,
    /// Generators and the deviates each draws per interval on average, as the noise bank.
    rng: NoiseRng,
    white_draws: usize,
    flicker_draws: usize,
    decimation: u64,
    interval: u64,
}

impl LimitKernel {
    fn new(noise: Option<&NoiseConfig>) -> Result<Self, Box<dyn std::error::Error>> {
        let mut u = unit_sequence(0x9e37_79b9_7f4a_7c15);
        // Row sums of |Φ| below 0.9: a contraction in the max norm.
        let phi = std::array::from_fn(|j| {
            std::array::from_fn(|i| if i == j { 0.5 } else { 0.4 / N as f64 * u() })
        });
        let gamma = std::array::from_fn(|_| std::array::from_fn(|_| u()));
        let (g0, g1) = (std::array::from_fn(|_| u()), std::array::from_fn(|_| u()));
        let (intervals, white_draws, flicker_draws, decimation) = match noise {
            None => (1, 0, 0, 1),
            Some(c) => {
                let h = c.sample_period();
                let decimation = c.flicker_decimation();
                let band = FlickerBand::new(FLICKER_BAND.0, FLICKER_BAND.1);
                let poles = FlickerNoise::new(1.0, band, h * decimation as f64, 0, 0)?
                    .corner_frequencies()
                    .len();
                let sources =
                    usize::from(c.bias_instability > 0.0) + usize::from(c.nco_phase_noise > 0.0);
                ((STEP / h).round() as usize, 6, sources * poles, decimation)
            }
        };
        Ok(LimitKernel {
            phi,
            gamma,
            g0,
            g1,
            y: [0.0; N],
            k: 0,
            intervals,
            rng: NoiseRng::new(1, 0),
            white_draws,
            flicker_draws,
            decimation,
            interval: 0,
        })
    }

    fn run(&mut self, steps: usize) -> f64 {
        let start = Instant::now();
        let mut acc = 0.0;
        let m = self.intervals;
        for _ in 0..steps {
            let t = self.k as f64 * STEP;
            let (r0, r1) = (rate_at(t), rate_at(t + STEP));
            let dr = (r1 - r0) / m as f64;
            for j in 0..m {
                let mut y = matvec(&self.phi, &self.y);
                let u0 = r0 + dr * j as f64;
                for i in 0..N {
                    y[i] += self.g0[i] * u0 + self.g1[i] * dr;
                }
                if self.white_draws > 0 {
                    let mut n = [0.0; NOISE_INPUTS];
                    for v in n.iter_mut().take(self.white_draws) {
                        *v = self.rng.standard_normal();
                    }
                    if self.interval.is_multiple_of(self.decimation) {
                        for _ in 0..self.flicker_draws {
                            n[6] += self.rng.standard_normal();
                        }
                    }
                    self.interval += 1;
                    for (g, nv) in self.gamma.iter().zip(n) {
                        for i in 0..N {
                            y[i] += g[i] * nv;
                        }
                    }
                }
                self.y = y;
            }
            acc += black_box(self.y[4]) * 0.5;
            self.k += 1;
        }
        black_box(acc);
        start.elapsed().as_secs_f64() / steps as f64
    }
}

/// Medians of the four kernels over interleaved rounds (ns per step) and of the two ratios.
struct KernelFigures {
    envelope: f64,
    noise: f64,
    limit: f64,
    limit_noise: f64,
    ratio: f64,
    noise_ratio: f64,
}

fn kernels(a: &Args, noise: &NoiseConfig) -> Result<KernelFigures, Box<dyn std::error::Error>> {
    let mut quiet = GyroKernel::new(GyroConfig::default())?;
    let mut noisy = GyroKernel::new(GyroConfig {
        noise: *noise,
        ..GyroConfig::default()
    })?;
    let mut limit = LimitKernel::new(None)?;
    let mut limit_noise = LimitKernel::new(Some(noise))?;
    // Warm-up: caches, branch predictors, the first steps' set-up.
    quiet.run(a.chunk)?;
    noisy.run(a.chunk)?;
    limit.run(a.chunk);
    limit_noise.run(a.chunk);
    let mut t = [const { Vec::new() }; 4];
    for r in 0..a.rounds {
        for k in 0..4 {
            let which = (r + k) % 4;
            let s = match which {
                0 => quiet.run(a.chunk)?,
                1 => noisy.run(a.chunk)?,
                2 => limit.run(a.chunk),
                _ => limit_noise.run(a.chunk),
            };
            t[which].push(s * 1e9);
        }
    }
    let ratios =
        |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x / y).collect() };
    Ok(KernelFigures {
        envelope: median(&t[0]),
        noise: median(&t[1]),
        limit: median(&t[2]),
        limit_noise: median(&t[3]),
        ratio: median(&ratios(&t[0], &t[2])),
        noise_ratio: median(&ratios(&t[1], &t[3])),
    })
}

/// `Gyro::new` through the end of its first step, outputs read (µs; median of `n`).
fn setup_us(n: usize) -> Result<f64, gyro::GyroError> {
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        let start = Instant::now();
        let mut g = Gyro::new(GyroConfig::default(), Inputs::default())?;
        g.set_input_derivative(Input::Rate, (rate_at(STEP) - rate_at(0.0)) / STEP)?;
        g.advance(STEP)?;
        black_box(g.outputs());
        v.push(start.elapsed().as_secs_f64() * 1e6);
        drop(black_box(g));
    }
    Ok(median(&v))
}

fn rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = s.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Memory of one `Gyro` with every noise source on after its first step: the growth of the
/// resident set over `n` live instances (Linux), or the inline size where that cannot be read.
fn bytes_per_instance(noise: &NoiseConfig, n: usize) -> Result<f64, gyro::GyroError> {
    let cfg = GyroConfig {
        noise: *noise,
        ..GyroConfig::default()
    };
    let before = rss_bytes();
    let mut keep = Vec::with_capacity(n);
    for _ in 0..n {
        let mut g = Gyro::new(cfg.clone(), Inputs::default())?;
        g.advance(STEP)?;
        keep.push(g);
    }
    let grown = match (before, rss_bytes()) {
        (Some(a), Some(b)) if b > a => (b - a) as f64 / n as f64,
        _ => std::mem::size_of::<Gyro>() as f64,
    };
    drop(black_box(keep));
    Ok(grown)
}

/// FMI-layer overhead (%): the packaged FMU's three C calls a step against the same work on
/// `Gyro`, alternating chunks of `chunk` steps (which side goes first alternates), median of
/// the pair ratios after warm-up pairs. The two sides integrate the same trajectory (checked).
fn fmu_overhead_pct(
    path: &PathBuf,
    pairs: usize,
    chunk: usize,
) -> Result<f64, Box<dyn std::error::Error>> {
    let fmu = fmi_host::Fmu::open(path)?;
    let quiet = fmi_host::InstanceOptions {
        logging_on: false,
        ..fmi_host::InstanceOptions::default()
    };
    let mut inst = fmu.instantiate("bench", quiet)?;
    inst.setup_experiment(None, 0.0, None)?;
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()?;
    let rate = inst.handle("rate")?.value_reference;
    let est = inst.handle("rate_estimate")?.value_reference;
    let f = fmu.functions();
    let c = inst.component_ptr();
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default())?;
    let (mut t, mut out, mut acc) = (0.0, [0.0], 0.0);
    let mut via_fmi = |k0: usize| -> Result<f64, String> {
        let start = Instant::now();
        for k in k0..k0 + chunk {
            let v = [rate_at(k as f64 * STEP)];
            // SAFETY: `c` is the live component of `inst`, initialized (stepComplete), so
            // these calls are legal; each array holds the one element its count says.
            let ok = unsafe {
                (f.set_real)(c, [rate].as_ptr(), 1, v.as_ptr()) == 0
                    && (f.do_step)(c, t, STEP, 1) == 0
                    && (f.get_real)(c, [est].as_ptr(), 1, out.as_mut_ptr()) == 0
            };
            if !ok {
                return Err(format!(
                    "an FMI call of {} failed at step {k}",
                    path.display()
                ));
            }
            t += STEP;
        }
        Ok(start.elapsed().as_secs_f64())
    };
    let mut direct = |k0: usize| -> Result<f64, gyro::GyroError> {
        let start = Instant::now();
        for k in k0..k0 + chunk {
            g.set_input(Input::Rate, rate_at(k as f64 * STEP))?;
            g.advance(STEP)?;
            acc += black_box(g.outputs()).rate_estimate;
        }
        Ok(start.elapsed().as_secs_f64())
    };
    let warm = 4;
    let mut ratios = Vec::with_capacity(pairs);
    for p in 0..pairs + warm {
        let k0 = p * chunk;
        let (a, b) = if p % 2 == 0 {
            let a = via_fmi(k0)?;
            (a, direct(k0)?)
        } else {
            let b = direct(k0)?;
            (via_fmi(k0)?, b)
        };
        if p >= warm {
            ratios.push(a / b);
        }
    }
    black_box(acc);
    let last = g.outputs().rate_estimate;
    if out[0] != last {
        return Err(format!(
            "rate_estimate via {} ({:e}) differs from the direct Gyro's ({last:e}): not the same work (a package of another build? run `cargo xtask fmu`)",
            path.display(),
            out[0]
        )
        .into());
    }
    Ok((median(&ratios) - 1.0) * 100.0)
}

fn load_average() -> Option<String> {
    let s = std::fs::read_to_string("/proc/loadavg").ok()?;
    Some(s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

/// Run the benchmark and print it.
pub fn run(a: &Args) -> CmdResult {
    if a.rounds == 0 || a.chunk == 0 {
        return Err(format!(
            "--rounds and --chunk must be positive, got {} and {}",
            a.rounds, a.chunk
        )
        .into());
    }
    let noise = NoiseConfig {
        enabled: true,
        ..NoiseConfig::default()
    };
    let load_before = load_average();
    let k = kernels(a, &noise)?;
    let setup = setup_us(51)?;
    let fmu = if a.fmu.is_file() {
        Some(fmu_overhead_pct(&a.fmu, 40, a.chunk)?)
    } else {
        None
    };
    let bytes = bytes_per_instance(&noise, 500)?;
    let realtime = STEP / (k.envelope * 1e-9);
    let noise_realtime = STEP / (k.noise * 1e-9);
    if a.json {
        let v = json!({
            "envelope_step_ns": k.envelope,
            "envelope_noise_step_ns": k.noise,
            "lti_limit_step_ns": k.limit,
            "lti_limit_noise_step_ns": k.limit_noise,
            "ratio_to_limit": k.ratio,
            "noise_ratio_to_limit": k.noise_ratio,
            "realtime_factor": realtime,
            "noise_realtime_factor": noise_realtime,
            "setup_us": setup,
            "fmu_layer_overhead_pct": fmu,
            "bytes_per_instance": bytes,
            "fmu": a.fmu.display().to_string(),
            "rounds": a.rounds,
            "chunk_steps": a.chunk,
            "load_average": load_before,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "envelope closed loop, 1 ms steps, 1 Hz rate sine ({} rounds of {} steps, medians; load {})",
            a.rounds,
            a.chunk,
            load_before.as_deref().unwrap_or("unknown")
        );
        println!(
            "  noise off: {:>9.1} ns/step  limit {:>8.1} ns  ratio {:>6.2}  real-time factor {:>8.0}",
            k.envelope, k.limit, k.ratio, realtime
        );
        println!(
            "  noise on:  {:>9.1} ns/step  limit {:>8.1} ns  ratio {:>6.2}  real-time factor {:>8.0}",
            k.noise, k.limit_noise, k.noise_ratio, noise_realtime
        );
        println!("  set-up (Gyro::new to the end of the first step): {setup:.1} us");
        match fmu {
            Some(p) => println!("  FMI layer overhead ({}): {p:+.1} %", a.fmu.display()),
            None => println!(
                "  FMI layer overhead: not measured, {} is missing (run `cargo xtask fmu`, or pass --fmu)",
                a.fmu.display()
            ),
        }
        println!("  memory per instance (all noise on): {:.0} bytes", bytes);
    }
    if fmu.is_none() && a.json {
        eprintln!(
            "warning: {} is missing, fmu_layer_overhead_pct is null (run `cargo xtask fmu`, or pass --fmu)",
            a.fmu.display()
        );
    }
    Ok(())
}
