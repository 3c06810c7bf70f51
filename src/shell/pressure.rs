//! Surface loads of a shell: pressure normal to the deformed surface (a follower load) and,
//! through [`LoadCase`], loads fixed in space (dead pressure, body forces).
//!
//! A uniform pressure p on a linear triangle does the work `−p ∫ n·δu dA`; with the linear
//! interpolation of the translations (the bubble vanishes on the mid-surface's corners and
//! carries no translation) each corner takes a third of the area vector: `f_k = −p N / 6`,
//! `N = (x1 − x0) × (x2 − x0)` on the current corners. A positive pressure pushes against
//! the normal, so on a closed surface with outward normals it compresses.
//!
//! The follower pressure's load depends on the translations through N; its tangent
//! `∂f_k/∂x_j = −(p/6) ∂N/∂x_j`, with `∂N/∂x0 = [b]× − [a]×`, `∂N/∂x1 = −[b]×`,
//! `∂N/∂x2 = [a]×` (a = x1 − x0, b = x2 − x0, `[v]×` the cross-product matrix), is not
//! symmetric element by element.

use super::element::{EMat, EVec, ElementKin};
use super::loads::{LoadCase, NodalLoad};
use super::model::{ElementLoad, LoadLevel, ShellModel};
use nalgebra::{Matrix3, Vector3};

/// A uniform pressure (N/mm²) that follows the deformed surface, scaled by the load factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerPressure {
    /// Pressure at load factor 1 (N/mm²); positive against the triangle's normal.
    pub pressure: f64,
}

impl ElementLoad for FollowerPressure {
    fn force(
        &self,
        kin: &ElementKin,
        q: &EVec,
        level: &LoadLevel,
        want_tangent: bool,
    ) -> (EVec, EMat) {
        follower_force(self.pressure * level.factor, kin, q, want_tangent)
    }

    fn acts_at(&self, level: &LoadLevel) -> bool {
        level.factor != 0.0
    }

    fn symmetric_tangent(&self) -> bool {
        false
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// The corner forces of pressure `p` on the current triangle (corners at the last director
/// update plus the pending translations) and their derivative in the translations.
fn follower_force(p: f64, kin: &ElementKin, q: &EVec, want_tangent: bool) -> (EVec, EMat) {
    let x: [Vector3<f64>; 3] =
        std::array::from_fn(|k| kin.x[k] + Vector3::new(q[5 * k], q[5 * k + 1], q[5 * k + 2]));
    let (a, b) = (x[1] - x[0], x[2] - x[0]);
    let corner = -p / 6.0 * a.cross(&b);
    let mut f = EVec::zeros();
    for k in 0..3 {
        f.fixed_rows_mut::<3>(5 * k).copy_from(&corner);
    }
    let mut k_mat = EMat::zeros();
    if want_tangent {
        let (ax, bx) = (a.cross_matrix(), b.cross_matrix());
        let dn: [Matrix3<f64>; 3] = [bx - ax, -bx, ax];
        for row in 0..3 {
            for (col, d) in dn.iter().enumerate() {
                k_mat
                    .fixed_view_mut::<3, 3>(5 * row, 5 * col)
                    .copy_from(&(d * (-p / 6.0)));
            }
        }
    }
    (f, k_mat)
}

impl LoadCase {
    /// A force (N) and a moment (N·mm) at node `n`, the moment on its first director slot.
    pub fn add_nodal(
        &mut self,
        model: &ShellModel,
        n: usize,
        force: Vector3<f64>,
        moment: Vector3<f64>,
    ) {
        self.nodal.push(NodalLoad {
            node: n,
            slot: model.node_slots[n][0],
            force,
            moment,
        });
    }

    /// A dead load on the triangles `elements`: each corner takes a third of
    /// `per_element(e)` (N), the load of triangle `e` on its reference geometry.
    pub fn add_element_forces(
        &mut self,
        model: &ShellModel,
        elements: &[usize],
        per_element: impl Fn(usize) -> Vector3<f64>,
    ) {
        for &e in elements {
            let third = per_element(e) / 3.0;
            for n in model.mesh.triangles[e] {
                self.add_nodal(model, n, third, Vector3::zeros());
            }
        }
    }

    /// A dead pressure p (N/mm²) on `elements`, normal to their reference surface
    /// (positive against the normal).
    pub fn add_dead_pressure(&mut self, model: &ShellModel, elements: &[usize], p: f64) {
        self.add_element_forces(model, elements, |e| {
            -0.5 * p * model.mesh.triangle_area_vector(e)
        });
    }

    /// A body force per unit volume (N/mm³) on `elements`, over their reference volume
    /// (area × thickness): gravity is ρ g.
    pub fn add_body_force(
        &mut self,
        model: &ShellModel,
        elements: &[usize],
        per_volume: Vector3<f64>,
    ) {
        self.add_element_forces(model, elements, |e| {
            per_volume * model.mesh.triangle_area(e) * model.element_properties(e).thickness
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shell::Triad;

    fn kin(x: [Vector3<f64>; 3]) -> ElementKin {
        ElementKin {
            x,
            triads: [Triad::from_director(Vector3::z()); 4],
            thickness: 0.1,
            chart: Default::default(),
        }
    }

    /// The corner forces sum to −p A n (the pressure's resultant on a flat triangle).
    #[test]
    fn corner_forces_sum_to_the_resultant() {
        let k = kin([
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
        ]);
        let (f, _) = follower_force(0.5, &k, &EVec::zeros(), false);
        let total: Vector3<f64> = (0..3).map(|c| f.fixed_rows::<3>(5 * c).into_owned()).sum();
        // area 3 mm², normal +z: −p A e_z
        assert!(
            (total - Vector3::new(0.0, 0.0, -1.5)).norm() < 1e-14,
            "{total}"
        );
    }

    /// The tangent is the derivative of the force (central differences).
    #[test]
    fn tangent_is_the_derivative_of_the_force() {
        let k = kin([
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(2.0, 0.4, -0.1),
            Vector3::new(-0.3, 3.0, 0.5),
        ]);
        let mut q = EVec::zeros();
        q[1] = 0.05;
        q[7] = -0.02;
        let (_, tangent) = follower_force(0.7, &k, &q, true);
        let h = 1e-6;
        for col in (0..15).filter(|c| c % 5 < 3) {
            let (mut qp, mut qm) = (q, q);
            qp[col] += h;
            qm[col] -= h;
            let diff = (follower_force(0.7, &k, &qp, false).0
                - follower_force(0.7, &k, &qm, false).0)
                / (2.0 * h);
            for row in 0..17 {
                assert!(
                    (diff[row] - tangent[(row, col)]).abs() < 1e-8,
                    "({row}, {col}): {} vs {}",
                    diff[row],
                    tangent[(row, col)]
                );
            }
        }
    }

    /// A dead pressure and a body force on a flat 3 × 2 plate (area 6 mm², thickness 0.1 mm)
    /// add up to their resultants −p A n and f A t.
    #[test]
    fn dead_loads_sum_to_their_resultants() {
        use crate::mesh::{Diagonal, Mesh};
        use crate::shell::Material;
        let mesh = Mesh::rectangle(0.0, 0.0, 3.0, 2.0, 3, 2, Diagonal::Alternate);
        let model = ShellModel::new(mesh, Material::new(1000.0, 0.3), 0.1, &[]).unwrap();
        let all: Vec<usize> = (0..model.element_count()).collect();
        let total = |loads: &LoadCase| loads.nodal.iter().map(|l| l.force).sum::<Vector3<f64>>();
        let mut pressure = LoadCase::default();
        pressure.add_dead_pressure(&model, &all, 2.0);
        assert!((total(&pressure) - Vector3::new(0.0, 0.0, -12.0)).norm() < 1e-12);
        let mut body = LoadCase::default();
        body.add_body_force(&model, &all, Vector3::new(0.0, -5.0, 0.0));
        assert!((total(&body) - Vector3::new(0.0, -3.0, 0.0)).norm() < 1e-12);
    }
}
