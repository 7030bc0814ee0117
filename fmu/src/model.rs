//! The safe side of an FMU: what a model implements ([`FmuModel`]), the static metadata
//! it declares ([`ModelInfo`]) and the helpers it uses to log ([`ModelLog`]) and to save
//! its state ([`StateWriter`], [`StateReader`]). Its error type, [`ModelError`], is in
//! [`status`](crate::status).
//!
//! # Contract
//! * [`FmuModel::new`] builds a model with some defaults; the layer then applies every
//!   start value of the variable table through the setters, so the table, not `new`,
//!   decides the start state. `reset` returns to `new` and the layer re-applies starts.
//! * Getters are pure functions of the model; outputs with direct feedthrough are
//!   recomputed from the current inputs (the value after `fmi2SetReal` at a
//!   communication point is visible at once, as the standard requires).
//! * [`FmuModel::do_step`] advances from `t` to `t + h` with the inputs as set —
//!   held, or extrapolated linearly from the derivatives given through the table's
//!   `set_derivative` hooks. On failure it returns [`ModelError::StepFailed`] with the
//!   time it reached, and the model must then be at that time.
//! * [`FmuModel::save_state`]/[`FmuModel::load_state`] write and read the complete model
//!   state (parameters, inputs, states, solver memory) as plain numbers: no pointers,
//!   no addresses. The layer adds a header with magic, format version, GUID, length and
//!   checksum; `load_state` reads into a copy, so a failure leaves the instance intact.

use crate::status::{LogMessage, ModelError, Status};
use crate::variable::{EnumType, Variable};

/// Static description of a model beyond its variables.
#[derive(Debug)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the shared-library and `.fmu` file name (a C identifier).
    pub model_identifier: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// Author.
    pub author: &'static str,
    /// Model version.
    pub version: &'static str,
    /// License.
    pub license: &'static str,
    /// Copyright.
    pub copyright: &'static str,
    /// `DefaultExperiment`.
    pub default_experiment: DefaultExperiment,
    /// Unit definitions (every unit a variable uses, with its display units).
    pub units: &'static [UnitDef],
    /// Model-specific log categories (the layer adds its own, see
    /// [`LAYER_LOG_CATEGORIES`](crate::table::LAYER_LOG_CATEGORIES)).
    pub log_categories: &'static [LogCategoryDef],
    /// HTML fragment for the documentation: what is modelled, with equations.
    pub documentation_html: &'static str,
    /// Start values shown in the documentation's fmpy example: `(name, Python literal)`.
    pub example_start_values: &'static [(&'static str, &'static str)],
}

/// `DefaultExperiment` values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Communication step size (s).
    pub step_size: f64,
}

/// A unit: `value_SI = factor · value + offset` in terms of SI base-unit exponents, and
/// its display units (`value_display = factor · value + offset`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    /// Unit name, e.g. `"rad/s"`.
    pub name: &'static str,
    /// Exponents `[kg, m, s, A, K, mol, cd, rad]`.
    pub exponents: [i32; 8],
    /// Factor to the SI base unit.
    pub factor: f64,
    /// Offset to the SI base unit.
    pub offset: f64,
    /// Display units: `(name, factor, offset)`.
    pub display_units: &'static [(&'static str, f64, f64)],
}

impl UnitDef {
    /// An SI-coherent unit (factor 1, offset 0) without display units.
    pub const fn si(name: &'static str, exponents: [i32; 8]) -> Self {
        UnitDef {
            name,
            exponents,
            factor: 1.0,
            offset: 0.0,
            display_units: &[],
        }
    }

    /// With display units.
    pub const fn with_display(
        mut self,
        display_units: &'static [(&'static str, f64, f64)],
    ) -> Self {
        self.display_units = display_units;
        self
    }
}

/// A log category: `<LogCategories><Category>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategoryDef {
    /// Name passed to `fmi2SetDebugLogging` and to the logger.
    pub name: &'static str,
    /// What is logged under it.
    pub description: &'static str,
}

/// Where a model writes log messages during a call; the layer forwards those whose
/// category is enabled.
pub struct ModelLog<'a> {
    pub(crate) enabled: &'a dyn Fn(&str) -> bool,
    pub(crate) messages: &'a mut Vec<LogMessage>,
}

impl<'a> ModelLog<'a> {
    /// A log that keeps the messages whose category `enabled` accepts (for driving a
    /// model directly, without the FMI layer).
    pub fn new(enabled: &'a dyn Fn(&str) -> bool, messages: &'a mut Vec<LogMessage>) -> Self {
        ModelLog { enabled, messages }
    }

    /// Whether messages of `category` are wanted (check before formatting).
    pub fn enabled(&self, category: &str) -> bool {
        (self.enabled)(category)
    }

    /// Log `text` under `category` (one of the model's declared categories) with
    /// status OK, if the category is enabled.
    pub fn info(&mut self, category: &'static str, text: impl FnOnce() -> String) {
        if (self.enabled)(category) {
            self.messages.push(LogMessage {
                status: Status::Ok,
                category,
                text: text(),
            });
        }
    }

    /// Log a warning (always forwarded).
    pub fn warning(&mut self, text: String) {
        self.messages.push(LogMessage {
            status: Status::Warning,
            category: "logStatusWarning",
            text,
        });
    }
}

impl std::fmt::Debug for ModelLog<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelLog")
            .field("messages", &self.messages)
            .finish_non_exhaustive()
    }
}

/// A model exported as an FMI 2.0 Co-Simulation FMU.
pub trait FmuModel: Sized + Send + Clone + 'static {
    /// Version of the layout written by [`save_state`](Self::save_state); stored in
    /// every serialized state and checked on reading.
    const STATE_VERSION: u32;

    /// Static metadata.
    fn info() -> &'static ModelInfo;

    /// The variable table (the single source of truth for the interface).
    fn variables() -> &'static [Variable<Self>];

    /// Enumeration types the table uses (also collected from the variables; listing
    /// them here fixes their order in the XML).
    fn enum_types() -> &'static [&'static EnumType] {
        &[]
    }

    /// A model with default values; the layer applies the table's start values next.
    fn new() -> Self;

    /// The relative tolerances the model supports, `[min, max]`: the layer clamps the
    /// tolerance of `fmi2SetupExperiment` into it (with a warning, `fmi2Warning`) before
    /// [`setup_experiment`](Self::setup_experiment) sees it.
    fn tolerance_range() -> (f64, f64) {
        (f64::MIN_POSITIVE, f64::MAX)
    }

    /// `fmi2SetupExperiment`: tolerance (when the importer defines one; within
    /// [`tolerance_range`](Self::tolerance_range)), start and optional stop time.
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), ModelError> {
        let _ = (tolerance, start_time, stop_time);
        Ok(())
    }

    /// `fmi2EnterInitializationMode` at `start_time`.
    fn enter_initialization(
        &mut self,
        start_time: f64,
        log: &mut ModelLog<'_>,
    ) -> Result<(), ModelError> {
        let _ = (start_time, log);
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: check parameters, compute calculated parameters
    /// and the initial state.
    fn exit_initialization(&mut self, log: &mut ModelLog<'_>) -> Result<(), ModelError>;

    /// Advance from `t` to `t + h` (`h > 0`).
    fn do_step(&mut self, t: f64, h: f64, log: &mut ModelLog<'_>) -> Result<(), ModelError>;

    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2Reset`: back to the state of [`new`](Self::new) (the layer re-applies the
    /// start values).
    fn reset(&mut self) {
        *self = Self::new();
    }

    /// Whether every Real output is finite now, when the model can tell faster than the
    /// layer reading each output through the table (the layer checks after every step;
    /// on `None`, the default, or `Some(false)` it reads them one by one and names the
    /// first that is not finite).
    fn outputs_finite(&self) -> Option<bool> {
        None
    }

    /// Whether `exit_initialization` has succeeded (and `reset` not been called since):
    /// a deserialized state must agree with the FMI state saved with it. `None` (the
    /// default) when the model does not tell.
    fn initialized(&self) -> Option<bool> {
        None
    }

    /// Write the complete state.
    fn save_state(&self, w: &mut StateWriter);

    /// Read a state written by [`save_state`](Self::save_state) (same
    /// [`STATE_VERSION`](Self::STATE_VERSION)) into `self`, refusing any value the model
    /// would never hold (the layer checks the parameters and inputs through the table and
    /// its setters afterwards; this checks the rest, such as the integration state).
    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), ModelError>;
}

/// Little-endian writer of plain values for [`FmuModel::save_state`].
#[derive(Debug, Default, Clone)]
pub struct StateWriter {
    pub(crate) buf: Vec<u8>,
}

impl StateWriter {
    /// A `f64`, bit-exact.
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }

    /// An optional `f64`.
    pub fn opt_f64(&mut self, x: Option<f64>) {
        match x {
            Some(v) => {
                self.u8(1);
                self.f64(v);
            }
            None => self.u8(0),
        }
    }

    /// A slice of `f64` with its length.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }

    /// A `u64`.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `u32`.
    pub fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// An `i32`.
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A byte.
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }

    /// A `bool` as one byte.
    pub fn bool(&mut self, x: bool) {
        self.u8(u8::from(x));
    }

    /// A string with its length.
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }
}

/// Reader matching [`StateWriter`]; every read checks the remaining length.
#[derive(Debug, Clone)]
pub struct StateReader<'a> {
    pub(crate) buf: &'a [u8],
    pub(crate) pos: usize,
}

impl<'a> StateReader<'a> {
    /// A reader over `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        StateReader { buf, pos: 0 }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ModelError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                ModelError::CorruptState(format!(
                    "truncated: {what} needs {n} bytes at offset {}, {} left",
                    self.pos,
                    self.buf.len() - self.pos
                ))
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], ModelError> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// A `f64`.
    pub fn f64(&mut self) -> Result<f64, ModelError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array("f64")?)))
    }

    /// An optional `f64`.
    pub fn opt_f64(&mut self) -> Result<Option<f64>, ModelError> {
        match self.u8()? {
            0 => Ok(None),
            1 => Ok(Some(self.f64()?)),
            t => Err(ModelError::CorruptState(format!(
                "option tag {t} is neither 0 nor 1"
            ))),
        }
    }

    /// A slice of `f64` written by [`StateWriter::f64s`] with exactly `expected` entries.
    pub fn f64s_exact(&mut self, expected: usize) -> Result<Vec<f64>, ModelError> {
        let n = self.u64()?;
        if n != expected as u64 {
            return Err(ModelError::CorruptState(format!(
                "vector has {n} entries, expected {expected}"
            )));
        }
        (0..expected).map(|_| self.f64()).collect()
    }

    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, ModelError> {
        Ok(u64::from_le_bytes(self.array("u64")?))
    }

    /// A `u32`.
    pub fn u32(&mut self) -> Result<u32, ModelError> {
        Ok(u32::from_le_bytes(self.array("u32")?))
    }

    /// An `i32`.
    pub fn i32(&mut self) -> Result<i32, ModelError> {
        Ok(i32::from_le_bytes(self.array("i32")?))
    }

    /// A byte.
    pub fn u8(&mut self) -> Result<u8, ModelError> {
        Ok(self.array::<1>("u8")?[0])
    }

    /// A `bool` (only 0 and 1 are accepted).
    pub fn bool(&mut self) -> Result<bool, ModelError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(ModelError::CorruptState(format!(
                "boolean byte {b} is neither 0 nor 1"
            ))),
        }
    }

    /// A string.
    pub fn str(&mut self) -> Result<String, ModelError> {
        let n = usize::try_from(self.u64()?)
            .map_err(|_| ModelError::CorruptState("string length overflows usize".into()))?;
        let bytes = self.take(n, "string")?;
        String::from_utf8(bytes.to_vec())
            .map_err(|e| ModelError::CorruptState(format!("string is not UTF-8: {e}")))
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
}
