//! `eigengyro._eigengyro`: the PyO3 extension under the `eigengyro` Python package
//! (`python/eigengyro/`, which adds numpy arrays, docstrings and the Dask driver).
//!
//! Everything here is a thin conversion layer over the library: parameters by their table
//! names ([`gyro::config`]), `analyze` by the `analyze --json` keys, the closed loop
//! over a whole input series in Rust (no Python per step, the GIL released), and the
//! population pipeline and its table and summary exactly as the CLI writes them. Rust errors
//! become typed Python exceptions carrying the error's message.

use gyro::closed_loop::{Gyro as RustGyro, Input, Outputs};
use gyro::config::{self, Config};
use gyro::contract::Kind;
use gyro::population::figures::analysis_entries;
use gyro::population::summary::{summarize, Timing};
use gyro::population::table::{self, Row};
use gyro::population::{evaluate, Spec};
use gyro::{analyze as rust_analyze, GyroError, Gyroscope};
use pyo3::buffer::PyBuffer;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList};

create_exception!(
    _eigengyro,
    EigenGyroError,
    PyException,
    "Base class of every error raised by eigengyro."
);
create_exception!(
    _eigengyro,
    ParameterError,
    EigenGyroError,
    "A parameter name that does not exist or a value outside its domain."
);
create_exception!(
    _eigengyro,
    ModelError,
    EigenGyroError,
    "The model failed: modal analysis, calibration, a search or the integration."
);
create_exception!(
    _eigengyro,
    SpecError,
    EigenGyroError,
    "A population spec that cannot be used (the message names the line)."
);
create_exception!(
    _eigengyro,
    TableError,
    EigenGyroError,
    "A devices table that does not belong to its spec."
);

/// The Python exception of a model error.
fn gyro_err(e: GyroError) -> PyErr {
    if e.is_parameter() {
        ParameterError::new_err(e.to_string())
    } else {
        ModelError::new_err(e.to_string())
    }
}

/// A configuration from `{name: value}`: numbers, Booleans, or item names of an
/// enumeration, by the parameter table's names; validated.
fn config_from(params: Option<&Bound<'_, PyDict>>) -> PyResult<Config> {
    let mut c = Config::default();
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let p = config::parameter(&name).map_err(gyro_err)?;
            let value = if v.is_instance_of::<PyBool>() {
                if v.extract::<bool>()? {
                    1.0
                } else {
                    0.0
                }
            } else if let Ok(s) = v.extract::<String>() {
                p.parse(&s).map_err(gyro_err)?
            } else {
                let x: f64 = v.extract().map_err(|_| {
                    ParameterError::new_err(format!(
                        "parameter `{name}`: expected a number, a bool or an item name"
                    ))
                })?;
                if matches!(p.kind, Kind::Enumeration(_)) {
                    return Err(ParameterError::new_err(format!(
                        "parameter `{name}`: give the item name, not a number"
                    )));
                }
                x
            };
            c.set(&name, value).map_err(gyro_err)?;
        }
    }
    c.validate().map_err(gyro_err)?;
    Ok(c)
}

/// analyze(params=None) -> dict: the device figures of `eigengyro analyze --json`.
#[pyfunction]
#[pyo3(signature = (params=None))]
fn analyze<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = config_from(params)?;
    let f = py
        .detach(|| {
            let g = Gyroscope::new(*c.device())?;
            rust_analyze(&g, &c.conditions())
        })
        .map_err(gyro_err)?;
    let out = PyDict::new(py);
    out.set_item(
        "eigenfrequencies_hz",
        PyList::new(py, f.eigenfrequencies_hz)?,
    )?;
    for (k, v) in analysis_entries(&f) {
        out.set_item(k, v)?;
    }
    Ok(out)
}

/// An output channel of [`Gyro::run`]: its name (the FMU's output name) and how to read it.
type Channel = (&'static str, fn(&Outputs) -> f64);

/// The output channels of [`Gyro::run`], in order.
const CHANNELS: [Channel; 9] = [
    ("rate_estimate", |o| o.rate_estimate),
    ("quadrature_estimate", |o| o.quadrature_estimate),
    ("i_drive", |o| o.i_drive),
    ("i_sense", |o| o.i_sense),
    ("i_drive_amplitude", |o| o.i_drive_amplitude),
    ("i_sense_inphase", |o| o.i_sense_inphase),
    ("i_sense_quadrature", |o| o.i_sense_quadrature),
    ("drive_frequency", |o| o.drive_frequency),
    ("frequency_split", |o| o.frequency_split),
];

/// The closed-loop gyro.
#[pyclass(module = "eigengyro._eigengyro")]
struct Gyro {
    inner: RustGyro,
}

#[pymethods]
impl Gyro {
    /// Gyro(params=None): initialized at time 0 with the inputs' start values.
    #[new]
    #[pyo3(signature = (params=None))]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let c = config_from(params)?;
        let inner = RustGyro::new(c.gyro, c.inputs).map_err(gyro_err)?;
        Ok(Gyro { inner })
    }

    /// run(rate, step) -> dict of bytes: advance one step of `step` seconds per sample of
    /// `rate` (rad/s, a contiguous float64 buffer), the rate held over each step; the
    /// outputs after each step as little-endian float64 (`pll_locked` as uint8) bytes, and
    /// `time`.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        rate: PyBuffer<f64>,
        step: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !(step.is_finite() && step > 0.0) {
            return Err(ParameterError::new_err(format!(
                "step = {step}: must be finite and > 0"
            )));
        }
        let rates: Vec<f64> = rate.to_vec(py)?;
        let n = rates.len();
        let g = &mut self.inner;
        let (cols, locked, time) = py
            .detach(|| -> Result<_, GyroError> {
                let mut cols: Vec<Vec<f64>> =
                    CHANNELS.iter().map(|_| Vec::with_capacity(n)).collect();
                let mut locked = Vec::with_capacity(n);
                let mut time = Vec::with_capacity(n);
                for &r in &rates {
                    g.set_input(Input::Rate, r)?;
                    g.advance(step)?;
                    let o = g.outputs();
                    for (col, (_, get)) in cols.iter_mut().zip(CHANNELS) {
                        col.push(get(&o));
                    }
                    locked.push(u8::from(o.pll_locked));
                    time.push(g.time());
                }
                Ok((cols, locked, time))
            })
            .map_err(gyro_err)?;
        let out = PyDict::new(py);
        let bytes = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
        out.set_item("time", PyBytes::new(py, &bytes(&time)))?;
        for ((name, _), col) in CHANNELS.iter().zip(&cols) {
            out.set_item(*name, PyBytes::new(py, &bytes(col)))?;
        }
        out.set_item("pll_locked", PyBytes::new(py, &locked))?;
        Ok(out)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
}

fn parse_spec(text: &str) -> PyResult<Spec> {
    Spec::parse(text).map_err(|e| SpecError::new_err(e.to_string()))
}

/// The rows of `indices` (any order, each evaluated alone), as computed by the CLI.
fn rows(py: Python<'_>, spec: &Spec, indices: Vec<u64>) -> Vec<Row> {
    py.detach(|| {
        indices
            .into_iter()
            .map(|i| Row::from_device(spec, &evaluate(spec, i)))
            .collect()
    })
}

/// population_run(spec, indices) -> list[dict]: each device as `index`, `parameters`
/// ({name: value}), `figures` ({key: value}, empty for a failed device), `passed`
/// ({criterion: bool}), `pass`, `failure` (str or None).
#[pyfunction]
fn population_run<'py>(
    py: Python<'py>,
    spec: &str,
    indices: Vec<u64>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let spec = parse_spec(spec)?;
    let figures = spec.figures();
    rows(py, &spec, indices)
        .into_iter()
        .map(|r| {
            let d = PyDict::new(py);
            d.set_item("index", r.index)?;
            let p = PyDict::new(py);
            for (ps, v) in spec.parameters.iter().zip(&r.parameters) {
                p.set_item(ps.parameter.name, v)?;
            }
            d.set_item("parameters", p)?;
            let f = PyDict::new(py);
            if let Some(values) = &r.figures {
                for (fig, v) in figures.iter().zip(values) {
                    f.set_item(fig.key, v)?;
                }
            }
            d.set_item("figures", f)?;
            let c = PyDict::new(py);
            for (crit, ok) in spec.criteria.iter().zip(&r.passed) {
                c.set_item(crit.figure.key, ok)?;
            }
            d.set_item("passed", c)?;
            d.set_item("pass", r.pass())?;
            d.set_item("failure", r.failure.clone())?;
            Ok(d)
        })
        .collect()
}

/// population_rows(spec, indices) -> list[str]: the `devices.csv` lines of `indices`.
#[pyfunction]
fn population_rows(py: Python<'_>, spec: &str, indices: Vec<u64>) -> PyResult<Vec<String>> {
    let spec = parse_spec(spec)?;
    Ok(rows(py, &spec, indices)
        .iter()
        .map(|r| table::format_row(&spec, r))
        .collect())
}

/// population_header(spec) -> str: the `devices.csv` header line (with its line break).
#[pyfunction]
fn population_header(spec: &str) -> PyResult<String> {
    Ok(format!("{}\n", table::header(&parse_spec(spec)?)))
}

/// population_summary(spec, table, wall_seconds, threads) -> str: `summary.json` of a
/// complete `devices.csv` text, as the CLI writes it (pretty JSON with a final line break).
/// `devices` is the table's row count.
#[pyfunction]
fn population_summary(
    spec: &str,
    table: &str,
    wall_seconds: f64,
    threads: usize,
) -> PyResult<String> {
    let spec = parse_spec(spec)?;
    let rows = table::parse(&spec, table).map_err(|e| TableError::new_err(e.to_string()))?;
    let s = summarize(
        &spec,
        &rows,
        Timing {
            wall_seconds,
            threads,
        },
    );
    let text = serde_json::to_string_pretty(&s.to_json())
        .map_err(|e| EigenGyroError::new_err(e.to_string()))?;
    Ok(format!("{text}\n"))
}

/// population_devices(spec) -> int: the spec's device count.
#[pyfunction]
fn population_devices(spec: &str) -> PyResult<u64> {
    Ok(parse_spec(spec)?.devices)
}

#[pymodule]
fn _eigengyro(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("EigenGyroError", py.get_type::<EigenGyroError>())?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SpecError", py.get_type::<SpecError>())?;
    m.add("TableError", py.get_type::<TableError>())?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_class::<Gyro>()?;
    m.add_function(wrap_pyfunction!(population_run, m)?)?;
    m.add_function(wrap_pyfunction!(population_rows, m)?)?;
    m.add_function(wrap_pyfunction!(population_header, m)?)?;
    m.add_function(wrap_pyfunction!(population_summary, m)?)?;
    m.add_function(wrap_pyfunction!(population_devices, m)?)?;
    Ok(())
}
