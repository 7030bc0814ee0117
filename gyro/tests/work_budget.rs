//! The work budget of a communication step (`Gyro::advance_within`): in each configuration
//! that makes internal work expensive (a coarse or fine noise grid, operator builds at a
//! high resonance, ramped inputs that form the coefficients at every evaluation, the
//! carrier fidelity), a step beyond the budget fails with `WorkLimit`, the state at the
//! step's start, having spent its budget and no more than one operation beyond it, the
//! same units on every run; ordinary steps spend a small fraction of the default budget.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::closed_loop::{DEFAULT_MAX_INTERNAL_STEPS, WORK_UNITS_PER_STEP};
use gyro::{Fidelity, Gyro, GyroConfig, GyroError, Input, Inputs};
use std::time::Instant;

/// The most one operation can overrun what was left (units): an exponential substep
/// with its two operator builds (28 evaluations, 20 units and 10 a matrix product each,
/// `14 + 3s` products for `s` doublings; `s` is 64 for `‖hL‖₁ = 2⁶³`, beyond every
/// configuration here) and two attempts (3 evaluations and 4 units each, ramped
/// evaluations at 2), or an integrator call's set-up (4 units), initial step (2
/// evaluations) and last attempt (12).
const MAX_OVERRUN: u64 = 2 * (2 * 28 + 20 + 10 * (14 + 3 * 64)) + 2 * (2 * 3 + 4);

/// What makes a step expensive, and a step that needs far more than the test's budget.
struct Case {
    what: &'static str,
    config: GyroConfig,
    temperature_rate: f64,
    h: f64,
    /// Whether the fast path is on (it takes a step without noise in one interval).
    fast: bool,
}

fn noisy(sample_rate_hz: f64) -> GyroConfig {
    let mut c = GyroConfig::default();
    c.noise.enabled = true;
    c.noise.sample_rate_hz = sample_rate_hz;
    c
}

fn cases() -> Vec<Case> {
    let mut high_f0 = noisy(1e3);
    high_f0.device.f0 = 1e8;
    let carrier = |noise| {
        let mut c = GyroConfig {
            fidelity: Fidelity::Carrier,
            ..GyroConfig::default()
        };
        c.noise.enabled = noise;
        c
    };
    let case = |what, config, temperature_rate, h| Case {
        what,
        config,
        temperature_rate,
        h,
        fast: true,
    };
    let slow = |what, config, h| Case {
        fast: false,
        ..case(what, config, 0.0, h)
    };
    vec![
        slow(
            "envelope, one long step, no fast path",
            GyroConfig::default(),
            100.0,
        ),
        slow("envelope, noise at 1 kHz, no fast path", noisy(1e3), 100.0),
        case("envelope, noise on a 10 kHz grid", noisy(1e4), 0.0, 100.0),
        case("envelope, noise on a 1 kHz grid", noisy(1e3), 0.0, 100.0),
        case("envelope, noise at 1 kHz, f0 = 1e8", high_f0, 0.0, 100.0),
        case("envelope, noise on a 1 MHz grid", noisy(1e6), 0.0, 1.0),
        case(
            "envelope, temperature ramp",
            GyroConfig::default(),
            1e-4,
            100.0,
        ),
        case("carrier, noise", carrier(true), 0.0, 1.0),
        case("carrier, temperature ramp", carrier(false), 1e-3, 1.0),
    ]
}

fn gyro(c: &Case) -> Gyro {
    let inputs = Inputs {
        rate: 0.3,
        ..Inputs::default()
    };
    let mut g = Gyro::new(c.config.clone(), inputs).unwrap();
    g.set_input_derivative(Input::Temperature, c.temperature_rate)
        .unwrap();
    g.set_fast_propagation(c.fast);
    g
}

#[test]
fn a_step_beyond_the_budget_stops_having_spent_it_the_same_way_every_time() {
    let budget = 20_000;
    let units = budget * WORK_UNITS_PER_STEP;
    for c in cases() {
        let mut g = gyro(&c);
        let before = g.outputs();
        let start = Instant::now();
        let Err(err) = g.advance_within(c.h, budget) else {
            panic!("{}: the step completed, {} units", c.what, g.work_spent());
        };
        let elapsed = start.elapsed();
        let spent = g.work_spent();
        eprintln!("{}: {spent} units of {units} ({elapsed:?}): {err}", c.what);
        let GyroError::WorkLimit { limit, reached } = err else {
            panic!("{}: {err}", c.what);
        };
        assert_eq!(limit, budget, "{}", c.what);
        assert!(
            (0.0..c.h).contains(&reached),
            "{}: reached {reached}",
            c.what
        );
        // Stopped only when the next operation did not fit: the smallest check leaves
        // less than an integrator call's set-up and one ramped attempt, and an integrator
        // run is capped at the attempts the units left pay for at 12 evaluations each,
        // while a rejected attempt evaluates 11.
        let slack = 4 + 2 * WORK_UNITS_PER_STEP;
        assert!(
            12 * (spent + slack) >= 11 * units,
            "{}: {spent} of {units}",
            c.what
        );
        assert!(
            spent <= units + MAX_OVERRUN,
            "{}: {spent} of {units}",
            c.what
        );
        // Rolled back: the state, time and outputs of the step's start.
        assert_eq!(g.time(), 0.0, "{}", c.what);
        assert_eq!(g.outputs(), before, "{}", c.what);
        // Deterministic: the same step from the same state (a fresh instance) stops at the
        // same point, the same units spent. (Not the same instance again: the fast path's
        // operators built in the failed step survive its roll-back, derived data that is
        // not part of the state, so a retry builds less and gets further.)
        let mut fresh = gyro(&c);
        assert_eq!(
            fresh.advance_within(c.h, budget).unwrap_err().to_string(),
            err.to_string()
        );
        assert_eq!(fresh.work_spent(), spent, "{}", c.what);
    }
}

/// Ordinary steps, from a locked start: 1 ms envelope and carrier steps with noise, the
/// demo's 0.1 ms envelope steps, a 1 s envelope step with and without noise, each within
/// the fraction of the default budget given with it (the carrier's 1 ms with noise, about
/// 30 000 attempted steps at 3.15 MHz, is the largest).
#[test]
fn ordinary_steps_spend_a_small_fraction_of_the_default_budget() {
    let default = DEFAULT_MAX_INTERNAL_STEPS * WORK_UNITS_PER_STEP;
    let carrier_noise = {
        let mut c = noisy(1e4);
        c.fidelity = Fidelity::Carrier;
        c
    };
    // (what, configuration, step, steps, the largest fraction of the default allowed)
    let cases: [(&str, GyroConfig, f64, usize, f64); 6] = [
        ("envelope 1 ms, noise", noisy(1e4), 1e-3, 50, 0.01),
        ("envelope 0.1 ms", GyroConfig::default(), 1e-4, 50, 0.01),
        ("envelope 0.1 ms, noise", noisy(1e4), 1e-4, 50, 0.01),
        ("envelope 1 s", GyroConfig::default(), 1.0, 3, 0.05),
        ("envelope 1 s, noise", noisy(1e4), 1.0, 3, 0.1),
        ("carrier 1 ms, noise", carrier_noise, 1e-3, 2, 0.25),
    ];
    for (what, config, h, n, fraction) in cases {
        let inputs = Inputs {
            rate: 0.3,
            ..Inputs::default()
        };
        let mut g = Gyro::new(config, inputs).unwrap();
        let mut most = 0;
        for _ in 0..n {
            g.advance_within(h, DEFAULT_MAX_INTERNAL_STEPS).unwrap();
            most = most.max(g.work_spent());
        }
        let share = most as f64 / default as f64;
        eprintln!("{what}: at most {most} units a step, {share:.2e} of the default");
        assert!(share <= fraction, "{what}: {share}");
    }
}

/// With the drive switched off the resonator decays without bound, through the subnormal
/// range where arithmetic is about a hundred times slower: a step flushes subnormals to
/// zero, so no output is ever subnormal (each is normal or zero) while the amplitude
/// decays past `f64::MIN_POSITIVE` (1 ms steps to 0.6 s: from ~1e-9 A at a time constant of
/// 0.64 ms it crosses the subnormal range between 0.44 s and 0.47 s).
#[test]
fn a_decaying_state_never_turns_subnormal() {
    let mut g = Gyro::new(GyroConfig::default(), Inputs::default()).unwrap();
    g.set_input(Input::DriveVoltage, 0.0).unwrap();
    for k in 0..600 {
        g.advance_within(1e-3, DEFAULT_MAX_INTERNAL_STEPS).unwrap();
        let o = g.outputs();
        for (name, v) in [
            ("i_drive_amplitude", o.i_drive_amplitude),
            ("i_sense_inphase", o.i_sense_inphase),
            ("i_sense_quadrature", o.i_sense_quadrature),
            ("i_drive", o.i_drive),
        ] {
            assert!(!v.is_subnormal(), "step {k}: {name} = {v:e}");
        }
    }
}
