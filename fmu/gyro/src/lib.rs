//! `EigenGyro.fmu`: the closed-loop mode-matched piezoelectric gyroscope of the `gyro`
//! crate ([`gyro::Gyro`]) as an FMI 2.0 Co-Simulation FMU.
//!
//! * [`model`]: the exported model's state and the typed accessors the variables call;
//! * [`variables`]: the variable table, generated from the gyro's contract table
//!   (`gyro::contract::CONTRACT`, DESIGN.md section 7);
//! * [`interface`]: the model metadata and the [`fmu::FmuModel`] implementation over the
//!   library's `Gyro` — no physics here;
//! * the C API: [`fmu::export_fmi2!`] below, nothing else.
#![deny(unsafe_code)]
// The crate is named after the FMI model identifier, which the standard makes the
// shared-library file name.
#![allow(non_snake_case)]

pub mod interface;
pub mod model;
pub mod variables;

fmu::export_fmi2!(interface::EigenGyro);
