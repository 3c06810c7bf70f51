//! The output files of a cantilever run: `preset.toml` (resolved), `summary.json`,
//! `trace.csv` (`load_factor,tip_ux,tip_uy,tip_uz`, mm) and `tip.png` (computed tip
//! displacements as markers over the reference curves).

use super::csv::write_csv;
use super::json::write_json;
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::OutputError;
use crate::campaign::validate::{
    end_moment_error_against, end_moment_shell_tip, end_moment_tip, max_error, sze_applies,
    sze_table,
};
use crate::preset::CantileverPreset;
use crate::scene::cantilever::{CantileverRun, CantileverSpec, EndLoad};
use crate::solver::RunStats;
use std::path::{Path, PathBuf};

/// Header of `trace.csv`.
pub const TRACE_HEADER: [&str; 4] = ["load_factor", "tip_ux", "tip_uy", "tip_uz"];

/// Points on each exact end-moment curve in the plot.
const EXACT_CURVE_POINTS: usize = 400;

/// What `summary.json` holds. Lengths in mm, times in s.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CantileverSummary {
    /// The preset's name.
    pub preset: String,
    pub description: String,
    pub load: EndLoad,
    /// Total end force (N) or moment (N·mm) at load factor 1.
    pub magnitude: f64,
    /// Wall time of the solve (s).
    pub wall_time_s: f64,
    /// Requested load steps.
    pub steps: usize,
    /// Total Newton iterations over all steps.
    pub newton_iterations: usize,
    pub mean_newton_iterations_per_step: f64,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub final_load_factor: f64,
    /// Tip displacement `[ux, uy, uz]` (mm) at the last converged step.
    pub final_tip: [f64; 3],
    /// The reference error (see `max_error_definition`), `null` when no reference applies.
    pub max_error: Option<f64>,
    pub max_error_definition: String,
    /// End moment only: max over steps of |(u_x, u_z) − u_shell| / L against the closed-form
    /// solution of the shell model itself (`reference::end_moment_shell`), i.e. the
    /// discretisation error; `null` for other loads.
    pub max_error_shell_solution: Option<f64>,
    pub stats: RunStats,
    pub newton_iterations_per_step: Vec<usize>,
    /// Relative residual after each Newton iteration, per step.
    pub residual_history: Vec<Vec<f64>>,
}

/// Paths of the files [`write_run`] produced.
#[derive(Clone, Debug)]
pub struct RunFiles {
    pub dir: PathBuf,
    pub preset: PathBuf,
    pub summary: PathBuf,
    pub trace: PathBuf,
    pub plot: PathBuf,
}

/// The summary of `run`, solved from `preset` in `wall_time_s` seconds.
pub fn summary(
    preset: &CantileverPreset,
    run: &CantileverRun,
    wall_time_s: f64,
) -> CantileverSummary {
    let spec = preset.to_cantilever_spec();
    let total: usize = run.newton_iterations.iter().sum();
    let (max_error, definition) = match max_error(&spec, run) {
        Some((e, d)) => (Some(e), d.to_string()),
        None => (None, "no reference applies to these parameters".to_string()),
    };
    CantileverSummary {
        preset: preset.name.clone(),
        description: preset.description.clone(),
        load: spec.load,
        magnitude: spec.magnitude,
        wall_time_s,
        steps: spec.steps,
        newton_iterations: total,
        mean_newton_iterations_per_step: total as f64 / run.tip.len().max(1) as f64,
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        final_load_factor: run.load_factors.last().copied().unwrap_or(0.0),
        final_tip: run.tip.last().copied().unwrap_or([0.0; 3]),
        max_error,
        max_error_definition: definition,
        max_error_shell_solution: (spec.load == EndLoad::Moment).then(|| {
            end_moment_error_against(&spec, run, end_moment_shell_tip).max_error_over_length
        }),
        stats: run.stats.clone(),
        newton_iterations_per_step: run.newton_iterations.clone(),
        residual_history: run.residual_history.clone(),
    }
}

/// Writes `preset.toml`, `summary.json`, `trace.csv` and `tip.png` into `dir` (created).
pub fn write_run(
    dir: &Path,
    preset: &CantileverPreset,
    run: &CantileverRun,
    summary: &CantileverSummary,
) -> Result<RunFiles, OutputError> {
    let files = RunFiles {
        dir: dir.to_path_buf(),
        preset: dir.join("preset.toml"),
        summary: dir.join("summary.json"),
        trace: dir.join("trace.csv"),
        plot: dir.join("tip.png"),
    };
    super::write_preset_toml(&files.preset, preset.to_toml_string())?;
    write_json(&files.summary, summary)?;
    write_csv(&files.trace, &TRACE_HEADER, &trace_rows(run))?;
    write_png(&tip_plot(&preset.to_cantilever_spec(), run), &files.plot)?;
    Ok(files)
}

/// One `[load_factor, ux, uy, uz]` row per converged step.
pub fn trace_rows(run: &CantileverRun) -> Vec<Vec<f64>> {
    let rows = run.load_factors.iter().zip(&run.tip);
    rows.map(|(&l, t)| vec![l, t[0], t[1], t[2]]).collect()
}

/// The tip plot: computed values as markers over the reference lines.
pub fn tip_plot(spec: &CantileverSpec, run: &CantileverRun) -> Plot {
    match spec.load {
        EndLoad::Moment => end_moment_plot(spec, run),
        EndLoad::Shear => end_shear_plot(spec, run),
    }
}

fn mesh_note(spec: &CantileverSpec) -> String {
    format!("{} triangles, {} steps", 2 * spec.nx * spec.ny, spec.steps)
}

fn computed(run: &CantileverRun, f: impl Fn(&[f64; 3]) -> f64) -> Vec<(f64, f64)> {
    run.load_factors
        .iter()
        .zip(&run.tip)
        .map(|(&l, t)| (l, f(t)))
        .collect()
}

fn end_moment_plot(spec: &CantileverSpec, run: &CantileverRun) -> Plot {
    let title = format!("End moment: tip displacement ({})", mesh_note(spec));
    let mut plot = Plot::new(title, "load factor M/Mmax (-)", "tip displacement (mm)");
    let lambdas = (0..=EXACT_CURVE_POINTS).map(|i| i as f64 / EXACT_CURVE_POINTS as f64);
    let exact: Vec<(f64, [f64; 2])> = lambdas.map(|l| (l, end_moment_tip(spec, l))).collect();
    plot.series = vec![
        Series::line(
            "u_x exact",
            exact.iter().map(|(l, u)| (*l, u[0])).collect(),
            0,
        ),
        Series::line(
            "u_z exact",
            exact.iter().map(|(l, u)| (*l, u[1])).collect(),
            1,
        ),
        Series::markers("u_x computed", computed(run, |t| t[0]), 0),
        Series::markers("u_z computed", computed(run, |t| t[2]), 1),
    ];
    plot.legend = LegendCorner::LowerLeft;
    plot
}

fn end_shear_plot(spec: &CantileverSpec, run: &CantileverRun) -> Plot {
    let mut plot = Plot::new(
        format!("End shear: tip displacement ({})", mesh_note(spec)),
        "load factor P/Pmax (-)",
        "tip displacement (mm)",
    );
    if sze_applies(spec) {
        let table = sze_table(spec);
        let with_origin = |f: fn(&(f64, f64, f64)) -> f64| {
            let points = table.iter().map(|r| (r.0, f(r)));
            std::iter::once((0.0, 0.0))
                .chain(points)
                .collect::<Vec<_>>()
        };
        plot.series.push(Series::line(
            "-u_tip Sze et al. 2004",
            with_origin(|r| r.1),
            0,
        ));
        plot.series.push(Series::line(
            "w_tip Sze et al. 2004",
            with_origin(|r| r.2),
            1,
        ));
    } else {
        plot.title.push_str(" - no reference for these parameters");
    }
    plot.series.push(Series::markers(
        "-u_tip computed",
        computed(run, |t| -t[0]),
        0,
    ));
    plot.series.push(Series::markers(
        "w_tip computed",
        computed(run, |t| t[2]),
        1,
    ));
    plot
}
