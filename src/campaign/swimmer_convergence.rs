//! Convergence of the swimming velocity (design notes §2: "the paper gives no time step;
//! choose it by a convergence study"): the paper's swimmer under protocol A, refined in the
//! time step (steps per field period, the ramp step halved alike) and in the mesh (cells
//! along and across the arms), each run to the end of the protocol.

use super::runner::{run_rows, RowJob};
use crate::scene::swimmer::{self, swimming_velocity, BodySource, SwimmerSpec};
use crate::solver::coupled::{TimeScheme, TransientError, TransientStats};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

/// One run of a study.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConvergenceRow {
    pub scheme: TimeScheme,
    pub steps_per_period: usize,
    /// Phase I step (s).
    pub ramp_dt: f64,
    pub arm_divisions_length: usize,
    pub arm_divisions_width: usize,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    /// Average swimming velocity (mm/s).
    pub velocity_mm_per_s: f64,
    /// |V − V_previous| / |V| against the previous (coarser) row; `None` on the first.
    pub change: Option<f64>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub step_cuts: usize,
    /// Wall time of the run (s) and its split.
    pub wall_time_s: f64,
    pub timing: TransientStats,
    /// max over steps of |Σ f_f| / max_k |f_f,k|.
    pub max_net_force_ratio: f64,
}

/// The mesh of one level: cells along the arm, across the arm, across and along the middle
/// piece.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MeshLevel {
    pub arm_length: usize,
    pub arm_width: usize,
    pub middle_width: usize,
    pub middle_length: usize,
}

/// The mesh study's levels, on the default mesh's family (6 cells across each arm, graded
/// towards every free edge at the base's `edge_grading`, 2 by default): the default's 20
/// cells along the arm in the middle, halved along the arm below it, doubled along it above,
/// and then doubled across (12 across, a 4 × 8 middle piece). On the graded family V
/// converges monotonically along the arm at an observed order of about 2
/// (docs/validation.md, "Graded arm meshes").
pub const MESH_LEVELS: [MeshLevel; 4] = [
    MeshLevel {
        arm_length: 10,
        arm_width: 6,
        middle_width: 2,
        middle_length: 4,
    },
    MeshLevel {
        arm_length: 20,
        arm_width: 6,
        middle_width: 2,
        middle_length: 4,
    },
    MeshLevel {
        arm_length: 40,
        arm_width: 6,
        middle_width: 2,
        middle_length: 4,
    },
    MeshLevel {
        arm_length: 20,
        arm_width: 12,
        middle_width: 4,
        middle_length: 8,
    },
];

/// Runs `spec` to its end and records the velocity and costs.
pub fn measure(
    spec: &SwimmerSpec,
    progress: &mut dyn FnMut(usize, f64, f64),
) -> Result<ConvergenceRow, TransientError> {
    let planned = spec.planned_steps();
    let run = swimmer::run(
        spec,
        &mut |r, _| progress(planned, r.time, r.tracked[2]),
        &AtomicBool::new(false),
    )?;
    let v = swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods)
        .ok_or_else(|| TransientError::Setup("fewer than two periodic points".into()))?;
    let timing = run.totals();
    let (ad_l, ad_w) = match &spec.body {
        BodySource::Generator(g) => (g.arm_divisions_length, g.arm_divisions_width),
        BodySource::Body(_) => (0, 0),
    };
    Ok(ConvergenceRow {
        scheme: spec.time.scheme,
        steps_per_period: spec.time.steps_per_period,
        ramp_dt: spec.time.ramp_dt,
        arm_divisions_length: ad_l,
        arm_divisions_width: ad_w,
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        velocity_mm_per_s: v.mm_per_s,
        change: None,
        steps: timing.steps,
        newton_iterations: timing.newton_iterations,
        step_cuts: timing.step_cuts,
        wall_time_s: timing.wall_time_s,
        max_net_force_ratio: run.max_net_fluid_force().1,
        timing,
    })
}

/// Fills each row's `change` against the row before it.
fn relative_changes(rows: &mut [ConvergenceRow]) {
    for k in 1..rows.len() {
        let (prev, cur) = (rows[k - 1].velocity_mm_per_s, rows[k].velocity_mm_per_s);
        rows[k].change = Some(((cur - prev) / cur).abs());
    }
}

/// Reports a run's progress: the spec, its planned steps, t (s) and z (mm) after each step.
pub type Progress<'a> = dyn FnMut(&SwimmerSpec, usize, f64, f64) + Send + 'a;

/// The time-step study: `base` with each number of steps per period, the ramp step scaled
/// alike (`base.time.ramp_dt` belongs to `base.time.steps_per_period`).
pub fn dt_convergence(
    base: &SwimmerSpec,
    steps_per_period: &[usize],
    progress: &mut Progress<'_>,
    done: &mut (dyn FnMut(&ConvergenceRow) + Send),
) -> Result<Vec<ConvergenceRow>, TransientError> {
    let specs = steps_per_period.iter().map(|&n| {
        let mut spec = base.clone();
        spec.time.steps_per_period = n;
        spec.time.ramp_dt = base.time.ramp_dt * base.time.steps_per_period as f64 / n.max(1) as f64;
        spec
    });
    measure_all(specs.collect(), progress, done)
}

/// The mesh study: `base` (a generator body) at each level.
pub fn mesh_convergence(
    base: &SwimmerSpec,
    levels: &[MeshLevel],
    progress: &mut Progress<'_>,
    done: &mut (dyn FnMut(&ConvergenceRow) + Send),
) -> Result<Vec<ConvergenceRow>, TransientError> {
    let BodySource::Generator(geometry) = &base.body else {
        return Err(TransientError::Setup(
            "the mesh study needs a generator body".into(),
        ));
    };
    let specs = levels.iter().map(|level| {
        let mut g = geometry.clone();
        g.arm_divisions_length = level.arm_length;
        g.arm_divisions_width = level.arm_width;
        g.middle_divisions_width = level.middle_width;
        g.middle_divisions_length = level.middle_length;
        SwimmerSpec {
            body: BodySource::Generator(g),
            ..base.clone()
        }
    });
    measure_all(specs.collect(), progress, done)
}

/// Runs each spec in turn (coarse to fine) through the campaign runner and fills in the
/// changes between rows.
fn measure_all(
    specs: Vec<SwimmerSpec>,
    progress: &mut Progress<'_>,
    done: &mut (dyn FnMut(&ConvergenceRow) + Send),
) -> Result<Vec<ConvergenceRow>, TransientError> {
    let progress = Mutex::new(progress);
    let jobs: Vec<RowJob<'_, ConvergenceRow, TransientError>> = specs
        .iter()
        .map(|spec| {
            let progress = &progress;
            let job = move || {
                measure(spec, &mut |p, t, z| {
                    if let Ok(mut f) = progress.lock() {
                        f(spec, p, t, z);
                    }
                })
            };
            Box::new(job) as RowJob<'_, ConvergenceRow, TransientError>
        })
        .collect();
    let mut rows = run_rows(jobs, done)?;
    relative_changes(&mut rows);
    Ok(rows)
}
