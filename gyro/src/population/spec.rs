//! The population spec: its TOML form, checked key by key with messages that name the line.
//!
//! ```toml
//! devices = 1000
//! seed = 7
//! operation = "eigenmode"            # or "conventional"
//! noise_seconds = 0                  # > 0: a noisy run per device, adds ARW and bias instability
//! [parameters]                       # any parameter of the FMU's table, by its name
//! split_ppm = { normal = [107.0, 40.0] }         # mean, standard deviation
//! misalignment_deg = { uniform = [0.0, 45.0] }   # low, high
//! quality_factor = { lognormal = [6300.0, 0.05] }  # median, sigma of ln
//! cross_damping_ppm = { truncated_normal = [0.0, 20.0, -60.0, 60.0] }  # mean, sd, low, high
//! alpha_resolution = 0.008                       # a number fixes it
//! [criteria]                         # figure = [low, high]
//! split_after_tuning_ppm = [0.0, 1.0]
//! quadrature_reduction_db = [30.0, 1e9]
//! scale_factor_nA_per_dps = [1.5, 1.75]
//! ```
//!
//! `devices` is required; `seed` defaults to 0, `operation` to `eigenmode`, `noise_seconds`
//! to 0 (otherwise at least 10 s, so that the Allan fit has points above 0.25 s with ten or
//! more degrees of freedom). Errors are reported in the order of the file. Parameters
//! and criteria are kept in the order of their tables (the parameter table, then
//! [`FIGURES`](super::figures::FIGURES)), whatever their order in the file.

use super::distribution::{Distribution, DistributionError, FORMS};
use super::figures::{self, Figure};
use crate::config;
use crate::contract::{Entry, Kind, CONTRACT};
use crate::error::GyroError;
use std::borrow::Cow;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// Eigenmode operation or the conventional one (see the [module docs](super)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Operation {
    /// Virtual electrodes on the eigenmodes, then frequency tuning.
    #[default]
    Eigenmode,
    /// Physical electrode axes (`α = 1`), frequency tuning only.
    Conventional,
}

impl Operation {
    /// The spec's name.
    pub fn name(self) -> &'static str {
        match self {
            Operation::Eigenmode => "eigenmode",
            Operation::Conventional => "conventional",
        }
    }
}

/// One parameter of the spec.
#[derive(Debug, Clone, Copy)]
pub struct ParameterSpec {
    /// The table entry.
    pub parameter: &'static Entry,
    /// How it is drawn.
    pub distribution: Distribution,
}

/// One criterion: `low <= figure <= high`.
#[derive(Debug, Clone, Copy)]
pub struct Criterion {
    /// The figure.
    pub figure: &'static Figure,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

impl Criterion {
    /// Whether `value` meets it (NaN never does).
    pub fn passes(&self, value: f64) -> bool {
        value >= self.low && value <= self.high
    }
}

/// A checked population spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Number of devices (indices `0..devices`).
    pub devices: u64,
    /// The study's seed.
    pub seed: u64,
    /// Eigenmode or conventional operation.
    pub operation: Operation,
    /// Length of each device's noisy run (s); 0 = none.
    pub noise_seconds: f64,
    /// The parameters, in table order.
    pub parameters: Vec<ParameterSpec>,
    /// The criteria, in figure-table order.
    pub criteria: Vec<Criterion>,
}

/// Shortest noisy run (s): the Allan fit reads τ ≥ 0.25 s with ≥ 10 degrees of freedom.
pub const MIN_NOISE_SECONDS: f64 = 10.0;

/// Largest device count and seed (exact as an `f64`, as every number of the table).
pub const MAX_COUNT: u64 = 1 << 53;

/// A spec that cannot be used; every variant but [`Missing`](SpecError::Missing) names the
/// line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// Not TOML.
    #[error("line {line}: {}", source.message())]
    Syntax {
        /// Line of the error.
        line: usize,
        /// The parser's error.
        source: toml::de::Error,
    },
    /// A required key is absent.
    #[error("missing `{key}`")]
    Missing {
        /// The key.
        key: &'static str,
    },
    /// A key that is not part of the spec.
    #[error("line {line}: unknown key `{key}`; known: devices, seed, operation, noise_seconds, [parameters], [criteria]")]
    UnknownKey {
        /// Line of the key.
        line: usize,
        /// The key.
        key: String,
    },
    /// A value of the wrong type.
    #[error("line {line}: `{key}` must be {expected}, found {found}")]
    Type {
        /// Line of the value.
        line: usize,
        /// The key.
        key: String,
        /// What it must be.
        expected: &'static str,
        /// The TOML type found.
        found: &'static str,
    },
    /// A number out of its range.
    #[error("line {line}: `{key}` = {value} must be {expected}")]
    Range {
        /// Line of the value.
        line: usize,
        /// The key.
        key: String,
        /// The value.
        value: f64,
        /// The range.
        expected: &'static str,
    },
    /// An operation that does not exist.
    #[error("line {line}: operation `{found}` is not one of eigenmode, conventional")]
    Operation {
        /// Line of the value.
        line: usize,
        /// The value.
        found: String,
    },
    /// A parameter name that is not in the table.
    #[error("line {line}: unknown parameter `{name}`; known: {known}")]
    UnknownParameter {
        /// Line of the name.
        line: usize,
        /// The name.
        name: String,
        /// The table's names, comma-separated.
        known: String,
    },
    /// A parameter the population sets itself.
    #[error("line {line}: parameter `{name}` cannot be set by a population spec: {set_by}")]
    NotSettable {
        /// Line of the name.
        line: usize,
        /// The name.
        name: String,
        /// Who sets it.
        set_by: SetBy,
    },
    /// A fixed value the parameter's kind refuses.
    #[error("line {line}: {source}")]
    Value {
        /// Line of the value.
        line: usize,
        /// The table's check.
        source: GyroError,
    },
    /// An inline table that is not one distribution form.
    #[error("line {line}: parameter `{name}`: {form} is not a distribution; use a number or one of {{ normal = [mean, sd] }}, {{ uniform = [low, high] }}, {{ lognormal = [median, sigma] }}, {{ truncated_normal = [mean, sd, low, high] }}")]
    Form {
        /// Line of the value.
        line: usize,
        /// The parameter.
        name: String,
        /// What was found (the keys given).
        form: String,
    },
    /// A distribution with the wrong number of arguments.
    #[error("line {line}: parameter `{name}`: `{form}` takes {expected} numbers, found {found}")]
    Arity {
        /// Line of the arguments.
        line: usize,
        /// The parameter.
        name: String,
        /// The form.
        form: &'static str,
        /// Numbers it takes.
        expected: usize,
        /// Numbers given.
        found: usize,
    },
    /// Impossible distribution arguments.
    #[error("line {line}: parameter `{name}`: {form} {args:?}: {source}")]
    Distribution {
        /// Line of the arguments.
        line: usize,
        /// The parameter.
        name: String,
        /// The form.
        form: &'static str,
        /// The arguments.
        args: Vec<f64>,
        /// What is wrong.
        source: DistributionError,
    },
    /// A distribution for a parameter that is not a real number.
    #[error("line {line}: parameter `{name}` is a Boolean, integer or enumeration: it takes a fixed number, not a distribution")]
    NotReal {
        /// Line of the value.
        line: usize,
        /// The parameter.
        name: String,
    },
    /// A criterion on a figure that does not exist.
    #[error("line {line}: unknown figure `{name}`; known: {known}")]
    UnknownFigure {
        /// Line of the name.
        line: usize,
        /// The name.
        name: String,
        /// The figure names, comma-separated.
        known: String,
    },
    /// A criterion that is not `[low, high]` with `low <= high`.
    #[error("line {line}: criterion `{name}` must be [low, high] with low <= high (numbers, not NaN), found {found}")]
    Criterion {
        /// Line of the value.
        line: usize,
        /// The figure.
        name: String,
        /// What was found.
        found: String,
    },
    /// A noise criterion without a noisy run.
    #[error("line {line}: criterion `{name}` needs a noisy run: set noise_seconds > 0")]
    NeedsNoise {
        /// Line of the name.
        line: usize,
        /// The figure.
        name: String,
    },
}

/// Who sets a parameter that a population spec cannot set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetBy {
    /// Every device is analyzed and run at zero rate.
    ZeroRate,
    /// The calibration of the spec's `operation` sets it.
    Calibration,
    /// The calibration follows `operation`.
    Operation,
    /// Noise is on exactly in the runs of `noise_seconds`.
    NoiseSeconds,
    /// Each device's noise is seeded from the spec's seed and its index.
    DeviceSeed,
    /// The noisy runs use the envelope fidelity.
    EnvelopeFidelity,
}

impl std::fmt::Display for SetBy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SetBy::ZeroRate => "the population analyzes and runs each device at zero rate",
            SetBy::Calibration => "the calibration sets it (see `operation`)",
            SetBy::Operation => "the calibration follows `operation`",
            SetBy::NoiseSeconds => "noise is on exactly in the runs of `noise_seconds`",
            SetBy::DeviceSeed => "each device's noise is seeded from the spec's seed and its index",
            SetBy::EnvelopeFidelity => "the noisy runs use the envelope fidelity",
        })
    }
}

/// Parameters a population sets itself, with who sets them.
const NOT_SETTABLE: &[(&str, SetBy)] = &[
    ("rate", SetBy::ZeroRate),
    ("alpha_in", SetBy::Calibration),
    ("alpha_out", SetBy::Calibration),
    ("tuning_gain", SetBy::Calibration),
    ("auto_align", SetBy::Operation),
    ("noise", SetBy::NoiseSeconds),
    ("seed", SetBy::DeviceSeed),
    ("fidelity", SetBy::EnvelopeFidelity),
];

/// Why [`Spec::fix`] refuses a value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FixError {
    /// Not a parameter of the table, or a value its range refuses.
    #[error(transparent)]
    Gyro(#[from] GyroError),
    /// A parameter the population sets itself.
    #[error("parameter `{name}` cannot be set by a population spec: {set_by}")]
    NotSettable {
        /// The parameter.
        name: &'static str,
        /// Who sets it.
        set_by: SetBy,
    },
}

/// The 1-based line of byte `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    1 + text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// A table's entries in the order of the file (the parser keeps them sorted by key), so
/// that the first error reported is the first in the file.
fn in_file_order<'a, 'i>(
    t: &'a DeTable<'i>,
) -> Vec<(&'a Spanned<Cow<'i, str>>, &'a Spanned<DeValue<'i>>)> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// The TOML type name of a value.
fn type_name(v: &DeValue<'_>) -> &'static str {
    v.type_str()
}

/// A number (integer or float) or `None`.
fn number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .ok()
            .map(|x| x as f64),
        DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
        _ => None,
    }
}

struct Cx<'t> {
    text: &'t str,
}

impl Cx<'_> {
    fn line<T>(&self, s: &Spanned<T>) -> usize {
        line_of(self.text, s.span().start)
    }

    fn number(&self, key: &str, v: &Spanned<DeValue<'_>>) -> Result<f64, SpecError> {
        number(v.get_ref()).ok_or_else(|| SpecError::Type {
            line: self.line(v),
            key: key.to_owned(),
            expected: "a number",
            found: type_name(v.get_ref()),
        })
    }

    fn count(&self, key: &str, v: &Spanned<DeValue<'_>>, min: u64) -> Result<u64, SpecError> {
        let line = self.line(v);
        let DeValue::Integer(i) = v.get_ref() else {
            return Err(SpecError::Type {
                line,
                key: key.to_owned(),
                expected: "a whole number",
                found: type_name(v.get_ref()),
            });
        };
        let x = i64::from_str_radix(i.as_str(), i.radix()).unwrap_or(i64::MIN);
        match u64::try_from(x) {
            Ok(n) if (min..=MAX_COUNT).contains(&n) => Ok(n),
            _ => Err(SpecError::Range {
                line,
                key: key.to_owned(),
                value: x as f64,
                expected: if min == 0 {
                    "a whole number in [0, 2^53]"
                } else {
                    "a whole number in [1, 2^53]"
                },
            }),
        }
    }

    fn table<'a, 'i>(
        &self,
        key: &str,
        v: &'a Spanned<DeValue<'i>>,
    ) -> Result<&'a DeTable<'i>, SpecError> {
        v.get_ref().as_table().ok_or_else(|| SpecError::Type {
            line: self.line(v),
            key: key.to_owned(),
            expected: "a table",
            found: type_name(v.get_ref()),
        })
    }

    fn parameter(
        &self,
        key: &Spanned<Cow<'_, str>>,
        v: &Spanned<DeValue<'_>>,
    ) -> Result<ParameterSpec, SpecError> {
        let name: &str = key.get_ref();
        let line = self.line(key);
        let parameter = config::parameter(name).map_err(|_| SpecError::UnknownParameter {
            line,
            name: name.to_owned(),
            known: CONTRACT
                .iter()
                .filter(|p| p.is_settable())
                .filter(|p| NOT_SETTABLE.iter().all(|(n, _)| *n != p.name))
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", "),
        })?;
        if let Some(&(_, set_by)) = NOT_SETTABLE.iter().find(|(n, _)| *n == name) {
            return Err(SpecError::NotSettable {
                line,
                name: name.to_owned(),
                set_by,
            });
        }
        let vline = self.line(v);
        let distribution = match v.get_ref() {
            DeValue::Integer(_) | DeValue::Float(_) => {
                let x = self.number(name, v)?;
                parameter.check(x).map_err(|source| SpecError::Value {
                    line: vline,
                    source,
                })?;
                Distribution::Fixed(x)
            }
            DeValue::Boolean(b) if parameter.kind == Kind::Boolean => {
                Distribution::Fixed(if *b { 1.0 } else { 0.0 })
            }
            DeValue::String(s) if matches!(parameter.kind, Kind::Enumeration(_)) => {
                let x = parameter.parse(s).map_err(|source| SpecError::Value {
                    line: vline,
                    source,
                })?;
                Distribution::Fixed(x)
            }
            DeValue::Table(t) => {
                if parameter.kind != Kind::Real {
                    return Err(SpecError::NotReal {
                        line: vline,
                        name: name.to_owned(),
                    });
                }
                let mut entries = t.iter();
                let (form_key, args) = match (entries.next(), entries.next()) {
                    (Some(e), None) => e,
                    _ => {
                        return Err(SpecError::Form {
                            line: vline,
                            name: name.to_owned(),
                            form: format!(
                                "{{ {} }}",
                                t.iter()
                                    .map(|(k, _)| k.get_ref().as_ref())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        })
                    }
                };
                let form_name: &str = form_key.get_ref();
                let Some(&(form, arity)) = FORMS.iter().find(|(f, _)| *f == form_name) else {
                    return Err(SpecError::Form {
                        line: self.line(form_key),
                        name: name.to_owned(),
                        form: format!("`{form_name}`"),
                    });
                };
                let aline = self.line(args);
                let Some(array) = args.get_ref().as_array() else {
                    return Err(SpecError::Type {
                        line: aline,
                        key: format!("{name}.{form}"),
                        expected: "an array of numbers",
                        found: type_name(args.get_ref()),
                    });
                };
                if array.len() != arity {
                    return Err(SpecError::Arity {
                        line: aline,
                        name: name.to_owned(),
                        form,
                        expected: arity,
                        found: array.len(),
                    });
                }
                let nums = array
                    .iter()
                    .map(|a| self.number(&format!("{name}.{form}"), a))
                    .collect::<Result<Vec<f64>, _>>()?;
                match Distribution::from_form(form, &nums) {
                    Some(Ok(d)) => d,
                    Some(Err(source)) => {
                        return Err(SpecError::Distribution {
                            line: aline,
                            name: name.to_owned(),
                            form,
                            args: nums,
                            source,
                        })
                    }
                    None => {
                        return Err(SpecError::Form {
                            line: aline,
                            name: name.to_owned(),
                            form: format!("`{form}`"),
                        })
                    }
                }
            }
            other => {
                return Err(SpecError::Type {
                    line: vline,
                    key: name.to_owned(),
                    expected: "a number or a distribution",
                    found: type_name(other),
                })
            }
        };
        Ok(ParameterSpec {
            parameter,
            distribution,
        })
    }

    fn criterion(
        &self,
        key: &Spanned<Cow<'_, str>>,
        v: &Spanned<DeValue<'_>>,
    ) -> Result<Criterion, SpecError> {
        let name: &str = key.get_ref();
        let figure = figures::figure(name).ok_or_else(|| SpecError::UnknownFigure {
            line: self.line(key),
            name: name.to_owned(),
            known: figures::known(),
        })?;
        let bad = |found: String| SpecError::Criterion {
            line: self.line(v),
            name: name.to_owned(),
            found,
        };
        let Some(array) = v.get_ref().as_array() else {
            return Err(bad(format!("a {}", type_name(v.get_ref()))));
        };
        let nums: Vec<Option<f64>> = array.iter().map(|a| number(a.get_ref())).collect();
        match nums.as_slice() {
            [Some(low), Some(high)] if low <= high => Ok(Criterion {
                figure,
                low: *low,
                high: *high,
            }),
            [Some(low), Some(high)] => Err(bad(format!("[{low:?}, {high:?}]"))),
            _ => Err(bad(format!("an array of {} values", array.len()))),
        }
    }
}

impl Spec {
    /// Parse and check a spec (see the module docs for the form).
    pub fn parse(text: &str) -> Result<Spec, SpecError> {
        let doc = DeTable::parse(text).map_err(|source| SpecError::Syntax {
            line: source.span().map_or(1, |s| line_of(text, s.start)),
            source,
        })?;
        let cx = Cx { text };
        let mut spec = Spec {
            devices: 0,
            seed: 0,
            operation: Operation::Eigenmode,
            noise_seconds: 0.0,
            parameters: Vec::new(),
            criteria: Vec::new(),
        };
        let mut devices = None;
        let mut criteria_keys = Vec::new();
        for (k, v) in in_file_order(doc.get_ref()) {
            let key: &str = k.get_ref();
            match key {
                "devices" => devices = Some(cx.count(key, v, 1)?),
                "seed" => spec.seed = cx.count(key, v, 0)?,
                "operation" => {
                    spec.operation = match v.get_ref().as_str() {
                        Some("eigenmode") => Operation::Eigenmode,
                        Some("conventional") => Operation::Conventional,
                        Some(other) => {
                            return Err(SpecError::Operation {
                                line: cx.line(v),
                                found: other.to_owned(),
                            })
                        }
                        None => {
                            return Err(SpecError::Type {
                                line: cx.line(v),
                                key: key.to_owned(),
                                expected: "a string",
                                found: type_name(v.get_ref()),
                            })
                        }
                    }
                }
                "noise_seconds" => {
                    let s = cx.number(key, v)?;
                    if !(s == 0.0 || (s.is_finite() && s >= MIN_NOISE_SECONDS)) {
                        return Err(SpecError::Range {
                            line: cx.line(v),
                            key: key.to_owned(),
                            value: s,
                            expected: "0 or a finite number of seconds >= 10",
                        });
                    }
                    spec.noise_seconds = s;
                }
                "parameters" => {
                    for (pk, pv) in in_file_order(cx.table(key, v)?) {
                        spec.parameters.push(cx.parameter(pk, pv)?);
                    }
                }
                "criteria" => {
                    for (ck, cv) in in_file_order(cx.table(key, v)?) {
                        criteria_keys.push(cx.line(ck));
                        spec.criteria.push(cx.criterion(ck, cv)?);
                    }
                }
                _ => {
                    return Err(SpecError::UnknownKey {
                        line: cx.line(k),
                        key: key.to_owned(),
                    })
                }
            }
        }
        spec.devices = devices.ok_or(SpecError::Missing { key: "devices" })?;
        if spec.noise_seconds == 0.0 {
            if let Some((c, line)) = spec
                .criteria
                .iter()
                .zip(&criteria_keys)
                .find(|(c, _)| c.figure.needs_noise())
            {
                return Err(SpecError::NeedsNoise {
                    line: *line,
                    name: c.figure.key.to_owned(),
                });
            }
        }
        spec.sort();
        Ok(spec)
    }

    /// Put parameters and criteria in table order.
    fn sort(&mut self) {
        let pos = |p: &ParameterSpec| {
            CONTRACT
                .iter()
                .position(|q| q.name == p.parameter.name)
                .unwrap_or(usize::MAX)
        };
        self.parameters.sort_by_key(pos);
        let fpos = |c: &Criterion| {
            figures::FIGURES
                .iter()
                .position(|f| f.key == c.figure.key)
                .unwrap_or(usize::MAX)
        };
        self.criteria.sort_by_key(fpos);
    }

    /// The figures each device reports: the analysis figures, and the noise figures with
    /// `noise_seconds > 0`.
    pub fn figures(&self) -> Vec<&'static Figure> {
        figures::FIGURES
            .iter()
            .filter(|f| self.noise_seconds > 0.0 || !f.needs_noise())
            .collect()
    }

    /// Fix parameter `name` at `value` (replacing its distribution, or adding it in table
    /// order), as a sweep does.
    pub fn fix(&mut self, name: &str, value: f64) -> Result<(), FixError> {
        let parameter = config::parameter(name)?;
        parameter.check(value)?;
        if let Some(&(name, set_by)) = NOT_SETTABLE.iter().find(|(n, _)| *n == name) {
            return Err(FixError::NotSettable { name, set_by });
        }
        self.parameters.retain(|p| p.parameter.name != name);
        self.parameters.push(ParameterSpec {
            parameter,
            distribution: Distribution::Fixed(value),
        });
        self.sort();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ISSUE: &str = r#"devices = 1000
seed = 7
operation = "eigenmode"            # or "conventional"
noise_seconds = 0                  # > 0: a noisy run per device, adds ARW and bias instability
[parameters]                       # any parameter of the FMU's table, by its name
split_ppm = { normal = [107.0, 40.0] }         # mean, standard deviation
misalignment_deg = { uniform = [0.0, 45.0] }   # low, high
quality_factor = { lognormal = [6300.0, 0.05] }  # median, sigma of ln
cross_damping_ppm = { truncated_normal = [0.0, 20.0, -60.0, 60.0] }  # mean, sd, low, high
alpha_resolution = 0.008                       # a number fixes it
[criteria]                         # figure = [low, high]; `analyze --json` keys, plus
split_after_tuning_ppm = [0.0, 1.0]            # arw_deg_per_rt_h and bias_instability_deg_per_h
quadrature_reduction_db = [30.0, 1e9]          # when noise_seconds > 0
scale_factor_nA_per_dps = [1.5, 1.75]
"#;

    #[test]
    fn the_issue_spec_parses_in_table_order() {
        let s = Spec::parse(ISSUE).unwrap();
        assert_eq!(
            (s.devices, s.seed, s.operation),
            (1000, 7, Operation::Eigenmode)
        );
        let names: Vec<&str> = s.parameters.iter().map(|p| p.parameter.name).collect();
        assert_eq!(
            names,
            [
                "quality_factor",
                "split_ppm",
                "misalignment_deg",
                "cross_damping_ppm",
                "alpha_resolution"
            ]
        );
        assert_eq!(
            s.parameters[1].distribution,
            Distribution::Normal {
                mean: 107.0,
                sd: 40.0
            }
        );
        let keys: Vec<&str> = s.criteria.iter().map(|c| c.figure.key).collect();
        assert_eq!(
            keys,
            [
                "split_after_tuning_ppm",
                "quadrature_reduction_db",
                "scale_factor_nA_per_dps"
            ]
        );
        assert_eq!(s.figures().len(), 21);
    }

    fn err(text: &str) -> String {
        Spec::parse(text).unwrap_err().to_string()
    }

    /// Each refusal names the line of the offending key or value.
    #[test]
    fn errors_name_the_line() {
        let cases: &[(&str, &str)] = &[
            ("devices = 10\n[parameters]\nsplit = 3\n", "line 3: unknown parameter `split`"),
            ("devices = 10\n\n[criteria]\nsplit_after = [0, 1]\n", "line 4: unknown figure `split_after`"),
            ("devices = 10\n[parameters]\nsplit_ppm = { gaussian = [1, 2] }\n", "line 3: parameter `split_ppm`: `gaussian` is not a distribution"),
            ("devices = 10\n[parameters]\nsplit_ppm = { normal = [1, 2], uniform = [0, 1] }\n", "line 3: parameter `split_ppm`: { normal, uniform } is not"),
            ("devices = 10\n[parameters]\nsplit_ppm = { normal = [1] }\n", "line 3: parameter `split_ppm`: `normal` takes 2 numbers, found 1"),
            ("devices = 10\n[parameters]\n\nsplit_ppm = { uniform = [5, 1] }\n", "line 4: parameter `split_ppm`: uniform [5.0, 1.0]: needs low < high"),
            ("devices = 10\n[parameters]\nsplit_ppm = { normal = [1, -2] }\n", "line 3: parameter `split_ppm`: normal [1.0, -2.0]: the standard deviation must be > 0"),
            ("devices = 10\n[parameters]\nx = 1\nsplit_ppm = { truncated_normal = [0, 1, 60, 70] }\n", "line 3: unknown parameter `x`"),
            ("devices = 10\n[parameters]\nsplit_ppm = { truncated_normal = [0, 1, 60, 70] }\n", "holds no probability"),
            ("devices = 10\n[criteria]\nsplit_ppm = [2, 1]\n", "line 3: criterion `split_ppm` must be [low, high]"),
            ("devices = 10\n[criteria]\nsplit_ppm = [2]\n", "line 3: criterion `split_ppm`"),
            ("devices = 10\n[criteria]\narw_deg_per_rt_h = [0, 1]\n", "line 3: criterion `arw_deg_per_rt_h` needs a noisy run"),
            ("devices = 0\n", "line 1: `devices` = 0 must be a whole number in [1, 2^53]"),
            ("devices = 2.5\n", "line 1: `devices` must be a whole number, found float"),
            ("devices = 3\nseed = -1\n", "line 2: `seed` = -1 must be"),
            ("devices = 3\noperation = \"trimmed\"\n", "line 2: operation `trimmed`"),
            ("devices = 3\nnoise_seconds = 5\n", "line 2: `noise_seconds` = 5 must be 0 or"),
            ("devices = 3\nthreads = 4\n", "line 2: unknown key `threads`"),
            ("devices = 3\n[parameters]\nalpha_in = 0.5\n", "line 3: parameter `alpha_in` cannot be set"),
            ("devices = 3\n[parameters]\nauto_align = { normal = [0, 1] }\n", "line 3: parameter `auto_align` cannot be set"),
            ("devices = 3\n[parameters]\nstart_locked = { normal = [0, 1] }\n", "line 3: parameter `start_locked` is a Boolean"),
            ("devices = 3\n[parameters]\nstart_locked = 2\n", "line 3: parameter `start_locked` = 2: must be a Boolean"),
            ("devices = 3\n[parameters]\nsplit_ppm = \"big\"\n", "line 3: `split_ppm` must be a number or a distribution, found string"),
            ("devices = 3\n[parameters]\nsplit_ppm = nan\n", "line 3: parameter `split_ppm` = NaN: must be finite"),
            ("devices = 3\nseed = \n", "line 2: "),
            ("seed = 3\n", "missing `devices`"),
        ];
        for (text, want) in cases {
            let e = err(text);
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn fixed_values_take_the_parameter_kinds() {
        let s = Spec::parse("devices = 2\n[parameters]\nstart_locked = false\nf0 = 3e6\n").unwrap();
        let d: Vec<(&str, Distribution)> = s
            .parameters
            .iter()
            .map(|p| (p.parameter.name, p.distribution))
            .collect();
        assert_eq!(d[0], ("f0", Distribution::Fixed(3e6)));
        assert_eq!(d[1], ("start_locked", Distribution::Fixed(0.0)));
        assert!(
            err("devices = 2\n[parameters]\nfidelity = \"carrier\"\n").contains("cannot be set")
        );
    }
}
