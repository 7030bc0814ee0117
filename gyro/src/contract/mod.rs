//! The interface contract of the gyro: one table ([`CONTRACT`]) of every named variable —
//! inputs, outputs, parameters and calculated parameters — with its causality,
//! variability, kind, SI unit and display unit, start value, accepted range, description
//! and structure dependencies, and the typed key ([`Slot`]) through which the library's
//! configuration, inputs and outputs are read and written.
//!
//! This table is the single source of the interface: the named configuration
//! ([`Config::set`](crate::config::Config::set), `--set name=value`), the range checks
//! of every validation ([`Entry::check`], used by `DeviceParams::validate`,
//! `Electronics::validate`, `NoiseConfig::validate`, `Inputs::validate` and
//! `Gyro::set_input`), the defaults of the configuration structs (the start values), and
//! the FMU's variable table, its `modelDescription.xml` and its documentation page.
//!
//! # Ranges
//! Every range is closed, `[min, max]`, as FMI 2.0 declares `min`/`max`: what is declared is
//! exactly what is enforced. Where the physics only needs "> 0", the lower bound is the
//! smallest physically meaningful value instead, and the upper one the largest; within
//! them every combination of one value at a bound, the others at their defaults,
//! initializes with finite outputs (tested in `gyro/tests/contract_ranges.rs`). What
//! depends on two values stays an explicit rule ([`Rule`](crate::error::Rule)): the
//! damping matrix's definiteness, the filter cutoff below 5 % of `f0`, a positive drive at
//! initialization.
//!
//! This module is the lowest of the crate but [`error`](crate::error): every module may
//! read the table.
//!
//! # Layout
//! [`slot`] (the typed keys) ← [`entry`] (an entry, its kinds and checks) ← [`table`]
//! (the table) ← [`lookup`] (finding entries; the per-group accessors). This file only
//! declares them and re-exports their items.

pub mod entry;
pub mod lookup;
pub mod slot;
pub mod table;

pub use entry::{Causality, Entry, Enumeration, Kind, Variability};
pub use lookup::{by_name, entry, position, range_of, NAMES};
pub use slot::{Calculated, Device, Electronic, Input, Noise, Numeric, Output, Slot};
pub use table::{CONTRACT, FIDELITY, MAX_SEED, MODE_MATCHING, PRESET, TUNING_GAIN_MAX};
