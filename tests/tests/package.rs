//! The packaged VehicleYaw.fmu as a file: its contents, its description, its symbols.

// Tests may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use eigengyro_tests::{defined_dynamic_symbols, open, quiet, Raw};
use fmi_host::ffi::{Fmi2Functions, FMI2_OK};
use model_description::types::Causality;

#[test]
fn archive_holds_description_binary_and_documentation() {
    let fmu = open("VehicleYaw");
    assert!(
        fmu.library_path().is_file(),
        "{}",
        fmu.library_path().display()
    );
    let doc = std::fs::read_to_string(fmu.unpacked_dir().join("documentation/index.html")).unwrap();
    assert!(doc.contains("simulate_fmu") && doc.contains("yaw_rate") && doc.contains("deg/s"));
    assert!(
        doc.contains(&fmu.description().guid),
        "documentation of the same table"
    );
}

#[test]
fn description_validates_and_declares_the_vehicle_interface() {
    let fmu = open("VehicleYaw");
    let md = fmu.description();
    md.validate().unwrap_or_else(|e| panic!("{e:#?}"));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "VehicleYaw");
    assert!(cs.can_handle_variable_communication_step_size && cs.can_interpolate_inputs);
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    let outputs: Vec<&str> = md.outputs().map(|v| v.name.as_str()).collect();
    for name in [
        "yaw_rate",
        "lateral_acceleration",
        "steering_angle",
        "lateral_velocity",
    ] {
        assert!(outputs.contains(&name), "{name}");
    }
    let yaw = md.variable_by_name("yaw_rate").unwrap();
    assert_eq!(md.effective_unit(yaw), Some("rad/s"));
    let scenario = md.variable_by_name("scenario").unwrap();
    assert_eq!(scenario.causality, Causality::Parameter);
    assert_eq!(md.enumeration_type(scenario).unwrap().items.len(), 4);
}

#[test]
fn the_library_exports_exactly_the_fmi2_cosimulation_functions() {
    let fmu = open("VehicleYaw");
    let mut fmi2: Vec<String> = defined_dynamic_symbols(fmu.library_path())
        .unwrap()
        .into_iter()
        .filter(|s| s.starts_with("fmi2"))
        .collect();
    fmi2.sort();
    let mut expected: Vec<String> = Fmi2Functions::SYMBOLS
        .iter()
        .map(|s| s.to_string())
        .collect();
    expected.sort();
    assert_eq!(expected.len(), 34);
    assert_eq!(fmi2, expected);
    // And all of them resolve through the dynamic loader (the required ones or
    // `open` fails; the optional ones are there too).
    let f = fmu.functions();
    assert!(f.absent().is_empty(), "{:?}", f.absent());
    // SAFETY: plain C functions returning static strings.
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_version)())
                .to_str()
                .unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_types_platform)())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn the_packaged_guid_is_the_one_the_binary_accepts_and_start_values_agree() {
    let fmu = open("VehicleYaw");
    let inst = fmu
        .instantiate("v", quiet())
        .expect("the XML's GUID is accepted");
    assert_eq!(inst.raw_call(|f| f.enter_initialization_mode), FMI2_OK);
    // Every Real start value in the XML is what the binary reports.
    for v in &fmu.description().model_variables {
        if let Some(r) = v.as_real() {
            if let Some(start) = r.start {
                let (s, got) = inst.raw_get_reals(&[v.value_reference]);
                assert_eq!(s, FMI2_OK);
                assert_eq!(got[0], start, "{}", v.name);
            }
        }
    }
}
