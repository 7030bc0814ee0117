//! The summary of a study (`summary.json`): yield, yield per criterion, p5/p50/p95 of each
//! figure, throughput, computed from the table's rows alone (so a merged set of shards gives
//! the summary of one run).

use super::spec::{Operation, Spec};
use super::table::Row;
use serde_json::{json, Map, Value};

/// How the rows were computed (the only part of a summary that is not a function of the
/// table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Wall time of the evaluation (s), summed over shards or chunks.
    pub wall_seconds: f64,
    /// Worker threads used.
    pub threads: usize,
}

/// A study's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Devices in the table.
    pub devices: u64,
    /// Devices that failed (no figures).
    pub failed: u64,
    /// Fraction of the devices that pass.
    pub yield_fraction: f64,
    /// Fraction meeting each criterion, in the spec's order.
    pub yield_by_criterion: Vec<(&'static str, f64)>,
    /// p5, p50, p95 of each figure over the devices that did not fail (`None`: no finite
    /// value).
    pub percentiles: Vec<(&'static str, Option<[f64; 3]>)>,
    /// Evaluation throughput.
    pub devices_per_second: f64,
    /// Timing of the evaluation.
    pub timing: Timing,
    /// The operation.
    pub operation: Operation,
    /// The study's seed.
    pub seed: u64,
}

/// The `p`-quantile of sorted finite `x` by linear interpolation between order statistics
/// (`h = (n − 1) p`; numpy's default "linear" method).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let t = h - lo as f64;
    sorted[lo] + t * (sorted[hi] - sorted[lo])
}

/// Summarize `rows` of `spec`.
pub fn summarize(spec: &Spec, rows: &[Row], timing: Timing) -> Summary {
    let n = rows.len() as u64;
    let frac = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let yield_by_criterion = spec
        .criteria
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let k = rows
                .iter()
                .filter(|r| r.figures.is_some() && r.passed[j])
                .count();
            (c.figure.key, frac(k))
        })
        .collect();
    let percentiles = spec
        .figures()
        .iter()
        .enumerate()
        .map(|(j, f)| {
            let mut v: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.figures.as_ref().map(|x| x[j]))
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            let q = (!v.is_empty()).then(|| [0.05, 0.5, 0.95].map(|p| percentile(&v, p)));
            (f.key, q)
        })
        .collect();
    Summary {
        devices: n,
        failed: rows.iter().filter(|r| r.figures.is_none()).count() as u64,
        yield_fraction: frac(rows.iter().filter(|r| r.pass()).count()),
        yield_by_criterion,
        percentiles,
        devices_per_second: n as f64 / timing.wall_seconds,
        timing,
        operation: spec.operation,
        seed: spec.seed,
    }
}

impl Summary {
    /// `summary.json`'s object: `devices`, `failed`, `yield`, `yield_by_criterion`,
    /// `percentiles` (`{figure: {p5, p50, p95}}`), `devices_per_second`, `threads`,
    /// `operation`, `seed`, `wall_seconds` (non-finite numbers are `null`).
    pub fn to_json(&self) -> Value {
        let by: Map<String, Value> = self
            .yield_by_criterion
            .iter()
            .map(|(k, v)| ((*k).to_owned(), json!(v)))
            .collect();
        let pct: Map<String, Value> = self
            .percentiles
            .iter()
            .map(|(k, q)| {
                let v = match q {
                    Some([a, b, c]) => json!({"p5": a, "p50": b, "p95": c}),
                    None => Value::Null,
                };
                ((*k).to_owned(), v)
            })
            .collect();
        json!({
            "devices": self.devices,
            "failed": self.failed,
            "yield": self.yield_fraction,
            "yield_by_criterion": by,
            "percentiles": pct,
            "devices_per_second": self.devices_per_second,
            "threads": self.timing.threads,
            "operation": self.operation.name(),
            "seed": self.seed,
            "wall_seconds": self.timing.wall_seconds,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_like_numpy() {
        let x = [1.0, 2.0, 3.0, 4.0, 10.0];
        // numpy.percentile(x, [5, 50, 95]) = [1.2, 3.0, 8.8]
        assert!((percentile(&x, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(percentile(&x, 0.5), 3.0);
        assert!((percentile(&x, 0.95) - 8.8).abs() < 1e-12);
        assert_eq!(percentile(&[7.0], 0.95), 7.0);
    }

    #[test]
    fn yields_count_failed_devices_as_failing() {
        let spec = Spec::parse("devices = 3\n[criteria]\nsplit_ppm = [0, 200]\n").unwrap();
        let nf = spec.figures().len();
        let row = |i, split: Option<f64>| Row {
            index: i,
            parameters: vec![],
            figures: split.map(|s| {
                let mut v = vec![0.0; nf];
                v[3] = s;
                v
            }),
            passed: vec![split.is_some_and(|s| s <= 200.0)],
            failure: split.is_none().then(|| "bad".to_owned()),
        };
        let rows = [row(0, Some(100.0)), row(1, Some(300.0)), row(2, None)];
        let s = summarize(
            &spec,
            &rows,
            Timing {
                wall_seconds: 0.5,
                threads: 1,
            },
        );
        assert_eq!((s.devices, s.failed), (3, 1));
        assert_eq!(s.yield_fraction, 1.0 / 3.0);
        assert_eq!(s.yield_by_criterion, vec![("split_ppm", 1.0 / 3.0)]);
        assert_eq!(s.percentiles[3].1.map(|q| q[1]), Some(200.0));
        assert_eq!(s.devices_per_second, 6.0);
        let j = s.to_json();
        assert_eq!(j["operation"], "eigenmode");
        assert_eq!(j["percentiles"]["split_ppm"]["p50"], 200.0);
    }
}
