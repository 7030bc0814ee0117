//! VehicleYaw.fmu through its C API, as an importer calls it: instantiation, the state
//! machine, get/set checks, stepping, input derivatives, FMU states, reset, logging.
//! Loaded by `fmi-host`; the calls go through its raw function table, so each test
//! sees the FMU's own status codes (see the `eigengyro_tests` crate docs).

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::ffi::{c_char, CString};
use std::ptr;

use eigengyro_tests::{open, outputs, quiet, vr, Raw};
use fmi_host::ffi::{
    Fmi2CallbackFunctions, Fmi2Component, Fmi2FmuState, Fmi2Functions, Fmi2Status, Fmi2String,
    Fmi2Type, FMI2_CO_SIMULATION, FMI2_DISCARD, FMI2_ERROR, FMI2_FALSE, FMI2_MODEL_EXCHANGE,
    FMI2_OK, FMI2_TRUE,
};
use fmi_host::{Echo, Fmu, Instance, InstanceOptions, LogMessage, MessageLog, StatusKind};

fn setup() -> Fmu {
    open("VehicleYaw")
}

fn instantiate_raw(
    f: &Fmi2Functions,
    name: Option<&str>,
    ty: Fmi2Type,
    guid: &str,
    resource: Option<&str>,
    cb: Option<&Fmi2CallbackFunctions>,
) -> Fmi2Component {
    let name = name.map(|n| CString::new(n).unwrap());
    let guid = CString::new(guid).unwrap();
    let res = resource.map(|r| CString::new(r).unwrap());
    // SAFETY: valid or NULL pointers, as the tests intend.
    unsafe {
        (f.instantiate)(
            name.as_ref().map_or(ptr::null(), |n| n.as_ptr()),
            ty,
            guid.as_ptr(),
            res.as_ref().map_or(ptr::null(), |r| r.as_ptr()),
            cb.map_or(ptr::null(), |c| c as *const _),
            FMI2_FALSE,
            FMI2_FALSE,
        )
    }
}

#[test]
fn instantiate_rejects_bad_arguments_with_a_logged_reason() {
    let fmu = setup();
    let f = fmu.functions();
    let log = MessageLog::new(Echo::Silent);
    let cb = log.callbacks();
    let guid = fmu.description().guid.clone();
    let cases: [(Option<&str>, Fmi2Type, &str, &str); 4] = [
        (
            Some("v"),
            FMI2_CO_SIMULATION,
            "{00000000-0000-0000-0000-000000000000}",
            "GUID",
        ),
        (Some("v"), FMI2_MODEL_EXCHANGE, &guid, "Co-Simulation"),
        (Some(""), FMI2_CO_SIMULATION, &guid, "empty"),
        (None, FMI2_CO_SIMULATION, &guid, "NULL"),
    ];
    for (name, ty, g, why) in cases {
        let c = instantiate_raw(f, name, ty, g, None, Some(&cb));
        assert!(c.is_null(), "{why}");
        let recs = log.take();
        assert_eq!(recs.len(), 1, "{why}: {recs:?}");
        assert_eq!(recs[0].status, FMI2_ERROR);
        assert!(recs[0].message.contains(why), "{why}: {}", recs[0].message);
    }
    // No callbacks, or no logger: NULL (nobody to tell).
    assert!(instantiate_raw(f, Some("v"), FMI2_CO_SIMULATION, &guid, None, None).is_null());
    let no_logger = Fmi2CallbackFunctions { logger: None, ..cb };
    assert!(instantiate_raw(
        f,
        Some("v"),
        FMI2_CO_SIMULATION,
        &guid,
        None,
        Some(&no_logger)
    )
    .is_null());
    // Resource locations in every accepted spelling, and none.
    let dir = fmu.unpacked_dir().display().to_string();
    let encoded = dir.replace('-', "%2D");
    assert_ne!(encoded, dir, "the encoded spelling differs");
    for res in [
        Some(format!("file://{dir}/resources")),
        Some(format!("file:{dir}/resources")),
        Some(format!("file://{encoded}/resources")),
        None,
    ] {
        let c = instantiate_raw(
            f,
            Some("v"),
            FMI2_CO_SIMULATION,
            &guid,
            res.as_deref(),
            Some(&cb),
        );
        assert!(!c.is_null(), "{res:?}");
        // SAFETY: live instance.
        unsafe { (f.free_instance)(c) };
    }
    assert!(log.take().iter().all(|r| r.status != FMI2_ERROR));
}

/// Call `call` on a fresh instance brought to `stage`; return the status and what the
/// FMU logged.
fn in_state(
    fmu: &Fmu,
    stage: u8,
    call: impl FnOnce(&Instance) -> Fmi2Status,
) -> (Fmi2Status, Vec<LogMessage>) {
    let inst = fmu.instantiate("v", quiet()).unwrap();
    let (f, c) = (inst.functions(), inst.component_ptr());
    // SAFETY: live instance.
    unsafe {
        if stage >= 1 {
            assert_eq!(
                (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                FMI2_OK
            );
            assert_eq!((f.enter_initialization_mode)(c), FMI2_OK);
        }
        if stage >= 2 {
            assert_eq!((f.exit_initialization_mode)(c), FMI2_OK);
            assert_eq!(inst.raw_step(0.0, 0.01), FMI2_OK);
        }
        if stage >= 3 {
            assert_eq!((f.terminate)(c), FMI2_OK);
        }
    }
    let s = call(&inst);
    (s, inst.take_messages())
}

#[test]
fn calls_outside_the_state_machine_return_error_with_a_message() {
    let fmu = setup();
    let y = vr(&fmu, "yaw_rate");
    let input = vr(&fmu, "steering_input");
    // stage: 0 instantiated, 1 initialization mode, 2 step complete, 3 terminated.
    type Call = Box<dyn Fn(&Instance) -> Fmi2Status>;
    let calls: Vec<(&str, Call, [bool; 4])> = vec![
        (
            "doStep",
            Box::new(|i: &Instance| i.raw_step(0.01, 0.01)),
            [false, false, true, false],
        ),
        (
            "getReal",
            Box::new(move |i: &Instance| i.raw_get_reals(&[y]).0),
            [false, true, true, true],
        ),
        (
            "enterInit",
            Box::new(|i: &Instance| i.raw_call(|f| f.enter_initialization_mode)),
            [true, false, false, false],
        ),
        (
            "exitInit",
            Box::new(|i: &Instance| i.raw_call(|f| f.exit_initialization_mode)),
            [false, true, false, false],
        ),
        (
            "terminate",
            Box::new(|i: &Instance| i.raw_call(|f| f.terminate)),
            [false, false, true, false],
        ),
        (
            "setupExperiment",
            // SAFETY: live instance.
            Box::new(|i: &Instance| unsafe {
                (i.functions().setup_experiment)(
                    i.component_ptr(),
                    FMI2_FALSE,
                    0.0,
                    0.0,
                    FMI2_FALSE,
                    0.0,
                )
            }),
            [true, false, false, false],
        ),
        (
            "setInput",
            Box::new(move |i: &Instance| i.raw_set_reals(&[input], &[0.1])),
            [true, true, true, false],
        ),
        (
            "reset",
            Box::new(|i: &Instance| i.raw_call(|f| f.reset)),
            [true, true, true, true],
        ),
    ];
    for (name, call, allowed) in &calls {
        for (stage, &ok) in allowed.iter().enumerate() {
            // doStep continuity: in stage 2 the instance is at t = 0.01.
            let (s, recs) = in_state(&fmu, stage as u8, call);
            if ok {
                assert_eq!(s, FMI2_OK, "{name} in stage {stage}: {recs:?}");
            } else {
                assert_eq!(s, FMI2_ERROR, "{name} in stage {stage}");
                assert!(
                    recs.iter()
                        .any(|r| r.status == FMI2_ERROR && r.message.contains("not allowed")),
                    "{name} in stage {stage}: {recs:?}"
                );
            }
        }
    }
    // Unsupported functions: fmi2Error with the reason.
    let (s, recs) = in_state(&fmu, 2, |i| {
        let g = i.functions().get_directional_derivative.unwrap();
        // SAFETY: live instance, empty arrays.
        unsafe {
            g(
                i.component_ptr(),
                ptr::null(),
                0,
                ptr::null(),
                0,
                ptr::null(),
                ptr::null_mut(),
            )
        }
    });
    assert_eq!(s, FMI2_ERROR);
    assert!(recs[0].message.contains("not supported"));
    let (s, recs) = in_state(&fmu, 2, |i| unsafe {
        // SAFETY: as above.
        (i.functions().get_real_output_derivatives)(
            i.component_ptr(),
            ptr::null(),
            0,
            ptr::null(),
            ptr::null_mut(),
        )
    });
    assert_eq!(s, FMI2_ERROR);
    assert!(recs[0].message.contains("maxOutputDerivativeOrder"));
    let (s, recs) = in_state(&fmu, 2, |i| i.raw_call(|f| f.cancel_step));
    assert_eq!(s, FMI2_ERROR);
    assert!(!recs.is_empty());
    // After an error only diagnostics, FMU-state functions, reset and free work.
    let (s, _) = in_state(&fmu, 0, |i| {
        assert_eq!(i.raw_step(0.0, 0.1), FMI2_ERROR);
        assert_eq!(i.raw_get_reals(&[y]).0, FMI2_OK);
        assert_eq!(i.raw_call(|f| f.enter_initialization_mode), FMI2_ERROR);
        i.raw_call(|f| f.reset)
    });
    assert_eq!(s, FMI2_OK);
}

#[test]
fn null_and_foreign_instance_pointers_are_rejected() {
    let fmu = setup();
    let f = fmu.functions();
    let mut junk = [0u64; 64];
    let foreign = junk.as_mut_ptr() as Fmi2Component;
    // SAFETY: the FMU must check these pointers before using them.
    unsafe {
        for c in [ptr::null_mut(), foreign] {
            assert_eq!((f.do_step)(c, 0.0, 0.1, FMI2_TRUE), FMI2_ERROR);
            assert_eq!((f.reset)(c), FMI2_ERROR);
            assert_eq!((f.get_real)(c, ptr::null(), 0, ptr::null_mut()), FMI2_ERROR);
            (f.free_instance)(c);
        }
    }
    assert!(junk.iter().all(|&w| w == 0), "foreign memory untouched");
}

#[test]
fn get_and_set_check_types_value_references_and_arrays() {
    let fmu = setup();
    let f = fmu.functions();
    let inst = fmu.instantiate("v", quiet()).unwrap();
    inst.raw_initialize();
    let scenario = vr(&fmu, "scenario");
    // SAFETY: arrays of the stated lengths, or NULL as the checks intend.
    unsafe {
        let c = inst.component_ptr();
        let mut i = [0];
        assert_eq!((f.get_integer)(c, &scenario, 1, i.as_mut_ptr()), FMI2_OK);
        assert_eq!(i[0], 4, "double_lane_change by default");
        // nvr = 0 with NULL arrays is a valid no-op.
        assert_eq!((f.get_real)(c, ptr::null(), 0, ptr::null_mut()), FMI2_OK);
        assert_eq!((f.get_boolean)(c, ptr::null(), 0, ptr::null_mut()), FMI2_OK);
    }
    for (what, call) in [
        (
            "unknown Real vr",
            Box::new(|c| unsafe { (f.get_real)(c, &1000, 1, [0.0].as_mut_ptr()) })
                as Box<dyn Fn(Fmi2Component) -> Fmi2Status>,
        ),
        (
            "Boolean vr",
            Box::new(|c| unsafe { (f.get_boolean)(c, &0, 1, [0].as_mut_ptr()) }),
        ),
        (
            "String vr",
            Box::new(|c| unsafe { (f.get_string)(c, &0, 1, [ptr::null()].as_mut_ptr()) }),
        ),
        (
            "NULL vr array",
            Box::new(|c| unsafe { (f.get_real)(c, ptr::null(), 2, [0.0; 2].as_mut_ptr()) }),
        ),
        (
            "NULL value array",
            Box::new(|c| unsafe { (f.set_real)(c, &0, 1, ptr::null()) }),
        ),
        (
            "enumeration value not an item (refused: fmi2Discard)",
            Box::new(move |c| unsafe { (f.set_integer)(c, &scenario, 1, &7) }),
        ),
    ] {
        let expected = if what.contains("fmi2Discard") {
            FMI2_DISCARD
        } else {
            FMI2_ERROR
        };
        let inst = fmu.instantiate("v", quiet()).unwrap();
        let c = inst.component_ptr();
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
                FMI2_OK
            );
            assert_eq!((f.enter_initialization_mode)(c), FMI2_OK);
        }
        assert_eq!(call(c), expected, "{what}");
        let recs = inst.take_messages();
        assert!(
            !recs.is_empty() && recs[0].status == expected,
            "{what}: {recs:?}"
        );
    }
}

#[test]
fn fixed_parameters_and_outputs_cannot_be_set_after_initialization() {
    let fmu = setup();
    let speed = vr(&fmu, "speed");
    let inst = fmu.instantiate("v", quiet()).unwrap();
    assert_eq!(inst.raw_set_reals(&[speed], &[25.0]), FMI2_OK);
    inst.raw_initialize();
    assert_eq!(inst.raw_set_reals(&[speed], &[30.0]), FMI2_ERROR);
    assert!(inst.take_messages()[0].message.contains("`speed`"));
    assert_eq!(inst.raw_get_reals(&[speed]).1, [25.0], "unchanged");
    let inst = fmu.instantiate("v", quiet()).unwrap();
    inst.raw_initialize();
    assert_eq!(
        inst.raw_set_reals(&[vr(&fmu, "yaw_rate")], &[1.0]),
        FMI2_ERROR
    );
    let inst = fmu.instantiate("v", quiet()).unwrap();
    inst.raw_initialize();
    assert_eq!(
        inst.raw_set_reals(&[vr(&fmu, "yaw_rate_gain")], &[1.0]),
        FMI2_ERROR
    );
    // Out-of-domain parameter values are refused before initialization too (a refused
    // value is fmi2Discard: the instance stays usable).
    let inst = fmu.instantiate("v", quiet()).unwrap();
    assert_eq!(inst.raw_set_reals(&[speed], &[-1.0]), FMI2_DISCARD);
    inst.raw_initialize();
    let fresh = fmu.instantiate("v", quiet()).unwrap();
    fresh.raw_initialize();
    assert_eq!(
        inst.raw_get_reals(&[speed]).1,
        fresh.raw_get_reals(&[speed]).1,
        "the start value stays"
    );
}

#[test]
fn non_finite_input_is_rejected_and_the_instance_keeps_its_last_good_state() {
    let fmu = setup();
    let f = fmu.functions();
    let inst = fmu.instantiate("v", quiet()).unwrap();
    let c = inst.component_ptr();
    inst.raw_initialize();
    let mut t = 0.0;
    for _ in 0..150 {
        assert_eq!(inst.raw_step(t, 0.01), FMI2_OK);
        t += 0.01;
    }
    let outs = outputs(&fmu);
    let input = vr(&fmu, "steering_input");
    let mut saved: Fmi2FmuState = ptr::null_mut();
    // SAFETY: live instance, out-pointer.
    assert_eq!(
        unsafe { (f.get_fmu_state.unwrap())(c, &mut saved) },
        FMI2_OK
    );
    let before = inst.raw_get_reals(&outs).1;
    let input_before = inst.raw_get_reals(&[input]).1;
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(inst.raw_set_reals(&[input], &[bad]), FMI2_DISCARD);
        assert_eq!(inst.raw_get_reals(&outs).1, before);
        assert_eq!(inst.raw_get_reals(&[input]).1, input_before);
    }
    // Still usable as it is (the refusal was fmi2Discard, not fmi2Error) ...
    assert_eq!(inst.raw_step(t, 0.01), FMI2_OK);
    // ... and a roll back to the saved state carries on from there.
    // SAFETY: state from this instance.
    unsafe {
        assert_eq!((f.set_fmu_state.unwrap())(c, saved), FMI2_OK);
        assert_eq!(inst.raw_step(t, 0.01), FMI2_OK);
        assert_eq!((f.free_fmu_state.unwrap())(c, &mut saved), FMI2_OK);
    }
    assert!(saved.is_null());
}

#[test]
fn do_step_checks_continuity_and_size_and_supports_variable_steps() {
    let fmu = setup();
    let r = vr(&fmu, "yaw_rate");
    let run = |steps: &[f64]| {
        let inst = fmu.instantiate("v", quiet()).unwrap();
        inst.raw_initialize();
        let mut t = 0.0;
        for &h in steps {
            assert_eq!(inst.raw_step(t, h), FMI2_OK, "t = {t}");
            t += h;
        }
        inst.raw_get_reals(&[r]).1[0]
    };
    // 400 steps of 0.01 (t accumulates rounding) against alternating 0.003 / 0.017.
    let fixed = run(&[0.01; 400]);
    let variable = run(&[0.003, 0.017].repeat(200));
    // Both integrate to rtol = 1e-8 with a global error a small multiple of it; 1e-6
    // of the value leaves a margin of 100.
    assert!(
        (fixed - variable).abs() <= 1e-6 * fixed.abs(),
        "{fixed} vs {variable}"
    );
    for (t, h) in [
        (1e-6, 0.01),
        (0.0, 0.0),
        (0.0, -0.01),
        (0.0, f64::NAN),
        (f64::INFINITY, 0.01),
    ] {
        let inst = fmu.instantiate("v", quiet()).unwrap();
        inst.raw_initialize();
        assert_eq!(inst.raw_step(t, h), FMI2_ERROR, "t = {t}, h = {h}");
    }
    // A defined stop time bounds the steps.
    let inst = fmu.instantiate("v", quiet()).unwrap();
    let (f, c) = (inst.functions(), inst.component_ptr());
    // SAFETY: live instance.
    unsafe {
        assert_eq!(
            (f.setup_experiment)(c, FMI2_TRUE, 1e-6, 0.0, FMI2_TRUE, 0.5),
            FMI2_OK
        );
        assert_eq!((f.enter_initialization_mode)(c), FMI2_OK);
        assert_eq!((f.exit_initialization_mode)(c), FMI2_OK);
    }
    assert_eq!(
        inst.raw_get_reals(&[vr(&fmu, "rtol")]).1,
        [1e-6],
        "tolerance taken as rtol"
    );
    assert_eq!(inst.raw_step(0.0, 0.5), FMI2_OK);
    assert_eq!(inst.raw_step(0.5, 0.1), FMI2_ERROR);
}

fn external_steering(fmu: &Fmu) -> Instance {
    let inst = fmu.instantiate("v", quiet()).unwrap();
    let scenario = vr(fmu, "scenario");
    // SAFETY: live instance.
    assert_eq!(
        unsafe { (inst.functions().set_integer)(inst.component_ptr(), &scenario, 1, &1) },
        FMI2_OK
    );
    inst.raw_initialize();
    inst
}

#[test]
fn input_derivatives_extrapolate_linearly_and_are_cleared_by_a_new_value() {
    let fmu = setup();
    let f = fmu.functions();
    let (u, delta, r) = (
        vr(&fmu, "steering_input"),
        vr(&fmu, "steering_angle"),
        vr(&fmu, "yaw_rate"),
    );
    let ratio = 16.0;
    // Ramp u(t) = 0.1 + 0.2 t given once with its derivative, large steps.
    let ramp = external_steering(&fmu);
    assert_eq!(ramp.raw_set_reals(&[u], &[0.1]), FMI2_OK);
    // SAFETY: arrays of length 1.
    assert_eq!(
        unsafe { (f.set_real_input_derivatives)(ramp.component_ptr(), &u, 1, &1, &0.2) },
        FMI2_OK
    );
    for k in 0..10 {
        assert_eq!(ramp.raw_step(k as f64 * 0.1, 0.1), FMI2_OK);
    }
    let d = ramp.raw_get_reals(&[delta]).1[0];
    assert!(
        (d - (0.1 + 0.2 * 1.0) / ratio).abs() <= 4.0 * f64::EPSILON * d,
        "{d}"
    );
    // The same ramp set as held values every 1 ms approximates it to O(h).
    let held = external_steering(&fmu);
    for k in 0..1000 {
        let t = k as f64 * 0.001;
        assert_eq!(
            held.raw_set_reals(&[u], &[0.1 + 0.2 * (t + 0.0005)]),
            FMI2_OK
        );
        assert_eq!(held.raw_step(t, 0.001), FMI2_OK);
    }
    let (r_ramp, r_held) = (ramp.raw_get_reals(&[r]).1[0], held.raw_get_reals(&[r]).1[0]);
    // Midpoint-held inputs: error O(h²) · |u''| = 0 for a ramp, plus the rtol 1e-8
    // integration; 1e-6 relative is generous.
    assert!(
        (r_ramp - r_held).abs() <= 1e-6 * r_ramp.abs(),
        "{r_ramp} vs {r_held}"
    );
    // Setting the value again clears the derivative: held from then on.
    assert_eq!(ramp.raw_set_reals(&[u], &[0.5]), FMI2_OK);
    assert_eq!(ramp.raw_step(1.0, 0.5), FMI2_OK);
    assert_eq!(ramp.raw_get_reals(&[delta]).1, [0.5 / ratio]);
    // Orders other than 1, and non-inputs, are errors.
    // SAFETY: arrays of length 1.
    unsafe {
        assert_eq!(
            (f.set_real_input_derivatives)(ramp.component_ptr(), &u, 1, &2, &0.1),
            FMI2_ERROR
        );
        let other = external_steering(&fmu);
        assert_eq!(
            (f.set_real_input_derivatives)(other.component_ptr(), &r, 1, &1, &0.1),
            FMI2_ERROR
        );
    }
}

fn record_run(inst: &Instance, fmu: &Fmu, t0: f64, n: usize) -> Vec<u64> {
    let outs = outputs(fmu);
    let mut bits = Vec::new();
    let mut t = t0;
    for _ in 0..n {
        assert_eq!(inst.raw_step(t, 0.01), FMI2_OK);
        t += 0.01;
        bits.extend(inst.raw_get_reals(&outs).1.iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn fmu_states_replay_bit_identically_and_corrupt_buffers_are_rejected() {
    let fmu = setup();
    let f = fmu.functions();
    let (get_state, set_state, free_state) = (
        f.get_fmu_state.unwrap(),
        f.set_fmu_state.unwrap(),
        f.free_fmu_state.unwrap(),
    );
    let (state_size, serialize, deserialize) = (
        f.serialized_fmu_state_size.unwrap(),
        f.serialize_fmu_state.unwrap(),
        f.deserialize_fmu_state.unwrap(),
    );
    let a = fmu.instantiate("a", quiet()).unwrap();
    let ca = a.component_ptr();
    a.raw_initialize();
    let mut t = 0.0;
    for _ in 0..200 {
        assert_eq!(a.raw_step(t, 0.01), FMI2_OK);
        t += 0.01;
    }
    let mut s: Fmi2FmuState = ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: out-pointers and a buffer of the reported size.
    let bytes = unsafe {
        assert_eq!(get_state(ca, &mut s), FMI2_OK);
        assert_eq!(state_size(ca, s, &mut size), FMI2_OK);
        let mut buf = vec![0 as c_char; size];
        assert_eq!(serialize(ca, s, buf.as_mut_ptr(), size), FMI2_OK);
        buf
    };
    let first = record_run(&a, &fmu, t, 300);
    // SAFETY: state of this instance.
    assert_eq!(unsafe { set_state(ca, s) }, FMI2_OK);
    assert_eq!(
        record_run(&a, &fmu, t, 300),
        first,
        "rollback replays bit-identically"
    );
    // Deserialized into a fresh instance (in state instantiated) of the same FMU.
    let b = fmu.instantiate("b", quiet()).unwrap();
    let cb = b.component_ptr();
    let mut sb: Fmi2FmuState = ptr::null_mut();
    // SAFETY: buffer of `size` bytes, out-pointer.
    unsafe {
        assert_eq!(deserialize(cb, bytes.as_ptr(), size, &mut sb), FMI2_OK);
        assert_eq!(set_state(cb, sb), FMI2_OK);
    }
    assert_eq!(
        record_run(&b, &fmu, t, 300),
        first,
        "serialized state replays bit-identically"
    );
    // Corrupt, truncated and foreign buffers and states are refused; values unchanged.
    let outs = outputs(&fmu);
    for (what, buf) in [
        ("flipped byte", {
            let mut x = bytes.clone();
            x[size / 2] ^= 1;
            x
        }),
        ("truncated", bytes[..size - 1].to_vec()),
        ("empty", Vec::new()),
        ("foreign", vec![7 as c_char; size]),
    ] {
        let c = fmu.instantiate("c", quiet()).unwrap();
        c.raw_initialize();
        assert_eq!(c.raw_step(0.0, 0.01), FMI2_OK);
        let before = c.raw_get_reals(&outs).1;
        let mut sc: Fmi2FmuState = ptr::null_mut();
        // SAFETY: buffer of its length.
        let st = unsafe { deserialize(c.component_ptr(), buf.as_ptr(), buf.len(), &mut sc) };
        assert_eq!(st, FMI2_ERROR, "{what}");
        assert!(sc.is_null(), "{what}");
        assert_eq!(c.raw_get_reals(&outs).1, before, "{what}");
        assert!(
            c.take_messages().iter().any(|r| r.status == FMI2_ERROR),
            "{what}"
        );
    }
    let mut junk = [0u64; 16];
    // SAFETY: a foreign pointer as FMU state must be rejected without being used.
    unsafe {
        assert_eq!(set_state(cb, junk.as_mut_ptr() as Fmi2FmuState), FMI2_ERROR);
        assert_eq!(free_state(ca, &mut s), FMI2_OK);
        assert!(s.is_null());
        assert_eq!(free_state(cb, &mut sb), FMI2_OK);
    }
}

#[test]
fn reset_restores_start_values_and_clears_the_terminated_flag() {
    let fmu = setup();
    let f = fmu.functions();
    let speed = vr(&fmu, "speed");
    let inst = fmu.instantiate("v", quiet()).unwrap();
    let c = inst.component_ptr();
    assert_eq!(inst.raw_set_reals(&[speed], &[33.0]), FMI2_OK);
    inst.raw_initialize();
    for k in 0..100 {
        assert_eq!(inst.raw_step(k as f64 * 0.02, 0.02), FMI2_OK);
    }
    let mut term = FMI2_FALSE;
    let mut last = 0.0;
    let kind = |k: StatusKind| k as i32;
    // SAFETY: live instance, out-pointers.
    unsafe {
        assert_eq!(
            (f.get_real_status)(c, kind(StatusKind::LastSuccessfulTime), &mut last),
            FMI2_OK
        );
        assert!((last - 2.0).abs() < 1e-12);
        assert_eq!((f.terminate)(c), FMI2_OK);
        assert_eq!(
            (f.get_boolean_status)(c, kind(StatusKind::Terminated), &mut term),
            FMI2_OK
        );
        assert_eq!(term, FMI2_TRUE);
        assert_eq!((f.reset)(c), FMI2_OK);
    }
    inst.raw_initialize();
    assert_eq!(inst.raw_get_reals(&[speed]).1, [20.0]);
    assert_eq!(
        inst.raw_get_reals(&[vr(&fmu, "yaw_rate"), vr(&fmu, "lateral_position")])
            .1,
        [0.0, 0.0]
    );
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            (f.get_boolean_status)(c, kind(StatusKind::Terminated), &mut term),
            FMI2_OK
        );
        assert_eq!(term, FMI2_FALSE);
        let mut st = FMI2_OK;
        assert_eq!(
            (f.get_status)(c, kind(StatusKind::DoStepStatus), &mut st),
            FMI2_DISCARD
        );
        let mut s: Fmi2String = ptr::null();
        assert_eq!(
            (f.get_string_status)(c, kind(StatusKind::PendingStatus), &mut s),
            FMI2_DISCARD
        );
        let mut i = 0;
        assert_eq!(
            (f.get_integer_status)(c, kind(StatusKind::DoStepStatus), &mut i),
            FMI2_DISCARD
        );
        // Not an fmi2StatusKind.
        assert_eq!((f.get_real_status)(c, 9, &mut last), FMI2_ERROR);
    }
}

#[test]
fn free_instance_works_in_every_state() {
    let fmu = setup();
    let f = fmu.functions();
    for stage in 0..5 {
        let log = MessageLog::new(Echo::Silent);
        let cb = log.callbacks();
        let c = instantiate_raw(
            f,
            Some("v"),
            FMI2_CO_SIMULATION,
            &fmu.description().guid,
            None,
            Some(&cb),
        );
        assert!(!c.is_null());
        // SAFETY: live instance, freed exactly once at the end.
        unsafe {
            if stage >= 1 {
                (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0);
                (f.enter_initialization_mode)(c);
            }
            if stage >= 2 {
                (f.exit_initialization_mode)(c);
                (f.do_step)(c, 0.0, 0.01, FMI2_TRUE);
            }
            if stage == 3 {
                (f.terminate)(c);
            }
            if stage == 4 {
                assert_eq!((f.do_step)(c, 5.0, 0.01, FMI2_TRUE), FMI2_ERROR); // error state
            }
            (f.free_instance)(c);
        }
    }
}

#[test]
fn percent_signs_in_logged_text_are_passed_verbatim() {
    let fmu = setup();
    let name = "%s%n%s%d";
    let logging_on = InstanceOptions {
        logging_on: true,
        ..quiet()
    };
    let inst = fmu.instantiate(name, logging_on).unwrap();
    inst.raw_initialize();
    let recs = inst.take_messages();
    assert!(!recs.is_empty(), "logCalls is on");
    assert!(recs.iter().all(|r| r.instance == name));
    assert!(recs.iter().any(|r| r.message.contains(name)), "{recs:?}");
    let bad = CString::new("%n%n%s").unwrap();
    let cats = [bad.as_ptr()];
    // SAFETY: one category string.
    assert_eq!(
        unsafe {
            (inst.functions().set_debug_logging)(inst.component_ptr(), FMI2_TRUE, 1, cats.as_ptr())
        },
        FMI2_ERROR
    );
    let recs = inst.take_messages();
    assert!(
        recs.iter()
            .any(|r| r.status == FMI2_ERROR && r.message.contains("`%n%n%s`")),
        "{recs:?}"
    );
}

#[test]
fn debug_logging_honours_categories() {
    let fmu = setup();
    let inst = fmu.instantiate("v", quiet()).unwrap();
    inst.raw_initialize();
    let mut t = 0.0;
    for _ in 0..300 {
        inst.raw_step(t, 0.01);
        t += 0.01;
    }
    assert!(
        inst.take_messages().is_empty(),
        "logging off: no debug messages"
    );
    let events = CString::new("logEvents").unwrap();
    // SAFETY: one category string.
    assert_eq!(
        unsafe {
            (inst.functions().set_debug_logging)(
                inst.component_ptr(),
                FMI2_TRUE,
                1,
                [events.as_ptr()].as_ptr(),
            )
        },
        FMI2_OK
    );
    for _ in 0..300 {
        inst.raw_step(t, 0.013);
        t += 0.013;
    }
    let recs = inst.take_messages();
    // The default lane change has breakpoints at 1, 3, 4 and 6 s; steps of 0.013 s from
    // t = 3 put 4 s and 6 s inside a step.
    assert!(
        !recs.is_empty() && recs.iter().all(|r| r.category == "logEvents"),
        "{recs:?}"
    );
}
