//! The rules of FMI 2.0 Co-Simulation the fuzzer judges every call by, written from the
//! standard and not from the FMU layer: the states of a slave ([`St`]), the functions
//! that take an instance ([`Func`]), the states each may be called in (the table of
//! §4.2.4), which may return `fmi2Discard` (§2.1.3), and which variables may be set in
//! which state (§2.2.7, causality and variability).

use model_description::types::{Causality, Initial, Variability};

/// The states of a Co-Simulation slave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum St {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

/// The FMI 2.0 Co-Simulation functions that take an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Func {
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

use Func as F;
use St as S;

const ALL_BUT_FATAL: &[St] = &[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
];
/// The "x" of the table for reset, the FMU-state functions and fmi2FreeInstance.
const NOT_ASYNC: &[St] = &[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
];
const GETTERS: &[St] = &[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
];
const SETTERS: &[St] = &[S::Instantiated, S::InitializationMode, S::StepComplete];
const OUTPUT_DERIVATIVES: &[St] = &[
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
];
const STATUS: &[St] = &[
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::Terminated,
];

impl Func {
    /// Every function, in the order of the standard's table.
    pub const ALL: [Func; 31] = [
        F::SetDebugLogging,
        F::FreeInstance,
        F::SetupExperiment,
        F::EnterInitializationMode,
        F::ExitInitializationMode,
        F::Terminate,
        F::Reset,
        F::GetReal,
        F::GetInteger,
        F::GetBoolean,
        F::GetString,
        F::SetReal,
        F::SetInteger,
        F::SetBoolean,
        F::SetString,
        F::GetFmuState,
        F::SetFmuState,
        F::FreeFmuState,
        F::SerializedFmuStateSize,
        F::SerializeFmuState,
        F::DeSerializeFmuState,
        F::GetDirectionalDerivative,
        F::SetRealInputDerivatives,
        F::GetRealOutputDerivatives,
        F::DoStep,
        F::CancelStep,
        F::GetStatus,
        F::GetRealStatus,
        F::GetIntegerStatus,
        F::GetBooleanStatus,
        F::GetStringStatus,
    ];

    /// The C name.
    pub fn name(self) -> &'static str {
        match self {
            F::SetDebugLogging => "fmi2SetDebugLogging",
            F::FreeInstance => "fmi2FreeInstance",
            F::SetupExperiment => "fmi2SetupExperiment",
            F::EnterInitializationMode => "fmi2EnterInitializationMode",
            F::ExitInitializationMode => "fmi2ExitInitializationMode",
            F::Terminate => "fmi2Terminate",
            F::Reset => "fmi2Reset",
            F::GetReal => "fmi2GetReal",
            F::GetInteger => "fmi2GetInteger",
            F::GetBoolean => "fmi2GetBoolean",
            F::GetString => "fmi2GetString",
            F::SetReal => "fmi2SetReal",
            F::SetInteger => "fmi2SetInteger",
            F::SetBoolean => "fmi2SetBoolean",
            F::SetString => "fmi2SetString",
            F::GetFmuState => "fmi2GetFMUstate",
            F::SetFmuState => "fmi2SetFMUstate",
            F::FreeFmuState => "fmi2FreeFMUstate",
            F::SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            F::SerializeFmuState => "fmi2SerializeFMUstate",
            F::DeSerializeFmuState => "fmi2DeSerializeFMUstate",
            F::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            F::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            F::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            F::DoStep => "fmi2DoStep",
            F::CancelStep => "fmi2CancelStep",
            F::GetStatus => "fmi2GetStatus",
            F::GetRealStatus => "fmi2GetRealStatus",
            F::GetIntegerStatus => "fmi2GetIntegerStatus",
            F::GetBooleanStatus => "fmi2GetBooleanStatus",
            F::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states the function may be called in (FMI 2.0 §4.2.4, the table of the
    /// Co-Simulation state machine; nothing may be called in `fatal`).
    pub fn allowed(self) -> &'static [St] {
        match self {
            F::SetDebugLogging => ALL_BUT_FATAL,
            F::FreeInstance | F::Reset => NOT_ASYNC,
            F::SetupExperiment | F::EnterInitializationMode => &[S::Instantiated],
            F::ExitInitializationMode => &[S::InitializationMode],
            F::Terminate => &[S::StepComplete, S::StepFailed],
            F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => GETTERS,
            F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => SETTERS,
            F::GetFmuState
            | F::SetFmuState
            | F::FreeFmuState
            | F::SerializedFmuStateSize
            | F::SerializeFmuState
            | F::DeSerializeFmuState => NOT_ASYNC,
            F::GetDirectionalDerivative => GETTERS,
            F::SetRealInputDerivatives => SETTERS,
            F::GetRealOutputDerivatives => OUTPUT_DERIVATIVES,
            F::DoStep => &[S::StepComplete],
            F::CancelStep => &[S::StepInProgress],
            F::GetStatus
            | F::GetRealStatus
            | F::GetIntegerStatus
            | F::GetBooleanStatus
            | F::GetStringStatus => STATUS,
        }
    }

    /// Whether the function may be called in state `s`.
    pub fn allowed_in(self, s: St) -> bool {
        self.allowed().contains(&s)
    }

    /// Whether the function may return `fmi2Discard` (FMI 2.0 §2.1.3: for Co-Simulation
    /// the setters, `fmi2DoStep` and the `fmi2Get*Status` functions).
    pub fn may_discard(self) -> bool {
        matches!(
            self,
            F::SetReal
                | F::SetInteger
                | F::SetBoolean
                | F::SetString
                | F::DoStep
                | F::GetStatus
                | F::GetRealStatus
                | F::GetIntegerStatus
                | F::GetBooleanStatus
                | F::GetStringStatus
        )
    }
}

/// Whether a variable may be set in a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Settable {
    /// The standard allows it.
    Yes,
    /// The standard leaves it to the FMU.
    Maybe,
    /// The standard forbids it.
    No,
}

/// Whether a variable of this causality, variability and initial may be set in state
/// `s` (FMI 2.0 §2.2.7 and the footnotes of the §4.2.4 table): inputs and tunable
/// parameters in instantiated, initialization mode and stepComplete; fixed parameters
/// before initialization ends; a variable with `initial` exact or approx before
/// initialization ends is the FMU's to accept; constants and everything else never.
pub fn settable(
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    s: St,
) -> Settable {
    let before_init_end = matches!(s, S::Instantiated | S::InitializationMode);
    if variability == Variability::Constant || !SETTERS.contains(&s) {
        return Settable::No;
    }
    match causality {
        Causality::Input => Settable::Yes,
        Causality::Parameter if variability == Variability::Tunable => Settable::Yes,
        Causality::Parameter if before_init_end => Settable::Yes,
        _ if before_init_end && matches!(initial, Some(Initial::Exact | Initial::Approx)) => {
            Settable::Maybe
        }
        _ => Settable::No,
    }
}
