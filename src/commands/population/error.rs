//! The errors of `eigengyro population` ([`PopulationError`], [`SweepProblem`]) and the
//! file helpers that report them with the path.

use std::path::{Path, PathBuf};

use gyro::population::table::TableError;
use gyro::population::{FixError, SpecError};

use crate::commands::plots::PlotError;

/// Errors of `population`.
#[derive(Debug, thiserror::Error)]
pub enum PopulationError {
    /// The spec is refused.
    #[error("{}: {source}", path.display())]
    Spec {
        /// The spec file.
        path: PathBuf,
        /// Why.
        source: SpecError,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A shard's table does not parse for its spec.
    #[error("{}: {source}", path.display())]
    Table {
        /// The table.
        path: PathBuf,
        /// Why.
        source: TableError,
    },
    /// A shard's summary is not one a run wrote.
    #[error("{}: {what}", path.display())]
    Summary {
        /// The summary.
        path: PathBuf,
        /// What is missing or wrong.
        what: &'static str,
    },
    /// The shards do not belong together or do not cover the study.
    #[error("cannot merge: {what} ({})", path.display())]
    Merge {
        /// The directory where it shows.
        path: PathBuf,
        /// What is wrong.
        what: &'static str,
    },
    /// `--devices 0`.
    #[error("--devices must be at least 1")]
    NoDevices,
    /// `--threads 0`, or the pool could not start.
    #[error("worker pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// `--threads 0`.
    #[error("--threads must be at least 1")]
    NoThreads,
    /// A bad `--sweep`.
    #[error("--sweep `{text}`: {problem}")]
    Sweep {
        /// The argument.
        text: String,
        /// What is wrong.
        problem: SweepProblem,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// JSON could not be written.
    #[error("summary.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// What is wrong with a `--sweep NAME=V1,V2,...`.
#[derive(Debug, thiserror::Error)]
pub enum SweepProblem {
    /// No `=`.
    #[error("expected NAME=V1,V2,...")]
    NotAssignment,
    /// A value that is not a number.
    #[error("the values must be numbers separated by commas")]
    NotNumbers,
    /// Nothing after `=`.
    #[error("no values")]
    NoValues,
    /// A value the spec cannot take.
    #[error(transparent)]
    Fix(FixError),
}

/// The [`PopulationError::Io`] of `path`.
pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PopulationError + '_ {
    move |source| PopulationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Read `path` as text.
pub fn read(path: &Path) -> Result<String, PopulationError> {
    std::fs::read_to_string(path).map_err(io(path))
}

/// Write `text` to `path`.
pub fn write(path: &Path, text: &str) -> Result<(), PopulationError> {
    std::fs::write(path, text).map_err(io(path))
}
