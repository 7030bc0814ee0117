//! `eigengyro report`: the paper-reproduction report (DESIGN.md sections 5–6, issue 7).
//!
//! Writes `DIR/index.html` with PNG figures next to it and `DIR/figures.json`. Every
//! number is computed from the model, by analysis or simulation ([`figures`]); the paper's
//! values enter only the comparison table ([`table`](results::table)), each with its tolerance and whether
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

mod error;
pub mod figures;
mod html;
mod results;

use std::path::PathBuf;
use std::time::Instant;

use gyro::analysis::{scale_factor_closed_form, Conditions};
use gyro::{GyroConfig, Gyroscope, NoiseConfig};
use indicatif::MultiProgress;
use serde_json::{json, Map, Value};
use solver::allan;

use super::CmdResult;
use error::{io, ReportError};
use figures::{NoiseRun, Plan};
use results::{table, Results, Row};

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
