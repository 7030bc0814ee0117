//! # EigenGyro device model
//!
//! The mode-matched piezoelectric gyroscope: device physics, eigenmode operation,
//! displacement-feedback tuning, the analyses built on them, and the closed loop with its
//! noise. The numerics (integrators, modal analysis, noise sources) are the `solver` crate's.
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
//! C = R(ψ_c) diag(c₁, c₂) R(ψ_c)ᵀ + [[−Δc, c₁₂], [c₁₂, Δc]],   G = 2 m A_g [[0, −1], [1, 0]],
//! K = [[k − Δk, k₁₂], [k₁₂, k + Δk]] − g k_ref u_in u_outᵀ
//! ```
//!
//! where the last term is displacement-feedback tuning (see [`device`]) and each eigenmode
//! has its own frequency and Q against temperature ([`params`]). The virtual
//! electrodes `u(α)` come from [`electrodes`]; the sense direction is the pickoff direction
//! rotated by −90° in the modal plane, `s_out = (u_y, −u_x)`, which makes a positive rate give
//! a positive in-phase sense current.
//!
//! # The closed loop
//! [`Gyro`] closes the loop of the paper's Fig. 8 around the 2-DOF device: an NCO drives the
//! drive pair at `V_d cos φ`, a PLL locks `φ` to the pickoff current's phase, the tuning
//! feedback adds the stiffness term above, and the demodulated, filtered sense current read
//! through the scale factor `SF` is the rate estimate. Two fidelities integrate the same
//! equations ([`closed_loop`] has them): the carrier fidelity the real model at 3.15 MHz with
//! an adaptive Dormand–Prince 8(5,3); the envelope fidelity the complex amplitudes `Q` of
//! `q = Re(Q e^{jφ})`,
//!
//! ```text
//! (2jω M + C + Ω G) Q' = η_d u_in V_d − (K_g − ω² M + jω (C + Ω G)) Q,
//! ```
//!
//! propagated exponentially (`solver::ode::exponential`). Noise ([`noise_model`]): Brownian
//! force of PSD `4 k_B T C`, sense-amplifier current noise, flicker bias and NCO phase noise.
//!
//! # Modules
//! In dependency order, lowest first; a module imports only from modules above it (each
//! item from the module that defines it, never through this file's re-exports):
//!
//! 1. [`error`]: [`GyroError`] and its typed parts (ranges, rules, state faults).
//! 2. [`contract`]: the one table of every named variable (inputs, outputs, parameters,
//!    calculated parameters: causality, kind, unit, start, range, description) and the
//!    typed keys of its accessors; the source of the named configuration, every range
//!    check and the FMU's variables.
//! 3. [`params`]: device parameters, defaults (the paper's device), validation, derived values.
//! 4. [`electrodes`]: electrode pairs and virtual electrodes `u(α)`.
//! 5. [`device`]: the N-DOF description ([`DeviceModel`]) and the 2-DOF [`Gyroscope`].
//! 6. On the device only: [`calibrate`](mod@calibrate) (closed-form eigenmode coefficients
//!    and tuning gain from modal analysis, on the interface's grids), [`response`]
//!    (frequency responses, resonance tracking, rate response by sidebands, feedthrough),
//!    [`transmission`] (S21 between 50 Ω ports), [`carrier`] (the carrier-level time-domain
//!    ODE of the mechanical part), [`electronics`] (NCO, PLL design, demodulators and
//!    filters, the interface's resolutions), [`noise_model`] (the noise sources and their
//!    discretization), `serial` (the byte format of a saved state, private).
//! 7. [`analysis`]: the device figures (scale factor, bandwidths, quadrature, S21, TCF, …).
//! 8. [`servo`]: the mode-matching servo's parameters and design.
//! 9. [`closed_loop`]: the closed-loop [`Gyro`] in its two fidelities — inside it `io`
//!    (configuration, inputs, outputs) ← `model` (the step model and right-hand sides) ←
//!    `gyro` (the `Gyro`) ← `serialize`.
//! 10. On the closed loop: [`temperature`] (Fig. 6 and temperature ramps), [`budget`] (the
//!     closed-form noise budget).
//! 11. [`config`]: the named configuration [`Config`] over [`GyroConfig`] and [`Inputs`],
//!     read and written by the contract's names.
//! 12. [`crosscheck`]: the two fidelities run side by side on the same scenarios.
//! 13. [`zero_rate`]: zero-rate noise runs and their Allan reads (ARW, bias instability).
//! 14. [`population`]: Monte-Carlo studies over fabrication variation (yield): the spec,
//!     the per-device pipeline, the devices table and the summary.
//!
//! This file only declares the modules and re-exports the types a user needs most.

#![deny(unsafe_code)]

pub mod analysis;
pub mod budget;
pub mod calibrate;
pub mod carrier;
pub mod closed_loop;
pub mod config;
pub mod contract;
pub mod crosscheck;
pub mod device;
pub mod electrodes;
pub mod electronics;
pub mod error;
pub mod noise_model;
pub mod params;
pub mod population;
pub mod response;
mod serial;
pub mod servo;
pub mod temperature;
pub mod transmission;
pub mod zero_rate;

pub use analysis::{analyze, Figures};
pub use calibrate::{calibrate, Calibration};
pub use closed_loop::{Fidelity, Gyro, GyroConfig, Input, Inputs, Outputs};
pub use config::Config;
pub use device::{DeviceModel, Gyroscope, Resonator, Setting};
pub use electrodes::ElectrodePair;
pub use error::GyroError;
pub use noise_model::NoiseConfig;
pub use params::DeviceParams;

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;
