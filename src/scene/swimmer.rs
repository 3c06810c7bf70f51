//! The foldable swimmer (paper §3, Table 1): two arms with magnetic tips, hinged to a middle
//! piece, driven by a field protocol in an unbounded Stokes fluid.
//!
//! A run integrates the protocol phase by phase: ramps and holds with a fixed step
//! `ramp_dt`, oscillations with `steps_per_period` steps per field period, so that every
//! periodic point t_start + kT of an oscillation is a step end. The swimming velocity is the
//! least-squares slope of the tracked z through those periodic points once the start-up
//! transient has passed (design notes §2, paper Fig. 7 inset).

use super::dimensionless::Dimensionless;
use crate::magnet::couple::{magnetization_directions, magnetize};
use crate::magnet::protocol::{Phase, Protocol};
use crate::mesh::mirror::{reflect, MirrorHalf};
use crate::mesh::HingeLine;
use crate::mesh::{Mesh, SwimmerGeometry};
use crate::scene::self_intersection::{Monitor, SelfIntersection};
use crate::shell::loads::LoadCase;
use crate::shell::model::Snapshot;
use crate::shell::{Material, ShellModel};
use crate::solver::activity::StepActivity;
use crate::solver::coupled::{
    solve_transient, Fluid, Predictor, StepHistory, TimeOptions, TimeScheme, TimeStepReport,
    TransientError, TransientStats,
};
use crate::solver::NewtonOptions;
use crate::stokes::BemOptions;
use crate::table1::TABLE1;
use nalgebra::Vector3;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which of the paper's field protocols drives the swimmer (design notes §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProtocolKind {
    /// Field −z in phase I, swims −z.
    A,
    /// The same mirrored in z, swims +z.
    B,
}

/// The time stepping the presets use, chosen by the convergence studies on the corrected
/// model (docs/validation.md, "BDF3"): BDF3 with 32 steps per field period (a time-step
/// error of 0.6% of Table 1's V, 0.6–0.9% on the harder designs, each less than BDF2's at 64
/// steps) and a 0.025 s ramp step.
pub const RECOMMENDED_SCHEME: TimeScheme = TimeScheme::Bdf3;
pub const RECOMMENDED_STEPS_PER_PERIOD: usize = 32;
pub const RECOMMENDED_RAMP_DT: f64 = 0.025;

/// The paper's protocol A or B with Table 1's numbers.
pub fn paper_protocol(kind: ProtocolKind) -> Protocol {
    let t = &TABLE1;
    let a = Protocol::paper_protocol_a(t.field, t.t_p1, t.t_final, t.period, t.alpha_rot);
    match kind {
        ProtocolKind::A => a,
        ProtocolKind::B => a.mirrored_z(),
    }
}

/// How a swimmer run steps through its protocol.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TimeStepping {
    /// Step of ramp and hold phases (s, > 0).
    pub ramp_dt: f64,
    /// Steps per field period in oscillation phases (Δt = T / n, n ≥ 1).
    pub steps_per_period: usize,
    /// Periods of each oscillation skipped before the velocity fit (the start-up transient).
    pub skip_periods: usize,
    /// The structural velocity in the fluid force (backward Euler or BDF2).
    pub scheme: TimeScheme,
    /// Whether oscillation steps start Newton from the periodic prediction
    /// ([`Predictor::Periodic`]) rather than from the previous state.
    pub periodic_predictor: bool,
    /// Whether a body and field mirror symmetric about x = 0 are solved on the x ≥ 0 half
    /// ([`mirror_half_of`]): the same motion to round-off, every dense factorization an
    /// eighth of the cost.
    pub mirror_symmetry: bool,
}

/// A magnetized part of a shell body.
#[derive(Clone, Debug, PartialEq)]
pub struct MagneticRegion {
    /// Name in messages (a mesh group).
    pub name: String,
    /// Its triangles.
    pub elements: Vec<usize>,
    /// Initial magnetization direction m0 (unit vector in the reference mid-surface).
    pub m0: Vector3<f64>,
}

/// A shell body ready for the coupled solver: its reference mesh, hinge lines, magnetized
/// regions, clamped nodes (all six DOFs fixed; none for a swimmer) and the node whose
/// position is traced. Built from the swimmer generator or from a Gmsh file.
#[derive(Clone, Debug, PartialEq)]
pub struct ShellBody {
    pub mesh: Mesh,
    pub hinges: Vec<HingeLine>,
    pub magnetic: Vec<MagneticRegion>,
    pub clamped_nodes: Vec<usize>,
    pub tracked_node: usize,
    /// Shell thickness t0 (mm).
    pub thickness: f64,
    /// The body's characteristic length (mm): B + 2L for the swimmer.
    pub body_length: f64,
}

impl ShellBody {
    /// The generator's swimmer as a body.
    pub fn from_geometry(geometry: &SwimmerGeometry) -> Result<ShellBody, TransientError> {
        let sw = geometry
            .build()
            .map_err(|e| TransientError::Setup(e.to_string()))?;
        Ok(ShellBody {
            mesh: sw.mesh,
            hinges: sw.hinges,
            magnetic: vec![
                MagneticRegion {
                    name: "magnetic-plus".into(),
                    elements: sw.magnetic_plus,
                    m0: sw.m0_plus,
                },
                MagneticRegion {
                    name: "magnetic-minus".into(),
                    elements: sw.magnetic_minus,
                    m0: sw.m0_minus,
                },
            ],
            clamped_nodes: Vec::new(),
            tracked_node: sw.tracked_node,
            thickness: geometry.thickness,
            body_length: sw.body_length,
        })
    }
}

/// The x ≥ 0 half of `body` when `spec` may be solved on it: mirror symmetry asked for,
/// a mesh exactly mirror symmetric about x = 0 with no triangle across the plane, each
/// hinge line, magnetized region (with m0 in the y–z plane) and clamped node set its own
/// mirror image, the tracked node on the plane, and a field in the y–z plane throughout.
/// `None` otherwise: the whole body is solved.
pub fn mirror_half_of(spec: &SwimmerSpec, body: &ShellBody) -> Option<MirrorHalf> {
    if !spec.time.mirror_symmetry || !spec.protocol.phases.iter().all(Phase::in_yz_plane) {
        return None;
    }
    let half = MirrorHalf::of(&body.mesh)?;
    let lines_symmetric = body.hinges.iter().all(|l| reflect(&l.a) == l.b);
    let sets_symmetric = |elements: &[usize]| {
        let mut whole: Vec<usize> = elements.to_vec();
        whole.sort_unstable();
        whole.dedup();
        2 * half.half_triangles(&whole).len() == whole.len()
    };
    let regions_symmetric = body
        .magnetic
        .iter()
        .all(|r| r.m0.x == 0.0 && sets_symmetric(&r.elements));
    let clamped_symmetric = {
        // a set is its own mirror image when it holds both images of each of its half nodes
        let mirrored = half.half_nodes(&body.clamped_nodes);
        let on_plane = mirrored.iter().filter(|&&h| half.on_plane[h]).count();
        let mut whole = body.clamped_nodes.clone();
        whole.sort_unstable();
        whole.dedup();
        2 * mirrored.len() - on_plane == whole.len()
    };
    let (tracked, _) = half.node_of_whole[body.tracked_node];
    (lines_symmetric && regions_symmetric && clamped_symmetric && half.on_plane[tracked])
        .then_some(half)
}

/// `body` cut to its x ≥ 0 half `half` ([`mirror_half_of`]): hinge lines from the plane
/// on, magnetized regions and clamped nodes on the half, the tracked node on the plane.
fn half_body(body: &ShellBody, half: &MirrorHalf) -> ShellBody {
    let hinges = body
        .hinges
        .iter()
        .map(|l| {
            let b = if l.b.x > 0.0 { l.b } else { l.a };
            HingeLine {
                name: l.name.clone(),
                a: Vector3::new(0.0, b.y, b.z),
                b,
            }
        })
        .collect();
    ShellBody {
        mesh: half.mesh.clone(),
        hinges,
        magnetic: body
            .magnetic
            .iter()
            .map(|r| MagneticRegion {
                elements: half.half_triangles(&r.elements),
                ..r.clone()
            })
            .collect(),
        clamped_nodes: half.half_nodes(&body.clamped_nodes),
        tracked_node: half.node_of_whole[body.tracked_node].0,
        thickness: body.thickness,
        body_length: body.body_length,
    }
}

/// Where a run's shell body comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum BodySource {
    /// The paper's swimmer from its geometric parameters.
    Generator(SwimmerGeometry),
    /// A body built elsewhere (a Gmsh scene).
    Body(Box<ShellBody>),
}

/// Everything a swimmer run needs (units mm, N, s).
#[derive(Clone, Debug, PartialEq)]
pub struct SwimmerSpec {
    pub body: BodySource,
    /// E (N/mm²), ν.
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    /// μ (N·s/mm²).
    pub viscosity: f64,
    /// m_r (A/mm).
    pub remanence: f64,
    /// The field b(t) (N/(mm·A)).
    pub protocol: Protocol,
    pub time: TimeStepping,
    pub newton: NewtonOptions,
    pub bem: BemOptions,
}

/// Newton tolerances of the swimmer runs: relative residual 1e-3, translation correction
/// 1e-5 of the model size, rotation correction 1e-4 rad, each met by the last correction.
/// The corrections bind: once they are this small the relative residual is 2e-5 to 5e-4
/// (the membrane stiffness turns 1e-8 L into that), and a residual tolerance of 1e-5 only
/// bought a third solve of periodic steps. Against 1e-5 (and so against the 1e-10, 1e-7,
/// 1e-7 before it, which gave the same velocity to seven digits) on protocol A: V the same
/// to 2e-7 over the full 3.0 s, the positions within 2e-5 mm (1e-6 L) over six periods.
pub fn swimmer_newton() -> NewtonOptions {
    NewtonOptions {
        tol_residual: 1e-3,
        tol_displacement: 1e-5,
        tol_rotation: 1e-4,
        ..NewtonOptions::default()
    }
}

/// Boundary element quadrature of the swimmer runs: [`BemOptions`]' defaults but a far
/// ratio of 3 (the regular rule from 3 triangle radii, not 4). Over six periods of protocol
/// A it moves V by 5e-7 (relative) and z(t) by 3e-6 mm, and the H assembly takes about a
/// fifth less time.
pub fn swimmer_bem() -> BemOptions {
    BemOptions {
        far_ratio: 3.0,
        ..BemOptions::default()
    }
}

impl SwimmerSpec {
    /// Table 1 with protocol A or B, the ramp step (s) and the steps per period.
    pub fn paper(kind: ProtocolKind, ramp_dt: f64, steps_per_period: usize) -> SwimmerSpec {
        let geometry = SwimmerGeometry::default();
        SwimmerSpec {
            body: BodySource::Generator(geometry),
            youngs_modulus: TABLE1.youngs_modulus,
            poisson_ratio: TABLE1.poisson_ratio,
            viscosity: TABLE1.viscosity,
            remanence: TABLE1.remanence,
            protocol: paper_protocol(kind),
            time: TimeStepping {
                ramp_dt,
                steps_per_period,
                skip_periods: 2,
                scheme: TimeScheme::BackwardEuler,
                periodic_predictor: true,
                mirror_symmetry: true,
            },
            newton: swimmer_newton(),
            bem: swimmer_bem(),
        }
    }

    /// Table 1 with protocol A or B and the recommended time stepping (the presets').
    pub fn recommended(kind: ProtocolKind) -> SwimmerSpec {
        let mut spec = SwimmerSpec::paper(kind, RECOMMENDED_RAMP_DT, RECOMMENDED_STEPS_PER_PERIOD);
        spec.time.scheme = RECOMMENDED_SCHEME;
        spec
    }

    /// The time step of a phase (s).
    pub fn phase_dt(&self, phase: &Phase) -> f64 {
        match phase.period() {
            Some(period) => period / self.time.steps_per_period as f64,
            None => self.time.ramp_dt.min(phase.duration()),
        }
    }

    /// The spec with only its first `n` phases: runs whose first `n` phases (and everything
    /// else) are equal start alike, so they can share one run of them.
    pub fn with_phases(&self, n: usize) -> SwimmerSpec {
        let mut s = self.clone();
        s.protocol.phases.truncate(n);
        s
    }

    /// The spec of the phases before the first periodic one (protocol A's phase I), `None`
    /// when there are none or no periodic phase follows: what the points of a frequency or
    /// parameter sweep may share.
    pub fn prefix_spec(&self) -> Option<SwimmerSpec> {
        let n = self.protocol.prefix().len();
        (n > 0).then(|| self.with_phases(n))
    }

    /// Refuses a protocol that would take more than [`MAX_SWIMMER_STEPS`] steps: a tiny
    /// step over a long protocol would run for days. Checked on the spec that runs, after
    /// a campaign's edits (a sweep point's few periods at a high ω is short whatever the
    /// preset's own end).
    pub fn check_step_budget(&self) -> Result<(), StepBudgetError> {
        let (ramp, periodic) = self.planned_steps_by_kind();
        if ramp + periodic <= MAX_SWIMMER_STEPS as f64 {
            return Ok(());
        }
        Err(StepBudgetError {
            ramp_steps: ramp,
            periodic_steps: periodic,
            ramp_dt: self.time.ramp_dt,
        })
    }

    /// Total number of steps without cuts (saturating: a protocol of more steps than a
    /// `usize` holds is refused by [`SwimmerSpec::check_step_budget`] anyway).
    pub fn planned_steps(&self) -> usize {
        let (ramp, periodic) = self.planned_steps_by_kind();
        // `as` saturates, and the sum is in f64: no overflow on an absurd protocol
        (ramp + periodic) as usize
    }

    /// The planned steps of the ramp and hold phases and of the oscillations, in f64 (an
    /// absurd protocol gives a huge or infinite count, never a wrapped one; NaN counts as
    /// infinite).
    pub fn planned_steps_by_kind(&self) -> (f64, f64) {
        let (mut ramp, mut periodic) = (0.0, 0.0);
        for p in &self.protocol.phases {
            let n = (p.duration() / self.phase_dt(p) - 1e-9).ceil().max(1.0);
            let n = if n.is_nan() { f64::INFINITY } else { n };
            if p.is_periodic() {
                periodic += n;
            } else {
                ramp += n;
            }
        }
        (ramp, periodic)
    }

    /// Refuses what would run but make no sense: more than [`MAX_SWIMMER_STEPS`] steps, a
    /// step lost in the rounding of the time (Δt below 1e-12 of the protocol's end: t + Δt
    /// would not advance the clock by Δt to four digits), and Eq. 42 numbers M_n or F_n
    /// beyond [`MAX_DIMENSIONLESS`] or not finite (a value typed with a wrong exponent).
    pub fn check_runnable(&self) -> Result<(), RunnableError> {
        self.check_step_budget().map_err(RunnableError::Steps)?;
        let t_end = self.protocol.duration();
        for p in &self.protocol.phases {
            let dt = self.phase_dt(p);
            if dt.is_nan() || dt < MIN_RELATIVE_DT * t_end {
                return Err(RunnableError::StepTooShort {
                    dt,
                    t_end,
                    periodic: p.is_periodic(),
                });
            }
        }
        if let Some(d) = self.dimensionless() {
            for (name, value) in [("M_n", d.m_n), ("F_n", d.f_n), ("L*", d.l_star)] {
                if value.is_nan() || value.abs() > MAX_DIMENSIONLESS {
                    return Err(RunnableError::Dimensionless { name, value });
                }
            }
        }
        Ok(())
    }

    /// The first periodic phase's intensity (N/(mm·A)), period (s) and amplitude (rad).
    pub fn oscillation(&self) -> Option<(f64, f64, f64)> {
        let s = self.protocol.first_swing()?;
        Some((s.intensity, s.period, s.angle_amplitude))
    }

    /// The generator's geometry, if the body comes from it.
    pub fn geometry(&self) -> Option<&SwimmerGeometry> {
        match &self.body {
            BodySource::Generator(g) => Some(g),
            BodySource::Body(_) => None,
        }
    }

    /// The shell body.
    pub fn shell_body(&self) -> Result<ShellBody, TransientError> {
        match &self.body {
            BodySource::Generator(g) => ShellBody::from_geometry(g),
            BodySource::Body(b) => Ok((**b).clone()),
        }
    }

    /// The velocity `mm_per_s` in body lengths per field period, V·T / `body_length`, from
    /// the first oscillation; `None` without one.
    pub fn body_lengths_per_period(&self, mm_per_s: f64, body_length: f64) -> Option<f64> {
        let (_, period, _) = self.oscillation()?;
        Some(mm_per_s * period / body_length)
    }

    /// The dimensionless numbers of Eq. 42, from the first oscillation phase (generator
    /// bodies only).
    pub fn dimensionless(&self) -> Option<Dimensionless> {
        let (b, period, alpha) = self.oscillation()?;
        Some(Dimensionless::of(
            self.geometry()?,
            self.remanence,
            b,
            self.youngs_modulus,
            self.viscosity,
            period,
            alpha,
        ))
    }

    /// The fluid of the coupled solve (μ and the BEM quadrature), which the post-processing
    /// ([`super::swimmer_post`]) uses too.
    pub fn fluid(&self) -> Fluid {
        Fluid {
            viscosity: self.viscosity,
            bem: self.bem,
        }
    }

    /// The protocol cut off at `t_end` (s): phases after it dropped, the one across it
    /// shortened. For short test runs.
    pub fn truncate(&mut self, t_end: f64) {
        self.protocol = self.protocol.truncated(t_end);
    }

    /// The protocol cut `periods` periods into its first periodic phase (the phases before
    /// it kept): enough to fit V after the start-up transient. Unchanged without one.
    pub fn cut_to_periods(&mut self, periods: usize) {
        if let Some(end) = self.protocol.time_after_periods(periods) {
            self.truncate(end);
        }
    }
}

/// Largest number of steps a run may plan (ramp and hold steps plus periodic steps).
pub const MAX_SWIMMER_STEPS: usize = 1_000_000;
/// Most nodes a generated swimmer may have: the coupled solve holds dense 3N × 3N fluid
/// matrices and a dense tangent, about 0.4 kB·N² in all (3.6 GB at 3000; Table 1's mesh
/// has 169 nodes).
pub const MAX_SWIMMER_NODES: usize = 3000;
/// Largest `time.steps_per_period`.
pub const MAX_STEPS_PER_PERIOD: usize = 10_000;

/// A protocol that would take more than [`MAX_SWIMMER_STEPS`] steps: its ramp and hold
/// steps and its oscillation steps (f64: huge or infinite on an absurd protocol).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "the protocol must take at most {MAX_SWIMMER_STEPS} steps, got {}: {} ramp and hold steps \
     of time.ramp_dt = {ramp_dt:?} s and {} oscillation steps of T / time.steps_per_period",
    count(ramp_steps + periodic_steps),
    count(*ramp_steps),
    count(*periodic_steps)
)]
pub struct StepBudgetError {
    pub ramp_steps: f64,
    pub periodic_steps: f64,
    pub ramp_dt: f64,
}

impl StepBudgetError {
    /// Whether the ramp and hold phases plan more of the steps than the oscillations.
    pub fn ramps_dominate(&self) -> bool {
        self.ramp_steps >= self.periodic_steps
    }
}

/// A step count as text: whole below 1e15, else with an exponent.
pub fn count(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:.3e}")
    }
}

/// The largest |M_n|, |F_n| (Eq. 42) a run accepts: Table 1's are 100 and 20; at 1e8 one of
/// the three forces is a hundred million times another and the Newton solve works at the
/// edge of f64.
pub const MAX_DIMENSIONLESS: f64 = 1e8;

/// The shortest time step relative to the protocol's end: below it t + Δt loses more than
/// four digits of Δt to rounding.
pub const MIN_RELATIVE_DT: f64 = 1e-12;

/// Bytes of dense matrices per squared solved node N: H, K_f and the condensed tangent,
/// (3N)² f64 each, and the dense fallback tangent's share (the 0.4 kB·N² of
/// [`MAX_SWIMMER_NODES`]).
pub const DENSE_BYTES_PER_NODE2: f64 = 400.0;

/// What a run will be, known before it starts (`magswim run --dry-run`, the explorer's
/// cost line): the mesh, the unknowns, the steps, the memory of its dense matrices and
/// Eq. 42's numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunPlan {
    pub triangles: usize,
    pub nodes: usize,
    /// The nodes solved: the mirror half's when it is solved, else all.
    pub solved_nodes: usize,
    pub free_dofs: usize,
    pub planned_steps: usize,
    /// The protocol's end (s).
    pub t_end: f64,
    /// The body's length along y (mm).
    pub body_length: f64,
    /// The dense matrices of one step (bytes).
    pub memory_bytes: f64,
    pub dimensionless: Option<Dimensionless>,
}

impl SwimmerSpec {
    /// The run's plan: [`SwimmerSpec::check_runnable`], then the body, its mirror half and
    /// the model built as the run builds them, without solving.
    pub fn plan(&self) -> Result<RunPlan, TransientError> {
        self.check_runnable()
            .map_err(|e| TransientError::Setup(e.to_string()))?;
        let whole = self.shell_body()?;
        if whole
            .mesh
            .nodes
            .iter()
            .any(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(TransientError::Setup(
                "the body's mesh has coordinates that are not finite numbers".into(),
            ));
        }
        let half = mirror_half_of(self, &whole);
        let solved = half.as_ref().map(|h| half_body(&whole, h));
        let (model, _, body_length) =
            build_body(self, solved.as_ref().unwrap_or(&whole), half.is_some())?;
        let n = model.node_count() as f64;
        Ok(RunPlan {
            triangles: whole.mesh.triangles.len(),
            nodes: whole.mesh.nodes.len(),
            solved_nodes: model.node_count(),
            free_dofs: model.free_dofs(),
            planned_steps: self.planned_steps(),
            t_end: self.protocol.duration(),
            body_length,
            memory_bytes: DENSE_BYTES_PER_NODE2 * n * n,
            dimensionless: self.dimensionless(),
        })
    }
}

/// Why a valid spec would not make a sensible run ([`SwimmerSpec::check_runnable`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunnableError {
    #[error(transparent)]
    Steps(StepBudgetError),
    #[error(
        "the time step must be at least {MIN_RELATIVE_DT:e} of the protocol's end \
         ({t_end:e} s), got Δt = {dt:e} s ({})",
        if *periodic { "T / time.steps_per_period" } else { "time.ramp_dt" }
    )]
    StepTooShort { dt: f64, t_end: f64, periodic: bool },
    #[error(
        "{name} (Eq. 42) must be finite and at most {MAX_DIMENSIONLESS:e} in size, got {value:e}"
    )]
    Dimensionless { name: &'static str, value: f64 },
}

/// The record of a swimmer run.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SwimmerRun {
    pub steps: Vec<TimeStepReport>,
    /// Timers and counts per protocol phase.
    pub phase_stats: Vec<TransientStats>,
    /// The whole body's triangles and nodes, and the free DOFs solved.
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    /// Whether the x ≥ 0 half of the mirror-symmetric body was solved ([`mirror_half_of`]).
    pub mirror_half: bool,
    /// B + 2L (mm).
    pub body_length: f64,
    /// When the mid-surface first passed through itself, if it did (there is no contact
    /// model: the results after `first_time_s` are not physical).
    pub self_intersection: Option<SelfIntersection>,
    /// Wall time of the self-intersection tests after every step (s).
    pub self_intersection_check_s: f64,
    /// When a [`run_until`] stopped the run early (s), `None` when it ran to the end.
    pub stopped_at: Option<f64>,
}

impl SwimmerRun {
    /// The phases' timers and counts added up.
    pub fn totals(&self) -> TransientStats {
        let mut t = TransientStats::default();
        for s in &self.phase_stats {
            t.wall_time_s += s.wall_time_s;
            t.h_assembly_s += s.h_assembly_s;
            t.h_factor_s += s.h_factor_s;
            t.fluid_stiffness_s += s.fluid_stiffness_s;
            t.structure_assembly_s += s.structure_assembly_s;
            t.newton_solve_s += s.newton_solve_s;
            t.steps += s.steps;
            t.newton_iterations += s.newton_iterations;
            t.step_cuts += s.step_cuts;
            t.predictor_failures += s.predictor_failures;
        }
        t
    }

    /// The largest net fluid force over the steps (N), and the same relative to the largest
    /// nodal fluid force of its step.
    pub fn max_net_fluid_force(&self) -> (f64, f64) {
        self.steps.iter().fold((0.0, 0.0), |(a, r), s| {
            let rel = if s.max_nodal_fluid_force > 0.0 {
                s.net_fluid_force / s.max_nodal_fluid_force
            } else {
                0.0
            };
            (a.max(s.net_fluid_force), r.max(rel))
        })
    }
}

/// The average swimming velocity: the fit and the points it went through.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SwimVelocity {
    /// dz/dt (mm/s): negative for protocol A.
    pub mm_per_s: f64,
    /// The periodic points (t in s, z in mm) of the fit.
    pub points: Vec<[f64; 2]>,
}

/// The least-squares slope of the tracked z through the protocol's periodic points, after
/// skipping the first `skip_periods` of each oscillation (z interpolated linearly between
/// step ends when a point is not one). `None` with fewer than two points.
pub fn swimming_velocity(
    steps: &[TimeStepReport],
    protocol: &Protocol,
    skip_periods: usize,
) -> Option<SwimVelocity> {
    let last = steps.last()?;
    let points: Vec<[f64; 2]> = protocol
        .periodic_times_until(skip_periods, last.time)
        .iter()
        .filter_map(|&t| z_at(steps, t).map(|z| [t, z]))
        .collect();
    if points.len() < 2 {
        return None;
    }
    Some(SwimVelocity {
        mm_per_s: least_squares_slope(&points),
        points,
    })
}

/// The least-squares slope dz/dt of the points (t, z) (at least two, distinct t).
pub fn least_squares_slope(points: &[[f64; 2]]) -> f64 {
    let n = points.len() as f64;
    let (mt, mz) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p[0] - mt) * (p[1] - mz), b + (p[0] - mt).powi(2))
    });
    sxy / sxx
}

/// The tracked z at time `t` (s), linear between step ends (within 1e-9 s of the last).
fn z_at(steps: &[TimeStepReport], t: f64) -> Option<f64> {
    let eps = 1e-9 * t.abs().max(1.0);
    let i = steps.iter().position(|s| s.time >= t - eps)?;
    let s1 = &steps[i];
    if (s1.time - t).abs() <= eps || i == 0 {
        return ((s1.time - t).abs() <= eps).then_some(s1.tracked[2]);
    }
    let s0 = &steps[i - 1];
    let w = (t - s0.time) / (s1.time - s0.time);
    Some(s0.tracked[2] + w * (s1.tracked[2] - s0.tracked[2]))
}

/// The largest angle (rad) between a magnetized element's current magnetization m (Eq. 34)
/// and the field b: 0 when every magnetic segment is aligned with the field; `None` without
/// a field or magnetic elements.
pub fn max_misalignment(model: &ShellModel) -> Option<f64> {
    let b = model.field();
    if b.norm() == 0.0 {
        return None;
    }
    magnetization_directions(model)
        .iter()
        .map(|(_, m)| m.angle(&b))
        .reduce(f64::max)
}

/// Builds the model of the body: hinged, magnetized, clamped where asked (a swimmer is
/// free-floating); and the tracked node and body length.
pub fn build(spec: &SwimmerSpec) -> Result<(ShellModel, usize, f64), TransientError> {
    build_body(spec, &spec.shell_body()?, false)
}

/// [`build`] for `body`; with `mirror` the body is the x ≥ 0 half of a mirror-symmetric one
/// ([`half_body`]) and the model carries the symmetry conditions on the plane
/// ([`ShellModel::mirror_half`]).
fn build_body(
    spec: &SwimmerSpec,
    body: &ShellBody,
    mirror: bool,
) -> Result<(ShellModel, usize, f64), TransientError> {
    let setup = |e: &dyn std::fmt::Display| TransientError::Setup(e.to_string());
    let mut model = ShellModel::new(
        body.mesh.clone(),
        Material::new(spec.youngs_modulus, spec.poisson_ratio),
        body.thickness,
        &body.hinges,
    )
    .map_err(|e| setup(&e))?;
    let mut fixed: Vec<usize> = body
        .clamped_nodes
        .iter()
        .flat_map(|&n| model.node_dofs(n))
        .collect();
    if mirror {
        fixed.extend(model.mirror_half().map_err(|e| setup(&e))?);
        fixed.sort_unstable();
        fixed.dedup();
    }
    model.set_fixed(&fixed).map_err(|e| setup(&e))?;
    for region in &body.magnetic {
        magnetize(&mut model, &region.elements, region.m0, spec.remanence)
            .map_err(|e| setup(&format!("magnetic region '{}': {e}", region.name)))?;
    }
    Ok((model, body.tracked_node, body.body_length))
}

/// A run's state at the end of its first `phases` phases: where runs that share those
/// phases (a frequency sweep's points share phase I) start instead of repeating them.
#[derive(Clone)]
pub struct Checkpoint {
    /// The phases run (the prefix of the protocol a run must share to start here).
    pub phases: Vec<Phase>,
    /// The model's state after them.
    pub state: Snapshot,
    /// Their last step, which the next phase's BDF2 continues from.
    pub history: Option<StepHistory>,
    /// Their steps and statistics.
    pub steps: Vec<TimeStepReport>,
    pub phase_stats: Vec<TransientStats>,
    /// Their self-intersection record and its tests' wall time (s).
    pub self_intersection: Option<SelfIntersection>,
    pub self_intersection_check_s: f64,
    /// Whether the state is of the mirror half ([`SwimmerRun::mirror_half`]).
    pub mirror_half: bool,
}

/// Whether a run of `spec` solves the mirror half of its body ([`mirror_half_of`]).
pub fn solves_mirror_half(spec: &SwimmerSpec) -> bool {
    spec.shell_body()
        .ok()
        .and_then(|b| mirror_half_of(spec, &b))
        .is_some()
}

impl Checkpoint {
    /// Whether `spec` starts with this checkpoint's phases and differs from `base` (the
    /// spec the checkpoint was run from) in nothing but its later phases; the steps per
    /// period and the skipped periods, which no phase without a period uses, may differ
    /// when none of the checkpoint's phases is periodic (the error estimate's time
    /// companions share phase I so).
    pub fn fits(&self, base: &SwimmerSpec, spec: &SwimmerSpec) -> bool {
        let n = self.phases.len();
        let periodic = self.phases.iter().any(Phase::is_periodic);
        let prefix = |s: &SwimmerSpec| {
            let mut p = s.with_phases(n);
            if !periodic {
                p.time.steps_per_period = 1;
                p.time.skip_periods = 0;
            }
            p
        };
        spec.protocol.phases.get(..n) == Some(&self.phases[..])
            && prefix(base) == prefix(spec)
            && solves_mirror_half(spec) == self.mirror_half
    }
}

/// Runs the first `phases` phases of `spec` and keeps the state (every step still goes to
/// `progress`).
pub fn run_prefix(
    spec: &SwimmerSpec,
    phases: usize,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<Checkpoint, TransientError> {
    let mut prefix = spec.clone();
    prefix.protocol.phases.truncate(phases);
    let mut end = None;
    let run = run_phases(
        &prefix,
        None,
        progress,
        &mut |_| false,
        &mut |m, h| end = Some((m.snapshot(), h.cloned())),
        cancel,
        None,
    )?;
    let (state, history) =
        end.ok_or_else(|| TransientError::Setup("a checkpoint needs at least one phase".into()))?;
    Ok(Checkpoint {
        phases: prefix.protocol.phases,
        state,
        history,
        steps: run.steps,
        phase_stats: run.phase_stats,
        self_intersection: run.self_intersection,
        self_intersection_check_s: run.self_intersection_check_s,
        mirror_half: run.mirror_half,
    })
}

/// Runs the protocol phase by phase; `progress` sees every converged step with the model
/// in its state at the step's end. Each step's shape is tested for self-intersection
/// ([`SwimmerRun::self_intersection`]), which is recorded but does not stop the run.
pub fn run(
    spec: &SwimmerSpec,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<SwimmerRun, TransientError> {
    run_phases(
        spec,
        None,
        progress,
        &mut |_| false,
        &mut |_, _| {},
        cancel,
        None,
    )
}

/// [`run`], telling `activity` what each step is doing while it runs (the explorer's status
/// line on a slow step).
pub fn run_watched(
    spec: &SwimmerSpec,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
    activity: &StepActivity,
) -> Result<SwimmerRun, TransientError> {
    let never = &mut |_: &TimeStepReport| false;
    run_phases(
        spec,
        None,
        progress,
        never,
        &mut |_, _| {},
        cancel,
        Some(activity),
    )
}

/// Runs `spec` (from `start` when given, see [`run_from`]) until `stop` says so after a
/// converged step: the run then ends there and comes back whole, its steps, statistics and
/// self-intersection record up to that step, with [`SwimmerRun::stopped_at`] set. A campaign
/// stops a point this way once its velocity has settled.
pub fn run_until(
    spec: &SwimmerSpec,
    start: Option<&Checkpoint>,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    stop: &mut dyn FnMut(&TimeStepReport) -> bool,
    cancel: &AtomicBool,
) -> Result<SwimmerRun, TransientError> {
    if let Some(c) = start {
        check_start(spec, c)?;
    }
    run_phases(spec, start, progress, stop, &mut |_, _| {}, cancel, None)
}

/// Runs `spec` from `start` (its phases, state, steps and statistics taken as run; `spec`
/// must begin with the same phases, see [`Checkpoint::fits`]): only the later phases are
/// solved, and `progress` sees only their steps. Equals [`run`] to round-off.
pub fn run_from(
    spec: &SwimmerSpec,
    start: &Checkpoint,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<SwimmerRun, TransientError> {
    check_start(spec, start)?;
    run_phases(
        spec,
        Some(start),
        progress,
        &mut |_| false,
        &mut |_, _| {},
        cancel,
        None,
    )
}

/// A run may start from a checkpoint only if it begins with the checkpoint's phases.
fn check_start(spec: &SwimmerSpec, start: &Checkpoint) -> Result<(), TransientError> {
    let n = start.phases.len();
    if spec.protocol.phases.get(..n) != Some(&start.phases[..]) {
        return Err(TransientError::Setup(
            "the run does not begin with the checkpoint's phases".into(),
        ));
    }
    Ok(())
}

/// The phases of `spec` after those of `start` (all without one), until `stop` says so after
/// a step; `at_end` sees the model and its last step after the last phase; `activity`, when
/// given, what each step is doing while it runs.
#[allow(clippy::too_many_arguments)]
fn run_phases(
    spec: &SwimmerSpec,
    start: Option<&Checkpoint>,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    stop: &mut dyn FnMut(&TimeStepReport) -> bool,
    at_end: &mut dyn FnMut(&ShellModel, Option<&StepHistory>),
    cancel: &AtomicBool,
    activity: Option<&StepActivity>,
) -> Result<SwimmerRun, TransientError> {
    spec.protocol
        .validate()
        .map_err(|e| TransientError::Setup(e.to_string()))?;
    if !(spec.time.ramp_dt.is_finite() && spec.time.ramp_dt > 0.0)
        || spec.time.steps_per_period == 0
    {
        return Err(TransientError::Setup(format!(
            "need ramp_dt > 0 (s) and steps_per_period ≥ 1 (got {} s, {})",
            spec.time.ramp_dt, spec.time.steps_per_period
        )));
    }
    spec.check_step_budget()
        .map_err(|e| TransientError::Setup(e.to_string()))?;
    let whole = spec.shell_body()?;
    let half = mirror_half_of(spec, &whole);
    let solved = half.as_ref().map(|h| half_body(&whole, h));
    let (mut model, tracked, body_length) =
        build_body(spec, solved.as_ref().unwrap_or(&whole), half.is_some())?;
    if let Some(c) = start {
        if c.mirror_half != half.is_some() {
            return Err(TransientError::Setup(
                "the checkpoint was solved on a different body (whole or mirror half)".into(),
            ));
        }
    }
    let field = |t: f64| spec.protocol.field_at(t);
    let fluid = spec.fluid();
    let mut out = SwimmerRun {
        elements: whole.mesh.triangles.len(),
        nodes: whole.mesh.nodes.len(),
        dofs: model.free_dofs(),
        mirror_half: half.is_some(),
        body_length,
        ..Default::default()
    };
    let mut monitor = Monitor::new(&whole.mesh);
    // with the half solved, the whole body's model that progress sees
    let mut display = match &half {
        Some(h) => {
            let (whole_model, _, _) = build_body(spec, &whole, false)?;
            let view = whole_model.mirror_view(&model, h);
            Some((whole_model, view))
        }
        None => None,
    };
    let mut t0 = 0.0;
    let mut skip = 0;
    // BDF2 carries on from one phase into the next with variable steps
    let mut history = None;
    if let Some(c) = start {
        model.restore(&c.state);
        history.clone_from(&c.history);
        out.steps = c.steps.clone();
        out.phase_stats = c.phase_stats.clone();
        monitor.resume(c.self_intersection.clone(), c.self_intersection_check_s);
        t0 = c.phases.iter().map(Phase::duration).sum();
        skip = c.phases.len();
    }
    let loads = LoadCase::default();
    // the solver's stop flag: the caller's cancel, or `stop` after a step
    let halt = AtomicBool::new(cancel.load(Ordering::Relaxed));
    for phase in &spec.protocol.phases[skip..] {
        let t1 = t0 + phase.duration();
        let dt = spec.phase_dt(phase);
        let opts = TimeOptions {
            dt,
            t_start: t0,
            t_end: t1,
            min_dt: dt * 1e-4,
            newton: spec.newton.clone(),
            scheme: spec.time.scheme,
            predictor: if phase.is_periodic() && spec.time.periodic_predictor {
                Predictor::Periodic {
                    steps: spec.time.steps_per_period,
                }
            } else {
                Predictor::Previous
            },
        };
        let mut steps = Vec::new();
        let step0 = out.steps.len();
        let stats = solve_transient(
            &mut model,
            &loads,
            &field,
            Some(&fluid),
            &opts,
            tracked,
            &mut history,
            &mut |r, m| {
                let mut r = r.clone();
                r.step += step0;
                // the callers see the whole body, the half's state mirrored onto it
                let shown = match display.as_mut() {
                    Some((whole_model, view)) => {
                        whole_model.show_mirrored(m, view);
                        &*whole_model
                    }
                    None => m,
                };
                monitor.observe(r.time, &shown.x);
                progress(&r, shown);
                if stop(&r) {
                    out.stopped_at = Some(r.time);
                }
                if out.stopped_at.is_some() || cancel.load(Ordering::Relaxed) {
                    halt.store(true, Ordering::Relaxed);
                }
                steps.push(r);
            },
            // the caller's flag too, which the solver sees inside a step
            &[&halt, cancel],
            activity,
        );
        out.steps.extend(steps);
        match stats {
            Err(TransientError::Cancelled { .. }) if out.stopped_at.is_some() => break,
            stats => out.phase_stats.push(stats?),
        }
        t0 = t1;
    }
    at_end(&model, history.as_ref());
    out.self_intersection = monitor.record().cloned();
    out.self_intersection_check_s = monitor.cost_s();
    Ok(out)
}
