//! `eigengyro analyze`.

use super::{CmdResult, SetArgs};
use gyro::population::figures::analysis_entries;
use gyro::{analyze, Gyroscope};
use serde_json::json;

/// Arguments of `analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    set: SetArgs,
    /// Print JSON (SI units unless the key names them) instead of a table.
    #[arg(long)]
    json: bool,
}

/// Run the analysis and print it.
pub fn run(a: &Args) -> CmdResult {
    let cfg = a.set.config()?;
    let gyro = Gyroscope::new(*cfg.device())?;
    let f = analyze(&gyro, &cfg.conditions())?;
    if a.json {
        // The scalar keys come from the figure table the population studies share.
        let mut v = serde_json::Map::new();
        v.insert("eigenfrequencies_hz".into(), json!(f.eigenfrequencies_hz));
        for (key, x) in analysis_entries(&f) {
            v.insert(key.into(), json!(x));
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let rows: [(&str, String); 19] = [
            (
                "eigenfrequencies",
                format!(
                    "{:.3} Hz, {:.3} Hz",
                    f.eigenfrequencies_hz[0], f.eigenfrequencies_hz[1]
                ),
            ),
            (
                "eigen axis (mode 1)",
                format!("{:.4} deg", f.eigen_axis_deg),
            ),
            ("split as fabricated", format!("{:.4} ppm", f.split_ppm)),
            ("best alpha_in", format!("{:.10}", f.best_alpha_in)),
            ("best alpha_out", format!("{:.10}", f.best_alpha_out)),
            (
                "tuning gain for match",
                format!("{:.6e}", f.tuning_gain_for_match),
            ),
            (
                "split after tuning",
                format!("{:.3e} ppm", f.split_after_tuning_ppm),
            ),
            (
                "quadrature reduction",
                format!(
                    "{:.1} dB (RMS over the alpha_resolution cell; exact {:.1} dB)",
                    f.quadrature_reduction_db, f.quadrature_reduction_exact_db
                ),
            ),
            (
                "quadrature error",
                format!("{:.4e} deg/s", f.quadrature_error_dps),
            ),
            (
                "drive S21 peak (50 ohm)",
                format!("{:.2} dB", f.drive_s21_peak_db),
            ),
            (
                "kinetic energy (time avg)",
                format!("{:.4} nJ", f.kinetic_energy * 1e9),
            ),
            (
                "quadrature red. (applied)",
                format!("{:.1} dB", f.quadrature_reduction_applied_db),
            ),
            (
                "scale factor (matched)",
                format!("{:.4} nA/(deg/s)", f.scale_factor_na_per_dps),
            ),
            (
                "rate bandwidth (matched)",
                format!("{:.2} Hz", f.bandwidth_hz),
            ),
            (
                "scale factor (fabricated)",
                format!("{:.4} nA/(deg/s)", f.scale_factor_fabricated_na_per_dps),
            ),
            (
                "mechanical bandwidth",
                format!("{:.2} Hz", f.mechanical_bandwidth_hz),
            ),
            (
                "motional resistance",
                format!("{:.2} ohm", f.motional_resistance_ohm),
            ),
            ("TCF", format!("{:.3} ppm/K", f.tcf_ppm_per_k)),
            (
                "in-phase error",
                format!("{:.4e} deg/s", f.in_phase_error_dps),
            ),
        ];
        for (k, v) in rows {
            println!("{k:<28}{v}");
        }
    }
    Ok(())
}
