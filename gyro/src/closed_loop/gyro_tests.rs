//! Unit tests of the closed-loop `Gyro` (`gyro.rs`) that need its private parts: the
//! carrier right-hand side with held coefficients against the general path.

use super::*;
use crate::closed_loop::model::C;
use solver::ode::OdeSystem;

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
