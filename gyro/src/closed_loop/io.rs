//! The closed loop's interface types: what is fixed at initialization ([`GyroConfig`],
//! [`Fidelity`]), the inputs ([`Inputs`]; [`Input`] names one, its range is in the
//! contract table) and the outputs ([`Outputs`]), with their typed accessors by the
//! contract's keys ([`Input`], [`Output`], [`Numeric`]).

use crate::analysis::Conditions;
pub use crate::contract::Input;
use crate::contract::{range_of, Numeric, Output, Slot, FIDELITY};
use crate::device::Setting;
use crate::electronics::Electronics;
use crate::error::{Expected, GyroError, Range};
use crate::noise_model::NoiseConfig;
use crate::params::{DeviceParams, Preset};
use crate::servo::{ModeMatching, ServoConfig};

/// Which model of the resonator the closed loop integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fidelity {
    /// Averaged complex amplitudes in the NCO frame (fast; the default).
    #[default]
    Envelope,
    /// The full real model at the carrier frequency.
    Carrier,
}

impl Fidelity {
    /// The contract names, in the order of the variants (the enumeration's item indices).
    pub const ITEMS: &'static [&'static str] = FIDELITY.items;

    /// The item index (`envelope` 0, `carrier` 1), as the FMU enumeration and the saved state
    /// number them.
    pub fn index(self) -> u8 {
        match self {
            Fidelity::Envelope => 0,
            Fidelity::Carrier => 1,
        }
    }

    /// The fidelity of an item index.
    pub fn from_index(index: u8) -> Option<Fidelity> {
        match index {
            0 => Some(Fidelity::Envelope),
            1 => Some(Fidelity::Carrier),
            _ => None,
        }
    }

    /// The contract name (`envelope`, `carrier`).
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Envelope => "envelope",
            Fidelity::Carrier => "carrier",
        }
    }
}

impl std::str::FromStr for Fidelity {
    type Err = GyroError;
    fn from_str(s: &str) -> Result<Self, GyroError> {
        match s {
            "envelope" => Ok(Fidelity::Envelope),
            "carrier" => Ok(Fidelity::Carrier),
            _ => Err(GyroError::Unparsable {
                name: "fidelity",
                text: s.to_owned(),
                expected: Expected::OneOf(Fidelity::ITEMS),
            }),
        }
    }
}

/// Accepted relative tolerance of the integration ([`GyroConfig::rtol`]): its range in
/// the contract table.
pub const RTOL_RANGE: Range = range_of(Slot::Numerics(Numeric::Rtol));

/// Everything fixed at initialization.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroConfig {
    /// The device.
    pub device: DeviceParams,
    /// The electronics.
    pub electronics: Electronics,
    /// Resonator model.
    pub fidelity: Fidelity,
    /// Relative tolerance of the integration.
    pub rtol: f64,
    /// Noise sources ([`noise_model`](crate::noise_model); off by default).
    pub noise: NoiseConfig,
    /// The mode-matching servo ([`servo`](crate::servo); off by default).
    pub servo: ServoConfig,
}

impl Default for GyroConfig {
    /// The start values of the contract table.
    fn default() -> Self {
        let mut c = GyroConfig {
            device: DeviceParams::default(),
            electronics: Electronics::default(),
            fidelity: Fidelity::Envelope,
            rtol: 0.0,
            noise: NoiseConfig::default(),
            servo: ServoConfig::default(),
        };
        for f in Numeric::ALL {
            c.set(f, f.start());
        }
        c
    }
}

impl GyroConfig {
    /// The value of one numerics parameter (an enumeration as its item index; the preset
    /// the one whose values the device carries).
    pub fn get(&self, f: Numeric) -> f64 {
        match f {
            Numeric::Fidelity => f64::from(self.fidelity.index()),
            Numeric::Rtol => self.rtol,
            Numeric::Preset => f64::from(self.device.preset_of().index()),
            Numeric::ModeMatching => f64::from(self.servo.mode.index()),
            Numeric::ServoPilotHz => self.servo.pilot_hz,
            Numeric::ServoPilotAmplitude => self.servo.pilot_amplitude,
            Numeric::ServoBandwidthHz => self.servo.bandwidth_hz,
        }
    }

    /// Set one numerics parameter (an item index that is not one is the default
    /// fidelity; checks happen at use).
    pub fn set(&mut self, f: Numeric, v: f64) {
        match f {
            Numeric::Fidelity => {
                self.fidelity = if v == 1.0 {
                    Fidelity::Carrier
                } else {
                    Fidelity::Envelope
                }
            }
            Numeric::Rtol => self.rtol = v,
            Numeric::Preset => {
                let p = Preset::from_index(v as u8).unwrap_or_default();
                self.device = self.device.with_preset(p);
            }
            Numeric::ModeMatching => {
                self.servo.mode = ModeMatching::from_index(v as u8).unwrap_or_default()
            }
            Numeric::ServoPilotHz => self.servo.pilot_hz = v,
            Numeric::ServoPilotAmplitude => self.servo.pilot_amplitude = v,
            Numeric::ServoBandwidthHz => self.servo.bandwidth_hz = v,
        }
    }
}

/// The inputs (DESIGN.md section 7), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Rotation rate about the sensitive axis (rad/s).
    pub rate: f64,
    /// Drive-pair coefficient.
    pub alpha_in: f64,
    /// Pickoff/sense-pair coefficient.
    pub alpha_out: f64,
    /// Displacement-feedback gain.
    pub tuning_gain: f64,
    /// Die temperature (K).
    pub temperature: f64,
    /// Drive amplitude (V, peak).
    pub drive_voltage: f64,
}

impl Default for Inputs {
    /// The start values of the contract table.
    fn default() -> Self {
        let mut u = Inputs::ZERO;
        for which in Input::ALL {
            *u.field_mut(which) = which.start();
        }
        u
    }
}

impl Inputs {
    /// The coefficients and tuning gain these inputs ask for (before the interface's grids).
    pub fn requested_setting(&self) -> Setting {
        Setting {
            alpha_in: self.alpha_in,
            alpha_out: self.alpha_out,
            tuning_gain: self.tuning_gain,
        }
    }

    /// The analysis conditions of these inputs with the electronics `el`.
    pub fn conditions(&self, el: &Electronics) -> Conditions {
        Conditions {
            drive_voltage: self.drive_voltage,
            temperature: self.temperature,
            sense_phase_deg: el.sense_phase_deg,
            alpha_resolution: el.alpha_resolution,
            tuning_gain_resolution: el.tuning_gain_resolution,
            tuning_gain_limit: el.tuning_gain_limit,
        }
    }

    /// Every field 0: no input derivatives (what a set input leaves for its derivative).
    pub const ZERO: Inputs = Inputs {
        rate: 0.0,
        alpha_in: 0.0,
        alpha_out: 0.0,
        tuning_gain: 0.0,
        temperature: 0.0,
        drive_voltage: 0.0,
    };

    /// The field of one input.
    #[inline]
    pub fn field_mut(&mut self, which: Input) -> &mut f64 {
        match which {
            Input::Rate => &mut self.rate,
            Input::AlphaIn => &mut self.alpha_in,
            Input::AlphaOut => &mut self.alpha_out,
            Input::TuningGain => &mut self.tuning_gain,
            Input::Temperature => &mut self.temperature,
            Input::DriveVoltage => &mut self.drive_voltage,
        }
    }

    /// The value of one input.
    #[inline]
    pub fn get(&self, which: Input) -> f64 {
        self.values()[which as usize]
    }
}

impl Inputs {
    #[inline(always)]
    pub(super) fn values(&self) -> [f64; 6] {
        [
            self.rate,
            self.alpha_in,
            self.alpha_out,
            self.tuning_gain,
            self.temperature,
            self.drive_voltage,
        ]
    }

    #[inline(always)]
    pub(super) fn from_values(v: [f64; 6]) -> Self {
        Inputs {
            rate: v[0],
            alpha_in: v[1],
            alpha_out: v[2],
            tuning_gain: v[3],
            temperature: v[4],
            drive_voltage: v[5],
        }
    }

    /// Check each input is finite and in its range of the contract table; the error names
    /// it and carries the range.
    pub fn validate(&self) -> Result<(), GyroError> {
        for (which, v) in Input::ALL.into_iter().zip(self.values()) {
            which.check(v)?;
        }
        Ok(())
    }

    /// [`validate`](Self::validate) for the inputs whose derivative in `d` is not zero: the
    /// end of a step from valid inputs, where only a ramped input can have left its range.
    #[inline(always)]
    pub(super) fn validate_ramped(&self, d: &Inputs) -> Result<(), GyroError> {
        // The ranges as constants: `Input::range` looks them up in the contract table.
        const _: () = assert!(Input::ALL.len() == 6);
        const RANGES: [Range; 6] = {
            let mut r = [Input::ALL[0].range(); 6];
            let mut i = 1;
            while i < 6 {
                r[i] = Input::ALL[i].range();
                i += 1;
            }
            r
        };
        let values = self.values().into_iter().zip(d.values()).zip(RANGES);
        for (i, ((v, dv), range)) in values.enumerate() {
            if dv != 0.0 && !range.contains(v) {
                // The same test, with the error that names the input.
                Input::ALL[i].check(v)?;
            }
        }
        Ok(())
    }

    /// Check each input derivative is finite; the error names the input.
    pub fn validate_derivatives(&self) -> Result<(), GyroError> {
        for (which, v) in Input::ALL.into_iter().zip(self.values()) {
            which.check_derivative(v)?;
        }
        Ok(())
    }

    /// `self + d · τ` componentwise.
    #[inline(always)]
    pub(super) fn at(&self, d: &Inputs, tau: f64) -> Inputs {
        let (a, b) = (self.values(), d.values());
        Inputs::from_values(std::array::from_fn(|i| a[i] + b[i] * tau))
    }
}

/// The outputs (DESIGN.md section 7), SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Calibrated rate estimate `I_s / SF` (rad/s).
    pub rate_estimate: f64,
    /// Quadrature in rate units `Q_s / SF` (rad/s).
    pub quadrature_estimate: f64,
    /// Mean of [`rate_estimate`](Self::rate_estimate) over the last communication step
    /// (rad/s; at time 0 its initial value): the exact integral of the filtered in-phase
    /// channel over the step, so an importer sampling once per step does not alias the
    /// filter's band into its samples.
    pub rate_estimate_mean: f64,
    /// Instantaneous pickoff current (A).
    pub i_drive: f64,
    /// Instantaneous sense current (A).
    pub i_sense: f64,
    /// Demodulated, filtered pickoff amplitude (A).
    pub i_drive_amplitude: f64,
    /// Demodulated, filtered in-phase sense current (A).
    pub i_sense_inphase: f64,
    /// Demodulated, filtered quadrature sense current (A).
    pub i_sense_quadrature: f64,
    /// NCO frequency (Hz).
    pub drive_frequency: f64,
    /// Drive–sense natural frequency split of the tuned device (Hz).
    pub frequency_split: f64,
    /// Drive loop locked.
    pub pll_locked: bool,
    /// The mode-matching servo's state: the correction `δg` it adds to the calibrated (or
    /// input) tuning gain (0 with the servo off).
    pub servo_state: f64,
    /// The tuning gain in use (calibrated or input, plus the servo's correction, on the
    /// tuning-gain grid).
    pub servo_tuning_gain: f64,
    /// The servo's lock-in output over the last step in rate units (rad/s; 0 when off):
    /// proportional to the drive–sense detuning.
    pub servo_error: f64,
}

impl Outputs {
    /// The real-valued outputs in declaration order (`pll_locked`, a flag, is not a number).
    /// The destructuring names every field, so an output added to the struct must be
    /// placed here, as a number or as a flag left out.
    #[inline]
    pub fn reals(&self) -> [f64; 13] {
        let Outputs {
            rate_estimate,
            quadrature_estimate,
            rate_estimate_mean,
            i_drive,
            i_sense,
            i_drive_amplitude,
            i_sense_inphase,
            i_sense_quadrature,
            drive_frequency,
            frequency_split,
            pll_locked: _,
            servo_state,
            servo_tuning_gain,
            servo_error,
        } = *self;
        [
            rate_estimate,
            quadrature_estimate,
            rate_estimate_mean,
            i_drive,
            i_sense,
            i_drive_amplitude,
            i_sense_inphase,
            i_sense_quadrature,
            drive_frequency,
            frequency_split,
            servo_state,
            servo_tuning_gain,
            servo_error,
        ]
    }

    /// Whether every real-valued output is finite ([`reals`](Self::reals)).
    #[inline]
    pub fn all_finite(&self) -> bool {
        self.reals().iter().all(|x| x.is_finite())
    }

    /// The value of one output (`pll_locked` as 0 or 1).
    #[inline]
    pub fn get(&self, which: Output) -> f64 {
        match which {
            Output::RateEstimate => self.rate_estimate,
            Output::QuadratureEstimate => self.quadrature_estimate,
            Output::IDrive => self.i_drive,
            Output::ISense => self.i_sense,
            Output::IDriveAmplitude => self.i_drive_amplitude,
            Output::ISenseInphase => self.i_sense_inphase,
            Output::ISenseQuadrature => self.i_sense_quadrature,
            Output::DriveFrequency => self.drive_frequency,
            Output::FrequencySplit => self.frequency_split,
            Output::PllLocked => f64::from(u8::from(self.pll_locked)),
            Output::RateEstimateMean => self.rate_estimate_mean,
            Output::ServoState => self.servo_state,
            Output::ServoTuningGain => self.servo_tuning_gain,
            Output::ServoError => self.servo_error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Outputs;

    /// A non-finite value in any one real-valued output makes `all_finite` false; the flag
    /// does not count.
    #[test]
    fn all_finite_sees_every_real_output() {
        let fields: [fn(&mut Outputs) -> &mut f64; 13] = [
            |o| &mut o.rate_estimate,
            |o| &mut o.quadrature_estimate,
            |o| &mut o.rate_estimate_mean,
            |o| &mut o.i_drive,
            |o| &mut o.i_sense,
            |o| &mut o.i_drive_amplitude,
            |o| &mut o.i_sense_inphase,
            |o| &mut o.i_sense_quadrature,
            |o| &mut o.drive_frequency,
            |o| &mut o.frequency_split,
            |o| &mut o.servo_state,
            |o| &mut o.servo_tuning_gain,
            |o| &mut o.servo_error,
        ];
        let finite = Outputs {
            pll_locked: true,
            ..Outputs::default()
        };
        assert!(finite.all_finite());
        for (k, field) in fields.iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut o = finite;
                *field(&mut o) = bad;
                assert!(!o.all_finite(), "field {k} set to {bad} was not seen");
            }
        }
    }
}
