//! Why an FMI call failed ([`FmiError`]) and why `fmi2Instantiate` returned NULL
//! ([`InstantiateError`]); each variant carries the values that explain it. The errors of
//! the hot paths (get, set, step) have constructors here that are out of line.

use model_description::types::{Causality, Variability};

use crate::state::{FmiState, Function};
use crate::status::{ModelError, Status};
use crate::table::TableError;
use crate::variable::Access;

/// Why an FMI call failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FmiError {
    /// The function may not be called in the current state.
    #[error("{function} is not allowed in state {state}")]
    NotAllowed {
        /// Function.
        function: &'static str,
        /// Current state.
        state: FmiState,
    },
    /// No variable of this access type has the value reference.
    #[error("{function}: unknown value reference {vr} of type {access}")]
    UnknownValueReference {
        /// Function.
        function: &'static str,
        /// The value reference.
        vr: u32,
        /// Access type.
        access: Access,
    },
    /// The variable cannot be set (in this state).
    #[error("{function}: `{name}` ({causality}, {variability}) cannot be set in state {state}")]
    NotSettable {
        /// Function.
        function: &'static str,
        /// Variable.
        name: &'static str,
        /// Causality.
        causality: Causality,
        /// Variability.
        variability: Variability,
        /// State.
        state: FmiState,
    },
    /// A non-finite Real was passed.
    #[error("{function}: `{name}` = {value} is not finite")]
    NonFinite {
        /// Function.
        function: &'static str,
        /// Variable (or argument).
        name: &'static str,
        /// Value.
        value: f64,
    },
    /// A Real variable that evaluates to a non-finite value: never returned with OK, and
    /// the call that would produce it (initialization, a step) is refused.
    #[error("{function}: `{name}` evaluates to {value} at t = {time}: the parameters, inputs or start time are outside the model's domain")]
    NonFiniteValue {
        /// Function.
        function: &'static str,
        /// Variable.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The instance time.
        time: f64,
    },
    /// A value outside the variable's declared range.
    #[error("{function}: `{name}` = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// Function.
        function: &'static str,
        /// Variable.
        name: &'static str,
        /// Value (formatted).
        value: String,
        /// Lower bound (formatted).
        min: String,
        /// Upper bound (formatted).
        max: String,
    },
    /// An Integer that is not an item of the variable's enumeration type.
    #[error("{function}: `{name}` = {value} is not an item of {declared_type} (items: {items})")]
    NotAnItem {
        /// Function.
        function: &'static str,
        /// Variable.
        name: &'static str,
        /// The value sent.
        value: i32,
        /// The enumeration type.
        declared_type: &'static str,
        /// Its items, `name = value`, comma-separated.
        items: String,
    },
    /// An invalid argument.
    #[error("{function}: {message}")]
    InvalidArgument {
        /// Function.
        function: &'static str,
        /// What is wrong.
        message: String,
    },
    /// `fmi2DoStep` at a time that is not the current one.
    #[error("fmi2DoStep: communication point {got} does not continue from the current time {expected} (difference {diff:e})")]
    Discontinuity {
        /// Current time.
        expected: f64,
        /// Requested communication point.
        got: f64,
        /// Difference.
        diff: f64,
    },
    /// A function this FMU does not provide.
    #[error("{function} is not supported: {reason}")]
    Unsupported {
        /// Function.
        function: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A status query that has no value for this kind.
    #[error("{function}: status kind {kind} is not available ({reason})")]
    StatusUnavailable {
        /// Function.
        function: &'static str,
        /// Kind.
        kind: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A bad serialized state.
    #[error("{function}: {0}", function = Function::DeSerializeFmuState.name())]
    BadSerializedState(SerializedStateError),
    /// The model failed.
    #[error("{function}: {error}")]
    Model {
        /// Function.
        function: &'static str,
        /// The model's error.
        error: ModelError,
    },
}

impl FmiError {
    /// The status the error is reported with.
    ///
    /// A value an `fmi2Set*` call refuses (not finite, outside its range, not an item,
    /// rejected by the model's setter) is `fmi2Discard` (FMI 2.0 §2.1.3 allows it for the
    /// setters of Co-Simulation): nothing of the call was applied and the instance stays in
    /// its state, so the master may go on with the old value or send another. A discarded
    /// step and a status the FMU cannot give are `fmi2Discard` as well; everything else
    /// (a call in the wrong state, an unknown value reference, a bad pointer, ...) is
    /// `fmi2Error`.
    pub fn status(&self) -> Status {
        match self {
            FmiError::Model { function, error } => match error {
                ModelError::InvalidValue { .. } if refuses_values(function) => Status::Discard,
                ModelError::InvalidValue { .. } => Status::Error,
                _ => error.status(),
            },
            FmiError::NonFinite { function, .. } if refuses_values(function) => Status::Discard,
            FmiError::OutOfRange { .. }
            | FmiError::NotAnItem { .. }
            | FmiError::StatusUnavailable { .. } => Status::Discard,
            _ => Status::Error,
        }
    }
}

/// Whether the function named `function` is an `fmi2Set*` of variable values (the calls
/// whose refused values are `fmi2Discard`, see [`FmiError::status`]).
fn refuses_values(function: &str) -> bool {
    [
        Function::SetReal,
        Function::SetInteger,
        Function::SetBoolean,
        Function::SetString,
    ]
    .iter()
    .any(|f| f.name() == function)
}

/// Why `fmi2DeSerializeFMUstate` refused a buffer (the checks of
/// [`snapshot`](crate::snapshot), in order).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SerializedStateError {
    /// The buffer does not start with the layer's magic.
    #[error("not an FMU state of this layer (bad magic)")]
    BadMagic,
    /// Another version of the container format.
    #[error("container format version {found}, expected {expected}")]
    FormatVersion {
        /// The buffer's version.
        found: u32,
        /// This layer's.
        expected: u32,
    },
    /// The GUID's length runs past the end of the buffer.
    #[error("GUID length {length} exceeds the buffer")]
    GuidLength {
        /// The length read.
        length: usize,
    },
    /// The state of another model (or another interface of this one).
    #[error("state of another model (GUID {found}), expected {expected}")]
    OtherModel {
        /// The buffer's GUID (lossily decoded).
        found: String,
        /// This FMU's.
        expected: String,
    },
    /// Another version of the model's own state.
    #[error("model state version {found}, expected {expected}")]
    ModelStateVersion {
        /// The buffer's version.
        found: u32,
        /// The model's.
        expected: u32,
    },
    /// The declared payload length is not what follows the header.
    #[error("payload length {declared} does not match the {present} bytes present")]
    PayloadLength {
        /// Declared in the header.
        declared: u64,
        /// Present after it.
        present: usize,
    },
    /// The checksum does not match the contents.
    #[error("checksum mismatch (corrupt buffer)")]
    Checksum,
    /// The saved instance state is not one a state can be restored to.
    #[error("invalid instance state {0}")]
    InstanceState(u8),
    /// Bytes left after the model read its state.
    #[error("{0} trailing bytes after the model state")]
    TrailingBytes(usize),
    /// A field holds a value that the calls producing it never would (a crafted or
    /// corrupt buffer whose checksum matches).
    #[error("saved `{field}` = {value} {rule}")]
    Field {
        /// The field: a variable name, or a part of the FMI clock (`time`, ...).
        field: &'static str,
        /// Its value (formatted).
        value: String,
        /// What it must satisfy.
        rule: String,
    },
    /// A read past the end, or the model rejected its saved state.
    #[error("{0}")]
    Corrupt(ModelError),
}

/// Why `fmi2Instantiate`'s resource location is not used (it is then ignored with a
/// warning: the models of this layer need no resources).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResourceLocationError {
    /// Not a `file:` URI of this machine.
    #[error("only local file: URIs are supported")]
    NotLocalFile,
    /// A `%` not followed by two hexadecimal digits.
    #[error("bad percent escape at byte {byte}")]
    PercentEscape {
        /// Its position in the path part of the URI.
        byte: usize,
    },
    /// The decoded path is not UTF-8.
    #[error("decoded path is not UTF-8")]
    NotUtf8,
}

/// Why `fmi2Instantiate` returned NULL.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstantiateError {
    /// Empty instance name.
    #[error("fmi2Instantiate: the instance name is empty")]
    EmptyName,
    /// Wrong GUID.
    #[error("fmi2Instantiate: GUID {got} does not match this FMU's {expected}")]
    WrongGuid {
        /// The FMU's GUID.
        expected: String,
        /// The importer's.
        got: String,
    },
    /// Model Exchange requested.
    #[error("fmi2Instantiate: fmuType {0} requested, this FMU supports Co-Simulation (fmi2CoSimulation = 1) only")]
    WrongType(i32),
    /// The table is broken (a bug in the model).
    #[error("fmi2Instantiate: the model's variable table is invalid: {0}")]
    Table(#[from] TableError),
    /// Applying a start value failed (a bug in the model).
    #[error("fmi2Instantiate: start value of `{name}` rejected: {error}")]
    Start {
        /// Variable.
        name: &'static str,
        /// Why.
        error: ModelError,
    },
}

// The errors of the hot paths (get, set, step) are built out of line, so that those paths
// stay small enough to inline and never touch an error's storage when the call succeeds.

#[cold]
#[inline(never)]
pub(crate) fn not_settable(
    f: Function,
    name: &'static str,
    causality: Causality,
    variability: Variability,
    state: FmiState,
) -> FmiError {
    FmiError::NotSettable {
        function: f.name(),
        name,
        causality,
        variability,
        state,
    }
}

#[cold]
#[inline(never)]
pub(crate) fn non_finite(f: Function, name: &'static str, value: f64) -> FmiError {
    FmiError::NonFinite {
        function: f.name(),
        name,
        value,
    }
}

#[cold]
#[inline(never)]
pub(crate) fn real_out_of_range(
    f: Function,
    name: &'static str,
    x: f64,
    min: Option<f64>,
    max: Option<f64>,
) -> FmiError {
    FmiError::OutOfRange {
        function: f.name(),
        name,
        value: x.to_string(),
        min: min.map_or("-inf".into(), |m| m.to_string()),
        max: max.map_or("inf".into(), |m| m.to_string()),
    }
}

#[cold]
#[inline(never)]
pub(crate) fn non_finite_value(f: Function, name: &'static str, value: f64, time: f64) -> FmiError {
    FmiError::NonFiniteValue {
        function: f.name(),
        name,
        value,
        time,
    }
}

#[cold]
#[inline(never)]
pub(crate) fn model_error(f: Function, error: ModelError) -> FmiError {
    FmiError::Model {
        function: f.name(),
        error,
    }
}

#[cold]
#[inline(never)]
pub(crate) fn length_mismatch(f: Function, nvr: usize, nvalues: usize) -> FmiError {
    FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{nvr} value references but {nvalues} values"),
    }
}

#[cold]
#[inline(never)]
pub(crate) fn not_allowed(f: Function, state: FmiState) -> FmiError {
    FmiError::NotAllowed {
        function: f.name(),
        state,
    }
}

#[cold]
#[inline(never)]
pub(crate) fn unknown_vr(f: Function, access: Access, vr: u32) -> FmiError {
    FmiError::UnknownValueReference {
        function: f.name(),
        vr,
        access,
    }
}
