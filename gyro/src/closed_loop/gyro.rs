//! The closed-loop [`Gyro`]: initialization and calibration ([`Gyro::new`], [`Calibrated`]),
//! inputs and their derivatives, one communication step ([`Gyro::advance`]: the noise-grid
//! segments, the envelope fidelity's fast path, exponential substeps and adaptive fallback,
//! the carrier fidelity's integration, roll-back on failure; [`Gyro::advance_within`]: the
//! same with a work budget, charged by the `work` module); the outputs are in `outputs`.

use super::fast::{Context, FastPath, FastStats, IntervalNoise, Key};
use super::io::{Fidelity, GyroConfig, Input, Inputs, RTOL_RANGE};
use super::model::{
    CarrierLoopOde, EnvelopeOde, Mech, NoiseTerms, PilotStep, StepModel, CARRIER_DIM, ENVELOPE_DIM,
};
use super::work::{
    Work, CALL, FAST_BUILD, FAST_INTERVAL, PRODUCT, RAMPED_EVALUATION, SEGMENT, WORK_UNITS_PER_STEP,
};
use crate::analysis::OperatingPoint;
use crate::calibrate::calibrate_for;
use crate::device::{Eq2, Gyroscope, Setting};
use crate::electrodes::planar_virtual;
use crate::electronics::{idx, nco_phase_wrap, Electronics, Loop, PllGains};
use crate::error::{GyroError, Rule};
use crate::noise_model::{force_factor, Held, NoiseBank};
use crate::params::DeviceParams;
use crate::servo::ServoDesign;
use solver::ode::exponential::{ExponentialEuler, ExponentialStats, Operator};
use solver::ode::{Dop853, Integrator, OdeError, OdeSystem, Options, StepMemory, Tolerance};
use solver::subnormal::FlushSubnormals;
use std::f64::consts::TAU;

/// Longest exponential substep of the envelope fidelity (s).
const ENVELOPE_SUBSTEP_MAX: f64 = 1e-3;

/// Most attempted integrator steps in one call of the adaptive integrator, whatever the
/// budget of the communication step ([`Options`]' default).
const INTEGRATOR_MAX_STEPS: usize = 1_000_000;

/// The exponential substeps of a segment of length `hs`: their number and length.
#[inline]
fn exponential_substeps(hs: f64) -> (usize, f64) {
    // hs ≤ the longest substep: hs / max ≤ 1 (rounding is monotonic), one substep of hs /
    // 1 = hs, as below, without the libm call.
    if hs <= ENVELOPE_SUBSTEP_MAX {
        return (1, hs);
    }
    let n = (hs / ENVELOPE_SUBSTEP_MAX).ceil().max(1.0);
    (n as usize, hs / n)
}

/// Values fixed at initialization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibrated {
    /// The eigenmode coefficients and tuning gain in use at initialization (with
    /// `auto_align`, for the whole run).
    pub setting: Setting,
    /// Scale factor: in-phase sense current per rad/s (A s/rad).
    pub scale_factor: f64,
    /// Drive resonance at initialization (rad/s).
    pub omega_lock: f64,
    /// NCO centre frequency (rad/s).
    pub omega_center: f64,
    /// PLL gains.
    pub gains: PllGains,
    /// Steady pickoff amplitude at initialization (A).
    pub drive_amplitude: f64,
    /// In-phase sense current at zero rate at initialization (A): the interface's bias
    /// trim, subtracted from the rate estimate (the zero-rate output of the feedthrough and
    /// of the coefficient grid, as calibrated at start; what it does afterwards, e.g. with
    /// temperature, stays in the estimate).
    pub bias_current: f64,
    /// The mode-matching servo's constants (`None` with the servo off).
    pub servo: Option<ServoDesign>,
}

/// The closed-loop gyroscope: parameters, state, and both fidelities.
#[derive(Debug, Clone)]
pub struct Gyro {
    pub(super) config: GyroConfig,
    pub(super) gyro: Gyroscope,
    pub(super) cal: Calibrated,
    pub(super) inputs: Inputs,
    pub(super) d_inputs: Inputs,
    pub(super) time: f64,
    pub(super) phase_anchor: f64,
    /// Mean filtered sense currents `(I_s, Q_s)` over the last communication step (A); at
    /// time 0 the initial values.
    pub(super) step_mean: [f64; 2],
    /// The servo: its correction `δg` to the tuning gain, its last lock-in output (A), and
    /// the pilot phase at the current time in `[0, 2π)` (all 0 with the servo off).
    pub(super) servo: ServoState,
    pub(super) state: [f64; CARRIER_DIM],
    pub(super) integrator: Dop853,
    pub(super) propagator: ExponentialEuler<ENVELOPE_DIM>,
    pub(super) exponential: bool,
    pub(super) noise: Option<NoiseSlot>,
    /// The step's device matrices for the last temperature and setting seen by
    /// [`advance`](Self::advance) (derived data: not serialized, rebuilt on demand).
    pub(super) mech_cache: Option<MechCache>,
    /// What the current communication step may still spend (not serialized: set at the
    /// start of every step).
    pub(super) work: Work,
    /// The envelope fidelity's held-coefficient fast path (its operators are derived data:
    /// not serialized, rebuilt bit for bit from their keys).
    pub(super) fast: FastPath,
    /// The electronics constants of a step (derived from the configuration and calibration).
    pub(super) electronics: Loop,
}

/// The servo's state between steps (see [`Gyro`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct ServoState {
    pub(super) gain: f64,
    pub(super) error: f64,
    pub(super) phase: f64,
}

/// The noise generator and a copy of it for rolling back a failed step. Boxed, so a step
/// moves two pointers rather than the generator, and the copy is refreshed in place (no
/// allocation per step).
#[derive(Debug, Clone)]
pub(super) struct NoiseSlot {
    pub(super) bank: Box<NoiseBank>,
    pub(super) backup: Box<NoiseBank>,
}

impl NoiseSlot {
    pub(super) fn new(bank: NoiseBank) -> Self {
        NoiseSlot {
            backup: Box::new(bank.clone()),
            bank: Box::new(bank),
        }
    }
}

/// The Brownian force noise needs a positive definite damping matrix: the error naming the
/// damping parameters of `device`.
#[cold]
fn brownian_damping(device: &DeviceParams) -> GyroError {
    GyroError::Inconsistent {
        name: "cross_damping_ppm",
        value: device.cross_damping_ppm,
        other: "q_mismatch_ppm",
        other_value: device.q_mismatch_ppm,
        rule: Rule::BrownianDamping,
    }
}

/// The tuning loop closed through the pickoff feedthrough must keep a positive return
/// difference `1 − C_fp g k_ref / η_d²` ([`DeviceModel::feedthrough`](crate::device::DeviceModel::feedthrough)).
fn check_feedback_loop(eq: &Eq2, s: &Setting, cfp: f64) -> Result<(), GyroError> {
    let one_minus = 1.0 - cfp * s.tuning_gain * eq.k_ref / (eq.eta_d * eq.eta_d);
    if one_minus > 0.0 && one_minus.is_finite() {
        Ok(())
    } else {
        Err(GyroError::Inconsistent {
            name: "tuning_gain",
            value: s.tuning_gain,
            other: "feedthrough_pickoff",
            other_value: cfp,
            rule: Rule::FeedbackLoopStable,
        })
    }
}

/// Device matrices (and the Brownian force factor) at one temperature and setting.
#[derive(Debug, Clone, Copy)]
pub(super) struct MechCache {
    pub(super) temperature: f64,
    pub(super) setting: Setting,
    pub(super) mech: Mech,
    pub(super) force_l: [[f64; 2]; 2],
    /// `mech.split_hz()`.
    pub(super) split_hz: f64,
}

impl Gyro {
    /// Initialize at time 0 with the given inputs (see the module docs).
    pub fn new(config: GyroConfig, inputs: Inputs) -> Result<Gyro, GyroError> {
        let gyro = Gyroscope::new(config.device)?;
        config.electronics.validate(config.device.f0)?;
        config.noise.validate()?;
        config.servo.validate()?;
        GyroError::check_range("rtol", config.rtol, RTOL_RANGE)?;
        inputs.validate()?;
        if inputs.drive_voltage <= 0.0 {
            return Err(GyroError::NoDriveAtStart {
                value: inputs.drive_voltage,
            });
        }
        let el = config.electronics;
        let model = gyro.model(inputs.temperature)?;
        let cal = calibrate_for(&model, &el.resolution())?;
        let setting = el.applied_setting(cal.setting, inputs.requested_setting());
        let op = OperatingPoint::new(&model, setting, &cal)?;
        let cond = inputs.conditions(&el);
        let scale_factor = op.scale_factor(&cond)?;
        if !(scale_factor.is_finite() && scale_factor != 0.0) {
            return Err(GyroError::NoScaleFactor {
                value: scale_factor,
            });
        }
        let p = gyro.params();
        let omega_center = TAU * p.f0 * p.frequency_factor(inputs.temperature);
        let tau = 2.0 * p.quality_factor / omega_center;
        let gains = PllGains::design(el.pll_bandwidth_hz, tau);
        let drive_amplitude = op.pickoff.norm() * inputs.drive_voltage;
        let bias_current = op.zero_rate_output(&cond).0;
        let servo = if config.servo.active() {
            if config.fidelity != Fidelity::Envelope {
                return Err(GyroError::ServoNeedsEnvelope);
            }
            let q_sense = p.derived(inputs.temperature).q_modes[cal.sense_mode];
            Some(crate::servo::design(
                &model,
                &cal,
                setting,
                &config.servo,
                inputs.drive_voltage,
                el.sense_phase_deg,
                el.lpf_cutoff_hz,
                q_sense,
            )?)
        } else {
            None
        };
        let cal_out = Calibrated {
            setting,
            scale_factor,
            omega_lock: op.omega_drive,
            omega_center,
            gains,
            drive_amplitude,
            bias_current,
            servo,
        };

        // Steady operating point (also the scale of every state for the tolerances).
        let vd = inputs.drive_voltage;
        let resp = op.resonator.response(op.omega_drive, inputs.rate)?;
        let x: Vec<(f64, f64)> = resp
            .displacement
            .iter()
            .map(|z| (z.re * vd, z.im * vd))
            .collect();
        let w = op.omega_drive;
        let dphasor = (resp.pickoff.re * vd, resp.pickoff.im * vd);
        let (sr, si) = {
            let (c, s) = (
                el.sense_phase_deg.to_radians().cos(),
                el.sense_phase_deg.to_radians().sin(),
            );
            let (a, b) = (resp.sense.re * vd, resp.sense.im * vd);
            (a * c + b * s, b * c - a * s)
        };
        let mut state = [0.0; CARRIER_DIM];
        if el.start_locked {
            state[idx::DRIVE] = dphasor.0;
            state[idx::DRIVE + 1] = dphasor.1;
            state[idx::SENSE] = sr;
            state[idx::SENSE + 1] = si;
            state[idx::HP] = sr;
            state[idx::Z] = w - omega_center;
            match config.fidelity {
                Fidelity::Envelope => {
                    state[idx::MECH] = x[0].0;
                    state[idx::MECH + 1] = x[0].1;
                    state[idx::MECH + 2] = x[1].0;
                    state[idx::MECH + 3] = x[1].1;
                }
                Fidelity::Carrier => {
                    // q = Re(X e^{jφ}), v = Re(jωX e^{jφ}) at φ = 0.
                    state[idx::MECH] = x[0].0;
                    state[idx::MECH + 1] = x[1].0;
                    state[idx::MECH + 2] = -w * x[0].1;
                    state[idx::MECH + 3] = -w * x[1].1;
                    let u_out = planar_virtual(p.electrode_pair_angle_deg, setting.alpha_out);
                    let eta = p.derived(inputs.temperature).eta_d;
                    state[idx::MECH + 4] = eta * (u_out[0] * x[0].0 + u_out[1] * x[1].0);
                }
            }
        }

        let xs = x
            .iter()
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let ids = drive_amplitude.max(f64::MIN_POSITIVE);
        // Sense full scale: the current of 1 rad/s.
        let iss = scale_factor.abs();
        let wf = TAU * el.lpf_cutoff_hz;
        let rtol = config.rtol;
        // In the order of `idx`: the drive pair and its derivatives, the sense pair and its
        // derivatives, the PI integrator, the NCO phase, the step integrals.
        let mut scales = vec![
            ids,
            ids,
            wf * ids,
            wf * ids,
            iss,
            iss,
            wf * iss,
            wf * iss,
            TAU,
            1.0,
            // The step integrals of the sense pair: a full-scale current over a substep.
            iss * ENVELOPE_SUBSTEP_MAX,
            iss * ENVELOPE_SUBSTEP_MAX,
            // The servo's high-pass state and lock-in integral.
            iss,
            iss * ENVELOPE_SUBSTEP_MAX,
        ];
        match config.fidelity {
            Fidelity::Envelope => scales.extend([xs; 4]),
            Fidelity::Carrier => {
                let eta = p.derived(inputs.temperature).eta_d;
                scales.extend([xs, xs, w * xs, w * xs, eta * xs]);
            }
        }
        let env_atol: [f64; ENVELOPE_DIM] = std::array::from_fn(|i| rtol * scales[i]);
        let atol = Tolerance::Vector(scales.iter().map(|s| rtol * s).collect());
        let noise = if config.noise.enabled {
            if config.noise.brownian {
                let eq = gyro.eq2(inputs.temperature)?;
                let h = config.noise.sample_period();
                if force_factor(&eq.c, inputs.temperature, h).is_none() {
                    return Err(brownian_damping(&config.device));
                }
            }
            Some(NoiseSlot::new(NoiseBank::new(config.noise)?))
        } else {
            None
        };
        // Finite parameters can still give non-finite derived values (overflow, 0/0).
        let derived = [
            ("scale_factor", cal_out.scale_factor),
            ("omega_lock", cal_out.omega_lock),
            ("omega_center", cal_out.omega_center),
            ("pll kp", cal_out.gains.kp),
            ("pll ki", cal_out.gains.ki),
            ("drive_amplitude", cal_out.drive_amplitude),
            ("bias_current", cal_out.bias_current),
        ];
        let states = state.iter().map(|&x| ("initial state", x));
        let tolerances = scales.iter().map(|&x| ("state scale", x));
        for (name, value) in derived.into_iter().chain(states).chain(tolerances) {
            if !value.is_finite() {
                return Err(GyroError::DerivedNotFinite { name, value });
            }
        }
        let n = scales.len();
        let integrator = Dop853::new(
            n,
            Options {
                rtol,
                atol,
                ..Options::default()
            },
        )?;
        let propagator = ExponentialEuler::new(env_atol, rtol)?;
        let config_el = config.electronics;
        Ok(Gyro {
            config,
            gyro,
            cal: cal_out,
            inputs,
            d_inputs: Inputs::ZERO,
            time: 0.0,
            phase_anchor: 0.0,
            step_mean: [state[idx::SENSE], state[idx::SENSE + 1]],
            servo: ServoState::default(),
            state,
            integrator,
            propagator,
            exponential: true,
            noise,
            mech_cache: None,
            work: Work::UNLIMITED,
            fast: FastPath::new(),
            electronics: Self::electronics_of(&config_el, &cal_out),
        })
    }

    /// The electronics constants of a step for the electronics `el` and calibration `cal`.
    pub(super) fn electronics_of(el: &Electronics, cal: &Calibrated) -> Loop {
        let ps = el.sense_phase_deg.to_radians();
        Loop {
            wf: TAU * el.lpf_cutoff_hz,
            gains: cal.gains,
            omega_c: cal.omega_center,
            cos_ps: ps.cos(),
            sin_ps: ps.sin(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &GyroConfig {
        &self.config
    }

    /// Values fixed at initialization.
    pub fn calibration(&self) -> &Calibrated {
        &self.cal
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The inputs as set.
    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Set the inputs (validated; on error nothing changes). Clears input derivatives, as
    /// setting an input does in FMI.
    pub fn set_inputs(&mut self, inputs: Inputs) -> Result<(), GyroError> {
        inputs.validate()?;
        self.inputs = inputs;
        self.d_inputs = Inputs::ZERO;
        Ok(())
    }

    /// Set one input (validated against its range in the contract table; on error
    /// nothing changes) and clear its derivative only, as setting an input does in FMI.
    pub fn set_input(&mut self, which: Input, value: f64) -> Result<(), GyroError> {
        which.check(value)?;
        *self.inputs.field_mut(which) = value;
        *self.d_inputs.field_mut(which) = 0.0;
        Ok(())
    }

    /// Set the first time derivative of one input (finite), leaving the others.
    pub fn set_input_derivative(&mut self, which: Input, value: f64) -> Result<(), GyroError> {
        which.check_derivative(value)?;
        *self.d_inputs.field_mut(which) = value;
        Ok(())
    }

    /// First time derivatives of the inputs for the next steps (linear interpolation).
    pub fn set_input_derivatives(&mut self, d: Inputs) -> Result<(), GyroError> {
        d.validate_derivatives()?;
        self.d_inputs = d;
        Ok(())
    }

    /// The input derivatives in use.
    pub fn input_derivatives(&self) -> &Inputs {
        &self.d_inputs
    }

    /// The eigenmode coefficients and tuning gain in effect for the current inputs.
    pub fn applied(&self) -> Setting {
        self.setting_for(&self.inputs)
    }

    fn setting_for(&self, u: &Inputs) -> Setting {
        let el = &self.config.electronics;
        let base = el.applied_setting(self.cal.setting, u.requested_setting());
        if self.cal.servo.is_none() {
            return base;
        }
        // The servo's correction on top, the sum on the interface's grid.
        Setting {
            tuning_gain: el
                .resolution()
                .tuning_gain(base.tuning_gain + self.servo.gain),
            ..base
        }
    }

    /// The noise generator, when noise is on.
    pub(super) fn bank(&self) -> Option<&NoiseBank> {
        self.noise.as_ref().map(|s| &*s.bank)
    }

    /// Whether the cached device matrices are those of the inputs `u`.
    #[inline(always)]
    pub(super) fn mech_cache_holds(&self, u: &Inputs) -> bool {
        self.mech_cache
            .as_ref()
            .is_some_and(|c| c.temperature == u.temperature && c.setting == self.setting_for(u))
    }

    /// Device matrices and Brownian force factor at the inputs `u`: from the cache when the
    /// temperature and setting are those it holds, else computed.
    pub(super) fn mech_for(&self, u: &Inputs) -> Result<MechCache, GyroError> {
        let setting = self.setting_for(u);
        if let Some(c) = &self.mech_cache {
            if c.temperature == u.temperature && c.setting == setting {
                return Ok(*c);
            }
        }
        let eq = self.gyro.eq2(u.temperature)?;
        let p = self.gyro.params();
        let theta = p.electrode_pair_angle_deg;
        let feedthrough = (p.feedthrough_pickoff, p.feedthrough_sense);
        check_feedback_loop(&eq, &setting, p.feedthrough_pickoff)?;
        let pilot = self.cal.servo.map_or(0.0, |d| d.amplitude);
        let mech = Mech::new(&eq, theta, &setting, pilot, feedthrough);
        let force_l = match self.bank() {
            Some(b) if b.config().brownian => force_factor(&eq.c, u.temperature, b.sample_period())
                .ok_or_else(|| brownian_damping(&self.config.device))?,
            _ => [[0.0; 2]; 2],
        };
        Ok(MechCache {
            temperature: u.temperature,
            setting,
            split_hz: mech.split_hz(),
            mech,
            force_l,
        })
    }

    /// Whether the device matrices vary within the step (temperature, or without
    /// `auto_align` the coefficients or tuning gain); an error for quantized coefficients
    /// that are to vary.
    pub(super) fn varying_mech(&self) -> Result<bool, GyroError> {
        let el = &self.config.electronics;
        let d = self.d_inputs;
        let aligned = el.auto_align;
        let varying_mech = d.temperature != 0.0
            || (!aligned && (d.alpha_in != 0.0 || d.alpha_out != 0.0 || d.tuning_gain != 0.0));
        let r = el.alpha_resolution;
        if varying_mech && r > 0.0 && !aligned && (d.alpha_in != 0.0 || d.alpha_out != 0.0) {
            let (other, other_value) = if d.alpha_in != 0.0 {
                ("alpha_in derivative", d.alpha_in)
            } else {
                ("alpha_out derivative", d.alpha_out)
            };
            return Err(GyroError::Inconsistent {
                name: "alpha_resolution",
                value: r,
                other,
                other_value,
                rule: Rule::QuantizedCoefficientsHeld,
            });
        }
        Ok(varying_mech)
    }

    fn step_model(&self) -> Result<StepModel, GyroError> {
        let u = self.inputs;
        let theta = self.gyro.params().electrode_pair_angle_deg;
        let MechCache { mech, force_l, .. } = self.mech_for(&u)?;
        let varying_mech = self.varying_mech()?;
        Ok(StepModel {
            gyro: self.gyro,
            mech,
            varying_mech,
            setting_fixed: self
                .config
                .electronics
                .auto_align
                .then_some(self.cal.setting),
            electronics: self.electronics,
            inputs: u,
            d_inputs: self.d_inputs,
            phase_anchor: self.phase_anchor,
            theta_deg: theta,
            pilot: self.cal.servo.map(|d| PilotStep {
                amplitude: d.amplitude,
                omega: d.omega_p,
                phase0: self.servo.phase,
                ref_phase: d.ref_phase,
                omega_hp: d.omega_hp,
            }),
            feedthrough: (
                self.gyro.params().feedthrough_pickoff,
                self.gyro.params().feedthrough_sense,
            ),
            force_l,
            noise: NoiseTerms::default(),
        })
    }

    /// Integrate the closed loop over `[t, t + h]`. On error the state is unchanged.
    pub fn advance(&mut self, h: f64) -> Result<(), GyroError> {
        self.advance_within(h, u64::MAX)
    }

    /// [`advance`](Self::advance) with a work budget of `max_internal_steps` internal
    /// steps of [`WORK_UNITS_PER_STEP`] units each, every kind of work (evaluations,
    /// exponential attempts, operator builds and their matrix products, fast-path
    /// intervals, noise-grid segments, integrator calls) charged its measured cost in units
    /// (the `work` module), so that a step of any size returns in bounded time. A step that
    /// needs more fails with [`GyroError::WorkLimit`], the state unchanged (at the step's
    /// start), as on every error. The count is deterministic: the same step from the same
    /// state spends the same units on any machine ([`work_spent`](Self::work_spent)); it
    /// may overrun the budget by the one operation (an integrator call's first step, an
    /// exponential substep and its operator builds, a fast-path build) during which it ran
    /// out.
    pub fn advance_within(&mut self, h: f64, max_internal_steps: u64) -> Result<(), GyroError> {
        if let Some(done) = self.advance_fast(h, max_internal_steps) {
            return done;
        }
        let result = self.advance_general(h, max_internal_steps);
        self.fast.known_decline = None;
        result
    }

    /// [`advance_within`](Self::advance_within) by the general path.
    fn advance_general(&mut self, h: f64, max_internal_steps: u64) -> Result<(), GyroError> {
        self.work = Work::steps(max_internal_steps);
        // A state decaying to nothing (the drive off) must not cost a hundred times more.
        let _flush = FlushSubnormals::new();
        GyroError::check_positive("step size", h)?;
        // The inputs are valid (every way of setting them checks them), so at the step's
        // end only a ramped one can have left its range.
        let ramped = self.d_inputs != Inputs::ZERO;
        let end_inputs = if ramped {
            let e = self.inputs.at(&self.d_inputs, h);
            e.validate_ramped(&self.d_inputs)?;
            e
        } else {
            self.inputs
        };
        if !self.mech_cache_holds(&self.inputs) {
            self.mech_cache = Some(self.mech_for(&self.inputs)?);
        }
        let memory: StepMemory = self.integrator.memory();
        let (cooldown0, stats0) = (self.propagator.cooldown, self.propagator.stats);
        let (fast0, dwell0) = (self.fast.stats, self.fast.dwell);
        let mut saved: Option<Operator<ENVELOPE_DIM>> = None;
        let mut slot = self.noise.take();
        if let Some(s) = &mut slot {
            s.backup.clone_from(&s.bank);
        }
        let mut y = self.state;
        let bank = slot.as_mut().map(|s| &mut *s.bank);
        let result = self.integrate_step(h, &mut y, bank, &mut saved);
        if let Err(e) = result {
            self.integrator.restore(memory);
            let p = &mut self.propagator;
            p.cooldown = cooldown0;
            p.stats = stats0;
            self.fast.stats = fast0;
            self.fast.restore_dwell(dwell0);
            self.fast.forget_state();
            if let Some(c) = saved {
                p.operator = c;
            }
            if let Some(s) = &mut slot {
                std::mem::swap(&mut s.bank, &mut s.backup);
            }
            self.noise = slot;
            return Err(e);
        }
        self.noise = slot;
        self.state = y;
        self.finish_step(h, end_inputs, ramped);
        Ok(())
    }

    /// The usual step, taken in place: without noise, the whole step one fast-path interval
    /// with its operator cached and admitted (see [`fast`](super::fast)). `None`, with
    /// nothing changed, wherever anything else would happen (an error, a wait, a build, a
    /// decline, the exponential/adaptive path): the general path then takes the step from the
    /// start (told of a decline of the fast step it would compute again,
    /// `FastPath::known_decline`). Where this takes it, it does what the general path would, in the same order
    /// and arithmetic (the same interval key and rates, admission and slot, work, fast
    /// step, end of step), without the general path's copies and backups for a rollback: it
    /// decides everything before it changes anything.
    #[inline]
    fn advance_fast(&mut self, h: f64, max_internal_steps: u64) -> Option<Result<(), GyroError>> {
        #[cfg(test)]
        if tests::GENERAL_ONLY.get() {
            return None;
        }
        if self.noise.is_some() || !(h.is_finite() && h > 0.0) || !self.fast_applies() {
            return None;
        }
        let _flush = FlushSubnormals::new();
        let ramped = self.d_inputs != Inputs::ZERO;
        let end_inputs = if ramped {
            let e = self.inputs.at(&self.d_inputs, h);
            e.validate_ramped(&self.d_inputs).ok()?;
            e
        } else {
            self.inputs
        };
        if !self.mech_cache_holds(&self.inputs) {
            return None;
        }
        let (key, rate0, rate1) = self.interval_key(self.mech_cache.as_ref()?, 0.0, h);
        let exponential_ready = self.propagator.operator.h == exponential_substeps(h).1;
        let plan = self.fast.plan(&key, exponential_ready)?;
        let mut work = Work::steps(max_internal_steps);
        work.take(FAST_INTERVAL as f64, 0.0).ok()?;
        let (ye, _) = self.state.split_first_chunk::<ENVELOPE_DIM>()?;
        let Some(taken) = self.fast.try_step(plan.slot(), ye, rate0, rate1, None) else {
            // The general path's fast step of this interval declines too: it need not
            // compute it again.
            self.fast.known_decline = Some(plan.slot());
            #[cfg(test)]
            tests::KNOWN_DECLINES.set(tests::KNOWN_DECLINES.get() + 1);
            return None;
        };
        // Taken: from here on, what the general path does after its decisions.
        self.work = work;
        self.fast.admit_planned(&key, plan);
        if let Some((ye, _)) = self.state.split_first_chunk_mut::<ENVELOPE_DIM>() {
            self.fast.commit(ye, taken, None);
        }
        self.finish_step(h, end_inputs, ramped);
        #[cfg(test)]
        tests::QUICK_STEPS.set(tests::QUICK_STEPS.get() + 1);
        Some(Ok(()))
    }

    /// The end of a step of length `h` whose state is in place: the phase deviation folded
    /// into the NCO anchor, the step means of the filtered sense pair, the servo's update,
    /// the integrals restarted, the clock and (if any was ramped) the inputs moved on.
    #[inline(always)]
    fn finish_step(&mut self, h: f64, end_inputs: Inputs, ramped: bool) {
        let y = &mut self.state;
        // Fold the phase deviation into the anchor; ψ restarts at 0.
        let phi = self.phase_anchor + self.cal.omega_center * h + y[idx::PSI];
        self.phase_anchor = nco_phase_wrap(phi);
        y[idx::PSI] = 0.0;
        // The step means of the filtered sense pair; the integrals restart at 0.
        self.step_mean = [y[idx::INT] / h, y[idx::INT + 1] / h];
        y[idx::INT] = 0.0;
        y[idx::INT + 1] = 0.0;
        if let Some(d) = self.cal.servo {
            // The servo's integrator on the step's lock-in mean (servo module docs), kept
            // within the tuning-gain input range.
            let e = self.state[idx::LOCKIN] / h;
            let (lo, hi) = (Input::TuningGain.range().min, Input::TuningGain.range().max);
            let base = self.setting_for(&self.inputs).tuning_gain - self.servo.gain;
            let gain = (self.servo.gain - d.gain * e * h).clamp(lo - base, hi - base);
            self.servo = ServoState {
                gain,
                error: e,
                phase: (self.servo.phase + d.omega_p * h).rem_euclid(TAU),
            };
            self.state[idx::LOCKIN] = 0.0;
        }
        self.time += h;
        if ramped {
            self.inputs = end_inputs;
        }
    }

    /// The fast path's key of the interval `[τ₀, τ₀ + hs]` of this step, with the rate at
    /// its ends.
    #[inline(always)]
    fn interval_key(&self, cache: &MechCache, tau0: f64, hs: f64) -> (Key, f64, f64) {
        let (u, d) = (&self.inputs, &self.d_inputs);
        let (rate0, rate1) = if d.rate == 0.0 {
            (u.rate, u.rate)
        } else {
            (u.rate + d.rate * tau0, u.rate + d.rate * (tau0 + hs))
        };
        let key = Key {
            temperature: u.temperature,
            setting: cache.setting,
            drive_voltage: u.drive_voltage,
            rate_ref: FastPath::rate_ref(0.5 * (rate0 + rate1)),
            h: hs,
        };
        (key, rate0, rate1)
    }

    /// The step `[0, h]` as segments: without noise one segment; with noise one per grid
    /// interval it touches, each with the noise held on that interval. A segment that covers
    /// a whole interval has length `h_n` exactly (not `t_{k+1} − t_k` in floating point), so
    /// every step pattern over the same grid takes the same substeps from the same states.
    /// The step's model is built only when a segment needs more than the fast path's cached
    /// operators.
    fn integrate_step(
        &mut self,
        h: f64,
        y: &mut [f64; CARRIER_DIM],
        bank: Option<&mut NoiseBank>,
        saved: &mut Option<Operator<ENVELOPE_DIM>>,
    ) -> Result<(), GyroError> {
        let mut model = None;
        let Some(b) = bank else {
            return self.interval(&mut model, None, 0.0, h, true, y, saved);
        };
        let hn = b.sample_period();
        // Relative 1e-9 of the grid: far above the rounding of a sum of communication steps,
        // far below any step a user means.
        let tol = 1e-9 * hn;
        let mut tau0 = 0.0;
        loop {
            let to_end = hn - b.pos;
            let rem = h - tau0;
            let last = rem <= to_end + tol;
            let (tau1, hs, completes) = if last {
                let completes = (rem - to_end).abs() <= tol;
                let hs = if b.pos == 0.0 && completes { hn } else { rem };
                (h, hs, completes)
            } else {
                let hs = if b.pos == 0.0 { hn } else { to_end };
                (tau0 + hs, hs, true)
            };
            let held = b.held();
            // A whole grid interval (length h_n exactly) may take the fast path.
            let whole = hs == hn;
            self.work.take(SEGMENT as f64, tau0)?;
            self.interval(&mut model, Some(&held), tau0, hs, whole, y, saved)?;
            if completes {
                b.next();
            } else {
                b.pos += hs;
            }
            if last {
                return Ok(());
            }
            tau0 = tau1;
        }
    }

    /// This step's model, built on first use.
    fn model_in<'m>(&self, model: &'m mut Option<StepModel>) -> Result<&'m StepModel, GyroError> {
        Ok(match model {
            Some(m) => m,
            empty => empty.insert(self.step_model()?),
        })
    }

    /// One segment `[τ₀, τ₀ + hs]` of the step with the noise `held` (if any): the fast path
    /// where it applies (a whole grid interval, or the step without noise), else
    /// [`segment`](Self::segment) with the step's model.
    #[allow(clippy::too_many_arguments)]
    fn interval(
        &mut self,
        model: &mut Option<StepModel>,
        held: Option<&Held>,
        tau0: f64,
        hs: f64,
        whole: bool,
        y: &mut [f64; CARRIER_DIM],
        saved: &mut Option<Operator<ENVELOPE_DIM>>,
    ) -> Result<(), GyroError> {
        if whole && self.fast_applies() {
            // The envelope's states lead the carrier-sized buffer (always long enough).
            if let Some((ye, _)) = y.split_first_chunk_mut::<ENVELOPE_DIM>() {
                if self.fast_interval(model, held, tau0, hs, ye)? {
                    return Ok(());
                }
            }
        } else {
            self.fast.end_dwell();
        }
        // The state now moves otherwise than by the fast path.
        self.fast.forget_state();
        let m = self.model_in(model)?;
        let terms = match held {
            Some(h) => m.noise_terms(h, self.cal.scale_factor),
            None => (m.noise, m.electronics),
        };
        self.segment(m, terms, tau0, tau0 + hs, hs, y, saved)
    }

    /// Integrate `[τ₀, τ₁]` (length `hs`) with the inputs of `model` and the noise `terms` held.
    #[allow(clippy::too_many_arguments)]
    fn segment(
        &mut self,
        model: &StepModel,
        terms: (NoiseTerms, Loop),
        tau0: f64,
        tau1: f64,
        hs: f64,
        y: &mut [f64; CARRIER_DIM],
        saved: &mut Option<Operator<ENVELOPE_DIM>>,
    ) -> Result<(), GyroError> {
        let mut tau = tau0;
        // The servo's pilot is formed at every evaluation, as ramping inputs are (and as
        // the exponential substeps charge it).
        let per_eval = if model.d_inputs == Inputs::ZERO && model.pilot.is_none() {
            1
        } else {
            RAMPED_EVALUATION
        };
        match self.config.fidelity {
            Fidelity::Envelope => {
                let sys = EnvelopeOde {
                    m: model,
                    n: terms.0,
                    e: terms.1,
                };
                if model.varying_mech || !self.exponential {
                    self.integrate_counted(&sys, per_eval, &mut tau, &mut y[..ENVELOPE_DIM], tau1)?;
                } else {
                    let mut ye: [f64; ENVELOPE_DIM] = std::array::from_fn(|i| y[i]);
                    let (n, hss) = exponential_substeps(hs);
                    // The least the substeps can cost (two evaluations and an attempt each,
                    // spent as they are taken): a step far beyond the budget stops here.
                    if n as f64 * 2.0 > self.work.left as f64 {
                        return Err(self.work.exhausted(tau0));
                    }
                    for k in 0..n {
                        self.envelope_substep(&sys, tau0 + k as f64 * hss, hss, &mut ye, saved)?;
                    }
                    y[..ENVELOPE_DIM].copy_from_slice(&ye);
                }
            }
            Fidelity::Carrier => {
                let sys = CarrierLoopOde::new(StepModel {
                    noise: terms.0,
                    electronics: terms.1,
                    ..*model
                });
                self.integrate_counted(&sys, per_eval, &mut tau, y, tau1)?;
            }
        }
        Ok(())
    }

    /// The adaptive integrator over `[τ, τ_end]`, its attempted steps paid from the step's
    /// budget: a call may attempt what is left of it (up to its own limit), and running out
    /// of it is [`GyroError::WorkLimit`].
    fn integrate_counted<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        per_eval: u64,
        tau: &mut f64,
        y: &mut [f64],
        tau_end: f64,
    ) -> Result<(), GyroError> {
        // An attempted step is 12 evaluations (DOP853).
        let per_step = per_eval * WORK_UNITS_PER_STEP;
        let cap = (self.work.left.saturating_sub(CALL) / per_step).min(INTEGRATOR_MAX_STEPS as u64);
        if cap == 0 {
            return Err(self.work.exhausted(*tau));
        }
        self.integrator.set_max_steps(cap as usize);
        let before = self.integrator.stats().rhs_evals;
        let result = self.integrator.integrate(sys, tau, y, tau_end);
        let evals = (self.integrator.stats().rhs_evals - before) as u64;
        self.work.spent(CALL + evals * per_eval, *tau)?;
        match result {
            Err(OdeError::TooManySteps { .. }) if cap < INTEGRATOR_MAX_STEPS as u64 => {
                Err(self.work.exhausted(*tau))
            }
            r => Ok(r?),
        }
    }

    /// Whether the fast path applies to this step at all: the envelope fidelity, exponential
    /// propagation on (not the adaptive reference), the fast path on, nothing but the rate
    /// varying within the step (device matrices and drive voltage held), and the rate slow
    /// enough to stay with one operator for many steps; not with the mode-matching servo,
    /// whose pilot varies within the interval (its steps take the exponential/adaptive path).
    fn fast_applies(&self) -> bool {
        let d = &self.d_inputs;
        let aligned = self.config.electronics.auto_align;
        let held = d.temperature == 0.0
            && d.drive_voltage == 0.0
            && (aligned || (d.alpha_in == 0.0 && d.alpha_out == 0.0 && d.tuning_gain == 0.0));
        self.config.fidelity == Fidelity::Envelope
            && self.exponential
            && self.fast.enabled
            && self.cal.servo.is_none()
            && held
            && FastPath::rate_is_slow(d.rate)
    }

    /// The fast path over `[τ₀, τ₀ + hs]` (see [`fast`](super::fast)) with the noise `held`:
    /// `true` with `y` advanced, or `false` with `y` untouched when its remainder bound
    /// declines (or its operator cannot be built). The step's model is built only to build an
    /// operator.
    fn fast_interval(
        &mut self,
        model: &mut Option<StepModel>,
        held: Option<&Held>,
        tau0: f64,
        hs: f64,
        y: &mut [f64; ENVELOPE_DIM],
    ) -> Result<bool, GyroError> {
        let Some(cache) = self.mech_cache.as_ref() else {
            return Ok(false);
        };
        let (key, rate0, rate1) = self.interval_key(cache, tau0, hs);
        let noise = held.map(|h| {
            let terms = NoiseTerms::new(&cache.force_l, h, self.cal.scale_factor);
            IntervalNoise::new(&terms, h.phase_sin_cos)
        });
        let exponential_ready = self.propagator.operator.h == exponential_substeps(hs).1;
        if !self.fast.admit(&key, exponential_ready) {
            return Ok(false);
        }
        // The slot of `key` (one search: the step is given it), built if it is not cached
        // and has not failed to build.
        let slot = match self.fast.slot_of(&key) {
            Some(i) => Some(i),
            None if self.fast.failed_on(&key) => None,
            None => {
                let m = self.model_in(model)?;
                let cx = Context {
                    model: m,
                    omega_lock: self.cal.omega_lock,
                    atol: self.propagator.atol(),
                    rtol: self.propagator.rtol(),
                };
                let products = self.fast.build(&key, &cx);
                self.work.spent(FAST_BUILD + products * PRODUCT, tau0)?;
                self.fast.slot_of(&key)
            }
        };
        self.work.take(FAST_INTERVAL as f64, tau0)?;
        Ok(self.fast.step(slot, y, rate0, rate1, noise.as_ref()))
    }

    /// Choose whether the envelope fidelity takes the held-coefficient fast path where its
    /// remainder bound allows (`true`, the default) or always the exponential/adaptive path
    /// (`false`, the reference the fast path is checked against).
    pub fn set_fast_propagation(&mut self, on: bool) {
        self.fast.enabled = on;
    }

    /// Work counters of the envelope fidelity's fast path.
    pub fn fast_stats(&self) -> FastStats {
        self.fast.stats
    }

    /// One exponential substep `[t₀, t₀ + hs]` of the envelope fidelity (see the module docs),
    /// falling back to the adaptive integrator when the PLL is not locked or the exponential
    /// step declines. Before its first change to the propagator's operator in a
    /// communication step, the operator is saved in `saved` so the caller can roll back.
    fn envelope_substep(
        &mut self,
        sys: &EnvelopeOde,
        t0: f64,
        hs: f64,
        y: &mut [f64; ENVELOPE_DIM],
        saved: &mut Option<Operator<ENVELOPE_DIM>>,
    ) -> Result<(), GyroError> {
        let amp_min = 0.5 * self.cal.drive_amplitude;
        let time_varying = sys.m.d_inputs != Inputs::ZERO || sys.m.pilot.is_some();
        let locked = Loop::theta(y).abs() < 0.1 && y[idx::DRIVE].hypot(y[idx::DRIVE + 1]) > amp_min;
        let keep = |op: &Operator<ENVELOPE_DIM>| {
            saved.get_or_insert_with(|| op.clone());
        };
        let per_eval = if time_varying { RAMPED_EVALUATION } else { 1 };
        let (work0, builds0) = (self.propagator.work, self.propagator.stats.refreshes);
        let stepped = self
            .propagator
            .step(sys, t0, y, hs, time_varying, locked, keep);
        let p = &self.propagator;
        let builds = p.stats.refreshes - builds0;
        self.work
            .spent(Work::exponential(work0, p.work, builds, per_eval), t0)?;
        match stepped {
            Some(y1) => *y = y1,
            None => {
                let mut tau = t0;
                self.integrate_counted(sys, per_eval, &mut tau, y, t0 + hs)?;
            }
        }
        Ok(())
    }

    /// Choose how the envelope fidelity is propagated: exponentially where the error test
    /// allows (`true`, the default) or always with the adaptive integrator (`false`, the
    /// reference the exponential propagation is checked against). No effect on the carrier.
    pub fn set_exponential_propagation(&mut self, on: bool) {
        self.exponential = on;
    }

    /// The work the last [`advance_within`](Self::advance_within) spent (completed or not),
    /// in units of one right-hand-side evaluation: [`WORK_UNITS_PER_STEP`] to an internal
    /// step of its budget (see the module docs of the work budget).
    pub fn work_spent(&self) -> u64 {
        self.work.used()
    }

    /// Work counters of the envelope fidelity's exponential propagation.
    pub fn propagator_stats(&self) -> ExponentialStats {
        self.propagator.stats
    }

    /// The NCO phase at the current time (rad, in `[0, 2π)`).
    pub fn nco_phase(&self) -> f64 {
        self.phase_anchor
    }

    /// Work counters of the integrator.
    pub fn stats(&self) -> solver::ode::Stats {
        *self.integrator.stats()
    }
}

#[cfg(test)]
#[path = "gyro_tests.rs"]
mod tests;
