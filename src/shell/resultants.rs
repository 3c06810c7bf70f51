//! Stress resultants of a deformed shell, per triangle, for the VTK output: membrane forces
//! N = t C E and bending moments M = (t³/12) C κ (St Venant–Kirchhoff, plane stress, Eq. 11),
//! from the triangle's mid-surface strain and curvature change.
//!
//! On a linear triangle with corner positions and directors interpolated linearly, the
//! covariant membrane strain `E_ij = ½ (g_i·g_j − G_i·G_j)` and curvature change
//! `κ_ij = ½ (g_i·d_,j + g_j·d_,i) − (same in the reference)` are constant (`g_i = x_i − x_0`,
//! `d_,i = d_i − d_0`, capitals for the reference). They are turned into the triangle's local
//! Cartesian frame (e3 its reference normal, e1 the global x axis projected onto its plane,
//! [`resultant_axis`]) by
//! `E = J⁻ᵀ E_cov J⁻¹`, `J_ai = e_a·G_i`. These are post-processing values, not the MITC3+
//! tied strains the element is integrated with: good for a picture of where the shell carries
//! load, not for a convergence study of stresses.
//!
//! N and M are the conjugates of `E` and `κ` (referred to the undeformed shell), so the force
//! across a section of a line curved by κ is `N11 + κ M11`: the virtual work of a translation
//! is `N δE + M δκ` with `δE = g·δx′` and `δκ = δx′·d′`, and `d′ = κ g` on a curve. A strip
//! rolled up by an end couple has `N11 = −κ M11` and no force (tests/shell_scene.rs).

use super::model::ShellModel;
use nalgebra::{Matrix2, Vector3};

/// Per triangle: `[N11, N22, N12]` (N/mm) and `[M11, M22, M12]` (N·mm/mm).
pub fn resultants(model: &ShellModel) -> Vec<[f64; 6]> {
    (0..model.element_count())
        .map(|e| element_resultants(model, e))
        .collect()
}

fn element_resultants(model: &ShellModel, e: usize) -> [f64; 6] {
    let t = model.mesh.triangles[e];
    let slots = model.elem_slots[e];
    let big_x: [Vector3<f64>; 3] = t.map(|k| model.reference[k]);
    let x: [Vector3<f64>; 3] = t.map(|k| model.reference[k] + model.displacement(k));
    let big_d: [Vector3<f64>; 3] = slots.map(|s| model.reference_director(s));
    let d: [Vector3<f64>; 3] = slots.map(|s| model.slots[s].triad.vn);
    let basis = |p: &[Vector3<f64>; 3]| [p[1] - p[0], p[2] - p[0]];
    let (big_g, g) = (basis(&big_x), basis(&x));
    let (big_dd, dd) = (basis(&big_d), basis(&d));
    let cov = |a: &[Vector3<f64>; 2], b: &[Vector3<f64>; 2]| {
        Matrix2::from_fn(|i, j| 0.5 * (a[i].dot(&b[j]) + a[j].dot(&b[i])))
    };
    let strain = (cov(&g, &g) - cov(&big_g, &big_g)) * 0.5;
    let curvature = cov(&g, &dd) - cov(&big_g, &big_dd);
    let e3 = big_g[0].cross(&big_g[1]).normalize();
    let e1 = resultant_axis(&e3);
    let e2 = e3.cross(&e1);
    let j = Matrix2::new(
        e1.dot(&big_g[0]),
        e1.dot(&big_g[1]),
        e2.dot(&big_g[0]),
        e2.dot(&big_g[1]),
    );
    let Some(j_inv) = j.try_inverse() else {
        return [0.0; 6];
    };
    let local = |m: Matrix2<f64>| j_inv.transpose() * m * j_inv;
    let props = model.element_properties(e);
    let c = props.material.local_matrix();
    let apply = |m: Matrix2<f64>, scale: f64| {
        // Voigt [ε11, ε22, γ12] with γ12 = 2 ε12 into the in-plane block of C
        let v = nalgebra::Vector3::new(m[(0, 0)], m[(1, 1)], 2.0 * m[(0, 1)]);
        let s = c.fixed_view::<3, 3>(0, 0) * v * scale;
        [s[0], s[1], s[2]]
    };
    let th = props.thickness;
    let n = apply(local(strain), th);
    let m = apply(local(curvature), th.powi(3) / 12.0);
    [n[0], n[1], n[2], m[0], m[1], m[2]]
}

/// The resultants' first axis on a triangle of unit normal `n`: the global x axis projected
/// onto the triangle's plane, so that neighbouring triangles share a frame (a triangle's own
/// edges would turn it from one to the next); the y axis where the plane is nearly normal to x.
fn resultant_axis(n: &Vector3<f64>) -> Vector3<f64> {
    let axis = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (axis - n * n.dot(&axis)).normalize()
}

#[cfg(test)]
mod tests {
    use crate::mesh::{Diagonal, Mesh};
    use crate::shell::{Material, ShellModel};

    /// A plate stretched uniformly by ε along x carries N11 = E t ε/(1 − ν²) and, held in y,
    /// N22 = ν N11; no moments.
    #[test]
    fn a_uniform_stretch_gives_the_plane_stress_membrane_force() {
        let mesh = Mesh::rectangle(0.0, 0.0, 2.0, 1.0, 2, 2, Diagonal::Alternate);
        let mut model = ShellModel::new(mesh, Material::new(1000.0, 0.25), 0.1, &[]).unwrap();
        let eps = 1e-4;
        for n in 0..model.node_count() {
            model.x[n].x *= 1.0 + eps;
        }
        let nominal = 1000.0 * 0.1 * eps / (1.0 - 0.0625);
        for r in super::resultants(&model) {
            // Green–Lagrange: ε + ε²/2
            let expected = nominal * (1.0 + eps / 2.0);
            assert!(
                (r[0] - expected).abs() < 1e-9 * nominal.abs().max(1.0),
                "{r:?}"
            );
            assert!((r[1] - 0.25 * expected).abs() < 1e-9, "{r:?}");
            assert!(
                r[2].abs() < 1e-9 && r[3..].iter().all(|m| m.abs() < 1e-12),
                "{r:?}"
            );
        }
    }
}
