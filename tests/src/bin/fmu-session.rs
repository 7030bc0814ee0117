//! `fmu-session`: a short scripted session on both packaged FMUs for a memory checker
//! (issue 16): each FMU is instantiated, initialized and stepped, four FMU states are
//! made (new, overwritten, serialized and deserialized) and left open, then the instance
//! is freed with them, freed a second time, and called after that (a step, a get, a set
//! and a free of one of its states). Run it under valgrind:
//!
//! ```text
//! cargo xtask fmu && cargo build -p eigengyro-tests --bin fmu-session
//! valgrind --leak-check=full --errors-for-leak-kinds=definite --error-exitcode=1 \
//!     target/debug/fmu-session
//! ```
//!
//! Every status is checked; the process fails if one is not what the standard asks.

use std::process::ExitCode;
use std::ptr;

use eigengyro_tests::fmu_dir;
use fmi_host::ffi::{
    Fmi2FmuState, Fmi2Status, FMI2_CO_SIMULATION, FMI2_ERROR, FMI2_FALSE, FMI2_OK, FMI2_TRUE,
};
use fmi_host::{Echo, Fmu, MessageLog};

fn expect(what: &str, got: Fmi2Status, want: Fmi2Status) -> Result<(), String> {
    if got == want {
        Ok(())
    } else {
        Err(format!("{what}: status {got}, want {want}"))
    }
}

fn session(identifier: &str) -> Result<(), String> {
    let path = fmu_dir().join(format!("{identifier}.fmu"));
    let fmu = Fmu::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let f = *fmu.functions();
    let (Some(get), Some(set), Some(free), Some(size_of), Some(ser), Some(de)) = (
        f.get_fmu_state,
        f.set_fmu_state,
        f.free_fmu_state,
        f.serialized_fmu_state_size,
        f.serialize_fmu_state,
        f.deserialize_fmu_state,
    ) else {
        return Err(format!("{identifier}: the FMU-state functions are missing"));
    };
    let log = MessageLog::new(Echo::Silent);
    let callbacks = log.callbacks();
    let name = c"session";
    let guid =
        std::ffi::CString::new(fmu.description().guid.as_str()).map_err(|e| e.to_string())?;
    let real = fmu
        .description()
        .model_variables
        .iter()
        .find(|v| v.kind.base_type() == model_description::types::BaseType::Real)
        .map(|v| v.value_reference)
        .ok_or("no Real")?;
    // SAFETY: the FMU's functions with valid arguments, except where a call is on the
    // freed instance on purpose (the FMU must refuse it without reading freed memory).
    unsafe {
        let c = (f.instantiate)(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &callbacks,
            FMI2_FALSE,
            FMI2_FALSE,
        );
        if c.is_null() {
            return Err(format!(
                "{identifier}: fmi2Instantiate returned NULL: {:?}",
                log.take()
            ));
        }
        expect(
            "setup",
            (f.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            FMI2_OK,
        )?;
        expect("enter", (f.enter_initialization_mode)(c), FMI2_OK)?;
        expect("exit", (f.exit_initialization_mode)(c), FMI2_OK)?;
        let mut t = 0.0;
        for _ in 0..5 {
            expect("step", (f.do_step)(c, t, 1e-3, FMI2_TRUE), FMI2_OK)?;
            t += 1e-3;
        }
        let (mut a, mut b, mut d): (Fmi2FmuState, Fmi2FmuState, Fmi2FmuState) =
            (ptr::null_mut(), ptr::null_mut(), ptr::null_mut());
        expect("get a", get(c, &mut a), FMI2_OK)?;
        expect("get b", get(c, &mut b), FMI2_OK)?;
        expect("step", (f.do_step)(c, t, 1e-3, FMI2_TRUE), FMI2_OK)?;
        expect("overwrite b", get(c, &mut b), FMI2_OK)?;
        let mut size = 0usize;
        expect("size", size_of(c, b, &mut size), FMI2_OK)?;
        let mut buf = vec![0 as std::ffi::c_char; size];
        expect("serialize", ser(c, b, buf.as_mut_ptr(), size), FMI2_OK)?;
        expect("deserialize", de(c, buf.as_ptr(), size, &mut d), FMI2_OK)?;
        let mut e: Fmi2FmuState = ptr::null_mut();
        expect("get e", get(c, &mut e), FMI2_OK)?;
        expect("set a", set(c, a), FMI2_OK)?;
        // Freed with its four states open, then freed again and called.
        (f.free_instance)(c);
        (f.free_instance)(c);
        expect(
            "step after free",
            (f.do_step)(c, t, 1e-3, FMI2_TRUE),
            FMI2_ERROR,
        )?;
        let mut x = [0.0];
        expect(
            "get after free",
            (f.get_real)(c, &real, 1, x.as_mut_ptr()),
            FMI2_ERROR,
        )?;
        expect("set state after free", set(c, a), FMI2_ERROR)?;
        expect("free state after free", free(c, &mut d), FMI2_ERROR)?;
        expect("reset after free", (f.reset)(c), FMI2_ERROR)?;
    }
    Ok(())
}

fn main() -> ExitCode {
    for id in ["EigenGyro", "VehicleYaw"] {
        match session(id) {
            Ok(()) => println!("fmu-session: {id}: ok"),
            Err(e) => {
                eprintln!("fmu-session: {id}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
