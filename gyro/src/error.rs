//! The errors of the gyroscope model ([`GyroError`]), each variant carrying the values that
//! explain it: the parameter's name and value with the bound it broke ([`Range`]), the two
//! parameters of an inconsistent combination and the rule between them ([`Rule`]), the fault
//! of a serialized state with its byte offset ([`StateFault`]).
//!
//! Names are the contract names of the parameters and inputs (the FMU variable names of
//! DESIGN.md section 7) where there is one.

use solver::modal::ModalError;
use solver::noise::NoiseError;
use solver::ode::OdeError;
use std::fmt;

/// An interval of accepted values; each end closed or open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
    /// The lower end itself is excluded.
    pub min_exclusive: bool,
    /// The upper end itself is excluded.
    pub max_exclusive: bool,
}

impl Range {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_exclusive: false,
            max_exclusive: false,
        }
    }

    /// `(min, max)`.
    pub const fn open(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_exclusive: true,
            max_exclusive: true,
        }
    }

    /// `[min, max)`.
    pub const fn closed_open(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_exclusive: false,
            max_exclusive: true,
        }
    }

    /// Whether `v` lies in the interval (never for NaN).
    #[inline]
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.min_exclusive {
            v > self.min
        } else {
            v >= self.min
        };
        let below = if self.max_exclusive {
            v < self.max
        } else {
            v <= self.max
        };
        above && below
    }
}

impl fmt::Display for Range {
    /// Interval notation, `[1, 1000]`, `(0, 180)`, `[0, 1000000)`, `[1e-14, 0.01]`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_exclusive { '(' } else { '[' };
        let close = if self.max_exclusive { ')' } else { ']' };
        write!(f, "{open}{}, {}{close}", Num(self.min), Num(self.max))
    }
}

/// A bound as written by hand: plain decimals for moderate magnitudes, exponent form for
/// tiny or huge ones (`1e-14`, not `0.00000000000001`).
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// A rule between two parameters (or a parameter and an input) that their values break.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// `|q_mismatch_ppm|/2 + |cross_damping_ppm| < 1e6`: each mode's damping stays positive.
    DampingDefinite,
    /// The damping matrix must be positive definite for the Brownian force noise.
    BrownianDamping,
    /// `lpf_cutoff_hz ≤ 0.05 f0`: the demodulators separate baseband from the `2 f0` products.
    CutoffBelowCarrier,
    /// Each mode's frequency factor `1 + a_i ΔT + b_i ΔT²` and the Q factor `1 + κ_Q ΔT`
    /// stay positive at the temperature.
    FrequencyPositive,
    /// Quantized eigenmode coefficients (`alpha_resolution > 0`) cannot vary within a step.
    QuantizedCoefficientsHeld,
    /// The tuning loop closed through the pickoff feedthrough keeps a positive return
    /// difference, `1 − C_fp g k_ref / η_d² > 0`.
    FeedbackLoopStable,
    /// A range's upper end above its lower end (and at least two points).
    IncreasingRange,
    /// The mode-matching servo's bandwidth below a quarter of its pilot frequency.
    ServoBelowPilot,
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Rule::DampingDefinite => {
                "make the damping matrix indefinite (|q_mismatch_ppm|/2 + |cross_damping_ppm| \
                 must be < 1e6 ppm)"
            }
            Rule::BrownianDamping => {
                "the damping matrix must be positive definite for Brownian noise"
            }
            Rule::CutoffBelowCarrier => {
                "the cutoff must be below 5 % of f0 to filter the 2 f0 demodulation products"
            }
            Rule::FrequencyPositive => {
                "drive a natural frequency or a quality factor to zero (each mode's \
                 1 + a_i (T - 300 K) + b_i (T - 300 K)^2 and 1 + q_tc_ppm_per_K 1e-6 (T - 300 K) \
                 must be > 0)"
            }
            Rule::QuantizedCoefficientsHeld => {
                "quantized coefficients cannot be interpolated within a step; set alpha \
                 derivatives to 0"
            }
            Rule::ServoBelowPilot => {
                "the servo bandwidth must be below a quarter of the pilot frequency (the \
                 lock-in averages over the pilot's periods)"
            }
            Rule::IncreasingRange => {
                "be above the lower end of the range (with at least two points)"
            }
            Rule::FeedbackLoopStable => {
                "close the tuning loop through the pickoff feedthrough with a non-positive \
                 return difference (1 - feedthrough_pickoff g k_ref / eta_d^2 must be > 0)"
            }
        })
    }
}

/// What a parameter's text failed to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expected {
    /// A decimal number.
    Number,
    /// `true`/`false`/`1`/`0`.
    Boolean,
    /// One of these item names.
    OneOf(&'static [&'static str]),
}

impl fmt::Display for Expected {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expected::Number => f.write_str("a number"),
            Expected::Boolean => f.write_str("true or false"),
            Expected::OneOf(items) => write!(f, "one of {}", items.join(", ")),
        }
    }
}

/// Why a serialized `Gyro` state is refused (with [`GyroError::BadState`]'s
/// byte offset).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateFault {
    /// Shorter than the header and checksum.
    #[error("{len} bytes, shorter than header and checksum")]
    TooShort {
        /// Length of the buffer.
        len: usize,
    },
    /// Not a gyro state.
    #[error("not a gyro state (magic)")]
    BadMagic,
    /// Another format version.
    #[error("format version {found}, this build reads {expected}")]
    Version {
        /// The version in the buffer.
        found: u32,
        /// The version this build reads.
        expected: u32,
    },
    /// The declared payload length is not what the buffer holds.
    #[error("payload length {declared}, the buffer holds {actual}")]
    Length {
        /// Declared length.
        declared: u64,
        /// Bytes between header and checksum.
        actual: u64,
    },
    /// The checksum does not match.
    #[error("checksum mismatch (corrupt state): stored {stored:#018x}, computed {computed:#018x}")]
    Checksum {
        /// The checksum in the buffer.
        stored: u64,
        /// The checksum of the bytes.
        computed: u64,
    },
    /// The payload ends in the middle of a field.
    #[error("payload ends early, reading {field}")]
    Truncated {
        /// The field being read.
        field: &'static str,
    },
    /// Bytes left after the last field.
    #[error("{count} trailing bytes in the payload")]
    Trailing {
        /// How many.
        count: usize,
    },
    /// A real field that must be finite is not.
    #[error("{field} = {value} is not finite")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A Boolean or enumeration byte that is none of its values.
    #[error("{field}: byte {byte} is not a valid value")]
    BadByte {
        /// The field.
        field: &'static str,
        /// The byte found.
        byte: u8,
    },
    /// The noise generator's state has another number of words than its configuration needs.
    #[error("{found} noise state words, expected {expected}")]
    NoiseLength {
        /// Words in the buffer.
        found: usize,
        /// Words the configuration needs.
        expected: usize,
    },
    /// Tolerances the integrator or the exponential propagator refuse.
    #[error("{of} tolerances: {error}")]
    Tolerances {
        /// Which of the two.
        of: &'static str,
        /// Their error.
        error: OdeError,
    },
    /// A noise generator state that does not restore.
    #[error("noise state: {0}")]
    Noise(Box<GyroError>),
}

/// Errors of the gyroscope model; each names what was wrong and carries the values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GyroError {
    /// A parameter or input that must be finite is not.
    #[error("parameter `{name}` = {value}: must be finite")]
    NotFinite {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter that must be finite and positive is not.
    #[error("parameter `{name}` = {value}: must be finite and > 0")]
    NotPositive {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter that must be finite and non-negative is not.
    #[error("parameter `{name}` = {value}: must be finite and >= 0")]
    Negative {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter or input outside its accepted interval (or not finite).
    #[error("parameter `{name}` = {value}: out of range, must lie in {range}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The accepted interval.
        range: Range,
    },
    /// The time derivative of an input is not finite.
    #[error("input `{name}`: derivative {value} must be finite")]
    DerivativeNotFinite {
        /// Input name.
        name: &'static str,
        /// The rejected derivative.
        value: f64,
    },
    /// Two values that break a rule between them.
    #[error("parameters `{name}` = {value} and `{other}` = {other_value}: {rule}")]
    Inconsistent {
        /// The parameter reported first (the one to change, usually).
        name: &'static str,
        /// Its value.
        value: f64,
        /// The other parameter.
        other: &'static str,
        /// Its value.
        other_value: f64,
        /// The rule they break.
        rule: Rule,
    },
    /// The drive amplitude is zero at initialization, where it calibrates the scale factor.
    #[error(
        "input `drive_voltage` = {value}: must be > 0 at initialization to calibrate the scale \
         factor"
    )]
    NoDriveAtStart {
        /// The drive amplitude (V).
        value: f64,
    },
    /// The sense channel does not see the rate at the operating point.
    #[error(
        "scale factor {value} A s/rad: the sense channel does not see the rate at this operating \
         point"
    )]
    NoScaleFactor {
        /// The scale factor found.
        value: f64,
    },
    /// The mode-matching servo's pilot does not reach the rate channel at the operating
    /// point (no loop gain).
    #[error(
        "mode_matching = servo: the pilot's in-phase response changes by {slope} A per unit          tuning gain at the operating point, no signal to servo on"
    )]
    NoServoSignal {
        /// `∂I_s/∂g` found.
        slope: f64,
    },
    /// The servo runs in the envelope fidelity only.
    #[error("mode_matching = servo needs fidelity = envelope")]
    ServoNeedsEnvelope,
    /// The seed of the noise sources does not travel exactly as an `f64`.
    #[error("parameter `seed` = {value}: must lie in [0, 2^53]")]
    SeedTooLarge {
        /// The seed given.
        value: u64,
    },
    /// A parameter value of a Boolean that is neither 0 nor 1.
    #[error("parameter `{name}` = {value}: must be a Boolean (0 or 1)")]
    NotBoolean {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// An integer parameter that is not a whole number (its range is checked as every
    /// entry's: [`GyroError::OutOfRange`]).
    #[error("parameter `{name}` = {value}: must be a whole number")]
    NotWhole {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// An enumeration value that is not an item index.
    #[error(
        "parameter `{name}` = {value}: is not an item index of the enumeration (0 to {}: {})",
        items.len().saturating_sub(1), items.join(", ")
    )]
    NotItem {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The items, in index order.
        items: &'static [&'static str],
    },
    /// A parameter's text that is not a value of its kind.
    #[error("parameter `{name}`: `{text}` is not {expected}")]
    Unparsable {
        /// Parameter name.
        name: &'static str,
        /// The text given.
        text: String,
        /// What it should have been.
        expected: Expected,
    },
    /// A parameter name that does not exist.
    #[error("unknown parameter `{name}`; known: {}", known.join(", "))]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The accepted names.
        known: &'static [&'static str],
    },
    /// An output or calculated parameter given a value.
    #[error(
        "`{name}` is computed by the model (an output or calculated parameter): it cannot be set"
    )]
    NotSettable {
        /// Its name.
        name: &'static str,
    },
    /// An assignment that is not of the form `name=value`.
    #[error("`{text}`: expected name=value")]
    NotAssignment {
        /// The text given.
        text: String,
    },
    /// A matrix entry that is not finite.
    #[error("matrix `{matrix}`: entry ({row}, {col}) = {value} must be finite")]
    MatrixEntry {
        /// Which matrix.
        matrix: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// An electrode direction of zero length.
    #[error("electrode vector {which} is zero")]
    ZeroElectrode {
        /// `a` or `b`.
        which: &'static str,
    },
    /// The two electrodes of a pair are parallel within rounding.
    #[error(
        "parameter `electrode_pair_angle_deg` = {angle_deg}: electrodes of a pair must not be \
         parallel"
    )]
    ParallelElectrodes {
        /// The angle between them (degrees).
        angle_deg: f64,
    },
    /// A frequency sweep that cannot be taken.
    #[error(
        "sweep from {f_lo} to {f_hi} Hz with {points} points: needs 0 < f_lo < f_hi and at least \
         2 points"
    )]
    BadSweep {
        /// Lower frequency (Hz).
        f_lo: f64,
        /// Upper frequency (Hz).
        f_hi: f64,
        /// Number of points.
        points: usize,
    },
    /// A vector or matrix has the wrong size.
    #[error("{what}: size {got}, expected {expected}")]
    Dimension {
        /// What was being built.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        got: usize,
    },
    /// No eigenmode coefficient puts the virtual electrode on a mode.
    #[error("no eigenmode coefficient reaches a mode with the {pair} pair")]
    Unreachable {
        /// Which electrode pair.
        pair: &'static str,
    },
    /// The dynamic stiffness is singular at a frequency (an undamped resonance).
    #[error("dynamic stiffness singular at ω = {omega:e} rad/s")]
    Singular {
        /// Angular frequency.
        omega: f64,
    },
    /// A search (resonance, bandwidth) found no solution in its range.
    #[error("{what}: no solution found between {lo:e} and {hi:e}")]
    NotFound {
        /// What was searched.
        what: &'static str,
        /// Lower end of the range.
        lo: f64,
        /// Upper end of the range.
        hi: f64,
    },
    /// Modal analysis failed.
    #[error("modal analysis: {0}")]
    Modal(#[from] ModalError),
    /// Time integration failed.
    #[error("integration: {0}")]
    Ode(#[from] OdeError),
    /// A quantity computed from finite parameters at initialization is not finite (the
    /// parameters are outside the model's domain, e.g. an effective mass of `DBL_MIN`).
    #[error("`{name}` = {value}, computed from the parameters at initialization, is not finite: a parameter is outside the model's domain")]
    DerivedNotFinite {
        /// The quantity.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// One step needed more work than its budget (in internal steps of 12 right-hand-side
    /// evaluations' work each)
    /// ([`Gyro::advance_within`](crate::Gyro::advance_within)).
    #[error("the step needs more work than its budget of {limit} internal steps (one internal step: the work of 12 right-hand-side evaluations; see max_internal_steps); it was stopped {reached:e} s into the step")]
    WorkLimit {
        /// The internal steps it was given.
        limit: u64,
        /// How far into the step it had got (s).
        reached: f64,
    },
    /// A noise source could not be built, advanced or restored.
    #[error("noise: {0}")]
    Noise(#[from] NoiseError),
    /// A serialized `Gyro` state that cannot be restored (foreign, truncated,
    /// corrupt, or of another format version).
    #[error("serialized gyro state rejected at byte {offset}: {fault}")]
    BadState {
        /// Byte offset where the problem was found.
        offset: usize,
        /// What is wrong.
        fault: StateFault,
    },
}

impl GyroError {
    /// Whether the error is about the values given (a parameter or input name that does
    /// not exist, a value outside its domain, a combination that breaks a rule), rather
    /// than a failure of the model on accepted values.
    pub fn is_parameter(&self) -> bool {
        matches!(
            self,
            GyroError::NotFinite { .. }
                | GyroError::NotPositive { .. }
                | GyroError::Negative { .. }
                | GyroError::OutOfRange { .. }
                | GyroError::DerivativeNotFinite { .. }
                | GyroError::Inconsistent { .. }
                | GyroError::NoDriveAtStart { .. }
                | GyroError::SeedTooLarge { .. }
                | GyroError::NotBoolean { .. }
                | GyroError::NotWhole { .. }
                | GyroError::NotItem { .. }
                | GyroError::Unparsable { .. }
                | GyroError::UnknownParameter { .. }
                | GyroError::NotSettable { .. }
                | GyroError::NotAssignment { .. }
                | GyroError::ParallelElectrodes { .. }
        )
    }

    /// Check that `value` lies in `range`, else [`GyroError::OutOfRange`] naming it.
    pub fn check_range(name: &'static str, value: f64, range: Range) -> Result<(), GyroError> {
        if range.contains(value) {
            Ok(())
        } else {
            Err(GyroError::OutOfRange { name, value, range })
        }
    }

    /// Check that `value` is finite and > 0, else [`GyroError::NotPositive`].
    pub fn check_positive(name: &'static str, value: f64) -> Result<(), GyroError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(GyroError::NotPositive { name, value })
        }
    }

    /// Check that `value` is finite and ≥ 0, else [`GyroError::Negative`].
    pub fn check_non_negative(name: &'static str, value: f64) -> Result<(), GyroError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(GyroError::Negative { name, value })
        }
    }

    /// Check that `value` is finite, else [`GyroError::NotFinite`].
    pub fn check_finite(name: &'static str, value: f64) -> Result<(), GyroError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(GyroError::NotFinite { name, value })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_contain_and_print_their_ends() {
        let r = Range::closed(1.0, 1000.0);
        assert!(r.contains(1.0) && r.contains(1000.0) && !r.contains(0.999));
        assert!(!r.contains(f64::NAN));
        assert_eq!(r.to_string(), "[1, 1000]");
        let o = Range::open(0.0, 180.0);
        assert!(!o.contains(0.0) && !o.contains(180.0) && o.contains(90.0));
        assert_eq!(o.to_string(), "(0, 180)");
        assert_eq!(Range::closed_open(0.0, 1e6).to_string(), "[0, 1000000)");
        assert_eq!(Range::closed(1e-14, 1e-2).to_string(), "[1e-14, 0.01]");
    }

    #[test]
    fn messages_carry_names_values_and_bounds() {
        let e = GyroError::check_range("temperature", 1e4, Range::closed(1.0, 1000.0));
        let m = e.unwrap_err().to_string();
        assert!(
            m.contains("`temperature`") && m.contains("10000") && m.contains("[1, 1000]"),
            "{m}"
        );
        let e = GyroError::Inconsistent {
            name: "lpf_cutoff_hz",
            value: 2e5,
            other: "f0",
            other_value: 3.15e6,
            rule: Rule::CutoffBelowCarrier,
        };
        let m = e.to_string();
        assert!(
            m.contains("200000") && m.contains("3150000") && m.contains("5 %"),
            "{m}"
        );
        let e = GyroError::UnknownParameter {
            name: "nonsense".into(),
            known: &["f0", "split_ppm"],
        };
        assert_eq!(
            e.to_string(),
            "unknown parameter `nonsense`; known: f0, split_ppm"
        );
        let e = GyroError::BadState {
            offset: 8,
            fault: StateFault::Version {
                found: 2,
                expected: 3,
            },
        };
        assert_eq!(
            e.to_string(),
            "serialized gyro state rejected at byte 8: format version 2, this build reads 3"
        );
    }
}
