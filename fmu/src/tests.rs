//! Tests of the safe layer with a probe model that has every variable type.

use model_description::FmiModelDescription;

use crate::types::{Causality, Variability};
use crate::*;

static MODE: EnumType = EnumType {
    name: "Mode",
    description: Some("probe mode"),
    items: &[
        EnumItem {
            name: "off",
            value: 1,
            description: "off",
        },
        EnumItem {
            name: "on",
            value: 2,
            description: "on",
        },
    ],
};

static UNITS: &[UnitDef] =
    &[UnitDef::si("m", [0, 1, 0, 0, 0, 0, 0, 0]).with_display(&[("mm", 1000.0, 0.0)])];

/// A probe model: `x' = u(t)`, `y = gain · x + offset`; `label = "fail"` makes steps
/// longer than 1 s fail (Discard).
macro_rules! probe_model {
    ($name:ident, $gain_start:expr, $id:literal) => {
        #[derive(Debug, Clone)]
        struct $name {
            gain: f64,
            offset: f64,
            count: i32,
            mode: i32,
            enabled: bool,
            label: String,
            u: f64,
            rate: f64,
            since: f64,
            t: f64,
            x: f64,
            steps: i32,
        }

        impl $name {
            fn u_at(&self, t: f64) -> f64 {
                self.u + self.rate * (t - self.since)
            }
        }

        impl FmuModel for $name {
            const STATE_VERSION: u32 = 7;

            fn info() -> &'static ModelInfo {
                static INFO: ModelInfo = ModelInfo {
                    model_name: $id,
                    model_identifier: $id,
                    description: "probe",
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
                    units: UNITS,
                    log_categories: &[LogCategoryDef {
                        name: "logEvents",
                        description: "events",
                    }],
                    documentation_html: "<p>probe</p>",
                    example_start_values: &[("gain", "2.0")],
                };
                &INFO
            }

            fn variables() -> &'static [Variable<Self>] {
                type V = Variable<$name>;
                static VARS: &[V] = &[
                    V::real("gain", |m| m.gain)
                        .parameter(Variability::Fixed)
                        .set_real(|m, v| {
                            m.gain = v;
                            Ok(())
                        })
                        .start($gain_start)
                        .min(0.0)
                        .max(100.0),
                    V::real("offset", |m| m.offset)
                        .parameter(Variability::Tunable)
                        .set_real(|m, v| {
                            if v == 13.0 {
                                return Err(ModelError::invalid("offset", v, "unlucky"));
                            }
                            m.offset = v;
                            Ok(())
                        })
                        .start(0.0)
                        .unit("m")
                        .display_unit("mm"),
                    V::integer("count", |m| m.count)
                        .parameter(Variability::Fixed)
                        .set_integer(|m, v| {
                            if v == 7 {
                                return Err(ModelError::invalid("count", v, "unlucky"));
                            }
                            m.count = v;
                            Ok(())
                        })
                        .start_int(3)
                        .int_range(0, 10),
                    V::enumeration("mode", &MODE, |m| m.mode)
                        .parameter(Variability::Fixed)
                        .set_integer(|m, v| {
                            m.mode = v;
                            Ok(())
                        })
                        .start_int(1),
                    V::boolean("enabled", |m| m.enabled)
                        .parameter(Variability::Fixed)
                        .set_boolean(|m, v| {
                            m.enabled = v;
                            Ok(())
                        })
                        .start_bool(true),
                    V::string("label", |m| &m.label)
                        .parameter(Variability::Fixed)
                        .set_string(|m, v| {
                            if v == "unlucky" {
                                return Err(ModelError::invalid("label", v, "unlucky"));
                            }
                            m.label = v.to_owned();
                            Ok(())
                        })
                        .start_str("probe"),
                    V::real("u", |m| m.u_at(m.t))
                        .input()
                        .set_real(|m, v| {
                            m.u = v;
                            m.since = m.t;
                            Ok(())
                        })
                        .set_derivative(|m, r| {
                            m.u = m.u_at(m.t);
                            m.since = m.t;
                            m.rate = r;
                        })
                        .start(0.0),
                    V::real("y", |m| m.gain * m.x + m.offset)
                        .output()
                        .unit("m")
                        .depends_on(&["gain", "offset"]),
                    V::integer("steps", |m| m.steps).output(),
                    V::boolean("positive", |m| m.x > 0.0).output(),
                    V::string("name", |m| &m.label).output(),
                    V::real("double_gain", |m| 2.0 * m.gain)
                        .calculated_parameter()
                        .depends_on(&["gain"]),
                ];
                VARS
            }

            fn enum_types() -> &'static [&'static EnumType] {
                static T: &[&EnumType] = &[&MODE];
                T
            }

            fn new() -> Self {
                $name {
                    gain: -1.0,
                    offset: -1.0,
                    count: -1,
                    mode: -1,
                    enabled: false,
                    label: String::new(),
                    u: -1.0,
                    rate: 0.0,
                    since: 0.0,
                    t: 0.0,
                    x: 0.0,
                    steps: 0,
                }
            }

            fn setup_experiment(
                &mut self,
                _tol: Option<f64>,
                start: f64,
                _stop: Option<f64>,
            ) -> Result<(), ModelError> {
                self.t = start;
                self.since = start;
                Ok(())
            }

            fn exit_initialization(&mut self, _log: &mut ModelLog<'_>) -> Result<(), ModelError> {
                Ok(())
            }

            fn do_step(
                &mut self,
                t: f64,
                h: f64,
                log: &mut ModelLog<'_>,
            ) -> Result<(), ModelError> {
                if self.label == "fail" && h > 1.0 {
                    return Err(ModelError::StepFailed {
                        t,
                        h,
                        reached: t,
                        reason: "step too long for the probe".into(),
                    });
                }
                // Exact integral of the linear input over [t, t + h].
                self.x += self.u_at(t) * h + 0.5 * self.rate * h * h;
                self.t = t + h;
                self.steps += 1;
                log.info("logEvents", || format!("step {} done", self.steps));
                Ok(())
            }

            fn save_state(&self, w: &mut StateWriter) {
                w.f64(self.gain);
                w.f64(self.offset);
                w.i32(self.count);
                w.i32(self.mode);
                w.bool(self.enabled);
                w.str(&self.label);
                w.f64(self.u);
                w.f64(self.rate);
                w.f64(self.since);
                w.f64(self.t);
                w.f64(self.x);
                w.i32(self.steps);
            }

            fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), ModelError> {
                *self = $name {
                    gain: r.f64()?,
                    offset: r.f64()?,
                    count: r.i32()?,
                    mode: r.i32()?,
                    enabled: r.bool()?,
                    label: r.str()?,
                    u: r.f64()?,
                    rate: r.f64()?,
                    since: r.f64()?,
                    t: r.f64()?,
                    x: r.f64()?,
                    steps: r.i32()?,
                };
                Ok(())
            }
        }
    };
}

probe_model!(Probe, 2.0, "Probe");
probe_model!(ProbeOtherStart, 2.5, "Probe");
probe_model!(ProbeOtherName, 2.0, "ProbeB");

fn guid<M: FmuModel>() -> String {
    VariableTable::<M>::build().unwrap().guid().to_owned()
}

fn probe() -> Instance<Probe> {
    Instance::new("p", 1, &guid::<Probe>(), None, false).unwrap()
}

fn running() -> Instance<Probe> {
    let mut p = probe();
    p.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p
}

// Value references: Reals gain 0, offset 1, u 2, y 3, double_gain 4; Integers count 0,
// mode 1, steps 2; Booleans enabled 0, positive 1; Strings label 0, name 1.
const VR_GAIN: u32 = 0;
const VR_OFFSET: u32 = 1;
const VR_U: u32 = 2;
const VR_Y: u32 = 3;

#[test]
fn value_references_are_numbered_per_access_type() {
    let t = VariableTable::<Probe>::build().unwrap();
    assert_eq!(
        t.lookup(Access::Real, VR_Y).map(|i| t.variables()[i].name),
        Some("y")
    );
    assert_eq!(
        t.lookup(Access::Integer, 1).map(|i| t.variables()[i].name),
        Some("mode")
    );
    assert_eq!(
        t.lookup(Access::Boolean, 1).map(|i| t.variables()[i].name),
        Some("positive")
    );
    assert_eq!(
        t.lookup(Access::String, 1).map(|i| t.variables()[i].name),
        Some("name")
    );
    assert_eq!(t.lookup(Access::Real, 5), None);
}

#[test]
fn description_validates_round_trips_and_lists_the_structure() {
    let xml = model_description_xml::<Probe>().unwrap();
    let md = FmiModelDescription::from_str(&xml).unwrap();
    md.validate().unwrap_or_else(|e| panic!("{e:#?}"));
    assert_eq!(
        FmiModelDescription::from_str(&md.to_xml_string().unwrap()).unwrap(),
        md
    );
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(
        cs.can_interpolate_inputs && cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state
    );
    assert!(
        cs.can_not_use_memory_management_functions && !cs.can_be_instantiated_only_once_per_process
    );
    assert_eq!(cs.max_output_derivative_order, 0);
    // y (index 8) depends on no input at a communication point, on gain and offset at
    // initialization; double_gain (12) is an initial unknown.
    assert_eq!(md.model_structure.outputs[0].index, 8);
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
    let iu: Vec<u32> = md
        .model_structure
        .initial_unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert_eq!(iu, vec![8, 9, 10, 11, 12]);
    assert_eq!(
        md.model_structure.initial_unknowns[0].dependencies,
        Some(vec![1, 2])
    );
    assert_eq!(md.log_categories.len(), LAYER_LOG_CATEGORIES.len() + 1);
    assert_eq!(md.guid, guid::<Probe>());
}

#[test]
fn guid_changes_with_any_table_change_and_differs_between_models() {
    let a = guid::<Probe>();
    assert_eq!(a, guid::<Probe>(), "deterministic");
    assert_ne!(a, guid::<ProbeOtherStart>(), "one start value changed");
    assert_ne!(a, guid::<ProbeOtherName>(), "another model identifier");
    assert_eq!(a.len(), 38);
    assert!(a.starts_with('{') && a.ends_with('}'));
}

#[test]
fn documentation_lists_every_variable_with_units() {
    let html = documentation_html::<Probe>().unwrap();
    for v in Probe::variables() {
        assert!(
            html.contains(&format!("<code>{}</code>", v.name)),
            "{}",
            v.name
        );
    }
    assert!(html.contains("<td>mm</td>") && html.contains("simulate_fmu"));
}

#[test]
fn instantiate_rejects_wrong_guid_type_and_empty_name() {
    let g = guid::<Probe>();
    assert!(matches!(
        Instance::<Probe>::new("p", 1, "{wrong}", None, false),
        Err(InstantiateError::WrongGuid { .. })
    ));
    assert!(matches!(
        Instance::<Probe>::new("p", 0, &g, None, false),
        Err(InstantiateError::WrongType(0))
    ));
    assert!(matches!(
        Instance::<Probe>::new("", 1, &g, None, false),
        Err(InstantiateError::EmptyName)
    ));
}

#[test]
fn start_values_are_applied_from_the_table() {
    let mut p = probe();
    p.enter_initialization_mode().unwrap();
    let mut r = [0.0; 3];
    p.get_real(&[VR_GAIN, VR_OFFSET, VR_U], &mut r).unwrap();
    assert_eq!(r, [2.0, 0.0, 0.0]);
    let mut i = [0; 2];
    p.get_integer(&[0, 1], &mut i).unwrap();
    assert_eq!(i, [3, 1]);
    let mut b = [false];
    p.get_boolean(&[0], &mut b).unwrap();
    assert!(b[0]);
    let mut s = Vec::new();
    p.get_string(&[0], &mut s).unwrap();
    assert_eq!(s, ["probe"]);
}

#[test]
fn resource_locations_are_decoded() {
    use std::path::PathBuf;
    let p = |s| instance::resource_path(s).unwrap();
    assert_eq!(p("file:///tmp/a%20b/res"), PathBuf::from("/tmp/a b/res"));
    assert_eq!(p("file:/tmp/x"), PathBuf::from("/tmp/x"));
    assert_eq!(p("file://localhost/tmp/x"), PathBuf::from("/tmp/x"));
    assert_eq!(
        instance::resource_path("http://example.invalid/x"),
        Err(ResourceLocationError::NotLocalFile)
    );
    assert_eq!(
        instance::resource_path("file:///bad%zz"),
        Err(ResourceLocationError::PercentEscape { byte: 4 })
    );
    assert_eq!(
        instance::resource_path("file:///%ff"),
        Err(ResourceLocationError::NotUtf8)
    );
    // A non-file location is a warning, not a failure.
    let mut inst =
        Instance::<Probe>::new("p", 1, &guid::<Probe>(), Some("http://x"), false).unwrap();
    assert_eq!(inst.take_messages()[0].status, Status::Warning);
}

/// Every function against every state: allowed iff the mask says so, and a call outside
/// the mask fails with NotAllowed and moves the instance to Error.
#[test]
fn calls_outside_their_state_mask_fail_and_move_to_error() {
    // Spot checks of the table against FMI 2.0 §4.2.4.
    assert!(Function::DoStep.allowed().contains(FmiState::StepComplete));
    assert!(!Function::DoStep
        .allowed()
        .contains(FmiState::InitializationMode));
    assert!(!Function::GetReal.allowed().contains(FmiState::Instantiated));
    assert!(Function::GetReal.allowed().contains(FmiState::Error));
    assert!(!Function::SetReal.allowed().contains(FmiState::Terminated));
    assert!(Function::Reset.allowed().contains(FmiState::Error));
    assert!(!Function::Reset.allowed().contains(FmiState::Fatal));
    assert!(Function::FreeInstance.allowed().contains(FmiState::Fatal));
    assert!(!Function::Terminate
        .allowed()
        .contains(FmiState::Instantiated));

    let mut p = probe();
    let e = p.do_step(0.0, 0.1).unwrap_err();
    assert!(matches!(
        e,
        FmiError::NotAllowed {
            state: FmiState::Instantiated,
            ..
        }
    ));
    assert_eq!(p.fail(e), Status::Error);
    assert_eq!(p.state(), FmiState::Error);
    // In Error: getters work (diagnostics), setters and steps do not, reset recovers.
    assert!(p.set_real(&[VR_U], &[1.0]).is_err());
    p.reset().unwrap();
    assert_eq!(p.state(), FmiState::Instantiated);

    let mut p = running();
    assert!(matches!(
        p.exit_initialization_mode(),
        Err(FmiError::NotAllowed {
            state: FmiState::StepComplete,
            ..
        })
    ));
    assert!(p.setup_experiment(None, 0.0, None).is_err());
    p.terminate().unwrap();
    assert!(p.do_step(0.0, 0.1).is_err());
    assert!(p.terminate().is_err());
    let mut y = [0.0];
    p.get_real(&[VR_Y], &mut y).unwrap();
}

#[test]
fn variability_and_causality_are_enforced_on_set() {
    let mut p = probe();
    p.set_real(&[VR_GAIN], &[3.0]).unwrap();
    p.enter_initialization_mode().unwrap();
    p.set_real(&[VR_GAIN], &[4.0]).unwrap();
    p.exit_initialization_mode().unwrap();
    // Fixed parameter after initialization.
    assert!(matches!(
        p.set_real(&[VR_GAIN], &[5.0]),
        Err(FmiError::NotSettable {
            name: "gain",
            variability: Variability::Fixed,
            ..
        })
    ));
    let mut p = running();
    // Tunable parameter and input are fine; outputs and calculated parameters never.
    p.set_real(&[VR_OFFSET, VR_U], &[1.0, 2.0]).unwrap();
    assert!(matches!(
        p.set_real(&[VR_Y], &[0.0]),
        Err(FmiError::NotSettable {
            causality: Causality::Output,
            ..
        })
    ));
    let mut p = running();
    assert!(matches!(
        p.set_real(&[4], &[0.0]),
        Err(FmiError::NotSettable {
            causality: Causality::CalculatedParameter,
            ..
        })
    ));
    let mut p = running();
    assert!(matches!(
        p.set_integer(&[2], &[1]),
        Err(FmiError::NotSettable { .. })
    ));
}

#[test]
fn bad_values_are_rejected_and_leave_every_value_unchanged() {
    let mut p = probe();
    p.enter_initialization_mode().unwrap();
    let before = |p: &mut Instance<Probe>| {
        let mut r = [0.0; 3];
        p.get_real(&[VR_GAIN, VR_OFFSET, VR_U], &mut r).unwrap();
        r
    };
    let r0 = before(&mut p);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            p.set_real(&[VR_U, VR_GAIN], &[1.0, bad]),
            Err(FmiError::NonFinite { name: "gain", .. })
        ));
        assert_eq!(before(&mut p), r0);
    }
    assert!(matches!(
        p.set_real(&[VR_GAIN], &[101.0]),
        Err(FmiError::OutOfRange { .. })
    ));
    // A setter that fails half-way: the values it had already applied are undone.
    assert!(matches!(
        p.set_real(&[VR_U, VR_OFFSET], &[5.0, 13.0]),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(before(&mut p), r0);
    // The same variable twice before the failing one: undone back to the value before the
    // call, not to the one the first of them set.
    assert!(matches!(
        p.set_real(
            &[VR_OFFSET, VR_U, VR_OFFSET, VR_OFFSET],
            &[1.0, 5.0, 2.0, 13.0]
        ),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(before(&mut p), r0);
    // The single-value path: a failing setter leaves the value as it was.
    assert!(matches!(
        p.set_real(&[VR_OFFSET], &[13.0]),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(before(&mut p), r0);
    // More values than fit the stack buffer: still all or none.
    let mut vrs = vec![VR_U; 40];
    let mut vals = vec![7.0; 40];
    vrs.push(VR_OFFSET);
    vals.push(13.0);
    assert!(matches!(
        p.set_real(&vrs, &vals),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(before(&mut p), r0);
    assert!(matches!(
        p.set_integer(&[0], &[11]),
        Err(FmiError::OutOfRange { .. })
    ));
    assert!(matches!(
        p.set_integer(&[1], &[3]),
        Err(FmiError::NotAnItem { value: 3, .. })
    ));
    assert!(matches!(
        p.get_real(&[99], &mut [0.0]),
        Err(FmiError::UnknownValueReference {
            vr: 99,
            access: Access::Real,
            ..
        })
    ));
    assert!(matches!(
        p.get_real(&[0, 1], &mut [0.0]),
        Err(FmiError::InvalidArgument { .. })
    ));
    p.set_string(&[0], &["renamed"]).unwrap();
    let mut s = Vec::new();
    p.get_string(&[0, 1], &mut s).unwrap();
    assert_eq!(s, ["renamed", "renamed"]);
    p.set_boolean(&[0], &[false]).unwrap();
    assert!(p.set_boolean(&[1], &[true]).is_err(), "output");
}

#[test]
fn integer_boolean_and_string_setters_are_all_or_none() {
    let mut p = probe();
    p.enter_initialization_mode().unwrap();
    let ints = |p: &mut Instance<Probe>| {
        let mut v = [0; 2];
        p.get_integer(&[0, 1], &mut v).unwrap();
        v
    };
    let i0 = ints(&mut p);
    // count (twice) and mode applied, then count's setter fails: all undone, count back to
    // the value before the call.
    assert!(matches!(
        p.set_integer(&[0, 1, 0, 0], &[4, 2, 5, 7]),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(ints(&mut p), i0);
    // A value the table refuses (out of range) is found before anything is applied.
    assert!(matches!(
        p.set_integer(&[1, 0], &[2, 11]),
        Err(FmiError::OutOfRange { .. })
    ));
    assert_eq!(ints(&mut p), i0);
    p.set_integer(&[0, 1], &[4, 2]).unwrap();
    assert_eq!(ints(&mut p), [4, 2]);
    // Strings: the owned copy of the old value is put back.
    let label = |p: &mut Instance<Probe>| {
        let mut s = Vec::new();
        p.get_string(&[0], &mut s).unwrap();
        s
    };
    let l0 = label(&mut p);
    assert!(matches!(
        p.set_string(&[0, 0], &["first", "unlucky"]),
        Err(FmiError::Model { .. })
    ));
    assert_eq!(label(&mut p), l0);
    // Booleans: a non-settable one later in the call leaves the earlier one unset.
    let mut b = [true];
    p.get_boolean(&[0], &mut b).unwrap();
    assert!(p.set_boolean(&[0, 1], &[!b[0], true]).is_err(), "output");
    let mut after = [false];
    p.get_boolean(&[0], &mut after).unwrap();
    assert_eq!(after, b);
}

#[test]
fn do_step_checks_continuity_and_step_size_and_tolerates_floating_sums() {
    let mut p = running();
    let mut t = 0.0;
    for _ in 0..10 {
        p.do_step(t, 0.1).unwrap();
        t += 0.1; // 0.1 summed ten times is not exactly 1.0
    }
    assert_ne!(t, 1.0);
    p.do_step(1.0, 0.3).unwrap(); // accepted within 1000 ulps
    assert!(matches!(
        p.do_step(1.3 + 1e-9, 0.1),
        Err(FmiError::Discontinuity { .. })
    ));
    // Each rejected step names its reason and leaves the clock where it was.
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let mut p = running();
        assert!(
            matches!(p.do_step(0.0, h), Err(FmiError::InvalidArgument { .. })),
            "h = {h}"
        );
        assert_eq!(p.time(), 0.0);
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = running();
        assert!(
            matches!(
                p.do_step(t, 0.1),
                Err(FmiError::NonFinite {
                    name: "currentCommunicationPoint",
                    ..
                })
            ),
            "t = {t}"
        );
        assert_eq!(p.time(), 0.0);
    }
    let mut p = running();
    assert!(
        matches!(p.do_step(0.0, 10.5), Err(FmiError::InvalidArgument { .. })),
        "beyond the stop time"
    );
    assert_eq!(p.time(), 0.0);
    // Up to the stop time exactly (within the same slack) is allowed.
    let mut p = running();
    p.do_step(0.0, 10.0).unwrap();
    assert_eq!(p.time(), 10.0);
}

#[test]
fn input_derivatives_interpolate_linearly_and_clear_on_set() {
    let mut p = running();
    p.set_real(&[VR_U], &[1.0]).unwrap();
    p.set_real_input_derivatives(&[VR_U], &[1], &[2.0]).unwrap();
    p.do_step(0.0, 0.5).unwrap();
    // x = ∫₀^0.5 (1 + 2 t) dt = 0.75, y = 2 x.
    let mut y = [0.0];
    p.get_real(&[VR_Y], &mut y).unwrap();
    assert!((y[0] - 1.5).abs() < 1e-15);
    // Setting the input again clears the derivative: held at 3.
    p.set_real(&[VR_U], &[3.0]).unwrap();
    p.do_step(0.5, 0.5).unwrap();
    p.get_real(&[VR_Y], &mut y).unwrap();
    assert!((y[0] - 2.0 * (0.75 + 1.5)).abs() < 1e-15);
    assert!(
        p.set_real_input_derivatives(&[VR_U], &[2], &[1.0]).is_err(),
        "order 2"
    );
    let mut p = running();
    assert!(
        p.set_real_input_derivatives(&[VR_GAIN], &[1], &[1.0])
            .is_err(),
        "not an input"
    );
    let mut p = running();
    assert!(p
        .set_real_input_derivatives(&[VR_U], &[1], &[f64::NAN])
        .is_err());
}

#[test]
fn unsupported_functions_fail_with_a_reason() {
    let mut p = running();
    assert!(matches!(p.cancel_step(), Err(FmiError::NotAllowed { .. })));
    let mut p = running();
    assert!(matches!(
        p.get_real_output_derivatives(),
        Err(FmiError::Unsupported { .. })
    ));
    let mut p = running();
    assert!(matches!(
        p.get_directional_derivative(),
        Err(FmiError::Unsupported { .. })
    ));
}

#[test]
fn status_queries_report_time_and_termination() {
    let mut p = running();
    p.do_step(0.0, 0.25).unwrap();
    assert_eq!(p.get_real_status(2).unwrap(), 0.25);
    assert!(!p.get_boolean_status(3).unwrap());
    assert_eq!(p.get_status(0).unwrap_err().status(), Status::Discard);
    assert_eq!(
        p.get_integer_status(0).unwrap_err().status(),
        Status::Discard
    );
    assert_eq!(p.get_real_status(7).unwrap_err().status(), Status::Error);
    p.terminate().unwrap();
    assert!(p.get_boolean_status(3).unwrap());
    // Reset clears the flag.
    p.reset().unwrap();
    p.setup_experiment(None, 0.0, None).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    assert!(!p.get_boolean_status(3).unwrap());
}

#[test]
fn discarded_step_moves_to_step_failed_with_the_reached_time() {
    let mut p = probe();
    p.set_string(&[0], &["fail"]).unwrap();
    p.setup_experiment(None, 0.0, None).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p.do_step(0.0, 0.5).unwrap();
    let e = p.do_step(0.5, 2.0).unwrap_err();
    assert_eq!(p.fail(e), Status::Discard);
    assert_eq!(p.state(), FmiState::StepFailed);
    assert_eq!(p.get_real_status(2).unwrap(), 0.5);
    p.terminate().unwrap();
}

/// A value a setter refuses mid-run is fmi2Discard: the state stays, the old value stays,
/// stepping goes on. A variable that cannot be set now is still fmi2Error.
#[test]
fn refused_values_are_discard_and_leave_the_instance_usable() {
    let mut p = running();
    for (vr, x) in [(VR_OFFSET, 13.0), (VR_U, f64::NAN), (VR_U, f64::INFINITY)] {
        let e = p.set_real(&[vr], &[x]).unwrap_err();
        assert_eq!(p.fail(e), Status::Discard, "{vr} = {x}");
        assert_eq!(p.state(), FmiState::StepComplete);
    }
    let mut r = [0.0];
    p.get_real(&[VR_OFFSET], &mut r).unwrap();
    assert_ne!(r[0], 13.0);
    p.do_step(0.0, 1.0).unwrap();
    let e = p.set_real(&[VR_GAIN], &[1.0]).unwrap_err();
    assert_eq!(
        p.fail(e),
        Status::Error,
        "a fixed parameter after initialization"
    );
    assert_eq!(p.state(), FmiState::Error);
}

/// A tolerance outside the model's range is clamped, a NaN one ignored, each with a
/// warning and no failure.
#[test]
fn unsupported_tolerances_are_clamped_with_a_warning() {
    for tol in [-1.0, 0.0, f64::NAN] {
        let mut p = probe();
        p.setup_experiment(Some(tol), 0.0, None).unwrap();
        assert!(p.has_warning(), "{tol}");
        assert!(p.take_messages()[0].text.contains("tolerance"), "{tol}");
    }
    let mut p = probe();
    p.setup_experiment(Some(1e-6), 0.0, None).unwrap();
    assert!(!p.has_warning());
}

#[test]
fn reset_restores_start_values_clock_and_logging() {
    let mut p = Instance::<Probe>::new("p", 1, &guid::<Probe>(), None, true).unwrap();
    p.set_debug_logging(false, &[]).unwrap();
    p.set_real(&[VR_GAIN], &[7.0]).unwrap();
    p.setup_experiment(None, 5.0, None).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p.do_step(5.0, 1.0).unwrap();
    p.terminate().unwrap();
    p.reset().unwrap();
    assert_eq!(p.state(), FmiState::Instantiated);
    assert_eq!(p.time(), 0.0);
    assert!(
        p.category_enabled("logCalls"),
        "logging as at instantiation"
    );
    p.enter_initialization_mode().unwrap();
    let mut r = [0.0; 2];
    p.get_real(&[VR_GAIN, VR_Y], &mut r).unwrap();
    assert_eq!(r, [2.0, 0.0]);
}

#[test]
fn debug_logging_categories_filter_messages_and_unknown_ones_fail() {
    let mut p = Instance::<Probe>::new("p", 1, &guid::<Probe>(), None, false).unwrap();
    p.setup_experiment(None, 0.0, None).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p.do_step(0.0, 0.1).unwrap();
    assert!(p.take_messages().is_empty(), "logging off");
    p.set_debug_logging(true, &["logEvents"]).unwrap();
    p.do_step(0.1, 0.1).unwrap();
    let m = p.take_messages();
    assert_eq!(m.len(), 1);
    assert_eq!(
        (m[0].category, m[0].text.as_str()),
        ("logEvents", "step 2 done")
    );
    p.set_debug_logging(true, &["logCalls"]).unwrap();
    p.do_step(0.2, 0.1).unwrap();
    let m = p.take_messages();
    assert!(m.iter().all(|m| m.category == "logCalls") && !m.is_empty());
    assert!(matches!(
        p.set_debug_logging(true, &["nope"]),
        Err(FmiError::InvalidArgument { .. })
    ));
}

#[test]
fn fmu_state_get_set_and_serialize_replay_bit_identically() {
    let mut p = running();
    p.set_real(&[VR_U], &[0.3]).unwrap();
    p.set_real_input_derivatives(&[VR_U], &[1], &[0.7]).unwrap();
    p.do_step(0.0, 0.4).unwrap();
    let snap = p.get_fmu_state().unwrap();
    let bytes = p
        .serialize_fmu_state(Function::SerializeFmuState, &snap)
        .unwrap();
    let run = |p: &mut Instance<Probe>| {
        let mut t = 0.4;
        for _ in 0..5 {
            p.do_step(t, 0.3).unwrap();
            t += 0.3;
        }
        let mut y = [0.0];
        p.get_real(&[VR_Y], &mut y).unwrap();
        y[0].to_bits()
    };
    let first = run(&mut p);
    p.set_fmu_state(&snap).unwrap();
    assert_eq!(run(&mut p), first);
    let mut q = probe();
    let restored = q.deserialize_fmu_state(&bytes).unwrap();
    q.set_fmu_state(&restored).unwrap();
    assert_eq!(q.state(), FmiState::StepComplete);
    assert_eq!(run(&mut q), first);
}

/// The end limit of a step: the largest finite number without a stop time, the stop time
/// and its slack with one (capped to the largest finite number), NaN for a NaN.
#[test]
fn the_end_limit_is_the_stop_time_and_its_slack() {
    use crate::instance::end_limit;
    assert_eq!(end_limit(None), f64::MAX);
    assert_eq!(end_limit(Some(10.0)), 10.0 + 1e3 * f64::EPSILON * 10.0);
    assert_eq!(end_limit(Some(0.5)), 0.5 + 1e3 * f64::EPSILON);
    assert_eq!(end_limit(Some(f64::MAX)), f64::MAX);
    assert!(end_limit(Some(f64::NAN)).is_nan());
}

/// The stop time (and the end limit the clock derives from it for the step's quick test)
/// goes with the clock: through `fmi2Reset`, `fmi2SetFMUstate` and a serialized state.
#[test]
fn the_stop_time_limits_steps_after_reset_restore_and_deserialization() {
    let beyond = |p: &mut Instance<Probe>, t: f64| {
        matches!(p.do_step(t, 10.5), Err(FmiError::InvalidArgument { .. }))
    };
    let mut p = running();
    p.do_step(0.0, 0.5).unwrap();
    let snap = p.get_fmu_state().unwrap();
    let bytes = p
        .serialize_fmu_state(Function::SerializeFmuState, &snap)
        .unwrap();
    assert!(beyond(&mut p, 0.5), "stop time 10");
    // Reset: no stop time, any step.
    p.reset().unwrap();
    p.setup_experiment(None, 0.0, None).unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    p.do_step(0.0, 0.5).unwrap();
    let free = p.get_fmu_state().unwrap();
    assert!(!beyond(&mut p, 0.5), "no stop time after the reset");
    // The saved state brings its stop time back, the other one takes it away again.
    p.set_fmu_state(&snap).unwrap();
    assert!(beyond(&mut p, 0.5), "stop time 10 restored");
    p.set_fmu_state(&free).unwrap();
    assert!(!beyond(&mut p, 0.5), "no stop time restored");
    // So does the serialized state.
    let mut q = probe();
    let restored = q.deserialize_fmu_state(&bytes).unwrap();
    q.set_fmu_state(&restored).unwrap();
    assert!(beyond(&mut q, 0.5), "stop time 10 deserialized");
    q.do_step(0.5, 9.5).unwrap();
    assert_eq!(q.time(), 10.0, "up to the stop time");
}

#[test]
fn corrupt_truncated_and_foreign_serialized_states_are_rejected() {
    let mut p = running();
    p.do_step(0.0, 0.4).unwrap();
    let snap = p.get_fmu_state().unwrap();
    let bytes = p
        .serialize_fmu_state(Function::SerializeFmuState, &snap)
        .unwrap();
    // Every single-byte change is caught (magic, versions, GUID, length or checksum).
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x5a;
        assert!(p.deserialize_fmu_state(&b).is_err(), "byte {i}");
    }
    for n in 0..bytes.len() {
        assert!(
            p.deserialize_fmu_state(&bytes[..n]).is_err(),
            "truncated to {n}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(p.deserialize_fmu_state(&longer).is_err());
    // The typed reason names what was wrong, with the values.
    let mut magic = bytes.clone();
    magic[0] ^= 1;
    assert!(matches!(
        p.deserialize_fmu_state(&magic),
        Err(FmiError::BadSerializedState(SerializedStateError::BadMagic))
    ));
    let mut version = bytes.clone();
    version[8] = 7;
    assert_eq!(
        p.deserialize_fmu_state(&version).err(),
        Some(FmiError::BadSerializedState(
            SerializedStateError::FormatVersion {
                found: 7,
                expected: 1
            }
        ))
    );
    let mut sum = bytes.clone();
    let last = sum.len() - 1;
    sum[last] ^= 1;
    assert!(matches!(
        p.deserialize_fmu_state(&sum),
        Err(FmiError::BadSerializedState(SerializedStateError::Checksum))
    ));
    // Another model's state (different GUID) is refused.
    let mut other =
        Instance::<ProbeOtherStart>::new("o", 1, &guid::<ProbeOtherStart>(), None, false).unwrap();
    other.setup_experiment(None, 0.0, None).unwrap();
    let osnap = other.get_fmu_state().unwrap();
    let obytes = other
        .serialize_fmu_state(Function::SerializeFmuState, &osnap)
        .unwrap();
    assert!(matches!(
        p.deserialize_fmu_state(&obytes),
        Err(FmiError::BadSerializedState(
            SerializedStateError::OtherModel { .. }
        ))
    ));
    assert_eq!(
        p.state(),
        FmiState::StepComplete,
        "the instance is untouched"
    );
}

#[test]
fn state_reader_checks_lengths_and_tags() {
    let mut w = StateWriter::default();
    w.f64(1.5);
    w.opt_f64(None);
    w.bool(true);
    w.str("ab");
    let mut r = StateReader::new(&w.buf);
    assert_eq!(r.f64().unwrap(), 1.5);
    assert_eq!(r.opt_f64().unwrap(), None);
    assert!(r.bool().unwrap());
    assert_eq!(r.str().unwrap(), "ab");
    assert_eq!(r.remaining(), 0);
    assert!(r.u8().is_err());
    assert!(StateReader::new(&[2]).bool().is_err());
    assert!(StateReader::new(&[9]).opt_f64().is_err());
}
