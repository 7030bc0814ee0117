//! `eigengyro simulate`: run the closed loop on a rate input and write the outputs.

use super::{CmdResult, SetArgs};
use gyro::{Gyro, Inputs};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("rate_input").required(true).args(["rate_csv", "rate_deg_s"])))]
pub struct Args {
    /// Rate input as CSV: a header, then rows `t,rate` (time in s; rate in rad/s, or in deg/s
    /// when the second header names `deg`), linearly interpolated.
    #[arg(long, value_name = "FILE")]
    rate_csv: Option<PathBuf>,
    /// Constant rate (deg/s).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    rate_deg_s: Option<f64>,
    /// Simulated time (s).
    #[arg(long)]
    duration: f64,
    /// Communication step (s).
    #[arg(long)]
    step: f64,
    /// Resonator model: envelope or carrier (same as `--set fidelity=...`).
    #[arg(long)]
    fidelity: Option<String>,
    #[command(flatten)]
    set: SetArgs,
    /// Output CSV file.
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
}

/// A piecewise-linear rate signal.
struct RateTable {
    t: Vec<f64>,
    rate: Vec<f64>,
}

impl RateTable {
    fn read(path: &PathBuf) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines
            .next()
            .ok_or_else(|| format!("{}: empty file", path.display()))?;
        let in_deg = header.split(',').nth(1).is_some_and(|h| h.contains("deg"));
        let scale = if in_deg {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        let (mut t, mut rate) = (Vec::new(), Vec::new());
        for (k, line) in lines.enumerate() {
            let mut it = line.split(',').map(str::trim);
            let parse = |s: Option<&str>| -> Result<f64, String> {
                let s = s.ok_or_else(|| {
                    format!("{} row {}: expected `t,rate`", path.display(), k + 2)
                })?;
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "{} row {}: `{s}` is not a finite number",
                            path.display(),
                            k + 2
                        )
                    })
            };
            let tk = parse(it.next())?;
            let rk = parse(it.next())? * scale;
            if t.last().is_some_and(|&last| tk <= last) {
                return Err(format!(
                    "{} row {}: times must increase",
                    path.display(),
                    k + 2
                ));
            }
            t.push(tk);
            rate.push(rk);
        }
        if t.is_empty() {
            return Err(format!("{}: no data rows", path.display()));
        }
        Ok(RateTable { t, rate })
    }

    /// Value at `x`, held constant outside the table.
    fn at(&self, x: f64) -> f64 {
        let i = self.t.partition_point(|&ti| ti <= x);
        if i == 0 {
            self.rate[0]
        } else if i == self.t.len() {
            self.rate[i - 1]
        } else {
            let (t0, t1) = (self.t[i - 1], self.t[i]);
            self.rate[i - 1] + (self.rate[i] - self.rate[i - 1]) * (x - t0) / (t1 - t0)
        }
    }
}

/// Run and write.
pub fn run(a: &Args) -> CmdResult {
    for (name, v) in [("--duration", a.duration), ("--step", a.step)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} must be a positive number of seconds, got {v}").into());
        }
    }
    let mut set = a.set.clone();
    if let Some(f) = &a.fidelity {
        set.set.push(format!("fidelity={f}"));
    }
    let cfg = set.config()?;
    let table = match (&a.rate_csv, a.rate_deg_s) {
        (Some(p), _) => Some(RateTable::read(p)?),
        (None, _) => None,
    };
    let rate_at = |t: f64| match (&table, a.rate_deg_s) {
        (Some(tb), _) => tb.at(t),
        (None, Some(d)) => d.to_radians(),
        (None, None) => 0.0,
    };
    let inputs = Inputs {
        rate: rate_at(0.0),
        ..cfg.inputs
    };
    let mut g = Gyro::new(cfg.gyro.clone(), inputs)?;
    let file = std::fs::File::create(&a.out)
        .map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(
        w,
        "t,rate,rate_estimate,quadrature_estimate,i_drive,i_sense,i_drive_amplitude,i_sense_inphase,i_sense_quadrature,drive_frequency,frequency_split,pll_locked"
    )?;
    let steps = (a.duration / a.step).round().max(1.0) as usize;
    let start = std::time::Instant::now();
    // Each number as its shortest round-trip decimal (zmij: scientific notation for small
    // magnitudes, ~10x faster than `Display`, which spells out every leading zero): at a
    // 1 ms step an hour is 3.6 million rows.
    let mut num = zmij::Buffer::new();
    let mut write_row =
        |g: &Gyro, w: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
            let o = g.outputs();
            for v in [
                g.time(),
                g.inputs().rate,
                o.rate_estimate,
                o.quadrature_estimate,
                o.i_drive,
                o.i_sense,
                o.i_drive_amplitude,
                o.i_sense_inphase,
                o.i_sense_quadrature,
                o.drive_frequency,
                o.frequency_split,
            ] {
                w.write_all(num.format(v).as_bytes())?;
                w.write_all(b",")?;
            }
            w.write_all(if o.pll_locked { b"1\n" } else { b"0\n" })
        };
    write_row(&g, &mut w)?;
    for k in 0..steps {
        let t0 = k as f64 * a.step;
        let (r0, r1) = (rate_at(t0), rate_at(t0 + a.step));
        let mut u = *g.inputs();
        u.rate = r0;
        g.set_inputs(u)?;
        let mut d = *g.input_derivatives();
        d.rate = (r1 - r0) / a.step;
        g.set_input_derivatives(d)?;
        g.advance(a.step)?;
        write_row(&g, &mut w)?;
    }
    w.flush()?;
    eprintln!(
        "simulated {} s ({} fidelity) in {:.3} s wall; wrote {}",
        a.duration,
        g.config().fidelity.name(),
        start.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
