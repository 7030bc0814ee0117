//! FMU states: a saved copy of an instance ([`Snapshot`]) and the `fmi2GetFMUstate`,
//! `fmi2SetFMUstate`, `fmi2FreeFMUstate` and (de)serialization methods of
//! [`Instance`].
//!
//! # Serialized form
//! `magic | format version | GUID | model state version | payload length | checksum |
//! payload`, all little-endian, checksum = FNV-1a 64 of everything else. The payload is
//! the instance's clock followed by the model's own state ([`FmuModel::save_state`]).
//! Reading checks every header field, the checksum and the exact length before the model
//! reads its part into a copy; the instance is not touched.
//!
//! The checksum catches accidents, not forgery: a buffer with a recomputed checksum can
//! carry anything. So every field is then validated as the calls that produce it would
//! have ([`validate_clock`], [`validate_model`]): the FMI state is one the instance can be
//! in, the times are finite and ordered as the setup and the steps make them, every
//! parameter and input goes through the table's checks and its own setter again (on a
//! scratch copy, so setters' side effects do not touch the loaded state), and the model
//! agrees with the FMI state about whether it is initialized; the model's
//! [`load_state`](FmuModel::load_state) checks what only it knows (its integration
//! state). A refusal names the field.

use crate::error::{FmiError, SerializedStateError as E};
use crate::hash::fnv1a_64;
use crate::instance::{end_limit, Clock, Instance};
use crate::model::{FmuModel, StateReader, StateWriter};
use crate::state::{FmiState, Function};
use crate::status::ModelError;
use crate::table::VariableTable;
use crate::variable::Kind;

/// A saved FMU state (`fmi2GetFMUstate`).
#[derive(Debug, Clone)]
pub struct Snapshot<M> {
    clock: Clock,
    model: M,
}

/// Magic of a serialized FMU state.
pub const STATE_MAGIC: [u8; 8] = *b"FMU2STAT";
/// Version of the serialized-state container format.
pub const STATE_FORMAT_VERSION: u32 = 1;

impl<M: FmuModel> Instance<M> {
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
        let bad = FmiError::BadSerializedState;
        let mut r = StateReader::new(bytes);
        let corrupt = |e: ModelError| bad(E::Corrupt(e));
        let mut magic = [0u8; 8];
        for b in &mut magic {
            *b = r.u8().map_err(corrupt)?;
        }
        if magic != STATE_MAGIC {
            return Err(bad(E::BadMagic));
        }
        let version = r.u32().map_err(corrupt)?;
        if version != STATE_FORMAT_VERSION {
            return Err(bad(E::FormatVersion {
                found: version,
                expected: STATE_FORMAT_VERSION,
            }));
        }
        let glen = r.u32().map_err(corrupt)? as usize;
        if glen > r.remaining() {
            return Err(bad(E::GuidLength { length: glen }));
        }
        let guid = &bytes[r.pos..r.pos + glen];
        r.pos += glen;
        if guid != self.table.guid().as_bytes() {
            return Err(bad(E::OtherModel {
                found: String::from_utf8_lossy(guid).into_owned(),
                expected: self.table.guid().to_owned(),
            }));
        }
        let model_version = r.u32().map_err(corrupt)?;
        if model_version != M::STATE_VERSION {
            return Err(bad(E::ModelStateVersion {
                found: model_version,
                expected: M::STATE_VERSION,
            }));
        }
        let plen = r.u64().map_err(corrupt)?;
        let header_end = r.pos;
        let sum = r.u64().map_err(corrupt)?;
        if plen != r.remaining() as u64 {
            return Err(bad(E::PayloadLength {
                declared: plen,
                present: r.remaining(),
            }));
        }
        let payload = &bytes[r.pos..];
        if checksum(&bytes[..header_end], payload) != sum {
            return Err(bad(E::Checksum));
        }
        let mut p = StateReader::new(payload);
        let state_byte = p.u8().map_err(corrupt)?;
        let state = FmiState::from_u8(state_byte)
            .filter(|s| RESTORABLE.contains(s))
            .ok_or(bad(E::InstanceState(state_byte)))?;
        let time = p.f64().map_err(corrupt)?;
        let start_time = p.f64().map_err(corrupt)?;
        let stop_time = p.opt_f64().map_err(corrupt)?;
        let clock = Clock {
            state,
            time,
            start_time,
            stop_time,
            end_limit: end_limit(stop_time),
            last_successful_time: p.f64().map_err(corrupt)?,
            terminated: p.bool().map_err(corrupt)?,
        };
        validate_clock(&clock).map_err(bad)?;
        let mut model = self.model.clone();
        model.load_state(&mut p).map_err(corrupt)?;
        if p.remaining() != 0 {
            return Err(bad(E::TrailingBytes(p.remaining())));
        }
        validate_model(&self.table, &model, clock.state).map_err(bad)?;
        Ok(Snapshot { clock, model })
    }
}

/// The FMI states a saved state may restore: those the instance can be in when
/// `fmi2GetFMUstate` is called. Never `stepInProgress` or `stepCanceled` (steps are
/// synchronous, so the instance is never in them), nor `fatal` (where no FMU-state call
/// is allowed).
const RESTORABLE: [FmiState; 6] = [
    FmiState::Instantiated,
    FmiState::InitializationMode,
    FmiState::StepComplete,
    FmiState::StepFailed,
    FmiState::Terminated,
    FmiState::Error,
];

/// The clock as `fmi2SetupExperiment`, the steps and `fmi2Terminate` make it: finite
/// times with `startTime ≤ lastSuccessfulTime ≤ time`, a stop time (if any) finite and
/// `≥ startTime`, the terminated flag set exactly in `terminated` (or in `error` entered
/// from there).
fn validate_clock(c: &Clock) -> Result<(), E> {
    let field = |field: &'static str, value: f64, rule: &'static str| {
        Err(E::Field {
            field,
            value: value.to_string(),
            rule: rule.to_owned(),
        })
    };
    if !c.start_time.is_finite() {
        return field("startTime", c.start_time, "must be finite");
    }
    if !(c.time.is_finite() && c.time >= c.start_time) {
        return field("time", c.time, "must be finite and >= startTime");
    }
    if !(c.last_successful_time.is_finite()
        && c.last_successful_time >= c.start_time
        && c.last_successful_time <= c.time)
    {
        return field(
            "lastSuccessfulTime",
            c.last_successful_time,
            "must be finite and in [startTime, time]",
        );
    }
    if let Some(stop) = c.stop_time {
        if !(stop.is_finite() && stop >= c.start_time) {
            return field("stopTime", stop, "must be finite and >= startTime");
        }
    }
    let terminated_ok = match c.state {
        FmiState::Terminated => c.terminated,
        FmiState::Error => true,
        _ => !c.terminated,
    };
    if !terminated_ok {
        return Err(E::Field {
            field: "terminated",
            value: c.terminated.to_string(),
            rule: format!("does not go with the instance state {}", c.state),
        });
    }
    Ok(())
}

/// The loaded model as the setters and initialization would leave it: every variable
/// with a setter (parameters and inputs) holds a value the table accepts (finite and in
/// `[min, max]`, an item of its enumeration) and its setter accepts (applied again on a
/// scratch copy), except that an input taking derivatives need only be finite (it may
/// have been extrapolated past its range); and the model is initialized exactly when
/// the FMI state says so.
fn validate_model<M: FmuModel>(
    table: &VariableTable<M>,
    model: &M,
    state: FmiState,
) -> Result<(), E> {
    let mut scratch = model.clone();
    for v in table.variables() {
        let field = |value: String, rule: String| E::Field {
            field: v.name,
            value,
            rule,
        };
        let applied = match &v.kind {
            Kind::Real(r) => match r.set {
                Some(set) => {
                    let x = (r.get)(model);
                    if !x.is_finite() {
                        return Err(field(x.to_string(), "must be finite".into()));
                    }
                    // An input that takes a derivative (fmi2SetRealInputDerivatives) holds
                    // where its extrapolation has reached, which may leave the range the
                    // setter enforces on the values it is given: finite is the rule there
                    // (the model checks the rest of its saved input).
                    if r.set_derivative.is_some() {
                        continue;
                    }
                    if r.min.is_some_and(|lo| x < lo) || r.max.is_some_and(|hi| x > hi) {
                        let (lo, hi) = (
                            r.min.unwrap_or(f64::NEG_INFINITY),
                            r.max.unwrap_or(f64::INFINITY),
                        );
                        return Err(field(x.to_string(), format!("must lie in [{lo}, {hi}]")));
                    }
                    set(&mut scratch, x).map_err(|e| (x.to_string(), e))
                }
                None => Ok(()),
            },
            Kind::Integer(i) => match i.set {
                Some(set) => {
                    let x = (i.get)(model);
                    if i.min.is_some_and(|lo| x < lo) || i.max.is_some_and(|hi| x > hi) {
                        let (lo, hi) = (i.min.unwrap_or(i32::MIN), i.max.unwrap_or(i32::MAX));
                        return Err(field(x.to_string(), format!("must lie in [{lo}, {hi}]")));
                    }
                    set(&mut scratch, x).map_err(|e| (x.to_string(), e))
                }
                None => Ok(()),
            },
            Kind::Enumeration(e) => match e.set {
                Some(set) => {
                    let x = (e.get)(model);
                    if !e.declared_type.contains(x) {
                        let rule = format!("is not an item of {}", e.declared_type.name);
                        return Err(field(x.to_string(), rule));
                    }
                    set(&mut scratch, x).map_err(|err| (x.to_string(), err))
                }
                None => Ok(()),
            },
            Kind::Boolean(b) => match b.set {
                Some(set) => {
                    let x = (b.get)(model);
                    set(&mut scratch, x).map_err(|e| (x.to_string(), e))
                }
                None => Ok(()),
            },
            Kind::String(s) => match s.set {
                Some(set) => {
                    let x = (s.get)(model).to_owned();
                    set(&mut scratch, &x).map_err(|e| (x.clone(), e))
                }
                None => Ok(()),
            },
        };
        if let Err((value, error)) = applied {
            return Err(field(value, format!("refused by its setter: {error}")));
        }
    }
    let expected = match state {
        FmiState::Instantiated | FmiState::InitializationMode => Some(false),
        FmiState::StepComplete | FmiState::StepFailed | FmiState::Terminated => Some(true),
        // `error` is entered from any state.
        _ => None,
    };
    if let (Some(want), Some(is)) = (expected, model.initialized()) {
        if want != is {
            return Err(E::Field {
                field: "model",
                value: if is { "initialized" } else { "not initialized" }.to_owned(),
                rule: format!("does not go with the instance state {state}"),
            });
        }
    }
    Ok(())
}

fn checksum(header: &[u8], payload: &[u8]) -> u64 {
    let mut all = Vec::with_capacity(header.len() + payload.len());
    all.extend_from_slice(header);
    all.extend_from_slice(payload);
    fnv1a_64(&all)
}
