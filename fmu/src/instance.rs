//! A safe FMI 2.0 Co-Simulation instance: the state machine, argument checks,
//! variability checks, input interpolation bookkeeping and FMU states, over any
//! [`FmuModel`]. The C ABI ([`crate::abi`]) is a thin shell around it.
//!
//! # State machine
//! States are those of FMI 2.0 §4.2.4 (plus `Fatal`). Every function has a mask of the
//! states it may be called in ([`Function::allowed`], Reference-FMUs style). A call
//! outside its mask, and every other failure that returns `fmi2Error`, moves the
//! instance to `Error`; from there only getters (diagnostics), FMU-state functions
//! (roll back), `fmi2Reset` and `fmi2FreeInstance` are allowed. `fmi2Discard` from
//! `fmi2DoStep` moves it to `StepFailed`. A panic caught at the ABI moves it to `Fatal`,
//! where only `fmi2FreeInstance` is allowed.
//!
//! # Setting variables
//! A value is accepted when the variable is an input or parameter (not constant) and
//! the state allows its variability: `Fixed` parameters only before
//! `fmi2ExitInitializationMode`, `Tunable` parameters and inputs also in
//! `StepComplete`. Reals must be finite and within `[min, max]`; enumerations must be
//! item values. A call either applies all its values or none: everything the table can
//! check is checked first, and a setter that still fails has the values before the
//! call restored.
//!
//! # Stepping
//! `fmi2DoStep(t, h)` requires `|t − t_last| ≤ 1000 ε max(1, |t_last|)` (tolerant of
//! floating sums of step sizes), `h > 0` and finite, and `t + h` not beyond a defined
//! stop time; the instance time becomes `t + h`.

use std::fmt;

use model_description::types::{Causality, Variability};

use crate::model::{FmuModel, LogMessage, ModelError, ModelLog, StateReader, StateWriter, Status};
use crate::table::{fnv1a_64, TableError, VariableTable};
use crate::variable::{Access, Kind, RealVar, Setter, StrGetter, StrSetter, Variable};

/// Up to this many values per set call are handled without allocation.
const SMALL_SET: usize = 16;

/// Slack of the `fmi2DoStep` time checks, relative to `max(1, |t|)`: 1000 ulps, tolerant
/// of floating sums of step sizes.
const STEP_SLACK: f64 = 1e3 * f64::EPSILON;

/// The states of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FmiState {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 1,
    /// Between enter and exit of initialization mode.
    InitializationMode = 2,
    /// Ready for `fmi2DoStep`.
    StepComplete = 3,
    /// During an asynchronous step (never entered: steps are synchronous).
    StepInProgress = 4,
    /// After `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 5,
    /// After `fmi2CancelStep` (never entered).
    StepCanceled = 6,
    /// After `fmi2Terminate`.
    Terminated = 7,
    /// After a call returned `fmi2Error`.
    Error = 8,
    /// After a call returned `fmi2Fatal`.
    Fatal = 9,
}

impl FmiState {
    const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    fn from_u8(b: u8) -> Option<Self> {
        use FmiState::*;
        Some(match b {
            1 => Instantiated,
            2 => InitializationMode,
            3 => StepComplete,
            4 => StepInProgress,
            5 => StepFailed,
            6 => StepCanceled,
            7 => Terminated,
            8 => Error,
            9 => Fatal,
            _ => return None,
        })
    }

    /// The standard's name.
    pub const fn as_str(self) -> &'static str {
        match self {
            FmiState::Instantiated => "instantiated",
            FmiState::InitializationMode => "initializationMode",
            FmiState::StepComplete => "stepComplete",
            FmiState::StepInProgress => "stepInProgress",
            FmiState::StepFailed => "stepFailed",
            FmiState::StepCanceled => "stepCanceled",
            FmiState::Terminated => "terminated",
            FmiState::Error => "error",
            FmiState::Fatal => "fatal",
        }
    }
}

impl fmt::Display for FmiState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A set of states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateMask(u16);

impl StateMask {
    const fn of(states: &[FmiState]) -> Self {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= states[i].bit();
            i += 1;
        }
        StateMask(m)
    }

    /// Whether `s` is in the set.
    #[inline]
    pub const fn contains(self, s: FmiState) -> bool {
        self.0 & s.bit() != 0
    }

    /// The states in which a variable may be set, by the rules of the module docs (the
    /// setter's own allowed states, [`Function::allowed`], are checked as well).
    pub const fn settable(causality: Causality, variability: Variability) -> Self {
        match (causality, variability) {
            (_, Variability::Constant) => StateMask(0),
            (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => {
                StateMask(u16::MAX)
            }
            (Causality::Parameter, Variability::Fixed) => {
                StateMask::of(&[FmiState::Instantiated, FmiState::InitializationMode])
            }
            _ => StateMask(0),
        }
    }
}

use FmiState as S;

const ANY_LIVE: StateMask = StateMask::of(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const NOT_IN_PROGRESS: StateMask = StateMask::of(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const GETTABLE: StateMask = StateMask::of(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const SETTABLE: StateMask =
    StateMask::of(&[S::Instantiated, S::InitializationMode, S::StepComplete]);
const STATUS: StateMask = StateMask::of(&[
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
]);

/// The FMI functions that take an instance (the allowed-state table is per function).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeSerializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    /// The C name.
    pub const fn name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFmuState => "fmi2GetFMUstate",
            SetFmuState => "fmi2SetFMUstate",
            FreeFmuState => "fmi2FreeFMUstate",
            SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            SerializeFmuState => "fmi2SerializeFMUstate",
            DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states in which the function may be called (FMI 2.0 §4.2.4).
    pub const fn allowed(self) -> StateMask {
        use Function::*;
        match self {
            SetDebugLogging => ANY_LIVE,
            FreeInstance => StateMask::of(&[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepInProgress,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
                S::Fatal,
            ]),
            SetupExperiment | EnterInitializationMode => StateMask::of(&[S::Instantiated]),
            ExitInitializationMode => StateMask::of(&[S::InitializationMode]),
            Terminate => StateMask::of(&[S::StepComplete, S::StepFailed]),
            Reset => NOT_IN_PROGRESS,
            GetReal | GetInteger | GetBoolean | GetString => GETTABLE,
            SetReal | SetInteger | SetBoolean | SetString => SETTABLE,
            GetFmuState
            | SetFmuState
            | FreeFmuState
            | SerializedFmuStateSize
            | SerializeFmuState
            | DeSerializeFmuState => NOT_IN_PROGRESS,
            GetDirectionalDerivative => GETTABLE,
            SetRealInputDerivatives => SETTABLE,
            GetRealOutputDerivatives => StateMask::of(&[
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            DoStep => StateMask::of(&[S::StepComplete]),
            CancelStep => StateMask::of(&[S::StepInProgress]),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS
            }
        }
    }
}

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    /// `fmi2DoStepStatus`.
    DoStepStatus,
    /// `fmi2PendingStatus`.
    PendingStatus,
    /// `fmi2LastSuccessfulTime`.
    LastSuccessfulTime,
    /// `fmi2Terminated`.
    Terminated,
}

impl StatusKind {
    /// From the C value (0..=3).
    pub fn from_c(k: i32) -> Option<Self> {
        Some(match k {
            0 => StatusKind::DoStepStatus,
            1 => StatusKind::PendingStatus,
            2 => StatusKind::LastSuccessfulTime,
            3 => StatusKind::Terminated,
            _ => return None,
        })
    }

    /// The C name.
    pub const fn as_str(self) -> &'static str {
        match self {
            StatusKind::DoStepStatus => "fmi2DoStepStatus",
            StatusKind::PendingStatus => "fmi2PendingStatus",
            StatusKind::LastSuccessfulTime => "fmi2LastSuccessfulTime",
            StatusKind::Terminated => "fmi2Terminated",
        }
    }
}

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
    BadSerializedState(String),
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
    pub fn status(&self) -> Status {
        match self {
            FmiError::Model { error, .. } => error.status(),
            FmiError::StatusUnavailable { .. } => Status::Discard,
            _ => Status::Error,
        }
    }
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

/// The FMI-level part of an instance's state, saved with every FMU state.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Clock {
    state: FmiState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    terminated: bool,
}

impl Clock {
    const fn new() -> Self {
        Clock {
            state: FmiState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            terminated: false,
        }
    }
}

/// A saved FMU state (`fmi2GetFMUstate`).
#[derive(Debug, Clone)]
pub struct Snapshot<M> {
    clock: Clock,
    model: M,
}

/// Which log categories are on.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Logging {
    on: bool,
    enabled: Vec<bool>,
}

/// A safe FMI 2.0 Co-Simulation instance of model `M`.
#[derive(Debug)]
pub struct Instance<M: FmuModel> {
    table: VariableTable<M>,
    /// Per variable (table order): the states in which it may be set.
    settable: Vec<StateMask>,
    name: String,
    model: M,
    clock: Clock,
    logging: Logging,
    initial_logging: Logging,
    resource_dir: Option<std::path::PathBuf>,
    messages: Vec<LogMessage>,
}

/// `fmi2Type`: `fmi2ModelExchange = 0`, `fmi2CoSimulation = 1`.
pub const FMI2_CO_SIMULATION: i32 = 1;

/// Magic of a serialized FMU state.
pub const STATE_MAGIC: [u8; 8] = *b"FMU2STAT";
/// Version of the serialized-state container format.
pub const STATE_FORMAT_VERSION: u32 = 1;

impl<M: FmuModel> Instance<M> {
    /// `fmi2Instantiate` after the pointer checks: check name, type and GUID, build the
    /// model and apply the start values.
    pub fn new(
        name: &str,
        fmu_type: i32,
        guid: &str,
        resource_location: Option<&str>,
        logging_on: bool,
    ) -> Result<Self, InstantiateError> {
        let table = VariableTable::<M>::build()?;
        if name.is_empty() {
            return Err(InstantiateError::EmptyName);
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return Err(InstantiateError::WrongType(fmu_type));
        }
        if guid != table.guid() {
            return Err(InstantiateError::WrongGuid {
                expected: table.guid().to_owned(),
                got: guid.to_owned(),
            });
        }
        let n = table.log_categories().len();
        let logging = Logging {
            on: logging_on,
            enabled: vec![logging_on; n],
        };
        let settable = table
            .variables()
            .iter()
            .map(|v| StateMask::settable(v.causality, v.variability))
            .collect();
        let mut inst = Instance {
            model: M::new(),
            table,
            settable,
            name: name.to_owned(),
            clock: Clock::new(),
            initial_logging: logging.clone(),
            logging,
            resource_dir: None,
            messages: Vec::new(),
        };
        inst.apply_starts()?;
        if let Some(loc) = resource_location {
            match resource_path(loc) {
                Ok(p) => inst.resource_dir = Some(p),
                Err(why) => inst.messages.push(LogMessage {
                    status: Status::Warning,
                    category: "logStatusWarning",
                    text: format!("fmi2Instantiate: resource location `{loc}` ignored: {why}"),
                }),
            }
        }
        inst.log_call(|| format!("fmi2Instantiate(instanceName = \"{name}\", GUID = {guid})"));
        Ok(inst)
    }

    fn apply_starts(&mut self) -> Result<(), InstantiateError> {
        for v in self.table.variables() {
            let m = &mut self.model;
            let r = match &v.kind {
                Kind::Real(r) => apply_start(m, r.set, r.start),
                Kind::Integer(i) => apply_start(m, i.set, i.start),
                Kind::Enumeration(e) => apply_start(m, e.set, e.start),
                Kind::Boolean(b) => apply_start(m, b.set, b.start),
                Kind::String(s) => apply_start(m, s.set.map(|f| f as Setter<M, &str>), s.start),
            };
            r.map_err(|error| InstantiateError::Start {
                name: v.name,
                error,
            })?;
        }
        Ok(())
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current state.
    pub fn state(&self) -> FmiState {
        self.clock.state
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.clock.time
    }

    /// The checked variable table.
    pub fn table(&self) -> &VariableTable<M> {
        &self.table
    }

    /// The model (read-only).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The resource directory from `fmi2Instantiate`, when it was a `file:` URI.
    pub fn resource_dir(&self) -> Option<&std::path::Path> {
        self.resource_dir.as_deref()
    }

    /// Whether messages are queued for the logger.
    #[inline]
    pub fn has_messages(&self) -> bool {
        !self.messages.is_empty()
    }

    /// Take the messages queued for the logger.
    pub fn take_messages(&mut self) -> Vec<LogMessage> {
        std::mem::take(&mut self.messages)
    }

    /// Whether debug messages of `category` are wanted.
    #[inline]
    pub fn category_enabled(&self, category: &str) -> bool {
        self.logging.on
            && self
                .table
                .category_index(category)
                .is_some_and(|i| self.logging.enabled[i])
    }

    /// Queue the `logCalls` message `text()` if that category is on. Inlined: with
    /// logging off (the usual production setting) this is one test of a flag.
    #[inline]
    fn log_call(&mut self, text: impl FnOnce() -> String) {
        if self.logging.on {
            self.log_call_slow(text);
        }
    }

    #[cold]
    #[inline(never)]
    fn log_call_slow(&mut self, text: impl FnOnce() -> String) {
        if self.category_enabled("logCalls") {
            self.messages.push(LogMessage {
                status: Status::Ok,
                category: "logCalls",
                text: text(),
            });
        }
    }

    /// Record a failure: queue its message, move to `Error` (or `StepFailed` for a
    /// discarded step), and return its status.
    #[cold]
    #[inline(never)]
    pub fn fail(&mut self, e: FmiError) -> Status {
        let status = e.status();
        let category = match status {
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Fatal => "logStatusFatal",
            _ => "logStatusError",
        };
        self.messages.push(LogMessage {
            status,
            category,
            text: e.to_string(),
        });
        if self.clock.state != FmiState::Fatal {
            match (status, &e) {
                (Status::Error, _) => self.clock.state = FmiState::Error,
                (Status::Discard, FmiError::Model { .. }) => {
                    self.clock.state = FmiState::StepFailed
                }
                _ => {}
            }
        }
        status
    }

    /// Move to `Fatal` with a message (used by the ABI after a caught panic).
    pub fn fatal(&mut self, message: String) {
        self.clock.state = FmiState::Fatal;
        self.messages.push(LogMessage {
            status: Status::Fatal,
            category: "logStatusFatal",
            text: message,
        });
    }

    /// Check that `f` may be called now.
    #[inline]
    pub fn guard(&self, f: Function) -> Result<(), FmiError> {
        if f.allowed().contains(self.clock.state) {
            Ok(())
        } else {
            Err(not_allowed(f, self.clock.state))
        }
    }

    #[inline]
    fn model_log_call<R>(&mut self, call: impl FnOnce(&mut M, &mut ModelLog<'_>) -> R) -> R {
        let logging = &self.logging;
        let table = &self.table;
        let enabled =
            |c: &str| logging.on && table.category_index(c).is_some_and(|i| logging.enabled[i]);
        let mut log = ModelLog {
            enabled: &enabled,
            messages: &mut self.messages,
        };
        call(&mut self.model, &mut log)
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), FmiError> {
        self.guard(Function::SetDebugLogging)?;
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match self.table.category_index(c) {
                Some(i) => idx.push(i),
                None => {
                    return Err(FmiError::InvalidArgument {
                        function: Function::SetDebugLogging.name(),
                        message: format!(
                            "unknown log category `{c}` (declared: {})",
                            self.table
                                .log_categories()
                                .iter()
                                .map(|c| c.name)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
                }
            }
        }
        if idx.is_empty() {
            self.logging.enabled.iter_mut().for_each(|e| *e = on);
        } else if on {
            self.logging.enabled.iter_mut().for_each(|e| *e = false);
            for i in idx {
                self.logging.enabled[i] = true;
            }
        } else {
            for i in idx {
                self.logging.enabled[i] = false;
            }
        }
        self.logging.on = self.logging.enabled.iter().any(|&e| e);
        self.log_call(|| {
            format!("fmi2SetDebugLogging(loggingOn = {on}, categories = {categories:?})")
        });
        Ok(())
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmiError> {
        let f = Function::SetupExperiment;
        self.guard(f)?;
        self.log_call(|| format!("fmi2SetupExperiment(tolerance = {tolerance:?}, startTime = {start_time}, stopTime = {stop_time:?})"));
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!("tolerance {tol} must be finite and > 0"),
                });
            }
        }
        if !start_time.is_finite() {
            return Err(FmiError::NonFinite {
                function: f.name(),
                name: "startTime",
                value: start_time,
            });
        }
        if let Some(stop) = stop_time {
            if !stop.is_finite() || stop < start_time {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!(
                        "stopTime {stop} must be finite and >= startTime {start_time}"
                    ),
                });
            }
        }
        self.model
            .setup_experiment(tolerance, start_time, stop_time)
            .map_err(|error| FmiError::Model {
                function: f.name(),
                error,
            })?;
        self.clock.start_time = start_time;
        self.clock.time = start_time;
        self.clock.last_successful_time = start_time;
        self.clock.stop_time = stop_time;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        let f = Function::EnterInitializationMode;
        self.guard(f)?;
        self.log_call(|| "fmi2EnterInitializationMode()".into());
        let t0 = self.clock.start_time;
        self.model_log_call(|m, log| m.enter_initialization(t0, log))
            .map_err(|error| FmiError::Model {
                function: f.name(),
                error,
            })?;
        self.clock.state = FmiState::InitializationMode;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        let f = Function::ExitInitializationMode;
        self.guard(f)?;
        self.log_call(|| "fmi2ExitInitializationMode()".into());
        self.model_log_call(|m, log| m.exit_initialization(log))
            .map_err(|error| FmiError::Model {
                function: f.name(),
                error,
            })?;
        self.clock.state = FmiState::StepComplete;
        self.clock.last_successful_time = self.clock.time;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        let f = Function::Terminate;
        self.guard(f)?;
        self.log_call(|| "fmi2Terminate()".into());
        self.model.terminate().map_err(|error| FmiError::Model {
            function: f.name(),
            error,
        })?;
        self.clock.state = FmiState::Terminated;
        self.clock.terminated = true;
        Ok(())
    }

    /// `fmi2Reset`: every value back to its start, the clock and the terminated flag
    /// cleared, logging as at instantiation.
    pub fn reset(&mut self) -> Result<(), FmiError> {
        self.guard(Function::Reset)?;
        self.model.reset();
        self.apply_starts().map_err(|e| FmiError::Model {
            function: Function::Reset.name(),
            error: ModelError::Other(e.to_string()),
        })?;
        self.clock = Clock::new();
        self.logging = self.initial_logging.clone();
        self.log_call(|| "fmi2Reset()".into());
        Ok(())
    }

    #[inline]
    fn lookup(&self, f: Function, access: Access, vr: u32) -> Result<usize, FmiError> {
        match self.table.lookup(access, vr) {
            Some(i) => Ok(i),
            None => Err(unknown_vr(f, access, vr)),
        }
    }

    /// The shape of `fmi2GetReal`/`Integer`/`Boolean`: the state check, the lengths, then
    /// each value reference looked up among the variables of `access` and read by `read`
    /// (`None` for a kind `access` never finds).
    #[inline(always)]
    fn get_values<T>(
        &mut self,
        f: Function,
        access: Access,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Kind<M>, &M) -> Option<T>,
    ) -> Result<(), FmiError> {
        self.guard(f)?;
        check_len(f, vrs.len(), out.len())?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = self.lookup(f, access, *vr)?;
            if let Some(x) = read(&self.table.variables()[i].kind, &self.model) {
                *o = x;
            }
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        self.get_values(Function::GetReal, Access::Real, vrs, out, |k, m| match k {
            Kind::Real(r) => Some((r.get)(m)),
            _ => None,
        })
    }

    /// `fmi2GetInteger` (Integer and Enumeration variables).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        self.get_values(
            Function::GetInteger,
            Access::Integer,
            vrs,
            out,
            |k, m| match k {
                Kind::Integer(v) => Some((v.get)(m)),
                Kind::Enumeration(v) => Some((v.get)(m)),
                _ => None,
            },
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), FmiError> {
        self.get_values(
            Function::GetBoolean,
            Access::Boolean,
            vrs,
            out,
            |k, m| match k {
                Kind::Boolean(v) => Some((v.get)(m)),
                _ => None,
            },
        )
    }

    /// `fmi2GetString`: the strings are appended to `out`.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut Vec<String>) -> Result<(), FmiError> {
        let f = Function::GetString;
        self.guard(f)?;
        let mut vals = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let i = self.lookup(f, Access::String, *vr)?;
            if let Kind::String(v) = &self.table.variables()[i].kind {
                vals.push((v.get)(&self.model).to_owned());
            }
        }
        out.extend(vals);
        Ok(())
    }

    /// Whether variable `i` may be set in the current state (one bit test of the mask
    /// computed at instantiation).
    #[inline]
    fn check_settable(&self, f: Function, i: usize) -> Result<&'static Variable<M>, FmiError> {
        let v = &self.table.variables()[i];
        if self.settable[i].contains(self.clock.state) {
            Ok(v)
        } else {
            Err(not_settable(
                f,
                v.name,
                v.causality,
                v.variability,
                self.clock.state,
            ))
        }
    }

    /// Everything the table can check about `x` for the Real variable `vr`: settable now,
    /// finite, within `[min, max]`. The variable's Real part, or `None` for a variable that
    /// is not a Real (none is: `vr` was looked up among the Reals).
    #[inline(always)]
    fn check_real(
        &self,
        f: Function,
        vr: u32,
        x: f64,
    ) -> Result<Option<&'static RealVar<M>>, FmiError> {
        let i = self.lookup(f, Access::Real, vr)?;
        let v = self.check_settable(f, i)?;
        let Kind::Real(r) = &v.kind else {
            return Ok(None);
        };
        if !x.is_finite() {
            return Err(non_finite(f, v.name, x));
        }
        if r.min.is_some_and(|lo| x < lo) || r.max.is_some_and(|hi| x > hi) {
            return Err(real_out_of_range(f, v.name, x, r.min, r.max));
        }
        Ok(Some(r))
    }

    /// `fmi2SetReal`: all values or none (see the module docs).
    ///
    /// Two passes: the first checks every value (nothing is stored: a lookup is an index
    /// into a table), the second applies them, keeping the value each setter replaces so
    /// that a failing setter can have the earlier ones restored. A single value (the usual
    /// call) has nothing earlier to restore and needs no buffer at all.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        let f = Function::SetReal;
        self.guard(f)?;
        check_len(f, vrs.len(), values.len())?;
        if let ([vr], [x]) = (vrs, values) {
            if let Some(r) = self.check_real(f, *vr, *x)? {
                if let Some(set) = r.set {
                    set(&mut self.model, *x).map_err(|error| model_error(f, error))?;
                    if let Some(d) = r.set_derivative {
                        d(&mut self.model, 0.0);
                    }
                }
            }
            return Ok(());
        }
        let vars = self.table.variables();
        for (&vr, &x) in vrs.iter().zip(values) {
            self.check_real(f, vr, x)?;
        }
        // Old values on the stack for the usual few values, no allocation.
        let mut old_stack = [0.0f64; SMALL_SET];
        let mut old_heap = Vec::new();
        let old: &mut [f64] = if vrs.len() <= SMALL_SET {
            &mut old_stack[..vrs.len()]
        } else {
            old_heap.resize(vrs.len(), 0.0);
            &mut old_heap[..]
        };
        for (k, (&vr, &x)) in vrs.iter().zip(values).enumerate() {
            // Found: the first pass checked every value reference.
            let Some(i) = self.table.lookup(Access::Real, vr) else {
                continue;
            };
            let Kind::Real(r) = &vars[i].kind else {
                continue;
            };
            let Some(set) = r.set else { continue };
            old[k] = (r.get)(&self.model);
            if let Err(error) = set(&mut self.model, x) {
                for j in (0..k).rev() {
                    let Some(i) = self.table.lookup(Access::Real, vrs[j]) else {
                        continue;
                    };
                    if let Kind::Real(rj) = &vars[i].kind {
                        if let Some(sj) = rj.set {
                            // Restoring a value the setter accepted before cannot fail.
                            let _ = sj(&mut self.model, old[j]);
                        }
                    }
                }
                return Err(model_error(f, error));
            }
            if let Some(d) = r.set_derivative {
                d(&mut self.model, 0.0);
            }
        }
        Ok(())
    }

    /// The shape of `fmi2SetInteger`/`Boolean`/`String`, all values or none (see the
    /// module docs): the state check, the lengths; then every value reference looked up
    /// among the variables of `access` and checked settable, and `pick` checks the value
    /// against the variable and gives its setter and getter (`None`: nothing to set); only
    /// when every value has passed are they applied, in order, each replaced value saved
    /// so that a failing setter has the earlier ones restored, latest first.
    fn set_values<X: Assign<M>>(
        &mut self,
        f: Function,
        access: Access,
        vrs: &[u32],
        values: &[X],
        pick: impl Fn(&'static Variable<M>, X) -> Result<Option<(X::Set, X::Get)>, FmiError>,
    ) -> Result<(), FmiError> {
        self.guard(f)?;
        check_len(f, vrs.len(), values.len())?;
        let mut plan = Vec::with_capacity(vrs.len());
        for (vr, &x) in vrs.iter().zip(values) {
            let i = self.lookup(f, access, *vr)?;
            let v = self.check_settable(f, i)?;
            if let Some((set, get)) = pick(v, x)? {
                plan.push((set, get, x));
            }
        }
        let old: Vec<X::Old> = plan
            .iter()
            .map(|&(_, get, _)| X::save(&self.model, get))
            .collect();
        for (k, &(set, _, x)) in plan.iter().enumerate() {
            if let Err(error) = X::apply(&mut self.model, set, x) {
                for (&(set, _, _), old) in plan[..k].iter().zip(&old).rev() {
                    // Restoring a value the setter accepted before cannot fail.
                    let _ = X::restore(&mut self.model, set, old);
                }
                return Err(FmiError::Model {
                    function: f.name(),
                    error,
                });
            }
        }
        Ok(())
    }

    /// `fmi2SetInteger` (Integer and Enumeration variables).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        let f = Function::SetInteger;
        self.set_values(f, Access::Integer, vrs, values, |v, x| match &v.kind {
            Kind::Integer(iv) => {
                if iv.min.is_some_and(|lo| x < lo) || iv.max.is_some_and(|hi| x > hi) {
                    return Err(FmiError::OutOfRange {
                        function: f.name(),
                        name: v.name,
                        value: x.to_string(),
                        min: iv.min.map_or("-inf".into(), |m| m.to_string()),
                        max: iv.max.map_or("inf".into(), |m| m.to_string()),
                    });
                }
                Ok(iv.set.map(|set| (set, iv.get)))
            }
            Kind::Enumeration(e) => {
                if !e.declared_type.contains(x) {
                    return Err(FmiError::InvalidArgument {
                        function: f.name(),
                        message: format!(
                            "`{}` = {x} is not an item of {} (items: {})",
                            v.name,
                            e.declared_type.name,
                            e.declared_type
                                .items
                                .iter()
                                .map(|it| format!("{} = {}", it.name, it.value))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    });
                }
                Ok(e.set.map(|set| (set, e.get)))
            }
            _ => Ok(None),
        })
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        self.set_values(
            Function::SetBoolean,
            Access::Boolean,
            vrs,
            values,
            |v, _| {
                Ok(match &v.kind {
                    Kind::Boolean(b) => b.set.map(|set| (set, b.get)),
                    _ => None,
                })
            },
        )
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        self.set_values(Function::SetString, Access::String, vrs, values, |v, _| {
            Ok(match &v.kind {
                Kind::String(s) => s.set.map(|set| (set, s.get)),
                _ => None,
            })
        })
    }

    /// `fmi2SetRealInputDerivatives`: first derivatives of Real inputs that have a
    /// derivative hook; any other order is an error.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), FmiError> {
        let f = Function::SetRealInputDerivatives;
        self.guard(f)?;
        check_len(f, vrs.len(), orders.len())?;
        check_len(f, vrs.len(), values.len())?;
        let vars = self.table.variables();
        let mut plan = Vec::with_capacity(vrs.len());
        for ((vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let i = self.lookup(f, Access::Real, *vr)?;
            let v = &vars[i];
            let hook = match &v.kind {
                Kind::Real(r) if v.causality == Causality::Input => r.set_derivative,
                _ => None,
            };
            let Some(hook) = hook else {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!("`{}` is not a Real input that accepts derivatives", v.name),
                });
            };
            if order != 1 {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!(
                        "derivative order {order} of `{}`: only first derivatives are supported (order 1)",
                        v.name
                    ),
                });
            }
            if !x.is_finite() {
                return Err(FmiError::NonFinite {
                    function: f.name(),
                    name: v.name,
                    value: x,
                });
            }
            plan.push((hook, x));
        }
        for (hook, x) in plan {
            hook(&mut self.model, x);
        }
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder = 0`).
    pub fn get_real_output_derivatives(&mut self) -> Result<(), FmiError> {
        let f = Function::GetRealOutputDerivatives;
        self.guard(f)?;
        Err(FmiError::Unsupported {
            function: f.name(),
            reason: "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
        })
    }

    /// `fmi2GetDirectionalDerivative`: not provided.
    pub fn get_directional_derivative(&mut self) -> Result<(), FmiError> {
        let f = Function::GetDirectionalDerivative;
        self.guard(f)?;
        Err(FmiError::Unsupported {
            function: f.name(),
            reason:
                "directional derivatives are not provided (providesDirectionalDerivative = false)",
        })
    }

    /// `fmi2CancelStep`: steps are synchronous, so there is never one to cancel.
    pub fn cancel_step(&mut self) -> Result<(), FmiError> {
        let f = Function::CancelStep;
        self.guard(f)?;
        Err(FmiError::Unsupported {
            function: f.name(),
            reason: "fmi2DoStep is synchronous (canRunAsynchronuously = false)",
        })
    }

    /// `fmi2DoStep`.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        let f = Function::DoStep;
        self.guard(f)?;
        self.log_call(|| {
            format!("fmi2DoStep(currentCommunicationPoint = {t}, communicationStepSize = {h})")
        });
        // The conditions of `step_arguments` in one expression; only a rejected step pays
        // for finding out which one failed.
        let now = self.clock.time;
        let end = t + h;
        let accepted = t.is_finite()
            && h.is_finite()
            && h > 0.0
            && (t - now).abs() <= STEP_SLACK * now.abs().max(1.0)
            && self
                .clock
                .stop_time
                .is_none_or(|stop| end <= stop + STEP_SLACK * stop.abs().max(1.0));
        if !accepted {
            self.step_arguments(t, h)?;
        }
        match self.model_log_call(|m, log| m.do_step(t, h, log)) {
            Ok(()) => {
                self.clock.time = end;
                self.clock.last_successful_time = end;
                Ok(())
            }
            Err(error) => Err(self.step_failed(error)),
        }
    }

    /// The arguments of `fmi2DoStep(t, h)` one by one (see the module docs), with the
    /// error of the first that fails.
    #[cold]
    #[inline(never)]
    fn step_arguments(&self, t: f64, h: f64) -> Result<(), FmiError> {
        let f = Function::DoStep;
        if !t.is_finite() {
            return Err(FmiError::NonFinite {
                function: f.name(),
                name: "currentCommunicationPoint",
                value: t,
            });
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::InvalidArgument {
                function: f.name(),
                message: format!("communicationStepSize {h} must be finite and > 0"),
            });
        }
        let now = self.clock.time;
        let diff = t - now;
        if diff.abs() > STEP_SLACK * now.abs().max(1.0) {
            return Err(FmiError::Discontinuity {
                expected: now,
                got: t,
                diff,
            });
        }
        let end = t + h;
        if let Some(stop) = self.clock.stop_time {
            if end > stop + STEP_SLACK * stop.abs().max(1.0) {
                return Err(FmiError::InvalidArgument {
                    function: f.name(),
                    message: format!("step to t = {end} goes beyond the stop time {stop}"),
                });
            }
        }
        Ok(())
    }

    /// A step the model could not complete: a discarded step still moved the clock to
    /// the time it reached.
    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, error: ModelError) -> FmiError {
        if let ModelError::StepFailed { reached, .. } = &error {
            self.clock.time = *reached;
            self.clock.last_successful_time = *reached;
        }
        model_error(Function::DoStep, error)
    }

    /// The shape of the five status getters: the state check, the kind checked, then
    /// `value` if the kind is the one it is for, else `StatusUnavailable` with `reason`.
    fn status<T>(
        &self,
        f: Function,
        kind: i32,
        value: Option<(StatusKind, T)>,
        reason: &'static str,
    ) -> Result<T, FmiError> {
        self.guard(f)?;
        let kind = status_kind(f, kind)?;
        match value {
            Some((k, v)) if k == kind => Ok(v),
            _ => Err(FmiError::StatusUnavailable {
                function: f.name(),
                kind: kind.as_str(),
                reason,
            }),
        }
    }

    /// `fmi2GetStatus`: no asynchronous steps, so no kind has a status.
    pub fn get_status(&mut self, kind: i32) -> Result<Status, FmiError> {
        let reason = "fmi2DoStep never returns fmi2Pending";
        self.status(Function::GetStatus, kind, None, reason)
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&mut self, kind: i32) -> Result<f64, FmiError> {
        let value = (
            StatusKind::LastSuccessfulTime,
            self.clock.last_successful_time,
        );
        let reason = "only fmi2LastSuccessfulTime is a Real status";
        self.status(Function::GetRealStatus, kind, Some(value), reason)
    }

    /// `fmi2GetIntegerStatus`: no Integer status exists in FMI 2.0.
    pub fn get_integer_status(&mut self, kind: i32) -> Result<i32, FmiError> {
        let reason = "FMI 2.0 defines no Integer status";
        self.status(Function::GetIntegerStatus, kind, None, reason)
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` (true after `fmi2Terminate`).
    pub fn get_boolean_status(&mut self, kind: i32) -> Result<bool, FmiError> {
        let value = (StatusKind::Terminated, self.clock.terminated);
        let reason = "only fmi2Terminated is a Boolean status";
        self.status(Function::GetBooleanStatus, kind, Some(value), reason)
    }

    /// `fmi2GetStringStatus`: no pending step, so no string.
    pub fn get_string_status(&mut self, kind: i32) -> Result<String, FmiError> {
        let reason = "fmi2PendingStatus exists only for pending steps, which never happen";
        self.status(Function::GetStringStatus, kind, None, reason)
    }

    /// `fmi2GetFMUstate`: a copy of the model and of the FMI-level clock.
    pub fn get_fmu_state(&mut self) -> Result<Snapshot<M>, FmiError> {
        self.guard(Function::GetFmuState)?;
        Ok(Snapshot {
            clock: self.clock,
            model: self.model.clone(),
        })
    }

    /// `fmi2GetFMUstate` into an existing snapshot (reuses its allocations).
    pub fn get_fmu_state_into(&mut self, snap: &mut Snapshot<M>) -> Result<(), FmiError> {
        self.guard(Function::GetFmuState)?;
        snap.clock = self.clock;
        snap.model.clone_from(&self.model);
        Ok(())
    }

    /// `fmi2SetFMUstate`: restores the model and the FMI state saved with it.
    pub fn set_fmu_state(&mut self, snap: &Snapshot<M>) -> Result<(), FmiError> {
        self.guard(Function::SetFmuState)?;
        self.clock = snap.clock;
        self.model.clone_from(&snap.model);
        Ok(())
    }

    /// Check for `fmi2FreeFMUstate`.
    pub fn check_free_fmu_state(&self) -> Result<(), FmiError> {
        self.guard(Function::FreeFmuState)
    }

    /// `fmi2SerializeFMUstate` (also gives the size for `fmi2SerializedFMUstateSize`):
    /// `magic | format version | GUID | model state version | payload length |
    /// checksum | payload`, all little-endian, checksum = FNV-1a 64 of everything else.
    pub fn serialize_fmu_state(
        &self,
        f: Function,
        snap: &Snapshot<M>,
    ) -> Result<Vec<u8>, FmiError> {
        self.guard(f)?;
        let mut payload = StateWriter::default();
        payload.u8(snap.clock.state as u8);
        payload.f64(snap.clock.time);
        payload.f64(snap.clock.start_time);
        payload.opt_f64(snap.clock.stop_time);
        payload.f64(snap.clock.last_successful_time);
        payload.bool(snap.clock.terminated);
        snap.model.save_state(&mut payload);
        let guid = self.table.guid().as_bytes();
        let mut out = Vec::with_capacity(payload.len() + guid.len() + 40);
        out.extend_from_slice(&STATE_MAGIC);
        out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        out.extend_from_slice(guid);
        out.extend_from_slice(&M::STATE_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.buf.len() as u64).to_le_bytes());
        let sum = checksum(&out, &payload.buf);
        out.extend_from_slice(&sum.to_le_bytes());
        out.extend_from_slice(&payload.buf);
        Ok(out)
    }

    /// `fmi2DeSerializeFMUstate`: checks every header field, the checksum and the
    /// exact length before the model reads its part into a copy; the instance is not
    /// touched.
    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<Snapshot<M>, FmiError> {
        self.guard(Function::DeSerializeFmuState)?;
        let bad = |m: String| FmiError::BadSerializedState(m);
        let mut r = StateReader::new(bytes);
        let corrupt = |e: ModelError| bad(e.to_string());
        let mut magic = [0u8; 8];
        for b in &mut magic {
            *b = r.u8().map_err(corrupt)?;
        }
        if magic != STATE_MAGIC {
            return Err(bad("not an FMU state of this layer (bad magic)".into()));
        }
        let version = r.u32().map_err(corrupt)?;
        if version != STATE_FORMAT_VERSION {
            return Err(bad(format!(
                "container format version {version}, expected {STATE_FORMAT_VERSION}"
            )));
        }
        let glen = r.u32().map_err(corrupt)? as usize;
        if glen > r.remaining() {
            return Err(bad(format!("GUID length {glen} exceeds the buffer")));
        }
        let guid = &bytes[r.pos..r.pos + glen];
        r.pos += glen;
        if guid != self.table.guid().as_bytes() {
            return Err(bad(format!(
                "state of another model (GUID {}), expected {}",
                String::from_utf8_lossy(guid),
                self.table.guid()
            )));
        }
        let model_version = r.u32().map_err(corrupt)?;
        if model_version != M::STATE_VERSION {
            return Err(bad(format!(
                "model state version {model_version}, expected {}",
                M::STATE_VERSION
            )));
        }
        let plen = r.u64().map_err(corrupt)?;
        let header_end = r.pos;
        let sum = r.u64().map_err(corrupt)?;
        if plen != r.remaining() as u64 {
            return Err(bad(format!(
                "payload length {plen} does not match the {} bytes present",
                r.remaining()
            )));
        }
        let payload = &bytes[r.pos..];
        if checksum(&bytes[..header_end], payload) != sum {
            return Err(bad("checksum mismatch (corrupt buffer)".into()));
        }
        let mut p = StateReader::new(payload);
        let state_byte = p.u8().map_err(corrupt)?;
        let state = FmiState::from_u8(state_byte)
            .filter(|s| *s != FmiState::Fatal)
            .ok_or_else(|| bad(format!("invalid instance state {state_byte}")))?;
        let clock = Clock {
            state,
            time: p.f64().map_err(corrupt)?,
            start_time: p.f64().map_err(corrupt)?,
            stop_time: p.opt_f64().map_err(corrupt)?,
            last_successful_time: p.f64().map_err(corrupt)?,
            terminated: p.bool().map_err(corrupt)?,
        };
        let mut model = self.model.clone();
        model.load_state(&mut p).map_err(corrupt)?;
        if p.remaining() != 0 {
            return Err(bad(format!(
                "{} trailing bytes after the model state",
                p.remaining()
            )));
        }
        Ok(Snapshot { clock, model })
    }
}

fn checksum(header: &[u8], payload: &[u8]) -> u64 {
    let mut all = Vec::with_capacity(header.len() + payload.len());
    all.extend_from_slice(header);
    all.extend_from_slice(payload);
    fnv1a_64(&all)
}

/// `set(start)` for a variable that has both a setter and a start value.
fn apply_start<M, T>(
    model: &mut M,
    set: Option<Setter<M, T>>,
    start: Option<T>,
) -> Result<(), ModelError> {
    match (set, start) {
        (Some(set), Some(start)) => set(model, start),
        _ => Ok(()),
    }
}

/// A value type of the all-or-none setters ([`Instance::set_values`]): how the value a
/// setter replaces is saved, how a value is set, and how a saved one is put back.
trait Assign<M>: Copy {
    /// The variable's setter.
    type Set: Copy;
    /// The variable's getter.
    type Get: Copy;
    /// A saved value (owned: a string getter's result borrows the model).
    type Old;
    fn save(model: &M, get: Self::Get) -> Self::Old;
    fn apply(model: &mut M, set: Self::Set, x: Self) -> Result<(), ModelError>;
    fn restore(model: &mut M, set: Self::Set, old: &Self::Old) -> Result<(), ModelError>;
}

macro_rules! assign_copy {
    ($($t:ty),*) => {$(
        impl<M> Assign<M> for $t {
            type Set = Setter<M, $t>;
            type Get = fn(&M) -> $t;
            type Old = $t;
            fn save(model: &M, get: Self::Get) -> $t {
                get(model)
            }
            fn apply(model: &mut M, set: Self::Set, x: $t) -> Result<(), ModelError> {
                set(model, x)
            }
            fn restore(model: &mut M, set: Self::Set, old: &$t) -> Result<(), ModelError> {
                set(model, *old)
            }
        }
    )*};
}
assign_copy!(i32, bool);

impl<M> Assign<M> for &str {
    type Set = StrSetter<M>;
    type Get = StrGetter<M>;
    type Old = String;
    fn save(model: &M, get: Self::Get) -> String {
        get(model).to_owned()
    }
    fn apply(model: &mut M, set: Self::Set, x: &str) -> Result<(), ModelError> {
        set(model, x)
    }
    fn restore(model: &mut M, set: Self::Set, old: &String) -> Result<(), ModelError> {
        set(model, old)
    }
}

#[inline]
fn check_len(f: Function, nvr: usize, nvalues: usize) -> Result<(), FmiError> {
    if nvr == nvalues {
        Ok(())
    } else {
        Err(length_mismatch(f, nvr, nvalues))
    }
}

// The errors of the hot paths (get, set, step) are built out of line, so that those paths
// stay small enough to inline and never touch an error's storage when the call succeeds.

#[cold]
#[inline(never)]
fn not_settable(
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
fn non_finite(f: Function, name: &'static str, value: f64) -> FmiError {
    FmiError::NonFinite {
        function: f.name(),
        name,
        value,
    }
}

#[cold]
#[inline(never)]
fn real_out_of_range(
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
fn model_error(f: Function, error: ModelError) -> FmiError {
    FmiError::Model {
        function: f.name(),
        error,
    }
}

#[cold]
#[inline(never)]
fn length_mismatch(f: Function, nvr: usize, nvalues: usize) -> FmiError {
    FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{nvr} value references but {nvalues} values"),
    }
}

#[cold]
#[inline(never)]
fn not_allowed(f: Function, state: FmiState) -> FmiError {
    FmiError::NotAllowed {
        function: f.name(),
        state,
    }
}

#[cold]
#[inline(never)]
fn unknown_vr(f: Function, access: Access, vr: u32) -> FmiError {
    FmiError::UnknownValueReference {
        function: f.name(),
        vr,
        access,
    }
}

fn status_kind(f: Function, kind: i32) -> Result<StatusKind, FmiError> {
    StatusKind::from_c(kind).ok_or_else(|| FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{kind} is not an fmi2StatusKind (0..=3)"),
    })
}

/// The directory of a `file:` resource location: `file:///abs`, `file:/abs` and
/// `file://localhost/abs`, percent-decoded.
pub fn resource_path(uri: &str) -> Result<std::path::PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| {
            uri.strip_prefix("file:/")
                .filter(|r| !r.starts_with('/'))
                .map(|r| format!("/{r}"))
        })
        .ok_or_else(|| "only local file: URIs are supported".to_owned())?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).map_err(|_| "decoded path is not UTF-8".to_owned())?;
    Ok(std::path::PathBuf::from(s))
}
