//! Speed against error (issue 6, item 5): a preset run over mesh levels × time-step levels,
//! each run's quantity of interest compared with the finest run, with a Richardson
//! extrapolation where three levels refine by a constant ratio, and with an exact solution
//! where one exists; the Pareto front of wall time against error picks the settings worth
//! running.
//!
//! The levels double the preset's own resolution keys around their values (so the preset's
//! default settings are a point of the grid):
//! - swimmer: `geometry.arm_divisions_length` (mesh) and `time.steps_per_period` with
//!   `time.ramp_dt` scaled alike (time), over a protocol cut to [`SWIMMER_PERIODS`] periods of
//!   its first oscillation; quantity: the swimming velocity V (mm/s);
//! - cantilever: `mesh.nx` (mesh) and the load steps `steps` (time); quantity: the tip
//!   displacement (u_x, u_z) at the end of loading, against the roll-up's exact solution
//!   (Eqs. 46–47) and the shell model's own closed form;
//! - resistance: body 0's `subdivisions` (icospheres) or `n` (cube spheres, plates), no time
//!   levels; quantity: the force on body 0, against Stokes' law 6πμaU for one sphere.

use super::swimmer_convergence::measure;
use super::validate::{end_moment_shell_tip, end_moment_tip};
use crate::scene::cantilever;
use crate::scene::swimmer::SwimmerSpec;

use super::runner::{self, Job, Jobs, Point, PointRecord, SceneMeasure};
use crate::preset::{
    BodyMesh, CantileverPreset, Preset, PresetError, ResistancePreset, Scene, ShellPreset,
    SwimmerPreset,
};
use crate::scene::cantilever::EndLoad;
use crate::scene::shell::{self, Analysis};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Oscillation periods of a swimmer convergence run: the start-up transient (the preset's
/// `skip_periods`, 2 for the paper's) and four periods to fit V over.
pub const SWIMMER_PERIODS: usize = 6;

/// Most levels along one axis.
pub const MAX_LEVELS: usize = 6;

/// Differences below this fraction of the quantity's scale are round-off and Newton
/// tolerance, not discretisation error: an axis whose levels differ by less is converged.
const NOISE: f64 = 1e-8;

/// What stops a convergence study.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// A bad level count or a preset whose resolution cannot be refined.
    #[error("{0}")]
    Levels(String),
    /// A level's preset did not validate (a level too fine, a bad `--set`).
    #[error("at {level}")]
    Preset {
        level: String,
        #[source]
        source: PresetError,
    },
    /// A run failed.
    #[error("run {level} failed: {message}")]
    Run { level: String, message: String },
}

impl ConvergenceError {
    /// Whether the input is at fault (bad levels, bad preset), not the solver.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            ConvergenceError::Levels(_) | ConvergenceError::Preset { .. }
        )
    }
}

/// One level along one axis: its label, the preset overrides that set it, and its
/// resolution value (cells, steps; larger is finer), whose ratio between levels gives the
/// refinement ratio.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Level {
    pub label: String,
    pub overrides: Vec<String>,
    pub value: f64,
}

/// The levels of a study, coarse to fine along each axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    pub scene: Scene,
    /// The preset keys each axis sets.
    pub mesh_key: String,
    pub time_key: String,
    pub mesh: Vec<Level>,
    pub time: Vec<Level>,
    /// The preset's own (default) level on each axis.
    pub default: (usize, usize),
    /// The quantity of interest, with its unit.
    pub quantity: String,
}

/// `n` doubling levels of an integer key around `base`: `base / 2^down … ` (as far down as
/// `base` divides, at least 1), so that `base` itself is level `down` when it divides.
fn doubling(base: usize, down: u32, n: usize) -> (Vec<usize>, usize) {
    doubling_where(base, down, n, |_| true)
}

/// [`doubling`], the coarsest level also satisfying `ok`.
fn doubling_where(
    base: usize,
    down: u32,
    n: usize,
    ok: impl Fn(usize) -> bool,
) -> (Vec<usize>, usize) {
    let down = (0..=down)
        .rev()
        .find(|&d| base.is_multiple_of(1 << d) && base >> d >= 1 && ok(base >> d))
        .unwrap_or(0);
    let start = base >> down;
    ((0..n).map(|k| start << k).collect(), down as usize)
}

fn count_error(axis: &str, n: usize, max: usize) -> ConvergenceError {
    ConvergenceError::Levels(format!(
        "'--{axis}-levels' must be an integer in 1..={max} for this preset, got {n}"
    ))
}

/// Plans the levels of `preset` (already with the user's `--set`): `mesh_levels` and
/// `time_levels` levels (time levels must be 1 for a resistance scene).
pub fn plan(
    preset: &Preset,
    mesh_levels: usize,
    time_levels: usize,
) -> Result<Plan, ConvergenceError> {
    if !(1..=MAX_LEVELS).contains(&mesh_levels) {
        return Err(count_error("mesh", mesh_levels, MAX_LEVELS));
    }
    if !(1..=MAX_LEVELS).contains(&time_levels) {
        return Err(count_error("dt", time_levels, MAX_LEVELS));
    }
    match preset {
        Preset::Swimmer(p) => Ok(swimmer_plan(p, mesh_levels, time_levels)),
        Preset::Cantilever(p) => Ok(cantilever_plan(p, mesh_levels, time_levels)),
        Preset::Resistance(p) => {
            if time_levels != 1 {
                return Err(count_error("dt", time_levels, 1));
            }
            resistance_plan(p, mesh_levels)
        }
        Preset::Shell(p) => shell_plan(p, mesh_levels, time_levels),
    }
}

/// Shell: a generator's cells in both directions, doubled together (the preset's at level
/// 2, as far as both divide; with one level, the preset's), and the load steps (nonlinear;
/// every level a multiple of the checks' load levels); quantity: the values its reference
/// checks read, else the first point's displacement at the full load.
fn shell_plan(
    p: &ShellPreset,
    mesh_levels: usize,
    time_levels: usize,
) -> Result<Plan, ConvergenceError> {
    let (Some(nx), Some(ny)) = (p.mesh.nx, p.mesh.ny) else {
        return Err(ConvergenceError::Levels(
            "the shell's mesh is a gmsh file, which has no resolution key to refine; use a \
             generator (mesh.kind = \"rectangle\" or \"cylinder\")"
                .into(),
        ));
    };
    if p.analysis == Analysis::Linear && time_levels != 1 {
        return Err(count_error("dt", time_levels, 1));
    }
    let deepest = if mesh_levels == 1 { 0 } else { 2u32 };
    let down = (0..=deepest)
        .rev()
        .find(|&d| nx.is_multiple_of(1 << d) && ny.is_multiple_of(1 << d))
        .unwrap_or(0);
    let mesh = (0..mesh_levels)
        .map(|k| {
            let (x, y) = ((nx >> down) << k, (ny >> down) << k);
            Level {
                label: format!("{x} × {y}"),
                overrides: vec![format!("mesh.nx={x}"), format!("mesh.ny={y}")],
                value: x as f64,
            }
        })
        .collect();
    let (time, time_default) = match p.analysis {
        Analysis::Linear => (
            vec![Level {
                label: "linear".into(),
                overrides: Vec::new(),
                value: 1.0,
            }],
            0,
        ),
        Analysis::Nonlinear => {
            // a single level is the preset's; every level stops at the checks' load levels
            let down = if time_levels == 1 { 0 } else { 2 };
            let (steps, d) = doubling_where(p.steps, down, time_levels, |s| {
                p.checks.iter().all(|c| {
                    ((c.load_factor * s as f64) - (c.load_factor * s as f64).round()).abs() < 1e-9
                })
            });
            (integer_levels("steps", &steps, " steps"), d)
        }
    };
    let quantity = if p.checks.is_empty() {
        "first point's displacement (mm)".to_string()
    } else {
        let names: Vec<String> = p
            .checks
            .iter()
            .map(|c| format!("{} {:?} ({})", c.point, c.quantity, c.quantity.unit()).to_lowercase())
            .collect();
        names.join(", ")
    };
    Ok(Plan {
        scene: Scene::Shell,
        mesh_key: "mesh.nx, mesh.ny".into(),
        time_key: if p.analysis == Analysis::Linear {
            "-".into()
        } else {
            "steps".into()
        },
        mesh,
        time,
        default: (down as usize, time_default),
        quantity,
    })
}

/// Integer levels of `key` as overrides.
fn integer_levels(key: &str, values: &[usize], unit: &str) -> Vec<Level> {
    values
        .iter()
        .map(|&v| Level {
            label: format!("{v}{unit}"),
            overrides: vec![format!("{key}={v}")],
            value: v as f64,
        })
        .collect()
}

/// Swimmer: arm cells along the arm (the paper's 20 at level 1), steps per period (the
/// preset's 32 at level 2) with the phase I step scaled alike, so Δt halves everywhere.
fn swimmer_plan(p: &SwimmerPreset, mesh_levels: usize, time_levels: usize) -> Plan {
    let (cells, mesh_default) = doubling(p.geometry.arm_divisions_length, 1, mesh_levels);
    let (steps, time_default) = doubling(p.time.steps_per_period, 2, time_levels);
    let time = steps
        .iter()
        .map(|&n| {
            let ramp_dt = p.time.ramp_dt * p.time.steps_per_period as f64 / n as f64;
            Level {
                label: format!("{n}/T, ramp {ramp_dt}"),
                overrides: vec![
                    format!("time.steps_per_period={n}"),
                    format!("time.ramp_dt={ramp_dt:?}"),
                ],
                value: n as f64,
            }
        })
        .collect();
    Plan {
        scene: Scene::Swimmer,
        mesh_key: "geometry.arm_divisions_length".into(),
        time_key: "time.steps_per_period (time.ramp_dt alike)".into(),
        mesh: integer_levels(
            "geometry.arm_divisions_length",
            &cells,
            &format!(" × {}", p.geometry.arm_divisions_width),
        ),
        time,
        default: (mesh_default, time_default),
        quantity: "V (mm/s)".into(),
    }
}

/// Cantilever: cells along the strip (the preset's 128 at level 3) and load steps (the
/// preset's 100 at level 2).
fn cantilever_plan(p: &CantileverPreset, mesh_levels: usize, time_levels: usize) -> Plan {
    let (nx, mesh_default) = doubling(p.mesh.nx, 3, mesh_levels);
    let (steps, time_default) = doubling(p.steps, 2, time_levels);
    Plan {
        scene: Scene::Cantilever,
        mesh_key: "mesh.nx".into(),
        time_key: "steps".into(),
        mesh: integer_levels("mesh.nx", &nx, &format!(" × {}", p.mesh.ny)),
        time: integer_levels("steps", &steps, " steps"),
        default: (mesh_default, time_default),
        quantity: "tip (u_x, u_z) (mm)".into(),
    }
}

/// Resistance: body 0's icosphere subdivisions (each halves the element size) or cube-sphere
/// and plate divisions or disk rings (doubled); a gmsh body cannot be refined.
fn resistance_plan(p: &ResistancePreset, mesh_levels: usize) -> Result<Plan, ConvergenceError> {
    let Some(body) = p.bodies.first() else {
        return Err(ConvergenceError::Levels("the preset has no bodies".into()));
    };
    let subdivided = |base: usize| {
        // an icosphere level k has edges ∝ 2^−k: two levels below the preset's, as far as 0
        let start = base.saturating_sub(2);
        let key = "bodies.0.mesh.subdivisions";
        let levels: Vec<Level> = (0..mesh_levels)
            .map(|k| Level {
                label: format!("level {}", start + k),
                overrides: vec![format!("{key}={}", start + k)],
                value: (1usize << (start + k)) as f64,
            })
            .collect();
        (key, levels, base - start)
    };
    let doubled_at = |key: &'static str, base: usize, unit: &str| {
        let (n, default) = doubling(base, 2, mesh_levels);
        (key, integer_levels(key, &n, unit), default)
    };
    let doubled = |base: usize| doubled_at("bodies.0.mesh.n", base, " per side");
    let (key, mesh, default) = match &body.mesh {
        BodyMesh::Icosphere(m) => subdivided(m.subdivisions),
        BodyMesh::PerturbedSphere(m) => subdivided(m.subdivisions),
        BodyMesh::GradedSphere(m) => subdivided(m.subdivisions),
        BodyMesh::CubeSphere(m) => doubled(m.n),
        BodyMesh::Plate(m) => doubled(m.n),
        BodyMesh::Disk(m) => doubled_at("bodies.0.mesh.rings", m.rings, " rings"),
        BodyMesh::Gmsh(_) => {
            return Err(ConvergenceError::Levels(
                "body 0 is a gmsh mesh, which has no resolution key to refine".into(),
            ))
        }
    };
    Ok(Plan {
        scene: Scene::Resistance,
        mesh_key: key.into(),
        time_key: "-".into(),
        mesh,
        time: vec![Level {
            label: "-".into(),
            overrides: Vec::new(),
            value: 1.0,
        }],
        default: (default, 0),
        quantity: "force on body 0 (N)".into(),
    })
}

/// One run of the grid.
#[derive(Clone, Debug, Serialize)]
pub struct Run {
    pub mesh_level: usize,
    pub time_level: usize,
    pub mesh: String,
    pub time: String,
    /// The quantity of interest (V; the tip (u_x, u_z); the force).
    pub value: Vec<f64>,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub steps: usize,
    pub newton_iterations: usize,
    /// The run's own wall time (s), from reading its preset to its quantity.
    pub wall_time_s: f64,
    /// |q − q_finest| / scale.
    pub error_vs_finest: f64,
    /// |q − q_Richardson| / scale, where the extrapolation exists.
    pub error_vs_richardson: Option<f64>,
    /// |q − q_exact| / scale against each of the study's exact solutions.
    pub error_vs_exact: Vec<f64>,
    /// (|E_mesh| + |E_time|) / scale ([`separated_errors`]): the run's mesh and time-step
    /// errors estimated apart and added, so that two errors of opposite sign cannot make a
    /// coarse run look accurate.
    pub error_separated: Option<f64>,
    /// The error the front is drawn with: the first exact one, else the separated one, else
    /// against the finest.
    pub error: f64,
    pub on_front: bool,
    pub is_default: bool,
    pub is_finest: bool,
}

/// An exact solution of the study's quantity.
#[derive(Clone, Debug, Serialize)]
pub struct Exact {
    pub name: String,
    pub value: Vec<f64>,
}

/// Richardson extrapolation from three levels refined by `ratio` (coarse, medium, fine):
/// with q(h) = q* + C h^p, the differences shrink by r^p, so
/// p = ln(|q_m − q_c| / |q_f − q_m|) / ln r and q* = q_f + (q_f − q_m) / (r^p − 1).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Richardson {
    pub order: f64,
    pub ratio: f64,
    pub extrapolated: Vec<f64>,
}

/// The Richardson estimate from three levels, `None` when the differences do not shrink
/// monotonically in one direction (no asymptotic range) or the order is outside (0, 8].
pub fn richardson(coarse: &[f64], medium: &[f64], fine: &[f64], ratio: f64) -> Option<Richardson> {
    let d1: Vec<f64> = medium.iter().zip(coarse).map(|(m, c)| m - c).collect();
    let d2: Vec<f64> = fine.iter().zip(medium).map(|(f, m)| f - m).collect();
    let (n1, n2) = (norm(&d1), norm(&d2));
    let same_direction = d1.iter().zip(&d2).map(|(a, b)| a * b).sum::<f64>() > 0.0;
    if !(ratio > 1.0 && n2 > 0.0 && n2 < n1 && same_direction) {
        return None;
    }
    let order = (n1 / n2).ln() / ratio.ln();
    if !(order > 0.0 && order <= 8.0) {
        return None;
    }
    let factor = 1.0 / (ratio.powf(order) - 1.0);
    let extrapolated = fine.iter().zip(&d2).map(|(f, d)| f + d * factor).collect();
    Some(Richardson {
        order,
        ratio,
        extrapolated,
    })
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The refinement ratio of three consecutive levels, if constant (to 1e-9).
fn constant_ratio(levels: &[Level]) -> Option<f64> {
    let [a, b, c] = levels else {
        return None;
    };
    let (r1, r2) = (b.value / a.value, c.value / b.value);
    ((r1 - r2).abs() <= 1e-9 * r1).then_some(r1)
}

/// What the Richardson analysis of one axis found.
#[derive(Clone, Debug, Serialize)]
pub struct AxisEstimate {
    /// "richardson", "converged" (the levels agree to round-off), "single level", or why
    /// there is no estimate.
    pub status: String,
    pub order: Option<f64>,
    /// q* − q_finest along this axis (zero when converged or not refined).
    pub correction: Option<Vec<f64>>,
    /// |q_finest − q_next coarser| / scale along this axis: the size of its error when
    /// there is no order to extrapolate with.
    pub last_change: Option<f64>,
}

/// The estimate along one axis from the finest three levels of `values` (coarse to fine).
fn axis_estimate(levels: &[Level], values: &[&[f64]], scale: f64) -> AxisEstimate {
    let zero = || Some(vec![0.0; values.last().map_or(0, |v| v.len())]);
    let last_change = match values {
        [.., a, b] => Some(distance(a, b) / scale),
        _ => None,
    };
    let estimate = |status: &str, order, correction| AxisEstimate {
        status: status.into(),
        order,
        correction,
        last_change,
    };
    if values.len() < 2 {
        return estimate("single level: this axis is not refined", None, zero());
    }
    let diffs = values.windows(2).map(|w| distance(w[0], w[1]));
    if diffs.fold(0.0, f64::max) <= NOISE * scale {
        return estimate("converged: the levels agree to round-off", None, zero());
    }
    let n = values.len();
    if n < 3 {
        return estimate("two levels: no order estimate", None, None);
    }
    let Some(ratio) = constant_ratio(&levels[n - 3..]) else {
        return estimate(
            "the finest three levels refine by different ratios",
            None,
            None,
        );
    };
    match richardson(values[n - 3], values[n - 2], values[n - 1], ratio) {
        Some(r) => {
            let correction = r
                .extrapolated
                .iter()
                .zip(values[n - 1])
                .map(|(x, f)| x - f)
                .collect();
            estimate("richardson", Some(r.order), Some(correction))
        }
        None => estimate(
            "not in the asymptotic range (the differences do not shrink monotonically)",
            None,
            None,
        ),
    }
}

/// Each run's mesh and time-step errors estimated apart (the additive model q(m, t) ≈
/// q* + E_mesh(m) + E_time(t)): E_mesh(m) = q(m, finest t) − (q_finest + mesh correction),
/// E_time(t) = q(finest m, t) − (q_finest + time correction), the corrections Richardson's
/// where the axis has an order and zero otherwise; the error is (|E_mesh| + |E_time|) /
/// scale. Unlike |q − q*| it does not credit a coarse mesh whose error cancels a long time
/// step's. `None` without two levels on some axis (nothing to separate).
fn separated_errors(
    plan: &Plan,
    measured: &[(usize, usize, PointRecord)],
    mesh: &AxisEstimate,
    time: &AxisEstimate,
    scale: f64,
) -> Option<Vec<f64>> {
    let (nm, nt) = (plan.mesh.len(), plan.time.len());
    if (nm < 2 && nt < 2) || measured.len() != nm * nt {
        return None;
    }
    let value = |m: usize, t: usize| measured[m * nt + t].2.quantity.as_slice();
    let finest = value(nm - 1, nt - 1);
    let limit = |correction: &Option<Vec<f64>>| -> Vec<f64> {
        match correction {
            Some(c) => finest.iter().zip(c).map(|(f, d)| f + d).collect(),
            None => finest.to_vec(),
        }
    };
    let (mesh_limit, time_limit) = (limit(&mesh.correction), limit(&time.correction));
    let errors = (0..nm)
        .flat_map(|m| (0..nt).map(move |t| (m, t)))
        .map(|(m, t)| {
            let e_mesh = distance(value(m, nt - 1), &mesh_limit);
            let e_time = distance(value(nm - 1, t), &time_limit);
            (e_mesh + e_time) / scale
        })
        .collect();
    Some(errors)
}

/// q_finest plus the corrections of the axes that have one (the error terms of the two
/// axes taken as additive), when at least one axis has a Richardson order. An axis without
/// an order (its differences not monotone, two levels) adds nothing: its error is then
/// only bounded by its `last_change`, which the report gives beside the extrapolation.
fn extrapolate(finest: &[f64], mesh: &AxisEstimate, time: &AxisEstimate) -> Option<Vec<f64>> {
    if mesh.order.is_none() && time.order.is_none() {
        return None;
    }
    let zero = vec![0.0; finest.len()];
    let (a, b) = (
        mesh.correction.as_ref().unwrap_or(&zero),
        time.correction.as_ref().unwrap_or(&zero),
    );
    Some(
        finest
            .iter()
            .zip(a.iter().zip(b))
            .map(|(f, (x, y))| f + x + y)
            .collect(),
    )
}

/// A finished study.
#[derive(Clone, Debug, Serialize)]
pub struct Study {
    pub preset: String,
    pub plan: Plan,
    /// Runs in grid order (mesh level major).
    pub runs: Vec<Run>,
    /// Errors are |q − q_ref| / scale: the strip length L for the cantilever, |q_ref|
    /// otherwise.
    pub scale_is_length: bool,
    pub exact: Vec<Exact>,
    pub mesh_estimate: AxisEstimate,
    pub time_estimate: AxisEstimate,
    /// q_finest + the axes' Richardson corrections ([`extrapolate`]).
    pub extrapolated: Option<Vec<f64>>,
    /// Which error `Run::error` is.
    pub primary: String,
    /// Points run at once; wall times of runs side by side on shared cores are inflated.
    pub jobs: usize,
    /// The swimmer's protocol end (s) after the cut to [`SWIMMER_PERIODS`] periods.
    pub t_final: Option<f64>,
}

impl Study {
    /// The run at the preset's own settings.
    pub fn default_run(&self) -> Option<&Run> {
        self.runs.iter().find(|r| r.is_default)
    }
}

/// How the runs are carried out.
#[derive(Clone, Debug)]
pub struct Options {
    /// The preset file and the user's `--set` overrides (applied before the levels').
    pub preset: PathBuf,
    pub set: Vec<String>,
    /// Points run at once: 1 runs them one after another on the current rayon pool (each
    /// run's own parallel loops use all of it); more runs that many at once on a pool of as
    /// many threads.
    pub jobs: usize,
    /// Swimmer runs: periods of the first oscillation to keep (default [`SWIMMER_PERIODS`]).
    pub periods: usize,
}

/// Runs the grid of `plan` and computes the errors; `on_run` sees each run as it finishes
/// (from the pool's threads).
pub fn run_study(
    plan: &Plan,
    options: &Options,
    on_run: &(dyn Fn(usize, usize, &Level, &Level, f64) + Sync),
) -> Result<Study, ConvergenceError> {
    check_levels(plan, options)?;
    let nt = plan.time.len();
    let points: Vec<Point> = (0..plan.mesh.len())
        .flat_map(|m| (0..nt).map(move |t| (m, t)))
        .map(|(m, t)| Point {
            index: m * nt + t,
            values: vec![m as f64, t as f64],
            job: Job::Scene(Box::new(move || run_point(plan, options, m, t))),
        })
        .collect();
    let jobs = match options.jobs {
        0 | 1 => Jobs::Sequential,
        n => Jobs::Threads(n),
    };
    let runner_options = runner::Options {
        jobs,
        ..Default::default()
    };
    let on_point = |r: &PointRecord| {
        let (m, t) = (r.index / nt, r.index % nt);
        on_run(m, t, &plan.mesh[m], &plan.time[t], r.wall_time_s);
    };
    let records = runner::run(&points, &runner_options, &on_point, &AtomicBool::new(false))
        .map_err(|e| ConvergenceError::Levels(e.to_string()))?;
    if let Some(bad) = records.iter().find(|r| !r.is_ok()) {
        return Err(ConvergenceError::Run {
            level: point_name(plan, bad.index / nt, bad.index % nt),
            message: bad.status.clone(),
        });
    }
    let measured: Vec<(usize, usize, PointRecord)> = records
        .into_iter()
        .map(|r| (r.index / nt, r.index % nt, r))
        .collect();
    let first = load(options, plan, 0, 0)?;
    Ok(analyse(plan, options, &first, measured))
}

/// Reads every level's preset, so that a level too fine is refused at once, not after the
/// coarser runs.
pub fn check_levels(plan: &Plan, options: &Options) -> Result<(), ConvergenceError> {
    for m in 0..plan.mesh.len() {
        for t in 0..plan.time.len() {
            load(options, plan, m, t)?;
        }
    }
    Ok(())
}

/// The preset of grid point (m, t): the user's overrides, then the levels'.
fn load(options: &Options, plan: &Plan, m: usize, t: usize) -> Result<Preset, ConvergenceError> {
    let mut set = options.set.clone();
    set.extend(plan.mesh[m].overrides.iter().cloned());
    set.extend(plan.time[t].overrides.iter().cloned());
    Preset::load_with_overrides(&options.preset, &set).map_err(|source| ConvergenceError::Preset {
        level: point_name(plan, m, t),
        source,
    })
}

fn point_name(plan: &Plan, m: usize, t: usize) -> String {
    format!("mesh {}, time {}", plan.mesh[m].label, plan.time[t].label)
}

/// Runs grid point (m, t) and measures its quantity (the runner times it, from reading its
/// preset to its quantity).
fn run_point(plan: &Plan, options: &Options, m: usize, t: usize) -> Result<SceneMeasure, String> {
    let preset = load(options, plan, m, t).map_err(|e| e.to_string())?;
    let dir = options.preset.parent().unwrap_or(Path::new(""));
    match &preset {
        Preset::Swimmer(p) => {
            let mut spec = p.to_swimmer_spec_in(dir).map_err(|e| e.to_string())?;
            spec.cut_to_periods(options.periods);
            measure_swimmer(spec)
        }
        Preset::Cantilever(p) => measure_cantilever(p),
        Preset::Resistance(p) => measure_resistance(p),
        Preset::Shell(p) => measure_shell(p, dir),
    }
}

fn measure_shell(p: &ShellPreset, dir: &Path) -> Result<SceneMeasure, String> {
    let spec = p.to_shell_spec(dir).map_err(|e| e.to_string())?;
    let run = shell::run(&spec, &mut |_| {}).map_err(|e| e.to_string())?;
    let quantity = if p.checks.is_empty() {
        let last = run.points.first().and_then(|t| t.displacement.last());
        last.ok_or("no output point or no converged load step")?
            .to_vec()
    } else {
        p.check_values(&run)
            .into_iter()
            .map(|v| v.ok_or_else(|| "a check's load level was not reached".to_string()))
            .collect::<Result<_, _>>()?
    };
    Ok(SceneMeasure {
        quantity,
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        steps: run.load_factors.len(),
        newton_iterations: run.newton_iterations.iter().sum(),
    })
}

/// The protocol end after the cut, for the report.
pub fn swimmer_t_final(preset: &Preset, periods: usize) -> Option<f64> {
    let Preset::Swimmer(p) = preset else {
        return None;
    };
    let mut spec = p.to_swimmer_spec();
    spec.cut_to_periods(periods);
    Some(spec.protocol.duration())
}

fn measure_swimmer(spec: SwimmerSpec) -> Result<SceneMeasure, String> {
    let row = measure(&spec, &mut |_, _, _| {}).map_err(|e| e.to_string())?;
    Ok(SceneMeasure {
        quantity: vec![row.velocity_mm_per_s],
        elements: row.elements,
        nodes: row.nodes,
        dofs: row.dofs,
        steps: row.steps,
        newton_iterations: row.newton_iterations,
    })
}

fn measure_cantilever(p: &CantileverPreset) -> Result<SceneMeasure, String> {
    let spec = p.to_cantilever_spec();
    let run = cantilever::run(&spec, &mut |_| {}).map_err(|e| e.to_string())?;
    let tip = run.tip.last().ok_or("no converged load step")?;
    Ok(SceneMeasure {
        quantity: vec![tip[0], tip[2]],
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        steps: run.load_factors.len(),
        newton_iterations: run.newton_iterations.iter().sum(),
    })
}

fn measure_resistance(p: &ResistancePreset) -> Result<SceneMeasure, String> {
    let scene = p.build_scene().map_err(|e| e.to_string())?;
    let solution = scene.solve().map_err(|e| e.to_string())?;
    let body = solution.bodies.first().ok_or("no bodies")?;
    Ok(SceneMeasure {
        quantity: body.force.to_vec(),
        elements: solution.bodies.iter().map(|b| b.elements).sum(),
        nodes: solution.bodies.iter().map(|b| b.nodes).sum(),
        dofs: solution.unknowns,
        steps: 1,
        newton_iterations: 0,
    })
}

/// The exact solutions of the preset's quantity, primary first: for the roll-up the shell
/// model's own closed form (`reference::end_moment_shell`: what the discretisation
/// converges to) and Eqs. 46–47 (the inextensible beam, which the shell approaches as
/// h/L → 0; they differ by κ²h²/6 ≈ 4.6e-4 L at the full roll-up with L/h = 120); for one
/// translating sphere Stokes' law; for one translating thin disk its closed form.
fn exact_solutions(preset: &Preset) -> Vec<Exact> {
    match preset {
        Preset::Cantilever(p) if p.load.kind == EndLoad::Moment => {
            let spec = p.to_cantilever_spec();
            vec![
                Exact {
                    name: "shell closed form".into(),
                    value: end_moment_shell_tip(&spec, 1.0).to_vec(),
                },
                Exact {
                    name: "Eqs. 46-47".into(),
                    value: end_moment_tip(&spec, 1.0).to_vec(),
                },
            ]
        }
        Preset::Resistance(p) => {
            let sphere = p.stokes_reference([0.0; 3]).map(|r| Exact {
                name: "6 pi mu a U".into(),
                value: r.stokes_drag_n.to_vec(),
            });
            let disk = p
                .disk_reference(([0.0; 3], [0.0; 3]))
                .filter(|r| r.force_n != [0.0; 3])
                .map(|r| Exact {
                    name: "thin disk 16 mu a U_n + (32/3) mu a U_t".into(),
                    value: r.force_n.to_vec(),
                });
            sphere.into_iter().chain(disk).collect()
        }
        Preset::Shell(p) if !p.checks.is_empty() => {
            let mut sources: Vec<&str> = p.checks.iter().map(|c| c.source.as_str()).collect();
            sources.dedup();
            vec![Exact {
                name: sources.join("; "),
                value: p.checks.iter().map(|c| c.reference).collect(),
            }]
        }
        _ => Vec::new(),
    }
}

/// The errors, the Richardson estimates and the front of the measured grid.
fn analyse(
    plan: &Plan,
    options: &Options,
    preset: &Preset,
    measured: Vec<(usize, usize, PointRecord)>,
) -> Study {
    let exact = exact_solutions(preset);
    let length = match preset {
        Preset::Cantilever(p) => Some(p.geometry.length),
        _ => None,
    };
    let Some((_, _, finest)) = measured.last() else {
        return empty_study(plan, options, preset, exact);
    };
    let finest = finest.quantity.clone();
    let scale_of = |reference: &[f64]| length.unwrap_or_else(|| norm(reference));
    let scale = scale_of(&finest);
    let (mf, tf) = (plan.mesh.len() - 1, plan.time.len() - 1);
    let along = |pick: &dyn Fn(usize, usize) -> bool| -> Vec<&[f64]> {
        measured
            .iter()
            .filter(|(m, t, _)| pick(*m, *t))
            .map(|(_, _, r)| r.quantity.as_slice())
            .collect()
    };
    let mesh_estimate = axis_estimate(&plan.mesh, &along(&|_, t| t == tf), scale);
    let time_estimate = axis_estimate(&plan.time, &along(&|m, _| m == mf), scale);
    let extrapolated = extrapolate(&finest, &mesh_estimate, &time_estimate);
    let separated = separated_errors(plan, &measured, &mesh_estimate, &time_estimate, scale);
    let primary = match (exact.first(), &separated) {
        (Some(e), _) => format!("against the exact solution ({})", e.name),
        (None, Some(_)) => "mesh + time-step error, each against its axis' estimate".into(),
        (None, None) => "against the finest run".into(),
    };
    let mut runs: Vec<Run> = measured
        .into_iter()
        .map(|(m, t, r)| {
            let rel = |reference: &[f64]| distance(&r.quantity, reference) / scale_of(reference);
            let error_vs_richardson = extrapolated.as_deref().map(rel);
            let error_vs_exact: Vec<f64> = exact.iter().map(|e| rel(&e.value)).collect();
            let error_separated = separated.as_ref().map(|e| e[m * plan.time.len() + t]);
            let error = error_vs_exact
                .first()
                .copied()
                .or(error_separated)
                .unwrap_or_else(|| rel(&finest));
            Run {
                mesh_level: m,
                time_level: t,
                mesh: plan.mesh[m].label.clone(),
                time: plan.time[t].label.clone(),
                error_vs_finest: rel(&finest),
                error_vs_richardson,
                error_vs_exact,
                error_separated,
                error,
                on_front: false,
                is_default: (m, t) == plan.default,
                is_finest: (m, t) == (mf, tf),
                elements: r.elements,
                nodes: r.nodes,
                dofs: r.dofs,
                steps: r.steps,
                newton_iterations: r.newton_iterations,
                wall_time_s: r.wall_time_s,
                value: r.quantity,
            }
        })
        .collect();
    mark_front(&mut runs);
    Study {
        preset: preset.name().into(),
        plan: plan.clone(),
        runs,
        scale_is_length: length.is_some(),
        exact,
        mesh_estimate,
        time_estimate,
        extrapolated,
        primary,
        jobs: options.jobs.max(1),
        t_final: swimmer_t_final(preset, options.periods),
    }
}

fn empty_study(plan: &Plan, options: &Options, preset: &Preset, exact: Vec<Exact>) -> Study {
    let none = || AxisEstimate {
        status: "no runs".into(),
        order: None,
        correction: None,
        last_change: None,
    };
    Study {
        preset: preset.name().into(),
        plan: plan.clone(),
        runs: Vec::new(),
        scale_is_length: false,
        exact,
        mesh_estimate: none(),
        time_estimate: none(),
        extrapolated: None,
        primary: "no runs".into(),
        jobs: options.jobs.max(1),
        t_final: None,
    }
}

/// Errors within this relative tolerance are equal: runs that differ only in a setting the
/// quantity does not depend on (the cantilever's load steps) agree to round-off, and the
/// cheaper of them is the one worth running.
const TIE: f64 = 1e-6;

/// Marks the runs no other run beats: one that is at most as slow with at most the same
/// error (within [`TIE`]), and faster or clearly more accurate. Exact ties are all kept.
pub fn mark_front(runs: &mut [Run]) {
    let points: Vec<(f64, f64)> = runs.iter().map(|r| (r.wall_time_s, r.error)).collect();
    for (k, run) in runs.iter_mut().enumerate() {
        let (t, e) = points[k];
        run.on_front = !points
            .iter()
            .any(|&(t2, e2)| t2 <= t && e2 <= e * (1.0 + TIE) && (t2 < t || e2 < e * (1.0 - TIE)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// q(h) = 3 + 0.7 h^p sampled at h = 1, 1/2, 1/4 (and 1/3 steps): the estimate must
    /// return p and the limit 3 (exact for a pure power law).
    #[test]
    fn richardson_recovers_order_and_limit_of_a_power_law() {
        for (p, r) in [(1.0, 2.0), (2.0, 2.0), (1.5, 3.0), (4.0, 2.0)] {
            let q = |h: f64| vec![3.0 + 0.7 * h.powf(p), -1.0 - 0.2 * h.powf(p)];
            let (c, m, f) = (q(1.0), q(1.0 / r), q(1.0 / (r * r)));
            let est = richardson(&c, &m, &f, r).expect("a monotone power law");
            assert!((est.order - p).abs() < 1e-9, "p = {p}: {est:?}");
            assert!((est.extrapolated[0] - 3.0).abs() < 1e-9, "{est:?}");
            assert!((est.extrapolated[1] + 1.0).abs() < 1e-9, "{est:?}");
        }
    }

    /// With a higher-order term the estimate is only near p, and closer on finer levels.
    #[test]
    fn richardson_order_tends_to_the_leading_order() {
        let q = |h: f64| vec![1.0 + h * h + 0.5 * h.powi(3)];
        let coarse = richardson(&q(1.0), &q(0.5), &q(0.25), 2.0).unwrap();
        let fine = richardson(&q(0.25), &q(0.125), &q(0.0625), 2.0).unwrap();
        assert!((fine.order - 2.0).abs() < (coarse.order - 2.0).abs());
        assert!((fine.order - 2.0).abs() < 0.2, "{fine:?}");
    }

    #[test]
    fn richardson_refuses_oscillating_or_growing_differences() {
        assert!(
            richardson(&[1.0], &[2.0], &[1.5], 2.0).is_none(),
            "oscillating"
        );
        assert!(richardson(&[1.0], &[1.1], &[1.3], 2.0).is_none(), "growing");
        assert!(
            richardson(&[1.0], &[1.0], &[1.0], 2.0).is_none(),
            "no change"
        );
    }

    #[test]
    fn doubling_levels_contain_the_base() {
        assert_eq!(doubling(20, 1, 3), (vec![10, 20, 40], 1));
        assert_eq!(doubling(32, 2, 4), (vec![8, 16, 32, 64], 2));
        assert_eq!(doubling(128, 3, 5), (vec![16, 32, 64, 128, 256], 3));
        // 25 does not divide by 2: the ladder starts at the base
        assert_eq!(doubling(25, 2, 2), (vec![25, 50], 0));
        assert_eq!(doubling(2, 2, 3), (vec![1, 2, 4], 1));
        // 50 steps with checks at λ = 1/2: 25 steps would miss it
        let even = |s: usize| s.is_multiple_of(2);
        assert_eq!(doubling_where(50, 2, 3, even), (vec![50, 100, 200], 0));
        assert_eq!(
            doubling_where(40, 2, 3, |s| s % 20 == 0),
            (vec![20, 40, 80], 1)
        );
    }

    fn run(wall: f64, error: f64) -> Run {
        Run {
            mesh_level: 0,
            time_level: 0,
            mesh: String::new(),
            time: String::new(),
            value: vec![],
            elements: 0,
            nodes: 0,
            dofs: 0,
            steps: 0,
            newton_iterations: 0,
            wall_time_s: wall,
            error_vs_finest: error,
            error_vs_richardson: None,
            error_vs_exact: vec![],
            error_separated: None,
            error,
            on_front: false,
            is_default: false,
            is_finest: false,
        }
    }

    /// q(m, t) = 1 + a_m + b_t with the coarse mesh's error +0.1 and the long step's −0.1:
    /// the coarse run hits the finest value exactly, yet it carries both errors.
    #[test]
    fn separated_errors_do_not_let_opposite_errors_cancel() {
        let level = |v: f64| Level {
            label: String::new(),
            overrides: Vec::new(),
            value: v,
        };
        let plan = Plan {
            scene: Scene::Swimmer,
            mesh_key: String::new(),
            time_key: String::new(),
            mesh: vec![level(1.0), level(2.0)],
            time: vec![level(1.0), level(2.0)],
            default: (0, 0),
            quantity: String::new(),
        };
        let (a, b) = ([0.1, 0.0], [-0.1, 0.0]);
        let measured: Vec<(usize, usize, PointRecord)> = (0..2)
            .flat_map(|m| (0..2).map(move |t| (m, t)))
            .map(|(m, t)| {
                let mut r = PointRecord::new(m * 2 + t, vec![m as f64, t as f64]);
                r.quantity = vec![1.0 + a[m] + b[t]];
                (m, t, r)
            })
            .collect();
        let none = AxisEstimate {
            status: String::new(),
            order: None,
            correction: None,
            last_change: None,
        };
        let e = separated_errors(&plan, &measured, &none, &none, 1.0).unwrap();
        assert!(
            (measured[0].2.quantity[0] - measured[3].2.quantity[0]).abs() < 1e-12,
            "coarse = finest"
        );
        let expected = [0.2, 0.1, 0.1, 0.0];
        for (got, want) in e.iter().zip(expected) {
            assert!((got - want).abs() < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn the_front_holds_the_runs_nothing_beats_in_both() {
        let mut runs = vec![
            run(1.0, 1e-1),
            run(2.0, 1e-2),
            run(3.0, 5e-2), // slower and worse than the second
            run(4.0, 1e-3),
            run(4.0, 1e-3),                // a tie is kept
            run(5.0, 1e-3 * (1.0 - 1e-9)), // as accurate to round-off, but slower
        ];
        mark_front(&mut runs);
        let front: Vec<bool> = runs.iter().map(|r| r.on_front).collect();
        assert_eq!(front, [true, true, false, true, true, false]);
    }

    #[test]
    fn the_swimmer_protocol_is_cut_after_its_first_oscillations() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/paper-protocol-a.toml");
        let preset = Preset::load(&path).unwrap();
        // t_p1 = 1.5 s, T = 0.0375 s: 1.5 + 6 T
        let t = swimmer_t_final(&preset, SWIMMER_PERIODS).unwrap();
        assert!((t - 1.725).abs() < 1e-12, "{t}");
        let plan = plan(&preset, 3, 4).unwrap();
        let values: Vec<f64> = plan.mesh.iter().map(|l| l.value).collect();
        assert_eq!(values, [10.0, 20.0, 40.0]);
        assert_eq!(plan.time[0].overrides[1], "time.ramp_dt=0.1");
        assert_eq!(plan.time[3].overrides[1], "time.ramp_dt=0.0125");
        assert_eq!(plan.default, (1, 2), "the preset's 20 cells and 32 steps");
    }

    #[test]
    fn bad_level_counts_are_input_errors() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/sphere-drag.toml");
        let preset = Preset::load(&path).unwrap();
        let err = plan(&preset, 0, 1).unwrap_err();
        assert!(
            err.is_input() && err.to_string().contains("--mesh-levels"),
            "{err}"
        );
        let err = plan(&preset, 3, 2).unwrap_err();
        assert!(err.to_string().contains("1..=1"), "{err}");
        let p = plan(&preset, 4, 1).unwrap();
        let labels: Vec<&str> = p.mesh.iter().map(|l| l.label.as_str()).collect();
        assert_eq!(labels, ["level 1", "level 2", "level 3", "level 4"]);
        assert_eq!(p.default, (2, 0));
    }

    /// The sphere's drag converges to Stokes' law 6πμaU: the error falls with every level,
    /// and the Richardson order of the icosphere's drag is near the second order of flat
    /// linear elements (error ∝ h²); the extrapolation beats the finest run.
    #[test]
    fn sphere_drag_converges_to_stokes_law_at_second_order() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/sphere-drag.toml");
        let preset = Preset::load(&path).unwrap();
        let plan = plan(&preset, 3, 1).unwrap();
        let options = Options {
            preset: path,
            set: Vec::new(),
            jobs: 1,
            periods: SWIMMER_PERIODS,
        };
        let study = run_study(&plan, &options, &|_, _, _, _, _| {}).unwrap();
        let errors: Vec<f64> = study.runs.iter().map(|r| r.error_vs_exact[0]).collect();
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
        let order = study.mesh_estimate.order.expect("an order");
        assert!((order - 2.0).abs() < 0.5, "order {order}");
        let extrapolated = study.extrapolated.as_ref().unwrap();
        let exact = &study.exact[0].value;
        let e = distance(extrapolated, exact) / norm(exact);
        assert!(e < errors[2], "extrapolated {e}, finest {}", errors[2]);
        assert_eq!(
            study.time_estimate.status,
            "single level: this axis is not refined"
        );
    }
}
