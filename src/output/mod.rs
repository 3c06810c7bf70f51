//! Result writers: CSV, JSON, VTK and PNG plots, each written atomically (temp file + rename).
//!
//! - [`atomic`]: write-to-temp-then-rename, creating directories;
//! - [`csv`]: numeric tables with a header row;
//! - [`json`]: pretty JSON of any `Serialize` value;
//! - [`vtk`]: ASCII VTK XML unstructured grids (`.vtu`) of triangle surfaces, and a reader;
//! - [`plot`]: PNG line/marker plots with an embedded font (no system fonts needed);
//! - [`heatmap`]: PNG colour maps of a scalar grid with a colour bar (same font);
//! - [`cantilever`]: the files of a cantilever run (`preset.toml`, `summary.json`,
//!   `trace.csv`, `tip.png`);
//! - [`shell`]: the files of a shell run (`preset.toml`, `summary.json`, `trace.csv`,
//!   `load_displacement.png`, `vtk/shell.pvd` + one `.vtu` per load level);
//! - [`stokes`]: the files of a resistance run (`preset.toml`, `summary.json`,
//!   `surface.vtu`, `field.csv`, `field.png`);
//! - [`shapes`]: PNG panels of deformed triangle meshes projected onto the y–z plane;
//! - [`swimmer`]: the files of a swimmer run (`preset.toml`, `trace.csv`, `summary.json`,
//!   `z_trace.png`, `snapshots.png`, `flow_vz.png`, `swimmer.pvd` + `frames/*.vtu`);
//! - [`studies`]: the tables and plots of `magswim study` (sphere drag convergence, sphere
//!   near a wall);
//! - [`convergence`]: the files of `magswim convergence` (`convergence.csv`, `.json`,
//!   `.md`, `pareto.png`);
//! - [`sweep`]: the files of a swimmer frequency sweep (`sweep.csv`, `sweep.png`);
//! - [`param_sweep`]: the files of `magswim sweep` (manifest, one file per point,
//!   `sweep.csv`, `sweep.png`);
//! - [`optimize`]: the files of `magswim optimize` (manifest, one file per evaluation,
//!   `history.csv`, `best.toml`, `summary.json`, `optimize.png`);
//! - [`paper`]: the files of the paper's studies (`study.csv`, `study.md`, `study.png`,
//!   `z_traces.csv`, `z_traces.png`).

pub mod atomic;
pub mod cantilever;
pub mod convergence;
pub mod csv;
pub mod heatmap;
pub mod json;
pub mod optimize;
pub mod paper;
pub mod param_sweep;
pub mod plot;
pub mod shapes;
pub mod shell;
pub mod stokes;
pub mod studies;
pub mod sweep;
pub mod swimmer;
pub mod timestamp;
pub mod vtk;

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

/// Writes a run's resolved preset (`preset.toml`: the TOML text, or why it has none)
/// atomically, so that the run can be repeated from its own directory.
pub fn write_preset_toml(
    path: &std::path::Path,
    toml: Result<String, impl std::fmt::Display>,
) -> Result<(), OutputError> {
    let text = toml.map_err(|e| OutputError::Serialize {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    atomic::write_atomic(path, text.as_bytes())
}

/// An error bar as shown beside a value: three significant digits in plain notation between
/// 1e-3 and 1e4 (`0.100`, `4.70`, `12.3`), scientific outside (`2.35e-5`).
pub fn error_text(e: f64) -> String {
    if !(1e-3..1e4).contains(&e.abs()) {
        return format!("{e:.2e}");
    }
    let digits = (2 - e.abs().log10().floor() as i32).max(0) as usize;
    format!("{e:.digits$}")
}

#[cfg(test)]
mod error_text_tests {
    use super::error_text;

    #[test]
    fn three_significant_digits() {
        assert_eq!(error_text(0.1), "0.100");
        assert_eq!(error_text(4.7), "4.70");
        assert_eq!(error_text(12.34), "12.3");
        assert_eq!(error_text(0.004567), "0.00457");
        assert_eq!(error_text(2.35e-5), "2.35e-5");
        assert_eq!(error_text(123456.0), "1.23e5");
    }
}
