//! # EigenGyro solver library
//!
//! The numerics behind the EigenGyro FMU, usable on their own (the gyroscope model built on
//! them is the `gyro` crate; nothing here knows about it):
//!
//! - [`ode`]: adaptive integrators behind one [`ode::OdeSystem`] trait — explicit
//!   Dormand–Prince 5(4) and 8(5,3) with dense output for the 3.15 MHz carrier, and the
//!   stiff-capable Radau IIA order 5 (and an L-stable ESDIRK) with Jacobian/LU reuse.
//!   Every integrator is restart-friendly: it stops exactly at the requested time and keeps
//!   its step size across calls, which is what an FMU `doStep` needs. Beside them
//!   [`ode::exponential`]: exponential Rosenbrock–Euler steps of a fixed-size, mildly
//!   nonlinear system with a cached operator and an error test.
//! - [`linalg`]: the matrix exponential (scaling and squaring with Padé approximants) and norms.
//! - [`modal`]: modal analysis with faer — the generalized symmetric-definite problem
//!   `K φ = ω² M φ`, mass-normalized modes, and state-space modes for general damping.
//! - [`noise`]: seeded, restorable white, random-walk and flicker noise sources with exact
//!   discretization on a fixed sample grid.
//! - [`subnormal`]: a guard that flushes subnormal numbers to zero for the length of a
//!   computation (a decaying state costs what any other does).
//! - [`allan`]: overlapping Allan deviation with confidence intervals, and the IEEE 952 reads of
//!   angle random walk, bias instability and rate random walk.
//!
//! In dependency order, lowest first: [`allan`], [`noise`] (uses `allan`'s conventions),
//! [`linalg`], [`ode`] (its test problems use `linalg`), [`modal`]. Inside each, a `mod.rs`
//! only declares its files and re-exports; the files import from the file that defines an
//! item.
//!
//! This crate never uses `unsafe`; the FMI C ABI lives in the `fmu` crate.
#![deny(unsafe_code)]

pub mod allan;
pub mod linalg;
pub mod modal;
pub mod noise;
pub mod ode;
pub mod subnormal;
