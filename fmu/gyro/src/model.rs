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
    /// Whether the sum of the real `outputs` is finite ([`sum_is_finite`]), found out on
    /// the value before it is cached ([`cache`](Self::cache), the one writer of both).
    outputs_sum_finite: Cell<bool>,
    /// The budget of one `fmi2DoStep` (the parameter `max_internal_steps`).
    pub(crate) max_internal_steps: i32,
}

/// Default of `max_internal_steps`: the gyro's default work budget (a step that runs out
/// of it returns within about 0.2 s on a 2020s x86-64 core, whatever the configuration).
pub(crate) const DEFAULT_MAX_INTERNAL_STEPS: i32 =
    gyro::closed_loop::DEFAULT_MAX_INTERNAL_STEPS as i32;

impl EigenGyro {
    /// A model with the contract's start values, not initialized.
    pub(crate) fn with_defaults() -> Self {
        EigenGyro {
            config: Config::default(),
            d_inputs: Inputs::ZERO,
            gyro: None,
            outputs: Cell::new(Outputs::default()),
            outputs_fresh: Cell::new(false),
            outputs_sum_finite: Cell::new(true),
            max_internal_steps: DEFAULT_MAX_INTERNAL_STEPS,
        }
    }

    /// The outputs at the current time (all zero before initialization).
    #[inline]
    pub(crate) fn outputs(&self) -> Outputs {
        if !self.outputs_fresh.get() {
            self.compute_outputs();
        }
        // Inlined into each getter, this copy is a load of the one field it reads.
        self.outputs.get()
    }

    /// Compute and cache the outputs (out of line: a get after a step reads the outputs the
    /// step cached; only the first get after an input set comes here).
    #[cold]
    #[inline(never)]
    fn compute_outputs(&self) {
        self.cache(
            self.gyro
                .as_ref()
                .map_or_else(Outputs::default, Gyro::outputs),
        );
    }

    /// Cache `o`, the outputs of the current state and inputs, with whether their sum is
    /// finite (read from `o` before it is stored, not from the cache after).
    #[inline(always)]
    fn cache(&self, o: Outputs) {
        self.outputs_sum_finite.set(sum_is_finite(&o));
        self.outputs.set(o);
        self.outputs_fresh.set(true);
    }

    /// Whether every Real output is finite: each is a field of [`Outputs`] (computed once
    /// per step and input change, as the next get would), so one look at them tells. The
    /// look is [`sum_is_finite`] (one sum, taken when they were cached), and
    /// [`Outputs::all_finite`] only when the sum is not finite (an output that is not, or
    /// finite outputs whose sum overflows).
    #[inline]
    pub(crate) fn outputs_finite(&self) -> bool {
        if !self.outputs_fresh.get() {
            self.compute_outputs();
        }
        self.outputs_sum_finite.get() || self.each_output_finite()
    }

    /// [`Outputs::all_finite`] of the outputs, out of line: only when their sum is not
    /// finite.
    #[cold]
    #[inline(never)]
    fn each_output_finite(&self) -> bool {
        self.outputs().all_finite()
    }

    /// Advance the initialized gyro by `h` within the step budget and cache its outputs
    /// at the end; `None` before initialization.
    #[inline]
    pub(crate) fn advance(&mut self, h: f64) -> Option<Result<(), gyro::GyroError>> {
        let g = self.gyro.as_mut()?;
        if let Err(e) = g.advance_within(h, self.max_internal_steps as u64) {
            return Some(Err(e));
        }
        let o = g.outputs();
        self.cache(o);
        Some(Ok(()))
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

/// Whether the sum of the real outputs ([`Outputs::reals`]) is finite, which it is only
/// when each of them is: an infinity makes it infinite or NaN, a NaN makes it NaN (finite
/// outputs whose sum overflows make it infinite too: [`Outputs::all_finite`] then tells).
#[inline]
pub(crate) fn sum_is_finite(o: &Outputs) -> bool {
    let r = o.reals();
    // Two running sums of alternate outputs (in declaration order, which is how they lie
    // in memory): two independent chains, which the compiler may pack into one vector.
    let (mut a, mut b) = (r[0], r[1]);
    for k in 1..6 {
        a += r[2 * k];
        b += r[2 * k + 1];
    }
    let sum = a + b + r[12];
    // `0 · sum` is 0 for a finite sum and NaN for an infinite or NaN one (a test of it
    // compiles to fewer instructions than `is_finite`'s).
    !(0.0 * sum).is_nan()
}

/// A refused value, with the library's reason (which names the variable and its range).
#[cold]
#[inline(never)]
pub(crate) fn invalid(name: &'static str, v: f64, e: gyro::GyroError) -> ModelError {
    ModelError::invalid(name, v, e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::VARIABLES;

    /// The inputs promise the layer that their setter clears their derivative
    /// (`setter_clears_derivative`: the layer then skips its hook after a set): before
    /// initialization (staged) and after it (on the gyro), every input's setter leaves no
    /// derivative behind, and every input with a derivative hook makes that promise.
    #[test]
    fn every_input_setter_clears_its_derivative() {
        let mut inputs = 0;
        for v in &VARIABLES {
            let fmu::Kind::Real(r) = &v.kind else {
                continue;
            };
            let (Some(hook), Some(set), Some(start)) = (r.set_derivative, r.set, r.start) else {
                continue;
            };
            assert!(r.setter_clears_derivative, "{} does not promise it", v.name);
            inputs += 1;
            let mut m = EigenGyro::with_defaults();
            hook(&mut m, 1.0);
            assert_ne!(
                m.d_inputs,
                Inputs::ZERO,
                "{}: the hook stages nothing",
                v.name
            );
            assert!(set(&mut m, start).is_ok());
            assert_eq!(m.d_inputs, Inputs::ZERO, "{} before initialization", v.name);
            let g = Gyro::new(m.config.gyro.clone(), m.config.inputs);
            m.gyro = Some(g.unwrap_or_else(|e| panic!("the defaults initialize: {e}")));
            hook(&mut m, 1.0);
            let after = |m: &EigenGyro| m.gyro.as_ref().map(|g| *g.input_derivatives());
            assert_ne!(
                after(&m),
                Some(Inputs::ZERO),
                "{}: the hook sets nothing",
                v.name
            );
            assert!(set(&mut m, start).is_ok());
            assert_eq!(
                after(&m),
                Some(Inputs::ZERO),
                "{} after initialization",
                v.name
            );
        }
        assert_eq!(inputs, 6, "the contract's six inputs");
    }

    /// The quick output check sees every Real output: each reads a field of `Outputs`
    /// (all NaN there makes each NaN), and a NaN in any field is caught.
    #[test]
    fn the_quick_output_check_covers_every_real_output() {
        let m = EigenGyro::with_defaults();
        let nan = Outputs {
            rate_estimate: f64::NAN,
            quadrature_estimate: f64::NAN,
            i_drive: f64::NAN,
            i_sense: f64::NAN,
            i_drive_amplitude: f64::NAN,
            i_sense_inphase: f64::NAN,
            i_sense_quadrature: f64::NAN,
            drive_frequency: f64::NAN,
            frequency_split: f64::NAN,
            pll_locked: false,
            rate_estimate_mean: f64::NAN,
            servo_state: f64::NAN,
            servo_tuning_gain: f64::NAN,
            servo_error: f64::NAN,
        };
        m.cache(nan);
        for v in &VARIABLES {
            if let (fmu::types::Causality::Output, fmu::Kind::Real(r)) = (v.causality, &v.kind) {
                assert!((r.get)(&m).is_nan(), "{} does not read Outputs", v.name);
            }
        }
        assert!(!m.outputs_finite());
        let fine = Outputs::default();
        m.cache(fine);
        assert!(m.outputs_finite());
        let fields: [fn(&mut Outputs) -> &mut f64; 13] = [
            |o| &mut o.rate_estimate,
            |o| &mut o.quadrature_estimate,
            |o| &mut o.i_drive,
            |o| &mut o.i_sense,
            |o| &mut o.i_drive_amplitude,
            |o| &mut o.i_sense_inphase,
            |o| &mut o.i_sense_quadrature,
            |o| &mut o.drive_frequency,
            |o| &mut o.frequency_split,
            |o| &mut o.rate_estimate_mean,
            |o| &mut o.servo_state,
            |o| &mut o.servo_tuning_gain,
            |o| &mut o.servo_error,
        ];
        for field in fields {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let mut o = fine;
                *field(&mut o) = bad;
                assert!(!sum_is_finite(&o));
                m.cache(o);
                assert!(!m.outputs_finite());
            }
        }
        // Finite outputs whose sum overflows: the sum is not finite, each output is.
        let mut huge = fine;
        for field in fields {
            *field(&mut huge) = f64::MAX;
        }
        assert!(!sum_is_finite(&huge) && huge.all_finite());
        m.cache(huge);
        assert!(
            m.outputs_finite(),
            "finite outputs whose sum overflows are finite"
        );
    }
}
