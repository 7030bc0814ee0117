//! Closed-loop cost, side by side in one process (`cargo bench -p solver --bench closed_loop`):
//!
//! - carrier fidelity of the closed loop against the open-loop carrier ODE of the mechanical
//!   part (`gyro::carrier::CarrierOde`, the solver benchmark's gyroscope problem) per
//!   simulated millisecond, both with DOP853 at the same tolerance;
//! - envelope fidelity: cost of one 1 ms `advance` against the same with the adaptive
//!   DOP853 path only (`set_exponential_propagation(false)`).
//!
//! Prints ratios (times on this shared machine are noisy; ratios of runs interleaved in
//! one process are not). Medians of several repetitions.
//!
//! The second line splits the carrier ratio into step counts (deterministic) and wall time
//! per step. The two problems take nearly the same steps — the closed loop ~6 % fewer: its
//! 10 electronics states are smooth, so they dilute the RMS error norm (15 components
//! instead of 4) more than they add to it — so the whole difference is cost per step: the
//! closed loop's right-hand side (phase detector, NCO sine and cosine, four demodulators and
//! filters, PLL, the feedback state `w`) and DOP853's per-component work on 15 states
//! instead of 4. The comparison is otherwise like for like (same device, tolerances, start
//! on the steady state, 1 ms calls); one difference is inherent: the open-loop drive phase
//! is a function of time, so its `cos` can be evaluated ahead of the state it multiplies,
//! while the NCO phase of the closed loop is a state and its sine and cosine sit on the
//! chain of dependent operations from one stage to the next.

use solver::gyro::analysis::OperatingPoint;
use solver::gyro::carrier::CarrierOde;
use solver::gyro::params::T_REF;
use solver::gyro::{calibrate, DeviceParams, Fidelity, Gyro, GyroConfig, Gyroscope, Inputs};
use solver::ode::{Dop853, Integrator, Options, Stats, Tolerance};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Wall time per simulated millisecond and the integrator's work counters.
fn open_loop_ms(span: f64, rtol: f64) -> (f64, Stats) {
    let g = Gyroscope::new(DeviceParams::default()).expect("default device");
    let model = g.model(T_REF).expect("model");
    let cal = calibrate(&model).expect("calibration");
    let op = OperatingPoint::new(&model, cal.setting, &cal).expect("operating point");
    let x = op
        .resonator
        .response(op.omega_drive, 0.0)
        .expect("response");
    let xs = x.displacement.iter().map(|z| z.norm()).fold(0.0, f64::max) * 0.09;
    let w = op.omega_drive;
    let ode =
        CarrierOde::<2, _>::new(&op.resonator, 0.09, w, |_| 1.0f64.to_radians()).expect("ode");
    let atol = Tolerance::Vector(vec![rtol * xs, rtol * xs, rtol * xs * w, rtol * xs * w]);
    let mut integ = Dop853::new(
        4,
        Options {
            rtol,
            atol,
            ..Options::default()
        },
    )
    .expect("dop853");
    // Start on the steady state, as the closed loop does with start_locked.
    let mut y = vec![
        0.09 * x.displacement[0].re,
        0.09 * x.displacement[1].re,
        -w * 0.09 * x.displacement[0].im,
        -w * 0.09 * x.displacement[1].im,
    ];
    let mut t = 0.0;
    let start = Instant::now();
    let steps = (span / 1e-3).round() as usize;
    for k in 0..steps {
        integ
            .integrate(&ode, &mut t, &mut y, (k + 1) as f64 * 1e-3)
            .expect("integrate");
    }
    (start.elapsed().as_secs_f64() / (span * 1e3), *integ.stats())
}

/// Wall time per simulated millisecond and the integrator's work counters.
fn closed_loop_ms(fidelity: Fidelity, span: f64, h: f64, exponential: bool) -> (f64, Stats) {
    let cfg = GyroConfig {
        fidelity,
        ..GyroConfig::default()
    };
    let mut g = Gyro::new(
        cfg,
        Inputs {
            rate: 1.0f64.to_radians(),
            ..Inputs::default()
        },
    )
    .expect("gyro");
    g.set_exponential_propagation(exponential);
    let start = Instant::now();
    let steps = (span / h).round() as usize;
    for _ in 0..steps {
        g.advance(h).expect("advance");
    }
    (start.elapsed().as_secs_f64() / (span * 1e3), g.stats())
}

fn main() {
    let rtol = GyroConfig::default().rtol;
    let span = 4e-3;
    let (mut open, mut closed) = (Vec::new(), Vec::new());
    let (mut open_stats, mut closed_stats) = (Stats::default(), Stats::default());
    for _ in 0..5 {
        let (t, s) = open_loop_ms(span, rtol);
        open.push(t);
        open_stats = s;
        let (t, s) = closed_loop_ms(Fidelity::Carrier, span, 1e-3, true);
        closed.push(t);
        closed_stats = s;
    }
    let (o, c) = (median(open), median(closed));
    println!(
        "bench carrier closed loop vs open-loop carrier ODE: {:.1} ms vs {:.1} ms wall per simulated ms, ratio {:.2} (target <= 1.5)",
        c * 1e3,
        o * 1e3,
        c / o
    );
    // Where a ratio comes from: step counts (the same every run) against cost per step.
    let per_ms = |s: &Stats| {
        (
            s.steps as f64 / (span * 1e3),
            s.rhs_evals as f64 / (span * 1e3),
        )
    };
    let ((cs, cf), (os, of)) = (per_ms(&closed_stats), per_ms(&open_stats));
    println!(
        "bench   per simulated ms: steps {cs:.0} vs {os:.0} (ratio {:.3}), rhs evaluations {cf:.0} vs {of:.0}, rejected {} vs {}; wall per step {:.0} ns vs {:.0} ns (ratio {:.2})",
        cs / os,
        closed_stats.rejected,
        open_stats.rejected,
        c / cs * 1e9,
        o / os * 1e9,
        (c / cs) / (o / os)
    );
    let (mut ex, mut ad) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        ex.push(closed_loop_ms(Fidelity::Envelope, 2.0, 1e-3, true).0);
        ad.push(closed_loop_ms(Fidelity::Envelope, 0.2, 1e-3, false).0);
    }
    let (e, a) = (median(ex), median(ad));
    println!(
        "bench envelope advance(1 ms): exponential {:.2} us vs adaptive DOP853 {:.2} us, ratio {:.3}; real-time factor {:.0}",
        e * 1e6,
        a * 1e6,
        e / a,
        1e-3 / e
    );
}
