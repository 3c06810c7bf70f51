//! `magswim study`: the convergence studies behind the tables of docs/validation.md, each
//! written as CSV, JSON and PNG into an output directory and printed as Markdown tables.
//!
//! - `magswim study drag`: sphere drag against Stokes' law for three mesh families
//!   (structured icosphere and cube-sphere, unstructured perturbed icosphere), with the
//!   observed order;
//! - `magswim study near-wall`: the sphere near a wall against Goldman–Cox–Brenner: the four
//!   tabulated heights, wall refinement under the sphere, wall truncation, and the
//!   near-singular rule switched off;
//! - `magswim study swimmer-dt`: the paper's swimmer (protocol A, Table 1, the full 3.0 s)
//!   at 8 … 128 steps per field period (the ramp step scaled alike), backward Euler and
//!   BDF2, with the velocity change per halving and the wall times;
//! - `magswim study swimmer-mesh`: the same with the recommended time stepping over the
//!   mesh levels of `campaign::swimmer_convergence::MESH_LEVELS`, over the first ten periods of
//!   phase II;
//! - `magswim study cost-model`: the cost of a coupled step, part by part, against the mesh
//!   (169 to about 3000 nodes), whole and as the mirror half, with fitted exponents.

use super::{default_output_dir, paper};
use crate::campaign::cost_model::{self, COST_MESHES};
use crate::campaign::drag_studies;
use crate::campaign::paper::PaperStudy;
use crate::campaign::swimmer_convergence::{self as conv, ConvergenceRow, MESH_LEVELS};
use crate::output::studies::{
    mesh_name, write_cost_model, write_drag_study, write_near_wall_study, write_swimmer_study,
};
use crate::scene::drag::{self, DragResult, NearWallMesh, NearWallResult, SphereMesh};
use crate::scene::swimmer::{
    ProtocolKind, SwimmerSpec, RECOMMENDED_RAMP_DT, RECOMMENDED_SCHEME,
    RECOMMENDED_STEPS_PER_PERIOD,
};
use crate::solver::coupled::TimeScheme;
use crate::stokes::BemOptions;
use crate::table1::TABLE1;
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
    /// `swimmer-dt` only: run just this time scheme (default all three).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    /// `swimmer-dt` only: the steps per period to run (comma-separated; default 8,16,32,64,128).
    #[arg(long, value_delimiter = ',')]
    pub steps: Option<Vec<usize>>,
    /// The paper's studies: runs at once (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// The paper's studies: skip the velocity error estimate (its four companion runs per
    /// point, about 2.8× the cost in all); the tables' velocity_error_mm_s column is then
    /// empty.
    #[arg(long)]
    pub no_error_estimate: bool,
}

/// A time scheme on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    BackwardEuler,
    Bdf2,
    Bdf3,
}

/// The studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StudyKind {
    /// Sphere drag convergence (about 1 min; `--quick` a few seconds).
    Drag,
    /// Sphere near a wall (about 3 min; `--quick` under a minute).
    NearWall,
    /// Swimming velocity against the time step (about 2 h on the default mesh, from its cost
    /// per step; `--quick`: 4, 8, 16 steps per period over six periods, a few minutes).
    SwimmerDt,
    /// Swimming velocity against the mesh (about 30 min, from the levels' cost per step;
    /// `--quick`: the three coarser levels over six periods).
    SwimmerMesh,
    /// Paper Fig. 7: z(t) of protocols A and B (Table 1, the full 3 s) and their sum.
    ZTraces,
    /// Paper Fig. 8: V against ω for three field intensities (three M_n), step-out marked.
    StepOut,
    /// Paper text's Fig. 9: V against the field intensity b for three frequencies (F_n).
    Field,
    /// Paper text's Fig. 10: V against L* = L_m/L from 0.05 to 1.
    MagneticLength,
    /// Paper Fig. 11: V against the middle piece's area, B varied and S varied.
    ArmSpacing,
    /// Cost of a coupled step against the mesh (169 to about 3000 nodes), part by part,
    /// whole and as the mirror half, with fitted exponents and the peak memory (about 10 min;
    /// `--quick`: the three smaller meshes, a few seconds).
    CostModel,
}

/// Runs the study, prints its tables and writes its files.
pub fn command_study(args: &StudyArgs) -> Result<()> {
    let name = match args.study {
        StudyKind::Drag => "study-drag",
        StudyKind::NearWall => "study-near-wall",
        StudyKind::SwimmerDt => "study-swimmer-dt",
        StudyKind::SwimmerMesh => "study-swimmer-mesh",
        StudyKind::ZTraces => "study-z-traces",
        StudyKind::StepOut => "study-step-out",
        StudyKind::Field => "study-field",
        StudyKind::MagneticLength => "study-magnetic-length",
        StudyKind::ArmSpacing => "study-arm-spacing",
        StudyKind::CostModel => "study-cost-model",
    };
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_output_dir(name, SystemTime::now()));
    let written = match args.study {
        StudyKind::Drag => study_drag(args.quick, &dir)?,
        StudyKind::NearWall => study_near_wall(args.quick, &dir)?,
        StudyKind::SwimmerDt => study_swimmer_dt(args, &dir)?,
        StudyKind::SwimmerMesh => study_swimmer_mesh(args.quick, &dir)?,
        StudyKind::ZTraces => paper::z_traces(args.quick, args.jobs, &dir)?,
        StudyKind::StepOut => paper::swept(PaperStudy::StepOut, args, &dir)?,
        StudyKind::Field => paper::swept(PaperStudy::Field, args, &dir)?,
        StudyKind::MagneticLength => paper::swept(PaperStudy::MagneticLength, args, &dir)?,
        StudyKind::ArmSpacing => paper::swept(PaperStudy::ArmSpacing, args, &dir)?,
        StudyKind::CostModel => study_cost_model(args.quick, &dir)?,
    };
    eprintln!("output: {}", dir.display());
    for p in written {
        eprintln!("  {}", p.display());
    }
    Ok(())
}

/// The whole body is solved up to this many nodes (beyond, a step of the whole takes
/// minutes; the mirror half carries the larger meshes).
const COST_WHOLE_MAX_NODES: usize = 1600;

fn study_cost_model(quick: bool, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let meshes = if quick {
        &COST_MESHES[..3]
    } else {
        &COST_MESHES[..]
    };
    let mut rows = Vec::new();
    for &mesh in meshes {
        for mirror in [true, false] {
            let nodes = cost_model::cost_spec(mesh, mirror, 1)
                .shell_body()?
                .mesh
                .nodes
                .len();
            // enough steps on the small meshes for the start's one-off costs to average out
            let steps = if nodes <= 700 { 10 } else { 3 };
            let spec = cost_model::cost_spec(mesh, mirror, steps);
            let body = spec.shell_body()?;
            let halves = crate::scene::swimmer::mirror_half_of(&spec, &body).is_some();
            if (mirror && !halves) || (!mirror && body.mesh.nodes.len() > COST_WHOLE_MAX_NODES) {
                continue;
            }
            eprintln!(
                "{} × {} cells, {} nodes, {}: {steps} steps",
                mesh.along,
                mesh.across,
                body.mesh.nodes.len(),
                if mirror { "mirror half" } else { "whole" }
            );
            let row = cost_model::measure(mesh, mirror, steps)?;
            eprintln!(
                "  {} nodes solved: a periodic step {:.3} s (H assembly {:.3}, H LU + solve {:.3}; per Newton iteration, of {}, solve {:.4} and structure {:.4}), peak {:.0} MB",
                row.solved_nodes,
                row.periodic_step_s,
                row.h_assembly_s,
                row.h_factor_s,
                row.newton_iterations,
                row.newton_per_iteration_s,
                row.structure_per_iteration_s,
                row.peak_memory_mb.unwrap_or(f64::NAN)
            );
            rows.push(row);
        }
    }
    let fits = cost_fits(&rows);
    println!("{}", cost_table(&rows, &fits));
    Ok(write_cost_model(dir, &rows, &fits)?)
}

/// Each part's power law in the solved nodes over the rows with at least 500 of them
/// (below, the fixed costs of a step still show).
fn cost_fits(rows: &[cost_model::CostRow]) -> Vec<(String, f64, f64)> {
    cost_model::COST_PARTS
        .iter()
        .filter_map(|(name, part)| {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.solved_nodes >= 500)
                .map(|r| (r.solved_nodes as f64, part(r)))
                .filter(|(_, t)| t.is_finite())
                .collect();
            cost_model::power_law(&pts).map(|(c, p)| (name.to_string(), c, p))
        })
        .collect()
}

/// The Markdown table of the cost model and its fitted exponents.
fn cost_table(rows: &[cost_model::CostRow], fits: &[(String, f64, f64)]) -> String {
    let mut s = String::from(
        "| cells (along × across) | nodes | solved | free DOFs | periodic step (s) | H assembly (s) | H LU + solve (s) | Newton solve per iteration (s) | structure per iteration (s) | process peak (MB) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} × {} | {} | {}{} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.0} |\n",
            r.mesh.along,
            r.mesh.across,
            r.nodes,
            r.solved_nodes,
            if r.mirror_half { " (half)" } else { "" },
            r.dofs,
            r.periodic_step_s,
            r.h_assembly_s,
            r.h_factor_s,
            r.newton_per_iteration_s,
            r.structure_per_iteration_s,
            r.peak_memory_mb.unwrap_or(f64::NAN)
        );
    }
    s += "\nFitted t = c Nᵖ over N ≥ 500 solved nodes:\n\n| part | c | p |\n|---|---|---|\n";
    for (part, c, p) in fits {
        s += &format!("| {part} | {c:.3e} | {p:.2} |\n");
    }
    s
}

fn study_drag(quick: bool, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let mut tables = Vec::new();
    for mesh in [
        SphereMesh::Icosphere,
        SphereMesh::CubeSphere,
        SphereMesh::Perturbed,
    ] {
        let mut levels = drag_studies::default_levels(mesh);
        if quick {
            levels.truncate(3);
        }
        eprintln!("sphere drag, {} mesh, levels {levels:?}", mesh_name(mesh));
        let rows =
            drag_studies::drag_convergence(mesh, &levels, BemOptions::default(), &mut |r| {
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
    let refinement = drag_studies::near_wall_refinement(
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
    let truncation = drag_studies::near_wall_truncation(
        1.54308,
        base,
        sides,
        BemOptions::default(),
        &mut progress,
    )?;
    eprintln!("near-singular rule off and on");
    // on the graded mesh and on uniform meshes like the paper's (cells larger than the gap)
    let uniform = NearWallMesh {
        sphere_ratio: 1.0,
        wall_ratio: 1.0,
        ..base
    };
    let mut quadrature = drag_studies::near_wall_quadrature(&heights[..2], uniform, &mut progress)?;
    quadrature.extend(drag_studies::near_wall_quadrature(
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
        "{name}:\n\n| h/a | sphere level/ratio | wall side/n/ratio | central wall cell (a) | near-singular depth | triangles | F* | GCB | error | assembly (s) | LU (s) | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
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

/// The base of the swimmer studies: Table 1, protocol A, the recommended time stepping;
/// `periods` shortens phase II.
fn swimmer_base(periods: Option<usize>) -> SwimmerSpec {
    let mut spec = SwimmerSpec::paper(ProtocolKind::A, 0.05, 16);
    spec.time.scheme = RECOMMENDED_SCHEME;
    spec.time.steps_per_period = RECOMMENDED_STEPS_PER_PERIOD;
    spec.time.ramp_dt = RECOMMENDED_RAMP_DT;
    if let Some(p) = periods {
        spec.cut_to_periods(p);
    }
    spec
}

/// A progress line per tenth of a run, and one per finished run.
fn swimmer_progress() -> impl FnMut(&SwimmerSpec, usize, f64, f64) {
    let mut count = 0usize;
    move |spec: &SwimmerSpec, planned: usize, t: f64, z: f64| {
        count += 1;
        if count.is_multiple_of((planned / 10).max(1)) {
            eprintln!(
                "    {:>3} steps/period: t = {t:.4} s, z = {z:.4} mm ({count}/{planned} steps)",
                spec.time.steps_per_period
            );
        }
        if count >= planned {
            count = 0;
        }
    }
}

fn print_row(r: &ConvergenceRow) {
    eprintln!(
        "  {} steps/period, {} triangles: V = {:.5} mm/s, {} steps, {} Newton iterations, {:.1} s",
        r.steps_per_period,
        r.elements,
        r.velocity_mm_per_s,
        r.steps,
        r.newton_iterations,
        r.wall_time_s
    );
}

fn study_swimmer_dt(args: &StudyArgs, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let (mut base, default_levels): (_, &[usize]) = if args.quick {
        (swimmer_base(Some(6)), &[8, 16, 32])
    } else {
        (swimmer_base(None), &[8, 16, 32, 64, 128])
    };
    let levels = args.steps.as_deref().unwrap_or(default_levels);
    if levels.contains(&0) {
        anyhow::bail!("'--steps' must be integers ≥ 1 (steps per field period)");
    }
    let schemes = match args.scheme {
        None => vec![
            TimeScheme::BackwardEuler,
            TimeScheme::Bdf2,
            TimeScheme::Bdf3,
        ],
        Some(SchemeArg::BackwardEuler) => vec![TimeScheme::BackwardEuler],
        Some(SchemeArg::Bdf2) => vec![TimeScheme::Bdf2],
        Some(SchemeArg::Bdf3) => vec![TimeScheme::Bdf3],
    };
    let mut rows = Vec::new();
    for scheme in schemes {
        base.time.scheme = scheme;
        eprintln!("swimmer, protocol A, {scheme:?}: steps per period {levels:?}");
        let r = conv::dt_convergence(&base, levels, &mut swimmer_progress(), &mut print_row)?;
        println!("{}", swimmer_table(&format!("time step, {scheme:?}"), &r));
        rows.extend(r);
    }
    Ok(write_swimmer_study(
        dir,
        "dt",
        &rows,
        "phase II time step Δt (ms)",
        &|r| 1e3 * TABLE1.period / r.steps_per_period as f64,
    )?)
}

fn study_swimmer_mesh(quick: bool, dir: &std::path::Path) -> Result<Vec<PathBuf>> {
    let (base, levels) = if quick {
        (swimmer_base(Some(6)), &MESH_LEVELS[..3])
    } else {
        (swimmer_base(Some(10)), &MESH_LEVELS[..])
    };
    eprintln!("swimmer, protocol A: mesh levels {levels:?}");
    let rows = conv::mesh_convergence(&base, levels, &mut swimmer_progress(), &mut print_row)?;
    println!("{}", swimmer_table("mesh", &rows));
    Ok(write_swimmer_study(
        dir,
        "mesh",
        &rows,
        "triangles",
        &|r| r.elements as f64,
    )?)
}

/// The Markdown table of a swimmer study.
pub fn swimmer_table(name: &str, rows: &[ConvergenceRow]) -> String {
    let mut s = format!(
        "{name}:\n\n| scheme | steps/period | Δt (ms) | arm cells | triangles | DOFs | V (mm/s) | change | steps | Newton its | cuts | wall (s) | s/step |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        s += &format!(
            "| {:?} | {} | {:.4} | {} × {} | {} | {} | {:.5} | {} | {} | {} | {} | {:.1} | {:.3} |\n",
            r.scheme,
            r.steps_per_period,
            1e3 * TABLE1.period / r.steps_per_period as f64,
            r.arm_divisions_length,
            r.arm_divisions_width,
            r.elements,
            r.dofs,
            r.velocity_mm_per_s,
            r.change
                .map_or("-".into(), |c| format!("{:.2}%", 100.0 * c)),
            r.steps,
            r.newton_iterations,
            r.step_cuts,
            r.wall_time_s,
            r.wall_time_s / r.steps.max(1) as f64
        );
    }
    s
}
