//! The errors of `eigengyro report` ([`ReportError`]) and the I/O error helper.

use std::path::{Path, PathBuf};

use solver::allan;

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The model rejected something.
    #[error("model: {0}")]
    Gyro(#[from] gyro::GyroError),
    /// Modal analysis failed.
    #[error("modal analysis: {0}")]
    Modal(#[from] solver::modal::ModalError),
    /// An Allan deviation or one of its reads failed.
    #[error("Allan deviation: {0}")]
    Allan(#[from] allan::AllanError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::commands::plots::PlotError),
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// JSON encoding failed.
    #[error("figures.json: {0}")]
    Json(#[from] serde_json::Error),
    /// A worker thread ended without a result (it panicked).
    #[error("a simulation thread ended without a result")]
    Worker,
    /// The seed does not travel exactly as a parameter value.
    #[error("--seed {0} is larger than {max}", max = gyro::noise_model::NoiseConfig::MAX_SEED)]
    Seed(u64),
}

/// The [`ReportError::Io`] of `path`.
pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}
