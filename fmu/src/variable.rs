//! One entry of a model's variable table: name, typed accessors and every attribute the
//! model description needs.
//!
//! A model declares its variables once, as a `static` slice built with the `const`
//! builders below:
//!
//! ```
//! use fmu::{Variable, ModelError};
//! use fmu::types::Variability;
//!
//! struct Spring { k: f64, x: f64 }
//! fn set_k(m: &mut Spring, v: f64) -> Result<(), ModelError> { m.k = v; Ok(()) }
//!
//! type V = Variable<Spring>; // names the model type for the closures
//! static VARIABLES: &[V] = &[
//!     V::real("k", |m| m.k)
//!         .parameter(Variability::Fixed)
//!         .set_real(set_k)
//!         .start(100.0)
//!         .unit("N/m")
//!         .min(0.0)
//!         .description("spring rate"),
//!     V::real("x", |m| m.x).output().unit("m").description("elongation"),
//! ];
//! # let _ = VARIABLES;
//! ```
//!
//! Value references are not written by hand: the [`VariableTable`](crate::table::VariableTable)
//! numbers the variables of each access type (Real; Integer and Enumeration; Boolean;
//! String) in table order. A builder applied to the wrong kind (`unit` on a Boolean,
//! `set_real` on an Integer) panics, which in a `static` is a compile-time error.

use model_description::types::{Causality, Initial, Variability};

use crate::status::ModelError;

/// Setter of a variable: validates and stores the value, or says why not.
pub type Setter<M, T> = fn(&mut M, T) -> Result<(), ModelError>;

/// Getter of a String variable (the string borrows from the model).
pub type StrGetter<M> = for<'a> fn(&'a M) -> &'a str;

/// Setter of a String variable (the value is valid for the call only: copy it).
pub type StrSetter<M> = for<'a> fn(&mut M, &'a str) -> Result<(), ModelError>;

/// A variable of model `M`.
#[derive(Debug)]
pub struct Variable<M: 'static> {
    /// Unique name (a contract with users).
    pub name: &'static str,
    /// Human-readable description.
    pub description: Option<&'static str>,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Explicit `initial` (`None`: the standard's default for causality/variability).
    pub initial: Option<Initial>,
    /// Type, start, bounds and accessors.
    pub kind: Kind<M>,
    /// Knowns this unknown depends on (inputs and parameters, by name): the
    /// `ModelStructure` dependencies. `Outputs` keep the inputs of this list,
    /// `InitialUnknowns` all of it. Ignored for knowns.
    pub depends_on: &'static [&'static str],
}

/// The typed part of a [`Variable`].
#[derive(Debug)]
pub enum Kind<M: 'static> {
    /// `fmi2Real`.
    Real(RealVar<M>),
    /// `fmi2Integer`.
    Integer(IntegerVar<M>),
    /// `fmi2Boolean`.
    Boolean(BooleanVar<M>),
    /// `fmi2String`.
    String(StringVar<M>),
    /// An enumeration, accessed with the Integer functions.
    Enumeration(EnumerationVar<M>),
}

/// Attributes and accessors of a Real variable.
#[derive(Debug)]
pub struct RealVar<M: 'static> {
    /// Start value.
    pub start: Option<f64>,
    /// Lower bound (checked on set).
    pub min: Option<f64>,
    /// Upper bound (checked on set).
    pub max: Option<f64>,
    /// Nominal magnitude.
    pub nominal: Option<f64>,
    /// Unit name, declared in the model's unit definitions.
    pub unit: Option<&'static str>,
    /// Default display unit, one of the unit's display units.
    pub display_unit: Option<&'static str>,
    /// Getter.
    pub get: fn(&M) -> f64,
    /// Setter (inputs and parameters).
    pub set: Option<Setter<M, f64>>,
    /// Receives the first time derivative from `fmi2SetRealInputDerivatives` (inputs
    /// only); the layer calls it with `0.0` whenever the input is set again.
    pub set_derivative: Option<fn(&mut M, f64)>,
}

/// Attributes and accessors of an Integer variable.
#[derive(Debug)]
pub struct IntegerVar<M: 'static> {
    /// Start value.
    pub start: Option<i32>,
    /// Lower bound (checked on set).
    pub min: Option<i32>,
    /// Upper bound (checked on set).
    pub max: Option<i32>,
    /// Getter.
    pub get: fn(&M) -> i32,
    /// Setter.
    pub set: Option<Setter<M, i32>>,
}

/// Attributes and accessors of a Boolean variable.
#[derive(Debug)]
pub struct BooleanVar<M: 'static> {
    /// Start value.
    pub start: Option<bool>,
    /// Getter.
    pub get: fn(&M) -> bool,
    /// Setter.
    pub set: Option<Setter<M, bool>>,
}

/// Attributes and accessors of a String variable.
#[derive(Debug)]
pub struct StringVar<M: 'static> {
    /// Start value.
    pub start: Option<&'static str>,
    /// Getter.
    pub get: StrGetter<M>,
    /// Setter.
    pub set: Option<StrSetter<M>>,
}

/// Attributes and accessors of an Enumeration variable.
#[derive(Debug)]
pub struct EnumerationVar<M: 'static> {
    /// The declared type (its items are the allowed values).
    pub declared_type: &'static EnumType,
    /// Start value (an item value).
    pub start: Option<i32>,
    /// Getter (an item value).
    pub get: fn(&M) -> i32,
    /// Setter (receives only item values; the layer checks).
    pub set: Option<Setter<M, i32>>,
}

/// An enumeration type: `<SimpleType><Enumeration>` in the model description.
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    /// Type name (distinct from every variable name).
    pub name: &'static str,
    /// Description.
    pub description: Option<&'static str>,
    /// Items: `(name, value, description)`.
    pub items: &'static [EnumItem],
}

/// One item of an [`EnumType`].
#[derive(Debug, PartialEq, Eq)]
pub struct EnumItem {
    /// Item name.
    pub name: &'static str,
    /// Item value (what `fmi2GetInteger` returns).
    pub value: i32,
    /// Description.
    pub description: &'static str,
}

impl EnumType {
    /// Whether `value` is one of the item values.
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|i| i.value == value)
    }
}

/// The access-function family of a variable (`fmi2GetReal`, …); value references are
/// numbered per access type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Access {
    /// `fmi2GetReal`/`fmi2SetReal`.
    Real = 0,
    /// `fmi2GetInteger`/`fmi2SetInteger` (Integer and Enumeration).
    Integer = 1,
    /// `fmi2GetBoolean`/`fmi2SetBoolean`.
    Boolean = 2,
    /// `fmi2GetString`/`fmi2SetString`.
    String = 3,
}

impl Access {
    /// The C type name, for messages.
    pub const fn as_str(self) -> &'static str {
        match self {
            Access::Real => "Real",
            Access::Integer => "Integer",
            Access::Boolean => "Boolean",
            Access::String => "String",
        }
    }
}

impl std::fmt::Display for Access {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl<M> Kind<M> {
    /// The access family.
    pub const fn access(&self) -> Access {
        match self {
            Kind::Real(_) => Access::Real,
            Kind::Integer(_) | Kind::Enumeration(_) => Access::Integer,
            Kind::Boolean(_) => Access::Boolean,
            Kind::String(_) => Access::String,
        }
    }

    /// The type name as in the XML (`Real`, …, `Enumeration`).
    pub const fn type_name(&self) -> &'static str {
        match self {
            Kind::Real(_) => "Real",
            Kind::Integer(_) => "Integer",
            Kind::Boolean(_) => "Boolean",
            Kind::String(_) => "String",
            Kind::Enumeration(_) => "Enumeration",
        }
    }

    /// Whether a setter is present.
    pub const fn has_setter(&self) -> bool {
        match self {
            Kind::Real(r) => r.set.is_some(),
            Kind::Integer(i) => i.set.is_some(),
            Kind::Boolean(b) => b.set.is_some(),
            Kind::String(s) => s.set.is_some(),
            Kind::Enumeration(e) => e.set.is_some(),
        }
    }

    /// Whether a start value is present.
    pub const fn has_start(&self) -> bool {
        match self {
            Kind::Real(r) => r.start.is_some(),
            Kind::Integer(i) => i.start.is_some(),
            Kind::Boolean(b) => b.start.is_some(),
            Kind::String(s) => s.start.is_some(),
            Kind::Enumeration(e) => e.start.is_some(),
        }
    }
}

impl<M> Variable<M> {
    const fn with_kind(name: &'static str, kind: Kind<M>, variability: Variability) -> Self {
        Variable {
            name,
            description: None,
            causality: Causality::Local,
            variability,
            initial: None,
            kind,
            depends_on: &[],
        }
    }

    /// A Real variable (local, continuous until a causality builder says otherwise).
    pub const fn real(name: &'static str, get: fn(&M) -> f64) -> Self {
        Self::with_kind(
            name,
            Kind::Real(RealVar {
                start: None,
                min: None,
                max: None,
                nominal: None,
                unit: None,
                display_unit: None,
                get,
                set: None,
                set_derivative: None,
            }),
            Variability::Continuous,
        )
    }

    /// An Integer variable (local, discrete).
    pub const fn integer(name: &'static str, get: fn(&M) -> i32) -> Self {
        Self::with_kind(
            name,
            Kind::Integer(IntegerVar {
                start: None,
                min: None,
                max: None,
                get,
                set: None,
            }),
            Variability::Discrete,
        )
    }

    /// A Boolean variable (local, discrete).
    pub const fn boolean(name: &'static str, get: fn(&M) -> bool) -> Self {
        Self::with_kind(
            name,
            Kind::Boolean(BooleanVar {
                start: None,
                get,
                set: None,
            }),
            Variability::Discrete,
        )
    }

    /// A String variable (local, discrete).
    pub const fn string(name: &'static str, get: StrGetter<M>) -> Self {
        Self::with_kind(
            name,
            Kind::String(StringVar {
                start: None,
                get,
                set: None,
            }),
            Variability::Discrete,
        )
    }

    /// An Enumeration variable of type `ty` (local, discrete).
    pub const fn enumeration(
        name: &'static str,
        ty: &'static EnumType,
        get: fn(&M) -> i32,
    ) -> Self {
        Self::with_kind(
            name,
            Kind::Enumeration(EnumerationVar {
                declared_type: ty,
                start: None,
                get,
                set: None,
            }),
            Variability::Discrete,
        )
    }

    /// Causality input; Reals stay continuous, other types discrete.
    pub const fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self
    }

    /// Causality output.
    pub const fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self
    }

    /// Causality parameter with `Fixed` or `Tunable` variability.
    pub const fn parameter(mut self, variability: Variability) -> Self {
        self.causality = Causality::Parameter;
        self.variability = variability;
        self
    }

    /// Causality calculatedParameter (computed from parameters), fixed.
    pub const fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self.variability = Variability::Fixed;
        self
    }

    /// Override the variability.
    pub const fn variability(mut self, variability: Variability) -> Self {
        self.variability = variability;
        self
    }

    /// Explicit `initial`.
    pub const fn initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }

    /// Description.
    pub const fn description(mut self, text: &'static str) -> Self {
        self.description = Some(text);
        self
    }

    /// Structure dependencies (names of inputs and parameters).
    pub const fn depends_on(mut self, names: &'static [&'static str]) -> Self {
        self.depends_on = names;
        self
    }

    /// Setter of a Real variable.
    pub const fn set_real(mut self, set: Setter<M, f64>) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.set = Some(set),
            _ => panic!("set_real on a variable that is not Real"),
        }
        self
    }

    /// Setter of an Integer or Enumeration variable.
    pub const fn set_integer(mut self, set: Setter<M, i32>) -> Self {
        match &mut self.kind {
            Kind::Integer(i) => i.set = Some(set),
            Kind::Enumeration(e) => e.set = Some(set),
            _ => panic!("set_integer on a variable that is not Integer or Enumeration"),
        }
        self
    }

    /// Setter of a Boolean variable.
    pub const fn set_boolean(mut self, set: Setter<M, bool>) -> Self {
        match &mut self.kind {
            Kind::Boolean(b) => b.set = Some(set),
            _ => panic!("set_boolean on a variable that is not Boolean"),
        }
        self
    }

    /// Setter of a String variable.
    pub const fn set_string(mut self, set: StrSetter<M>) -> Self {
        match &mut self.kind {
            Kind::String(s) => s.set = Some(set),
            _ => panic!("set_string on a variable that is not String"),
        }
        self
    }

    /// Input-derivative hook of a Real input (enables `canInterpolateInputs`).
    pub const fn set_derivative(mut self, set: fn(&mut M, f64)) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.set_derivative = Some(set),
            _ => panic!("set_derivative on a variable that is not Real"),
        }
        self
    }

    /// Start value of a Real variable.
    pub const fn start(mut self, value: f64) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.start = Some(value),
            _ => panic!("start(f64) on a variable that is not Real"),
        }
        self
    }

    /// Start value of an Integer or Enumeration variable.
    pub const fn start_int(mut self, value: i32) -> Self {
        match &mut self.kind {
            Kind::Integer(i) => i.start = Some(value),
            Kind::Enumeration(e) => e.start = Some(value),
            _ => panic!("start_int on a variable that is not Integer or Enumeration"),
        }
        self
    }

    /// Start value of a Boolean variable.
    pub const fn start_bool(mut self, value: bool) -> Self {
        match &mut self.kind {
            Kind::Boolean(b) => b.start = Some(value),
            _ => panic!("start_bool on a variable that is not Boolean"),
        }
        self
    }

    /// Start value of a String variable.
    pub const fn start_str(mut self, value: &'static str) -> Self {
        match &mut self.kind {
            Kind::String(s) => s.start = Some(value),
            _ => panic!("start_str on a variable that is not String"),
        }
        self
    }

    /// Unit of a Real variable.
    pub const fn unit(mut self, unit: &'static str) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.unit = Some(unit),
            _ => panic!("unit on a variable that is not Real"),
        }
        self
    }

    /// Display unit of a Real variable.
    pub const fn display_unit(mut self, unit: &'static str) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.display_unit = Some(unit),
            _ => panic!("display_unit on a variable that is not Real"),
        }
        self
    }

    /// Lower bound of a Real variable.
    pub const fn min(mut self, value: f64) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.min = Some(value),
            _ => panic!("min(f64) on a variable that is not Real"),
        }
        self
    }

    /// Upper bound of a Real variable.
    pub const fn max(mut self, value: f64) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.max = Some(value),
            _ => panic!("max(f64) on a variable that is not Real"),
        }
        self
    }

    /// Nominal value of a Real variable.
    pub const fn nominal(mut self, value: f64) -> Self {
        match &mut self.kind {
            Kind::Real(r) => r.nominal = Some(value),
            _ => panic!("nominal on a variable that is not Real"),
        }
        self
    }

    /// Bounds of an Integer variable.
    pub const fn int_range(mut self, min: i32, max: i32) -> Self {
        match &mut self.kind {
            Kind::Integer(i) => {
                i.min = Some(min);
                i.max = Some(max);
            }
            _ => panic!("int_range on a variable that is not Integer"),
        }
        self
    }

    /// The work budget of one `fmi2DoStep` that every model of this project declares:
    /// the tunable Integer parameter `max_internal_steps`, at least 1, starting at
    /// `default`; `get` and `set` read and store it, `description` says what an internal
    /// step is and where a step that runs out of them stops (it returns `fmi2Discard`).
    pub const fn max_internal_steps(
        get: fn(&M) -> i32,
        set: Setter<M, i32>,
        default: i32,
        description: &'static str,
    ) -> Self {
        Self::integer("max_internal_steps", get)
            .parameter(Variability::Tunable)
            .set_integer(set)
            .int_range(1, i32::MAX)
            .start_int(default)
            .description(description)
    }

    /// Whether the variable is a known that the environment may set (input or
    /// independent parameter, not constant).
    pub fn is_settable_known(&self) -> bool {
        matches!(self.causality, Causality::Input | Causality::Parameter)
            && self.variability != Variability::Constant
    }
}
