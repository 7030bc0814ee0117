//! Named parameters and inputs: one table maps the interface-contract names (the FMU
//! variable names of DESIGN.md section 7) to the fields of [`Config`], with kind, unit,
//! description and bounds.
//!
//! The command line's `--set name=value` and the FMU's variable table both read this table,
//! so a name means the same thing everywhere. Values travel as `f64`: a Boolean is 0 or 1, an
//! enumeration its 0-based item index, an integer an exactly representable whole number.

use crate::analysis::Conditions;
use crate::closed_loop::{Fidelity, GyroConfig, Inputs};
use crate::electronics::Electronics;
use crate::error::{Expected, GyroError};
use crate::params::{DeviceParams, Preset};
use crate::servo::ModeMatching;

/// Everything a named parameter or input can set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Config {
    /// Device, electronics and numerics (fixed at initialization).
    pub gyro: GyroConfig,
    /// The inputs (their start values, for a simulation).
    pub inputs: Inputs,
}

/// What kind of value a parameter holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// `true`/`false` (1/0).
    Boolean,
    /// A whole number in `[0, 2⁵³]` (counts and seeds; exact as an `f64`).
    Integer,
    /// One of the named items (value = 0-based index).
    Enumeration(&'static [&'static str]),
}

/// Whether the entry is an input (may change during a run) or a parameter (fixed at
/// initialization).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Changes during a run.
    Input,
    /// Fixed once the gyro is initialized.
    Parameter,
}

/// One named entry.
#[derive(Debug, Clone, Copy)]
pub struct Parameter {
    /// Contract name.
    pub name: &'static str,
    /// Input or parameter.
    pub role: Role,
    /// Value kind.
    pub kind: Kind,
    /// SI unit (`""` for dimensionless).
    pub unit: &'static str,
    /// One-line meaning.
    pub description: &'static str,
    /// Read the value.
    pub get: fn(&Config) -> f64,
    /// Write the value (domain checks happen when the configuration is used).
    pub set: fn(&mut Config, f64),
}

macro_rules! real {
    ($role:ident, $name:literal, $unit:literal, $desc:literal, $($field:ident).+) => {
        Parameter {
            name: $name,
            role: Role::$role,
            kind: Kind::Real,
            unit: $unit,
            description: $desc,
            get: |c| c.$($field).+,
            set: |c, v| c.$($field).+ = v,
        }
    };
}

macro_rules! boolean {
    ($name:literal, $desc:literal, $($field:ident).+) => {
        Parameter {
            name: $name,
            role: Role::Parameter,
            kind: Kind::Boolean,
            unit: "",
            description: $desc,
            get: |c| if c.$($field).+ { 1.0 } else { 0.0 },
            set: |c, v| c.$($field).+ = v != 0.0,
        }
    };
}

/// Names of the [`Fidelity`] items, in index order.
pub const FIDELITY_ITEMS: &[&str] = Fidelity::ITEMS;

/// The table.
pub const PARAMETERS: &[Parameter] = &[
    real!(
        Input,
        "rate",
        "rad/s",
        "rotation rate about the sensitive axis",
        inputs.rate
    ),
    real!(
        Input,
        "alpha_in",
        "",
        "eigenmode coefficient, drive pair",
        inputs.alpha_in
    ),
    real!(
        Input,
        "alpha_out",
        "",
        "eigenmode coefficient, pickoff and sense pairs",
        inputs.alpha_out
    ),
    real!(
        Input,
        "tuning_gain",
        "",
        "displacement-feedback coefficient (relative to k; positive softens)",
        inputs.tuning_gain
    ),
    real!(
        Input,
        "temperature",
        "K",
        "die temperature",
        inputs.temperature
    ),
    real!(
        Input,
        "drive_voltage",
        "V",
        "NCO drive amplitude (peak)",
        inputs.drive_voltage
    ),
    real!(
        Parameter,
        "f0",
        "Hz",
        "nominal resonance frequency at 300 K",
        gyro.device.f0
    ),
    real!(
        Parameter,
        "quality_factor",
        "",
        "mean quality factor of the two modes at 300 K",
        gyro.device.quality_factor
    ),
    real!(
        Parameter,
        "split_ppm",
        "",
        "as-fabricated frequency split (f2-f1)/f0 in ppm",
        gyro.device.split_ppm
    ),
    real!(
        Parameter,
        "misalignment_deg",
        "deg",
        "angle of eigenmode 1 from electrode axis e_a (modal plane)",
        gyro.device.misalignment_deg
    ),
    real!(
        Parameter,
        "q_mismatch_ppm",
        "",
        "damping mismatch 2 dc/c along the electrode axes in ppm (positive: axis a has the higher Q)",
        gyro.device.q_mismatch_ppm
    ),
    real!(
        Parameter,
        "cross_damping_ppm",
        "",
        "cross-damping c12/c in ppm",
        gyro.device.cross_damping_ppm
    ),
    real!(
        Parameter,
        "angular_gain",
        "",
        "angular gain A_g of the Coriolis coupling",
        gyro.device.angular_gain
    ),
    real!(
        Parameter,
        "effective_mass",
        "kg",
        "effective modal mass",
        gyro.device.effective_mass
    ),
    real!(
        Parameter,
        "motional_resistance",
        "Ohm",
        "motional resistance of one electrode pair",
        gyro.device.motional_resistance
    ),
    real!(
        Parameter,
        "sense_coupling_ratio",
        "",
        "sense to drive transduction ratio eta_s/eta_d",
        gyro.device.sense_coupling_ratio
    ),
    real!(
        Parameter,
        "electrode_pair_angle_deg",
        "deg",
        "angle between the electrodes of a pair (modal plane)",
        gyro.device.electrode_pair_angle_deg
    ),
    real!(
        Parameter,
        "tcf_ppm_per_K",
        "1/K",
        "temperature coefficient of frequency in ppm/K",
        gyro.device.tcf_ppm_per_k
    ),
    real!(
        Parameter,
        "pll_bandwidth_hz",
        "Hz",
        "closed-loop bandwidth of the drive PLL",
        gyro.electronics.pll_bandwidth_hz
    ),
    real!(
        Parameter,
        "lpf_cutoff_hz",
        "Hz",
        "cutoff of the demodulator low-pass filters (2nd-order Butterworth)",
        gyro.electronics.lpf_cutoff_hz
    ),
    real!(
        Parameter,
        "sense_phase_deg",
        "deg",
        "phase shift of the sense demodulation",
        gyro.electronics.sense_phase_deg
    ),
    boolean!(
        "start_locked",
        "start at the steady operating point (PLL locked, envelopes settled)",
        gyro.electronics.start_locked
    ),
    boolean!(
        "auto_align",
        "apply the closed-form eigenmode coefficients and tuning gain at initialization",
        gyro.electronics.auto_align
    ),
    real!(
        Parameter,
        "alpha_resolution",
        "",
        "step of the eigenmode coefficients (0 = exact; default 1/200, fitted to the paper's ~35 dB quadrature reduction)",
        gyro.electronics.alpha_resolution
    ),
    Parameter {
        name: "fidelity",
        role: Role::Parameter,
        kind: Kind::Enumeration(FIDELITY_ITEMS),
        unit: "",
        description: "resonator model: envelope (averaged, fast) or carrier (full 3.15 MHz)",
        get: |c| match c.gyro.fidelity {
            Fidelity::Envelope => 0.0,
            Fidelity::Carrier => 1.0,
        },
        set: |c, v| {
            c.gyro.fidelity = if v == 1.0 {
                Fidelity::Carrier
            } else {
                Fidelity::Envelope
            }
        },
    },
    real!(
        Parameter,
        "rtol",
        "",
        "relative tolerance of the integration",
        gyro.rtol
    ),
    boolean!(
        "noise",
        "noise sources on (Brownian force, sense current, flicker bias, NCO phase noise)",
        gyro.noise.enabled
    ),
    Parameter {
        name: "seed",
        role: Role::Parameter,
        kind: Kind::Integer,
        unit: "",
        description: "seed of every noise source (the same seed gives the same output bit for bit)",
        get: |c| c.gyro.noise.seed as f64,
        // Whole and in [0, 2^53] by `check`, so the conversion is exact.
        set: |c, v| c.gyro.noise.seed = v as u64,
    },
    boolean!(
        "brownian_noise",
        "Brownian (thermomechanical) force noise 4 k_B T C on the modes (with noise on)",
        gyro.noise.brownian
    ),
    real!(
        Parameter,
        "sense_current_noise",
        "A/sqrt(Hz)",
        "sense-amplifier input current noise density, one-sided (0 = off)",
        gyro.noise.sense_current_noise
    ),
    real!(
        Parameter,
        "bias_instability",
        "rad/s",
        "flicker (1/f) bias of the sense channel as an IEEE 952 bias-instability coefficient (0 = off)",
        gyro.noise.bias_instability
    ),
    real!(
        Parameter,
        "nco_phase_noise",
        "rad2/Hz",
        "1/f demodulation phase noise: one-sided phase PSD at 1 Hz offset (0 = off)",
        gyro.noise.nco_phase_noise
    ),
    real!(
        Parameter,
        "noise_sample_rate",
        "Hz",
        "sampling rate of the white noise sources (the PSD is exact below a tenth of it)",
        gyro.noise.sample_rate_hz
    ),
    real!(
        Parameter,
        "tcf2_ppm_per_K2",
        "1/K2",
        "mean quadratic temperature coefficient of frequency in ppm/K^2",
        gyro.device.tcf2_ppm_per_k2
    ),
    real!(
        Parameter,
        "split_tc_ppm_per_K",
        "1/K",
        "linear temperature coefficient of the split (ppm of f0 per K)",
        gyro.device.split_tc_ppm_per_k
    ),
    real!(
        Parameter,
        "split_tc2_ppm_per_K2",
        "1/K2",
        "quadratic temperature coefficient of the split in ppm/K^2 (default fitted to Fig. 6's 6 ppm)",
        gyro.device.split_tc2_ppm_per_k2
    ),
    real!(
        Parameter,
        "q_tc_ppm_per_K",
        "1/K",
        "temperature coefficient of both modes' Q in ppm/K (default fitted to Fig. 6's 2.2 %)",
        gyro.device.q_tc_ppm_per_k
    ),
    real!(
        Parameter,
        "q_difference_pct",
        "",
        "(Q1 - Q2)/Q of the eigenmodes in percent (default fitted to Fig. 6's 3.2 %)",
        gyro.device.q_difference_pct
    ),
    real!(
        Parameter,
        "damping_axis_offset_deg",
        "deg",
        "angle of the modal damping axes from the eigen axes (0: damping follows the eigenmodes)",
        gyro.device.damping_axis_offset_deg
    ),
    real!(
        Parameter,
        "static_capacitance",
        "F",
        "BVD static capacitance C0 of one electrode pair (an estimate from the geometry)",
        gyro.device.static_capacitance
    ),
    real!(
        Parameter,
        "feedthrough_sense",
        "F",
        "drive-to-sense feedthrough capacitance (a stated level)",
        gyro.device.feedthrough_sense
    ),
    real!(
        Parameter,
        "tuning_gain_resolution",
        "",
        "step of the tuning gain (0 = exact; default 2^-27, a stated level)",
        gyro.electronics.tuning_gain_resolution
    ),
    real!(
        Parameter,
        "feedthrough_pickoff",
        "F",
        "drive-to-pickoff feedthrough capacitance (a stated level)",
        gyro.device.feedthrough_pickoff
    ),
    Parameter {
        name: "preset",
        role: Role::Parameter,
        kind: Kind::Enumeration(Preset::ITEMS),
        unit: "",
        description: "device preset: paper_simulated (R_m 1082 ohm, SF 1.62) or paper_measured (R_m 1300 ohm from Fig. 4's -23 dB, sense coupling fitted to SF 1.57); setting it writes motional_resistance and sense_coupling_ratio (set those after it to override)",
        get: |c| f64::from(c.gyro.device.preset_of().index()),
        set: |c, v| {
            let p = Preset::from_index(v as u8).unwrap_or_default();
            c.gyro.device = c.gyro.device.with_preset(p);
        },
    },
    Parameter {
        name: "mode_matching",
        role: Role::Parameter,
        kind: Kind::Enumeration(ModeMatching::ITEMS),
        unit: "",
        description: "mode-matching servo: off (the tuning gain stays as calibrated) or servo (pilot tone and lock-in keep the modes matched)",
        get: |c| f64::from(c.gyro.servo.mode.index()),
        set: |c, v| {
            c.gyro.servo.mode = if v == 1.0 {
                ModeMatching::Servo
            } else {
                ModeMatching::Off
            }
        },
    },
    real!(
        Parameter,
        "servo_pilot_hz",
        "Hz",
        "modulation frequency of the servo's pilot tone",
        gyro.servo.pilot_hz
    ),
    real!(
        Parameter,
        "servo_pilot_amplitude",
        "",
        "amplitude of the servo's pilot stiffness relative to k (1e-7: 65 deg/s in the quadrature channel)",
        gyro.servo.pilot_amplitude
    ),
    real!(
        Parameter,
        "servo_bandwidth_hz",
        "Hz",
        "closed-loop bandwidth of the mode-matching servo (below a quarter of the pilot frequency)",
        gyro.servo.bandwidth_hz
    ),
];

/// The names of [`PARAMETERS`], in table order.
pub static NAMES: [&str; PARAMETERS.len()] = {
    let mut names = [""; PARAMETERS.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = PARAMETERS[i].name;
        i += 1;
    }
    names
};

/// The table entry for `name`.
pub fn parameter(name: &str) -> Result<&'static Parameter, GyroError> {
    PARAMETERS
        .iter()
        .find(|p| p.name == name)
        .ok_or_else(|| GyroError::UnknownParameter {
            name: name.to_owned(),
            known: &NAMES,
        })
}

impl Parameter {
    /// Check that `v` is a value of this kind (finite; 0/1; whole; an item index).
    pub fn check(&self, v: f64) -> Result<(), GyroError> {
        let (name, value) = (self.name, v);
        match self.kind {
            Kind::Real if !v.is_finite() => Err(GyroError::NotFinite { name, value }),
            Kind::Boolean if v != 0.0 && v != 1.0 => Err(GyroError::NotBoolean { name, value }),
            Kind::Integer
                if !(v.is_finite() && v.fract() == 0.0 && (0.0..=2f64.powi(53)).contains(&v)) =>
            {
                Err(GyroError::NotWhole { name, value })
            }
            Kind::Enumeration(items)
                if !(v.fract() == 0.0 && v >= 0.0 && (v as usize) < items.len()) =>
            {
                Err(GyroError::NotItem { name, value, items })
            }
            _ => Ok(()),
        }
    }

    /// Parse a textual value of this kind: a number; `true`/`false`/`1`/`0`; an item name.
    pub fn parse(&self, text: &str) -> Result<f64, GyroError> {
        let t = text.trim();
        let err = |expected: Expected| GyroError::Unparsable {
            name: self.name,
            text: t.to_owned(),
            expected,
        };
        let v = match self.kind {
            Kind::Real | Kind::Integer => t.parse::<f64>().map_err(|_| err(Expected::Number))?,
            Kind::Boolean => match t {
                "true" | "1" => 1.0,
                "false" | "0" => 0.0,
                _ => return Err(err(Expected::Boolean)),
            },
            Kind::Enumeration(items) => match items.iter().position(|i| *i == t) {
                Some(k) => k as f64,
                None => return Err(err(Expected::OneOf(items))),
            },
        };
        self.check(v)?;
        Ok(v)
    }
}

impl Config {
    /// Set an entry by name (checked against its kind; domain checks follow at use).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), GyroError> {
        let p = parameter(name)?;
        p.check(value)?;
        (p.set)(self, value);
        Ok(())
    }

    /// Read an entry by name.
    pub fn get(&self, name: &str) -> Result<f64, GyroError> {
        Ok((parameter(name)?.get)(self))
    }

    /// Parse and apply `name=value`.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), GyroError> {
        let (name, value) = assignment
            .split_once('=')
            .ok_or_else(|| GyroError::NotAssignment {
                text: assignment.to_owned(),
            })?;
        let p = parameter(name.trim())?;
        let v = p.parse(value)?;
        (p.set)(self, v);
        Ok(())
    }

    /// The device parameters.
    pub fn device(&self) -> &DeviceParams {
        &self.gyro.device
    }

    /// The electronics.
    pub fn electronics(&self) -> &Electronics {
        &self.gyro.electronics
    }

    /// Analysis conditions from the inputs and electronics.
    pub fn conditions(&self) -> Conditions {
        Conditions {
            drive_voltage: self.inputs.drive_voltage,
            temperature: self.inputs.temperature,
            sense_phase_deg: self.gyro.electronics.sense_phase_deg,
            alpha_resolution: self.gyro.electronics.alpha_resolution,
            tuning_gain_resolution: self.gyro.electronics.tuning_gain_resolution,
        }
    }

    /// Validate everything that can be checked without building the model.
    pub fn validate(&self) -> Result<(), GyroError> {
        self.gyro.device.validate()?;
        self.gyro.electronics.validate(self.gyro.device.f0)?;
        self.gyro.noise.validate()?;
        self.gyro.servo.validate()?;
        self.inputs.validate()?;
        self.conditions().validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_round_trips_and_names_are_unique() {
        let mut c = Config::default();
        for (k, p) in PARAMETERS.iter().enumerate() {
            assert!(
                PARAMETERS[..k].iter().all(|q| q.name != p.name),
                "{}",
                p.name
            );
            let v = match p.kind {
                Kind::Real => 1.25 + k as f64,
                Kind::Integer => 1.0 + k as f64,
                Kind::Boolean => 0.0,
                Kind::Enumeration(items) => (items.len() - 1) as f64,
            };
            c.set(p.name, v).unwrap();
            assert_eq!(c.get(p.name).unwrap(), v, "{}", p.name);
        }
    }

    #[test]
    fn assignments_parse_and_fail_clearly() {
        let mut c = Config::default();
        c.apply_assignment("split_ppm = 50").unwrap();
        assert_eq!(c.gyro.device.split_ppm, 50.0);
        c.apply_assignment("fidelity=carrier").unwrap();
        assert_eq!(c.gyro.fidelity, Fidelity::Carrier);
        c.apply_assignment("start_locked=false").unwrap();
        assert!(!c.gyro.electronics.start_locked);
        let e = c.apply_assignment("nonsense=1").unwrap_err().to_string();
        assert!(e.contains("nonsense") && e.contains("split_ppm"), "{e}");
        let e = c.apply_assignment("f0=abc").unwrap_err().to_string();
        assert!(e.contains("f0") && e.contains("abc"), "{e}");
        let e = c.apply_assignment("fidelity=fast").unwrap_err().to_string();
        assert!(e.contains("envelope, carrier"), "{e}");
        assert!(c.apply_assignment("start_locked=maybe").is_err());
        assert!(c.apply_assignment("f0").is_err());
        assert!(c.apply_assignment("f0=inf").is_err());
    }
}
