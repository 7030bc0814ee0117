//! The exported C functions of this library, called in process (the code the packaged
//! FMU runs): the stepping loop an importer runs — `fmi2SetReal` of the rate,
//! `fmi2DoStep`, `fmi2GetReal` and `fmi2GetBoolean` of outputs — allocates nothing, with
//! noise off and on.
#![allow(unsafe_code)]

use std::ffi::CString;
use std::ptr;

use fmu::abi::{fmi2CallbackFunctions, fmi2Component, fmi2False, fmi2Status, fmi2True};
use fmu::VariableTable;

use crate::__fmi2_exports as c;
use crate::interface::EigenGyro;

/// The value reference of the variable `name`.
fn vr(table: &VariableTable<EigenGyro>, name: &str) -> u32 {
    let (index, _) = table
        .by_name(name)
        .unwrap_or_else(|| panic!("no variable `{name}`"));
    table.value_reference(index)
}

/// `steps` steps of the importer's loop on an initialized instance (noise as `noise`), and
/// the allocations they made.
fn allocations_of_the_stepping_loop(noise: bool, steps: usize) -> usize {
    let table = VariableTable::<EigenGyro>::build().unwrap_or_else(|e| panic!("{e}"));
    let guid = CString::new(table.guid()).unwrap_or_default();
    let (rate, estimate, quadrature) = (
        vr(&table, "rate"),
        vr(&table, "rate_estimate"),
        vr(&table, "quadrature_estimate"),
    );
    let (locked, noise_vr) = (vr(&table, "pll_locked"), vr(&table, "noise"));
    let log = fmi_host::MessageLog::new(fmi_host::Echo::Silent);
    let callbacks = log.callbacks();
    let ok = fmi2Status::fmi2OK;
    // SAFETY: valid strings, arrays of the lengths passed; the importer's callback struct
    // has the layout of ours (the standard's `fmi2CallbackFunctions`, `repr(C)`) and
    // `log` outlives the instance.
    unsafe {
        let inst: fmi2Component = c::fmi2Instantiate(
            c"alloc".as_ptr(),
            1,
            guid.as_ptr(),
            ptr::null(),
            ptr::from_ref(&callbacks).cast::<fmi2CallbackFunctions>(),
            fmi2False,
            fmi2False,
        );
        assert!(!inst.is_null(), "{:?}", log.take());
        assert_eq!(c::fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), ok);
        let on = if noise { fmi2True } else { fmi2False };
        assert_eq!(c::fmi2SetBoolean(inst, &noise_vr, 1, &on), ok);
        assert_eq!(c::fmi2EnterInitializationMode(inst), ok);
        assert_eq!(c::fmi2ExitInitializationMode(inst), ok);
        let (mut t, h) = (0.0, 1e-3);
        let mut outputs = [0.0; 2];
        let mut flag = fmi2False;
        let reads = [estimate, quadrature];
        let before = alloc_count::count();
        for k in 0..steps {
            let u = 0.17 * (std::f64::consts::TAU * t).sin() + 0.01 * (k % 7) as f64;
            assert_eq!(c::fmi2SetReal(inst, &rate, 1, &u), ok);
            assert_eq!(c::fmi2DoStep(inst, t, h, fmi2True), ok, "{:?}", log.take());
            assert_eq!(c::fmi2GetReal(inst, &estimate, 1, outputs.as_mut_ptr()), ok);
            assert_eq!(
                c::fmi2GetReal(inst, reads.as_ptr(), 2, outputs.as_mut_ptr()),
                ok
            );
            assert_eq!(c::fmi2GetBoolean(inst, &locked, 1, &mut flag), ok);
            t += h;
        }
        let made = alloc_count::count() - before;
        assert!(outputs.iter().all(|x| x.is_finite()) && flag == fmi2True);
        c::fmi2FreeInstance(inst);
        made
    }
}

#[test]
fn the_stepping_loop_allocates_nothing() {
    assert_eq!(allocations_of_the_stepping_loop(false, 300), 0);
}

#[test]
fn the_stepping_loop_allocates_nothing_with_noise_on() {
    assert_eq!(allocations_of_the_stepping_loop(true, 100), 0);
}

#[test]
fn the_counter_counts() {
    let before = alloc_count::count();
    let v = std::hint::black_box(vec![1.0; 3]);
    assert!(alloc_count::count() > before && v.len() == 3);
}
