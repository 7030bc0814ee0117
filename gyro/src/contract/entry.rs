//! The shape of one contract variable: its causality, variability and kind
//! ([`Causality`], [`Variability`], [`Kind`], [`Enumeration`]) and the [`Entry`] itself,
//! with the `const` builders the table is written with and the checks of a value
//! against it ([`Entry::check`], [`Entry::parse`]).

use super::slot::{Calculated, Input, Output, Slot};
use crate::error::{Expected, GyroError, Range};

/// Whether a variable is set by the environment, computed, or fixed at initialization
/// (the FMI causalities the gyro uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set from outside, may change during a run.
    Input,
    /// Computed by the model during a run.
    Output,
    /// Set from outside before initialization, fixed after.
    Parameter,
    /// Computed at initialization from parameters (and the initial inputs).
    CalculatedParameter,
}

/// When a variable's value may change (the FMI variabilities the gyro uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Changes continuously in time (Real inputs and outputs).
    Continuous,
    /// Changes at communication points only (Boolean outputs).
    Discrete,
    /// Fixed after initialization (parameters, calculated parameters).
    Fixed,
}

/// An enumeration type: its name and items (the value of an item is its 0-based index in
/// the library, index + 1 in the FMU).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enumeration {
    /// Type name.
    pub name: &'static str,
    /// What it selects.
    pub description: &'static str,
    /// Item names (what `--set name=item` takes), in index order.
    pub items: &'static [&'static str],
    /// The meaning of each item, in the same order.
    pub meanings: &'static [&'static str],
}

/// What kind of value a variable holds. Values travel as `f64`: a Boolean is 0 or 1, an
/// enumeration its 0-based item index, an integer an exactly representable whole number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// A whole number (within the entry's range).
    Integer,
    /// `true`/`false` (1/0).
    Boolean,
    /// One of the items.
    Enumeration(&'static Enumeration),
}

/// One variable of the contract.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// Contract name (the FMU variable name, `--set` name).
    pub name: &'static str,
    /// Where the value lives.
    pub slot: Slot,
    /// Input, output, parameter or calculated parameter.
    pub causality: Causality,
    /// When it may change.
    pub variability: Variability,
    /// Value kind.
    pub kind: Kind,
    /// SI unit (an FMU unit name, so expressible in SI base units with whole exponents;
    /// `""` for dimensionless or, as for a noise density in A/sqrt(Hz), in the description).
    pub unit: &'static str,
    /// Default display unit (`""` for none).
    pub display_unit: &'static str,
    /// Start value (inputs and parameters: the library's default); `None` for outputs
    /// and calculated parameters.
    pub start: Option<f64>,
    /// Accepted values, closed (`None`: not range-checked — Booleans, enumerations, whose
    /// items are their range, outputs and calculated parameters).
    pub range: Option<Range>,
    /// One-line meaning.
    pub description: &'static str,
    /// Inputs and parameters (by name) an output or calculated parameter depends on.
    pub depends_on: &'static [&'static str],
}

impl Entry {
    pub(super) const fn new(
        name: &'static str,
        slot: Slot,
        causality: Causality,
        kind: Kind,
    ) -> Entry {
        Entry {
            name,
            slot,
            causality,
            variability: match causality {
                Causality::Input | Causality::Output => match kind {
                    Kind::Real => Variability::Continuous,
                    _ => Variability::Discrete,
                },
                Causality::Parameter | Causality::CalculatedParameter => Variability::Fixed,
            },
            kind,
            unit: "",
            display_unit: "",
            start: None,
            range: None,
            description: "",
            depends_on: &[],
        }
    }

    pub(super) const fn input(name: &'static str, which: Input) -> Entry {
        Entry::new(name, Slot::Input(which), Causality::Input, Kind::Real)
    }

    pub(super) const fn output(name: &'static str, which: Output, kind: Kind) -> Entry {
        Entry::new(name, Slot::Output(which), Causality::Output, kind)
    }

    pub(super) const fn parameter(name: &'static str, slot: Slot, kind: Kind) -> Entry {
        Entry::new(name, slot, Causality::Parameter, kind)
    }

    pub(super) const fn calculated(name: &'static str, which: Calculated) -> Entry {
        Entry::new(
            name,
            Slot::Calculated(which),
            Causality::CalculatedParameter,
            Kind::Real,
        )
    }

    pub(super) const fn unit(mut self, unit: &'static str) -> Entry {
        self.unit = unit;
        self
    }

    pub(super) const fn display(mut self, unit: &'static str) -> Entry {
        self.display_unit = unit;
        self
    }

    pub(super) const fn start(mut self, v: f64) -> Entry {
        self.start = Some(v);
        self
    }

    pub(super) const fn range(mut self, min: f64, max: f64) -> Entry {
        self.range = Some(Range::closed(min, max));
        self
    }

    pub(super) const fn describe(mut self, text: &'static str) -> Entry {
        self.description = text;
        self
    }

    pub(super) const fn depends_on(mut self, names: &'static [&'static str]) -> Entry {
        self.depends_on = names;
        self
    }

    /// Whether the environment sets it (inputs and parameters).
    pub const fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Input | Causality::Parameter)
    }

    /// The start value (`NaN` for outputs and calculated parameters).
    pub const fn start_value(&self) -> f64 {
        match self.start {
            Some(v) => v,
            None => f64::NAN,
        }
    }

    /// Check that `v` is a value of this entry: of its kind (finite; 0/1; whole; an item
    /// index) and within its range. The error names the entry and, for a range, carries it.
    #[inline]
    pub fn check(&self, v: f64) -> Result<(), GyroError> {
        let (name, value) = (self.name, v);
        match self.kind {
            Kind::Real => {
                if !v.is_finite() {
                    return Err(GyroError::NotFinite { name, value });
                }
            }
            Kind::Boolean => {
                if v != 0.0 && v != 1.0 {
                    return Err(GyroError::NotBoolean { name, value });
                }
            }
            // Whole is checked after the range, so that a value outside the range is
            // reported with it.
            Kind::Integer => {
                if !v.is_finite() {
                    return Err(GyroError::NotWhole { name, value });
                }
            }
            Kind::Enumeration(e) => {
                if !(v.fract() == 0.0 && v >= 0.0 && (v as usize) < e.items.len()) {
                    return Err(GyroError::NotItem {
                        name,
                        value,
                        items: e.items,
                    });
                }
            }
        }
        if let Some(range) = self.range {
            if !range.contains(v) {
                return Err(GyroError::OutOfRange { name, value, range });
            }
        }
        if self.kind == Kind::Integer && v.fract() != 0.0 {
            return Err(GyroError::NotWhole { name, value });
        }
        Ok(())
    }

    /// Parse a textual value of this entry's kind (a number; `true`/`false`/`1`/`0`; an
    /// item name) and [`check`](Self::check) it.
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
            Kind::Enumeration(e) => match e.items.iter().position(|i| *i == t) {
                Some(k) => k as f64,
                None => return Err(err(Expected::OneOf(e.items))),
            },
        };
        self.check(v)?;
        Ok(v)
    }
}
