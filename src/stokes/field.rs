//! The flow field off the surface, `u(x) = −∫ G t dA` (Eq. 25).

use super::assembly::Surface;
use super::kernel;
use super::quadrature::Quadrature;
use super::scene::{ResistanceScene, ResistanceSolution};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Fluid velocity (mm/s) at each of `points` (mm) from the solved tractions, parallel over
/// points. Points near a surface use the near-singular rule and points on it (at a node or
/// inside a triangle) the singular one, so the result tends to the surface velocity as a
/// point approaches a surface. Inside a closed body the single layer gives the body's own
/// rigid velocity (the interior problem has the same boundary data).
pub fn velocity(
    scene: &ResistanceScene,
    solution: &ResistanceSolution,
    points: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let surface = Surface::new(scene.bodies.iter().map(|b| &b.mesh));
    let tractions: Vec<Vector3<f64>> = solution.tractions.iter().flatten().copied().collect();
    let quad = Quadrature::new(scene.options);
    let scale = -kernel::scale(scene.viscosity);
    points
        .par_iter()
        .map(|x| velocity_at(&surface, &tractions, &quad, x) * scale)
        .collect()
}

/// `Σ_e ∫_e S(x − y) t(y) dA` with t interpolated linearly from the nodal tractions.
fn velocity_at(
    surface: &Surface,
    tractions: &[Vector3<f64>],
    quad: &Quadrature,
    x: &Vector3<f64>,
) -> Vector3<f64> {
    let mut u = Vector3::zeros();
    for (e, t) in surface.elements.iter().zip(&surface.geometry) {
        let [a, b, c] = e.map(|k| tractions[k]);
        quad.integrate_at(x, t, &mut |y, w, l| {
            let f = a * l[0] + b * l[1] + c * l[2];
            u += kernel::stokeslet_apply(&(x - y), &f) * w;
        });
    }
    u
}

/// Points of a planar grid: `origin + i/(n1−1)·e1 + j/(n2−1)·e2` for i < n1, j < n2, listed
/// with i fastest (row j = 0 first). `n1`, `n2` ≥ 2.
pub fn plane_grid(
    origin: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    n1: usize,
    n2: usize,
) -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(n1 * n2);
    for j in 0..n2 {
        for i in 0..n1 {
            let s = i as f64 / (n1.max(2) - 1) as f64;
            let t = j as f64 / (n2.max(2) - 1) as f64;
            out.push(origin + e1 * s + e2 * t);
        }
    }
    out
}
