//! The functions common to Model Exchange and Co-Simulation (FMI 2.0 §2.1): version,
//! instantiation and freeing, logging, the lifecycle, get/set of every type, FMU states
//! and directional derivatives. Each is the guard around one safe [`Instance`] call.

use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::guard::{
    c_str, c_text, call_logger, caught, component, failed, free_snapshot, instance_tag,
    new_snapshot, null_arg, quick_component, slice, slice_mut, snapshot, with_instance, Component,
};
use super::registry;
use super::types::*;
use crate::error::{model_error, FmiError};
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::state::Function;
use crate::status::{LogMessage, ModelError, Status};
use crate::variable::Setter;

/// Up to this many Booleans per `fmi2GetBoolean` are converted without allocation.
const SMALL_GET: usize = 16;

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        // SAFETY: non-null; the struct is copied.
        let cb = unsafe { *functions };
        let Some(logger) = cb.logger else {
            return ptr::null_mut();
        };
        let env = cb.componentEnvironment;
        let f = Function::FreeInstance; // only used for argument messages
        let fail = |name: &CStr, text: String| {
            let m = LogMessage {
                status: Status::Error,
                category: "logStatusError",
                text,
            };
            // SAFETY: see `call_logger`.
            unsafe { call_logger(logger, env, name, &m) };
            ptr::null_mut()
        };
        let name = if instance_name.is_null() {
            return fail(c"", "fmi2Instantiate: instanceName is NULL".into());
        } else {
            // SAFETY: non-null, NUL-terminated.
            unsafe { CStr::from_ptr(instance_name) }
        };
        let Ok(name_str) = name.to_str() else {
            return fail(name, "fmi2Instantiate: instanceName is not UTF-8".into());
        };
        // SAFETY: null-checked inside.
        let guid = match unsafe { c_str(guid, f, "fmuGUID") } {
            Ok(g) => g,
            Err(_) => return fail(name, "fmi2Instantiate: fmuGUID is NULL or not UTF-8".into()),
        };
        let resource = if resource_location.is_null() {
            None
        } else {
            // SAFETY: non-null, NUL-terminated.
            match unsafe { CStr::from_ptr(resource_location) }.to_str() {
                Ok(s) => Some(s),
                Err(_) => {
                    return fail(
                        name,
                        "fmi2Instantiate: fmuResourceLocation is not UTF-8".into(),
                    )
                }
            }
        };
        match Instance::<M>::new(name_str, fmu_type, guid, resource, logging_on != fmi2False) {
            Err(e) => fail(name, e.to_string()),
            Ok(inst) => {
                let mut comp = Box::new(Component {
                    tag: instance_tag::<M>(),
                    logger,
                    env,
                    name: name.to_owned(),
                    strings: Vec::new(),
                    states: Default::default(),
                    inst,
                });
                comp.flush();
                let c = Box::into_raw(comp);
                if !registry::insert(c as usize) {
                    // SAFETY: just made by `Box::into_raw`, never handed out.
                    drop(unsafe { Box::from_raw(c) });
                    return fail(
                        name,
                        format!(
                            "fmi2Instantiate: {} instances of this FMU are live in this process, the most it supports",
                            registry::MAX_LIVE
                        ),
                    );
                }
                registry::remember(c as usize);
                c as fmi2Component
            }
        }
    }));
    r.unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`: allowed in every state; frees the instance and the FMU states it
/// still owns. A pointer that is not a live instance (NULL, foreign, already freed) is
/// ignored without being read.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    // SAFETY: see `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return;
    };
    let comp: *mut Component<M> = comp;
    // Of two racing frees of one pointer, only the one that removes it frees it.
    if !registry::remove(comp as usize) {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: created by Box::into_raw in `instantiate`, and no longer in the
        // registry, so no other call reaches it.
        drop(unsafe { Box::from_raw(comp) });
    }));
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetDebugLogging;
    // SAFETY: guard.
    unsafe {
        with_instance::<M>(c, |comp| {
            let ptrs = slice(categories, n, "categories", f)?;
            let mut names = Vec::with_capacity(n);
            for &p in ptrs {
                names.push(c_str(p, f, "a category")?);
            }
            comp.inst.set_debug_logging(logging_on != fmi2False, &names)
        })
    }
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: guard.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.setup_experiment(
                (tolerance_defined != fmi2False).then_some(tolerance),
                start_time,
                (stop_time_defined != fmi2False).then_some(stop_time),
            )
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.enter_initialization_mode()) }
}

/// `fmi2ExitInitializationMode`.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.exit_initialization_mode()) }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.terminate()) }
}

/// `fmi2Reset`.
pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.reset()) }
}

/// `fmi2GetReal`.
///
/// The usual call, one value that can be read, takes an inline path: the instance check
/// of every export (the quick one, `quick_component`), the state and value reference
/// ([`Instance::real_getter`]), the getter in `catch_unwind` and its value checked
/// finite, without the general path's frame. A value that is not finite ends as the
/// general path ends it (`get_real_not_finite`); every other call, and one that fails
/// a check before the getter, goes the general way, which says why.
///
/// [`Instance::real_getter`]: crate::instance::Instance
#[inline(always)]
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    if nvr == 1 && !vr.is_null() && !value.is_null() {
        // SAFETY: see `component`.
        if let Some(comp) = unsafe { quick_component::<M>(c) } {
            // SAFETY: non-null, and the caller promises `nvr` = 1 element.
            let vr0 = unsafe { *vr };
            if let Some(get) = comp.inst.real_getter(vr0) {
                return match catch_unwind(AssertUnwindSafe(|| get(comp.inst.model()))) {
                    // Finite: `0 · x` is 0, not NaN (fewer instructions than
                    // `is_finite`'s test).
                    Ok(x) if !(0.0 * x).is_nan() => {
                        // SAFETY: as `vr`.
                        unsafe { *value = x };
                        fmi2Status::fmi2OK
                    }
                    // SAFETY: as `vr`.
                    Ok(x) => unsafe { get_real_not_finite(comp, vr0, x, value) },
                    Err(payload) => caught(comp, payload),
                };
            }
        }
    }
    // SAFETY: forwarded.
    unsafe { get_real_any::<M>(c, vr, nvr, value) }
}

/// The end of [`get_real`]'s inline path whose value `x` of the Real `vr` is not finite,
/// as the general path ends it: `x` left in `*value`, the error (`fmi2Error`, naming the
/// variable) recorded and logged.
///
/// # Safety
/// `value` valid for one write.
#[cold]
#[inline(never)]
unsafe fn get_real_not_finite<M: FmuModel>(
    comp: &mut Component<M>,
    vr: fmi2ValueReference,
    x: fmi2Real,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: the caller's.
    unsafe { *value = x };
    let f = Function::GetReal;
    match catch_unwind(AssertUnwindSafe(|| comp.inst.non_finite_at(f, vr, x))) {
        Ok(e) => failed(comp, e),
        Err(payload) => caught(comp, payload),
    }
}

/// `fmi2GetReal`, every case.
#[inline(never)]
unsafe fn get_real_any<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = Function::GetReal;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let vrs = slice(vr, nvr, "vr", f)?;
            let out = slice_mut(value, nvr, "value", f)?;
            comp.inst.get_real(vrs, out)
        })
    }
}

/// `fmi2GetInteger`.
pub unsafe fn get_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = Function::GetInteger;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let vrs = slice(vr, nvr, "vr", f)?;
            let out = slice_mut(value, nvr, "value", f)?;
            comp.inst.get_integer(vrs, out)
        })
    }
}

/// `fmi2GetBoolean`.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = Function::GetBoolean;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let vrs = slice(vr, nvr, "vr", f)?;
            let out = slice_mut(value, nvr, "value", f)?;
            // The values as `bool` first: on the stack for the usual few, no allocation.
            let mut small = [false; SMALL_GET];
            let mut large = Vec::new();
            let b: &mut [bool] = if nvr <= SMALL_GET {
                &mut small[..nvr]
            } else {
                large.resize(nvr, false);
                &mut large
            };
            comp.inst.get_boolean(vrs, b)?;
            for (o, &x) in out.iter_mut().zip(b.iter()) {
                *o = if x { fmi2True } else { fmi2False };
            }
            Ok(())
        })
    }
}

/// `fmi2GetString`: the pointers stay valid until the next call on this instance.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = Function::GetString;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let vrs = slice(vr, nvr, "vr", f)?;
            let out = slice_mut(value, nvr, "value", f)?;
            let mut strings = Vec::with_capacity(nvr);
            comp.inst.get_string(vrs, &mut strings)?;
            comp.strings = strings.iter().map(|s| c_text(s)).collect();
            for (o, s) in out.iter_mut().zip(&comp.strings) {
                *o = s.as_ptr();
            }
            Ok(())
        })
    }
}

/// `fmi2SetReal`.
///
/// The usual call, one value that passes every check, takes an inline path as
/// [`get_real`] does: the checks ([`Instance::real_setter`]), then the setter and the
/// derivative hook in `catch_unwind`; a setter's refusal ends as the general path ends
/// it (`setter_refused`). Every other call goes the general way.
///
/// [`Instance::real_setter`]: crate::instance::Instance
#[inline(always)]
pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    if nvr == 1 && !vr.is_null() && !value.is_null() {
        // SAFETY: see `component`.
        if let Some(comp) = unsafe { quick_component::<M>(c) } {
            // SAFETY: non-null, and the caller promises `nvr` = 1 element each.
            let (vr0, x) = unsafe { (*vr, *value) };
            if let Some((set, clear_derivative)) = comp.inst.real_setter(vr0, x) {
                if let Some(d) = clear_derivative {
                    return set_and_clear(comp, set, d, x);
                }
                let model = &mut comp.inst.model;
                // The `?` ends the setter's result where it is: no copy on the way.
                return match catch_unwind(AssertUnwindSafe(|| {
                    set(model, x)?;
                    Ok(())
                })) {
                    Ok(Ok(())) => fmi2Status::fmi2OK,
                    Ok(Err(e)) => setter_refused(comp, e),
                    Err(payload) => caught(comp, payload),
                };
            }
        }
    }
    // SAFETY: forwarded.
    unsafe { set_real_any::<M>(c, vr, nvr, value) }
}

/// The end of [`set_real`]'s inline path for a variable with a derivative hook to call
/// after its setter (out of line: across the setter's call, the inline path then keeps
/// the instance alone): `set`, then, if it succeeds, `d` with `0.0`, in `catch_unwind`.
#[inline(never)]
fn set_and_clear<M: FmuModel>(
    comp: &mut Component<M>,
    set: Setter<M, f64>,
    d: fn(&mut M, f64),
    x: f64,
) -> fmi2Status {
    let model = &mut comp.inst.model;
    match catch_unwind(AssertUnwindSafe(|| {
        set(model, x)?;
        d(model, 0.0);
        Ok(())
    })) {
        Ok(Ok(())) => fmi2Status::fmi2OK,
        Ok(Err(e)) => setter_refused(comp, e),
        Err(payload) => caught(comp, payload),
    }
}

/// The end of [`set_real`]'s inline path whose setter refused the value, as the general
/// path ends it: the setter's error as `fmi2SetReal`'s recorded (`fmi2Discard` for a
/// refused value, the instance where it was) and logged.
#[cold]
#[inline(never)]
fn setter_refused<M: FmuModel>(comp: &mut Component<M>, e: ModelError) -> fmi2Status {
    failed(comp, model_error(Function::SetReal, e))
}

/// `fmi2SetReal`, every case.
#[inline(never)]
unsafe fn set_real_any<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = Function::SetReal;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            comp.inst
                .set_real(slice(vr, nvr, "vr", f)?, slice(value, nvr, "value", f)?)
        })
    }
}

/// `fmi2SetInteger`.
pub unsafe fn set_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let f = Function::SetInteger;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            comp.inst
                .set_integer(slice(vr, nvr, "vr", f)?, slice(value, nvr, "value", f)?)
        })
    }
}

/// `fmi2SetBoolean`.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let f = Function::SetBoolean;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let vals: Vec<bool> = slice(value, nvr, "value", f)?
                .iter()
                .map(|&b| b != fmi2False)
                .collect();
            comp.inst.set_boolean(slice(vr, nvr, "vr", f)?, &vals)
        })
    }
}

/// `fmi2SetString`.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = Function::SetString;
    // SAFETY: guard; arrays checked by `slice`, strings by `c_str`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let mut vals = Vec::with_capacity(nvr);
            for &p in slice(value, nvr, "value", f)? {
                vals.push(c_str(p, f, "a string value")?);
            }
            comp.inst.set_string(slice(vr, nvr, "vr", f)?, &vals)
        })
    }
}

/// `fmi2GetFMUstate`: a new state when `*state` is NULL, else overwrites it.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = Function::GetFmuState;
    // SAFETY: guard; `state` null-checked; `*state` tag-checked.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            if state.is_null() {
                return Err(null_arg(f, "FMUstate*"));
            }
            if (*state).is_null() {
                *state = new_snapshot(&mut comp.states, comp.inst.get_fmu_state()?);
                Ok(())
            } else {
                let snap = snapshot::<M>(&comp.states, *state, f)?;
                comp.inst.get_fmu_state_into(snap)
            }
        })
    }
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let f = Function::SetFmuState;
    // SAFETY: guard; tag-checked snapshot.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let snap = snapshot::<M>(&comp.states, state, f)?;
            comp.inst.set_fmu_state(snap)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL (a NULL `*state` is a no-op; a
/// state this instance does not own, or freed already, is refused unread).
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::FreeFmuState;
    // SAFETY: guard; `state` null-checked; `*state` checked against the owned states.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.check_free_fmu_state()?;
            if state.is_null() {
                return Err(null_arg(f, "FMUstate*"));
            }
            if (*state).is_null() {
                return Ok(());
            }
            free_snapshot::<M>(&mut comp.states, *state, f)?;
            *state = ptr::null_mut();
            Ok(())
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = Function::SerializedFmuStateSize;
    // SAFETY: guard; owned snapshot; `size` null-checked.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let snap = snapshot::<M>(&comp.states, state, f)?;
            if size.is_null() {
                return Err(null_arg(f, "size"));
            }
            *size = comp.inst.serialize_fmu_state(f, snap)?.len();
            Ok(())
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be at least the serialized size.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = Function::SerializeFmuState;
    // SAFETY: guard; owned snapshot; buffer checked for `size` bytes.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let snap = snapshot::<M>(&comp.states, state, f)?;
            let bytes = comp.inst.serialize_fmu_state(f, snap)?;
            if size < bytes.len() {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!("buffer of {size} bytes, the state needs {}", bytes.len()),
                });
            }
            let out = slice_mut(buffer as *mut u8, size, "serializedState", f)?;
            out[..bytes.len()].copy_from_slice(&bytes);
            Ok(())
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a new state when `*state` is NULL, else overwrites it;
/// the instance itself is not changed.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::DeSerializeFmuState;
    // SAFETY: guard; buffer checked for `size` bytes; `*state` checked against the
    // owned states.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            if state.is_null() {
                return Err(null_arg(f, "FMUstate*"));
            }
            let bytes = slice(buffer as *const u8, size, "serializedState", f)?;
            let snap = comp.inst.deserialize_fmu_state(bytes)?;
            if (*state).is_null() {
                *state = new_snapshot(&mut comp.states, snap);
            } else {
                *snapshot::<M>(&comp.states, *state, f)? = snap;
            }
            Ok(())
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (fmi2Error with the reason).
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.get_directional_derivative()) }
}
