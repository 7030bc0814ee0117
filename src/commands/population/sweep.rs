//! `population --sweep NAME=V1,V2,...`: the study at each value of one parameter, with
//! eigenmode and with conventional operation; `sweep.csv`, `sweep.json` and the yield
//! figure `yield_vs_NAME.png`.

use std::fmt::Write as _;
use std::path::Path;

use gyro::population::summary::{summarize, Summary};
use gyro::population::{Operation, Spec};
use serde_json::json;

use crate::commands::plots::{self, Mark, Panel, Series, PALETTE};

use super::error::{io, write, PopulationError, SweepProblem};
use super::evaluate::evaluate_range;

/// The operations every sweep point is run with, in plot order.
const OPERATIONS: [Operation; 2] = [Operation::Eigenmode, Operation::Conventional];

/// Parse `NAME=V1,V2,...`.
fn parse(text: &str) -> Result<(String, Vec<f64>), PopulationError> {
    let bad = |problem: SweepProblem| PopulationError::Sweep {
        text: text.to_owned(),
        problem,
    };
    let (name, values) = text
        .split_once('=')
        .ok_or_else(|| bad(SweepProblem::NotAssignment))?;
    let values = values
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<Vec<f64>, _>>()
        .map_err(|_| bad(SweepProblem::NotNumbers))?;
    if values.is_empty() {
        return Err(bad(SweepProblem::NoValues));
    }
    Ok((name.trim().to_owned(), values))
}

/// Run the sweep and write its outputs to `out`.
pub fn run(
    spec: &Spec,
    text: &str,
    out: &Path,
    pool: &rayon::ThreadPool,
    json: bool,
) -> Result<(), PopulationError> {
    let (name, values) = parse(text)?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let mut points: Vec<(f64, Operation, Summary)> = Vec::new();
    for &v in &values {
        for op in OPERATIONS {
            let mut s = spec.clone();
            s.operation = op;
            s.fix(&name, v).map_err(|e| PopulationError::Sweep {
                text: text.to_owned(),
                problem: SweepProblem::Fix(e),
            })?;
            let label = format!("{name}={v:?} {}", op.name());
            let (rows, timing) = evaluate_range(&s, 0..s.devices, pool, &label);
            let summary = summarize(&s, &rows, timing);
            eprintln!(
                "sweep: {label}: yield {:.2} % ({} failed)",
                100.0 * summary.yield_fraction,
                summary.failed
            );
            points.push((v, op, summary));
        }
    }
    let mut csv = format!("{name},operation,devices,failed,yield");
    for c in &spec.criteria {
        let _ = write!(csv, ",yield.{}", c.figure.key);
    }
    csv.push('\n');
    for (v, op, s) in &points {
        let _ = write!(
            csv,
            "{v:?},{},{},{},{:?}",
            op.name(),
            s.devices,
            s.failed,
            s.yield_fraction
        );
        for (_, y) in &s.yield_by_criterion {
            let _ = write!(csv, ",{y:?}");
        }
        csv.push('\n');
    }
    write(&out.join("sweep.csv"), &csv)?;
    let j = json!(points
        .iter()
        .map(|(v, op, s)| json!({ "value": v, "operation": op.name(), "summary": s.to_json() }))
        .collect::<Vec<_>>());
    let j = json!({ "parameter": name, "points": j });
    let pretty = serde_json::to_string_pretty(&j)?;
    write(&out.join("sweep.json"), &format!("{pretty}\n"))?;
    let mut panel = Panel::new(
        &format!("yield against {name} ({} devices)", spec.devices),
        &name,
        "yield (%)",
    );
    panel.y_range = Some((0.0, 105.0));
    for (k, op) in OPERATIONS.into_iter().enumerate() {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.1 == op)
            .map(|p| (p.0, 100.0 * p.2.yield_fraction))
            .collect();
        panel
            .series
            .push(Series::new(op.name(), pts.clone(), PALETTE[k], Mark::Line));
        panel
            .series
            .push(Series::new("", pts, PALETTE[k], Mark::Dots));
    }
    plots::draw(
        &out.join(format!("yield_vs_{name}.png")),
        (900, 560),
        1,
        &[panel],
    )?;
    if json {
        println!("{pretty}");
    }
    Ok(())
}
