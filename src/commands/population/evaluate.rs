//! The evaluation of a range of devices of a population spec on a pool of workers, with a
//! progress bar; shared by the study, its shards and the sweeps.

use std::time::Instant;

use gyro::population::evaluate;
use gyro::population::summary::Timing;
use gyro::population::table::Row;
use gyro::population::Spec;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

/// Evaluate `range` of `spec` on `pool` (rows in index order) with a progress bar on a
/// terminal; returns the rows and the wall time of the evaluation.
pub fn evaluate_range(
    spec: &Spec,
    range: std::ops::Range<u64>,
    pool: &rayon::ThreadPool,
    label: &str,
) -> (Vec<Row>, Timing) {
    let bar = ProgressBar::new(range.end - range.start);
    if let Ok(s) = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} devices  {per_sec}  eta {eta}",
    ) {
        bar.set_style(s.progress_chars("=> "));
    }
    bar.set_prefix(label.to_owned());
    let started = Instant::now();
    let rows: Vec<Row> = pool.install(|| {
        range
            .into_par_iter()
            .map(|i| {
                let row = Row::from_device(spec, &evaluate(spec, i));
                bar.inc(1);
                row
            })
            .collect()
    });
    let wall_seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let timing = Timing {
        wall_seconds,
        threads: pool.current_num_threads(),
    };
    (rows, timing)
}
