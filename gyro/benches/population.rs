//! Throughput of the population pipeline, side by side in one process
//! (`cargo bench -p solver --bench population`): calibration-only devices of the issue's
//! process spread (draw, modal analysis, interface calibration, every analyze figure,
//! criteria) evaluated on one thread and on two (a shared work queue over the indices, as the
//! CLI's pool), alternating, medians of five rounds; then a few devices with a 60 s noisy run.
//! Prints devices per second per core, the speed-up at two threads and noisy devices per
//! hour, with the machine's load average (the machine may be shared).

use gyro::population::{evaluate, Spec};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

const SPEC: &str = r#"devices = 1
seed = 7
[parameters]
split_ppm = { normal = [107.0, 40.0] }
misalignment_deg = { uniform = [0.0, 45.0] }
quality_factor = { lognormal = [6300.0, 0.05] }
cross_damping_ppm = { truncated_normal = [0.0, 20.0, -60.0, 60.0] }
alpha_resolution = 0.008
[criteria]
split_after_tuning_ppm = [0.0, 1.0]
quadrature_reduction_db = [30.0, 1e9]
scale_factor_nA_per_dps = [1.5, 1.75]
"#;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Devices per second evaluating `0..n` on `threads` workers.
fn throughput(spec: &Spec, n: u64, threads: usize) -> f64 {
    let next = AtomicU64::new(0);
    let passed = AtomicU64::new(0);
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let d = evaluate(spec, i);
                if d.passed(spec).iter().all(|&p| p) {
                    passed.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
    });
    let wall = start.elapsed().as_secs_f64();
    std::hint::black_box(passed.load(Ordering::Relaxed));
    n as f64 / wall
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").unwrap_or_else(|_| "unknown".into())
}

fn main() {
    let spec = Spec::parse(SPEC).expect("spec");
    let n = 2000;
    let (mut one, mut two) = (Vec::new(), Vec::new());
    println!("load average before: {}", load().trim());
    for _ in 0..5 {
        one.push(throughput(&spec, n, 1));
        two.push(throughput(&spec, n, 2));
    }
    let (m1, m2) = (median(one.clone()), median(two.clone()));
    println!(
        "calibration-only: {m1:.0} devices/s on 1 thread ({:.0}..{:.0}), {m2:.0} on 2 ({:.0}..{:.0}); speed-up {:.2} (per-round ratios {})",
        one.iter().copied().fold(f64::INFINITY, f64::min),
        one.iter().copied().fold(0.0, f64::max),
        two.iter().copied().fold(f64::INFINITY, f64::min),
        two.iter().copied().fold(0.0, f64::max),
        m2 / m1,
        one.iter()
            .zip(&two)
            .map(|(a, b)| format!("{:.2}", b / a))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let noisy = Spec::parse(&SPEC.replace("seed = 7\n", "seed = 7\nnoise_seconds = 60\n"))
        .expect("noisy spec");
    let rate = throughput(&noisy, 4, 2);
    println!(
        "noise_seconds = 60: {:.0} devices/hour on 2 threads ({:.1} s per device per thread)",
        rate * 3600.0,
        2.0 / rate
    );
    println!("load average after: {}", load().trim());
}
