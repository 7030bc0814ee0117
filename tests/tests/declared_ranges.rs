//! The declared ranges of both packaged FMUs, through their C API: what
//! `modelDescription.xml` declares is exactly what the FMU enforces, and for EigenGyro
//! what it declares is the gyro's contract table (`gyro::contract::CONTRACT`).
//!
//! For every settable variable with a declared range (`min`/`max` of a Real or Integer,
//! the items of an Enumeration) and each of its bounds, a fresh instance is given the
//! bound (accepted, and read back) and the nearest value outside it (refused with
//! `fmi2Discard` and a message naming the variable and its range):
//! parameters before
//! initialization, inputs before and after it. The values come from the parsed
//! description, which the first test checks against the contract table.
//!
//! Needs `cargo xtask fmu` first (`cargo xtask test` runs it).

#![allow(clippy::unwrap_used)] // tests fail loudly by design

use eigengyro_tests::{open, quiet, Raw};
use fmi_host::ffi::{Fmi2Status, FMI2_DISCARD, FMI2_OK};
use fmi_host::{Fmu, Instance};
use gyro::contract::{Causality, Kind, CONTRACT};
use model_description::model::{SimpleTypeKind, VariableKind};
use model_description::types::Causality as FmiCausality;

/// The value references of EigenGyro's first release, per access type: a contract with
/// every importer that stored them (later variables are appended).
const RELEASED_REAL: [&str; 40] = [
    "rate",
    "alpha_in",
    "alpha_out",
    "tuning_gain",
    "temperature",
    "drive_voltage",
    "rate_estimate",
    "quadrature_estimate",
    "i_drive",
    "i_sense",
    "i_drive_amplitude",
    "i_sense_inphase",
    "i_sense_quadrature",
    "drive_frequency",
    "frequency_split",
    "f0",
    "quality_factor",
    "split_ppm",
    "misalignment_deg",
    "q_mismatch_ppm",
    "cross_damping_ppm",
    "angular_gain",
    "effective_mass",
    "motional_resistance",
    "sense_coupling_ratio",
    "electrode_pair_angle_deg",
    "tcf_ppm_per_K",
    "pll_bandwidth_hz",
    "lpf_cutoff_hz",
    "sense_phase_deg",
    "alpha_resolution",
    "rtol",
    "sense_current_noise",
    "bias_instability",
    "nco_phase_noise",
    "noise_sample_rate",
    "applied_alpha_in",
    "applied_alpha_out",
    "applied_tuning_gain",
    "scale_factor",
];
const RELEASED_BOOLEAN: [&str; 5] = [
    "pll_locked",
    "start_locked",
    "auto_align",
    "noise",
    "brownian_noise",
];
const RELEASED_INTEGER: [&str; 2] = ["fidelity", "seed"];

#[test]
fn eigengyro_declares_the_contract_table() {
    let fmu = open("EigenGyro");
    let md = fmu.description();
    // The contract's first entries (up to tuning_gain_limit), the FMI layer's own (the work
    // budget of a step), then the contract's entries appended after it: no value
    // reference moves.
    let budget = CONTRACT
        .iter()
        .position(|e| e.name == "tuning_gain_limit")
        .unwrap()
        + 1;
    assert_eq!(md.model_variables[budget].name, "max_internal_steps");
    assert_eq!(md.model_variables.len(), CONTRACT.len() + 1);
    let contract_vars = md.model_variables[..budget]
        .iter()
        .chain(&md.model_variables[budget + 1..]);
    for (e, v) in CONTRACT.iter().zip(contract_vars) {
        assert_eq!(v.name, e.name, "the description's order is the table's");
        let causality = match e.causality {
            Causality::Input => FmiCausality::Input,
            Causality::Output => FmiCausality::Output,
            Causality::Parameter => FmiCausality::Parameter,
            Causality::CalculatedParameter => FmiCausality::CalculatedParameter,
        };
        assert_eq!(v.causality, causality, "{}", e.name);
        assert_eq!(v.description.as_deref(), Some(e.description), "{}", e.name);
        let range = e.range.map(|r| (r.min, r.max));
        match (&v.kind, e.kind) {
            (VariableKind::Real(r), Kind::Real) => {
                assert_eq!(r.min.zip(r.max), range, "{}", e.name);
                assert_eq!(r.min.is_some(), r.max.is_some(), "{}", e.name);
                assert_eq!(r.start, e.start, "{}", e.name);
                assert_eq!(r.unit.as_deref().unwrap_or(""), e.unit, "{}", e.name);
                assert_eq!(
                    r.display_unit.as_deref().unwrap_or(""),
                    e.display_unit,
                    "{}",
                    e.name
                );
            }
            (VariableKind::Integer(i), Kind::Integer) => {
                // The contract's range narrowed to an fmi2Integer's.
                let (lo, hi) = range.unwrap();
                let narrow = |x: f64| x.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32;
                assert_eq!((i.min, i.max), (Some(narrow(lo)), Some(narrow(hi))));
                assert_eq!(i.start.map(f64::from), e.start, "{}", e.name);
            }
            (VariableKind::Boolean(b), Kind::Boolean) => {
                assert_eq!(
                    b.start.map(|s| f64::from(u8::from(s))),
                    e.start,
                    "{}",
                    e.name
                );
            }
            (VariableKind::Enumeration(en), Kind::Enumeration(items)) => {
                assert_eq!((en.min, en.max), (None, None), "the items are the range");
                assert_eq!(en.start.map(|s| f64::from(s - 1)), e.start, "{}", e.name);
                let ty = md.simple_type(&en.declared_type).unwrap();
                let SimpleTypeKind::Enumeration(t) = &ty.kind else {
                    panic!("{}: {} is not an enumeration", e.name, ty.name)
                };
                let declared: Vec<(&str, i32)> =
                    t.items.iter().map(|i| (i.name.as_str(), i.value)).collect();
                let expected: Vec<(&str, i32)> =
                    items.items.iter().zip(1..).map(|(n, k)| (*n, k)).collect();
                assert_eq!(declared, expected, "{}", e.name);
            }
            (k, kind) => panic!("{}: declared {k:?}, table {kind:?}", e.name),
        }
    }
    for (names, ty) in [
        (&RELEASED_REAL[..], "Real"),
        (&RELEASED_BOOLEAN[..], "Boolean"),
        (&RELEASED_INTEGER[..], "Integer"),
    ] {
        for (vr, name) in (0..).zip(names) {
            let v = md.variable_by_name(name).unwrap();
            assert_eq!(v.value_reference, vr, "{ty} {name}");
        }
    }
}

/// One declared bound of a settable variable.
#[derive(Debug, Clone)]
struct Bound {
    name: String,
    vr: u32,
    input: bool,
    /// The bound and the nearest value outside it.
    value: Value,
    outside: Option<Value>,
    /// What the refusal's message must contain besides the name.
    range_text: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Value {
    Real(f64),
    Integer(i32),
}

/// `[min, max]` as the FMU's message writes a range (an absent bound is infinite).
fn range_text<T: std::fmt::Display>(min: Option<T>, max: Option<T>) -> String {
    let text = |x: Option<T>, inf: &str| x.map_or(inf.to_owned(), |x| x.to_string());
    format!("[{}, {}]", text(min, "-inf"), text(max, "inf"))
}

/// Every bound the description declares on an input or parameter.
fn declared_bounds(fmu: &Fmu) -> Vec<Bound> {
    let md = fmu.description();
    let mut out = Vec::new();
    for v in &md.model_variables {
        let input = match v.causality {
            FmiCausality::Input => true,
            FmiCausality::Parameter => false,
            _ => continue,
        };
        let mut push = |value, outside, range_text: String| {
            out.push(Bound {
                name: v.name.clone(),
                vr: v.value_reference,
                input,
                value,
                outside,
                range_text,
            });
        };
        match &v.kind {
            VariableKind::Real(r) => {
                let text = range_text(r.min, r.max);
                if let Some(lo) = r.min {
                    push(
                        Value::Real(lo),
                        Some(Value::Real(lo.next_down())),
                        text.clone(),
                    );
                }
                if let Some(hi) = r.max {
                    push(Value::Real(hi), Some(Value::Real(hi.next_up())), text);
                }
            }
            VariableKind::Integer(i) => {
                let text = range_text(i.min, i.max);
                if let Some(lo) = i.min {
                    let outside = lo.checked_sub(1).map(Value::Integer);
                    push(Value::Integer(lo), outside, text.clone());
                }
                if let Some(hi) = i.max {
                    let outside = hi.checked_add(1).map(Value::Integer);
                    push(Value::Integer(hi), outside, text);
                }
            }
            VariableKind::Enumeration(e) => {
                let ty = md.simple_type(&e.declared_type).unwrap();
                let SimpleTypeKind::Enumeration(t) = &ty.kind else {
                    panic!("{}: {} is not an enumeration", v.name, ty.name)
                };
                let lo = t.items.iter().map(|i| i.value).min().unwrap();
                let hi = t.items.iter().map(|i| i.value).max().unwrap();
                let text = format!("items: {} = {lo}", t.items[0].name);
                push(
                    Value::Integer(lo),
                    Some(Value::Integer(lo - 1)),
                    text.clone(),
                );
                push(Value::Integer(hi), Some(Value::Integer(hi + 1)), text);
            }
            VariableKind::Boolean(_) | VariableKind::String(_) => {}
        }
    }
    out
}

fn set(i: &Instance, vr: u32, x: Value) -> Fmi2Status {
    match x {
        Value::Real(x) => i.raw_set_reals(&[vr], &[x]),
        // SAFETY: the live component; one value reference and one value.
        Value::Integer(x) => unsafe { (i.functions().set_integer)(i.component_ptr(), &vr, 1, &x) },
    }
}

fn get(i: &Instance, vr: u32, like: Value) -> Value {
    match like {
        Value::Real(_) => {
            let (s, y) = i.raw_get_reals(&[vr]);
            assert_eq!(s, FMI2_OK);
            Value::Real(y[0])
        }
        Value::Integer(_) => {
            let mut y = 0;
            // SAFETY: the live component; one value reference and one output.
            let s = unsafe { (i.functions().get_integer)(i.component_ptr(), &vr, 1, &mut y) };
            assert_eq!(s, FMI2_OK);
            Value::Integer(y)
        }
    }
}

/// Check every declared bound of `identifier` at the C API: returns how many calls
/// were checked.
fn bounds_are_enforced(identifier: &str) -> usize {
    let fmu = open(identifier);
    let bounds = declared_bounds(&fmu);
    assert!(!bounds.is_empty());
    let mut checked = 0;
    for b in &bounds {
        let when: &[bool] = if b.input { &[false, true] } else { &[false] };
        for &initialized in when {
            let fresh = || {
                let i = fmu.instantiate(&b.name, quiet()).unwrap();
                if initialized {
                    i.raw_initialize();
                }
                i
            };
            let stage = if initialized { "after" } else { "before" };
            let i = fresh();
            assert_eq!(
                set(&i, b.vr, b.value),
                FMI2_OK,
                "{identifier} {} = {:?} {stage} initialization: {:?}",
                b.name,
                b.value,
                i.take_messages()
            );
            if !initialized {
                // fmi2Get* is not allowed before initialization mode.
                i.raw_enter_initialization();
            }
            assert_eq!(get(&i, b.vr, b.value), b.value, "{}", b.name);
            checked += 1;
            let Some(outside) = b.outside else { continue };
            let i = fresh();
            assert_eq!(
                set(&i, b.vr, outside),
                FMI2_DISCARD,
                "{identifier} {} = {outside:?} {stage} initialization",
                b.name
            );
            let messages = i.take_messages();
            let m = &messages.last().unwrap().message;
            assert!(
                m.contains(&format!("`{}`", b.name)) && m.contains(&b.range_text),
                "{identifier} {}: {m}",
                b.name
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn eigengyro_enforces_exactly_its_declared_ranges() {
    let checked = bounds_are_enforced("EigenGyro");
    // Every range-checked entry of the table has both bounds declared.
    let ranged = CONTRACT
        .iter()
        .filter(|e| e.is_settable() && !matches!(e.kind, Kind::Boolean))
        .count();
    assert!(
        checked >= 2 * ranged,
        "{checked} checks for {ranged} ranges"
    );
}

#[test]
fn vehicle_declares_a_range_on_every_settable_real_and_enforces_it() {
    let fmu = open("VehicleYaw");
    for v in &fmu.description().model_variables {
        if let (FmiCausality::Input | FmiCausality::Parameter, VariableKind::Real(r)) =
            (v.causality, &v.kind)
        {
            let (lo, hi) = (r.min.unwrap(), r.max.unwrap());
            assert!(lo < hi && r.start.is_some_and(|s| (lo..=hi).contains(&s)));
        }
    }
    assert!(bounds_are_enforced("VehicleYaw") > 0);
}
