//! Cantilever plate benchmarks (Sze, Liu & Lo 2004 §3.1 and §3.2; paper appendix Figs. 12–15).
//!
//! A strip `length × width × thickness`, clamped at x = 0, loaded on its free edge x = length
//! by a total transverse shear force (+z) or a total moment about +y (rolls the strip up).

use crate::mesh::{Diagonal, Mesh};
use crate::shell::element::ThicknessStrain;
use crate::shell::loads::{clamp_dofs, LoadCase};
use crate::shell::{Material, ShellModel};
use crate::solver::{solve_static, NewtonOptions, SolveError, StepReport};
use nalgebra::Vector3;

/// Which end load the cantilever carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndLoad {
    /// Total force `magnitude` (N) in +z, distributed uniformly along the free edge.
    Shear,
    /// Total moment `magnitude` (N·mm) about −y, which rolls the strip up towards +z,
    /// distributed uniformly along the free edge as a consistent edge couple.
    Moment,
}

/// Everything a cantilever run needs (lengths in mm, forces in N, moduli in N/mm²).
#[derive(Clone, Debug)]
pub struct CantileverSpec {
    pub length: f64,
    pub width: f64,
    pub thickness: f64,
    /// Divisions along the length and across the width (2·nx·ny triangles).
    pub nx: usize,
    pub ny: usize,
    pub diagonal: Diagonal,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub load: EndLoad,
    /// Total end force (N) or total end moment (N·mm) at load factor 1.
    pub magnitude: f64,
    /// Number of equal load steps to load factor 1.
    pub steps: usize,
    pub newton: NewtonOptions,
    /// Through-thickness strain model of the elements (default first order).
    pub thickness_strain: ThicknessStrain,
}

/// The result of a cantilever run: one entry per converged requested load step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CantileverRun {
    pub load_factors: Vec<f64>,
    /// Tip displacement `[ux, uy, uz]` (mm): mean over the loaded edge's nodes.
    pub tip: Vec<[f64; 3]>,
    /// Newton iterations of each requested step (sum over its sub-steps when it was cut).
    pub newton_iterations: Vec<usize>,
    /// Relative residual norm after each Newton iteration, per requested step.
    pub residual_history: Vec<Vec<f64>>,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub stats: crate::solver::static_::RunStats,
}

/// The strip's mesh: `nx × ny` cells of `length × width` from the origin.
pub fn strip_mesh(spec: &CantileverSpec) -> Mesh {
    Mesh::rectangle(
        0.0,
        0.0,
        spec.length,
        spec.width,
        spec.nx,
        spec.ny,
        spec.diagonal,
    )
}

/// Builds the clamped strip and its end load (load factor 1).
pub fn build(spec: &CantileverSpec) -> Result<(ShellModel, LoadCase, Vec<usize>), SolveError> {
    build_on(spec, strip_mesh(spec))
}

/// The strip of `spec` on `mesh` (its `left` nodes clamped, its `right` edge loaded), and
/// the tip nodes; `spec`'s mesh divisions are not used.
pub fn build_on(
    spec: &CantileverSpec,
    mesh: Mesh,
) -> Result<(ShellModel, LoadCase, Vec<usize>), SolveError> {
    let setup = |e: &dyn std::fmt::Display| SolveError::Setup(e.to_string());
    let mut model = ShellModel::new(
        mesh,
        Material::new(spec.youngs_modulus, spec.poisson_ratio),
        spec.thickness,
        &[],
    )
    .map_err(|e| setup(&e))?;
    model.set_thickness_strain(spec.thickness_strain);
    let clamped = clamp_dofs(&model, model.mesh.node_set("left").map_err(|e| setup(&e))?);
    model.set_fixed(&clamped).map_err(|e| setup(&e))?;
    let edges = model
        .mesh
        .edge_set("right")
        .map_err(|e| setup(&e))?
        .to_vec();
    let tip = model
        .mesh
        .node_set("right")
        .map_err(|e| setup(&e))?
        .to_vec();
    let mut loads = LoadCase::default();
    let per_length = spec.magnitude / spec.width;
    match spec.load {
        EndLoad::Shear => loads.add_edge_force(&model, &edges, Vector3::new(0.0, 0.0, per_length)),
        // a couple about −y rolls the strip up towards +z (Eqs. 46–47 with u_z ≥ 0)
        EndLoad::Moment => {
            loads.add_edge_moment(&model, &edges, Vector3::new(0.0, -per_length, 0.0))
        }
    }
    .map_err(|e| setup(&e))?;
    Ok((model, loads, tip))
}

/// Runs the cantilever from load factor 0 to 1, reporting each converged step.
pub fn run(
    spec: &CantileverSpec,
    progress: &mut dyn FnMut(&StepReport),
) -> Result<CantileverRun, SolveError> {
    let (mut model, loads, tip_nodes) = build(spec)?;
    let mut load_factors = Vec::new();
    let mut tip = Vec::new();
    let solved = solve_static(
        &mut model,
        &loads,
        spec.steps,
        &spec.newton,
        &mut |report, m| {
            load_factors.push(report.load_factor);
            let u = m.mean_displacement(&tip_nodes);
            tip.push([u.x, u.y, u.z]);
            progress(report);
        },
    )?;
    Ok(CantileverRun {
        load_factors,
        tip,
        newton_iterations: solved.reports.iter().map(|r| r.iterations).collect(),
        residual_history: solved.residual_history,
        elements: model.element_count(),
        nodes: model.node_count(),
        dofs: model.free_dofs(),
        stats: solved.stats,
    })
}
