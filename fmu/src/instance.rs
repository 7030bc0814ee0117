//! A safe FMI 2.0 Co-Simulation instance over any [`FmuModel`]: instantiation, the
//! lifecycle calls, logging, stepping and the status queries; the C ABI (the `abi`
//! module) is a thin shell around it. The state machine it follows is in
//! [`state`](crate::state), its errors in [`error`](crate::error), reading and writing
//! variables in [`access`](crate::access), FMU states in [`snapshot`](crate::snapshot).
//!
//! # Stepping
//! `fmi2DoStep(t, h)` requires `|t − t_last| ≤ 1000 ε max(1, |t_last|)` (tolerant of
//! floating sums of step sizes), `h > 0` and finite, an end time `t + h` that is finite
//! and later than `t` (a step too small to move the time in floating point, or one that
//! overflows, is refused), and `t + h` not beyond a defined stop time; the instance time
//! becomes `t + h`. How long a step may run is the model's to bound (each model of this
//! project has an Integer parameter `max_internal_steps`; running out of it is
//! `fmi2Discard`).

use model_description::types::Causality;

use crate::error::{
    model_error, non_finite_value, not_allowed, FmiError, InstantiateError, ResourceLocationError,
};
use crate::model::{FmuModel, ModelLog};
use crate::state::{FmiState, Function, StateMask, StatusKind};
use crate::status::{LogMessage, ModelError, Status};
use crate::table::VariableTable;
use crate::variable::{Kind, Setter};

/// Slack of the `fmi2DoStep` time checks, relative to `max(1, |t|)`: 1000 ulps, tolerant
/// of floating sums of step sizes.
const STEP_SLACK: f64 = 1e3 * f64::EPSILON;

/// The FMI-level part of an instance's state, saved with every FMU state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Clock {
    pub(crate) state: FmiState,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    /// The latest end time a step may reach, [`end_limit`] of `stop_time`: derived, set
    /// with it (not saved in a serialized state).
    pub(crate) end_limit: f64,
    pub(crate) last_successful_time: f64,
    pub(crate) terminated: bool,
}

impl Clock {
    const fn new() -> Self {
        Clock {
            state: FmiState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            end_limit: f64::MAX,
            last_successful_time: 0.0,
            terminated: false,
        }
    }
}

/// The latest end time of a step with the stop time `stop`: the largest finite number
/// without one, else `stop` plus its slack (capped to the largest finite number; NaN for
/// a NaN stop time, which no end time passes). `end <= end_limit(stop)` is the two
/// conditions `end` finite (for an `end` that is not -inf) and `end` not beyond the stop
/// time in one comparison.
pub(crate) fn end_limit(stop: Option<f64>) -> f64 {
    match stop {
        None => f64::MAX,
        Some(stop) => {
            let limit = stop + slack(stop);
            if limit > f64::MAX {
                f64::MAX
            } else {
                limit
            }
        }
    }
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
    pub(crate) table: VariableTable<M>,
    /// Per variable (table order): the states in which it may be set.
    pub(crate) settable: Vec<StateMask>,
    /// The table indices of the Real outputs, checked finite after every step.
    real_outputs: Vec<usize>,
    name: String,
    pub(crate) model: M,
    pub(crate) clock: Clock,
    logging: Logging,
    initial_logging: Logging,
    resource_dir: Option<std::path::PathBuf>,
    messages: Vec<LogMessage>,
}

/// `fmi2Type`: `fmi2ModelExchange = 0`, `fmi2CoSimulation = 1`.
pub const FMI2_CO_SIMULATION: i32 = 1;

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
        let real_outputs = table
            .variables()
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output && matches!(v.kind, Kind::Real(_)))
            .map(|(i, _)| i)
            .collect();
        let mut inst = Instance {
            model: M::new(),
            table,
            settable,
            real_outputs,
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
                Err(why) => inst.warn(format!(
                    "fmi2Instantiate: resource location `{loc}` ignored: {why}"
                )),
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
    /// discarded step; a value a setter refused leaves the state as it was), and return
    /// its status.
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
                (
                    Status::Discard,
                    FmiError::Model {
                        error: ModelError::StepFailed { .. },
                        ..
                    },
                ) => self.clock.state = FmiState::StepFailed,
                // A refused value (`fmi2Discard` from a setter), an unavailable status:
                // nothing changed, the instance stays where it was.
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
        let tolerance = tolerance.and_then(|tol| self.supported_tolerance(tol));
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
        self.clock.end_limit = end_limit(stop_time);
        Ok(())
    }

    /// The tolerance of `fmi2SetupExperiment` the model gets: `tol` clamped into
    /// [`FmuModel::tolerance_range`], or none for NaN (the model's own `rtol` stays); a
    /// changed or ignored tolerance is a warning (the call returns `fmi2Warning`).
    fn supported_tolerance(&mut self, tol: f64) -> Option<f64> {
        let (lo, hi) = M::tolerance_range();
        let used = (!tol.is_nan()).then(|| tol.clamp(lo, hi));
        match used {
            Some(u) if u == tol => {}
            Some(u) => self.warn(format!(
                "fmi2SetupExperiment: tolerance {tol:e} is outside the supported range [{lo:e}, {hi:e}]; {u:e} is used"
            )),
            None => self.warn(format!(
                "fmi2SetupExperiment: tolerance {tol} is not a number; ignored (the model's own tolerance is used)"
            )),
        }
        used
    }

    /// Queue a warning (always forwarded; the call that queued it returns `fmi2Warning`
    /// if it succeeds).
    #[cold]
    fn warn(&mut self, text: String) {
        self.messages.push(LogMessage {
            status: Status::Warning,
            category: "logStatusWarning",
            text,
        });
    }

    /// Whether a warning is queued (see [`warn`](Self::warn)).
    pub fn has_warning(&self) -> bool {
        self.messages.iter().any(|m| m.status == Status::Warning)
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
        // Derived quantities: every Real the model now shows (outputs, calculated
        // parameters, ...) must be finite, or the parameters are outside its domain.
        let vars = self.table.variables();
        for v in vars {
            if let Kind::Real(r) = &v.kind {
                let x = (r.get)(&self.model);
                if !x.is_finite() {
                    return Err(non_finite_value(f, v.name, x, self.clock.time));
                }
            }
        }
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
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        let f = Function::DoStep;
        self.guard(f)?;
        self.log_call(move || {
            format!("fmi2DoStep(currentCommunicationPoint = {t}, communicationStepSize = {h})")
        });
        if !self.step_accepted(t, h) {
            self.step_arguments(t, h)?;
        }
        self.step(t, h)
    }

    /// [`do_step`](Self::do_step) when the state allows it, nothing is to be logged and
    /// the arguments pass [`step_accepted`](Self::step_accepted): the step's result.
    /// `None` otherwise, with nothing changed: `do_step` then logs the call or tells why
    /// it is refused. The ABI's path for the usual call, inlined into it.
    #[inline(always)]
    pub(crate) fn do_step_quick(&mut self, t: f64, h: f64) -> Option<Result<(), FmiError>> {
        if !(Function::DoStep.allowed().contains(self.clock.state)
            && !self.logging.on
            && self.step_accepted(t, h))
        {
            return None;
        }
        Some(self.step(t, h))
    }

    /// The conditions of [`step_arguments`](Self::step_arguments) in three float
    /// comparisons (each false for a NaN); only a rejected step pays for finding out which
    /// one failed. The others follow: `t` is finite (an infinite `t` makes `t + h` infinite
    /// or not later than `t`), so `t + h > t` means `h > 0`, and `t + h` finite means `h`
    /// finite. `t` at the instance time exactly (the usual call: the importer's time is
    /// the sum of the same steps) is one comparison, any other `t` is checked against the
    /// slack; `t + h` finite and not beyond the stop time is one comparison with the
    /// clock's [`end_limit`] (`end > t` excludes an `end` of -inf).
    #[inline(always)]
    fn step_accepted(&self, t: f64, h: f64) -> bool {
        let now = self.clock.time;
        let end = t + h;
        (t == now || (t - now).abs() <= slack(now)) && end > t && end <= self.clock.end_limit
    }

    /// The step of `fmi2DoStep(t, h)`, its arguments checked: the model's step, then its
    /// outputs checked finite; the time moves to `t + h`.
    #[inline(always)]
    fn step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        match self.model_log_call(|m, log| m.do_step(t, h, log)) {
            Ok(()) => {
                let end = t + h;
                self.clock.time = end;
                self.outputs_finite(Function::DoStep)?;
                self.clock.last_successful_time = end;
                Ok(())
            }
            Err(error) => Err(self.step_failed(error)),
        }
    }

    /// Every Real output finite after a step (else the step is refused with the first
    /// that is not, named): the model's own quick check if it has one
    /// ([`FmuModel::outputs_finite`]), else each output read through the table.
    #[inline]
    fn outputs_finite(&self, f: Function) -> Result<(), FmiError> {
        if self.model.outputs_finite() == Some(true) {
            return Ok(());
        }
        self.first_non_finite_output(f)
    }

    /// Each Real output read through the table; the error of the first that is not finite.
    #[inline(never)]
    fn first_non_finite_output(&self, f: Function) -> Result<(), FmiError> {
        let vars = self.table.variables();
        for &i in &self.real_outputs {
            if let Kind::Real(r) = &vars[i].kind {
                let x = (r.get)(&self.model);
                if !x.is_finite() {
                    return Err(non_finite_value(f, vars[i].name, x, self.clock.time));
                }
            }
        }
        Ok(())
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
        let end = t + h;
        if !end.is_finite() {
            return Err(FmiError::InvalidArgument {
                function: f.name(),
                message: format!("the step's end time {t} + {h} = {end} is not representable"),
            });
        }
        if end <= t {
            return Err(FmiError::InvalidArgument {
                function: f.name(),
                message: format!(
                    "communicationStepSize {h:e} does not advance the time {t} (t + h == t in double precision)"
                ),
            });
        }
        let now = self.clock.time;
        let diff = t - now;
        if diff.abs() > slack(now) {
            return Err(FmiError::Discontinuity {
                expected: now,
                got: t,
                diff,
            });
        }
        if let Some(stop) = self.clock.stop_time {
            if end > stop + slack(stop) {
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
}

/// The `fmi2DoStep` time slack at the finite time `x`: [`STEP_SLACK`] `* max(1, |x|)`.
#[inline(always)]
fn slack(x: f64) -> f64 {
    let a = x.abs();
    STEP_SLACK * if a > 1.0 { a } else { 1.0 }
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

fn status_kind(f: Function, kind: i32) -> Result<StatusKind, FmiError> {
    StatusKind::from_c(kind).ok_or_else(|| FmiError::InvalidArgument {
        function: f.name(),
        message: format!("{kind} is not an fmi2StatusKind (0..=3)"),
    })
}

/// The directory of a `file:` resource location: `file:///abs`, `file:/abs` and
/// `file://localhost/abs`, percent-decoded.
pub fn resource_path(uri: &str) -> Result<std::path::PathBuf, ResourceLocationError> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| {
            uri.strip_prefix("file:/")
                .filter(|r| !r.starts_with('/'))
                .map(|r| format!("/{r}"))
        })
        .ok_or(ResourceLocationError::NotLocalFile)?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or(ResourceLocationError::PercentEscape { byte: i })?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).map_err(|_| ResourceLocationError::NotUtf8)?;
    Ok(std::path::PathBuf::from(s))
}
