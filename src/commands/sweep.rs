//! `eigengyro sweep`: the paper's Fig. 4 data.

use super::{CmdResult, SetArgs};
use gyro::analysis::{sweep, OperatingPoint};
use gyro::calibrate::calibrate_for;
use gyro::transmission::transmission;
use gyro::{Gyroscope, Setting};
use std::io::Write;

/// Which of the paper's three states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum State {
    /// As fabricated: alpha = 1, no tuning.
    Fabricated,
    /// Eigenmode operation only: closed-form alpha, no tuning.
    Eigenmode,
    /// Eigenmode operation plus displacement-feedback frequency tuning.
    Tuned,
}

/// Arguments of `sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The device state.
    #[arg(long, value_enum)]
    state: State,
    /// Output CSV file.
    #[arg(long, value_name = "FILE")]
    csv: std::path::PathBuf,
    /// Frequency span around the nominal frequency (Hz).
    #[arg(long, default_value_t = 2000.0)]
    span_hz: f64,
    /// Number of frequencies.
    #[arg(long, default_value_t = 2001)]
    points: usize,
    #[command(flatten)]
    set: SetArgs,
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// Compute the sweep and write it.
pub fn run(a: &Args) -> CmdResult {
    let cfg = a.set.config()?;
    if !(a.span_hz.is_finite() && a.span_hz > 0.0) {
        return Err(format!("--span-hz must be a positive number, got {}", a.span_hz).into());
    }
    let gyro = Gyroscope::new(*cfg.device())?;
    let c = &cfg.conditions();
    let model = gyro.model(c.temperature)?;
    let cal = calibrate_for(&model, &c.resolution())?;
    let setting = match a.state {
        State::Fabricated => Setting::FABRICATED,
        State::Eigenmode => Setting {
            tuning_gain: 0.0,
            ..cal.setting
        },
        State::Tuned => cal.setting,
    };
    // Normalized, as the paper does, to the drive amplitude at the drive resonance.
    let op = OperatingPoint::new(&model, setting, &cal)?;
    let norm = op.pickoff.norm();
    let fc = gyro.params().f0 * gyro.params().frequency_factor(c.temperature);
    let pts = sweep(
        &model,
        &setting,
        fc - a.span_hz / 2.0,
        fc + a.span_hz / 2.0,
        a.points,
    )?;
    let file = std::fs::File::create(&a.csv)
        .map_err(|e| format!("cannot create {}: {e}", a.csv.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(
        w,
        "f_hz,offset_hz,drive_db,drive_phase_deg,sense_db,sense_phase_deg,sense_mode_db,drive_A_per_V,sense_A_per_V,drive_s21_db,sense_s21_db"
    )?;
    for p in &pts {
        // Absolute transmission between 50 ohm ports, as a network analyzer measures it.
        let s21 = transmission(&model, &setting, p.f_hz)?;
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{}",
            p.f_hz,
            p.f_hz - fc,
            db(p.drive.norm() / norm),
            p.drive.arg().to_degrees(),
            db(p.sense.norm() / norm),
            p.sense.arg().to_degrees(),
            db(p.sense_mode.norm() / norm),
            p.drive.norm(),
            p.sense.norm(),
            s21.drive_db(),
            s21.sense_db()
        )?;
    }
    w.flush()?;
    eprintln!(
        "wrote {} points ({:?}, alpha_in {:.6}, alpha_out {:.6}, tuning gain {:.4e}) to {}",
        pts.len(),
        a.state,
        setting.alpha_in,
        setting.alpha_out,
        setting.tuning_gain,
        a.csv.display()
    );
    Ok(())
}
