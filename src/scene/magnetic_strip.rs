//! A magnetized cantilever strip in a uniform field, solved statically (no fluid): the check
//! of the magnetic couples (paper §2.3) against the magnetoelastic elastica
//! ([`reference::magnetic_strip_tip_angle`]).
//!
//! Strip `length × width × thickness` in z = 0, clamped at x = 0, magnetized along +x on
//! `x ∈ [(1 − fraction) L, L]`; the field `b (cos ψ, 0, sin ψ)` is ramped from 0 in `steps`
//! load steps and bends the strip towards +z.

use crate::magnet::couple::magnetize;
use crate::mesh::{Diagonal, Mesh};
use crate::reference;
use crate::shell::loads::{clamp_dofs, LoadCase};
use crate::shell::{Material, ShellModel};
use crate::solver::{solve_static, NewtonOptions, SolveError};
use crate::table1::TABLE1;
use nalgebra::Vector3;
use std::time::Instant;

/// One magnetized-strip case.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MagneticStripSpec {
    /// mm
    pub length: f64,
    pub width: f64,
    pub thickness: f64,
    /// Young's modulus (N/mm²); ν = 0 so the strip bends as a beam.
    pub youngs_modulus: f64,
    /// Remanent magnetization m_r (A/mm).
    pub remanence: f64,
    /// Magnetized fraction of the length, at the free end (0, 1].
    pub fraction: f64,
    /// Field angle ψ from +x towards +z (rad).
    pub field_angle: f64,
    /// λ = 12 m_r b L² / (E t²): sets the field strength b.
    pub lambda: f64,
    pub nx: usize,
    pub steps: usize,
}

impl MagneticStripSpec {
    /// The paper's material and arm thickness (Table 1's E, m_r and t0) on a 10 × 1 mm strip,
    /// 80 × 1 cells (grid lines at every tenth of the length, so a magnetized tip of
    /// 0.1 L … 0.9 L is resolved exactly), 20 steps.
    pub fn paper_like(lambda: f64, fraction: f64, field_angle: f64) -> Self {
        MagneticStripSpec {
            length: 10.0,
            width: 1.0,
            thickness: TABLE1.thickness,
            youngs_modulus: TABLE1.youngs_modulus,
            remanence: TABLE1.remanence,
            fraction,
            field_angle,
            lambda,
            nx: 80,
            steps: 20,
        }
    }

    /// The field magnitude b (N/(mm·A)) that gives `lambda`.
    pub fn field_strength(&self) -> f64 {
        self.lambda * self.youngs_modulus * self.thickness.powi(2)
            / (12.0 * self.remanence * self.length.powi(2))
    }
}

/// The result of one case.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MagneticStripResult {
    pub lambda: f64,
    pub fraction: f64,
    pub field_angle: f64,
    /// b (N/(mm·A)).
    pub field_strength: f64,
    /// Tip angle from the tip directors (rad).
    pub tip_angle: f64,
    /// The elastica's tip angle (rad).
    pub reference: f64,
    pub rel_error: f64,
    pub newton_iterations: usize,
    pub wall_time_s: f64,
}

/// The clamped, magnetized strip of `spec` (no field set yet).
pub fn build(spec: &MagneticStripSpec) -> Result<ShellModel, SolveError> {
    let setup = |e: &dyn std::fmt::Display| SolveError::Setup(e.to_string());
    let mesh = Mesh::rectangle(
        0.0,
        0.0,
        spec.length,
        spec.width,
        spec.nx,
        1,
        Diagonal::Alternate,
    );
    let mut model = ShellModel::new(
        mesh,
        Material::new(spec.youngs_modulus, 0.0),
        spec.thickness,
        &[],
    )
    .map_err(|e| setup(&e))?;
    let clamped = clamp_dofs(&model, model.mesh.node_set("left").map_err(|e| setup(&e))?);
    model.set_fixed(&clamped).map_err(|e| setup(&e))?;
    let x_start = (1.0 - spec.fraction) * spec.length - 1e-9 * spec.length;
    let magnetic: Vec<usize> = (0..model.element_count())
        .filter(|&e| {
            let t = model.mesh.triangles[e];
            t.iter().all(|&k| model.reference[k].x >= x_start)
        })
        .collect();
    magnetize(&mut model, &magnetic, Vector3::x(), spec.remanence).map_err(|e| setup(&e))?;
    Ok(model)
}

/// Solves one case.
pub fn run(spec: &MagneticStripSpec) -> Result<MagneticStripResult, SolveError> {
    let start = Instant::now();
    let setup = |e: &dyn std::fmt::Display| SolveError::Setup(e.to_string());
    let mut model = build(spec)?;
    let tip: Vec<usize> = model
        .mesh
        .node_set("right")
        .map_err(|e| setup(&e))?
        .to_vec();
    let b = spec.field_strength();
    let loads = LoadCase {
        field: Vector3::new(spec.field_angle.cos(), 0.0, spec.field_angle.sin()) * b,
        ..LoadCase::default()
    };
    let solved = solve_static(
        &mut model,
        &loads,
        spec.steps,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )?;
    // tangent angle from the tip directors: n = (−sin φ, 0, cos φ)
    let n: Vector3<f64> = tip
        .iter()
        .flat_map(|&k| model.node_slots[k].iter().map(|&s| model.slots[s].triad.vn))
        .sum();
    let tip_angle = (-n.x).atan2(n.z);
    let reference =
        reference::magnetic_strip_tip_angle(spec.lambda, spec.field_angle, spec.fraction);
    Ok(MagneticStripResult {
        lambda: spec.lambda,
        fraction: spec.fraction,
        field_angle: spec.field_angle,
        field_strength: b,
        tip_angle,
        reference,
        rel_error: (tip_angle - reference).abs() / reference.abs(),
        newton_iterations: solved.reports.iter().map(|r| r.iterations).sum(),
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The validation cases: (λ, magnetized fraction, ψ) over a range of field strengths, the
/// whole strip and a tip tenth magnetized (as on the swimmer's arms), ψ = 90° and 143°.
pub const CASES: [(f64, f64, f64); 7] = [
    (0.5, 1.0, std::f64::consts::FRAC_PI_2),
    (2.0, 1.0, std::f64::consts::FRAC_PI_2),
    (5.0, 1.0, std::f64::consts::FRAC_PI_2),
    (10.0, 1.0, std::f64::consts::FRAC_PI_2),
    (20.0, 0.1, std::f64::consts::FRAC_PI_2),
    (60.0, 0.1, std::f64::consts::FRAC_PI_2),
    (5.0, 1.0, 2.5),
];

/// Tolerance on the tip angle against the elastica (issue 4).
pub const TIP_ANGLE_TOLERANCE: f64 = 5e-3;
