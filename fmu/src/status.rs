//! What a call reports: the FMI status ([`Status`]), the error a model returns
//! ([`ModelError`], with the status it maps to) and one message for the FMI logger
//! ([`LogMessage`]). The variable table's setters, the model trait, the instance and the
//! C ABI all speak these, so they sit below every one of them.

/// Why a model call failed. Each variant maps to an FMI status ([`ModelError::status`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A value was rejected by a setter.
    #[error("{name} = {value}: {reason}")]
    InvalidValue {
        /// Variable name.
        name: &'static str,
        /// The rejected value (formatted).
        value: String,
        /// Why.
        reason: String,
    },
    /// The parameters are inconsistent (found at exit of initialization).
    #[error("invalid parameters: {0}")]
    InvalidParameters(String),
    /// A step could not be completed; the model is at time `reached`.
    #[error("step from t = {t} with h = {h} stopped at t = {reached}: {reason}")]
    StepFailed {
        /// Start of the step.
        t: f64,
        /// Requested step size.
        h: f64,
        /// Time the model reached (its state is the state there).
        reached: f64,
        /// Why.
        reason: String,
    },
    /// A saved state could not be read back.
    #[error("corrupt model state: {0}")]
    CorruptState(String),
    /// Any other failure.
    #[error("{0}")]
    Other(String),
}

/// The FMI status a [`ModelError`] maps to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning`.
    Warning,
    /// `fmi2Discard`.
    Discard,
    /// `fmi2Error`.
    Error,
    /// `fmi2Fatal`.
    Fatal,
}

impl Status {
    /// The C name.
    pub const fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
        }
    }
}

impl ModelError {
    /// `StepFailed` is `fmi2Discard` (the master may retry with a smaller step or roll
    /// back), and so is `InvalidValue` (a setter refused a value and kept the old one; the
    /// FMI layer reports it as `fmi2Discard` from the `fmi2Set*` calls only); everything
    /// else is `fmi2Error`.
    pub fn status(&self) -> Status {
        match self {
            ModelError::StepFailed { .. } | ModelError::InvalidValue { .. } => Status::Discard,
            _ => Status::Error,
        }
    }

    /// Shorthand for [`ModelError::InvalidValue`].
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        ModelError::InvalidValue {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// One message for the FMI logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// Status reported with the message.
    pub status: Status,
    /// Category name.
    pub category: &'static str,
    /// Text (passed to the logger as the argument of `"%s"`, never as a format).
    pub text: String,
}
