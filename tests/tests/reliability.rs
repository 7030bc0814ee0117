//! The reliability classes of issue 16 on both packaged FMUs, through their C API (raw
//! function table of `fmi-host`): every `fmi2DoStep` bounded by the work budget
//! `max_internal_steps`, steps that cannot advance refused; no non-finite Real returned
//! with OK, the call that would produce one refused; crafted serialized states (a
//! recomputed checksum) refused with the field named; calls on freed or forged instances
//! and FMU states refused without reading them.
//!
//! Needs `cargo xtask fmu` first (`cargo xtask test` runs it).

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use std::ptr;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use eigengyro_tests::serialized::{layout, reseal};
use eigengyro_tests::{open, outputs, quiet, vr, Raw};
use fmi_host::ffi::{
    Fmi2Component, Fmi2FmuState, Fmi2Status, FMI2_DISCARD, FMI2_ERROR, FMI2_FALSE, FMI2_OK,
    FMI2_TRUE, FMI2_WARNING,
};
use fmi_host::{Fmu, Instance, StatusKind};

const LAST_SUCCESSFUL_TIME: i32 = StatusKind::LastSuccessfulTime as i32;

/// An instance in initialization mode after `fmi2SetupExperiment(startTime = start)`,
/// with `staged` (whose status may be a refusal) applied.
fn staged(fmu: &Fmu, start: f64, staged: impl FnOnce(&Instance) -> Fmi2Status) -> Instance {
    let inst = fmu.instantiate("r", quiet()).unwrap();
    let (f, c) = (inst.functions(), inst.component_ptr());
    // SAFETY: the live component; plain values.
    unsafe {
        assert_eq!(
            (f.setup_experiment)(c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0),
            FMI2_OK
        );
        assert_eq!((f.enter_initialization_mode)(c), FMI2_OK);
    }
    let s = staged(&inst);
    assert!(s == FMI2_OK || s == FMI2_ERROR || s == FMI2_DISCARD, "{s}");
    inst
}

fn set_int(inst: &Instance, name: &str, v: i32) -> Fmi2Status {
    let r = vr(inst_fmu(inst), name);
    // SAFETY: the live component; one value.
    unsafe { (inst.functions().set_integer)(inst.component_ptr(), &r, 1, &v) }
}

fn set_bool(inst: &Instance, name: &str, v: bool) -> Fmi2Status {
    let r = vr(inst_fmu(inst), name);
    let b = if v { FMI2_TRUE } else { FMI2_FALSE };
    // SAFETY: the live component; one value.
    unsafe { (inst.functions().set_boolean)(inst.component_ptr(), &r, 1, &b) }
}

fn set_real(inst: &Instance, name: &str, v: f64) -> Fmi2Status {
    inst.raw_set_reals(&[vr(inst_fmu(inst), name)], &[v])
}

/// The FMU an instance belongs to (the tests open one per model and keep it alive).
fn inst_fmu(inst: &Instance) -> &'static Fmu {
    if inst.co_simulation().model_identifier == "EigenGyro" {
        gyro_fmu()
    } else {
        vehicle_fmu()
    }
}

fn gyro_fmu() -> &'static Fmu {
    static FMU: std::sync::OnceLock<Fmu> = std::sync::OnceLock::new();
    FMU.get_or_init(|| open("EigenGyro"))
}

fn vehicle_fmu() -> &'static Fmu {
    static FMU: std::sync::OnceLock<Fmu> = std::sync::OnceLock::new();
    FMU.get_or_init(|| open("VehicleYaw"))
}

fn exit(inst: &Instance) -> Fmi2Status {
    inst.raw_call(|f| f.exit_initialization_mode)
}

fn last_successful_time(inst: &Instance) -> (Fmi2Status, f64) {
    let mut t = f64::NAN;
    // SAFETY: the live component; one output value.
    let s = unsafe {
        (inst.functions().get_real_status)(inst.component_ptr(), LAST_SUCCESSFUL_TIME, &mut t)
    };
    (s, t)
}

/// Run `f` on another thread, failing if it takes longer than `limit` (a step that never
/// returns fails the test instead of hanging it).
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| panic!("the call did not return within {limit:?}"))
}

/// Every Real output either refused or finite (never a non-finite value with OK).
fn assert_outputs_never_non_finite_with_ok(inst: &Instance, what: &str) {
    for r in outputs(inst_fmu(inst)) {
        let (s, v) = inst.raw_get_reals(&[r]);
        assert!(
            s != FMI2_OK || v[0].is_finite(),
            "{what}: output vr {r} = {} with fmi2OK",
            v[0]
        );
    }
}

/// A start value an instance is staged with.
#[derive(Debug, Clone, Copy)]
enum Set {
    Bool(bool),
    Int(i32),
    Real(f64),
}

/// `fmi2DoStep(0, h)` with no stop time and a step far beyond the default work budget
/// returns fmi2Discard within a second on each fidelity, with and without noise, in the
/// configurations whose internal work is the most expensive (a 1 kHz noise grid: operator
/// builds; the same at f0 = 1e8: adaptive fallbacks; a 1 MHz grid: segments), and on the
/// vehicle, also stiff; the time reached is what `fmi2LastSuccessfulTime` reports and the
/// message names the budget. The 1000 s envelope steps with noise get past the first check
/// (their substeps' least cost fits the budget) and run out of it on the way (without noise
/// the fast path takes a step of any length in one interval).
#[test]
fn huge_steps_return_discard_within_the_work_budget() {
    use Set::{Bool, Int, Real};
    let noise = ("noise", Bool(true));
    let carrier = ("fidelity", Int(2));
    let grid = |hz| ("noise_sample_rate", Real(hz));
    let stiff = [
        ("mass", Real(1.0)),
        ("yaw_inertia", Real(1.0)),
        ("cornering_stiffness_front", Real(1e8)),
        ("cornering_stiffness_rear", Real(1e8)),
    ];
    let (g, v) = (gyro_fmu(), vehicle_fmu());
    // What, on which FMU, staged with which values, the step.
    type Case = (&'static str, &'static Fmu, Vec<(&'static str, Set)>, f64);
    let cases: Vec<Case> = vec![
        ("envelope", g, vec![], 1e300),
        ("envelope noise", g, vec![noise], 1e300),
        ("envelope noise 1 kHz", g, vec![noise, grid(1e3)], 1000.0),
        (
            "envelope noise 1 kHz, f0 1e8",
            g,
            vec![noise, grid(1e3), ("f0", Real(1e8))],
            1000.0,
        ),
        ("envelope noise 1 MHz", g, vec![noise, grid(1e6)], 1000.0),
        ("carrier", g, vec![carrier], 1e300),
        ("carrier noise", g, vec![carrier, noise], 1e300),
        ("vehicle", v, vec![], 1e300),
        ("vehicle stiff", v, stiff.to_vec(), 1e300),
    ];
    for (what, fmu, settings, h) in cases {
        // The whole session on a watchdogged thread (an instance stays on its thread).
        let (status, elapsed, reached, msgs) = within(Duration::from_secs(20), move || {
            let inst = staged(fmu, 0.0, |i| {
                for (name, value) in settings {
                    let status = match value {
                        Bool(b) => set_bool(i, name, b),
                        Int(n) => set_int(i, name, n),
                        Real(x) => set_real(i, name, x),
                    };
                    assert_eq!(status, FMI2_OK, "{name}");
                }
                FMI2_OK
            });
            assert_eq!(exit(&inst), FMI2_OK);
            let start = Instant::now();
            let s = inst.raw_step(0.0, h);
            let elapsed = start.elapsed();
            (
                s,
                elapsed,
                last_successful_time(&inst),
                inst.take_messages(),
            )
        });
        eprintln!("{what}: fmi2DoStep(0, {h:e}) = {status} after {elapsed:?}");
        assert_eq!(status, FMI2_DISCARD, "{what}");
        assert!(elapsed < Duration::from_secs(1), "{what}: {elapsed:?}");
        let (s, t) = reached;
        assert_eq!(s, FMI2_OK, "{what}");
        assert!((0.0..h).contains(&t), "{what}: reached {t}");
        assert!(
            msgs.iter().any(|m| m.message.contains("internal steps")),
            "{what}: {msgs:?}"
        );
    }
}

/// A small `max_internal_steps` turns an ordinary step into fmi2Discard; a master that
/// restores the state saved before it, raises the budget (a tunable parameter) and steps
/// again gets the step.
#[test]
fn an_exhausted_budget_is_recoverable_by_rollback_and_a_larger_budget() {
    for (fmu, h) in [(gyro_fmu(), 1e-3), (vehicle_fmu(), 2.0)] {
        let inst = staged(fmu, 0.0, |i| {
            if std::ptr::eq(fmu, gyro_fmu()) {
                set_int(i, "fidelity", 2)
            } else {
                FMI2_OK
            }
        });
        assert_eq!(exit(&inst), FMI2_OK);
        let (f, c) = (inst.functions(), inst.component_ptr());
        let mut saved: Fmi2FmuState = ptr::null_mut();
        // SAFETY: the live component; `saved` receives a new state, freed below.
        unsafe {
            assert_eq!((f.get_fmu_state.unwrap())(c, &mut saved), FMI2_OK);
        }
        assert_eq!(set_int(&inst, "max_internal_steps", 3), FMI2_OK);
        assert_eq!(inst.raw_step(0.0, h), FMI2_DISCARD);
        let (_, reached) = last_successful_time(&inst);
        assert!((0.0..h).contains(&reached), "{reached}");
        // SAFETY: as above.
        unsafe {
            assert_eq!((f.set_fmu_state.unwrap())(c, saved), FMI2_OK);
        }
        assert_eq!(set_int(&inst, "max_internal_steps", 1_000_000), FMI2_OK);
        assert_eq!(inst.raw_step(0.0, h), FMI2_OK);
        assert_eq!(last_successful_time(&inst), (FMI2_OK, h));
        assert_eq!(set_int(&inst, "max_internal_steps", 0), FMI2_DISCARD);
        // SAFETY: frees the state made above.
        unsafe {
            assert_eq!((f.free_fmu_state.unwrap())(c, &mut saved), FMI2_OK);
        }
    }
}

/// A value out of range sent mid-run is refused with fmi2Discard (not fmi2Error): the
/// message names it, the old value stays, and the run goes on without a rollback.
#[test]
fn out_of_range_values_mid_run_are_discarded_and_the_run_goes_on() {
    let reals = [
        (gyro_fmu(), "rate", 1e308, 1e-3),
        (gyro_fmu(), "rate", f64::NAN, 1e-3),
        (gyro_fmu(), "rate", f64::NEG_INFINITY, 1e-3),
        (vehicle_fmu(), "steering_input", 1e308, 0.01),
        (vehicle_fmu(), "steering_input", -1e308, 0.01),
        (vehicle_fmu(), "steering_input", f64::INFINITY, 0.01),
    ];
    for (fmu, name, bad, h) in reals {
        let what = format!("{name} = {bad:e}");
        let inst = staged(fmu, 0.0, |_| FMI2_OK);
        assert_eq!(exit(&inst), FMI2_OK);
        assert_eq!(inst.raw_step(0.0, h), FMI2_OK);
        let r = [vr(fmu, name)];
        let before = inst.raw_get_reals(&r);
        assert_eq!(set_real(&inst, name, bad), FMI2_DISCARD, "{what}");
        let msgs = inst.take_messages();
        assert!(
            msgs.iter().any(|m| m.message.contains(name)),
            "{what}: {msgs:?}"
        );
        assert_eq!(
            inst.raw_get_reals(&r),
            before,
            "{what}: the old value stays"
        );
        assert_eq!(inst.raw_step(h, h), FMI2_OK, "{what}");
        assert_eq!(set_real(&inst, name, 0.0), FMI2_OK, "{what}");
        assert_eq!(inst.raw_step(2.0 * h, h), FMI2_OK, "{what}");
    }
    for fmu in [gyro_fmu(), vehicle_fmu()] {
        let inst = staged(fmu, 0.0, |_| FMI2_OK);
        assert_eq!(exit(&inst), FMI2_OK);
        assert_eq!(set_int(&inst, "max_internal_steps", -5), FMI2_DISCARD);
        assert_eq!(inst.raw_step(0.0, 1e-3), FMI2_OK);
    }
}

/// A tolerance of `fmi2SetupExperiment` outside the supported range is clamped into it (a
/// NaN one ignored) with fmi2Warning and a message; initialization then succeeds with the
/// clamped `rtol`.
#[test]
fn an_unsupported_tolerance_is_clamped_with_a_warning() {
    for fmu in [gyro_fmu(), vehicle_fmu()] {
        for (tol, used) in [
            (1.0, 1e-2),
            (1e-300, 1e-14),
            (-1.0, 1e-14),
            (f64::NAN, 1e-8),
        ] {
            let inst = fmu.instantiate("tol", quiet()).unwrap();
            let (f, c) = (inst.functions(), inst.component_ptr());
            // SAFETY: the live component; plain values.
            let s = unsafe { (f.setup_experiment)(c, FMI2_TRUE, tol, 0.0, FMI2_FALSE, 0.0) };
            assert_eq!(s, FMI2_WARNING, "tolerance {tol}");
            let msgs = inst.take_messages();
            assert!(
                msgs.iter().any(|m| m.message.contains("tolerance")),
                "{tol}: {msgs:?}"
            );
            assert_eq!(inst.raw_call(|f| f.enter_initialization_mode), FMI2_OK);
            assert_eq!(exit(&inst), FMI2_OK, "tolerance {tol}");
            assert_eq!(
                inst.raw_get_reals(&[vr(fmu, "rtol")]),
                (FMI2_OK, vec![used])
            );
        }
    }
}

/// A step too small to move the time (`t + h == t`) or whose end overflows is refused,
/// not reported OK without moving the time.
#[test]
fn steps_that_do_not_advance_or_overflow_are_refused() {
    // (FMU, start time, a first step that advances (0: none), the step to refuse.)
    for (fmu, start, first, h) in [
        (gyro_fmu(), 0.0, 1e-3, 5e-324),
        (vehicle_fmu(), 0.0, 1e-3, 5e-324),
        (vehicle_fmu(), 1e6, 1e-3, 1e-12),
        (vehicle_fmu(), 1e300, 0.0, f64::MAX),
    ] {
        let inst = staged(fmu, start, |_| FMI2_OK);
        assert_eq!(
            exit(&inst),
            FMI2_OK,
            "start {start}: {:?}",
            inst.take_messages()
        );
        if first > 0.0 {
            assert_eq!(inst.raw_step(start, first), FMI2_OK, "start {start}");
        }
        let t = start + first;
        assert_eq!(inst.raw_step(t, h), FMI2_ERROR, "t {t}, h {h}");
        let msgs = inst.take_messages();
        assert!(
            msgs.iter().any(|m| m.message.contains("does not advance")
                || m.message.contains("not representable")),
            "{msgs:?}"
        );
    }
}

/// Accepted-looking but extreme parameters and inputs: the call that would make a Real
/// non-finite (the set, initialization or the step) is refused with a message naming the
/// cause, and no getter returns a non-finite value with OK.
#[test]
fn extreme_values_never_give_non_finite_values_with_ok() {
    type Case = (&'static str, f64, &'static str);
    let gyro: [Case; 2] = [
        (
            "effective_mass",
            f64::MIN_POSITIVE,
            "outside the model's domain",
        ),
        ("pll_bandwidth_hz", f64::MAX, "pll"),
    ];
    let vehicle: [Case; 8] = [
        ("steering_input", 1e308, ""),
        ("steering_input", -1e308, ""),
        ("mass", 1e308, "understeer_gradient"),
        ("yaw_inertia", 1e308, ""),
        ("cornering_stiffness_front", 1e308, ""),
        ("cornering_stiffness_rear", 1e308, ""),
        ("steering_amplitude", -1e308, "steering_amplitude"),
        ("steering_ratio", 1e-308, ""),
    ];
    let cases = gyro
        .iter()
        .map(|c| (gyro_fmu(), c))
        .chain(vehicle.iter().map(|c| (vehicle_fmu(), c)));
    for (fmu, &(name, value, cause)) in cases {
        let what = format!("{name} = {value:e}");
        let mut set_status = FMI2_OK;
        let inst = staged(fmu, 0.0, |i| {
            set_status = set_real(i, name, value);
            set_status
        });
        let msgs = inst.take_messages();
        if set_status != FMI2_OK {
            assert!(
                msgs.iter().any(|m| m.message.contains(name)),
                "{what}: {msgs:?}"
            );
            continue;
        }
        let status = exit(&inst);
        let msgs = inst.take_messages();
        if status != FMI2_OK {
            assert!(
                msgs.iter().any(|m| m.message.contains(cause)),
                "{what}: {msgs:?}"
            );
            assert_outputs_never_non_finite_with_ok(&inst, &what);
            continue;
        }
        // Initialized: then every step either keeps the outputs finite or is refused.
        let mut t = 0.0;
        for _ in 0..300 {
            assert_outputs_never_non_finite_with_ok(&inst, &what);
            if inst.raw_step(t, 0.01) != FMI2_OK {
                break;
            }
            t += 0.01;
        }
        assert_outputs_never_non_finite_with_ok(&inst, &what);
    }
    // An extreme start time: the scenario's phase overflows; refused at initialization.
    let inst = staged(vehicle_fmu(), 1e308, |_| FMI2_OK);
    assert_ne!(exit(&inst), FMI2_OK);
    let msgs = inst.take_messages();
    assert!(
        msgs.iter().any(|m| m.message.contains("startTime")),
        "{msgs:?}"
    );
    assert_outputs_never_non_finite_with_ok(&inst, "startTime = 1e308");
    // An extreme steering input mid-run: refused at the set, the old value kept.
    let inst = staged(vehicle_fmu(), 0.0, |_| FMI2_OK);
    assert_eq!(exit(&inst), FMI2_OK);
    for v in [1e308, -1e308] {
        assert_ne!(set_real(&inst, "steering_input", v), FMI2_OK, "{v}");
        assert_outputs_never_non_finite_with_ok(&inst, "steering_input = ±1e308");
    }
}

// ---- crafted serialized states ----------------------------------------------------------

fn serialize(inst: &Instance) -> Vec<u8> {
    let (f, c) = (inst.functions(), inst.component_ptr());
    let mut s: Fmi2FmuState = ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: the live component; the state is made and freed here; the buffer has the
    // size the FMU gave.
    unsafe {
        assert_eq!((f.get_fmu_state.unwrap())(c, &mut s), FMI2_OK);
        assert_eq!(
            (f.serialized_fmu_state_size.unwrap())(c, s, &mut size),
            FMI2_OK
        );
        let mut buf = vec![0u8; size];
        assert_eq!(
            (f.serialize_fmu_state.unwrap())(c, s, buf.as_mut_ptr().cast(), size),
            FMI2_OK
        );
        assert_eq!((f.free_fmu_state.unwrap())(c, &mut s), FMI2_OK);
        buf
    }
}

/// `fmi2DeSerializeFMUstate` of `buf` on `inst`: the status and the messages (a state it
/// made is freed).
fn deserialize(inst: &Instance, buf: &[u8]) -> (Fmi2Status, String) {
    let (f, c) = (inst.functions(), inst.component_ptr());
    let mut s: Fmi2FmuState = ptr::null_mut();
    // SAFETY: the live component; `buf` has `buf.len()` bytes.
    let status =
        unsafe { (f.deserialize_fmu_state.unwrap())(c, buf.as_ptr().cast(), buf.len(), &mut s) };
    if !s.is_null() {
        // SAFETY: the state just made.
        unsafe { (f.free_fmu_state.unwrap())(c, &mut s) };
    }
    let text = inst
        .take_messages()
        .iter()
        .map(|m| m.message.clone())
        .collect::<Vec<_>>()
        .join(" | ");
    (status, text)
}

/// The clock at the start of the payload: `state(1) | time(8) | startTime(8) |
/// stopTime(1 or 9) | lastSuccessfulTime(8) | terminated(1)`; the model's part follows.
const TIME_AT: usize = 1;

/// A buffer with a recomputed checksum carrying a NaN time, an FMI state the FMU never
/// enters, or NaN parameters, inputs and states is refused, naming the field; the good
/// buffer and the unmodified ones pass.
#[test]
fn crafted_serialized_states_are_refused_with_the_field_named() {
    let nan = f64::NAN.to_le_bytes();
    for fmu in [gyro_fmu(), vehicle_fmu()] {
        // One state before initialization (parameters staged), one after some steps.
        let before = staged(fmu, 0.0, |_| FMI2_OK);
        let pre = serialize(&before);
        let running = staged(fmu, 0.0, |_| FMI2_OK);
        assert_eq!(exit(&running), FMI2_OK);
        for k in 0..3 {
            assert_eq!(running.raw_step(k as f64 * 0.01, 0.01), FMI2_OK);
        }
        let post = serialize(&running);
        let target = fmu.instantiate("t", quiet()).unwrap();
        assert_eq!(deserialize(&target, &pre).0, FMI2_OK);
        assert_eq!(deserialize(&target, &post).0, FMI2_OK);
        let p = layout(&post).unwrap().payload_at;
        let model_at_pre = layout(&pre).unwrap().payload_at + 1 + 8 + 8 + 1 + 8 + 1;
        type Craft = (&'static str, Box<dyn Fn(&mut Vec<u8>)>, &'static str);
        let crafts: Vec<Craft> = vec![
            (
                "NaN time",
                Box::new(move |b| b[p + TIME_AT..p + TIME_AT + 8].copy_from_slice(&nan)),
                "time",
            ),
            ("stepInProgress", Box::new(move |b| b[p] = 4), "state 4"),
            ("stepCanceled", Box::new(move |b| b[p] = 6), "state 6"),
            ("fatal", Box::new(move |b| b[p] = 9), "state 9"),
            (
                "instantiated but initialized",
                Box::new(move |b| b[p] = 1),
                "initialized",
            ),
            (
                "NaN first parameter before initialization",
                Box::new(move |b| b[model_at_pre..model_at_pre + 8].copy_from_slice(&nan)),
                "NaN",
            ),
        ];
        for (what, craft, field) in crafts {
            let mut b = if what.contains("before initialization") {
                pre.clone()
            } else {
                post.clone()
            };
            craft(&mut b);
            reseal(&mut b);
            let (s, msg) = deserialize(&target, &b);
            assert_eq!(s, FMI2_ERROR, "{what}: accepted");
            assert!(msg.contains(field), "{what}: {msg}");
            // Error state: a reset brings the target back.
            assert_eq!(target.raw_call(|f| f.reset), FMI2_OK);
        }
    }
    // The vehicle's own fields: NaN states and input derivatives at the end of the payload
    // (`… | x: len(8) + 4 f64 | h_next: 1 + 8 | h_prev(8) | err_prev(8)`).
    let running = staged(vehicle_fmu(), 0.0, |_| FMI2_OK);
    assert_eq!(exit(&running), FMI2_OK);
    assert_eq!(running.raw_step(0.0, 1.5), FMI2_OK);
    let post = serialize(&running);
    let target = vehicle_fmu().instantiate("t", quiet()).unwrap();
    let n = post.len();
    for (what, at) in [("x[0]", n - 57), ("x[3]", n - 33), ("h_prev", n - 16)] {
        let mut b = post.clone();
        b[at..at + 8].copy_from_slice(&nan);
        reseal(&mut b);
        let (s, msg) = deserialize(&target, &b);
        assert_eq!(s, FMI2_ERROR, "{what}: accepted");
        assert!(msg.contains("NaN"), "{what}: {msg}");
        assert_eq!(target.raw_call(|f| f.reset), FMI2_OK);
    }
    // A NaN input derivative of the gyro staged before initialization.
    let before = staged(gyro_fmu(), 0.0, |i| {
        let r = vr(gyro_fmu(), "rate");
        let (order, d) = (1, 0.123_456_789);
        // SAFETY: the live component; one value each.
        unsafe { (i.functions().set_real_input_derivatives)(i.component_ptr(), &r, 1, &order, &d) }
    });
    let mut b = serialize(&before);
    let at = b
        .windows(8)
        .position(|w| w == 0.123_456_789f64.to_le_bytes())
        .expect("the staged derivative is in the state");
    b[at..at + 8].copy_from_slice(&nan);
    reseal(&mut b);
    let target = gyro_fmu().instantiate("t", quiet()).unwrap();
    let (s, msg) = deserialize(&target, &b);
    assert_eq!(s, FMI2_ERROR, "NaN rate derivative accepted");
    assert!(msg.contains("derivative"), "{msg}");
    // A state of the gyro's earlier model versions (6: main's before the second wave was
    // merged, 7: the second wave's before main's fast path and work units were), correctly
    // sealed: refused, naming both versions.
    let good = serialize(&before);
    let glen = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let at = 16 + glen;
    let current = u32::from_le_bytes(good[at..at + 4].try_into().unwrap());
    assert_eq!(current, 8);
    for old in [6u32, 7] {
        let mut b = good.clone();
        b[at..at + 4].copy_from_slice(&old.to_le_bytes());
        reseal(&mut b);
        let (s, msg) = deserialize(&target, &b);
        assert_eq!(s, FMI2_ERROR, "model state version {old} accepted");
        assert!(
            msg.contains(&format!("model state version {old}, expected 8")),
            "{msg}"
        );
        assert_eq!(target.raw_call(|f| f.reset), FMI2_OK);
    }
}

/// An input extrapolated by its derivative past its declared range (found by the fuzz
/// test): the state the FMU serializes there is one it deserializes again.
#[test]
fn a_state_with_an_input_extrapolated_past_its_range_round_trips() {
    let fmu = vehicle_fmu();
    let inst = staged(fmu, 0.0, |_| FMI2_OK);
    assert_eq!(exit(&inst), FMI2_OK);
    let u = vr(fmu, "steering_input");
    assert_eq!(inst.raw_set_reals(&[u], &[99.0]), FMI2_OK);
    // SAFETY: the live component; arrays of one element.
    let s = unsafe {
        (inst.functions().set_real_input_derivatives)(inst.component_ptr(), &u, 1, &1, &100.0)
    };
    assert_eq!(s, FMI2_OK);
    assert_eq!(inst.raw_step(0.0, 0.1), FMI2_OK);
    let (s, now) = inst.raw_get_reals(&[u]);
    assert_eq!(s, FMI2_OK);
    assert!(now[0] > 100.0, "extrapolated to {}", now[0]);
    let buf = serialize(&inst);
    let (s, msgs) = deserialize(&inst, &buf);
    assert_eq!(s, FMI2_OK, "{msgs}");
}

// ---- FMU states open at fmi2FreeInstance ------------------------------------------------

/// Resident memory of this process (`/proc/self/statm`), in bytes.
fn rss_bytes() -> usize {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = s.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

/// FMU states still open at `fmi2FreeInstance` are freed with the instance (FMI 2.0
/// §2.1.5): rounds of an instance that makes `STATES` states and is freed with all of them
/// open leave the resident memory flat. Before, each state leaked (about 10 KB in
/// EigenGyro, 2 KB in VehicleYaw), so these rounds grew it by about 60 MB and 12 MB.
#[test]
fn fmu_states_open_at_free_instance_are_freed_with_it() {
    const ROUNDS: usize = 60;
    const STATES: usize = 100;
    for (fmu, leak_per_state) in [(gyro_fmu(), 10_000), (vehicle_fmu(), 2_000)] {
        let round = || {
            let inst = staged(fmu, 0.0, |_| FMI2_OK);
            assert_eq!(exit(&inst), FMI2_OK);
            let (f, c) = (inst.functions(), inst.component_ptr());
            for _ in 0..STATES {
                let mut s: Fmi2FmuState = ptr::null_mut();
                // SAFETY: the live component; a new state, left open on purpose.
                assert_eq!(unsafe { (f.get_fmu_state.unwrap())(c, &mut s) }, FMI2_OK);
            }
            drop(inst); // fmi2FreeInstance with the states open
        };
        // Warm up the allocator, then measure.
        for _ in 0..5 {
            round();
        }
        let before = rss_bytes();
        for _ in 0..ROUNDS {
            round();
        }
        let grown = rss_bytes().saturating_sub(before);
        let leaked = ROUNDS * STATES * leak_per_state;
        let id = &fmu.co_simulation().model_identifier;
        eprintln!(
            "{id}: resident memory grew by {grown} bytes over {ROUNDS} rounds (a leak: ~{leaked})"
        );
        assert!(
            grown < leaked / 10,
            "grew by {grown} bytes; a leak of the states would be ~{leaked}"
        );
    }
}

// ---- freed and forged pointers ----------------------------------------------------------

extern "C" {
    /// glibc: the usable size of a block from `malloc`.
    fn malloc_usable_size(p: *mut std::ffi::c_void) -> usize;
}

/// A bitwise copy of the heap block at `p`, in memory of its own (never freed here: it
/// is a forgery, not an object).
fn forge(p: *mut std::ffi::c_void) -> *mut std::ffi::c_void {
    // SAFETY: `p` is a live block from the FMU's allocator (the system malloc); it is read
    // for its usable size into a fresh buffer of the same alignment.
    unsafe {
        let n = malloc_usable_size(p);
        let copy = vec![0u64; n.div_ceil(8)].leak().as_mut_ptr().cast::<u8>();
        ptr::copy_nonoverlapping(p.cast::<u8>(), copy, n);
        copy.cast()
    }
}

/// A copy of a live component's memory (tag and all) is not an instance, nor is a copy
/// of an FMU state a state: both are refused without being used. Before the registry, a
/// call on such a copy (or on freed memory still holding the tag) was served.
#[test]
fn forged_instances_and_states_are_refused() {
    for fmu in [gyro_fmu(), vehicle_fmu()] {
        let inst = fmu.instantiate("live", quiet()).unwrap();
        inst.raw_initialize();
        let (f, c) = (inst.functions(), inst.component_ptr());
        let fake: Fmi2Component = forge(c);
        let mut terminated = FMI2_TRUE;
        // SAFETY: `fake` is readable memory; the FMU must not treat it as an instance.
        let s =
            unsafe { (f.get_boolean_status)(fake, StatusKind::Terminated as i32, &mut terminated) };
        assert_eq!(s, FMI2_ERROR, "a copy of a component was served");
        // SAFETY: as above; a no-op on a pointer that is not an instance.
        unsafe { (f.free_instance)(fake) };
        let mut state: Fmi2FmuState = ptr::null_mut();
        // SAFETY: the live component; the state is freed below.
        unsafe {
            assert_eq!((f.get_fmu_state.unwrap())(c, &mut state), FMI2_OK);
            let fake_state = forge(state);
            assert_eq!((f.set_fmu_state.unwrap())(c, fake_state), FMI2_ERROR);
            assert_eq!(inst.raw_call(|f| f.reset), FMI2_OK);
            assert_eq!((f.free_fmu_state.unwrap())(c, &mut state), FMI2_OK);
            assert!(state.is_null());
        }
    }
}

/// A second `fmi2FreeInstance`, any call on a freed instance, a second
/// `fmi2FreeFMUstate` and a state of another instance are refused cleanly (valgrind sees
/// no read of freed memory: `fmu-session`, `src/bin/fmu-session.rs`).
#[test]
fn freed_instances_and_states_are_refused_cleanly() {
    for fmu in [gyro_fmu(), vehicle_fmu()] {
        let f = *fmu.functions();
        let a = fmu.instantiate("a", quiet()).unwrap();
        let b = fmu.instantiate("b", quiet()).unwrap();
        let (ca, cb) = (a.component_ptr(), b.component_ptr());
        let mut s: Fmi2FmuState = ptr::null_mut();
        // SAFETY: live components; `s` is a state of `a`, freed once; then `a` is freed
        // by hand and only refused calls are made on its pointer. `a` itself is forgotten
        // (its drop would free the component again — which is what is tested, but the
        // importer's own bookkeeping need not run on a freed instance).
        unsafe {
            assert_eq!((f.get_fmu_state.unwrap())(ca, &mut s), FMI2_OK);
            let copy = s;
            assert_eq!(
                (f.set_fmu_state.unwrap())(cb, s),
                FMI2_ERROR,
                "state of another instance"
            );
            assert_eq!(b.raw_call(|f| f.reset), FMI2_OK);
            assert_eq!((f.free_fmu_state.unwrap())(ca, &mut s), FMI2_OK);
            let mut again = copy;
            assert_eq!((f.free_fmu_state.unwrap())(ca, &mut again), FMI2_ERROR);
            assert_eq!(a.raw_call(|f| f.reset), FMI2_OK);
            // States still open when the instance is freed are freed with it.
            let mut open_state: Fmi2FmuState = ptr::null_mut();
            assert_eq!((f.get_fmu_state.unwrap())(ca, &mut open_state), FMI2_OK);
            (f.free_instance)(ca);
            (f.free_instance)(ca);
            assert_eq!((f.reset)(ca), FMI2_ERROR);
            assert_eq!((f.do_step)(ca, 0.0, 1e-3, FMI2_TRUE), FMI2_ERROR);
            assert_eq!((f.set_fmu_state.unwrap())(ca, open_state), FMI2_ERROR);
        }
        // The importer's drop frees the component once more: refused as well.
        drop(a);
        assert_eq!(b.raw_call(|f| f.terminate), FMI2_ERROR); // instantiated: not allowed
    }
}
