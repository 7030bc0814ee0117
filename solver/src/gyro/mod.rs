//! The mode-matched piezoelectric gyroscope: device physics, eigenmode operation,
//! displacement-feedback tuning, and the analyses built on them.
//!
//! # Model
//! Generalized coordinates `q ∈ ℝⁿ` (for the 2-DOF gyroscope the two degenerate flexural
//! modes along the electrode axes, the "modal plane"). With the rotation rate `Ω(t)`:
//!
//! ```text
//! M q'' + (C + Ω G) q' + K q = η_d V(t) u_in          (force through the drive pair)
//! i_d = η_d u_out · q'                                  (drive pickoff current)
//! i_s = η_s s_out · q'                                  (differential sense current)
//! ```
//!
//! For the 2-DOF device (paper Eq. 2) `M = m I`,
//!
//! ```text
//! C = [[c − Δc, c₁₂], [c₁₂, c + Δc]],   G = 2 m A_g [[0, −1], [1, 0]],
//! K = [[k − Δk, k₁₂], [k₁₂, k + Δk]] − g k_ref u_in u_outᵀ
//! ```
//!
//! where the last term is displacement-feedback tuning (see [`device`]). The virtual
//! electrodes `u(α)` come from [`electrodes`]; the sense direction is the pickoff direction
//! rotated by −90° in the modal plane, `s_out = (u_y, −u_x)`, which makes a positive rate give
//! a positive in-phase sense current.
//!
//! # Layout
//! - [`params`]: device parameters, defaults (the paper's device), validation, derived values.
//! - [`electrodes`]: electrode pairs and virtual electrodes `u(α)`.
//! - [`device`]: the N-DOF description ([`DeviceModel`]) and the 2-DOF [`Gyroscope`].
//! - [`calibrate`](mod@calibrate): closed-form eigenmode coefficients and tuning gain from modal analysis.
//! - [`response`]: frequency responses, resonance tracking, rate response by sidebands.
//! - [`analysis`]: the device figures (scale factor, bandwidths, quadrature, TCF, …).
//! - [`carrier`]: the carrier-level time-domain ODE of the mechanical part.
//! - [`electronics`]: NCO, PLL design, demodulators and filters.
//! - [`closed_loop`]: the closed-loop [`Gyro`] in its two fidelities.
//! - [`propagator`]: exponential propagation of the envelope fidelity.
//! - [`crosscheck`]: the two fidelities run side by side on the same scenarios.
//! - [`config`]: the table of named parameters (the FMU parameter names).
//! - [`zero_rate`]: zero-rate noise runs and their Allan reads (ARW, bias instability).
//! - [`population`]: Monte-Carlo studies over fabrication variation (yield).

pub mod analysis;
pub mod calibrate;
pub mod carrier;
pub mod closed_loop;
pub mod config;
pub mod crosscheck;
pub mod device;
pub mod electrodes;
pub mod electronics;
pub mod noise_model;
pub mod params;
pub mod population;
pub mod propagator;
pub mod response;
mod serial;
pub mod zero_rate;

pub use analysis::{analyze, Figures};
pub use calibrate::{calibrate, Calibration};
pub use closed_loop::{Fidelity, Gyro, GyroConfig, Input, Inputs, Outputs};
pub use config::Config;
pub use device::{DeviceModel, Gyroscope, Resonator, Setting};
pub use electrodes::ElectrodePair;
pub use noise_model::NoiseConfig;
pub use params::DeviceParams;

use crate::modal::ModalError;
use crate::ode::OdeError;

/// Errors of the gyroscope model; each names what was wrong and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GyroError {
    /// A parameter is out of its domain.
    #[error("parameter `{name}` = {value}: {reason}")]
    Parameter {
        /// Parameter name (the FMU name where there is one).
        name: String,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy.
        reason: String,
    },
    /// A parameter name that does not exist.
    #[error("unknown parameter `{name}`; known: {known}")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The accepted names, comma-separated.
        known: String,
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
    /// A noise source could not be built, advanced or restored.
    #[error("noise: {0}")]
    Noise(crate::noise::NoiseError),
    /// A serialized [`Gyro`] state that cannot be restored (foreign, truncated, corrupt, or
    /// of another format version).
    #[error("serialized gyro state rejected at byte {offset}: {reason}")]
    BadState {
        /// Byte offset where the problem was found.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
}

impl GyroError {
    /// A [`GyroError::Parameter`].
    pub fn parameter(name: &str, value: f64, reason: &str) -> Self {
        GyroError::Parameter {
            name: name.to_owned(),
            value,
            reason: reason.to_owned(),
        }
    }
}
