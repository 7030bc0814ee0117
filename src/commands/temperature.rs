//! `eigengyro temperature`: the device over a temperature range (the paper's Fig. 6).

use super::{CmdResult, SetArgs};
use gyro::servo::ModeMatching;
use gyro::temperature::{temperature_ramp, temperature_sweep, Ramp};
use gyro::Gyroscope;
use serde_json::json;

/// Arguments of `temperature`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Lowest temperature (°C).
    #[arg(long, default_value_t = -40.0, allow_negative_numbers = true)]
    from: f64,
    /// Highest temperature (°C).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    to: f64,
    /// Number of temperatures, equally spaced.
    #[arg(long, default_value_t = 15)]
    points: usize,
    /// Also run the closed loop (zero rate, 1 ms steps) through a linear ramp from --from to
    /// --to over this many minutes, once with mode_matching=off and once with servo, and
    /// report the largest split and the bias and scale-factor drifts of each.
    #[arg(long, value_name = "MINUTES")]
    ramp: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    set: SetArgs,
}

/// Compute the sweep and print it.
pub fn run(a: &Args) -> CmdResult {
    let cfg = a.set.config()?;
    let gyro = Gyroscope::new(*cfg.device())?;
    let s = temperature_sweep(&gyro, a.from, a.to, a.points)?;
    let ramps = match a.ramp {
        None => None,
        Some(minutes) => {
            if !(minutes.is_finite() && minutes > 0.0) {
                return Err(
                    format!("--ramp must be a positive number of minutes, got {minutes}").into(),
                );
            }
            let run = |mode: ModeMatching| -> Result<Ramp, gyro::GyroError> {
                let mut c = cfg.gyro.clone();
                c.servo.mode = mode;
                temperature_ramp(&c, a.from, a.to, 60.0 * minutes, 1e-3, 1000)
            };
            Some((run(ModeMatching::Off)?, run(ModeMatching::Servo)?))
        }
    };
    if a.json {
        let points: Vec<_> = s
            .points
            .iter()
            .map(|p| {
                json!({
                    "temperature_c": p.temperature_c,
                    "f_drive_hz": p.f_drive_hz,
                    "f_sense_hz": p.f_sense_hz,
                    "split_ppm": p.split_ppm,
                    "q_drive": p.q_drive,
                    "q_sense": p.q_sense,
                    "insertion_loss_db": p.insertion_loss_db,
                })
            })
            .collect();
        let mut v = json!({
            "points": points,
            "tcf_ppm_per_K": s.tcf_ppm_per_k,
            "split_ppm_variation": s.split_ppm_variation,
            "q_variation_pct": s.q_variation_pct,
            "q_difference_pct_max": s.q_difference_pct_max,
            "insertion_loss_variation_db": s.insertion_loss_variation_db,
        });
        if let Some((off, on)) = &ramps {
            let extra = json!({
                "split_ppm_max_servo_off": off.split_ppm_max,
                "split_ppm_max_servo_on": on.split_ppm_max,
                "bias_drift_dph_servo_off": off.bias_drift_dph,
                "bias_drift_dph_servo_on": on.bias_drift_dph,
                "scale_factor_drift_pct_servo_off": off.scale_factor_drift_pct,
                "scale_factor_drift_pct_servo_on": on.scale_factor_drift_pct,
            });
            if let (Some(m), Some(e)) = (v.as_object_mut(), extra.as_object()) {
                m.extend(e.clone());
            }
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{:>8} {:>16} {:>16} {:>10} {:>8} {:>8} {:>8}",
            "T (°C)", "f_drive (Hz)", "f_sense (Hz)", "split ppm", "Q_d", "Q_s", "IL (dB)"
        );
        for p in &s.points {
            println!(
                "{:>8.1} {:>16.3} {:>16.3} {:>10.3} {:>8.1} {:>8.1} {:>8.3}",
                p.temperature_c,
                p.f_drive_hz,
                p.f_sense_hz,
                p.split_ppm,
                p.q_drive,
                p.q_sense,
                p.insertion_loss_db
            );
        }
        println!("TCF                    {:.3} ppm/K", s.tcf_ppm_per_k);
        println!("split variation        {:.3} ppm", s.split_ppm_variation);
        println!("Q variation            {:.3} %", s.q_variation_pct);
        println!("Q difference (max)     {:.3} %", s.q_difference_pct_max);
        println!(
            "insertion-loss range   {:.3} dB",
            s.insertion_loss_variation_db
        );
        if let Some((off, on)) = &ramps {
            for (name, r) in [("servo off", off), ("servo on", on)] {
                println!(
                    "ramp, {name:<10} split max {:.4} ppm, bias drift {:.2} deg/h, scale-factor drift {:.3} %",
                    r.split_ppm_max, r.bias_drift_dph, r.scale_factor_drift_pct
                );
            }
        }
    }
    Ok(())
}
