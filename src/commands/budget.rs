//! `eigengyro noise-budget`: the closed-form ARW and bias-instability contributions.

use super::{CmdResult, SetArgs};
use gyro::budget::noise_budget;
use serde_json::json;

/// Arguments of `noise-budget`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Temperature flicker coefficient (K, IEEE 952 bias-instability form) that the zero-rate
    /// output's temperature coefficient turns into bias instability (0: held temperature).
    #[arg(long, default_value_t = 0.0, value_name = "K")]
    temperature_flicker: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    set: SetArgs,
}

/// Compute the budget and print it.
pub fn run(a: &Args) -> CmdResult {
    let cfg = a.set.config()?;
    let b = noise_budget(&cfg.gyro, &cfg.inputs, a.temperature_flicker)?;
    let u = &b.used;
    if a.json {
        let v = json!({
            "arw_brownian": b.arw_brownian,
            "arw_sense_amplifier": b.arw_sense_amplifier,
            "arw_total": b.arw_total,
            "bi_phase_noise": b.bi_phase_noise,
            "bi_temperature_drift": b.bi_temperature_drift,
            "bi_excess_flicker": b.bi_excess_flicker,
            "bi_total": b.bi_total,
            "units": {"arw": "deg/sqrt(h)", "bi": "deg/h (IEEE 952 coefficient; Allan floor 0.664 of it)"},
            "used": {
                "temperature_K": u.temperature,
                "sense_damping_Ns_per_m": u.sense_damping,
                "drive_velocity_m_per_s": u.drive_velocity,
                "scale_factor_nA_per_dps": u.scale_factor * 1e9 * std::f64::consts::PI / 180.0,
                "brownian_ner_dph_per_rtHz": u.brownian_ner_dph_rthz,
                "sense_current_noise_A_per_rtHz": u.sense_current_noise,
                "quadrature_dps": u.quadrature_dps,
                "nco_phase_noise_rad2_per_Hz": u.nco_phase_noise,
                "bias_tc_dph_per_K": u.bias_tc_dph_per_k,
                "temperature_flicker_K": u.temperature_flicker_k,
                "bias_instability_dph": u.bias_instability_dph,
                "noise_enabled": cfg.gyro.noise.enabled,
            },
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("ARW (deg/sqrt(h))");
        println!(
            "  Brownian             {:.4}  (NER {:.2} deg/h/sqrt(Hz), one-sided)",
            b.arw_brownian, u.brownian_ner_dph_rthz
        );
        println!("  sense amplifier      {:.4}  ({:.3e} A/sqrt(Hz), an input fitted to the paper's 0.86)", b.arw_sense_amplifier, u.sense_current_noise);
        println!("  total                {:.4}", b.arw_total);
        println!("bias instability (deg/h)");
        println!(
            "  NCO phase noise      {:.4}  (quadrature {:.3} deg/s, S_phi(1 Hz) {:.1e} rad^2/Hz)",
            b.bi_phase_noise, u.quadrature_dps, u.nco_phase_noise
        );
        println!(
            "  temperature drift    {:.4}  ({:.3} deg/h/K x {} K)",
            b.bi_temperature_drift, u.bias_tc_dph_per_k, u.temperature_flicker_k
        );
        println!(
            "  excess flicker       {:.4}  (bias_instability: the remainder)",
            b.bi_excess_flicker
        );
        println!("  total                {:.4}", b.bi_total);
    }
    Ok(())
}
