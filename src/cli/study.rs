//! `magswim study`: the convergence studies behind the README's tables, each written as CSV,
//! JSON and PNG into an output directory and printed as Markdown tables.
//!
//! - `magswim study drag`: sphere drag against Stokes' law for three mesh families
//!   (structured icosphere and cube-sphere, unstructured perturbed icosphere), with the
//!   observed order;
//! - `magswim study near-wall`: the sphere near a wall against Goldman–Cox–Brenner: the four
//!   tabulated heights, wall refinement under the sphere, wall truncation, and the
//!   near-singular rule switched off.

use super::default_output_dir;
use crate::output::studies::{mesh_name, write_drag_study, write_near_wall_study};
use crate::stokes::BemOptions;
use crate::study::drag::{self, DragResult, NearWallMesh, NearWallResult, SphereMesh};
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::time::SystemTime;

/// Arguments of `magswim study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Which study to run.
    pub study: StudyKind,
    /// Coarser tables that run in seconds (fewer levels, the coarse near-wall mesh).
    #[arg(long)]
    pub quick: bool,
    /// Output directory; default `output/study-<name>/<UTC timestamp>/`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StudyKind {
    /// Sphere drag convergence (about 1 min; `--quick` a few seconds).
    Drag,
    /// Sphere near a wall (about 3 min; `--quick` under a minute).
    NearWall,
}

/// Runs the study, prints its tables and writes its files.
pub fn command_study(args: &StudyArgs) -> Result<()> {
    let name = match args.study {
        StudyKind::Drag => "study-drag",
        StudyKind::NearWall => "study-near-wall",
    };
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_output_dir(name, SystemTime::now()));
    let written = match args.study {
        StudyKind::Drag => study_drag(args.quick, &dir)?,
        StudyKind::NearWall => study_near_wall(args.quick, &dir)?,
    };
    eprintln!("output: {}", dir.display());
    for p in written {
        eprintln!("  {}", p.display());
    }
    Ok(())
}

fn study_drag(quick: bool, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let mut tables = Vec::new();
    for mesh in [
        SphereMesh::Icosphere,
        SphereMesh::CubeSphere,
        SphereMesh::Perturbed,
    ] {
        let mut levels = drag::default_levels(mesh);
        if quick {
            levels.truncate(3);
        }
        eprintln!("sphere drag, {} mesh, levels {levels:?}", mesh_name(mesh));
        let rows = drag::drag_convergence(mesh, &levels, BemOptions::default(), &mut |r| {
            eprintln!(
                "  {} triangles: error {:.3e} ({:.2} s)",
                r.elements, r.rel_error, r.wall_time_s
            )
        })?;
        tables.push((mesh, rows));
    }
    for (mesh, rows) in &tables {
        println!("{}", drag_table(*mesh, rows));
    }
    Ok(write_drag_study(dir, &tables)?)
}

/// The Markdown drag table of one mesh family, with the observed order between rows.
pub fn drag_table(mesh: SphereMesh, rows: &[DragResult]) -> String {
    let orders = drag::observed_orders(rows);
    let mut s = format!(
        "{}:\n\n| triangles | nodes | F_x error | order | \\|F_y\\|/F_x | \\|F_z\\|/F_x | assembly (s) | LU (s) | wall (s) |\n|---|---|---|---|---|---|---|---|---|\n",
        mesh_name(mesh)
    );
    for (k, r) in rows.iter().enumerate() {
        let order = if k == 0 {
            "".to_string()
        } else {
            format!("{:.2}", orders[k - 1])
        };
        s += &format!(
            "| {} | {} | {:.2e} | {order} | {:.1e} | {:.1e} | {:.3} | {:.3} | {:.3} |\n",
            r.elements,
            r.nodes,
            r.rel_error,
            r.fy_over_fx,
            r.fz_over_fx,
            r.assembly_s,
            r.solve_s,
            r.wall_time_s
        );
    }
    s
}

fn study_near_wall(quick: bool, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let base = if quick {
        drag::NEAR_WALL_MESH_COARSE
    } else {
        drag::NEAR_WALL_MESH
    };
    let heights: Vec<f64> = drag::NEAR_WALL_HEIGHTS.to_vec();
    let mut progress = |r: &NearWallResult| {
        eprintln!(
            "  h/a = {}, {} triangles, wall ratio {}, side {}a, depth {}: F* = {:.5}, error {} ({:.1} s)",
            r.h_over_a,
            r.elements,
            r.mesh.wall_ratio,
            r.mesh.wall_side,
            r.max_depth,
            r.f_star,
            r.rel_error.map_or("-".into(), |e| format!("{e:.2e}")),
            r.wall_time_s
        )
    };
    eprintln!("sphere near a wall: the tabulated heights");
    let mut heights_rows = Vec::new();
    for &h in &heights {
        let r = drag::sphere_near_wall(h, base, BemOptions::default())?;
        progress(&r);
        heights_rows.push(r);
    }
    eprintln!("wall refinement under the sphere at h/a = {}", heights[0]);
    let ratios: &[f64] = if quick {
        &[1.0, 0.4, 0.2]
    } else {
        &[1.0, 0.5, 0.25, 0.1, 0.05]
    };
    let refinement = drag::near_wall_refinement(
        heights[0],
        base,
        ratios,
        BemOptions::default(),
        &mut progress,
    )?;
    eprintln!("wall truncation at h/a = 1.54308");
    let sides: &[f64] = if quick {
        &[16.0, 32.0]
    } else {
        &[16.0, 32.0, 64.0, 128.0]
    };
    let truncation =
        drag::near_wall_truncation(1.54308, base, sides, BemOptions::default(), &mut progress)?;
    eprintln!("near-singular rule off and on");
    // on the graded mesh and on uniform meshes like the paper's (cells larger than the gap)
    let uniform = NearWallMesh {
        sphere_ratio: 1.0,
        wall_ratio: 1.0,
        ..base
    };
    let mut quadrature = drag::near_wall_quadrature(&heights[..2], uniform, &mut progress)?;
    quadrature.extend(drag::near_wall_quadrature(
        &heights[..2],
        base,
        &mut progress,
    )?);
    let tables = [
        ("heights", heights_rows),
        ("refinement", refinement),
        ("truncation", truncation),
        ("quadrature", quadrature),
    ];
    for (name, rows) in &tables {
        println!("{}", near_wall_table(name, rows));
    }
    Ok(write_near_wall_study(dir, &tables)?)
}

/// The Markdown table of one near-wall study.
pub fn near_wall_table(name: &str, rows: &[NearWallResult]) -> String {
    let mut s = format!(
        "{name}:\n\n| h/a | sphere level/ratio | wall side/n/ratio | central wall cell (a) | near-singular depth | triangles | F* | GCB | error | assembly (s) | LU (s) | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let NearWallMesh {
            sphere_level,
            sphere_ratio,
            wall_side,
            wall_n,
            wall_ratio,
        } = r.mesh;
        s += &format!(
            "| {} | {sphere_level} / {sphere_ratio} | {wall_side}a / {wall_n} / {wall_ratio} | {:.3} | {} | {} | {:.5} | {} | {} | {:.2} | {:.2} | {:.2} |\n",
            r.h_over_a,
            wall_ratio * wall_side / wall_n as f64,
            r.max_depth,
            r.elements,
            r.f_star,
            r.reference.map_or("-".into(), |v| format!("{v:.5}")),
            r.rel_error.map_or("-".into(), |e| format!("{e:.2e}")),
            r.assembly_s,
            r.solve_s,
            r.wall_time_s
        );
    }
    s
}
