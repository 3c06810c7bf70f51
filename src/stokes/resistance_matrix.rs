//! The grand resistance matrix of the moving bodies of a scene: the forces and torques of the
//! fluid on every body for a unit translation or rotation of each body in turn, the others
//! (and the walls) held still. Stokes flow is linear, so these 6N motions are 6N right-hand
//! sides of the one collocation system (Eq. 31): one factorisation gives them all.
//!
//! Convention (Kim & Karrila 1991, §5.1; Happel & Brenner 1965): (F, T) = −R (U, Ω), with
//! F, T the fluid's force (N) and torque (N·mm) on each body about its reference point and
//! U (mm/s), Ω (rad/s) its rigid motion; rows and columns body by body, F_x, F_y, F_z, T_x,
//! T_y, T_z against U_x, U_y, U_z, Ω_x, Ω_y, Ω_z. The Lorentz reciprocal theorem makes R
//! symmetric and the dissipation (U, Ω)·R(U, Ω) > 0 makes it positive definite, so both are
//! checks of the discretisation rather than properties it is built with.

use nalgebra::{DMatrix, Vector3};

/// The unit rigid motion `k` (0–2 translations along x, y, z; 3–5 rotations about them) as
/// (velocity, angular velocity).
pub fn unit_motion(k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let e = |i: usize| Vector3::ith(i, 1.0);
    if k < 3 {
        (e(k), Vector3::zeros())
    } else {
        (Vector3::zeros(), e(k - 3))
    }
}

/// The resistance matrix and its checks.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ResistanceMatrix {
    /// The moving bodies in the order of the rows and columns, six each.
    pub bodies: Vec<String>,
    /// Each body's reference point (mm): torques are about it and rotations about it.
    pub reference_points: Vec<[f64; 3]>,
    /// R, 6N rows of 6N: row 6b + i is F_x, F_y, F_z (N), T_x, T_y, T_z (N·mm) of body b,
    /// column 6c + j the unit U_x, U_y, U_z (mm/s), Ω_x, Ω_y, Ω_z (rad/s) of body c; so the
    /// entries are in N·s/mm, N·s or N·mm·s by block.
    pub matrix: Vec<Vec<f64>>,
    /// max over i, j of |R_ij − R_ji| / √(R_ii R_jj) (unit-free; 0 for exact reciprocity).
    pub asymmetry: f64,
    /// The smallest eigenvalue of the symmetric part scaled to a unit diagonal,
    /// D^{-1/2} ½(R + Rᵀ) D^{-1/2} (unit-free; > 0 when R is positive definite).
    pub min_scaled_eigenvalue: f64,
    /// Whether R is positive definite (`min_scaled_eigenvalue` > 0 and every R_ii > 0).
    pub positive_definite: bool,
}

impl ResistanceMatrix {
    /// From the resultants: `columns[c]` holds, for the unit motion c, the (force, torque) of
    /// the fluid on every moving body in order.
    pub fn new(
        bodies: Vec<String>,
        reference_points: Vec<[f64; 3]>,
        columns: &[Vec<([f64; 3], [f64; 3])>],
    ) -> ResistanceMatrix {
        let n = 6 * bodies.len();
        let mut r = DMatrix::<f64>::zeros(n, n);
        for (c, column) in columns.iter().enumerate().take(n) {
            for (b, (force, torque)) in column.iter().enumerate().take(bodies.len()) {
                for i in 0..3 {
                    // (F, T) = −R (U, Ω) with a unit motion in column c
                    r[(6 * b + i, c)] = -force[i];
                    r[(6 * b + 3 + i, c)] = -torque[i];
                }
            }
        }
        let (asymmetry, min_scaled_eigenvalue) = checks(&r);
        let diagonal_positive = (0..n).all(|i| r[(i, i)] > 0.0);
        ResistanceMatrix {
            bodies,
            reference_points,
            matrix: (0..n)
                .map(|i| (0..n).map(|j| r[(i, j)]).collect())
                .collect(),
            asymmetry,
            min_scaled_eigenvalue,
            positive_definite: diagonal_positive && min_scaled_eigenvalue > 0.0,
        }
    }

    /// R_ij (row `i`, column `j`).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.matrix[i][j]
    }
}

/// The unit-free asymmetry and the smallest eigenvalue of the scaled symmetric part (NaN for
/// a non-positive diagonal, where the scaling is undefined).
fn checks(r: &DMatrix<f64>) -> (f64, f64) {
    let n = r.nrows();
    let d: Vec<f64> = (0..n).map(|i| r[(i, i)]).collect();
    if n == 0 || d.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return (f64::NAN, f64::NAN);
    }
    let scale = |i: usize, j: usize| (d[i] * d[j]).sqrt();
    let mut asymmetry = 0.0f64;
    let mut sym = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            asymmetry = asymmetry.max((r[(i, j)] - r[(j, i)]).abs() / scale(i, j));
            sym[(i, j)] = 0.5 * (r[(i, j)] + r[(j, i)]) / scale(i, j);
        }
    }
    let min = sym
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    (asymmetry, min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere's exact R (6πμa on the translations, 8πμa³ on the rotations, no coupling)
    /// passes both checks; a coupling put in one triangle only shows as asymmetry, and a
    /// negative stiffness direction fails positive definiteness.
    #[test]
    fn an_exact_sphere_passes_and_broken_matrices_fail() {
        let (mu, a) = (1e-9, 0.5);
        let (t, r) = (
            6.0 * std::f64::consts::PI * mu * a,
            8.0 * std::f64::consts::PI * mu * a.powi(3),
        );
        let column = |k: usize| {
            let (u, w) = unit_motion(k);
            vec![((-t * u).into(), (-r * w).into())]
        };
        let columns: Vec<_> = (0..6).map(column).collect();
        let m = ResistanceMatrix::new(vec!["s".into()], vec![[0.0; 3]], &columns);
        assert!((m.at(0, 0) - t).abs() < 1e-15 * t && (m.at(4, 4) - r).abs() < 1e-15 * r);
        assert!(m.asymmetry < 1e-12 && m.positive_definite);
        assert!((m.min_scaled_eigenvalue - 1.0).abs() < 1e-12);
        // F_y from a rotation about z without T_z from U_y: not reciprocal
        let mut lopsided = columns.clone();
        lopsided[5][0].0[1] = -0.3 * (t * r).sqrt();
        let m = ResistanceMatrix::new(vec!["s".into()], vec![[0.0; 3]], &lopsided);
        assert!((m.asymmetry - 0.3).abs() < 1e-12, "{}", m.asymmetry);
        // a coupling larger than the diagonal allows: indefinite
        let mut coupled = columns;
        coupled[5][0].0[1] = -2.0 * (t * r).sqrt();
        coupled[1][0].1[2] = -2.0 * (t * r).sqrt();
        let m = ResistanceMatrix::new(vec!["s".into()], vec![[0.0; 3]], &coupled);
        assert!(
            m.asymmetry < 1e-12 && !m.positive_definite,
            "{}",
            m.min_scaled_eigenvalue
        );
    }
}
