//! Tests of the C ABI in process, through the generic functions the exports call, with a
//! small model whose setters and getters fail, refuse and panic on chosen values: the
//! inline paths of `fmi2GetReal`, `fmi2SetReal` and `fmi2DoStep` and the general ones give
//! the status, state and messages the guard gives, and a call on a pointer that is not a
//! live instance is refused unread.

use std::ptr;

use super::*;
use crate::types::Variability;
use crate::{
    DefaultExperiment, FmuModel, ModelError, ModelInfo, ModelLog, StateReader, StateWriter,
    Variable, VariableTable,
};

/// `y = p · u + rate`; `u` in [-10, 10]. Setting `u` to 6 panics, `p` to 13 is refused by
/// the model; `y` panics at `u = 9` and is NaN at `u = 8`; a step with `u = 7` fails.
#[derive(Debug, Clone)]
struct Echo {
    u: f64,
    rate: f64,
    p: f64,
}

fn set_u(m: &mut Echo, v: f64) -> Result<(), ModelError> {
    assert!(v != 6.0, "u = 6");
    m.u = v;
    Ok(())
}

fn y(m: &Echo) -> f64 {
    assert!(m.u != 9.0, "y at u = 9");
    if m.u == 8.0 {
        f64::NAN
    } else {
        m.p * m.u + m.rate
    }
}

impl FmuModel for Echo {
    const STATE_VERSION: u32 = 1;

    fn info() -> &'static ModelInfo {
        static INFO: ModelInfo = ModelInfo {
            model_name: "Echo",
            model_identifier: "Echo",
            description: "echo",
            author: "",
            version: "1",
            license: "",
            copyright: "",
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 1.0,
                tolerance: 1e-6,
                step_size: 0.1,
            },
            units: &[],
            log_categories: &[],
            documentation_html: "<p>echo</p>",
            example_start_values: &[],
        };
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        type V = Variable<Echo>;
        static VARS: &[V] = &[
            V::real("u", |m| m.u)
                .input()
                .set_real(set_u)
                .set_derivative(|m, r| m.rate = r)
                .start(0.0)
                .min(-10.0)
                .max(10.0),
            V::real("p", |m| m.p)
                .parameter(Variability::Tunable)
                .set_real(|m, v| {
                    if v == 13.0 {
                        return Err(ModelError::invalid("p", v, "unlucky"));
                    }
                    m.p = v;
                    Ok(())
                })
                .start(1.0),
            V::real("y", y).output().depends_on(&["u", "p"]),
        ];
        VARS
    }

    fn new() -> Self {
        Echo {
            u: 0.0,
            rate: 0.0,
            p: 0.0,
        }
    }

    fn exit_initialization(&mut self, _log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut ModelLog<'_>) -> Result<(), ModelError> {
        if self.u == 7.0 {
            return Err(ModelError::StepFailed {
                t,
                h,
                reached: t,
                reason: "u = 7".into(),
            });
        }
        Ok(())
    }

    fn save_state(&self, w: &mut StateWriter) {
        w.f64s(&[self.u, self.rate, self.p]);
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), ModelError> {
        let v = r.f64s_exact(3)?;
        (self.u, self.rate, self.p) = (v[0], v[1], v[2]);
        Ok(())
    }
}

const U: u32 = 0;
const P: u32 = 1;
const Y: u32 = 2;

/// A live, initialized instance of `Echo` (stepComplete) and what it logged (the
/// importer's C logger shim of `fmi-host`: FMI's logger is C-variadic).
struct Live {
    c: fmi2Component,
    log: fmi_host::MessageLog,
}

impl Live {
    fn new() -> Self {
        let guid = VariableTable::<Echo>::build()
            .map(|t| std::ffi::CString::new(t.guid()).unwrap_or_default())
            .unwrap_or_default();
        let log = fmi_host::MessageLog::new(fmi_host::Echo::Silent);
        let callbacks = log.callbacks();
        // SAFETY: valid strings; the importer's callback struct has the layout of ours
        // (both the standard's `fmi2CallbackFunctions`, `repr(C)`), and `log` outlives
        // the instance.
        let c = unsafe {
            instantiate::<Echo>(
                c"echo".as_ptr(),
                1,
                guid.as_ptr(),
                ptr::null(),
                ptr::from_ref(&callbacks).cast::<fmi2CallbackFunctions>(),
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "instantiated");
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                setup_experiment::<Echo>(c, 0, 0.0, 0.0, 0, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(enter_initialization_mode::<Echo>(c), fmi2Status::fmi2OK);
            assert_eq!(exit_initialization_mode::<Echo>(c), fmi2Status::fmi2OK);
        }
        assert!(log.take().is_empty());
        Live { c, log }
    }

    fn set(&self, vr: u32, x: f64) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { set_real::<Echo>(self.c, &vr, 1, &x) }
    }

    fn get(&self, vr: u32) -> (fmi2Status, f64) {
        let mut x = -1.0;
        // SAFETY: one element each.
        let s = unsafe { get_real::<Echo>(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { do_step::<Echo>(self.c, t, h, fmi2True) }
    }

    /// The one message logged since the last look: its status and text.
    fn message(&self) -> (i32, String) {
        let mut m = self.log.take();
        assert_eq!(m.len(), 1, "one message: {m:?}");
        let m = m.remove(0);
        (m.status, m.message)
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        // SAFETY: freed once (a second free is refused, tested below).
        unsafe { free_instance::<Echo>(self.c) };
    }
}

use fmi2Status::{fmi2Discard as DISCARD, fmi2Error as ERROR, fmi2Fatal as FATAL, fmi2OK as OK};

/// A logged status, as the C logger got it.
fn raw(s: fmi2Status) -> i32 {
    s as i32
}

#[test]
fn one_value_gets_and_sets_agree_with_the_general_path() {
    let e = Live::new();
    assert_eq!(e.set(U, 2.0), OK);
    assert_eq!(e.set(P, 3.0), OK);
    assert_eq!(e.get(Y), (OK, 6.0));
    // The same through the general path (two values a call).
    let (vrs, xs) = ([U, P], [4.0, 0.5]);
    // SAFETY: two elements each.
    assert_eq!(
        unsafe { set_real::<Echo>(e.c, vrs.as_ptr(), 2, xs.as_ptr()) },
        OK
    );
    let mut out = [0.0; 2];
    let vrs = [Y, U];
    // SAFETY: two elements each.
    assert_eq!(
        unsafe { get_real::<Echo>(e.c, vrs.as_ptr(), 2, out.as_mut_ptr()) },
        OK
    );
    assert_eq!(out, [2.0, 4.0]);
    assert_eq!(e.step(0.0, 0.1), OK);
    assert!(e.log.take().is_empty(), "nothing logged on success");
}

#[test]
fn refused_values_are_discard_and_change_nothing() {
    let e = Live::new();
    assert_eq!(e.set(U, 2.0), OK);
    for bad in [10.5, -11.0, f64::NAN, f64::INFINITY] {
        assert_eq!(e.set(U, bad), DISCARD, "u = {bad}");
        let (s, text) = e.message();
        assert_eq!(s, raw(DISCARD));
        assert!(text.contains("`u`") || text.contains(" u "), "{text}");
        assert_eq!(e.get(U), (OK, 2.0), "unchanged after {bad}");
    }
    // Refused by the model's setter.
    assert_eq!(e.set(P, 13.0), DISCARD);
    assert!(e.message().1.contains("unlucky"));
    assert_eq!(e.get(P), (OK, 1.0));
    // The instance is usable: stepComplete still.
    assert_eq!(e.step(0.0, 0.1), OK);
}

#[test]
fn unknown_references_and_null_arrays_are_errors() {
    for case in ["vr", "null vr", "null value", "output"] {
        let e = Live::new();
        let x = 1.0;
        let vr = 99u32;
        // SAFETY: NULL is checked; otherwise one element each.
        let s = unsafe {
            match case {
                "vr" => set_real::<Echo>(e.c, &vr, 1, &x),
                "null vr" => set_real::<Echo>(e.c, ptr::null(), 1, &x),
                "null value" => set_real::<Echo>(e.c, &U, 1, ptr::null()),
                _ => set_real::<Echo>(e.c, &Y, 1, &x),
            }
        };
        assert_eq!(s, ERROR, "{case}");
        assert_eq!(e.message().0, raw(ERROR), "{case}");
        // fmi2Error moves the instance to Error: no more steps.
        assert_eq!(e.step(0.0, 0.1), ERROR, "{case}");
    }
    let e = Live::new();
    let mut out = 0.0;
    // SAFETY: NULL is checked.
    assert_eq!(
        unsafe { get_real::<Echo>(e.c, ptr::null(), 1, &mut out) },
        ERROR
    );
    let e = Live::new();
    // SAFETY: NULL is checked.
    assert_eq!(
        unsafe { get_real::<Echo>(e.c, &U, 1, ptr::null_mut()) },
        ERROR
    );
    let e = Live::new();
    assert_eq!(e.get(99).0, ERROR);
    assert!(e.message().1.contains("99"));
}

#[test]
fn a_value_that_is_not_finite_is_not_returned_and_a_step_to_it_is_refused() {
    let e = Live::new();
    assert_eq!(e.set(U, 8.0), OK);
    let (s, _) = e.get(Y);
    assert_eq!(s, ERROR);
    assert!(e.message().1.contains("`y`"));
    let e = Live::new();
    assert_eq!(e.set(U, 8.0), OK);
    assert_eq!(e.step(0.0, 0.1), ERROR, "outputs not finite after the step");
    assert!(e.message().1.contains("`y`"));
    // An infinite value (p · u overflows) as well, either sign.
    for u in [2.0, -2.0] {
        let e = Live::new();
        assert_eq!(e.set(P, f64::MAX), OK);
        assert_eq!(e.set(U, u), OK);
        let (s, y) = e.get(Y);
        assert_eq!(s, ERROR, "y = {y}");
        assert!(y.is_infinite());
        assert!(e.message().1.contains("`y`"));
    }
}

#[test]
fn panics_in_a_setter_or_getter_are_fatal() {
    let e = Live::new();
    assert_eq!(e.set(U, 6.0), FATAL);
    let (s, text) = e.message();
    assert!(s == raw(FATAL) && text.contains("u = 6"), "{text}");
    // Fatal: nothing but fmi2FreeInstance.
    assert_eq!(e.get(U).0, ERROR);
    assert_eq!(e.step(0.0, 0.1), ERROR);
    let e = Live::new();
    assert_eq!(e.set(U, 9.0), OK);
    assert_eq!(e.get(Y).0, FATAL);
    assert!(e.message().1.contains("y at u = 9"));
    assert_eq!(e.set(U, 1.0), ERROR);
}

#[test]
fn steps_check_their_arguments_and_a_failed_one_is_discard() {
    let e = Live::new();
    assert_eq!(e.step(0.0, 0.1), OK);
    // Not at the instance time, not forward, not finite.
    for (t, h) in [
        (0.5, 0.1),
        (0.1, 0.0),
        (0.1, -0.1),
        (0.1, f64::NAN),
        (f64::NAN, 0.1),
    ] {
        let e = Live::new();
        assert_eq!(e.step(0.0, 0.1), OK);
        assert_eq!(e.step(t, h), ERROR, "t = {t}, h = {h}");
        assert_eq!(e.message().0, raw(ERROR));
    }
    let e2 = Live::new();
    assert_eq!(e2.set(U, 7.0), OK);
    assert_eq!(e2.step(0.0, 0.1), DISCARD);
    assert!(e2.message().1.contains("u = 7"));
    // StepFailed: no more steps, but the values can be read.
    assert_eq!(e2.step(0.0, 0.1), ERROR);
    assert_eq!(e.step(0.1, 0.1), OK);
}

#[test]
fn setting_an_input_clears_its_derivative() {
    let e = Live::new();
    let (vr, order, d) = (U, 1, 5.0);
    // SAFETY: one element each.
    let s = unsafe { set_real_input_derivatives::<Echo>(e.c, &vr, 1, &order, &d) };
    assert_eq!(s, OK);
    assert_eq!(e.get(Y), (OK, 5.0));
    assert_eq!(e.set(U, 1.0), OK);
    assert_eq!(e.get(Y), (OK, 1.0), "the hook was called with 0");
}

#[test]
fn calls_on_a_freed_or_foreign_pointer_are_refused_unread() {
    let e = Live::new();
    let c = e.c;
    drop(e);
    let x = 1.0;
    let mut out = 0.0;
    let mut not_an_instance = [0u64; 64];
    let foreign = not_an_instance.as_mut_ptr() as fmi2Component;
    for p in [c, foreign, ptr::null_mut()] {
        // SAFETY: the layer must refuse these without reading through them.
        unsafe {
            assert_eq!(set_real::<Echo>(p, &U, 1, &x), ERROR);
            assert_eq!(get_real::<Echo>(p, &U, 1, &mut out), ERROR);
            assert_eq!(do_step::<Echo>(p, 0.0, 0.1, fmi2True), ERROR);
            free_instance::<Echo>(p);
        }
    }
}

#[test]
fn the_cached_last_instance_and_the_others_are_checked_alike() {
    let a = Live::new();
    let b = Live::new();
    // `b` is the last instantiated; `a` is found in the table. Both answer, alternately.
    for k in 0..4 {
        let x = f64::from(k);
        assert_eq!(a.set(U, x), OK);
        assert_eq!(b.set(U, -x), OK);
        assert_eq!(a.get(U), (OK, x));
        assert_eq!(b.get(U), (OK, -x));
    }
    assert_eq!(a.step(0.0, 0.1), OK);
    assert_eq!(b.step(0.0, 0.1), OK);
    // Freeing the cached instance: its pointer is refused from then on, the other works.
    let cb = b.c;
    drop(b);
    let (x, mut out) = (1.0, 0.0);
    // SAFETY: the layer must refuse the freed pointer without reading through it.
    unsafe {
        assert_eq!(set_real::<Echo>(cb, &U, 1, &x), ERROR);
        assert_eq!(get_real::<Echo>(cb, &U, 1, &mut out), ERROR);
        assert_eq!(do_step::<Echo>(cb, 0.1, 0.1, fmi2True), ERROR);
    }
    assert_eq!(a.step(0.1, 0.1), OK);
    assert_eq!(a.get(U), (OK, 3.0));
    // Freed too (the cache may have been filled with it again by a lookup): refused.
    let ca = a.c;
    drop(a);
    // SAFETY: as above.
    unsafe {
        assert_eq!(get_real::<Echo>(ca, &U, 1, &mut out), ERROR);
        assert_eq!(do_step::<Echo>(ca, 0.2, 0.1, fmi2True), ERROR);
    }
}

#[test]
fn the_empty_cache_marker_is_no_instance() {
    let _live = Live::new();
    let marker = ptr::addr_of!(registry::NO_INSTANCE)
        .cast_mut()
        .cast::<std::ffi::c_void>();
    let (x, mut out) = (1.0, 0.0);
    // SAFETY: the marker is a readable word that is no instance's tag: refused.
    unsafe {
        assert_eq!(set_real::<Echo>(marker, &U, 1, &x), ERROR);
        assert_eq!(get_real::<Echo>(marker, &U, 1, &mut out), ERROR);
        assert_eq!(do_step::<Echo>(marker, 0.0, 0.1, fmi2True), ERROR);
        free_instance::<Echo>(marker);
    }
    assert_eq!(registry::NO_INSTANCE, 0, "the marker was not written");
}
