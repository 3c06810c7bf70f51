//! Result writers: CSV, JSON and PNG plots, each written atomically (temp file + rename).
//!
//! - [`atomic`]: write-to-temp-then-rename, creating directories;
//! - [`csv`]: numeric tables with a header row;
//! - [`json`]: pretty JSON of any `Serialize` value;
//! - [`plot`]: PNG line/marker plots with an embedded font (no system fonts needed);
//! - [`cantilever`]: the files of a cantilever run (`preset.toml`, `summary.json`,
//!   `trace.csv`, `tip.png`).

pub mod atomic;
pub mod cantilever;
pub mod csv;
pub mod json;
pub mod plot;

use std::path::PathBuf;

/// What can go wrong writing an output file; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file system operation on `path` failed.
    #[error("cannot {action} '{path}'")]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A value could not be serialized for `path`.
    #[error("cannot serialize '{path}': {message}")]
    Serialize { path: PathBuf, message: String },
    /// Drawing the plot `path` failed.
    #[error("cannot draw plot '{path}': {message}")]
    Plot { path: PathBuf, message: String },
    /// The data handed to a writer is inconsistent (a bug in the caller).
    #[error("invalid data for '{path}': {message}")]
    Data { path: PathBuf, message: String },
}
