//! `eigengyro report`: the paper-reproduction report (DESIGN.md sections 5–6, issue 7).
//!
//! Writes `DIR/index.html` with PNG figures next to it and `DIR/figures.json`. Every
//! number is computed from the model, by analysis or simulation ([`figures`]); the paper's
//! values enter only the comparison table ([`table`]), each with its tolerance and whether
//! the model's value holds.
//!
//! | figure | how |
//! |---|---|
//! | scale factor | slope of the simulated settled in-phase current against 11 constant rates (Fig. 5a) |
//! | rate bandwidth | simulated rate-frequency sweep of the closed loop, −3 dB point by bisection ([`figures::rate_sweep`]); the analysis value next to it |
//! | mechanical bandwidth, motional resistance, quadrature reduction, split, TCF | [`gyro::analyze`] (modal analysis, complex solves) |
//! | Brownian noise-equivalent rate | ≥ 1 h envelope run with only Brownian noise: the −1/2 line of its ADEV at τ = 1 s, `N`, as the one-sided density `√2 N` |
//! | ARW, bias instability | ≥ 1 h run with every default noise source: three-term fit of the ADEV (white and flicker are of similar size near τ = 1 s, so no region is one term alone) |
//! | bias instability vs resolution and phase noise | 60 s runs with only the NCO phase noise, next to `|Ω_q| √(π S_φ(1 Hz))` |
//!
//! The long runs are independent and run on the machine's cores in parallel
//! ([`figures::run_parallel`]) with a progress bar each. `--quick` shortens every run so
//! the report takes seconds in a debug build (for tests); its figures are reported but
//! marked quick, and no tolerance is claimed for them.

pub mod figures;
mod html;

use std::path::{Path, PathBuf};
use std::time::Instant;

use gyro::analysis::{scale_factor_closed_form, Conditions};
use gyro::{GyroConfig, Gyroscope, NoiseConfig};
use indicatif::MultiProgress;
use serde_json::{json, Map, Value};
use solver::allan;

use super::CmdResult;
use figures::{NoiseRun, Plan};

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing): index.html, the PNG figures, figures.json.
    #[arg(long, value_name = "DIR", default_value = "target/report")]
    out: PathBuf,
    /// Short runs (seconds in a debug build, for tests): figures are reported but marked
    /// quick, and their tolerances are not claimed.
    #[arg(long)]
    quick: bool,
    /// Seed of every noise source.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The model rejected something.
    #[error("model: {0}")]
    Gyro(#[from] gyro::GyroError),
    /// Modal analysis failed.
    #[error("modal analysis: {0}")]
    Modal(#[from] solver::modal::ModalError),
    /// An Allan deviation or one of its reads failed.
    #[error("Allan deviation: {0}")]
    Allan(#[from] allan::AllanError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::commands::plots::PlotError),
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// JSON encoding failed.
    #[error("figures.json: {0}")]
    Json(#[from] serde_json::Error),
    /// A worker thread ended without a result (it panicked).
    #[error("a simulation thread ended without a result")]
    Worker,
    /// The seed does not travel exactly as a parameter value.
    #[error("--seed {0} is larger than {max}", max = gyro::noise_model::NoiseConfig::MAX_SEED)]
    Seed(u64),
}

/// How a model value is judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// Within `rel` of `target`.
    Relative {
        /// The paper's value.
        target: f64,
        /// Relative tolerance.
        rel: f64,
    },
    /// Below this (in magnitude).
    Below(f64),
}

impl Tolerance {
    /// Whether `v` satisfies it (false for a non-finite `v`).
    pub fn holds(&self, v: f64) -> bool {
        v.is_finite()
            && match *self {
                Tolerance::Relative { target, rel } => (v - target).abs() <= rel * target.abs(),
                Tolerance::Below(x) => v.abs() < x,
            }
    }

    fn describe(&self) -> String {
        match *self {
            Tolerance::Relative { target, rel } => format!("{target} ± {} %", rel * 100.0),
            Tolerance::Below(x) => format!("< {x}"),
        }
    }
}

/// Where a table figure comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The figure is (or follows one-to-one from) a parameter the paper gives.
    Input,
    /// A parameter was fitted so that the model shows the paper's figure.
    Calibrated,
    /// The model computes it from other inputs: changing those changes it (a test per row).
    Predicted,
}

impl Kind {
    /// The name in figures.json.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Calibrated => "calibrated",
            Kind::Predicted => "predicted",
        }
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Input, calibrated or predicted.
    pub kind: Kind,
    /// What it is an input from, fitted to, or predicted from.
    pub source: &'static str,
    /// Key in figures.json.
    pub key: &'static str,
    /// Figure name.
    pub figure: &'static str,
    /// The paper's value, as the paper states it.
    pub paper: &'static str,
    /// The model's value.
    pub model: f64,
    /// Unit.
    pub unit: &'static str,
    /// Tolerance (DESIGN.md section 6).
    pub tolerance: Tolerance,
    /// How the model value was obtained.
    pub how: String,
    /// The figure comes from a shortened (`--quick`) run: the tolerance is not claimed.
    pub quick: bool,
}

impl Row {
    /// Whether the model value holds.
    pub fn holds(&self) -> bool {
        self.tolerance.holds(self.model)
    }
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Results {
    plan: Plan,
    device: gyro::Figures,
    sf_closed_form_na_per_dps: f64,
    sf_line: figures::ScaleFactorLine,
    rate_sweep: figures::RateSweep,
    brownian: figures::BrownianRead,
    all_noise: figures::AllNoiseRead,
    resolution_study: Vec<figures::StudyPoint>,
    phase_study: Vec<figures::StudyPoint>,
    response: figures::TimeResponse,
    fig4: Vec<figures::StateSweep>,
    zro: figures::ZroCurve,
    thermal: figures::Thermal,
    ramps: figures::Ramps,
    reduction_curve: Vec<(f64, f64)>,
    wall_s: f64,
}

/// The comparison table.
pub fn table(r: &Results) -> Vec<Row> {
    let d = &r.device;
    let q = r.plan.quick;
    let noise_how = |what: &str, s: f64| format!("{what}; {s:.0} s simulated");
    vec![
        Row {
            key: "scale_factor_nA_per_dps",
            kind: Kind::Predicted,
            source: "R_m, Q of the sense mode, A_g, V_d, eta_s/eta_d (inputs) through the closed loop",
            figure: "scale factor (Fig. 5a)",
            paper: "1.62 simulated (1.57 measured)",
            model: r.sf_line.slope,
            unit: "nA/(deg/s)",
            tolerance: Tolerance::Relative { target: 1.62, rel: 0.02 },
            how: format!(
                "slope of the simulated settled in-phase sense current over ±100 deg/s (closed form {:.4}, analysis {:.4})",
                r.sf_closed_form_na_per_dps, d.scale_factor_na_per_dps
            ),
            quick: false,
        },
        Row {
            key: "bandwidth_hz",
            kind: Kind::Predicted,
            source: "Q of the sense mode and f0 (inputs) through the closed loop's rate transfer",
            figure: "mode-matched rate bandwidth",
            paper: "≈ 250 (f0/2Q)",
            model: r.rate_sweep.bandwidth_hz,
            unit: "Hz",
            tolerance: Tolerance::Relative { target: 250.0, rel: 0.03 },
            how: format!(
                "simulated rate-frequency sweep of the closed loop (envelope, sinusoidal rate, single-bin DFT): −3 dB point by bisection, ±0.5 Hz; the analysis of the rate transfer gives {:.2} Hz (the 1 kHz output filter takes ~0.2 % off the gain at 250 Hz)",
                d.bandwidth_hz
            ),
            quick: false,
        },
        Row {
            key: "mechanical_bandwidth_hz",
            kind: Kind::Predicted,
            source: "Q of the drive mode and f0 (inputs)",
            figure: "mechanical bandwidth",
            paper: "500 (f0/Q)",
            model: d.mechanical_bandwidth_hz,
            unit: "Hz",
            tolerance: Tolerance::Relative { target: 500.0, rel: 0.03 },
            how: "analysis: half-power width of the drive admittance".into(),
            quick: false,
        },
        Row {
            key: "brownian_noise_deg_per_h_rthz",
            kind: Kind::Predicted,
            source: "4 k_B T c_s with T, Q, R_m, A_g, V_d (inputs): fluctuation-dissipation",
            figure: "Brownian noise-equivalent rate (one-sided)",
            paper: "24.7",
            model: r.brownian.density_deg_h_rthz,
            unit: "(deg/h)/√Hz",
            tolerance: Tolerance::Relative { target: 24.7, rel: 0.05 },
            how: noise_how(
                &format!(
                    "Brownian noise only: −1/2 line of the ADEV (τ ≥ {} s) at τ = 1 s, N, as √2·N (closed form {:.3})",
                    figures::TAU_MIN_READ, r.brownian.closed_form_deg_h_rthz
                ),
                r.brownian.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "arw_deg_per_rth",
            kind: Kind::Calibrated,
            source: "sense_current_noise fitted to the paper's measured 0.86 deg/sqrt(h) (the Brownian share is predicted)",
            figure: "angle random walk",
            paper: "0.86 (with interface noise)",
            model: r.all_noise.arw_deg_rth,
            unit: "deg/√h",
            tolerance: Tolerance::Relative { target: 0.86, rel: 0.10 },
            how: noise_how(
                &format!(
                    "all default noise: N of the three-term ADEV fit over τ ≥ {} s (plain −1/2 line read: {:.4})",
                    figures::TAU_MIN_READ,
                    allan::units::arw_rad_per_rts_to_deg_per_rth(r.all_noise.line.value)
                ),
                r.all_noise.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "bias_instability_deg_per_h",
            kind: Kind::Calibrated,
            source: "bias_instability fitted as the remainder of the paper's 125 deg/h (the NCO phase noise on the residual quadrature is predicted: noise-budget)",
            figure: "bias instability",
            paper: "125",
            model: r.all_noise.bi_deg_h,
            unit: "deg/h",
            tolerance: Tolerance::Relative { target: 125.0, rel: 0.20 },
            how: noise_how(
                &format!(
                    "all default noise: B of the same fit (plain flat-minimum/0.664 read: {:.1} at τ = {:.3} s)",
                    allan::units::rad_per_s_to_deg_per_h(r.all_noise.floor.bias_instability),
                    r.all_noise.floor.tau
                ),
                r.all_noise.duration_s,
            ),
            quick: q,
        },
        Row {
            key: "quadrature_reduction_db",
            kind: Kind::Calibrated,
            source: "alpha_resolution 1/200 fitted to the paper's ~35 dB (the curve against the resolution is predicted)",
            figure: "quadrature reduction by eigenmode operation",
            paper: "≈ 35",
            model: d.quadrature_reduction_db,
            unit: "dB",
            tolerance: Tolerance::Relative { target: 35.0, rel: 3.0 / 35.0 },
            how: format!(
                "analysis: zero-rate output at α = 1 over its RMS over the quantization cell of the default alpha_resolution ({}) around the closed-form α; exact coefficients give {:.0} dB; the curve against the resolution is in figures.json",
                gyro::electronics::DEFAULT_ALPHA_RESOLUTION, d.quadrature_reduction_exact_db
            ),
            quick: false,
        },
        Row {
            key: "split_as_fabricated_ppm",
            kind: Kind::Input,
            source: "split_ppm = 107 (the paper's measured split)",
            figure: "frequency split as fabricated",
            paper: "107",
            model: d.split_ppm,
            unit: "ppm",
            tolerance: Tolerance::Relative { target: 107.0, rel: 0.01 },
            how: "analysis: modal analysis of (M, K) as fabricated (the 1 % tolerance is ours: the split is an input parameter, so this checks the modal analysis)".into(),
            quick: false,
        },
        Row {
            key: "split_after_tuning_ppm",
            kind: Kind::Predicted,
            source: "the closed-form tuning at the quantized alpha and tuning gain (alpha_resolution, tuning_gain_resolution)",
            figure: "frequency split after tuning",
            paper: "tuned to < 1",
            model: d.split_after_tuning_ppm,
            unit: "ppm",
            tolerance: Tolerance::Below(1.0),
            how: "analysis: modal analysis of the tuned stiffness at the closed-form tuning gain".into(),
            quick: false,
        },
        Row {
            key: "tcf_ppm_per_K",
            kind: Kind::Input,
            source: "tcf_ppm_per_K = -12 (the paper's measured TCF)",
            figure: "temperature coefficient of frequency",
            paper: "−12",
            model: d.tcf_ppm_per_k,
            unit: "ppm/K",
            tolerance: Tolerance::Relative { target: -12.0, rel: 0.01 },
            how: format!(
                "analysis: drive-mode frequency at T ± 10 K (least-squares slope over −40…100 °C: {:.3}; 1 % is ours, DESIGN states −12 exactly)",
                r.thermal.summary.tcf_ppm_per_k
            ),
            quick: false,
        },
        Row {
            key: "motional_resistance_ohm",
            kind: Kind::Input,
            source: "motional_resistance = 1082 (the paper's simulated value), read back through the tuning loop",
            figure: "motional resistance",
            paper: "1082 simulated (≈ 1300 measured)",
            model: d.motional_resistance_ohm,
            unit: "Ω",
            tolerance: Tolerance::Relative { target: 1082.0, rel: 0.01 },
            how: "analysis: 1/|Y_d| of the drive port at the calibrated drive resonance (1 % is ours: against the paper's simulated value)".into(),
            quick: false,
        },
        Row {
            key: "drive_s21_peak_db",
            kind: Kind::Predicted,
            source: "R_m, C0, the feedthrough and the 50 ohm ports of the network analyzer",
            figure: "drive transmission at resonance (Fig. 4)",
            paper: "≈ −23 (measured, R_m ≈ 1300)",
            model: d.drive_s21_peak_db,
            unit: "dB",
            tolerance: Tolerance::Relative { target: -21.5, rel: 0.02 },
            how: "analysis: |S21| between 50 Ω ports at the drive resonance (2 Z0/(2 Z0 + R_m) = −21.5 dB for the simulated 1082 Ω; the paper_measured preset gives −22.9)".into(),
            quick: false,
        },
        Row {
            key: "split_ppm_variation",
            kind: Kind::Calibrated,
            source: "split_tc2_ppm_per_K2 fitted to the paper's 6 ppm over −40…100 °C",
            figure: "split variation over −40…100 °C (Fig. 6)",
            paper: "6",
            model: r.thermal.summary.split_ppm_variation,
            unit: "ppm",
            tolerance: Tolerance::Relative { target: 6.0, rel: 0.25 },
            how: "modal analysis of the device every 5 K".into(),
            quick: false,
        },
        Row {
            key: "q_variation_pct",
            kind: Kind::Calibrated,
            source: "q_tc_ppm_per_K fitted to the paper's 2.2 %",
            figure: "Q variation over −40…100 °C (Fig. 6)",
            paper: "2.2",
            model: r.thermal.summary.q_variation_pct,
            unit: "%",
            tolerance: Tolerance::Relative { target: 2.2, rel: 0.5 / 2.2 },
            how: "modal damping of the device every 5 K".into(),
            quick: false,
        },
        Row {
            key: "split_ppm_max_servo_on",
            kind: Kind::Predicted,
            source: "the mode-matching servo (beyond the paper) against Fig. 6's split curve",
            figure: "split through a −40 → +85 °C ramp with the servo",
            paper: "— (the paper tuned by hand)",
            model: r.ramps.on.split_ppm_max,
            unit: "ppm",
            tolerance: Tolerance::Below(0.1),
            how: format!(
                "closed loop through the ramp over {:.0} s (fixed gain: {:.2} ppm)",
                r.ramps.duration_s, r.ramps.off.split_ppm_max
            ),
            quick: q,
        },
    ]
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Compute everything (the slow part).
fn compute(plan: Plan) -> Result<Results, ReportError> {
    let started = Instant::now();
    eprintln!(
        "report: device analysis, Fig. 4 sweeps, zero-rate output, temperature{}",
        if plan.quick { " (quick)" } else { "" }
    );
    let device = figures::device_figures()?;
    let gyro = Gyroscope::new(GyroConfig::default().device)?;
    let sf_closed_form_na_per_dps =
        scale_factor_closed_form(&gyro, &Conditions::default()) * gyro::analysis::NA_PER_DPS;
    let fig4 = figures::fig4(plan.sweep_points, figures::FIG4_RESOLUTION)?;
    let zro = figures::zro()?;
    let thermal = figures::thermal()?;
    let reduction_curve = figures::reduction_curve()?;
    eprintln!(
        "report: −40 → +85 °C ramps over {} s with the servo off and on",
        plan.ramp_s
    );
    let ramps = figures::ramps(plan.ramp_s)?;
    eprintln!("report: scale-factor line and the Fig. 5b rate sequence");
    let sf_line = figures::scale_factor_line()?;
    let rate_sweep = figures::rate_sweep()?;
    let response = figures::time_response(&plan)?;

    let all = figures::all_noise_config(plan.seed);
    let brownian = GyroConfig {
        noise: NoiseConfig {
            sense_current_noise: 0.0,
            bias_instability: 0.0,
            nco_phase_noise: 0.0,
            ..all.noise
        },
        ..all.clone()
    };
    let mut runs = vec![
        NoiseRun {
            label: "Brownian noise only".into(),
            config: brownian.clone(),
            duration: plan.long_s,
        },
        NoiseRun {
            label: "all noise sources".into(),
            config: all,
            duration: plan.long_s,
        },
    ];
    let default_phase = NoiseConfig::default().nco_phase_noise;
    for &r in &figures::RESOLUTIONS {
        runs.push(NoiseRun {
            label: format!("phase noise, resolution {r}"),
            config: figures::study_config(r, default_phase, plan.seed),
            duration: plan.study_s,
        });
    }
    for &s in &figures::PHASE_NOISES {
        runs.push(NoiseRun {
            label: format!("phase noise {s:e} rad²/Hz"),
            config: figures::study_config(figures::PHASE_SWEEP_RESOLUTION, s, plan.seed),
            duration: plan.study_s,
        });
    }
    eprintln!(
        "report: {} noisy runs ({} s + {} s, then {} × {} s simulated) on {} core(s)",
        runs.len(),
        plan.long_s,
        plan.long_s,
        runs.len() - 2,
        plan.study_s,
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let series = figures::run_parallel(&runs, &MultiProgress::new())?;
    let brownian = figures::read_brownian(&series[0], &brownian, plan.long_s)?;
    let all_noise = figures::read_all_noise(&series[1], plan.long_s)?;
    let mut resolution_study = Vec::new();
    let mut phase_study = Vec::new();
    for (k, (run, s)) in runs.iter().zip(&series).enumerate().skip(2) {
        let res = run.config.electronics.alpha_resolution;
        let p = figures::read_study(
            s,
            &run.config,
            figures::reduction_at(res)?,
            device.best_alpha_in,
        )?;
        if k < 2 + figures::RESOLUTIONS.len() {
            resolution_study.push(p);
        } else {
            phase_study.push(p);
        }
    }
    Ok(Results {
        plan,
        device,
        sf_closed_form_na_per_dps,
        sf_line,
        rate_sweep,
        brownian,
        all_noise,
        resolution_study,
        phase_study,
        response,
        fig4,
        zro,
        thermal,
        ramps,
        reduction_curve,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

fn study_json(p: &figures::StudyPoint) -> Value {
    json!({
        "alpha_resolution": p.alpha_resolution,
        "alpha_error": p.alpha_error,
        "nco_phase_noise_rad2_per_hz": p.phase_noise,
        "quadrature_dps": p.quadrature.to_degrees(),
        "quadrature_reduction_db": p.quadrature_reduction_db,
        "bias_instability_simulated_deg_per_h": p.simulated_deg_h,
        "bias_instability_closed_form_deg_per_h": p.closed_form_deg_h,
    })
}

/// figures.json: the table's keys at the top level, then details.
pub fn figures_json(r: &Results, rows: &[Row], wall_s: f64) -> Value {
    let mut m = Map::new();
    for row in rows {
        m.insert(row.key.into(), json!(row.model));
    }
    let d = &r.device;
    let a = &r.all_noise;
    m.insert("eigenfrequencies_hz".into(), json!(d.eigenfrequencies_hz));
    m.insert("bandwidth_analysis_hz".into(), json!(d.bandwidth_hz));
    m.insert(
        "rate_sweep".into(),
        json!(r
            .rate_sweep
            .points
            .iter()
            .map(|(f, g)| json!({"frequency_hz": f, "gain": g}))
            .collect::<Vec<_>>()),
    );
    m.insert(
        "scale_factor_analysis_nA_per_dps".into(),
        json!(d.scale_factor_na_per_dps),
    );
    m.insert(
        "scale_factor_closed_form_nA_per_dps".into(),
        json!(r.sf_closed_form_na_per_dps),
    );
    m.insert(
        "scale_factor_nonlinearity".into(),
        json!(r.sf_line.nonlinearity),
    );
    m.insert(
        "brownian_noise_closed_form_deg_per_h_rthz".into(),
        json!(r.brownian.closed_form_deg_h_rthz),
    );
    m.insert(
        "arw_line_read_deg_per_rth".into(),
        json!(allan::units::arw_rad_per_rts_to_deg_per_rth(a.line.value)),
    );
    m.insert(
        "bias_instability_floor_read_deg_per_h".into(),
        json!(allan::units::rad_per_s_to_deg_per_h(
            a.floor.bias_instability
        )),
    );
    m.insert(
        "rate_random_walk_fit_deg_per_h_rth".into(),
        json!(allan::units::rrw_rad_per_s_rts_to_deg_per_h_rth(
            a.fit.rate_random_walk
        )),
    );
    m.insert(
        "tcf_fit_minus40_to_100C_ppm_per_K".into(),
        json!(r.thermal.summary.tcf_ppm_per_k),
    );
    let th = &r.thermal;
    m.insert(
        "temperature".into(),
        json!({
            "temperature_c": th.celsius,
            "f_drive_hz": th.modes_hz.iter().map(|f| f[0]).collect::<Vec<_>>(),
            "f_sense_hz": th.modes_hz.iter().map(|f| f[1]).collect::<Vec<_>>(),
            "split_ppm": th.split_ppm,
            "q_drive": th.q.iter().map(|q| q[0]).collect::<Vec<_>>(),
            "q_sense": th.q.iter().map(|q| q[1]).collect::<Vec<_>>(),
            "insertion_loss_db": th.insertion_loss_db,
            "tcf_ppm_per_K": th.summary.tcf_ppm_per_k,
            "split_ppm_variation": th.summary.split_ppm_variation,
            "q_variation_pct": th.summary.q_variation_pct,
            "q_difference_pct_max": th.summary.q_difference_pct_max,
            "paper": {"tcf_ppm_per_K": -12.0, "split_ppm_variation": 6.0, "q_variation_pct": 2.2,
                      "q_difference_pct_max": 3.2, "insertion_loss_variation_pct": 0.6},
        }),
    );
    let ramp = |x: &gyro::temperature::Ramp| {
        json!({
            "split_ppm_max": x.split_ppm_max,
            "bias_drift_dph": x.bias_drift_dph,
            "scale_factor_drift_pct": x.scale_factor_drift_pct,
            "time_s": x.samples.iter().map(|s| s.time).collect::<Vec<_>>(),
            "split_ppm": x.samples.iter().map(|s| s.split_ppm).collect::<Vec<_>>(),
        })
    };
    m.insert(
        "temperature_ramp".into(),
        json!({"duration_s": r.ramps.duration_s, "from_c": -40.0, "to_c": 85.0,
               "servo_off": ramp(&r.ramps.off), "servo_on": ramp(&r.ramps.on)}),
    );
    m.insert(
        "quadrature_reduction_vs_alpha_resolution".into(),
        Value::Array(
            r.reduction_curve
                .iter()
                .map(|(res, db)| json!({"alpha_resolution": res, "quadrature_reduction_db": db}))
                .collect(),
        ),
    );
    m.insert("drive_s21_peak_db".into(), json!(d.drive_s21_peak_db));
    m.insert("kinetic_energy_nJ".into(), json!(d.kinetic_energy * 1e9));
    m.insert(
        "time_response_rms_error_dps".into(),
        json!(r.response.rms_error_dps),
    );
    m.insert(
        "time_response_segments".into(),
        Value::Array(
            r.response
                .segments
                .iter()
                .map(|(s, g, l)| {
                    json!({"amplitude_dps": s.amplitude_dps, "frequency_hz": s.frequency_hz,
                           "duration_s": s.duration_s, "gain": g, "phase_lag_deg": l})
                })
                .collect(),
        ),
    );
    m.insert(
        "bias_instability_vs_alpha_resolution".into(),
        Value::Array(r.resolution_study.iter().map(study_json).collect()),
    );
    m.insert(
        "bias_instability_vs_phase_noise".into(),
        Value::Array(r.phase_study.iter().map(study_json).collect()),
    );
    m.insert(
        "table".into(),
        Value::Array(
            rows.iter()
                .map(|row| {
                    json!({
                        "key": row.key, "figure": row.figure, "paper": row.paper,
                        "kind": row.kind.name(), "source": row.source,
                        "model": row.model, "unit": row.unit,
                        "tolerance": row.tolerance.describe(), "holds": row.holds(),
                        "quick": row.quick, "how": row.how,
                    })
                })
                .collect(),
        ),
    );
    m.insert(
        "run".into(),
        json!({
            "quick": r.plan.quick,
            "seed": r.plan.seed,
            "long_run_simulated_s": r.plan.long_s,
            "study_run_simulated_s": r.plan.study_s,
            "brownian_run_wall_s": r.brownian.wall_s,
            "all_noise_run_wall_s": a.wall_s,
            "step_s": figures::STEP,
            "series_interval_s": figures::TAU0,
            "report_wall_time_s": wall_s,
        }),
    );
    Value::Object(m)
}

/// `eigengyro report`.
pub fn run(a: &Args) -> CmdResult {
    let started = Instant::now();
    if a.seed > NoiseConfig::MAX_SEED {
        return Err(ReportError::Seed(a.seed).into());
    }
    let plan = if a.quick {
        Plan::quick(a.seed)
    } else {
        Plan::full(a.seed)
    };
    std::fs::create_dir_all(&a.out).map_err(io(&a.out))?;
    let results = compute(plan)?;
    eprintln!("report: drawing the figures");
    let pngs = html::draw_all(&a.out, &results)?;
    let rows = table(&results);
    let wall_s = started.elapsed().as_secs_f64();
    let json_path = a.out.join("figures.json");
    let text = serde_json::to_string_pretty(&figures_json(&results, &rows, wall_s))?;
    std::fs::write(&json_path, text).map_err(io(&json_path))?;
    let index = a.out.join("index.html");
    std::fs::write(&index, html::page(&results, &rows, &pngs, wall_s)).map_err(io(&index))?;
    for row in &rows {
        let verdict = match (row.holds(), row.quick) {
            (_, true) => "quick",
            (true, false) => "holds",
            (false, false) => "DOES NOT HOLD",
        };
        eprintln!(
            "  {:<46} {:>14.6} {:<12} paper {:<34} {}",
            row.figure, row.model, row.unit, row.paper, verdict
        );
    }
    eprintln!(
        "report: wrote {} and {} in {:.1} s",
        index.display(),
        json_path.display(),
        wall_s
    );
    Ok(())
}
