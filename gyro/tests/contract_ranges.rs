//! The contract table's ranges against the model: every input and parameter at each bound
//! of its declared range (the others at their start values) validates and initializes
//! with finite outputs and calibration, and a short step stays finite — or is refused by
//! an explicit rule between two values (the cutoff below 5 % of `f0`, the damping's
//! definiteness, a drive on at initialization), never with a non-finite value. The
//! bounds come from the table itself.

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use gyro::closed_loop::Gyro;
use gyro::config::Config;
use gyro::contract::{Kind, Output, CONTRACT};
use gyro::error::{GyroError, Rule};

/// Initialize at `config` and take one step of `h`: the outputs and calibration must be
/// finite throughout.
fn run(config: &Config, h: f64) -> Result<(), GyroError> {
    config.validate()?;
    let mut g = Gyro::new(config.gyro.clone(), config.inputs)?;
    let c = g.calibration();
    assert!(
        c.scale_factor.is_finite() && c.omega_lock.is_finite() && c.drive_amplitude.is_finite(),
        "{c:?}"
    );
    let finite = |g: &Gyro, when: &str| {
        let y = g.outputs();
        for o in Output::ALL {
            assert!(y.get(o).is_finite(), "{} {when}: {y:?}", o.name());
        }
    };
    finite(&g, "after initialization");
    g.advance(h)?;
    finite(&g, "after a step");
    Ok(())
}

#[test]
fn every_bound_initializes_with_finite_outputs_or_breaks_a_named_rule() {
    let mut refused = Vec::new();
    let mut ran = 0;
    for e in CONTRACT.iter().filter(|e| e.is_settable()) {
        let Some(r) = e.range else {
            assert!(
                matches!(e.kind, Kind::Boolean | Kind::Enumeration(_)),
                "{} is settable without a range",
                e.name
            );
            continue;
        };
        for bound in [r.min, r.max] {
            let mut c = Config::default();
            c.set_entry(e, bound)
                .unwrap_or_else(|err| panic!("{} = {bound} refused: {err}", e.name));
            match run(&c, 1e-4) {
                Ok(()) => ran += 1,
                // The tuning loop closed through the pickoff feedthrough is a rule between
                // the gain and C_fp that every parameter scaling k_ref/η_d² = ω Q R_m can
                // break: named by the two it is between.
                Err(
                    err @ GyroError::Inconsistent {
                        rule: Rule::FeedbackLoopStable,
                        ..
                    },
                ) => {
                    assert!(err.to_string().contains("feedthrough_pickoff"), "{err}");
                    refused.push(format!("{} = {bound} (feedback loop)", e.name));
                }
                Err(err @ (GyroError::Inconsistent { .. } | GyroError::NoDriveAtStart { .. })) => {
                    assert!(err.to_string().contains(e.name), "{err}");
                    refused.push(format!("{} = {bound}", e.name));
                }
                Err(err) => panic!("{} = {bound}: {err}", e.name),
            }
        }
    }
    // The rules refuse a few bounds only: f0 at its minimum with the default cutoff, the
    // cutoff at its maximum with the default f0, no drive at initialization, and a 1 GΩ
    // motional resistance with the default 10 fF pickoff feedthrough (k_ref/η_d² = ω Q R_m
    // makes the feedback loop's return difference negative).
    assert_eq!(
        refused,
        [
            "drive_voltage = 0",
            "f0 = 1000",
            "motional_resistance = 1000000000 (feedback loop)",
            "lpf_cutoff_hz = 1000000"
        ],
        "{ran} ran"
    );
}
