//! The FMI 2.0 C ABI: C types, and one generic `unsafe fn` per exported function that
//! the [`export_fmi2!`](crate::export_fmi2) macro wraps in a `#[no_mangle]` symbol.
//!
//! Every function that takes an instance goes through one guard ([`with_instance`]):
//! null check, instance tag check (a foreign or freed pointer is rejected before its
//! contents are used), `catch_unwind` (a panic never crosses the C boundary; it turns
//! the instance `Fatal`), then the safe [`Instance`] method, whose `Result` becomes the
//! status; its messages go to the FMI logger as `logger(env, name, status, category,
//! "%s", text)` — the text is never a format string.
//!
//! This is the only module of the crate with `unsafe` code. Its obligations are the C
//! caller's: pointers are either NULL or valid for the lengths passed, strings are
//! NUL-terminated, and an instance is not used from two threads at the same time (the
//! standard's rule). Everything else is checked.
#![allow(unsafe_code)]
#![allow(
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals,
    clippy::missing_safety_doc
)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use crate::instance::{FmiError, Function, Instance, Snapshot};
use crate::model::{FmuModel, LogMessage, Status};
use crate::table::fnv1a_64;

/// `fmi2Component`.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`.
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`.
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type fmi2Real = f64;
/// `fmi2Integer`.
pub type fmi2Integer = c_int;
/// `fmi2Boolean`.
pub type fmi2Boolean = c_int;
/// `fmi2Char`.
pub type fmi2Char = c_char;
/// `fmi2String`.
pub type fmi2String = *const fmi2Char;
/// `fmi2Byte`.
pub type fmi2Byte = c_char;
/// `fmi2Type` (`fmi2ModelExchange = 0`, `fmi2CoSimulation = 1`), taken as a plain
/// `int` so that an out-of-range value from C is not undefined behaviour.
pub type fmi2Type = c_int;
/// `fmi2StatusKind`, taken as a plain `int` for the same reason.
pub type fmi2StatusKind = c_int;
/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2Status` (only produced by the FMU, never read from C).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum fmi2Status {
    /// OK.
    fmi2OK = 0,
    /// Warning.
    fmi2Warning = 1,
    /// Discard.
    fmi2Discard = 2,
    /// Error.
    fmi2Error = 3,
    /// Fatal.
    fmi2Fatal = 4,
    /// Pending (never returned).
    fmi2Pending = 5,
}

impl From<Status> for fmi2Status {
    fn from(s: Status) -> Self {
        match s {
            Status::Ok => fmi2Status::fmi2OK,
            Status::Warning => fmi2Status::fmi2Warning,
            Status::Discard => fmi2Status::fmi2Discard,
            Status::Error => fmi2Status::fmi2Error,
            Status::Fatal => fmi2Status::fmi2Fatal,
        }
    }
}

/// `fmi2CallbackLogger`: `printf`-style and variadic.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished`.
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// Logger (required by this FMU).
    pub logger: Option<fmi2CallbackLogger>,
    /// Not used (`canNotUseMemoryManagementFunctions = true`).
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    /// Not used.
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    /// Not used (no asynchronous steps).
    pub stepFinished: Option<fmi2StepFinished>,
    /// Passed back to the logger.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

const INSTANCE_SALT: u64 = 0x4649_4e53_5441_4e43; // "FINSTANC"
const SNAPSHOT_SALT: u64 = 0x4653_4e41_5053_484f; // "FSNAPSHO"

fn instance_tag<M: FmuModel>() -> u64 {
    fnv1a_64(M::info().model_identifier.as_bytes()) ^ INSTANCE_SALT
}

fn snapshot_tag<M: FmuModel>() -> u64 {
    fnv1a_64(M::info().model_identifier.as_bytes()) ^ SNAPSHOT_SALT
}

/// What an `fmi2Component` points to.
#[repr(C)]
#[derive(Debug)]
pub struct Component<M: FmuModel> {
    /// Must be the first field: checked before anything else is read.
    tag: u64,
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
    /// Strings returned by the last `fmi2GetString` (valid until the next call).
    strings: Vec<CString>,
    inst: Instance<M>,
}

/// What an `fmi2FMUstate` points to.
#[repr(C)]
#[derive(Debug)]
struct SnapshotBox<M: FmuModel> {
    tag: u64,
    snap: Snapshot<M>,
}

fn c_text(s: &str) -> CString {
    // An interior NUL would truncate the message in C; show it instead.
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

unsafe fn call_logger(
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
    fn flush(&mut self) {
        for m in self.inst.take_messages() {
            // SAFETY: see `call_logger`.
            unsafe { call_logger(self.logger, self.env, &self.name, &m) };
        }
    }
}

/// The component behind `c`, if `c` is a live instance of model `M`.
#[inline(always)]
unsafe fn component<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if c.is_null() || !c.cast::<Component<M>>().is_aligned() {
        return None;
    }
    // SAFETY: the caller passes a pointer it got from fmi2Instantiate; a foreign
    // pointer to at least 8 readable bytes is rejected by the tag.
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
    if comp.inst.has_messages() && !flush_caught(comp) {
        return fmi2Status::fmi2Fatal;
    }
    status.into()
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
unsafe fn slice<'a, T>(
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
unsafe fn slice_mut<'a, T>(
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

fn null_arg(f: Function, what: &str) -> FmiError {
    FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{what} is NULL"),
    }
}

unsafe fn c_str<'a>(p: *const c_char, f: Function, what: &str) -> Result<&'a str, FmiError> {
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
                    inst,
                });
                comp.flush();
                Box::into_raw(comp) as fmi2Component
            }
        }
    }));
    r.unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`: allowed in every state; a foreign pointer is ignored.
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    // SAFETY: see `component`.
    let Some(comp) = (unsafe { component::<M>(c) }) else {
        return;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        comp.tag = 0;
        // SAFETY: created by Box::into_raw in `instantiate`; the tag is cleared first so
        // that a second free of the same pointer is refused.
        drop(unsafe { Box::from_raw(comp as *mut Component<M>) });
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
pub unsafe fn get_real<M: FmuModel>(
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
            let mut b = vec![false; nvr];
            comp.inst.get_boolean(vrs, &mut b)?;
            for (o, x) in out.iter_mut().zip(b) {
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
pub unsafe fn set_real<M: FmuModel>(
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

unsafe fn snapshot<'a, M: FmuModel>(
    s: fmi2FMUstate,
    f: Function,
) -> Result<&'a mut Snapshot<M>, FmiError> {
    if s.is_null() {
        return Err(null_arg(f, "FMUstate"));
    }
    if !s.cast::<SnapshotBox<M>>().is_aligned() {
        return Err(FmiError::InvalidArgument {
            function: f.name(),
            message: "FMUstate was not created by this FMU".into(),
        });
    }
    // SAFETY: non-null and aligned; a foreign pointer is rejected by the tag.
    let tag = unsafe { ptr::read(s as *const u64) };
    if tag != snapshot_tag::<M>() {
        return Err(FmiError::InvalidArgument {
            function: f.name(),
            message: "FMUstate was not created by this FMU (or was freed)".into(),
        });
    }
    // SAFETY: tagged snapshot of this model.
    Ok(unsafe { &mut (*(s as *mut SnapshotBox<M>)).snap })
}

fn new_snapshot<M: FmuModel>(snap: Snapshot<M>) -> fmi2FMUstate {
    Box::into_raw(Box::new(SnapshotBox {
        tag: snapshot_tag::<M>(),
        snap,
    })) as fmi2FMUstate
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
                *state = new_snapshot(comp.inst.get_fmu_state()?);
                Ok(())
            } else {
                let snap = snapshot::<M>(*state, f)?;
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
            let snap = snapshot::<M>(state, f)?;
            comp.inst.set_fmu_state(snap)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL (a NULL `*state` is a no-op).
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::FreeFmuState;
    // SAFETY: guard; tag-checked snapshot created by `new_snapshot`.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.check_free_fmu_state()?;
            if state.is_null() {
                return Err(null_arg(f, "FMUstate*"));
            }
            if (*state).is_null() {
                return Ok(());
            }
            snapshot::<M>(*state, f)?;
            let b = *state as *mut SnapshotBox<M>;
            (*b).tag = 0;
            drop(Box::from_raw(b));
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
    // SAFETY: guard; tag-checked snapshot; `size` null-checked.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let snap = snapshot::<M>(state, f)?;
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
    // SAFETY: guard; tag-checked snapshot; buffer checked for `size` bytes.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            let snap = snapshot::<M>(state, f)?;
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
    // SAFETY: guard; buffer checked for `size` bytes; `*state` tag-checked.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst.guard(f)?;
            if state.is_null() {
                return Err(null_arg(f, "FMUstate*"));
            }
            let bytes = slice(buffer as *const u8, size, "serializedState", f)?;
            let snap = comp.inst.deserialize_fmu_state(bytes)?;
            if (*state).is_null() {
                *state = new_snapshot(snap);
            } else {
                *snapshot::<M>(*state, f)? = snap;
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
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: guard.
    unsafe {
        with_instance::<M>(c, |comp| {
            comp.inst
                .do_step(current_communication_point, communication_step_size)
        })
    }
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

/// Export the 34 FMI 2.0 Co-Simulation functions for model type `$model`. Invoke once,
/// at the root of the model's `cdylib` crate.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[doc(hidden)]
        type __Fmi2ExportedModel = $model;

        #[doc(hidden)]
        #[allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]
        mod __fmi2_exports {
            use super::__Fmi2ExportedModel as M;
            use $crate::abi::*;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                res: fmi2String,
                cb: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe { instantiate::<M>(name, ty, guid, res, cb, visible, on) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_def: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_def: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buf: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buf: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                u: *const fmi2ValueReference,
                nu: usize,
                k: *const fmi2ValueReference,
                nk: usize,
                dk: *const fmi2Real,
                du: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                order: *const fmi2Integer,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { set_real_input_derivatives::<M>(c, vr, n, order, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                order: *const fmi2Integer,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_real_output_derivatives::<M>(c, vr, n, order, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { cancel_step::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { get_integer_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { get_string_status::<M>(c, k, v) }
            }
        }
    };
}

/// The names of the exported functions, in the standard's order.
pub const EXPORTED_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
