//! Cantilever plate benchmarks (Sze, Liu & Lo 2004 §3.1 and §3.2; paper appendix Figs. 12–15).
//!
//! A strip `length × width × thickness`, clamped at x = 0, loaded on its free edge x = length
//! by a total transverse shear force (+z) or a total moment about +y (rolls the strip up).

use crate::mesh::Diagonal;
use crate::solver::{NewtonOptions, SolveError, StepReport};

/// Which end load the cantilever carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndLoad {
    /// Total force `magnitude` (N) in +z, distributed uniformly along the free edge.
    Shear,
    /// Total moment `magnitude` (N·mm) about −y... see `run` for the sign: it rolls the strip
    /// towards +z, distributed uniformly along the free edge as a consistent edge couple.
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

pub fn run(
    spec: &CantileverSpec,
    progress: &mut dyn FnMut(&StepReport),
) -> Result<CantileverRun, SolveError> {
    let _ = (spec, progress);
    Err(SolveError::Setup("cantilever solver not wired yet".into()))
}
