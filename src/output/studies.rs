//! Files of the Stokes studies (`magswim study drag`, `magswim study near-wall`): one CSV per
//! table, a JSON with every row, and PNG plots of error against mesh size.

use super::csv::write_csv;
use super::json::write_json;
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::OutputError;
use crate::campaign::cost_model::{CostRow, COST_PARTS};
use crate::campaign::swimmer_convergence::ConvergenceRow;
use crate::scene::drag::{observed_orders, DragResult, NearWallResult, SphereMesh};
use std::path::{Path, PathBuf};

/// Header of `drag-<mesh>.csv`.
pub const DRAG_HEADER: [&str; 11] = [
    "level",
    "elements",
    "nodes",
    "drag_n",
    "reference_n",
    "rel_error",
    "fy_over_fx",
    "fz_over_fx",
    "assembly_s",
    "solve_s",
    "wall_time_s",
];

/// Writes `drag-<mesh>.csv` per family, `drag.json` and `drag.png` into `dir`; returns the
/// paths written.
pub fn write_drag_study(
    dir: &Path,
    tables: &[(SphereMesh, Vec<DragResult>)],
) -> Result<Vec<PathBuf>, OutputError> {
    let mut written = Vec::new();
    for (mesh, rows) in tables {
        let path = dir.join(format!("drag-{}.csv", mesh_name(*mesh)));
        let data: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| {
                vec![
                    r.level as f64,
                    r.elements as f64,
                    r.nodes as f64,
                    r.drag,
                    r.reference,
                    r.rel_error,
                    r.fy_over_fx,
                    r.fz_over_fx,
                    r.assembly_s,
                    r.solve_s,
                    r.wall_time_s,
                ]
            })
            .collect();
        write_csv(&path, &DRAG_HEADER, &data)?;
        written.push(path);
    }
    let json: Vec<serde_json::Value> = tables
        .iter()
        .map(|(mesh, rows)| {
            serde_json::json!({
                "mesh": mesh_name(*mesh),
                "rows": rows,
                "observed_orders": observed_orders(rows),
            })
        })
        .collect();
    let path = dir.join("drag.json");
    write_json(&path, &json)?;
    written.push(path);

    let mut plot = Plot::new(
        "Sphere drag against Stokes' law 6πμaU",
        "log10(triangles)",
        "log10(|F_x − 6πμaU| / 6πμaU)",
    );
    plot.legend = LegendCorner::UpperRight;
    for (k, (mesh, rows)) in tables.iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| ((r.elements as f64).log10(), r.rel_error.log10()))
            .collect();
        plot.series.push(Series::markers(mesh_name(*mesh), pts, k));
    }
    if let Some((_, rows)) = tables.first() {
        if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
            // second order in h ∝ N^(−1/2): error ∝ 1/N, a slope of −1 here
            let (x0, y0) = ((first.elements as f64).log10(), first.rel_error.log10());
            let x1 = (last.elements as f64).log10();
            plot.series.push(Series::line(
                "second order (∝ 1/N)",
                vec![(x0, y0), (x1, y0 - (x1 - x0))],
                6,
            ));
        }
    }
    let path = dir.join("drag.png");
    write_png(&plot, &path)?;
    written.push(path);
    Ok(written)
}

/// Header of the near-wall CSV files.
pub const NEAR_WALL_HEADER: [&str; 14] = [
    "h_over_a",
    "sphere_level",
    "sphere_ratio",
    "wall_side_over_a",
    "wall_n",
    "wall_ratio",
    "elements",
    "nodes",
    "f_star",
    "reference",
    "rel_error",
    "max_depth",
    "assembly_s",
    "wall_time_s",
];

/// Writes `near-wall-<name>.csv` for each named table, `near-wall.json`, and
/// `near-wall.png` (error against the central wall cell size of the `refinement` table).
pub fn write_near_wall_study(
    dir: &Path,
    tables: &[(&str, Vec<NearWallResult>)],
) -> Result<Vec<PathBuf>, OutputError> {
    let mut written = Vec::new();
    for (name, rows) in tables {
        let path = dir.join(format!("near-wall-{name}.csv"));
        let data: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| {
                vec![
                    r.h_over_a,
                    r.mesh.sphere_level as f64,
                    r.mesh.sphere_ratio,
                    r.mesh.wall_side,
                    r.mesh.wall_n as f64,
                    r.mesh.wall_ratio,
                    r.elements as f64,
                    r.nodes as f64,
                    r.f_star,
                    r.reference.unwrap_or(f64::NAN),
                    r.rel_error.unwrap_or(f64::NAN),
                    r.max_depth as f64,
                    r.assembly_s,
                    r.wall_time_s,
                ]
            })
            .collect();
        write_csv(&path, &NEAR_WALL_HEADER, &data)?;
        written.push(path);
    }
    let json: serde_json::Map<String, serde_json::Value> = tables
        .iter()
        .map(|(name, rows)| (name.to_string(), serde_json::json!(rows)))
        .collect();
    let path = dir.join("near-wall.json");
    write_json(&path, &json)?;
    written.push(path);

    let h = tables
        .iter()
        .find(|(name, _)| name.starts_with("refinement"))
        .and_then(|(_, rows)| rows.first())
        .map_or(String::new(), |r| format!(", h/a = {}", r.h_over_a));
    let mut plot = Plot::new(
        format!("Sphere near a wall{h}: wall refined under it, against Goldman, Cox & Brenner"),
        "log10(central wall cell / a)",
        "log10(|F* − F*_GCB| / F*_GCB)",
    );
    plot.legend = LegendCorner::LowerRight;
    for (k, (name, rows)) in tables.iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| {
                let cell = r.mesh.wall_ratio * r.mesh.wall_side / r.mesh.wall_n as f64;
                r.rel_error.map(|e| (cell.log10(), e.log10()))
            })
            .collect();
        if pts.len() > 1 && name.starts_with("refinement") {
            plot.series.push(Series::markers(*name, pts, k));
        }
    }
    let path = dir.join("near-wall.png");
    write_png(&plot, &path)?;
    written.push(path);
    Ok(written)
}

/// The kebab-case name of a sphere mesh family.
pub fn mesh_name(mesh: SphereMesh) -> &'static str {
    match mesh {
        SphereMesh::Icosphere => "icosphere",
        SphereMesh::CubeSphere => "cube-sphere",
        SphereMesh::Perturbed => "perturbed",
    }
}

/// Header of `swimmer-<study>.csv`.
pub const SWIMMER_HEADER: [&str; 16] = [
    "steps_per_period",
    "ramp_dt_s",
    "arm_divisions_length",
    "arm_divisions_width",
    "elements",
    "nodes",
    "dofs",
    "velocity_mm_per_s",
    "rel_change",
    "steps",
    "newton_iterations",
    "step_cuts",
    "wall_time_s",
    "newton_solve_s",
    "structure_assembly_s",
    "h_assembly_s",
];

/// Writes `swimmer-<study>.csv`, `.json` and `.png` (V against the refinement) into `dir`;
/// `x_label` and `x` give the plot's abscissa per row.
pub fn write_swimmer_study(
    dir: &Path,
    study: &str,
    rows: &[ConvergenceRow],
    x_label: &str,
    x: &dyn Fn(&ConvergenceRow) -> f64,
) -> Result<Vec<PathBuf>, OutputError> {
    let data: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            vec![
                r.steps_per_period as f64,
                r.ramp_dt,
                r.arm_divisions_length as f64,
                r.arm_divisions_width as f64,
                r.elements as f64,
                r.nodes as f64,
                r.dofs as f64,
                r.velocity_mm_per_s,
                r.change.unwrap_or(f64::NAN),
                r.steps as f64,
                r.newton_iterations as f64,
                r.step_cuts as f64,
                r.wall_time_s,
                r.timing.newton_solve_s,
                r.timing.structure_assembly_s,
                r.timing.h_assembly_s,
            ]
        })
        .collect();
    let csv = dir.join(format!("swimmer-{study}.csv"));
    write_csv(&csv, &SWIMMER_HEADER, &data)?;
    let json = dir.join(format!("swimmer-{study}.json"));
    write_json(&json, rows)?;
    let mut plot = Plot::new(
        format!("Swimming velocity of the paper's swimmer (protocol A): {study} study"),
        x_label,
        "V (mm/s)",
    );
    plot.legend = LegendCorner::UpperRight;
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (x(r), r.velocity_mm_per_s)).collect();
    plot.series.push(Series::line("V", pts.clone(), 0));
    plot.series.push(Series::markers("runs", pts, 0));
    let png = dir.join(format!("swimmer-{study}.png"));
    write_png(&plot, &png)?;
    Ok(vec![csv, json, png])
}

/// Header of `cost-model.csv`: one row per mesh and solve (whole or mirror half), seconds
/// per step of each part.
pub const COST_HEADER: [&str; 19] = [
    "along",
    "across",
    "middle_width",
    "middle_length",
    "nodes",
    "solved_nodes",
    "dofs",
    "mirror_half",
    "steps",
    "newton_iterations",
    "h_assembly_s",
    "h_factor_s",
    "structure_s",
    "newton_s",
    "step_s",
    "newton_per_iteration_s",
    "structure_per_iteration_s",
    "periodic_step_s",
    "peak_memory_mb",
];

/// Writes `cost-model.csv`, `.json` (rows and fits) and `cost-model.png` (seconds per step
/// of each part against the solved nodes, log–log) into `dir`; returns the paths written.
pub fn write_cost_model(
    dir: &Path,
    rows: &[CostRow],
    fits: &[(String, f64, f64)],
) -> Result<Vec<PathBuf>, OutputError> {
    let data: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            vec![
                r.mesh.along as f64,
                r.mesh.across as f64,
                r.mesh.middle_width as f64,
                r.mesh.middle_length as f64,
                r.nodes as f64,
                r.solved_nodes as f64,
                r.dofs as f64,
                f64::from(u8::from(r.mirror_half)),
                r.steps as f64,
                r.newton_iterations as f64,
                r.h_assembly_s,
                r.h_factor_s,
                r.structure_s,
                r.newton_s,
                r.step_s,
                r.newton_per_iteration_s,
                r.structure_per_iteration_s,
                r.periodic_step_s,
                r.peak_memory_mb.unwrap_or(f64::NAN),
            ]
        })
        .collect();
    let csv = dir.join("cost-model.csv");
    write_csv(&csv, &COST_HEADER, &data)?;
    let json = dir.join("cost-model.json");
    #[derive(serde::Serialize)]
    struct Fit<'a> {
        part: &'a str,
        coefficient_s: f64,
        exponent: f64,
    }
    #[derive(serde::Serialize)]
    struct CostModel<'a> {
        rows: &'a [CostRow],
        fits: Vec<Fit<'a>>,
    }
    let fits_json = fits
        .iter()
        .map(|(part, c, p)| Fit {
            part,
            coefficient_s: *c,
            exponent: *p,
        })
        .collect();
    write_json(
        &json,
        &CostModel {
            rows,
            fits: fits_json,
        },
    )?;
    let mut plot = Plot::new(
        "Cost of a coupled step against the nodes solved (Table 1, protocol A)",
        "nodes solved N",
        "s per step or per Newton iteration",
    );
    plot.log_x = true;
    plot.log_y = true;
    for (c, (label, part)) in COST_PARTS.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.solved_nodes as f64, part(r)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        plot.series.push(Series::line(*label, pts.clone(), c));
        plot.series.push(Series::markers("", pts, c));
    }
    let png = dir.join("cost-model.png");
    write_png(&plot, &png)?;
    Ok(vec![csv, json, png])
}
