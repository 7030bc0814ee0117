//! `eigengyro temperature`: the device over a temperature range (the paper's Fig. 6).

use super::{CmdResult, SetArgs};
use gyro::temperature::temperature_sweep;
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
        let v = json!({
            "points": points,
            "tcf_ppm_per_K": s.tcf_ppm_per_k,
            "split_ppm_variation": s.split_ppm_variation,
            "q_variation_pct": s.q_variation_pct,
            "q_difference_pct_max": s.q_difference_pct_max,
            "insertion_loss_variation_db": s.insertion_loss_variation_db,
        });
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
    }
    Ok(())
}
