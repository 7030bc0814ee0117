//! The FMI 2.0 Co-Simulation state machine: the states of an instance ([`FmiState`]),
//! sets of them ([`StateMask`]), the functions that take an instance ([`Function`]) with
//! the mask of states each may be called in ([`Function::allowed`], FMI 2.0 §4.2.4,
//! Reference-FMUs style), the states in which a variable may be set
//! ([`StateMask::settable`]), and the kinds of the status queries ([`StatusKind`]).
//!
//! A call outside its mask, and every other failure that returns `fmi2Error`, moves the
//! instance to `Error`; from there only getters (diagnostics), FMU-state functions
//! (roll back), `fmi2Reset` and `fmi2FreeInstance` are allowed. `fmi2Discard` from
//! `fmi2DoStep` moves it to `StepFailed`. A value an `fmi2Set*` call refuses (not finite,
//! out of range, not an item, rejected by the model) is `fmi2Discard` without a change of
//! state (FMI 2.0 §2.1.3 allows `fmi2Discard` from the Co-Simulation setters): nothing of
//! the call is applied, the old values stay, and every call allowed before it stays
//! allowed (more sets, the getters, `fmi2DoStep`, the FMU-state functions,
//! `fmi2Terminate`, `fmi2Reset`). A panic caught at the ABI moves it to `Fatal`, where
//! only `fmi2FreeInstance` is allowed.

use std::fmt;

use model_description::types::{Causality, Variability};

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

    /// The state saved as `b` in a serialized FMU state.
    pub(crate) fn from_u8(b: u8) -> Option<Self> {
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
