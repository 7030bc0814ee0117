//! Issue 13's bias-instability check on the packaged (release) FMU: `noise-budget`'s
//! closed-form `bi_total` against one simulated hour with every default noise source on
//! (envelope fidelity; the fast path takes the noisy intervals, as
//! `gyro/tests/envelope_propagation.rs` checks), and the bias
//! instability falling when `alpha_resolution` is made finer or `nco_phase_noise` lower,
//! as the budget predicts.
//!
//! Each run steps the FMU at 1 ms for 3600 s and reads `rate_estimate_mean` (the exact
//! mean over the step, so the 1 ms series does not alias the 1 kHz filter band); the Allan
//! deviation and its reads are the library's (`gyro::zero_rate`, `solver::allan`): the
//! bias instability `B` is the minimum of σ over the points with at least 500 equivalent
//! degrees of freedom divided by `√(2 ln 2/π)` (the IEEE 952 read the budget's `B` is
//! defined by), printed beside the three-term fit's `B`. The three runs share a seed, so
//! the excess flicker and the white sources are the same realization in each and the
//! ordering between them shows the phase-noise term alone.
//!
//! About 30 s of one core per run in release; needs `cargo xtask fmu` first (`cargo
//! xtask test` runs it).

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use eigengyro_tests::fmu_path;
use fmi_host::{Fmu, InstanceOptions};
use gyro::budget::noise_budget;
use gyro::{zero_rate, GyroConfig, Inputs};
use solver::allan::{units, ReadOptions};

/// Simulated length of each run (s).
const DURATION: f64 = 3600.0;
/// Communication step (s): the sample interval of the series.
const STEP: f64 = 1e-3;
/// The agreement between the budget and a simulated hour.
const AGREEMENT: f64 = 0.20;

/// One configuration: the FMU parameters set and the budget's configuration.
#[derive(Debug, Clone, Copy)]
struct Case {
    label: &'static str,
    alpha_resolution: Option<f64>,
    nco_phase_noise: Option<f64>,
}

/// What a run gave (deg/h).
#[derive(Debug, Clone, Copy)]
struct Read {
    budget: f64,
    budget_phase: f64,
    floor: f64,
    floor_tau: f64,
    fit: f64,
}

fn run(case: Case) -> Read {
    let mut config = GyroConfig::default();
    config.noise.enabled = true;
    if let Some(r) = case.alpha_resolution {
        config.electronics.alpha_resolution = r;
    }
    if let Some(s) = case.nco_phase_noise {
        config.noise.nco_phase_noise = s;
    }
    let budget = noise_budget(&config, &Inputs::default(), 0.0).unwrap();

    let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
    let mut i = fmu
        .instantiate(case.label, InstanceOptions::default())
        .unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_boolean_by_name("noise", true).unwrap();
    if let Some(r) = case.alpha_resolution {
        i.set_real_by_name("alpha_resolution", r).unwrap();
    }
    if let Some(s) = case.nco_phase_noise {
        i.set_real_by_name("nco_phase_noise", s).unwrap();
    }
    i.exit_initialization_mode().unwrap();
    let mean = i.handle("rate_estimate_mean").unwrap().value_reference;
    let n = (DURATION / STEP).round() as usize;
    let mut rate = Vec::with_capacity(n);
    let mut v = [0.0];
    let started = std::time::Instant::now();
    for k in 0..n {
        i.do_step(k as f64 * STEP, STEP, true).unwrap();
        i.get_real(&[mean], &mut v).unwrap();
        rate.push(v[0]);
    }
    let wall = started.elapsed().as_secs_f64();
    let ad = zero_rate::adev(&rate).unwrap();
    let floor = ad.bias_instability(&ReadOptions::default()).unwrap();
    let fit = zero_rate::fit(&ad).unwrap();
    let read = Read {
        budget: budget.bi_total,
        budget_phase: budget.bi_phase_noise,
        floor: units::rad_per_s_to_deg_per_h(floor.bias_instability),
        floor_tau: floor.tau,
        fit: units::rad_per_s_to_deg_per_h(fit.bias_instability),
    };
    eprintln!(
        "{}: budget bi_total {:.2} deg/h (phase noise {:.2}); simulated {DURATION} s: \
         B = min σ / 0.664 = {:.2} deg/h at τ = {:.2} s, three-term fit B = {:.2} deg/h; \
         {wall:.1} s wall",
        case.label, read.budget, read.budget_phase, read.floor, read.floor_tau, read.fit
    );
    read
}

#[test]
fn the_budget_and_a_simulated_hour_agree_and_move_together() {
    let cases = [
        Case {
            label: "default",
            alpha_resolution: None,
            nco_phase_noise: None,
        },
        Case {
            label: "alpha_resolution 0.02",
            alpha_resolution: Some(0.02),
            nco_phase_noise: None,
        },
        Case {
            label: "alpha_resolution 0.02, nco_phase_noise 1e-11",
            alpha_resolution: Some(0.02),
            nco_phase_noise: Some(1e-11),
        },
    ];
    let reads: Vec<Read> = std::thread::scope(|s| {
        let handles: Vec<_> = cases.iter().map(|&c| s.spawn(move || run(c))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (c, r) in cases.iter().zip(&reads) {
        assert!(
            (r.floor / r.budget - 1.0).abs() < AGREEMENT,
            "{}: simulated {:.2} deg/h against the budget's {:.2}",
            c.label,
            r.floor,
            r.budget
        );
    }
    let (default, coarse, quiet) = (reads[0], reads[1], reads[2]);
    // The budget's direction, and the simulation's with the same noise realization.
    assert!(coarse.budget > default.budget && coarse.budget > quiet.budget);
    assert!(
        coarse.floor > default.floor,
        "a finer alpha_resolution did not lower the simulated BI: {:.2} -> {:.2}",
        coarse.floor,
        default.floor
    );
    assert!(
        coarse.floor > quiet.floor,
        "a lower nco_phase_noise did not lower the simulated BI: {:.2} -> {:.2}",
        coarse.floor,
        quiet.floor
    );
}
