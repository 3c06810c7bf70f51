//! Magnetic body couples `q = m_r m × b` (paper §2.3, Eqs. 34–38).
//!
//! Per unit volume a magnetized material with remanent magnetization m_r (A/mm) along the
//! unit vector m feels the couple `q = m_r m × b` (N·mm/mm³) in the field b (N/(mm·A)).
//! m follows the mid-surface (Eq. 34): `m = F_M m0 / |F_M m0|`, and on a linear triangle
//! `F_M m0 = Σ_k c_k x_k` with `c_k = ∇₀h_k · m0` constant, so m and q are constant over an
//! element. The couple does work on the virtual rotation field
//! `δφ = Σ_i f_i (δα_i V1_i + δβ_i V2_i)` (corner functions `f_i = h_i − f4/3` and the bubble
//! `f4`, Eqs. 36–38), over the current area with the thickness t0 (Eq. 35):
//! `f_α,i = t0 A w_i V1_i · q`, `f_β,i = t0 A w_i V2_i · q`, with `w_i = ∫ f_i dA / A` =
//! 11/60 at the corners and 9/20 at the bubble (exact for the constant q; the paper's 3-point
//! rule gives the same). The drilling part q·Vn does no work (no drilling DOF), as in the
//! paper. The couple acts on the directors through the element's exact rotation chart, which
//! at θ = 0 gives the components along V1, V2 of Eq. 36 ("within an increment, the body
//! couple is decomposed along V1, V2"), so the load depends on the translations through m
//! and the current area and on the rotations through the directors;
//! [`magnetic_force`] returns its exact derivative (K_m, not symmetric).

use crate::shell::element::{directors, rot_col, EMat, EVec, ElementKin};
use crate::shell::model::{ElementLoad, LoadLevel, ModelError};
use crate::shell::ShellModel;
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

/// ∫ f_i dA / A for a corner: 1/3 − (∫ f4 dA / A)/3 with ∫ f4 dA / A = 27 · 2/5! = 9/20.
pub const CORNER_WEIGHT: f64 = 11.0 / 60.0;
/// ∫ f4 dA / A for the bubble function f4 = 27 r s (1 − r − s).
pub const BUBBLE_WEIGHT: f64 = 9.0 / 20.0;

/// The reference data of one magnetized triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagneticElement {
    /// `c_k = ∇₀h_k · m0` (1/mm): `F_M m0 = Σ c_k x_k`.
    pub coeffs: [f64; 3],
    /// Remanent magnetization m_r (A/mm).
    pub remanence: f64,
}

impl MagneticElement {
    /// From the reference corners and the initial magnetization direction `m0` (projected
    /// onto the element's plane; it must not be normal to it).
    pub fn new(reference: [Vector3<f64>; 3], m0: Vector3<f64>, remanence: f64) -> Option<Self> {
        let [x0, x1, x2] = reference;
        let normal2 = (x1 - x0).cross(&(x2 - x0));
        let twice_area = normal2.norm();
        if twice_area <= 0.0 {
            return None;
        }
        let n = normal2 / twice_area;
        let m0 = m0 - n * n.dot(&m0);
        if m0.norm() <= 1e-12 {
            return None;
        }
        let m0 = m0.normalize();
        // ∇h_k = n × (x_{k+2} − x_{k+1}) / (2A)
        let grad =
            |k: usize| n.cross(&(reference[(k + 2) % 3] - reference[(k + 1) % 3])) / twice_area;
        Some(MagneticElement {
            coeffs: [grad(0).dot(&m0), grad(1).dot(&m0), grad(2).dot(&m0)],
            remanence,
        })
    }
}

impl ElementLoad for MagneticElement {
    fn force(
        &self,
        kin: &ElementKin,
        q: &EVec,
        level: &LoadLevel,
        want_tangent: bool,
    ) -> (EVec, EMat) {
        magnetic_force(self, kin, q, &level.field, want_tangent)
    }

    /// The couple m_r m × b needs a field.
    fn acts_at(&self, level: &LoadLevel) -> bool {
        level.field != Vector3::zeros()
    }

    /// m follows the translations and the couple acts on the directors: K_m is not symmetric.
    fn symmetric_tangent(&self) -> bool {
        false
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MagnetizationError {
    #[error(
        "magnetic region: triangle {0} does not exist or its magnetization m0 is normal to it"
    )]
    Element(usize),
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Magnetizes the triangles `elements` of `model` with remanence `remanence` (A/mm) along the
/// initial direction `m0` (projected onto each triangle's plane): each carries the body
/// couple of Eqs. 34–38 in the model's field.
pub fn magnetize(
    model: &mut ShellModel,
    elements: &[usize],
    m0: Vector3<f64>,
    remanence: f64,
) -> Result<(), MagnetizationError> {
    for &e in elements {
        let t = model
            .mesh
            .triangles
            .get(e)
            .ok_or(MagnetizationError::Element(e))?;
        let corners = t.map(|k| model.reference[k]);
        let me =
            MagneticElement::new(corners, m0, remanence).ok_or(MagnetizationError::Element(e))?;
        model.set_element_load(e, Arc::new(me))?;
    }
    Ok(())
}

/// The current magnetization direction m (Eq. 34) of every magnetized element of `model`, as
/// (element, m) pairs, on the positions at the last director update.
pub fn magnetization_directions(model: &ShellModel) -> Vec<(usize, Vector3<f64>)> {
    model
        .element_loads()
        .iter()
        .enumerate()
        .filter_map(|(e, load)| {
            let me = load.as_ref()?.as_any().downcast_ref::<MagneticElement>()?;
            let x = model.mesh.triangles[e].map(|k| model.x[k]);
            Some((e, magnetization(me, &x)))
        })
        .collect()
}

/// The current magnetization direction m (Eq. 34) of an element with corners `x`.
pub fn magnetization(me: &MagneticElement, x: &[Vector3<f64>; 3]) -> Vector3<f64> {
    (x[0] * me.coeffs[0] + x[1] * me.coeffs[1] + x[2] * me.coeffs[2]).normalize()
}

/// The generalized magnetic force on the 17 element DOFs (N·mm on the rotations, zero on the
/// translations) in the field `b` (N/(mm·A)) and, when `want_tangent`, its derivative
/// `K_m = ∂f/∂q` (not symmetric).
///
/// The couple works on the directors: `δW = δφ·q = δd·(q × d)` (the drilling part of δφ does
/// nothing, there is no drilling DOF), so with the element's exact rotation chart d(α, β)
/// the force on rotation DOF a of node k is `f_a = t0 A w_k (∂d_k/∂a)·(q × d_k)`. At θ = 0
/// this is `t0 A w_k V1·q` and `t0 A w_k V2·q` (Eq. 36 with nodal triads); its derivative
/// also has the rotation terms `∂f_α/∂β = −t0 A w (q·Vn)`, `∂f_β/∂α = +t0 A w (q·Vn)` that
/// make Newton quadratic when b has a component along the director.
pub fn magnetic_force(
    me: &MagneticElement,
    kin: &ElementKin,
    q: &EVec,
    b: &Vector3<f64>,
    want_tangent: bool,
) -> (EVec, EMat) {
    let x: [Vector3<f64>; 3] =
        std::array::from_fn(|k| kin.x[k] + Vector3::new(q[5 * k], q[5 * k + 1], q[5 * k + 2]));
    let a = x[0] * me.coeffs[0] + x[1] * me.coeffs[1] + x[2] * me.coeffs[2];
    let a_norm = a.norm();
    let m = a / a_norm;
    let couple = m.cross(b) * me.remanence;
    let normal2 = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let area = 0.5 * normal2.norm();
    let t0 = kin.thickness;
    let dir = directors(kin, q);
    let weights = [CORNER_WEIGHT, CORNER_WEIGHT, CORNER_WEIGHT, BUBBLE_WEIGHT];
    let mut f = EVec::zeros();
    for k in 0..4 {
        let load = couple.cross(&dir.d[k]) * (t0 * area * weights[k]);
        f[rot_col(k)] = dir.da[k].dot(&load);
        f[rot_col(k) + 1] = dir.db[k].dot(&load);
    }
    let mut km = EMat::zeros();
    if want_tangent {
        let n = normal2 / (2.0 * area);
        let projector = (Matrix3::identity() - m * m.transpose()) / a_norm;
        for k in 0..4 {
            let s = t0 * weights[k];
            let (ca, cb) = (rot_col(k), rot_col(k) + 1);
            let qd = couple.cross(&dir.d[k]);
            // rotation–rotation: ∂²d/∂a∂b·(q × d) + ∂d/∂a·(q × ∂d/∂b)
            let rr = |d2: &Vector3<f64>, da: &Vector3<f64>, db: &Vector3<f64>| {
                s * area * (d2.dot(&qd) + da.dot(&couple.cross(db)))
            };
            km[(ca, ca)] = rr(&dir.daa[k], &dir.da[k], &dir.da[k]);
            km[(cb, cb)] = rr(&dir.dbb[k], &dir.db[k], &dir.db[k]);
            km[(ca, cb)] = rr(&dir.dab[k], &dir.da[k], &dir.db[k]);
            km[(cb, ca)] = rr(&dir.dab[k], &dir.db[k], &dir.da[k]);
            // rotation–translation, through the area and m: ∂d/∂a·(q × d) = q·(d × ∂d/∂a)
            for (row, dd) in [(ca, dir.da[k]), (cb, dir.db[k])] {
                let lever = dir.d[k].cross(&dd);
                let dq_da = projector * b.cross(&lever) * me.remanence;
                let value = couple.dot(&lever);
                for c in 0..3 {
                    // ∂A/∂x_c = ½ (x_{c+1} − x_{c+2}) × n
                    let da = 0.5 * (x[(c + 1) % 3] - x[(c + 2) % 3]).cross(&n);
                    let g = (da * value + dq_da * (area * me.coeffs[c])) * s;
                    for i in 0..3 {
                        km[(row, 5 * c + i)] = g[i];
                    }
                }
            }
        }
    }
    (f, km)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shell::element::RotationChart;
    use crate::shell::triad::Triad;

    fn kin() -> ElementKin {
        let x = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.2, 0.1),
            Vector3::new(0.1, 0.9, -0.2),
        ];
        let n = (x[1] - x[0]).cross(&(x[2] - x[0])).normalize();
        let t = Triad::from_director(n);
        let t2 = Triad::from_director((n + Vector3::new(0.1, -0.05, 0.02)).normalize());
        ElementKin {
            x,
            triads: [t, t2, t, t2],
            thickness: 0.1,
            chart: RotationChart::Exact,
        }
    }

    #[test]
    fn weights_integrate_the_interpolation_functions() {
        assert!((3.0 * CORNER_WEIGHT + BUBBLE_WEIGHT - 1.0).abs() < 1e-15);
    }

    #[test]
    fn magnetization_follows_the_mid_surface() {
        // a rigid rotation of the element carries m0 with it; a stretch along m0 keeps it
        let x = [
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
        ];
        let me = MagneticElement::new(x, Vector3::new(1.0, 1.0, 0.0), 1.0).unwrap();
        let r = crate::shell::triad::rotation_matrix(&Vector3::new(0.3, -0.7, 0.2));
        let m = magnetization(&me, &x.map(|p| r * p));
        assert!((m - r * Vector3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-14);
        let stretched = x.map(|p| Vector3::new(3.0 * p.x, p.y, p.z));
        let m = magnetization(&me, &stretched);
        assert!((m - Vector3::new(3.0, 1.0, 0.0).normalize()).norm() < 1e-14);
    }

    #[test]
    fn tangent_matches_finite_differences() {
        let kin = kin();
        let m_r = crate::table1::TABLE1.remanence;
        let me = MagneticElement::new(kin.x, Vector3::new(0.3, 1.0, 0.0), m_r).unwrap();
        let b = Vector3::new(0.1, -0.3, 0.7) * crate::table1::TABLE1.field;
        let mut q = EVec::zeros();
        for i in 0..17 {
            q[i] = 0.01 * ((i * 7 % 5) as f64 - 2.0);
        }
        let (_, k) = magnetic_force(&me, &kin, &q, &b, true);
        let h = 1e-6;
        let scale = k.amax();
        for c in 0..17 {
            let mut qp = q;
            let mut qm = q;
            qp[c] += h;
            qm[c] -= h;
            let fd = (magnetic_force(&me, &kin, &qp, &b, false).0
                - magnetic_force(&me, &kin, &qm, &b, false).0)
                / (2.0 * h);
            for r in 0..17 {
                assert!(
                    (fd[r] - k[(r, c)]).abs() <= 1e-7 * scale,
                    "({r},{c}): {} vs {}",
                    fd[r],
                    k[(r, c)]
                );
            }
        }
    }
}
