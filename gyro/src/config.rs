//! The library's named configuration: [`Config`] (device, electronics, numerics, noise
//! and the inputs' start values) read and written by the contract's names and keys
//! ([`crate::contract`]), as the command line's `--set name=value`, the population specs
//! and the FMU do. Values travel as `f64`: a Boolean is 0 or 1, an enumeration its 0-based
//! item index, an integer an exactly representable whole number.

use crate::analysis::Conditions;
use crate::closed_loop::{Calibrated, GyroConfig, Inputs};
use crate::contract::{by_name, Calculated, Entry, Slot, NAMES};
use crate::electronics::Electronics;
use crate::error::GyroError;
use crate::params::DeviceParams;

/// Everything a named parameter or input can set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Config {
    /// Device, electronics and numerics (fixed at initialization).
    pub gyro: GyroConfig,
    /// The inputs (their start values, for a simulation).
    pub inputs: Inputs,
}

/// The settable entry (an input or parameter) called `name`.
pub fn parameter(name: &str) -> Result<&'static Entry, GyroError> {
    match by_name(name) {
        Some(e) if e.is_settable() => Ok(e),
        Some(e) => Err(GyroError::NotSettable { name: e.name }),
        None => Err(GyroError::UnknownParameter {
            name: name.to_owned(),
            known: &NAMES,
        }),
    }
}

/// The value of a calculated parameter from the calibration at initialization.
pub fn calculated(cal: &Calibrated, which: Calculated) -> f64 {
    match which {
        Calculated::AppliedAlphaIn => cal.setting.alpha_in,
        Calculated::AppliedAlphaOut => cal.setting.alpha_out,
        Calculated::AppliedTuningGain => cal.setting.tuning_gain,
        Calculated::ScaleFactor => cal.scale_factor,
    }
}

impl Config {
    /// The value of an input or parameter (`NaN` for an output or calculated parameter,
    /// which a configuration does not hold).
    #[inline]
    pub fn value(&self, slot: Slot) -> f64 {
        match slot {
            Slot::Input(i) => self.inputs.get(i),
            Slot::Device(f) => self.gyro.device.get(f),
            Slot::Electronics(f) => self.gyro.electronics.get(f),
            Slot::Numerics(f) => self.gyro.get(f),
            Slot::Noise(f) => self.gyro.noise.get(f),
            Slot::Output(_) | Slot::Calculated(_) => f64::NAN,
        }
    }

    /// Store the value of an input or parameter, unchecked (outputs and calculated
    /// parameters are not held: nothing changes).
    fn store(&mut self, slot: Slot, v: f64) {
        match slot {
            Slot::Input(i) => *self.inputs.field_mut(i) = v,
            Slot::Device(f) => *self.gyro.device.field_mut(f) = v,
            Slot::Electronics(f) => self.gyro.electronics.set(f, v),
            Slot::Numerics(f) => self.gyro.set(f, v),
            Slot::Noise(f) => self.gyro.noise.set(f, v),
            Slot::Output(_) | Slot::Calculated(_) => {}
        }
    }

    /// Set the input or parameter of `entry`, checked against its kind and range (the
    /// rules between parameters follow in [`validate`](Self::validate)); on error nothing
    /// changes.
    pub fn set_entry(&mut self, entry: &Entry, value: f64) -> Result<(), GyroError> {
        if !entry.is_settable() {
            return Err(GyroError::NotSettable { name: entry.name });
        }
        entry.check(value)?;
        self.store(entry.slot, value);
        Ok(())
    }

    /// Set an input or parameter by name (see [`set_entry`](Self::set_entry)).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), GyroError> {
        self.set_entry(parameter(name)?, value)
    }

    /// Read an input or parameter by name.
    pub fn get(&self, name: &str) -> Result<f64, GyroError> {
        Ok(self.value(parameter(name)?.slot))
    }

    /// Parse and apply `name=value`.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), GyroError> {
        let (name, value) = assignment
            .split_once('=')
            .ok_or_else(|| GyroError::NotAssignment {
                text: assignment.to_owned(),
            })?;
        let e = parameter(name.trim())?;
        let v = e.parse(value)?;
        self.store(e.slot, v);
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
        self.inputs.conditions(&self.gyro.electronics)
    }

    /// Validate everything that can be checked without building the model: every value
    /// against its range in the contract table, then the rules between values.
    pub fn validate(&self) -> Result<(), GyroError> {
        self.gyro.device.validate()?;
        self.gyro.electronics.validate(self.gyro.device.f0)?;
        self.gyro.noise.validate()?;
        self.gyro.servo.validate()?;
        for f in crate::contract::Numeric::ALL {
            f.entry().check(self.gyro.get(f))?;
        }
        self.inputs.validate()?;
        self.conditions().validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::Fidelity;
    use crate::contract::{Kind, CONTRACT};

    #[test]
    fn every_entry_round_trips_and_names_are_unique() {
        let mut c = Config::default();
        for p in CONTRACT.iter().filter(|p| p.is_settable()) {
            // A value inside the range other than the start, of the entry's kind.
            let v = match p.kind {
                Kind::Real | Kind::Integer => {
                    let r = p.range.unwrap();
                    let mid = 0.5 * r.min + 0.5 * r.max;
                    if p.kind == Kind::Integer {
                        mid.floor()
                    } else {
                        mid
                    }
                }
                Kind::Boolean => 1.0 - p.start_value(),
                Kind::Enumeration(e) => (e.items.len() - 1) as f64,
            };
            c.set(p.name, v).unwrap();
            assert_eq!(c.get(p.name).unwrap(), v, "{}", p.name);
            assert_eq!(c.value(p.slot), v, "{}", p.name);
        }
        let e = c.set("rate_estimate", 1.0).unwrap_err().to_string();
        assert!(e.contains("rate_estimate") && e.contains("computed"), "{e}");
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
        let e = c.apply_assignment("f0=1").unwrap_err().to_string();
        assert!(e.contains("f0") && e.contains("[1000, 1e8]"), "{e}");
    }
}
