//! The flow field off the surface, `u(x) = −∫ G t dA` (Eq. 25).

use super::assembly::Surface;
use super::kernel;
use super::quadrature::Quadrature;
use super::scene::{ResistanceScene, ResistanceSolution};
use super::BemOptions;
use crate::mesh::Mesh;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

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
    let tractions: Vec<Vector3<f64>> = solution.tractions.iter().flatten().copied().collect();
    flow_of_tractions(
        scene.bodies.iter().map(|b| &b.mesh),
        &tractions,
        scene.viscosity,
        scene.options,
        points,
    )
}

/// Eq. 25's `u(x) = −∫ G t dA` at each of `points` (mm) for nodal tractions `tractions`
/// (N/mm², the meshes' nodes in order) on `meshes`, with the quadrature of [`velocity`]:
/// the flow of tractions that were not solved by a resistance scene (a swimmer's step).
pub fn flow_of_tractions<'a>(
    meshes: impl IntoIterator<Item = &'a Mesh>,
    tractions: &[Vector3<f64>],
    viscosity: f64,
    options: BemOptions,
    points: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let surface = Surface::new(meshes);
    let quad = Quadrature::new(options);
    let scale = -kernel::scale(viscosity);
    points
        .par_iter()
        .map(|x| velocity_at(&surface, tractions, &quad, x) * scale)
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

/// Which coordinate plane the flow-field slice lies in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldPlane {
    Xy,
    Xz,
    Yz,
}

impl FieldPlane {
    /// The two in-plane coordinate indices (0 = x, 1 = y, 2 = z), horizontal axis first.
    pub fn axes(self) -> [usize; 2] {
        match self {
            FieldPlane::Xy => [0, 1],
            FieldPlane::Xz => [0, 2],
            FieldPlane::Yz => [1, 2],
        }
    }

    /// The coordinate index normal to the plane.
    pub fn normal_axis(self) -> usize {
        match self {
            FieldPlane::Xy => 2,
            FieldPlane::Xz => 1,
            FieldPlane::Yz => 0,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            FieldPlane::Xy => "xy",
            FieldPlane::Xz => "xz",
            FieldPlane::Yz => "yz",
        }
    }
}

/// A resolved flow-field slice: a square of `points` × `points` grid points, side
/// 2·`half_width`, centred at `center` in a coordinate plane.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FieldSlice {
    pub plane: FieldPlane,
    /// mm.
    pub center: [f64; 3],
    /// mm.
    pub half_width: f64,
    pub points: usize,
}

impl FieldSlice {
    /// The grid points, listed with the horizontal axis fastest, starting at the low corner.
    pub fn grid(&self) -> Vec<Vector3<f64>> {
        let [a, b] = self.plane.axes();
        let (mut e1, mut e2) = (Vector3::zeros(), Vector3::zeros());
        e1[a] = 2.0 * self.half_width;
        e2[b] = 2.0 * self.half_width;
        let origin = Vector3::from(self.center) - (e1 + e2) * 0.5;
        plane_grid(origin, e1, e2, self.points, self.points)
    }

    /// The range (mm) of in-plane axis `k` (0 horizontal, 1 vertical).
    pub fn range(&self, k: usize) -> (f64, f64) {
        let c = self.center[self.plane.axes()[k]];
        (c - self.half_width, c + self.half_width)
    }
}

/// The flow field on the slice.
#[derive(Clone, Debug)]
pub struct FieldValues {
    pub slice: FieldSlice,
    /// The grid points (mm), horizontal axis fastest ([`FieldSlice::grid`]).
    pub points: Vec<Vector3<f64>>,
    /// Fluid velocity (mm/s) at each point; NaN inside a closed body (not evaluated).
    pub velocity: Vec<Vector3<f64>>,
}

impl FieldValues {
    /// Points inside closed bodies (their velocity is NaN).
    pub fn masked(&self) -> usize {
        self.velocity.iter().filter(|v| v.x.is_nan()).count()
    }

    /// The largest speed |u| (mm/s) over the evaluated points; 0 when none.
    pub fn max_speed(&self) -> f64 {
        self.velocity
            .iter()
            .map(|v| v.norm())
            .filter(|s| s.is_finite())
            .fold(0.0, f64::max)
    }
}

/// Evaluates the flow on `slice`, skipping (NaN) the points inside closed bodies.
pub fn evaluate_field(
    scene: &ResistanceScene,
    solution: &ResistanceSolution,
    slice: &FieldSlice,
) -> FieldValues {
    let points = slice.grid();
    let closed: Vec<Solid> = scene
        .bodies
        .iter()
        .filter(|b| b.mesh.is_closed())
        .map(|b| Solid::new(&b.mesh))
        .collect();
    let inside: Vec<bool> = points
        .iter()
        .map(|p| closed.iter().any(|s| s.contains(p)))
        .collect();
    let outside: Vec<Vector3<f64>> = points
        .iter()
        .zip(&inside)
        .filter(|(_, &i)| !i)
        .map(|(p, _)| *p)
        .collect();
    let mut computed = velocity(scene, solution, &outside).into_iter();
    let nan = Vector3::repeat(f64::NAN);
    let velocity = inside
        .iter()
        .map(|&i| {
            if i {
                nan
            } else {
                computed.next().unwrap_or(nan)
            }
        })
        .collect();
    FieldValues {
        slice: slice.clone(),
        points,
        velocity,
    }
}

/// A closed triangle surface for point-in-solid tests: its bounding box and triangles.
struct Solid<'a> {
    mesh: &'a crate::mesh::Mesh,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl<'a> Solid<'a> {
    fn new(mesh: &'a crate::mesh::Mesh) -> Solid<'a> {
        let lo = mesh
            .nodes
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
        let hi = mesh
            .nodes
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
        Solid { mesh, lo, hi }
    }

    /// Inside when the winding number (total solid angle / 4π, Van Oosterom & Strackee 1983)
    /// is ±1; points on the surface give ±½ and count as outside.
    fn contains(&self, p: &Vector3<f64>) -> bool {
        if (0..3).any(|k| p[k] < self.lo[k] || p[k] > self.hi[k]) {
            return false;
        }
        let nodes = &self.mesh.nodes;
        let omega: f64 = self
            .mesh
            .triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (nodes[t[0]] - p, nodes[t[1]] - p, nodes[t[2]] - p);
                let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
                let num = a.dot(&b.cross(&c));
                let den = la * lb * lc + a.dot(&b) * lc + a.dot(&c) * lb + b.dot(&c) * la;
                2.0 * num.atan2(den)
            })
            .sum();
        (omega / (4.0 * PI)).abs() > 0.75
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    #[test]
    fn points_inside_closed_surfaces_are_found() {
        let mesh = Mesh::icosphere(Vector3::new(1.0, 0.0, 0.0), 0.5, 2);
        let solid = Solid::new(&mesh);
        assert!(solid.contains(&Vector3::new(1.0, 0.0, 0.0)));
        assert!(solid.contains(&Vector3::new(1.4, 0.1, 0.0)));
        assert!(!solid.contains(&Vector3::new(1.6, 0.0, 0.0)));
        assert!(!solid.contains(&Vector3::new(1.3, 0.3, 0.3)));
        let mut inward = mesh.clone();
        inward.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!(Solid::new(&inward).contains(&Vector3::new(1.2, 0.0, 0.1)));
    }
}
