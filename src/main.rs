//! `eigengyro`: the command line over the `gyro` and `solver` libraries.
//!
//! - `eigengyro analyze [--set name=value ...] [--json]`: the device figures (modal analysis,
//!   calibration, scale factor, bandwidths, quadrature, TCF).
//! - `eigengyro sweep --state {fabricated,eigenmode,tuned} --csv FILE`: the frequency
//!   responses of the paper's Fig. 4, normalized and as absolute S21 between 50 ohm ports.
//! - `eigengyro crosscheck [--json]`: both fidelities on the cross-validation scenarios.
//! - `eigengyro simulate --rate-csv FILE|--rate-deg-s X --duration T --step H --out FILE.csv`:
//!   the closed loop on a rate input.
//! - `eigengyro run A.fmu [B.fmu ...] --connect A.y=B.u --set A.p=v --stop T --step H
//!   --out FILE.csv`: any FMI 2.0 Co-Simulation FMUs through the `fmi-host` master.
//! - `eigengyro demo [--fmu-dir DIR] [--out DIR] [--set INSTANCE.NAME=VALUE ...]`: the
//!   lane change, VehicleYaw -> EigenGyro through the master, with a CSV, a plot and a
//!   summary of the gyro's error.
//! - `eigengyro bench [--json]`: the envelope closed loop's cost per 1 ms step against its
//!   exact-LTI limit, set-up, FMI-layer overhead and memory per instance.
//! - `eigengyro report [--out DIR] [--quick] [--seed N]`: the paper-reproduction report,
//!   `DIR/index.html` with PNG figures and `DIR/figures.json`.
//! - `eigengyro temperature [--from C] [--to C] [--points N] [--ramp MINUTES] [--json]`: the
//!   device over a temperature range (paper Fig. 6); with `--ramp` the closed loop through a
//!   temperature ramp with and without the mode-matching servo.
//! - `eigengyro noise-budget [--temperature-flicker K] [--json]`: the closed-form ARW and
//!   bias-instability contributions.
//! - `eigengyro population SPEC --out DIR [--devices N] [--threads T] [--shard K/M] [--json]
//!   [--sweep NAME=V1,...]` and `eigengyro population merge DIR... --out DIR`: Monte-Carlo
//!   yield over fabrication variation (`devices.csv`, `summary.json`, histograms).
//!
//! Parameter names for `--set` are the FMU parameter names (DESIGN.md section 7), prefixed
//! by the instance name (`EigenGyro.split_ppm=50`) where several FMUs take part. Every
//! error is a message and a non-zero exit status, never a panic.

mod commands;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// EigenGyro: simulation model of a mode-matched piezoelectric MEMS gyroscope.
#[derive(Debug, Parser)]
#[command(name = "eigengyro", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the device figures: eigenfrequencies, closed-form eigenmode coefficients and
    /// tuning gain, quadrature reduction, scale factor, bandwidths, motional resistance, TCF.
    Analyze(commands::analyze::Args),
    /// Write the drive and sense frequency responses (paper Fig. 4) of one state as CSV.
    Sweep(commands::sweep::Args),
    /// Run the cross-validation scenarios in both fidelities (carrier and envelope) and report
    /// their agreement, wall times, speedup and the envelope real-time factor.
    Crosscheck(commands::crosscheck::Args),
    /// Run the closed-loop gyro on a rate input and write its outputs as CSV.
    Simulate(commands::simulate::Args),
    /// Co-simulate FMI 2.0 Co-Simulation FMUs (any vendor's) and write their outputs as CSV.
    Run(commands::run::Args),
    /// Co-simulate a double lane change (VehicleYaw -> EigenGyro through our master) and
    /// write target/demo/lane_change.csv, lane_change.png and a summary: RMS and peak
    /// error, delay, bias, wall time against simulated time.
    Demo(commands::demo::Args),
    /// Reproduce the paper's figures from the model (analysis and long noisy simulations)
    /// and write DIR/index.html (PNG plots, a paper/model/tolerance/holds table) and
    /// DIR/figures.json. The full report runs two simulated hours in parallel (release build
    /// recommended); --quick shortens every run (tolerances then not claimed).
    Report(commands::report::Args),
    /// Print the device over a temperature range (paper Fig. 6): each mode's frequency and
    /// Q, the split, the drive insertion loss, and the TCF, split and Q variations.
    Temperature(commands::temperature::Args),
    /// Print the closed-form noise budget: ARW (Brownian, sense amplifier) and bias-instability
    /// (NCO phase noise on the residual quadrature, temperature drift, excess flicker)
    /// contributions with the parameter values they used.
    #[command(name = "noise-budget")]
    NoiseBudget(commands::budget::Args),
    /// Monte-Carlo yield over fabrication variation: draw each device from a TOML spec,
    /// calibrate it as the interface would (eigenmode or conventional operation), compute
    /// every analyze figure (and, with noise_seconds > 0, ARW and bias instability from a
    /// noisy run), judge it against the criteria; write DIR/devices.csv, DIR/summary.json
    /// and histograms. `population merge DIR... --out DIR` merges --shard runs.
    Population(commands::population::Args),
    /// Measure the envelope closed loop per 1 ms step (noise off and on) against its exact-LTI
    /// limit in the same process, the set-up, the FMI layer's overhead and the memory of one
    /// instance (medians over interleaved rounds).
    Bench(commands::bench::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Analyze(a) => commands::analyze::run(&a),
        Command::Sweep(a) => commands::sweep::run(&a),
        Command::Crosscheck(a) => commands::crosscheck::run(&a),
        Command::Simulate(a) => commands::simulate::run(&a),
        Command::Run(a) => commands::run::run(&a),
        Command::Demo(a) => commands::demo::run(&a),
        Command::Report(a) => commands::report::run(&a),
        Command::Temperature(a) => commands::temperature::run(&a),
        Command::NoiseBudget(a) => commands::budget::run(&a),
        Command::Population(a) => commands::population::run(&a),
        Command::Bench(a) => commands::bench::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
