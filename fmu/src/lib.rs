//! A generic FMI 2.0 Co-Simulation export layer.
//!
//! A model is plain safe Rust: it implements [`FmuModel`] (physics, stepping, state
//! saving) and declares one static table of [`Variable`]s. Everything an importer sees
//! is derived from that table:
//!
//! * value references and O(1) get/set dispatch ([`VariableTable`]; for the Reals a
//!   dense array of everything a get or set needs, built with the table),
//! * the FMI state machine with a per-function allowed-state table ([`state`]),
//!   causality/variability and argument checks on every call ([`Instance`], its
//!   variable access in [`access`] and its FMU states in [`snapshot`]), typed errors
//!   ([`error`], [`status`]),
//! * `modelDescription.xml` through the typed `model_description` crate
//!   ([`describe`]), the HTML documentation ([`documentation`]) and a GUID hashed from
//!   the description ([`guid`]),
//! * the 34 C functions of FMI 2.0 Co-Simulation (the common functions and the
//!   Co-Simulation ones) through [`export_fmi2!`], invoked once in the model's
//!   `cdylib` crate: each export is a one-line call of a generic function in
//!   [`abi`], the only module with `unsafe` code.
//!
//! ```text
//! // in the model's cdylib crate:
//! fmu::export_fmi2!(my_model::VehicleYaw);
//! ```
//!
//! There is no global mutable state: every instance owns its model, table and
//! messages, so instances may live on different threads and run in parallel.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod abi;
pub mod access;
pub mod describe;
mod dispatch;
pub mod documentation;
pub mod error;
pub mod guid;
pub mod hash;
pub mod instance;
pub mod model;
pub mod print;
pub mod snapshot;
pub mod state;
pub mod status;
pub mod table;
pub mod variable;

pub use describe::model_description;
pub use error::{FmiError, InstantiateError, ResourceLocationError, SerializedStateError};
pub use instance::Instance;
pub use model::{
    DefaultExperiment, FmuModel, LogCategoryDef, ModelInfo, ModelLog, StateReader, StateWriter,
    UnitDef,
};
pub use print::{describe_main, documentation_html, model_description_xml};
pub use snapshot::Snapshot;
pub use state::{FmiState, Function};
pub use status::{LogMessage, ModelError, Status};
pub use table::{TableError, VariableTable, LAYER_LOG_CATEGORIES};
pub use variable::{Access, EnumItem, EnumType, Kind, Variable};

/// The schema enums used in variable declarations.
pub mod types {
    pub use model_description::types::{Causality, Initial, Variability};
}

#[cfg(test)]
mod tests;
