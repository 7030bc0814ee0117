//! The Co-Simulation functions (FMI 2.0 §4.2): input derivatives, output derivatives,
//! stepping, cancelling and the status queries. Each is the guard around one safe
//! [`Instance`](crate::instance::Instance) call.

use std::panic::{catch_unwind, AssertUnwindSafe};

use super::guard::{
    c_text, caught, failed, null_arg, quick_component, slice, succeeded, with_instance, Component,
};
use super::types::*;
use crate::error::FmiError;
use crate::model::FmuModel;
use crate::state::Function;

/// `fmi2SetRealInputDerivatives` (order 1 only).
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = Function::SetRealInputDerivatives;
    // SAFETY: guard; arrays checked by `slice`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            comp.inst.set_real_input_derivatives(
                slice(vr, nvr, "vr", f)?,
                slice(order, nvr, "order", f)?,
                slice(value, nvr, "value", f)?,
            )
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.get_real_output_derivatives()) }
}

/// `fmi2DoStep`.
///
/// The usual call (the state allows it, nothing to log, arguments accepted on the quick
/// test) takes an inline path, as `fmi2GetReal` does: [`Instance::do_step_quick`] in
/// `catch_unwind`; a failure, or messages the model queued, end as in the general path.
/// Every other call goes the general way.
///
/// [`Instance::do_step_quick`]: crate::instance::Instance::do_step_quick
#[inline(always)]
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let (t, h) = (current_communication_point, communication_step_size);
    // SAFETY: see `component`.
    if let Some(comp) = unsafe { quick_component::<M>(c) } {
        match catch_unwind(AssertUnwindSafe(|| comp.inst.do_step_quick(t, h))) {
            Ok(Some(Ok(()))) if !comp.inst.has_messages() => return fmi2Status::fmi2OK,
            Ok(Some(Ok(()))) => return succeeded(comp),
            Ok(Some(Err(e))) => return failed(comp, e),
            Ok(None) => {}
            Err(payload) => return caught(comp, payload),
        }
    }
    // SAFETY: forwarded.
    unsafe { do_step_any::<M>(c, t, h) }
}

/// `fmi2DoStep`, every case.
#[inline(never)]
unsafe fn do_step_any<M: FmuModel>(c: fmi2Component, t: fmi2Real, h: fmi2Real) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.do_step(t, h)) }
}

/// `fmi2CancelStep`: never a step to cancel.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: guard.
    unsafe { with_instance::<M>(c, |comp| comp.inst.cancel_step()) }
}

/// The common body of the `fmi2Get*Status` functions: guard, null check of `value`, then
/// `*value = get(component)`.
///
/// # Safety
/// `c` as for every export; `value` null or valid for one write of `T`.
unsafe fn status_out<M: FmuModel, T>(
    c: fmi2Component,
    f: Function,
    value: *mut T,
    get: impl FnOnce(&mut Component<M>) -> Result<T, FmiError>,
) -> fmi2Status {
    // SAFETY: guard; `value` null-checked before the write.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            if value.is_null() {
                return Err(null_arg(f, "value"));
            }
            *value = get(comp)?;
            Ok(())
        })
    }
}

/// `fmi2GetStatus`.
pub unsafe fn get_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        status_out::<M, _>(c, Function::GetStatus, value, |comp| {
            Ok(comp.inst.get_status(kind)?.into())
        })
    }
}

/// `fmi2GetRealStatus`.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        status_out::<M, _>(c, Function::GetRealStatus, value, |comp| {
            comp.inst.get_real_status(kind)
        })
    }
}

/// `fmi2GetIntegerStatus`.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        status_out::<M, _>(c, Function::GetIntegerStatus, value, |comp| {
            comp.inst.get_integer_status(kind)
        })
    }
}

/// `fmi2GetBooleanStatus`.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        status_out::<M, _>(c, Function::GetBooleanStatus, value, |comp| {
            Ok(if comp.inst.get_boolean_status(kind)? {
                fmi2True
            } else {
                fmi2False
            })
        })
    }
}

/// `fmi2GetStringStatus`.
pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded.
    unsafe {
        status_out::<M, _>(c, Function::GetStringStatus, value, |comp| {
            let s = comp.inst.get_string_status(kind)?;
            comp.strings = vec![c_text(&s)];
            Ok(comp.strings[0].as_ptr())
        })
    }
}
