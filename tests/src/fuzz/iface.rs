//! What the fuzzer knows of an FMU: only its `modelDescription.xml` (through `fmi-host`),
//! reduced to what it draws arguments from and judges with: the variables by base type
//! with their causality, variability, initial, range and enumeration items, the log
//! categories, the GUID and the capability flags.

use std::ffi::CString;

use fmi_host::Fmu;
use model_description::types::{Causality, Initial, Variability};
use model_description::VariableKind;

use super::standard::{settable, Settable, St};

/// The base type of a variable, as the getters and setters see it (an enumeration is
/// read and written as an Integer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Base {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer` (Integer and Enumeration variables).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// One variable.
#[derive(Debug, Clone)]
pub struct Var {
    /// Name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type.
    pub base: Base,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Initial.
    pub initial: Option<Initial>,
    /// Declared range of a Real (`-inf`/`inf` when absent).
    pub real_range: (f64, f64),
    /// Declared range of an Integer (`i32::MIN`/`MAX` when absent).
    pub int_range: (i32, i32),
    /// The item values of an enumeration (empty for the others).
    pub items: Vec<i32>,
    /// Start value of a Real.
    pub start: Option<f64>,
    /// Start value of an Integer or Enumeration.
    pub int_start: Option<i32>,
}

impl Var {
    /// Whether it may be set in state `s` (the standard's rule, [`settable`]).
    pub fn settable(&self, s: St) -> Settable {
        settable(self.causality, self.variability, self.initial, s)
    }
}

/// What the fuzzer knows of one FMU.
#[derive(Debug)]
pub struct Iface {
    /// The model identifier.
    pub identifier: String,
    /// The GUID, as passed to `fmi2Instantiate`.
    pub guid: CString,
    /// The resource location, as passed to `fmi2Instantiate`.
    pub resources: CString,
    /// Every variable.
    pub vars: Vec<Var>,
    /// The declared log categories.
    pub categories: Vec<CString>,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    pub max_output_derivative_order: u32,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
}

impl Iface {
    /// Read from the FMU's model description.
    pub fn new(fmu: &Fmu) -> Result<Self, String> {
        let d = fmu.description();
        let cs = fmu.co_simulation();
        let text = |s: &str| CString::new(s).map_err(|e| format!("{s:?}: {e}"));
        let mut vars = Vec::new();
        for v in &d.model_variables {
            let int_start = match &v.kind {
                VariableKind::Integer(i) => i.start,
                VariableKind::Enumeration(e) => e.start,
                _ => None,
            };
            let (base, real_range, int_range, items, start) = match &v.kind {
                VariableKind::Real(r) => (
                    Base::Real,
                    (
                        r.min.unwrap_or(f64::NEG_INFINITY),
                        r.max.unwrap_or(f64::INFINITY),
                    ),
                    (i32::MIN, i32::MAX),
                    Vec::new(),
                    r.start,
                ),
                VariableKind::Integer(i) => (
                    Base::Integer,
                    (f64::NEG_INFINITY, f64::INFINITY),
                    (i.min.unwrap_or(i32::MIN), i.max.unwrap_or(i32::MAX)),
                    Vec::new(),
                    None,
                ),
                VariableKind::Enumeration(e) => (
                    Base::Integer,
                    (f64::NEG_INFINITY, f64::INFINITY),
                    (e.min.unwrap_or(i32::MIN), e.max.unwrap_or(i32::MAX)),
                    d.enumeration_type(v)
                        .map(|t| t.items.iter().map(|it| it.value).collect())
                        .unwrap_or_default(),
                    None,
                ),
                VariableKind::Boolean(_) => (
                    Base::Boolean,
                    (f64::NEG_INFINITY, f64::INFINITY),
                    (i32::MIN, i32::MAX),
                    Vec::new(),
                    None,
                ),
                VariableKind::String(_) => (
                    Base::String,
                    (f64::NEG_INFINITY, f64::INFINITY),
                    (i32::MIN, i32::MAX),
                    Vec::new(),
                    None,
                ),
            };
            vars.push(Var {
                name: v.name.clone(),
                vr: v.value_reference,
                base,
                causality: v.causality,
                variability: v.variability,
                initial: v.initial,
                real_range,
                int_range,
                items,
                start,
                int_start,
            });
        }
        Ok(Iface {
            identifier: cs.model_identifier.clone(),
            guid: text(&d.guid)?,
            resources: text(fmu.resource_uri())?,
            vars,
            categories: d
                .log_categories
                .iter()
                .map(|c| text(&c.name))
                .collect::<Result<_, _>>()?,
            can_interpolate_inputs: cs.can_interpolate_inputs,
            max_output_derivative_order: cs.max_output_derivative_order,
            provides_directional_derivative: cs.provides_directional_derivative,
        })
    }

    /// The variables of a base type.
    pub fn of(&self, base: Base) -> impl Iterator<Item = &Var> + '_ {
        self.vars.iter().filter(move |v| v.base == base)
    }

    /// Whether `vr` is a value reference of a variable of `base`.
    pub fn has(&self, base: Base, vr: u32) -> bool {
        self.of(base).any(|v| v.vr == vr)
    }
}
