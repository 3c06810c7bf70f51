//! The foldable swimmer (paper §3, Table 1): two arms with magnetic tips, hinged to a middle
//! piece, driven by a field protocol in an unbounded Stokes fluid.

use crate::magnet::protocol::Protocol;
use crate::mesh::SwimmerGeometry;
use crate::shell::loads::LoadCase;
use crate::shell::{Material, ShellModel};
use crate::solver::coupled::{
    solve_transient, Fluid, TimeOptions, TimeStepReport, TransientError, TransientStats,
};
use crate::solver::NewtonOptions;
use crate::stokes::BemOptions;
use std::sync::atomic::AtomicBool;

/// Which field protocol drives the swimmer (design notes §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProtocolKind {
    /// Field −z in phase I, swims −z.
    A,
    /// The same mirrored in z, swims +z.
    B,
}

/// Everything a swimmer run needs (units mm, N, s).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SwimmerSpec {
    pub geometry: SwimmerGeometry,
    /// E (N/mm²), ν.
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    /// μ (N·s/mm²).
    pub viscosity: f64,
    /// m_r (A/mm) and the field amplitude b (N/(mm·A)).
    pub remanence: f64,
    pub field: f64,
    /// End of phase I and of the run (s), oscillation period T (s), amplitude α_rot (rad).
    pub t_p1: f64,
    pub t_final: f64,
    pub period: f64,
    pub alpha_rot: f64,
    pub protocol: ProtocolKind,
    /// Time steps of phase I and II (s).
    pub dt_phase1: f64,
    pub dt_phase2: f64,
    pub newton: NewtonOptions,
    pub bem: BemOptions,
}

impl SwimmerSpec {
    /// Table 1 with protocol A or B and the given time steps.
    pub fn paper(protocol: ProtocolKind, dt_phase1: f64, dt_phase2: f64) -> SwimmerSpec {
        SwimmerSpec {
            geometry: SwimmerGeometry::default(),
            youngs_modulus: 0.5,
            poisson_ratio: 0.3,
            viscosity: 1e-9,
            remanence: 62.9,
            field: 2.65e-4,
            t_p1: 1.5,
            t_final: 3.0,
            period: 0.0375,
            alpha_rot: std::f64::consts::FRAC_PI_6,
            protocol,
            dt_phase1,
            dt_phase2,
            newton: NewtonOptions {
                tol_residual: 1e-10,
                ..NewtonOptions::default()
            },
            bem: BemOptions::default(),
        }
    }

    /// The field protocol.
    pub fn protocol(&self) -> Protocol {
        let a = Protocol::paper_protocol_a(
            self.field,
            self.t_p1,
            self.t_final,
            self.period,
            self.alpha_rot,
        );
        match self.protocol {
            ProtocolKind::A => a,
            ProtocolKind::B => a.mirrored_z(),
        }
    }
}

/// The record of a swimmer run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SwimmerRun {
    pub steps: Vec<TimeStepReport>,
    pub stats_phase1: TransientStats,
    pub stats_phase2: TransientStats,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
}

/// Builds the model: free-floating, hinged, magnetized tips.
pub fn build(spec: &SwimmerSpec) -> Result<(ShellModel, usize), TransientError> {
    let setup = |e: &dyn std::fmt::Display| TransientError::Setup(e.to_string());
    let swimmer = spec.geometry.build().map_err(|e| setup(&e))?;
    let mut model = ShellModel::new(
        swimmer.mesh.clone(),
        Material::new(spec.youngs_modulus, spec.poisson_ratio),
        spec.geometry.thickness,
        &swimmer.hinges,
    )
    .map_err(|e| setup(&e))?;
    model.set_fixed(&[]).map_err(|e| setup(&e))?;
    model
        .add_magnetic_region(&swimmer.magnetic_plus, swimmer.m0_plus, spec.remanence)
        .map_err(|e| setup(&e))?;
    model
        .add_magnetic_region(&swimmer.magnetic_minus, swimmer.m0_minus, spec.remanence)
        .map_err(|e| setup(&e))?;
    Ok((model, swimmer.tracked_node))
}

/// Runs phase I (ramp) and phase II (oscillation) with their time steps.
pub fn run(
    spec: &SwimmerSpec,
    progress: &mut dyn FnMut(&TimeStepReport),
    cancel: &AtomicBool,
) -> Result<SwimmerRun, TransientError> {
    let (mut model, tracked) = build(spec)?;
    let protocol = spec.protocol();
    let field = |t: f64| protocol.field_at(t);
    let fluid = Fluid {
        viscosity: spec.viscosity,
        bem: spec.bem,
    };
    let mut out = SwimmerRun {
        elements: model.element_count(),
        nodes: model.node_count(),
        dofs: model.free_dofs(),
        ..Default::default()
    };
    let loads = LoadCase::default();
    for (phase, (t0, t1, dt)) in [
        (0.0, spec.t_p1, spec.dt_phase1),
        (spec.t_p1, spec.t_final, spec.dt_phase2),
    ]
    .into_iter()
    .enumerate()
    {
        if t1 <= t0 {
            continue;
        }
        let opts = TimeOptions {
            dt,
            t_start: t0,
            t_end: t1,
            min_dt: dt * 1e-4,
            newton: spec.newton.clone(),
        };
        let mut steps = Vec::new();
        let stats = solve_transient(
            &mut model,
            &loads,
            &field,
            Some(&fluid),
            &opts,
            tracked,
            &mut |r, _| {
                progress(r);
                steps.push(r.clone());
            },
            cancel,
        )?;
        out.steps.extend(steps);
        if phase == 0 {
            out.stats_phase1 = stats;
        } else {
            out.stats_phase2 = stats;
        }
    }
    Ok(out)
}
