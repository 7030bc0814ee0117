//! `target/fmu/EigenGyro.fmu` as an importer meets it, through the project's own importer
//! (`fmi-host`): the contract variables, the closed loop through the C API, both fidelities,
//! bad inputs, FMU state rollback and serialization across instances (with and without
//! noise: the state carries the generator), threads.
//!
//! Needs `cargo xtask fmu` first (`cargo xtask test` runs it).

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use eigengyro_tests::fmu_path;
use fmi_host::{Fmu, Instance, InstanceOptions};
use std::f64::consts::PI;

const DPS: f64 = PI / 180.0;

fn initialized(fmu: &Fmu, name: &str, setup: impl FnOnce(&mut Instance)) -> Instance {
    let mut i = fmu.instantiate(name, InstanceOptions::default()).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    setup(&mut i);
    i.exit_initialization_mode().unwrap();
    i
}

#[test]
fn contract_variables_units_and_defaults() {
    let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
    let md = fmu.description();
    for (name, unit) in [
        ("rate", Some("rad/s")),
        ("temperature", Some("K")),
        ("drive_voltage", Some("V")),
        ("rate_estimate", Some("rad/s")),
        ("i_drive", Some("A")),
        ("drive_frequency", Some("Hz")),
        ("frequency_split", Some("Hz")),
    ] {
        let v = fmu
            .variable(name)
            .unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(md.effective_unit(v), unit, "{name}");
    }
    let mut i = initialized(&fmu, "defaults", |_| {});
    assert_eq!(i.get_real_by_name("f0").unwrap(), 3.15e6);
    assert_eq!(i.get_real_by_name("quality_factor").unwrap(), 6300.0);
    assert_eq!(i.get_real_by_name("drive_voltage").unwrap(), 0.09);
    assert_eq!(i.get_integer_by_name("fidelity").unwrap(), 1);
    assert!(i.get_boolean_by_name("pll_locked").unwrap());
    assert!(i.get_boolean_by_name("auto_align").unwrap());
    let sf = i.get_real_by_name("scale_factor").unwrap() * DPS * 1e9;
    assert!((sf - 1.62).abs() < 0.02 * 1.62, "{sf}");
    // The closed-form 0.8501037691 on the default 1/200 coefficient grid.
    assert!((i.get_real_by_name("applied_alpha_in").unwrap() - 0.85).abs() < 1e-12);
    assert!(i.get_real_by_name("frequency_split").unwrap() < 1e-6 * 3.15e6);
}

fn step_response(fidelity: i32, span: f64, h: f64) -> Vec<(f64, f64)> {
    let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
    let mut i = initialized(&fmu, "step", |i| {
        i.set_integer_by_name("fidelity", fidelity).unwrap();
    });
    // The zero-rate output (feedthrough, coefficient grid) before the step, subtracted.
    let zero_rate = i.get_real_by_name("rate_estimate").unwrap();
    i.set_real_by_name("rate", 50.0 * DPS).unwrap();
    let mut t = 0.0;
    let mut out = Vec::new();
    for _ in 0..(span / h).round() as usize {
        i.do_step(t, h, false).unwrap();
        t += h;
        out.push((t, i.get_real_by_name("rate_estimate").unwrap() - zero_rate));
    }
    out
}

#[test]
fn both_fidelities_follow_a_rate_step_and_agree() {
    let env = step_response(1, 3e-3, 2.5e-4);
    let car = step_response(2, 3e-3, 2.5e-4);
    for ((t, e), (_, c)) in env.iter().zip(&car) {
        assert!((e - c).abs() < 1e-3 * 50.0 * DPS, "t={t}: {e} vs {c}");
    }
    // First order with τ = 0.637 ms (plus the filter): at 3 ms within 2 % of the step.
    let last = env.last().unwrap().1 / DPS;
    assert!((last / 50.0 - 1.0).abs() < 0.02, "{last}");
}

#[test]
fn bad_inputs_are_errors_and_the_instance_goes_on() {
    let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
    let mut i = initialized(&fmu, "bad", |_| {});
    i.do_step(0.0, 1e-3, false).unwrap();
    let before = i.get_real_by_name("drive_frequency").unwrap();
    let rate = i.handle("rate").unwrap().value_reference;
    assert!(i.set_real(&[rate], &[f64::NAN]).is_err());
    // A refused value is fmi2Discard: the old value stays and the instance steps on.
    i.do_step(1e-3, 1e-3, false).unwrap();
    i.reset().unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    assert!(i.set_real_by_name("tuning_gain", 5.0).is_err());
    i.reset().unwrap();
    // A parameter outside its declared range is refused when set, naming the range.
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    let e = i
        .set_real_by_name("electrode_pair_angle_deg", 180.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("electrode_pair_angle_deg") && e.contains("[1, 179]"),
        "{e}"
    );
    i.reset().unwrap();
    // Two values within their ranges that break a rule between them fail at
    // initialization with the rule.
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real_by_name("f0", 1000.0).unwrap();
    let e = i.exit_initialization_mode().unwrap_err().to_string();
    assert!(e.contains("lpf_cutoff_hz") && e.contains("f0"), "{e}");
    assert!(before > 3.14e6);
}

#[test]
fn state_rollback_and_serialization_replay_bit_identically() {
    // With noise on, the saved state carries the generator: the replays draw the same noise,
    // also in a second instance initialized without noise.
    for (fidelity, noise) in [(1, false), (2, false), (1, true), (2, true)] {
        let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
        let mut a = initialized(&fmu, "a", |i| {
            i.set_integer_by_name("fidelity", fidelity).unwrap();
            i.set_boolean_by_name("noise", noise).unwrap();
            i.set_integer_by_name("seed", 77).unwrap();
        });
        let vr = |i: &Instance, n: &str| i.handle(n).unwrap().value_reference;
        let (rate, est, idrv) = (vr(&a, "rate"), vr(&a, "rate_estimate"), vr(&a, "i_drive"));
        let h = 1e-4;
        let run = |i: &mut Instance, t0: f64, n: usize| -> Vec<[f64; 2]> {
            let mut t = t0;
            (0..n)
                .map(|_| {
                    i.set_real(&[rate], &[0.5 * (1e3 * t).sin()]).unwrap();
                    i.do_step(t, h, false).unwrap();
                    t += h;
                    let mut v = [0.0; 2];
                    i.get_real(&[est, idrv], &mut v).unwrap();
                    v
                })
                .collect()
        };
        run(&mut a, 0.0, 3);
        let s = a.get_fmu_state().unwrap();
        let bytes = a.serialize_fmu_state(&s).unwrap();
        let first = run(&mut a, 3.0 * h, 6);
        // Noise on: the outputs differ from a noiseless copy of the same steps.
        if noise {
            let mut quiet = initialized(&fmu, "q", |i| {
                i.set_integer_by_name("fidelity", fidelity).unwrap();
            });
            run(&mut quiet, 0.0, 3);
            assert_ne!(run(&mut quiet, 3.0 * h, 6), first);
        }
        a.set_fmu_state(&s).unwrap();
        assert_eq!(
            run(&mut a, 3.0 * h, 6),
            first,
            "fidelity {fidelity}, noise {noise}: get/set state"
        );
        // Into a second instance via bytes.
        let mut b = initialized(&fmu, "b", |i| {
            i.set_integer_by_name("fidelity", fidelity).unwrap();
        });
        let sb = b.deserialize_fmu_state(&bytes).unwrap();
        b.set_fmu_state(&sb).unwrap();
        assert_eq!(
            run(&mut b, 3.0 * h, 6),
            first,
            "fidelity {fidelity}, noise {noise}: serialized state"
        );
        // A corrupted buffer is refused and the instance keeps working.
        let mut bad = bytes.clone();
        let k = bad.len() / 2;
        bad[k] ^= 0x10;
        assert!(b.deserialize_fmu_state(&bad).is_err());
        assert!(b.deserialize_fmu_state(&bytes[..bytes.len() - 3]).is_err());
    }
}

#[test]
fn instances_on_threads_run_in_parallel_and_independently() {
    let path = fmu_path("EigenGyro");
    let handles: Vec<_> = (0..4)
        .map(|k| {
            let p = path.clone();
            std::thread::spawn(move || {
                let fmu = Fmu::open(p).unwrap();
                let mut i = initialized(&fmu, &format!("t{k}"), |_| {});
                // The zero-rate output (feedthrough, coefficient grid), subtracted.
                let zero_rate = i.get_real_by_name("rate_estimate").unwrap();
                i.set_real_by_name("rate", k as f64 * 10.0 * DPS).unwrap();
                let mut t = 0.0;
                for _ in 0..20 {
                    i.do_step(t, 5e-4, false).unwrap();
                    t += 5e-4;
                }
                i.get_real_by_name("rate_estimate").unwrap() - zero_rate
            })
        })
        .collect();
    for (k, h) in handles.into_iter().enumerate() {
        let est = h.join().unwrap() / DPS;
        assert!(
            (est - k as f64 * 10.0).abs() < 0.01 * (k as f64 * 10.0) + 1e-6,
            "thread {k}: {est}"
        );
    }
}

#[test]
fn quiet_instance_logs_nothing_per_step() {
    let fmu = Fmu::open(fmu_path("EigenGyro")).unwrap();
    let quiet = InstanceOptions {
        logging_on: false,
        ..InstanceOptions::default()
    };
    let mut i = fmu.instantiate("quiet", quiet).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.take_messages();
    i.do_step(0.0, 1e-3, true).unwrap();
    let _ = i.get_real_by_name("rate_estimate").unwrap();
    let m = i.take_messages();
    assert!(m.is_empty(), "{m:?}");
}
