//! The output files of a shell run: `preset.toml` (resolved), `summary.json`, `trace.csv`
//! (the load factor and every named point's displacement, mm, and director angles, rad),
//! `load_displacement.png` (each point's load–displacement paths with the reference checks)
//! and `vtk/shell.pvd` with one `.vtu` per load level (displacements, rotations, stress
//! resultants).

use super::csv::write_csv;
use super::json::write_json;
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::vtk::{write_pvd, write_vtu, DataArray, UnstructuredGrid};
use super::OutputError;
use crate::preset::shell::{ReferenceCheck, ShellPreset};
use crate::scene::shell::{ShellFrame, ShellRun};
use crate::solver::RunStats;
use std::path::{Path, PathBuf};

/// What `summary.json` holds. Lengths in mm, forces in N, angles in rad, times in s.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ShellSummary {
    pub preset: String,
    pub description: String,
    pub analysis: String,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub wall_time_s: f64,
    /// The fraction of the path at each level: the load factor, or under displacement
    /// control the share of the controlled displacement.
    pub levels: Vec<f64>,
    pub load_factors: Vec<f64>,
    /// Per point, per load level: displacement (mm) and director angles about x, y, z (rad).
    pub points: Vec<crate::scene::shell::PointTrace>,
    /// Per support, per load level: the total reaction force on its held translations (N).
    pub reactions: Vec<SupportReaction>,
    pub newton_iterations_per_step: Vec<usize>,
    pub residual_history: Vec<Vec<f64>>,
    pub stats: RunStats,
    /// The preset's checks against their published references.
    pub reference_checks: Vec<ReferenceCheck>,
    /// Whether every reference check passed (true when there are none).
    pub all_checks_pass: bool,
}

/// The reaction of one support.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SupportReaction {
    pub set: String,
    pub kind: String,
    pub force: Vec<[f64; 3]>,
}

/// Paths of the files [`write_run`] produced.
#[derive(Clone, Debug)]
pub struct ShellFiles {
    pub dir: PathBuf,
    pub summary: PathBuf,
    pub trace: PathBuf,
    pub plot: PathBuf,
    pub vtk: PathBuf,
}

/// The summary of `run`, solved from `preset` in `wall_time_s` seconds.
pub fn summary(preset: &ShellPreset, run: &ShellRun, wall_time_s: f64) -> ShellSummary {
    let reference_checks = preset.reference_checks(run);
    ShellSummary {
        preset: preset.name.clone(),
        description: preset.description.clone(),
        analysis: format!("{:?}", preset.analysis).to_lowercase(),
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        wall_time_s,
        levels: run.levels.clone(),
        load_factors: run.load_factors.clone(),
        points: run.points.clone(),
        reactions: preset
            .supports
            .iter()
            .zip(&run.reactions)
            .map(|(s, r)| SupportReaction {
                set: s.set.clone(),
                kind: format!("{:?}", s.kind).to_lowercase(),
                force: r.clone(),
            })
            .collect(),
        newton_iterations_per_step: run.newton_iterations.clone(),
        residual_history: run.residual_history.clone(),
        stats: run.stats.clone(),
        all_checks_pass: reference_checks.iter().all(|c| c.pass),
        reference_checks,
    }
}

/// Writes every file into `dir` (created).
pub fn write_run(
    dir: &Path,
    preset: &ShellPreset,
    run: &ShellRun,
    summary: &ShellSummary,
) -> Result<ShellFiles, OutputError> {
    let files = ShellFiles {
        dir: dir.to_path_buf(),
        summary: dir.join("summary.json"),
        trace: dir.join("trace.csv"),
        plot: dir.join("load_displacement.png"),
        vtk: dir.join("vtk").join("shell.pvd"),
    };
    super::write_preset_toml(&dir.join("preset.toml"), preset.to_toml_string())?;
    write_json(&files.summary, summary)?;
    let header = trace_header(run);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv(&files.trace, &header, &trace_rows(run))?;
    write_png(&load_displacement_plot(preset, run), &files.plot)?;
    write_vtk_series(&files.vtk, &run.triangles, run)?;
    Ok(files)
}

/// `load_factor`, then per point `<name>_ux, _uy, _uz, _rx, _ry, _rz`.
pub fn trace_header(run: &ShellRun) -> Vec<String> {
    let mut header = vec!["load_factor".to_string()];
    for p in &run.points {
        for c in ["ux", "uy", "uz", "rx", "ry", "rz"] {
            header.push(format!("{}_{c}", p.name));
        }
    }
    header
}

/// One row per converged load level, as [`trace_header`].
pub fn trace_rows(run: &ShellRun) -> Vec<Vec<f64>> {
    (0..run.load_factors.len())
        .map(|k| {
            let mut row = vec![run.load_factors[k]];
            for p in &run.points {
                row.extend_from_slice(&p.displacement[k]);
                row.extend_from_slice(&p.rotation[k]);
            }
            row
        })
        .collect()
}

/// Each point's displacement components that move (from λ = 0), the load factor up the
/// side; the displacement checks as black markers at their reference.
pub fn load_displacement_plot(preset: &ShellPreset, run: &ShellRun) -> Plot {
    let mut plot = Plot::new(
        format!(
            "{}: load–displacement paths ({} triangles, {} analysis, {} level{})",
            preset.name,
            run.elements,
            format!("{:?}", preset.analysis).to_lowercase(),
            run.load_factors.len(),
            if run.load_factors.len() == 1 { "" } else { "s" }
        ),
        "displacement (mm)",
        "load factor λ (-)",
    );
    let largest = run
        .points
        .iter()
        .flat_map(|p| p.displacement.iter().flatten())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut color = 0;
    for p in &run.points {
        for (c, name) in ["u_x", "u_y", "u_z"].iter().enumerate() {
            let moves = p.displacement.iter().any(|u| u[c].abs() > 1e-3 * largest);
            if !moves {
                continue;
            }
            let path: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
                .chain(
                    p.displacement
                        .iter()
                        .zip(&run.load_factors)
                        .map(|(u, &l)| (u[c], l)),
                )
                .collect();
            plot.series.push(Series::line(
                format!("{} {name}", p.name),
                path.clone(),
                color,
            ));
            plot.series.push(Series::markers("", path, color));
            color += 1;
        }
    }
    let refs: Vec<(f64, f64)> = preset
        .checks
        .iter()
        .filter(|c| c.quantity.index() < 3)
        .filter_map(|c| {
            // the check's level, at the load factor the run found there
            let k = run
                .levels
                .iter()
                .position(|&l| (l - c.load_factor).abs() <= 1e-9)?;
            Some((c.reference, run.load_factors[k]))
        })
        .collect();
    if !refs.is_empty() {
        plot.series
            .push(Series::markers("reference (checks)", refs, 6));
    }
    // the paths leave different corners free from one problem to the next
    plot.legend = plot.quietest_corner(&[
        LegendCorner::LowerRight,
        LegendCorner::UpperLeft,
        LegendCorner::LowerLeft,
        LegendCorner::UpperRight,
    ]);
    plot
}

/// One `.vtu` per load level and the `.pvd` collection listing them against λ.
fn write_vtk_series(
    pvd: &Path,
    triangles: &[[usize; 3]],
    run: &ShellRun,
) -> Result<(), OutputError> {
    let dir = pvd.parent().unwrap_or(Path::new("."));
    let mut entries = Vec::new();
    for (k, frame) in run.frames.iter().enumerate() {
        let name = format!("shell_{k:04}.vtu");
        write_vtu(&dir.join(&name), &frame_grid(frame, triangles))?;
        entries.push((frame.load_factor, name));
    }
    write_pvd(pvd, &entries)
}

/// A load level as a VTK grid: point data `displacement` (mm), `rotation` (rad, the
/// director's rotation vector); cell data `membrane_force` N11, N22, N12 (N/mm) and
/// `bending_moment` M11, M22, M12 (N·mm/mm), in each triangle's frame: e1 the global x axis
/// projected onto it (y where the triangle is nearly normal to x), e3 its normal.
pub fn frame_grid(frame: &ShellFrame, triangles: &[[usize; 3]]) -> UnstructuredGrid {
    let arr = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let take = |r: usize| -> Vec<[f64; 3]> {
        frame
            .resultants
            .iter()
            .map(|x| [x[r], x[r + 1], x[r + 2]])
            .collect()
    };
    UnstructuredGrid {
        points: frame.positions.iter().map(arr).collect(),
        triangles: triangles.to_vec(),
        point_data: vec![
            DataArray::vectors(
                "displacement",
                &frame.displacement.iter().map(arr).collect::<Vec<_>>(),
            ),
            DataArray::vectors(
                "rotation",
                &frame.rotation.iter().map(arr).collect::<Vec<_>>(),
            ),
        ],
        cell_data: vec![
            DataArray::vectors("membrane_force", &take(0)),
            DataArray::vectors("bending_moment", &take(3)),
        ],
    }
}
