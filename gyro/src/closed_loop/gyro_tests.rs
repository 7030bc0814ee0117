//! Unit tests of the closed-loop `Gyro` (`gyro.rs`) that need its private parts: the
//! carrier right-hand side with held coefficients against the general path; the in-place
//! quick step (`Gyro::advance_fast`) against the general step.

use super::*;
use crate::closed_loop::io::Outputs;
use crate::closed_loop::model::C;
use solver::ode::OdeSystem;
use std::cell::Cell;

thread_local! {
    /// Set: every step takes the general path (`advance_fast` declines at once).
    pub(super) static GENERAL_ONLY: Cell<bool> = const { Cell::new(false) };
    /// Steps `advance_fast` took on this thread.
    pub(super) static QUICK_STEPS: Cell<u64> = const { Cell::new(0) };
    /// Steps whose fast step `advance_fast` computed and saw declined (left to the general
    /// path with `known_decline`).
    pub(super) static KNOWN_DECLINES: Cell<u64> = const { Cell::new(0) };
}

/// What one step leaves: its result, the whole saved state (state vector, inputs, clock,
/// NCO anchor, servo, the fast path's run), the outputs, the fast path's and the
/// propagator's counters and the work spent.
type AfterStep = (String, Vec<u8>, Outputs, FastStats, String, u64);

fn after_step(g: &mut Gyro, h: f64, budget: u64) -> AfterStep {
    let r = g.advance_within(h, budget);
    (
        format!("{r:?}"),
        g.serialize(),
        g.outputs(),
        g.fast_stats(),
        format!("{:?}", g.propagator_stats()),
        g.work_spent(),
    )
}

/// The quick step does, to the bit, what the general step does from the same state: over a
/// 1 Hz rate sine with its first-order hold (builds, waits and bucket changes included), kicks
/// of the drive pair that the fast step declines (the decline passed on), a rate step, a temperature ramp and a drive-voltage change (which it leaves to the general
/// path), changes of the step size, and a budget too small for any step. It is taken for
/// most steps of the sine (else it would be dead code that costs a check).
#[test]
fn quick_step_is_the_general_path() {
    let run = |general: bool| {
        GENERAL_ONLY.set(general);
        QUICK_STEPS.set(0);
        KNOWN_DECLINES.set(0);
        let mut g = Gyro::new(GyroConfig::default(), Inputs::default()).expect("gyro");
        let mut trace = Vec::new();
        let amp = 10f64.to_radians();
        let rate = |t: f64| amp * (std::f64::consts::TAU * t).sin();
        let h = 1e-3;
        for k in 0..2500 {
            let t = k as f64 * h;
            let (r0, r1) = (rate(t), rate(t + h));
            g.set_input(Input::Rate, r0).expect("rate");
            g.set_input_derivative(Input::Rate, (r1 - r0) / h)
                .expect("derivative");
            trace.push(after_step(&mut g, h, u64::MAX));
        }
        let sine_quick = QUICK_STEPS.get();
        // Kicks of the drive pair (as a disturbance would leave it, the fast path told the
        // state moved): the fast step declines for a while, and the general path takes over.
        for _ in 0..4 {
            g.state[idx::DRIVE] *= 1.05;
            g.state[idx::DRIVE + 1] += 0.02 * g.state[idx::DRIVE];
            g.fast.forget_state();
            for _ in 0..25 {
                trace.push(after_step(&mut g, h, u64::MAX));
            }
        }
        g.set_input(Input::Rate, 0.4).expect("rate step");
        for k in 0..300 {
            let hk = [1e-3, 5e-4, 2e-3][k / 100];
            trace.push(after_step(&mut g, hk, u64::MAX));
        }
        g.set_input_derivative(Input::Temperature, 50.0)
            .expect("temperature ramp");
        for _ in 0..20 {
            trace.push(after_step(&mut g, 1e-3, u64::MAX));
        }
        g.set_input(Input::Temperature, g.inputs().temperature)
            .expect("temperature held");
        g.set_input(Input::DriveVoltage, 1.01 * g.inputs().drive_voltage)
            .expect("drive voltage");
        for _ in 0..100 {
            trace.push(after_step(&mut g, 1e-3, u64::MAX));
        }
        trace.push(after_step(&mut g, 1e-3, 0));
        trace.push(after_step(&mut g, 1e-3, u64::MAX));
        GENERAL_ONLY.set(false);
        (trace, sine_quick, QUICK_STEPS.get(), KNOWN_DECLINES.get())
    };
    let (general, general_quick, _, _) = run(true);
    let (quick, sine_quick, all_quick, declines) = run(false);
    assert_eq!(general_quick, 0);
    assert!(declines > 0, "no decline passed on to the general path");
    assert!(
        sine_quick > 2000,
        "quick steps over the sine: {sine_quick} of 2500"
    );
    assert!(
        all_quick > sine_quick,
        "the quick step also after the rate step"
    );
    assert_eq!(general.len(), quick.len());
    for (k, (a, b)) in general.iter().zip(&quick).enumerate() {
        assert_eq!(a, b, "step {k}");
    }
    assert!(quick.last().is_some_and(|t| t.0.starts_with("Ok")));
    assert!(quick[quick.len() - 2].0.contains("WorkLimit"));
}

/// The carrier right-hand side with the coefficients held over the segment (and the
/// noise products skipped when there is no noise) is the general path, which forms the
/// coefficients afresh at each `τ` from the interpolated inputs, to the bit: with zero
/// input derivatives both evaluate the same expressions.
#[test]
fn carrier_rhs_held_path_is_the_general_path() {
    let cfg = GyroConfig {
        fidelity: Fidelity::Carrier,
        ..GyroConfig::default()
    };
    let inputs = Inputs {
        rate: 0.3,
        ..Inputs::default()
    };
    let g = Gyro::new(cfg, inputs).expect("gyro");
    let quiet = g.step_model().expect("step model");
    let noisy = StepModel {
        noise: NoiseTerms {
            force: [C::new(3e-12, -2e-12), C::new(1e-12, 4e-12)],
            current: C::new(2e-12, -1e-12),
            bias_current: 5e-13,
        },
        ..quiet
    };
    let mut x: u64 = 0x2545_f491_4f6c_dd1d; // xorshift64, fixed seed
    let mut unit = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for (m, with_noise) in [(quiet, false), (noisy, true)] {
        let held = CarrierLoopOde::new(m);
        assert!(held.held.is_some());
        assert_eq!(held.noisy, with_noise);
        let general = CarrierLoopOde { held: None, ..held };
        for k in 0..200 {
            let tau = k as f64 * 5e-6;
            let y: [f64; CARRIER_DIM] =
                std::array::from_fn(|i| g.state[i] * (1.0 + 1e-3 * unit()) + 1e-9 * unit());
            let (mut a, mut b) = ([0.0; CARRIER_DIM], [0.0; CARRIER_DIM]);
            held.rhs(tau, &y, &mut a);
            general.rhs(tau, &y, &mut b);
            assert_eq!(a, b, "noise {with_noise}, tau {tau}");
        }
    }
}
