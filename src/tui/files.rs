//! What the explorer reads and writes: the preset picker's list, saving a design as a preset
//! (atomically, never over an existing file unless asked), and the z(t) export.

use super::worker::error_chain;
use crate::campaign::runner::PointRecord;
use crate::output::atomic::write_atomic;
use crate::output::csv::write_csv;
use crate::output::plot::{write_png_stacked, Series};
use crate::output::sweep::write_sweep;
use crate::output::swimmer::{z_plot, z_trace_panels, z_zoom_plot, TRACE_HEADER};
use crate::preset::swimmer::SwimmerPreset;
use crate::preset::{validate_name, Preset};
use crate::scene::swimmer::SwimVelocity;
use crate::solver::coupled::TimeStepReport;
use std::path::{Path, PathBuf};

/// One `presets/*.toml` file as the picker lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetEntry {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    /// Why it cannot be explored (not a swimmer preset, or invalid), if so.
    pub problem: Option<String>,
}

/// The `.toml` files of `dir`, by file name, each read and checked.
pub fn list_presets(dir: &Path) -> Result<Vec<PresetEntry>, String> {
    let read = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot list the presets in '{}': {e}", dir.display()))?;
    let mut paths: Vec<PathBuf> = read
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    Ok(paths.into_iter().map(|p| entry(&p)).collect())
}

fn entry(path: &Path) -> PresetEntry {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (name, description, problem) = match Preset::load(path) {
        Ok(Preset::Swimmer(p)) => (p.name, p.description, None),
        Ok(p) => (
            p.name().to_string(),
            p.description().to_string(),
            Some(format!(
                "a {} preset: run it with `magswim run {}`",
                p.scene().as_str(),
                path.display()
            )),
        ),
        Err(e) => (stem, String::new(), Some(error_chain(&e))),
    };
    PresetEntry {
        path: path.to_path_buf(),
        name,
        description,
        problem,
    }
}

/// Loads a swimmer preset for the explorer.
pub fn load_swimmer(path: &Path) -> Result<SwimmerPreset, String> {
    match Preset::load(path) {
        Ok(Preset::Swimmer(p)) => Ok(*p),
        Ok(p) => Err(format!(
            "'{}' is a {} preset; the explorer edits swimmer presets",
            path.display(),
            p.scene().as_str()
        )),
        Err(e) => Err(error_chain(&e)),
    }
}

/// The file a preset named `name` is saved to.
pub fn preset_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.toml"))
}

/// Checks a preset name typed at the save prompt.
pub fn check_name(name: &str) -> Result<(), String> {
    validate_name("name", name).map_err(|e| e.to_string())
}

/// Writes `preset` (renamed `name`) to `dir/<name>.toml` atomically and reads it back as
/// `magswim run` would; the path. With `overwrite` false an existing file is an error.
pub fn save_preset(
    dir: &Path,
    name: &str,
    preset: &SwimmerPreset,
    overwrite: bool,
) -> Result<(PathBuf, SwimmerPreset), String> {
    check_name(name)?;
    let path = preset_path(dir, name);
    if path.exists() && !overwrite {
        return Err(format!("'{}' exists", path.display()));
    }
    let mut saved = preset.clone();
    saved.name = name.to_string();
    let body = saved.to_toml_string().map_err(|e| error_chain(&e))?;
    let text = format!(
        "# Saved by the magswim explorer. Units: mm, N, s; E in N/mm², μ in N·s/mm², b in \
         N/(mm·A), m_r in A/mm, angles in rad.\n# Run it headless: magswim run {}\n\n{body}",
        path.display()
    );
    write_atomic(&path, text.as_bytes()).map_err(|e| error_chain(&e))?;
    let back = load_swimmer(&path)?;
    Ok((path, back))
}

/// What a z(t) export draws and lists.
#[derive(Clone, Debug)]
pub struct TraceExport {
    /// The directory the files go to (created).
    pub dir: PathBuf,
    pub name: String,
    pub steps: Vec<TimeStepReport>,
    /// The previous run's (t, z), drawn faintly.
    pub previous: Option<Vec<(f64, f64)>>,
    pub velocity: Option<SwimVelocity>,
    /// Its estimated error (mm/s), once the companion runs have given it.
    pub velocity_error: Option<f64>,
    /// Phase boundaries (s).
    pub boundaries: Vec<f64>,
    pub body_lengths_per_period: Option<f64>,
}

/// Writes `z_trace.png` and `z_trace.csv` (the run's trace, as `magswim run` writes it);
/// their paths.
pub fn export_trace(e: &TraceExport) -> Result<Vec<PathBuf>, String> {
    let mut plot = z_plot(
        &e.name,
        &e.steps,
        e.velocity.as_ref(),
        e.velocity_error,
        &e.boundaries,
        e.body_lengths_per_period,
    );
    let mut zoom = z_zoom_plot(&e.steps, e.velocity.as_ref(), e.velocity_error);
    // the previous run under the current one (drawn first), in both panels
    if let Some(prev) = &e.previous {
        plot.series
            .insert(0, Series::line("previous run, z(t)", prev.clone(), 3));
        if let Some(zoom) = zoom.as_mut() {
            let from = zoom.series[0].points.first().map_or(0.0, |p| p.0);
            let shown = prev.iter().copied().filter(|p| p.0 >= from).collect();
            zoom.series
                .insert(0, Series::line("previous run", shown, 3));
        }
    }
    let (panels, size) = z_trace_panels(plot, zoom);
    let png = e.dir.join("z_trace.png");
    let csv = e.dir.join("z_trace.csv");
    let rows = crate::output::swimmer::trace_rows(&e.steps);
    write_csv(&csv, &TRACE_HEADER, &rows).map_err(|err| error_chain(&err))?;
    write_png_stacked(&panels, size, &png).map_err(|err| error_chain(&err))?;
    Ok(vec![png, csv])
}

/// Writes a sweep's `sweep.csv` and `sweep.png` into `dir` (its points ran `periods` periods
/// each); their paths.
pub fn export_sweep(
    dir: &Path,
    name: &str,
    points: &[PointRecord],
    periods: usize,
) -> Result<Vec<PathBuf>, String> {
    let files = write_sweep(dir, name, points, periods).map_err(|e| error_chain(&e))?;
    Ok(vec![files.png, files.csv])
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_A: &str = include_str!("../../presets/paper-protocol-a.toml");

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("magswim-tui-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_saved_preset_loads_as_magswim_run_reads_it_and_is_not_overwritten_unasked() {
        let dir = scratch("save");
        let mut p = SwimmerPreset::from_toml_str(PAPER_A).unwrap();
        p.geometry.arm_magnetic_length = 2.5;
        let (path, back) = save_preset(&dir, "my-design", &p, false).unwrap();
        assert_eq!(path, dir.join("my-design.toml"));
        assert_eq!(back.name, "my-design");
        assert_eq!(back.geometry, p.geometry);
        assert_eq!(back.protocol, p.protocol);
        let e = save_preset(&dir, "my-design", &p, false).unwrap_err();
        assert!(e.contains("exists"), "{e}");
        assert!(save_preset(&dir, "my-design", &p, true).is_ok());
        // no temporary file left beside it
        let files = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(files, 1);
        let e = save_preset(&dir, "bad name", &p, false).unwrap_err();
        assert!(e.contains("'name'"), "{e}");
    }

    #[test]
    fn the_picker_lists_swimmers_and_says_why_others_cannot_be_explored() {
        let entries = list_presets(Path::new("presets")).unwrap();
        let a = entries
            .iter()
            .find(|e| e.name == "paper-protocol-a")
            .unwrap();
        assert!(a.problem.is_none() && a.description.contains("protocol A"));
        let c = entries
            .iter()
            .find(|e| e.name == "cantilever-end-moment")
            .unwrap();
        assert!(c.problem.as_deref().unwrap().contains("cantilever preset"));
    }
}
