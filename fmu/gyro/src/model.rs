//! The exported model's state ([`EigenGyro`]) and the typed accessors the variable table
//! calls: inputs staged before initialization and set on the [`Gyro`] after, outputs
//! cached per communication point, parameters staged in the library's [`Config`] by
//! their contract entry, calculated parameters from the calibration.

use fmu::ModelError;
use gyro::contract::{Calculated, Entry, Input};
use gyro::{Config, Gyro, Inputs, Outputs};
use std::cell::Cell;

/// The exported model.
#[derive(Debug, Clone)]
pub struct EigenGyro {
    /// Parameters and input start values, staged before initialization.
    pub(crate) config: Config,
    /// Input derivatives staged before initialization.
    pub(crate) d_inputs: Inputs,
    /// `Some` after initialization.
    pub(crate) gyro: Option<Gyro>,
    /// Outputs at the current time, computed on the first get after a change (a step or an
    /// input set), so an importer pays for them once per communication point; a get reads
    /// one field of them in place.
    outputs: Cell<Outputs>,
    /// Whether `outputs` are those of the current state and inputs.
    outputs_fresh: Cell<bool>,
}

impl EigenGyro {
    /// A model with the contract's start values, not initialized.
    pub(crate) fn with_defaults() -> Self {
        EigenGyro {
            config: Config::default(),
            d_inputs: Inputs::ZERO,
            gyro: None,
            outputs: Cell::new(Outputs::default()),
            outputs_fresh: Cell::new(false),
        }
    }

    /// The outputs at the current time (all zero before initialization).
    #[inline]
    pub(crate) fn outputs(&self) -> Outputs {
        if !self.outputs_fresh.get() {
            self.outputs.set(
                self.gyro
                    .as_ref()
                    .map_or_else(Outputs::default, Gyro::outputs),
            );
            self.outputs_fresh.set(true);
        }
        // Inlined into each getter, this copy is a load of the one field it reads.
        self.outputs.get()
    }

    /// The inputs in effect (the gyro's after initialization, the staged ones before).
    #[inline]
    pub(crate) fn inputs(&self) -> Inputs {
        self.gyro
            .as_ref()
            .map_or(self.config.inputs, |g| *g.inputs())
    }

    /// Forget the cached outputs (the state or an input changed).
    #[inline]
    pub(crate) fn refresh(&mut self) {
        self.outputs_fresh.set(false);
    }

    /// Set one input: staged before initialization; on the gyro after (validated against
    /// the contract's range, leaving everything unchanged on error). Setting an input
    /// clears its derivative only. Inlined into each input's setter, where `which` is a
    /// constant.
    #[inline]
    pub(crate) fn set_input(&mut self, which: Input, v: f64) -> Result<(), ModelError> {
        match &mut self.gyro {
            None => self.stage_input(which, v),
            Some(g) => match g.set_input(which, v) {
                Ok(()) => {
                    self.refresh();
                    Ok(())
                }
                Err(e) => Err(invalid(which.name(), v, e)),
            },
        }
    }

    /// [`set_input`](Self::set_input) before initialization (out of line: not the
    /// stepping loop's path).
    #[inline(never)]
    fn stage_input(&mut self, which: Input, v: f64) -> Result<(), ModelError> {
        which.check(v).map_err(|e| invalid(which.name(), v, e))?;
        *self.config.inputs.field_mut(which) = v;
        *self.d_inputs.field_mut(which) = 0.0;
        Ok(())
    }

    /// Set the first time derivative of one input (staged before initialization).
    #[inline]
    pub(crate) fn set_input_derivative(&mut self, which: Input, v: f64) {
        match &mut self.gyro {
            None => *self.d_inputs.field_mut(which) = v,
            // Finite by the layer's checks; a failure leaves the derivative unchanged.
            Some(g) => {
                let _ = g.set_input_derivative(which, v);
            }
        }
    }

    /// Stage a parameter, checked against its contract entry (parameters are set before
    /// initialization only; the layer enforces that).
    pub(crate) fn set_param(&mut self, entry: &'static Entry, v: f64) -> Result<(), ModelError> {
        self.config
            .set_entry(entry, v)
            .map_err(|e| invalid(entry.name, v, e))
    }

    /// A staged parameter's value.
    pub(crate) fn param(&self, entry: &'static Entry) -> f64 {
        self.config.value(entry.slot)
    }

    /// A calculated parameter: from the calibration after initialization; before it,
    /// the staged coefficient and gain inputs and a zero scale factor.
    pub(crate) fn calculated(&self, which: Calculated) -> f64 {
        match &self.gyro {
            Some(g) => gyro::config::calculated(g.calibration(), which),
            None => match which {
                Calculated::AppliedAlphaIn => self.config.inputs.alpha_in,
                Calculated::AppliedAlphaOut => self.config.inputs.alpha_out,
                Calculated::AppliedTuningGain => self.config.inputs.tuning_gain,
                Calculated::ScaleFactor => 0.0,
            },
        }
    }
}

/// A refused value, with the library's reason (which names the variable and its range).
#[cold]
#[inline(never)]
pub(crate) fn invalid(name: &'static str, v: f64, e: gyro::GyroError) -> ModelError {
    ModelError::invalid(name, v, e.to_string())
}
