//! The resistance convergence studies behind `magswim study drag|near-wall` (paper Fig. 17,
//! `reference-data.md` §4): the sphere's drag over mesh levels, and the sphere near a wall
//! over wall refinement, wall size and the near-singular rule, each a list of runs through
//! the campaign runner ([`run_rows`]).

use super::runner::{run_rows, RowJob};
use crate::scene::drag::{
    sphere_drag, sphere_near_wall, DragResult, NearWallMesh, NearWallResult, SphereMesh,
};
use crate::stokes::{BemOptions, StokesError};

type NearWallJob<'a> = RowJob<'a, NearWallResult, StokesError>;

/// The drag convergence table of one mesh family over `levels` (paper Fig. 17).
pub fn drag_convergence(
    mesh: SphereMesh,
    levels: &[usize],
    options: BemOptions,
    progress: &mut (dyn FnMut(&DragResult) + Send),
) -> Result<Vec<DragResult>, StokesError> {
    let jobs: Vec<RowJob<'_, DragResult, StokesError>> = levels
        .iter()
        .map(|&level| Box::new(move || sphere_drag(mesh, level, options)) as RowJob<'_, _, _>)
        .collect();
    run_rows(jobs, progress)
}

/// The levels of the drag tables: about 80 to 5,000 triangles in each family
/// (icosphere 80–5120, cube-sphere 192–4800 with n = 4…20, perturbed as the icosphere).
pub fn default_levels(mesh: SphereMesh) -> Vec<usize> {
    match mesh {
        SphereMesh::Icosphere | SphereMesh::Perturbed => vec![1, 2, 3, 4],
        SphereMesh::CubeSphere => vec![4, 7, 10, 14, 20],
    }
}

/// One near-wall solve at `h_over_a` on `mesh` with `options`.
fn near_wall(h_over_a: f64, mesh: NearWallMesh, options: BemOptions) -> NearWallJob<'static> {
    Box::new(move || sphere_near_wall(h_over_a, mesh, options))
}

/// Wall refinement under the sphere at fixed wall size and sphere mesh: the central wall cell
/// `ratio × side/n` for each ratio (1 = uniform).
pub fn near_wall_refinement(
    h_over_a: f64,
    base: NearWallMesh,
    ratios: &[f64],
    options: BemOptions,
    progress: &mut (dyn FnMut(&NearWallResult) + Send),
) -> Result<Vec<NearWallResult>, StokesError> {
    let jobs = ratios
        .iter()
        .map(|&ratio| {
            let mesh = NearWallMesh {
                wall_ratio: ratio,
                ..base
            };
            near_wall(h_over_a, mesh, options)
        })
        .collect();
    run_rows(jobs, progress)
}

/// Wall truncation: wall sides (in radii) at a fixed central cell size, `base`'s
/// `wall_ratio · wall_side / wall_n`, and fixed division count.
pub fn near_wall_truncation(
    h_over_a: f64,
    base: NearWallMesh,
    sides: &[f64],
    options: BemOptions,
    progress: &mut (dyn FnMut(&NearWallResult) + Send),
) -> Result<Vec<NearWallResult>, StokesError> {
    let centre_cell = base.wall_ratio * base.wall_side / base.wall_n as f64;
    let jobs = sides
        .iter()
        .map(|&side| {
            let ratio = (centre_cell * base.wall_n as f64 / side).min(1.0);
            let mesh = NearWallMesh {
                wall_side: side,
                wall_ratio: ratio,
                ..base
            };
            near_wall(h_over_a, mesh, options)
        })
        .collect();
    run_rows(jobs, progress)
}

/// The near-singular rule's worth: the same solve with subdivision off (`max_depth = 0`,
/// the paper's scheme: 7-point rule for every pair that is not singular) and on.
pub fn near_wall_quadrature(
    heights: &[f64],
    mesh: NearWallMesh,
    progress: &mut (dyn FnMut(&NearWallResult) + Send),
) -> Result<Vec<NearWallResult>, StokesError> {
    let jobs = heights
        .iter()
        .flat_map(|&h| {
            [0, BemOptions::default().max_depth].map(|max_depth| {
                let options = BemOptions {
                    max_depth,
                    ..BemOptions::default()
                };
                near_wall(h, mesh, options)
            })
        })
        .collect();
    run_rows(jobs, progress)
}
