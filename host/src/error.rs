//! FMI statuses and the importer's typed errors.
//!
//! `fmi2Status` splits in two: `fmi2OK`, `fmi2Warning` and `fmi2Pending` are
//! successes ([`Status`], returned in `Ok` so a warning stays visible), while
//! `fmi2Discard`, `fmi2Error` and `fmi2Fatal` are failures ([`FailureStatus`]) that
//! become [`HostError::Call`], carrying the function, the instance and the messages
//! the FMU logged during the call.

use std::fmt;
use std::path::PathBuf;

use model_description::types::BaseType;

use crate::ffi::{
    Fmi2Status, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL, FMI2_OK, FMI2_PENDING, FMI2_WARNING,
};
use crate::logger::LogMessage;

/// A successful `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning`: the call succeeded, but the FMU reported something worth reading.
    Warning,
    /// `fmi2Pending`: an asynchronous `fmi2DoStep` is still running.
    Pending,
}

/// A failing `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureStatus {
    /// `fmi2Discard`: the call could not be carried out as asked (e.g. a step too
    /// large); the instance can go on after a corrective action.
    Discard,
    /// `fmi2Error`: the instance is unusable; only reset or free it.
    Error,
    /// `fmi2Fatal`: every instance of this FMU is unusable; no further call is allowed.
    Fatal,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Pending => "Pending",
        })
    }
}

impl fmt::Display for FailureStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FailureStatus::Discard => "Discard",
            FailureStatus::Error => "Error",
            FailureStatus::Fatal => "Fatal",
        })
    }
}

/// What a raw `fmi2Status` value means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Classified {
    Success(Status),
    Failure(FailureStatus),
    Unknown(Fmi2Status),
}

pub(crate) fn classify(status: Fmi2Status) -> Classified {
    match status {
        FMI2_OK => Classified::Success(Status::Ok),
        FMI2_WARNING => Classified::Success(Status::Warning),
        FMI2_DISCARD => Classified::Failure(FailureStatus::Discard),
        FMI2_ERROR => Classified::Failure(FailureStatus::Error),
        FMI2_FATAL => Classified::Failure(FailureStatus::Fatal),
        FMI2_PENDING => Classified::Success(Status::Pending),
        other => Classified::Unknown(other),
    }
}

/// The FMU's messages, one per line, for an error's display.
pub(crate) struct Messages<'a>(pub &'a [LogMessage]);

impl fmt::Display for Messages<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str(" (the FMU logged no message)");
        }
        for m in self.0 {
            write!(f, "\n  [{}] {}: {}", m.status_name(), m.category, m.message)?;
        }
        Ok(())
    }
}

/// Everything the importer can report.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// The `.fmu` file or the unzip directory could not be read or created.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The `.fmu` file is not a readable zip archive.
    #[error("{path}: not a readable FMU archive: {source}")]
    Archive {
        /// The `.fmu` file.
        path: PathBuf,
        /// The zip reader's error.
        source: zip::result::ZipError,
    },
    /// `modelDescription.xml` is missing from the archive.
    #[error("{path}: the archive has no modelDescription.xml at its root")]
    MissingModelDescription {
        /// The `.fmu` file.
        path: PathBuf,
    },
    /// `modelDescription.xml` does not parse.
    #[error("{path}: modelDescription.xml: {source}")]
    ModelDescription {
        /// The `.fmu` file.
        path: PathBuf,
        /// The reader's error.
        source: model_description::Error,
    },
    /// The FMU is not FMI 2.0.
    #[error("{path}: fmiVersion is {version:?}; this importer reads FMI 2.0 only")]
    UnsupportedVersion {
        /// The `.fmu` file.
        path: PathBuf,
        /// `fmiVersion` as written.
        version: String,
    },
    /// The description has no `<CoSimulation>` element.
    #[error("{path}: not a Co-Simulation FMU (modelDescription.xml has no <CoSimulation>)")]
    NotCoSimulation {
        /// The `.fmu` file.
        path: PathBuf,
    },
    /// This host has no FMI platform directory name.
    #[error(
        "no FMI 2.0 binary platform is defined for this host (only linux64/32, darwin64, win64/32)"
    )]
    UnsupportedPlatform,
    /// The archive has no binary for this platform.
    #[error("{path}: no binary for this platform: {binary} is not in the archive")]
    MissingBinary {
        /// The `.fmu` file.
        path: PathBuf,
        /// The expected path inside the archive, e.g. `binaries/linux64/Model.so`.
        binary: String,
    },
    /// The shared library could not be loaded.
    #[error("{path}: cannot load the FMU's binary: {source}")]
    Load {
        /// The unpacked library.
        path: PathBuf,
        /// The dynamic loader's error.
        source: libloading::Error,
    },
    /// Required FMI functions are not exported.
    #[error("{path}: the binary does not export {}", symbols.join(", "))]
    MissingSymbols {
        /// The unpacked library.
        path: PathBuf,
        /// The missing function names, e.g. `fmi2DoStep`.
        symbols: Vec<&'static str>,
    },
    /// `fmi2GetTypesPlatform` or `fmi2GetVersion` disagrees with this importer.
    #[error("{path}: {function} returned {found:?}, expected {expected:?}")]
    BinaryMismatch {
        /// The unpacked library.
        path: PathBuf,
        /// The function asked.
        function: &'static str,
        /// What the importer needs.
        expected: &'static str,
        /// What the binary said.
        found: String,
    },
    /// The instance name or another text argument contains a NUL byte.
    #[error("{what} {text:?} contains a NUL byte and cannot be passed to C")]
    Nul {
        /// What the text is (`"instance name"`, `"String value"`, …).
        what: &'static str,
        /// The text.
        text: String,
    },
    /// The FMU can be instantiated only once per process and already is.
    #[error("{instance}: the FMU has canBeInstantiatedOnlyOncePerProcess=\"true\" and an instance of it exists; load the .fmu again for another one")]
    OnlyOnce {
        /// The refused instance name.
        instance: String,
    },
    /// `fmi2Instantiate` returned NULL.
    #[error("{instance}: fmi2Instantiate failed:{}", Messages(messages))]
    Instantiate {
        /// The instance name.
        instance: String,
        /// What the FMU logged during the call.
        messages: Vec<LogMessage>,
    },
    /// An FMI function returned Discard, Error or Fatal.
    #[error("{instance}: {function} returned {status}:{}", Messages(messages))]
    Call {
        /// The instance name.
        instance: String,
        /// The FMI function, e.g. `fmi2DoStep`.
        function: &'static str,
        /// The returned status.
        status: FailureStatus,
        /// What the FMU logged during the call (or, if nothing, its last messages).
        messages: Vec<LogMessage>,
    },
    /// An FMI function returned a value that is not an `fmi2Status`.
    #[error("{instance}: {function} returned {code}, which is not an fmi2Status")]
    UnknownStatus {
        /// The instance name.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// The returned integer.
        code: Fmi2Status,
    },
    /// An earlier call returned Fatal (or Error and the call is not allowed after it).
    #[error("{instance}: {function} not called: an earlier call returned {status}")]
    Unusable {
        /// The instance name.
        instance: String,
        /// The function that was not called.
        function: &'static str,
        /// The earlier failure.
        status: FailureStatus,
    },
    /// The FMU does not provide this optional function.
    #[error("{instance}: {function} is not available: {reason}")]
    Unsupported {
        /// The instance name.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// Why (the capability flag that is false, or the missing symbol).
        reason: &'static str,
    },
    /// The FMU has no variable of this name.
    #[error("{instance}: no variable named {name:?}")]
    UnknownVariable {
        /// The instance name.
        instance: String,
        /// The name asked for.
        name: String,
    },
    /// The variable is of another base type than the accessor.
    #[error("{instance}: variable {name:?} is {actual}, not {expected}")]
    TypeMismatch {
        /// The instance name.
        instance: String,
        /// The variable.
        name: String,
        /// The type the call needs.
        expected: &'static str,
        /// The variable's type.
        actual: BaseType,
    },
    /// Value-reference and value slices of different lengths.
    #[error("{function}: {references} value references but {values} values")]
    LengthMismatch {
        /// The FMI function.
        function: &'static str,
        /// Number of value references.
        references: usize,
        /// Number of values.
        values: usize,
    },
    /// An FMU state handle used with an instance that did not create it, or freed.
    #[error("{instance}: this FMU state was not created by this instance or was already freed")]
    ForeignState {
        /// The instance name.
        instance: String,
    },
}

impl HostError {
    /// The failing status, if this is a failed FMI call.
    pub fn failure_status(&self) -> Option<FailureStatus> {
        match self {
            HostError::Call { status, .. } => Some(*status),
            _ => None,
        }
    }

    /// The FMU's messages attached to this error (empty if none).
    pub fn messages(&self) -> &[LogMessage] {
        match self {
            HostError::Call { messages, .. } | HostError::Instantiate { messages, .. } => messages,
            _ => &[],
        }
    }
}
