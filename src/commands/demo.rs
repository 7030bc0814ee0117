//! `eigengyro demo`: the gyro in a car. A lane change co-simulated through our own
//! master (`fmi-host`), then a CSV, a plot and a summary of how well the gyro follows.
//!
//! **Set-up.** Two FMUs from `--fmu-dir` (default `target/fmu`, written by
//! `cargo xtask fmu`): `VehicleYaw` (linear single-track car, scenario
//! `double_lane_change`) and `EigenGyro` (the closed-loop gyro, `envelope`
//! fidelity), one instance each, `VehicleYaw.yaw_rate → EigenGyro.rate`, a fixed
//! communication step `h` (default 0.1 ms) with Jacobi ordering, so the gyro holds
//! `r(t_n)` over `[t_n, t_n + h]`. `--set INSTANCE.NAME=VALUE` (the same form as
//! `eigengyro run`) overrides any parameter, the demo's own defaults
//! ([`DEFAULT_SETTINGS`]) included.
//!
//! **Noise.** The gyro's noise model (Brownian force, sense-amplifier current noise,
//! flicker bias, demodulation phase noise; `EigenGyro.noise`, [`NOISE_PARAMETER`]) is on in
//! the demo: when the FMU declares the switch, the demo sets it to `true` unless `--set`
//! says otherwise (`--set EigenGyro.noise=false` for the noise-free run; an FMU without
//! the switch runs noise-free and the summary says so). With noise the error has, besides
//! the delay term below, the white rate noise of the 250 Hz channel (0.86 deg/√h ARW is
//! a one-sided 73 deg/h/√Hz: about 0.4 deg/s RMS through the channel's ≈ 390 Hz noise
//! bandwidth and the 1 kHz filter) and a slowly wandering bias (125 deg/h instability).
//!
//! **Outputs** in `--out` (default `target/demo`): `lane_change.csv` (time, true yaw
//! rate, estimate, error, lateral acceleration, road-wheel angle, quadrature; angles
//! and rates in degrees), `lane_change.png` (two panels: truth against estimate, and
//! the error) and a summary on standard output ([`metrics`]): RMS and peak error,
//! bias after [`SETTLE`], the best-fit delay, the wall time against the simulated
//! time.
//!
//! **What to expect.** The rate channel of the mode-matched gyro is first order with
//! `τ = 2Q/ω₀ = Q/(π f₀)` (0.637 ms, the 250 Hz rate bandwidth `1/(2πτ)`), followed by
//! the demodulator's 2nd-order Butterworth low-pass at `f_c`, whose group delay at DC
//! is `√2/(2π f_c)` (0.225 ms at 1 kHz). The master's hold adds `h/2`. A lane change
//! lives far below 250 Hz, so the chain acts as a pure delay
//! `d = τ + √2/(2π f_c) + h/2` and the error is `e(t) ≈ −d · ṙ(t)`: its peak is
//! `d · max |ṙ|`. The summary prints `d` next to the fitted delay.

mod metrics;
mod plot;

use std::fs::File;
use std::io::{self, BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fmi_host::{
    CoSimulation, Echo, Experiment, Fmu, HostError, InstanceOptions, MasterError, Recorder,
    RunSummary, Value,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::CmdResult;
pub use metrics::{compare, Metrics, MetricsError};
pub use plot::PlotError;

/// Instance name of the vehicle (and stem of its `.fmu`).
pub const VEHICLE: &str = "VehicleYaw";
/// Instance name of the gyro (and stem of its `.fmu`).
pub const GYRO: &str = "EigenGyro";

/// The demo's own parameter values, applied first; `--set` overrides them.
pub const DEFAULT_SETTINGS: &[(&str, &str)] = &[
    ("VehicleYaw.scenario", "double_lane_change"),
    ("EigenGyro.fidelity", "envelope"),
];

/// The gyro's noise switch: `(instance, Boolean parameter)`. Set to `true`
/// when the FMU has it; today's FMU does not, see [`Noise::NotModelled`].
pub const NOISE_PARAMETER: (&str, &str) = (GYRO, "noise");

/// Errors are compared from this time on (s). The gyro starts locked at its
/// operating point (`start_locked`), so only the demodulator filters' start could
/// differ; 10 ms is about 15 τ.
pub const SETTLE: f64 = 0.01;

/// The delay fit searches `±MAX_DELAY` (s): far above the expected ≈ 1 ms, far
/// below the manoeuvre's 2 s period.
pub const MAX_DELAY: f64 = 0.05;

/// Errors of the demo.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// An FMU file is missing.
    #[error("{} not found: build the FMUs with `cargo xtask fmu` (or point --fmu-dir at a directory with VehicleYaw.fmu and EigenGyro.fmu)", path.display())]
    MissingFmu {
        /// The expected path.
        path: PathBuf,
    },
    /// A `--set` argument without `INSTANCE.NAME=VALUE` form.
    #[error("--set {text:?}: expected INSTANCE.NAME=VALUE, e.g. EigenGyro.split_ppm=50 or VehicleYaw.speed=30")]
    BadSetting {
        /// The argument.
        text: String,
    },
    /// Stop time or step.
    #[error("--stop {stop} and --step {step}: both must be positive and finite, the step at most the stop time")]
    BadTimes {
        /// Stop time.
        stop: f64,
        /// Step.
        step: f64,
    },
    /// Loading an FMU or a call outside the time loop.
    #[error(transparent)]
    Host(#[from] HostError),
    /// Set-up or run of the co-simulation.
    #[error(transparent)]
    Master(#[from] MasterError),
    /// An output the demo records is not in the FMU.
    #[error("{instance} has no Real output {variable:?}, which the demo records (is {instance}.fmu ours?)")]
    MissingOutput {
        /// The instance.
        instance: &'static str,
        /// The variable.
        variable: &'static str,
    },
    /// The comparison.
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    /// Writing a file.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// Drawing the plot.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory with VehicleYaw.fmu and EigenGyro.fmu (written by `cargo xtask fmu`).
    #[arg(long, value_name = "DIR", default_value = "target/fmu")]
    fmu_dir: PathBuf,
    /// Directory for lane_change.csv and lane_change.png (created if missing).
    #[arg(long, value_name = "DIR", default_value = "target/demo")]
    out: PathBuf,
    /// Simulated time (s); the double lane change runs from 1 s to 6 s.
    #[arg(long, value_name = "T", default_value_t = 8.0)]
    stop: f64,
    /// Communication step (s); the gyro holds the yaw rate over a step, which adds
    /// half a step to the delay.
    #[arg(long, value_name = "H", default_value_t = 1e-4)]
    step: f64,
    /// Set a parameter of either FMU before initialization, e.g.
    /// `--set EigenGyro.split_ppm=50`, `--set VehicleYaw.speed=30`,
    /// `--set EigenGyro.fidelity=carrier` (repeatable; overrides the demo's defaults).
    #[arg(long = "set", value_name = "INSTANCE.NAME=VALUE")]
    set: Vec<String>,
}

/// One lane-change co-simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneChange {
    /// `VehicleYaw.fmu`.
    pub vehicle_fmu: PathBuf,
    /// `EigenGyro.fmu`.
    pub gyro_fmu: PathBuf,
    /// `(INSTANCE.NAME, VALUE)` given by the user, applied after [`DEFAULT_SETTINGS`].
    pub settings: Vec<(String, String)>,
    /// Stop time (s).
    pub stop: f64,
    /// Communication step (s).
    pub step: f64,
}

impl LaneChange {
    /// The demo on the FMUs in `dir`, with the default 8 s and 0.1 ms step.
    pub fn in_dir(dir: &Path) -> Self {
        LaneChange {
            vehicle_fmu: dir.join(format!("{VEHICLE}.fmu")),
            gyro_fmu: dir.join(format!("{GYRO}.fmu")),
            settings: Vec::new(),
            stop: 8.0,
            step: 1e-4,
        }
    }
}

/// Whether the gyro's noise was on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Noise {
    /// The FMU has the noise switch and it was on.
    On,
    /// The FMU has it and `--set` turned it off.
    Off,
    /// The FMU declares no noise switch (one built before the noise model): the run is
    /// noise-free.
    NotModelled,
}

/// The recorded signals, SI units, one sample per communication point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Time (s).
    pub time: Vec<f64>,
    /// `VehicleYaw.yaw_rate` (rad/s).
    pub yaw_rate: Vec<f64>,
    /// `EigenGyro.rate_estimate` (rad/s).
    pub rate_estimate: Vec<f64>,
    /// `VehicleYaw.lateral_acceleration` (m/s²).
    pub lateral_acceleration: Vec<f64>,
    /// `VehicleYaw.steering_angle`, the road-wheel angle (rad).
    pub steering_angle: Vec<f64>,
    /// `EigenGyro.quadrature_estimate` (rad/s).
    pub quadrature_estimate: Vec<f64>,
}

/// The columns the demo records, with where each goes.
const RECORDED: [(&str, &str); 5] = [
    (VEHICLE, "yaw_rate"),
    (GYRO, "rate_estimate"),
    (VEHICLE, "lateral_acceleration"),
    (VEHICLE, "steering_angle"),
    (GYRO, "quadrature_estimate"),
];

impl Trace {
    fn series_mut(&mut self, i: usize) -> &mut Vec<f64> {
        match i {
            0 => &mut self.yaw_rate,
            1 => &mut self.rate_estimate,
            2 => &mut self.lateral_acceleration,
            3 => &mut self.steering_angle,
            _ => &mut self.quadrature_estimate,
        }
    }
}

/// Figures read back from the instances after the run, for the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    /// `VehicleYaw.speed` (m/s).
    pub speed: f64,
    /// `VehicleYaw.scenario` item name.
    pub scenario: String,
    /// `EigenGyro.fidelity` item name.
    pub fidelity: String,
    /// `EigenGyro.quality_factor`.
    pub quality_factor: f64,
    /// `EigenGyro.f0` (Hz).
    pub f0: f64,
    /// `EigenGyro.lpf_cutoff_hz` (Hz).
    pub lpf_cutoff_hz: f64,
}

impl Parameters {
    /// `τ = 2Q/ω₀ = Q/(π f₀)` (s): the mode-matched rate channel's time constant.
    pub fn tau(&self) -> f64 {
        self.quality_factor / (std::f64::consts::PI * self.f0)
    }

    /// Group delay at DC of the 2nd-order Butterworth low-pass, `√2/(2π f_c)` (s).
    pub fn lpf_delay(&self) -> f64 {
        std::f64::consts::SQRT_2 / (2.0 * std::f64::consts::PI * self.lpf_cutoff_hz)
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The signals.
    pub trace: Trace,
    /// The gyro's noise.
    pub noise: Noise,
    /// Parameters in effect.
    pub parameters: Parameters,
    /// The master's account.
    pub summary: RunSummary,
    /// Wall time of the co-simulation (loading excluded).
    pub wall: Duration,
}

impl Outcome {
    /// The delay a first-order picture predicts: `τ + √2/(2π f_c) + h/2` (s).
    pub fn expected_delay(&self, step: f64) -> f64 {
        self.parameters.tau() + self.parameters.lpf_delay() + 0.5 * step
    }
}

/// Fills a [`Trace`] from the master's rows, reporting the time to `progress`.
struct TraceRecorder<'a> {
    columns: [usize; 5],
    trace: Trace,
    progress: &'a mut dyn FnMut(f64),
}

impl Recorder for TraceRecorder<'_> {
    fn start(&mut self, _columns: &[String]) -> io::Result<()> {
        self.trace = Trace::default();
        Ok(())
    }

    fn record(&mut self, time: f64, values: &[Value]) -> io::Result<()> {
        self.trace.time.push(time);
        for (i, &c) in self.columns.iter().enumerate() {
            match values.get(c) {
                Some(Value::Real(x)) => self.trace.series_mut(i).push(*x),
                other => {
                    return Err(io::Error::other(format!(
                        "column {}.{} holds {other:?}, not a Real",
                        RECORDED[i].0, RECORDED[i].1
                    )))
                }
            }
        }
        (self.progress)(time);
        Ok(())
    }
}

/// Split `INSTANCE.NAME=VALUE`.
pub fn parse_setting(text: &str) -> Result<(String, String), DemoError> {
    let bad = || DemoError::BadSetting {
        text: text.to_owned(),
    };
    let (name, value) = text.split_once('=').ok_or_else(bad)?;
    let name = name.trim();
    match name.split_once('.') {
        Some((i, v)) if !i.is_empty() && !v.is_empty() => Ok((name.to_owned(), value.to_owned())),
        _ => Err(bad()),
    }
}

/// The demo's defaults with `user` applied on top (a repeated name: the last wins).
fn merged_settings(user: &[(String, String)]) -> Vec<(String, String)> {
    let mut all: Vec<(String, String)> = DEFAULT_SETTINGS
        .iter()
        .map(|&(n, v)| (n.to_owned(), v.to_owned()))
        .collect();
    for (n, v) in user {
        all.retain(|(m, _)| m != n);
        all.push((n.clone(), v.clone()));
    }
    all
}

fn enum_item(sim: &mut CoSimulation, instance: &str, name: &str) -> Result<String, DemoError> {
    let i = sim
        .instance_mut(instance)
        .ok_or_else(|| MasterError::UnknownInstance {
            reference: format!("{instance}.{name}"),
            instances: vec![VEHICLE.into(), GYRO.into()],
        })?;
    let value = i.get_integer_by_name(name)?;
    let var = i.variable(name)?.clone();
    Ok(i.description()
        .enumeration_type(&var)
        .and_then(|e| e.item_by_value(value))
        .map_or_else(|| value.to_string(), |item| item.name.clone()))
}

fn real(sim: &mut CoSimulation, instance: &str, name: &str) -> Result<f64, DemoError> {
    let i = sim
        .instance_mut(instance)
        .ok_or_else(|| MasterError::UnknownInstance {
            reference: format!("{instance}.{name}"),
            instances: vec![VEHICLE.into(), GYRO.into()],
        })?;
    Ok(i.get_real_by_name(name)?)
}

/// Load both FMUs, connect, apply the settings, run, read the parameters back.
/// `progress` gets the time of every communication point.
pub fn co_simulate(
    setup: &LaneChange,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome, DemoError> {
    let (stop, step) = (setup.stop, setup.step);
    if !(stop.is_finite() && step.is_finite() && stop > 0.0 && step > 0.0 && step <= stop) {
        return Err(DemoError::BadTimes { stop, step });
    }
    for path in [&setup.vehicle_fmu, &setup.gyro_fmu] {
        if !path.is_file() {
            return Err(DemoError::MissingFmu { path: path.clone() });
        }
    }
    // Debug logging off (FMUs still report warnings and errors): with it on, an FMU may log
    // every call, which costs more than the step itself at this step size.
    let options = InstanceOptions {
        echo: Echo::Warnings,
        logging_on: false,
        ..InstanceOptions::default()
    };
    let mut sim = CoSimulation::new();
    sim.add(VEHICLE, &Fmu::open(&setup.vehicle_fmu)?, options)?;
    sim.add(GYRO, &Fmu::open(&setup.gyro_fmu)?, options)?;
    sim.connect("VehicleYaw.yaw_rate", "EigenGyro.rate")?;

    let settings = merged_settings(&setup.settings);
    let (noise_instance, noise_var) = NOISE_PARAMETER;
    let noise_name = format!("{noise_instance}.{noise_var}");
    let has_noise = sim
        .instance(noise_instance)
        .and_then(|i| i.variable(noise_var).ok())
        .is_some();
    for (name, value) in &settings {
        sim.set(name, value)?;
    }
    let noise = match settings.iter().rev().find(|(n, _)| *n == noise_name) {
        _ if !has_noise => Noise::NotModelled,
        Some((_, v)) if matches!(v.trim(), "false" | "0") => Noise::Off,
        Some(_) => Noise::On,
        None => {
            // The demo runs with the gyro's noise on unless told otherwise.
            sim.set(&noise_name, "true")?;
            Noise::On
        }
    };

    let columns = sim.columns();
    let mut index = [0usize; 5];
    for (slot, &(instance, variable)) in index.iter_mut().zip(&RECORDED) {
        let full = format!("{instance}.{variable}");
        *slot = columns
            .iter()
            .position(|c| *c == full)
            .ok_or(DemoError::MissingOutput { instance, variable })?;
    }
    let mut recorder = TraceRecorder {
        columns: index,
        trace: Trace::default(),
        progress,
    };
    let experiment = Experiment::fixed(0.0, stop, step);
    let started = Instant::now();
    let summary = sim.run(&experiment, &mut recorder)?;
    let wall = started.elapsed();

    // Parameters after the run (fmi2Get* is allowed in the terminated state).
    let parameters = Parameters {
        speed: real(&mut sim, VEHICLE, "speed")?,
        scenario: enum_item(&mut sim, VEHICLE, "scenario")?,
        fidelity: enum_item(&mut sim, GYRO, "fidelity")?,
        quality_factor: real(&mut sim, GYRO, "quality_factor")?,
        f0: real(&mut sim, GYRO, "f0")?,
        lpf_cutoff_hz: real(&mut sim, GYRO, "lpf_cutoff_hz")?,
    };
    Ok(Outcome {
        trace: recorder.trace,
        noise,
        parameters,
        summary,
        wall,
    })
}

/// Compare the estimate with the truth from [`SETTLE`] on.
pub fn evaluate(trace: &Trace) -> Result<Metrics, MetricsError> {
    compare(
        &trace.time,
        &trace.yaw_rate,
        &trace.rate_estimate,
        SETTLE,
        MAX_DELAY,
    )
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Write the CSV: rates in deg/s, angles in deg, the acceleration in m/s².
pub fn write_csv(path: &Path, t: &Trace) -> Result<(), DemoError> {
    let io_err = |source| DemoError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = BufWriter::new(File::create(path).map_err(io_err)?);
    writeln!(
        w,
        "time_s,yaw_rate_deg_s,rate_estimate_deg_s,error_deg_s,\
         lateral_acceleration_m_s2,steering_angle_deg,quadrature_estimate_deg_s"
    )
    .map_err(io_err)?;
    for k in 0..t.time.len() {
        writeln!(
            w,
            "{},{},{},{},{},{},{}",
            t.time[k],
            t.yaw_rate[k] * DEG,
            t.rate_estimate[k] * DEG,
            (t.rate_estimate[k] - t.yaw_rate[k]) * DEG,
            t.lateral_acceleration[k],
            t.steering_angle[k] * DEG,
            t.quadrature_estimate[k] * DEG,
        )
        .map_err(io_err)?;
    }
    w.flush().map_err(io_err)
}

/// The summary printed after a run.
pub fn summary_text(setup: &LaneChange, o: &Outcome, m: &Metrics) -> String {
    let p = &o.parameters;
    let sim_time = o.trace.time.last().copied().unwrap_or(0.0);
    let wall = o.wall.as_secs_f64();
    let noise = match o.noise {
        Noise::On => "on".to_owned(),
        Noise::Off => "off (--set EigenGyro.noise=false)".to_owned(),
        Noise::NotModelled => {
            "off: this EigenGyro FMU declares no `noise` parameter (an FMU from before the noise model)"
                .to_owned()
        }
    };
    let pct = |x: f64| {
        if m.peak_truth > 0.0 {
            format!(" ({:.2} % of the peak yaw rate)", 100.0 * x / m.peak_truth)
        } else {
            String::new()
        }
    };
    let mut s = String::new();
    let mut line = |label: &str, value: String| {
        s.push_str(&format!("{label:<22}{value}\n"));
    };
    line(
        "scenario",
        format!(
            "{} at {:.1} m/s ({:.0} km/h), VehicleYaw.yaw_rate -> EigenGyro.rate",
            p.scenario,
            p.speed,
            p.speed * 3.6
        ),
    );
    line("gyro", format!("{} fidelity", p.fidelity));
    line("noise", noise);
    line(
        "co-simulation",
        format!(
            "{} steps of {} ms (Jacobi) to {} s through fmi-host",
            o.summary.steps,
            setup.step * 1e3,
            sim_time
        ),
    );
    line("peak yaw rate", format!("{:.4} deg/s", m.peak_truth * DEG));
    line(
        "RMS error",
        format!(
            "{:.5} deg/s{} after the first {} ms",
            m.rms_error * DEG,
            pct(m.rms_error),
            SETTLE * 1e3
        ),
    );
    line(
        "peak error",
        format!(
            "{:.5} deg/s{} at t = {:.3} s",
            m.peak_error * DEG,
            pct(m.peak_error),
            m.peak_error_time
        ),
    );
    match (m.delay, m.residual_rms) {
        (Some(d), Some(r)) => {
            line(
                "delay",
                format!(
                    "{:.3} ms best-fit shift; expected {:.3} ms = tau {:.3} + low-pass {:.3} + hold h/2 {:.3}",
                    d * 1e3,
                    o.expected_delay(setup.step) * 1e3,
                    p.tau() * 1e3,
                    p.lpf_delay() * 1e3,
                    0.5 * setup.step * 1e3
                ),
            );
            line(
                "after the shift",
                format!(
                    "{:.2e} deg/s RMS left (what the delay does not explain)",
                    r * DEG
                ),
            );
        }
        _ => line("delay", "n/a: the yaw rate does not vary".to_owned()),
    }
    line(
        "bias",
        format!(
            "{:.2e} deg/s (mean error after {} ms)",
            m.bias * DEG,
            SETTLE * 1e3
        ),
    );
    line(
        "wall time",
        format!(
            "{:.3} s for {} s simulated ({:.1}x real time)",
            wall,
            sim_time,
            if wall > 0.0 {
                sim_time / wall
            } else {
                f64::INFINITY
            }
        ),
    );
    s
}

/// A progress bar that appears once the run has taken a second (runs shorter than
/// that print nothing), drawn on standard error when it is a terminal.
struct Progress {
    bar: ProgressBar,
    started: Instant,
    shown: bool,
    stop: f64,
    last: u64,
}

impl Progress {
    const TICKS: u64 = 1000;

    fn new(stop: f64) -> Self {
        let bar = ProgressBar::with_draw_target(Some(Self::TICKS), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} co-simulating [{bar:40}] {percent:>3}%  t = {msg} s  eta {eta}",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress {
            bar,
            started: Instant::now(),
            shown: false,
            stop,
            last: u64::MAX,
        }
    }

    fn update(&mut self, t: f64) {
        if !self.shown && self.started.elapsed() >= Duration::from_secs(1) {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        // Truncation to a tick is the point here.
        let tick = ((t / self.stop).clamp(0.0, 1.0) * Self::TICKS as f64) as u64;
        if tick != self.last {
            self.last = tick;
            self.bar.set_position(tick);
            self.bar.set_message(format!("{t:.2}"));
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// `eigengyro demo`.
pub fn run(a: &Args) -> CmdResult {
    let mut setup = LaneChange::in_dir(&a.fmu_dir);
    setup.stop = a.stop;
    setup.step = a.step;
    setup.settings = a
        .set
        .iter()
        .map(|s| parse_setting(s))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(&a.out).map_err(|source| DemoError::Io {
        path: a.out.clone(),
        source,
    })?;
    let mut progress = Progress::new(setup.stop);
    let outcome = co_simulate(&setup, &mut |t| progress.update(t));
    progress.finish();
    let outcome = outcome?;
    let m = evaluate(&outcome.trace)?;

    let csv = a.out.join("lane_change.csv");
    write_csv(&csv, &outcome.trace)?;
    let png = a.out.join("lane_change.png");
    let t = &outcome.trace;
    let deg = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x * DEG).collect() };
    let (truth, estimate) = (deg(&t.yaw_rate), deg(&t.rate_estimate));
    let error: Vec<f64> = estimate.iter().zip(&truth).map(|(e, r)| e - r).collect();
    let p = &outcome.parameters;
    let labels = plot::Labels {
        title: format!(
            "{} at {:.0} km/h: yaw rate, VehicleYaw -> EigenGyro ({}, noise {})",
            p.scenario.replace('_', " "),
            p.speed * 3.6,
            p.fidelity,
            if outcome.noise == Noise::On {
                "on"
            } else {
                "off"
            }
        ),
        error_title: format!(
            "gyro error: RMS {:.4} deg/s, peak {:.4} deg/s{}",
            m.rms_error * DEG,
            m.peak_error * DEG,
            m.delay
                .map(|d| format!(", delay {:.3} ms", d * 1e3))
                .unwrap_or_default()
        ),
    };
    plot::draw(
        &png,
        plot::Series {
            time: &t.time,
            truth: &truth,
            estimate: &estimate,
            error: &error,
        },
        &labels,
    )?;
    print!("{}", summary_text(&setup, &outcome, &m));
    println!(
        "wrote                 {} ({} rows), {}",
        csv.display(),
        t.time.len(),
        png.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmu_dir() -> PathBuf {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .map(|p| if p.is_absolute() { p } else { root.join(p) })
            .unwrap_or_else(|| root.join("target"));
        let dir = target.join("fmu");
        for stem in [VEHICLE, GYRO] {
            let p = dir.join(format!("{stem}.fmu"));
            assert!(
                p.is_file(),
                "{} missing: run `cargo xtask fmu` first",
                p.display()
            );
        }
        dir
    }

    #[test]
    fn settings_need_an_instance_prefix() {
        assert_eq!(
            parse_setting("EigenGyro.split_ppm=50").unwrap(),
            ("EigenGyro.split_ppm".to_owned(), "50".to_owned())
        );
        for bad in ["split_ppm=50", "EigenGyro.split_ppm", ".x=1", "A.=1"] {
            assert!(
                matches!(parse_setting(bad), Err(DemoError::BadSetting { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn user_settings_override_the_defaults() {
        let m = merged_settings(&[
            ("EigenGyro.fidelity".into(), "carrier".into()),
            ("VehicleYaw.speed".into(), "30".into()),
        ]);
        assert_eq!(
            m,
            [
                (
                    "VehicleYaw.scenario".to_owned(),
                    "double_lane_change".to_owned()
                ),
                ("EigenGyro.fidelity".to_owned(), "carrier".to_owned()),
                ("VehicleYaw.speed".to_owned(), "30".to_owned()),
            ]
        );
    }

    #[test]
    fn a_missing_fmu_says_how_to_build_it() {
        let dir = tempfile::tempdir().unwrap();
        let err = co_simulate(&LaneChange::in_dir(dir.path()), &mut |_| {}).unwrap_err();
        assert!(matches!(err, DemoError::MissingFmu { .. }));
        assert!(err.to_string().contains("cargo xtask fmu"), "{err}");
        let mut bad = LaneChange::in_dir(dir.path());
        bad.step = 0.0;
        assert!(matches!(
            co_simulate(&bad, &mut |_| {}),
            Err(DemoError::BadTimes { .. })
        ));
    }

    /// The lane change through our master: the estimate is the truth delayed by the
    /// sensor's group delay.
    ///
    /// The mode-matched rate channel is first order, `τ = Q/(π f₀)` = 0.637 ms (the
    /// 250 Hz rate bandwidth `1/(2πτ)`), followed by the demodulator's 2nd-order
    /// Butterworth at 1 kHz (group delay at DC `√2/(2π f_c)` = 0.225 ms); the master's
    /// hold adds `h/2`. Together, to first order in `s`, a pure delay
    /// `d = τ + √2/(2π f_c) + h/2`, so `e(t) ≈ −d ṙ(t)`. The neglected second-order
    /// terms are of relative size `ω d` for the manoeuvre's frequencies
    /// (0.5 Hz: `π · 1e-3` ≈ 0.3 %); `ṙ` from central differences errs by
    /// `(ω h)²/6`, negligible. Bounds: the fitted delay within 3 % of `d`, the RMS
    /// and peak errors within 5 % of `d · rms(ṙ)` and `d · max|ṙ|` — both ways, so
    /// an estimate that lags more, or one that merely copies its input, fails. And
    /// with `max |ṙ|` ≈ 28 deg/s² that makes the peak error ≈ 0.03 deg/s against a
    /// 9 deg/s peak rate: the gyro follows the car.
    #[test]
    fn the_lane_change_estimate_follows_the_truth() {
        // Noise-free and without the zero-rate output of the feedthrough and the coefficient
        // grid (a bias of ~1 deg/s on the default device), the error is the delay's alone
        // and can be checked exactly.
        let mut setup = LaneChange::in_dir(&fmu_dir());
        setup.step = 5e-4;
        setup.settings = [
            ("EigenGyro.noise", "false"),
            ("EigenGyro.feedthrough_sense", "0"),
            ("EigenGyro.feedthrough_pickoff", "0"),
            ("EigenGyro.alpha_resolution", "0"),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        let mut calls = 0usize;
        let o = co_simulate(&setup, &mut |_| calls += 1).unwrap();
        let t = &o.trace;
        assert_eq!(t.time.len(), 16001);
        assert_eq!(calls, t.time.len());
        assert_eq!(o.parameters.scenario, "double_lane_change");
        assert_eq!(o.parameters.fidelity, "envelope");
        assert_eq!(o.noise, Noise::Off);
        let m = evaluate(t).unwrap();

        let d = o.expected_delay(setup.step);
        assert!((o.parameters.tau() - 0.637e-3).abs() < 1e-6);
        let fitted = m.delay.unwrap();
        assert!((fitted - d).abs() < 0.03 * d, "delay {fitted} vs {d}");

        // ṙ by central differences over the compared window.
        let first = t.time.partition_point(|&x| x < SETTLE).max(1);
        let mut sum2 = 0.0;
        let mut max_slope = 0.0f64;
        let mut n = 0.0;
        for k in first..t.time.len() - 1 {
            let slope = (t.yaw_rate[k + 1] - t.yaw_rate[k - 1]) / (t.time[k + 1] - t.time[k - 1]);
            sum2 += slope * slope;
            max_slope = max_slope.max(slope.abs());
            n += 1.0;
        }
        let rms_pred = d * (sum2 / n).sqrt();
        let peak_pred = d * max_slope;
        assert!(
            (m.rms_error - rms_pred).abs() < 0.05 * rms_pred,
            "RMS error {} vs d rms(r') {rms_pred}",
            m.rms_error
        );
        assert!(
            (m.peak_error - peak_pred).abs() < 0.05 * peak_pred,
            "peak error {} vs d max|r'| {peak_pred}",
            m.peak_error
        );
        assert!(m.peak_error < 0.01 * m.peak_truth);
        // The shift explains the error: what remains is below 5 % of it.
        assert!(m.residual_rms.unwrap() < 0.05 * m.rms_error);
        // The manoeuvre ends at rest: the mean of −d ṙ is −d (r(T) − r(t_s))/(T − t_s).
        let expected_bias =
            -d * (t.yaw_rate[t.time.len() - 1] - t.yaw_rate[first]) / (8.0 - SETTLE);
        assert!(
            (m.bias - expected_bias).abs() < 0.05 * m.rms_error,
            "bias {}",
            m.bias
        );

        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("lc.csv");
        write_csv(&csv, t).unwrap();
        let text = std::fs::read_to_string(&csv).unwrap();
        assert_eq!(text.lines().count(), t.time.len() + 1);
        let text = summary_text(&setup, &o, &m);
        assert!(text.contains("off (--set EigenGyro.noise=false)"), "{text}");
    }

    /// With the default settings the demo turns the gyro's noise on; the error is then the
    /// white rate noise of the channel: sense-amplifier noise through the 1 kHz filter and the
    /// 10 kHz hold plus Brownian noise through the 250 Hz pole as well, 0.639 deg/s RMS
    /// (computed from the PSDs; the fmpy test `test_noise_is_seeded_and_has_the_designed_level`
    /// derives it), with ~1e4 independent samples here: within a few per cent.
    #[test]
    fn the_demo_runs_with_noise_on() {
        let mut setup = LaneChange::in_dir(&fmu_dir());
        setup.step = 5e-4;
        setup.stop = 4.0;
        let o = co_simulate(&setup, &mut |_| {}).unwrap();
        assert_eq!(o.noise, Noise::On);
        let m = evaluate(&o.trace).unwrap();
        let rms = m.residual_rms.unwrap().to_degrees();
        assert!((rms / 0.639 - 1.0).abs() < 0.1, "noise RMS {rms} deg/s");
        // The delay is still found under the noise, to a few per cent.
        let d = o.expected_delay(setup.step);
        let fitted = m.delay.unwrap();
        assert!((fitted - d).abs() < 0.1 * d, "delay {fitted} vs {d}");
        let text = summary_text(&setup, &o, &m);
        assert!(text.contains("noise                 on"), "{text}");
    }

    #[test]
    fn a_setting_reaches_the_fmu_and_a_bad_one_is_named() {
        let mut setup = LaneChange::in_dir(&fmu_dir());
        setup.stop = 0.02;
        setup.step = 1e-3;
        setup.settings = vec![("VehicleYaw.speed".into(), "30".into())];
        let o = co_simulate(&setup, &mut |_| {}).unwrap();
        assert_eq!(o.parameters.speed, 30.0);
        setup.settings = vec![("EigenGyro.no_such_parameter".into(), "1".into())];
        let err = co_simulate(&setup, &mut |_| {}).unwrap_err();
        assert!(err.to_string().contains("no_such_parameter"), "{err}");
    }
}
