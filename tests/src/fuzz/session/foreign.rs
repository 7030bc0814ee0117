//! Calls on pointers that are not live instances of the FMU: NULL, freed instances
//! (including a second `fmi2FreeInstance`), forged copies of a live instance's memory,
//! zeroed memory, and live instances of the other FMU. Each must be `fmi2Error` (and
//! `fmi2FreeInstance` must return without touching it).

use std::ffi::c_char;
use std::ptr;

use fmi_host::ffi::{
    Fmi2Component, Fmi2FmuState, Fmi2Functions, Fmi2Status, FMI2_ERROR, FMI2_FALSE,
};

use super::{timed, Session};
use crate::fuzz::standard::Func;

/// `func` on `c` with harmless arguments (one value reference, buffers of ours); `None`
/// for `fmi2FreeInstance` (no status) and for functions the FMU does not export.
///
/// # Safety
/// `c` may be anything; the FMU must recognize that it is not its live instance.
unsafe fn call(f: &Fmi2Functions, func: Func, c: Fmi2Component) -> Option<Fmi2Status> {
    let vr = [0u32];
    let mut r = [0.0f64];
    let mut i = [0i32];
    let mut s: [*const c_char; 1] = [ptr::null()];
    let order = [1i32];
    let mut state: Fmi2FmuState = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0 as c_char; 16];
    // SAFETY: every pointer argument is ours and valid; only `c` is in question.
    unsafe {
        Some(match func {
            Func::FreeInstance => {
                (f.free_instance)(c);
                return None;
            }
            Func::SetDebugLogging => (f.set_debug_logging)(c, FMI2_FALSE, 0, ptr::null()),
            Func::SetupExperiment => (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            Func::EnterInitializationMode => (f.enter_initialization_mode)(c),
            Func::ExitInitializationMode => (f.exit_initialization_mode)(c),
            Func::Terminate => (f.terminate)(c),
            Func::Reset => (f.reset)(c),
            Func::GetReal => (f.get_real)(c, vr.as_ptr(), 1, r.as_mut_ptr()),
            Func::GetInteger => (f.get_integer)(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            Func::GetBoolean => (f.get_boolean)(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            Func::GetString => (f.get_string)(c, vr.as_ptr(), 1, s.as_mut_ptr()),
            Func::SetReal => (f.set_real)(c, vr.as_ptr(), 1, r.as_ptr()),
            Func::SetInteger => (f.set_integer)(c, vr.as_ptr(), 1, i.as_ptr()),
            Func::SetBoolean => (f.set_boolean)(c, vr.as_ptr(), 1, i.as_ptr()),
            Func::SetString => (f.set_string)(c, vr.as_ptr(), 1, [c"x".as_ptr()].as_ptr()),
            Func::GetFmuState => (f.get_fmu_state?)(c, &mut state),
            Func::SetFmuState => (f.set_fmu_state?)(c, ptr::null_mut()),
            Func::FreeFmuState => (f.free_fmu_state?)(c, &mut state),
            Func::SerializedFmuStateSize => {
                (f.serialized_fmu_state_size?)(c, ptr::null_mut(), &mut size)
            }
            Func::SerializeFmuState => {
                (f.serialize_fmu_state?)(c, ptr::null_mut(), bytes.as_mut_ptr(), 16)
            }
            Func::DeSerializeFmuState => {
                (f.deserialize_fmu_state?)(c, bytes.as_ptr(), 16, &mut state)
            }
            Func::GetDirectionalDerivative => (f.get_directional_derivative?)(
                c,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                r.as_ptr(),
                r.as_mut_ptr(),
            ),
            Func::SetRealInputDerivatives => {
                (f.set_real_input_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), r.as_ptr())
            }
            Func::GetRealOutputDerivatives => {
                (f.get_real_output_derivatives)(c, vr.as_ptr(), 1, order.as_ptr(), r.as_mut_ptr())
            }
            Func::DoStep => (f.do_step)(c, 0.0, 1e-3, FMI2_FALSE),
            Func::CancelStep => (f.cancel_step)(c),
            Func::GetStatus => (f.get_status)(c, 0, i.as_mut_ptr()),
            Func::GetRealStatus => (f.get_real_status)(c, 2, r.as_mut_ptr()),
            Func::GetIntegerStatus => (f.get_integer_status)(c, 0, i.as_mut_ptr()),
            Func::GetBooleanStatus => (f.get_boolean_status)(c, 3, i.as_mut_ptr()),
            Func::GetStringStatus => (f.get_string_status)(c, 1, s.as_mut_ptr()),
        })
    }
}

impl Session {
    /// One call of a random function on a pointer that is not a live instance of FMU `ti`.
    pub(super) fn foreign_call(&mut self, ti: usize) {
        let other = (ti + 1) % self.targets.len();
        let t = &self.targets[ti];
        // The freed instances by the order they were freed, whatever their addresses: the
        // choices depend on the seed alone (a run replays exactly); one whose address a
        // live instance took again is called as NULL instead (no draw depends on it).
        let freed = t.freed.clone();
        let variant = self.rng.weighted(&[25, 30, 15, 15, 15]);
        let (c, what): (Fmi2Component, &str) = match variant {
            1 if !freed.is_empty() => match *self.rng.pick(&freed) {
                p if t.live.iter().any(|i| i.c == p) => (ptr::null_mut(), "NULL"),
                p => (p, "a freed instance"),
            },
            2 | 3 => {
                let mut b = Box::new([0u64; 32]);
                if let (3, Some(live)) = (variant, t.live.first()) {
                    // SAFETY: a live component of this FMU: its first 256 bytes are its own
                    // (every component is larger), read but not written.
                    unsafe { ptr::copy_nonoverlapping(live.c.cast::<u64>(), b.as_mut_ptr(), 32) };
                }
                let p = b.as_mut_ptr().cast();
                self.forged.push(b);
                if self.forged.len() > 8 {
                    self.forged.remove(0);
                }
                (p, "a forged instance")
            }
            4 if !self.targets[other].live.is_empty() => {
                let j = self.rng.below(self.targets[other].live.len());
                (
                    self.targets[other].live[j].c,
                    "an instance of the other FMU",
                )
            }
            _ => (ptr::null_mut(), "NULL"),
        };
        let func = *self.rng.pick(&Func::ALL);
        let f = self.targets[ti].f;
        // SAFETY: the point of the test: the FMU must refuse `c` unread.
        let s = timed(&mut self.tally, func, || unsafe { call(&f, func, c) });
        self.targets[ti].log.take();
        self.targets[other].log.take();
        if let Some(s) = s {
            if s != FMI2_ERROR {
                self.wrong(
                    ti,
                    format!("{} on {what} returned {s}, want fmi2Error", func.name()),
                );
            }
        }
    }
}
