//! The one guard every export that takes an instance goes through ([`with_instance`]):
//! instance pointer check (the [`registry`](super::registry) of live instances, then the
//! tag), `catch_unwind`, error to status, messages to the FMI logger; and the checks of
//! the other pointers an export is given: arrays (`slice`, `slice_mut`), strings
//! (`c_str`) and FMU states (`snapshot`: only the states this instance made and has not
//! freed, looked up in its own set before the pointer is used).

use std::collections::HashSet;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::registry;
use super::types::{
    fmi2CallbackLogger, fmi2Component, fmi2ComponentEnvironment, fmi2FMUstate, fmi2Status,
};
use crate::error::FmiError;
use crate::hash::fnv1a_64;
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::snapshot::Snapshot;
use crate::state::Function;
use crate::status::{LogMessage, Status};

const INSTANCE_SALT: u64 = 0x4649_4e53_5441_4e43; // "FINSTANC"

/// The first word of a [`Component`] of model `M`: a live address in the registry is
/// also checked to be a component of this model (in one process, the registry of a
/// library with several models, such as this crate's tests, holds them all). Odd, so
/// never the registry's `NO_INSTANCE` (0).
pub(super) fn instance_tag<M: FmuModel>() -> u64 {
    (fnv1a_64(M::info().model_identifier.as_bytes()) ^ INSTANCE_SALT) | 1
}

/// What an `fmi2Component` points to.
#[repr(C)]
#[derive(Debug)]
pub struct Component<M: FmuModel> {
    /// Must be the first field: checked before anything else is read.
    pub(super) tag: u64,
    pub(super) logger: fmi2CallbackLogger,
    pub(super) env: fmi2ComponentEnvironment,
    pub(super) name: CString,
    /// Strings returned by the last `fmi2GetString` (valid until the next call).
    pub(super) strings: Vec<CString>,
    /// The FMU states this instance made (`fmi2GetFMUstate`, `fmi2DeSerializeFMUstate`)
    /// and that are not freed yet: the addresses of their `Box<Snapshot<M>>`. A state
    /// pointer is used only when it is in this set, and the states still in it are freed
    /// with the instance (FMI 2.0 §2.1.5: `fmi2FreeInstance` frees all memory allocated
    /// since `fmi2Instantiate`).
    pub(super) states: HashSet<usize>,
    pub(super) inst: Instance<M>,
}

impl<M: FmuModel> Drop for Component<M> {
    fn drop(&mut self) {
        for addr in self.states.drain() {
            // SAFETY: every address in the set came from `Box::into_raw` in
            // `new_snapshot` and is removed from the set when it is freed.
            drop(unsafe { Box::from_raw(addr as *mut Snapshot<M>) });
        }
    }
}

pub(super) fn c_text(s: &str) -> CString {
    // An interior NUL would truncate the message in C; show it instead.
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

pub(super) unsafe fn call_logger(
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: &CStr,
    msg: &LogMessage,
) {
    let category = c_text(msg.category);
    let text = c_text(&msg.text);
    // SAFETY: the importer's logger, called with valid NUL-terminated strings; the
    // message is the argument of "%s", never the format.
    unsafe {
        logger(
            env,
            name.as_ptr(),
            msg.status.into(),
            category.as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        )
    };
}

impl<M: FmuModel> Component<M> {
    /// Forward the queued messages to the logger.
    pub(super) fn flush(&mut self) {
        for m in self.inst.take_messages() {
            // SAFETY: see `call_logger`.
            unsafe { call_logger(self.logger, self.env, &self.name, &m) };
        }
    }
}

/// The component behind `c`, if `c` is a live instance of model `M`: an address the
/// registry holds (checked without reading through `c`, so a freed or foreign pointer is
/// never dereferenced; the last instance in one comparison), then the model's tag.
#[inline(always)]
pub(super) unsafe fn component<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if !registry::is_live(c as usize) {
        return None;
    }
    // SAFETY: as `tagged` requires.
    unsafe { tagged(c) }
}

/// [`component`] for the exports' inline paths: `c` found live without a call (the cached
/// last instance, or its home slot in the registry: [`registry::is_live_quick`]), then
/// the tag. `None` when that does not find it; the general path then looks further.
#[inline(always)]
pub(super) unsafe fn quick_component<'a, M: FmuModel>(
    c: fmi2Component,
) -> Option<&'a mut Component<M>> {
    if !registry::is_live_quick(c as usize) {
        return None;
    }
    // SAFETY: as `tagged` requires.
    unsafe { tagged(c) }
}

/// The component behind `c` if its tag is model `M`'s.
///
/// # Safety
/// `c` is in the registry, or is the registry's `NO_INSTANCE`.
#[inline(always)]
unsafe fn tagged<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    // SAFETY: a live component of this library (the registry holds only addresses
    // returned by `fmi2Instantiate` and not freed), so its first word is readable; or
    // the registry's `NO_INSTANCE`, a readable word that is no tag.
    let tag = unsafe { ptr::read(c as *const u64) };
    if tag != instance_tag::<M>() {
        return None;
    }
    // SAFETY: the tag says this is our live component.
    Some(unsafe { &mut *(c as *mut Component<M>) })
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_owned())
}

/// The guard around every instance function: pointer and tag check, `catch_unwind`,
/// error to status mapping, logging.
///
/// Inlined into every export, so the closure's body and the model's getters or setters
/// compile into one function per export. The error becomes its status (and its message)
/// inside the `catch_unwind`, which therefore carries a one-byte status instead of a
/// `Result` as large as [`FmiError`]; everything that only runs on failure (a caught
/// panic, messages to forward) is out of line.
#[inline(always)]
pub unsafe fn with_instance<M: FmuModel>(
    c: fmi2Component,
    f: impl FnOnce(&mut Component<M>) -> Result<(), FmiError>,
) -> fmi2Status {
    // SAFETY: see `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return fmi2Status::fmi2Error;
    };
    let raw: *mut Component<M> = comp;
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `raw` is our live component; this borrow ends with the closure.
        let comp = unsafe { &mut *raw };
        match f(comp) {
            Ok(()) => Status::Ok,
            Err(e) => comp.inst.fail(e),
        }
    }));
    // SAFETY: as above; the closure's borrow has ended.
    let comp = unsafe { &mut *raw };
    let status = match result {
        Ok(s) => s,
        Err(payload) => panicked(comp, payload),
    };
    if comp.inst.has_messages() {
        return with_messages(comp, status);
    }
    status.into()
}

/// The end of a call that queued messages: a call that succeeded with a warning is
/// `fmi2Warning`; the messages go to the logger (`fmi2Fatal` if that panicked).
#[cold]
#[inline(never)]
fn with_messages<M: FmuModel>(comp: &mut Component<M>, status: Status) -> fmi2Status {
    let status = if status == Status::Ok && comp.inst.has_warning() {
        Status::Warning
    } else {
        status
    };
    if flush_caught(comp) {
        status.into()
    } else {
        fmi2Status::fmi2Fatal
    }
}

/// The end of an export's inline path (see [`common`](super::common)) that caught a
/// panic, as [`with_instance`] ends a call that panicked: `fmi2Fatal`, the message logged.
#[cold]
#[inline(never)]
pub(super) fn caught<M: FmuModel>(
    comp: &mut Component<M>,
    payload: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    let status = panicked(comp, payload);
    with_messages(comp, status)
}

/// The end of an export's inline path whose call succeeded and queued messages, as
/// [`with_instance`] ends one (`fmi2Warning` for a warning; the messages logged).
#[cold]
#[inline(never)]
pub(super) fn succeeded<M: FmuModel>(comp: &mut Component<M>) -> fmi2Status {
    with_messages(comp, Status::Ok)
}

/// The end of an export's inline path whose call failed with `e`, as [`with_instance`]
/// ends a failed call: the error recorded ([`Instance::fail`]: its status, the state it
/// moves to, its message logged).
#[cold]
#[inline(never)]
pub(super) fn failed<M: FmuModel>(comp: &mut Component<M>, e: FmiError) -> fmi2Status {
    let status = match catch_unwind(AssertUnwindSafe(|| comp.inst.fail(e))) {
        Ok(s) => s,
        Err(payload) => panicked(comp, payload),
    };
    with_messages(comp, status)
}

/// A panic caught at the boundary: the instance becomes `Fatal`, with the panic's text.
#[cold]
#[inline(never)]
fn panicked<M: FmuModel>(
    comp: &mut Component<M>,
    payload: Box<dyn std::any::Any + Send>,
) -> Status {
    comp.inst
        .fatal(format!("internal error (panic): {}", panic_text(&*payload)));
    Status::Fatal
}

/// Forward the queued messages to the logger; `false` if that panicked.
#[cold]
#[inline(never)]
fn flush_caught<M: FmuModel>(comp: &mut Component<M>) -> bool {
    catch_unwind(AssertUnwindSafe(|| comp.flush())).is_ok()
}

/// The error of a NULL array with a non-zero length (out of line: never on the hot path).
#[cold]
#[inline(never)]
fn null_array(what: &str, n: usize, f: Function) -> FmiError {
    FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{what} is NULL but its length is {n}"),
    }
}

#[inline]
pub(super) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
    f: Function,
) -> Result<&'a [T], FmiError> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(null_array(what, n, f))
    } else {
        // SAFETY: non-null, the caller promises `n` elements.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

#[inline]
pub(super) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
    f: Function,
) -> Result<&'a mut [T], FmiError> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(null_array(what, n, f))
    } else {
        // SAFETY: non-null, the caller promises `n` writable elements.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub(super) fn null_arg(f: Function, what: &str) -> FmiError {
    FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{what} is NULL"),
    }
}

pub(super) unsafe fn c_str<'a>(
    p: *const c_char,
    f: Function,
    what: &str,
) -> Result<&'a str, FmiError> {
    if p.is_null() {
        return Err(null_arg(f, what));
    }
    // SAFETY: non-null, NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|e| FmiError::InvalidArgument {
            function: f.name(),
            message: format!("{what} is not UTF-8: {e}"),
        })
}

/// The state behind `s`, if it is one of `states` (this instance's live FMU states); a
/// pointer that is not (freed, of another instance, foreign) is refused unread.
pub(super) unsafe fn snapshot<'a, M: FmuModel>(
    states: &HashSet<usize>,
    s: fmi2FMUstate,
    f: Function,
) -> Result<&'a mut Snapshot<M>, FmiError> {
    if s.is_null() {
        return Err(null_arg(f, "FMUstate"));
    }
    if !states.contains(&(s as usize)) {
        return Err(FmiError::InvalidArgument {
            function: f.name(),
            message: "FMUstate was not made by this instance, or was freed".into(),
        });
    }
    // SAFETY: a live `Box<Snapshot<M>>` of this instance (see `Component::states`).
    Ok(unsafe { &mut *(s as *mut Snapshot<M>) })
}

/// A new FMU state owned by `states`.
pub(super) fn new_snapshot<M: FmuModel>(
    states: &mut HashSet<usize>,
    snap: Snapshot<M>,
) -> fmi2FMUstate {
    let p = Box::into_raw(Box::new(snap));
    states.insert(p as usize);
    p as fmi2FMUstate
}

/// Free the FMU state `s` of `states` (checked by [`snapshot`] first).
pub(super) unsafe fn free_snapshot<M: FmuModel>(
    states: &mut HashSet<usize>,
    s: fmi2FMUstate,
    f: Function,
) -> Result<(), FmiError> {
    // SAFETY: the check of `snapshot`.
    unsafe { snapshot::<M>(states, s, f)? };
    states.remove(&(s as usize));
    // SAFETY: created by `new_snapshot`, now out of the set, so freed exactly once.
    drop(unsafe { Box::from_raw(s as *mut Snapshot<M>) });
    Ok(())
}
