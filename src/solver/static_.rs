//! Quasi-static load stepping with Newton–Raphson and automatic step cutting.
//!
//! The load factor λ goes from 0 to 1 in `steps` equal steps. Each increment is solved by
//! Newton–Raphson on the sparse condensed tangent; an increment that fails (too many
//! iterations, a non-finite or singular system, a rotation beyond the guard) is rolled back
//! and halved, and the step size grows back after two successes in a row.

use crate::shell::element::RotationChart;
use crate::shell::loads::LoadCase;
use crate::shell::{DirectorUpdate, ShellModel};
use std::time::Instant;

/// Newton–Raphson and load-stepping options. Defaults are the ones every preset starts from.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonOptions {
    /// Maximum Newton iterations per increment before the increment is cut. Default 20.
    pub max_iterations: usize,
    /// Converged when the force and the moment residual (moments divided by the model size L)
    /// are both ≤ tol_residual · max(‖λ f_ext‖, ‖reactions‖). Default 1e-7.
    pub tol_residual: f64,
    /// Converged when the translation correction ‖du‖∞ ≤ tol_displacement · L, L the diagonal
    /// of the model's bounding box. Default 1e-7.
    pub tol_displacement: f64,
    /// Converged when the rotation correction ‖dθ‖∞ ≤ tol_rotation (rad). Default 1e-7.
    pub tol_rotation: f64,
    /// Rotation guard (rad). With `director_update = "iteration"` a Newton correction rotating
    /// some node by more than half of it is shortened to that; with `"increment"` an increment
    /// whose accumulated nodal rotation exceeds it is cut. Default 1.0 rad.
    pub max_rotation_increment: f64,
    /// When directors are updated by the exact rotation: after every Newton `iteration`
    /// (default) or only after each converged `increment` (the paper's scheme).
    pub director_update: DirectorUpdate,
    /// Smallest increment, as a fraction of one requested load step, before giving up. Default 1e-4.
    pub min_step_fraction: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 20,
            tol_residual: 1e-7,
            tol_displacement: 1e-7,
            tol_rotation: 1e-7,
            max_rotation_increment: 1.0,
            director_update: DirectorUpdate::Iteration,
            min_step_fraction: 1e-4,
        }
    }
}

/// What can go wrong in a static solve.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("invalid model: {0}")]
    Setup(String),
    #[error("Newton did not converge at load factor {load_factor:.6}: increment cut below the floor ({min_step_fraction} of a step); last residual {residual:.3e}")]
    StepTooSmall {
        load_factor: f64,
        min_step_fraction: f64,
        residual: f64,
    },
    #[error("singular tangent at load factor {load_factor:.6}: {detail}")]
    Singular { load_factor: f64, detail: String },
    #[error("cancelled at load factor {load_factor:.6}")]
    Cancelled { load_factor: f64 },
}

/// Progress of one converged increment, as streamed to a progress line.
#[derive(Clone, Debug)]
pub struct StepReport {
    /// Index of the requested load step (1-based) and the number of requested steps.
    pub step: usize,
    pub steps: usize,
    pub load_factor: f64,
    pub iterations: usize,
    pub residual: f64,
}

/// Counters and timers of a whole run (seconds).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RunStats {
    pub wall_time_s: f64,
    pub assembly_time_s: f64,
    pub solve_time_s: f64,
    pub element_evaluations: usize,
    pub newton_iterations: usize,
    pub increments: usize,
    pub step_cuts: usize,
}

/// The outcome of a static solve.
#[derive(Clone, Debug, Default)]
pub struct StaticRun {
    /// One report per requested load step.
    pub reports: Vec<StepReport>,
    /// Relative residual after each Newton iteration, per requested load step.
    pub residual_history: Vec<Vec<f64>>,
    pub stats: RunStats,
}

/// Why one increment failed (the driver then cuts it).
#[derive(Debug)]
pub(super) enum IncrementFailure {
    NoConvergence(f64),
    Singular(String),
    RotationGuard(f64),
}

impl IncrementFailure {
    /// The solve's error when the increment at `load_factor` failed below the step floor.
    pub(super) fn into_error(self, load_factor: f64, opts: &NewtonOptions) -> SolveError {
        match self {
            IncrementFailure::Singular(detail) => SolveError::Singular {
                load_factor,
                detail,
            },
            IncrementFailure::NoConvergence(residual)
            | IncrementFailure::RotationGuard(residual) => SolveError::StepTooSmall {
                load_factor,
                min_step_fraction: opts.min_step_fraction,
                residual,
            },
        }
    }
}

/// Quasi-static solve of `model` under `loads` from λ = 0 to 1 in `steps` equal steps.
/// `on_step` sees the model after every converged requested step.
pub fn solve_static(
    model: &mut ShellModel,
    loads: &LoadCase,
    steps: usize,
    opts: &NewtonOptions,
    on_step: &mut dyn FnMut(&StepReport, &ShellModel),
) -> Result<StaticRun, SolveError> {
    if steps == 0 {
        return Err(SolveError::Setup("steps must be ≥ 1".into()));
    }
    let start = Instant::now();
    // per-iteration updates linearise in the exact rotation chart and re-base by the same
    // exact rotation (no mismatch at any angle); the paper's per-increment scheme uses Eq. 7
    model.chart = match opts.director_update {
        DirectorUpdate::Iteration => RotationChart::Exact,
        DirectorUpdate::Increment => RotationChart::SecondOrder,
    };
    let mut run = StaticRun::default();
    let dl0 = 1.0 / steps as f64;
    let (mut lambda, mut dl, mut successes) = (0.0, dl0, 0usize);
    let (mut step_iters, mut step_history) = (0usize, Vec::new());
    let mut k = 1;
    let mut predictor: Option<Increment> = None;
    let mut last_taken: Option<Increment> = None;
    while k <= steps {
        let target = k as f64 / steps as f64;
        let mut next = (lambda + dl).min(target);
        if target - next < 1e-12 {
            next = target;
        }
        let snap = model.snapshot();
        let scaled = predictor
            .as_ref()
            .map(|p| p.scaled((next - lambda) / p.dlambda));
        match increment(
            model,
            loads,
            lambda,
            next,
            scaled.as_ref(),
            opts,
            &mut run.stats,
            &mut step_history,
        ) {
            Ok((iters, taken)) => {
                let taken = Increment {
                    dlambda: next - lambda,
                    ..taken
                };
                // second-order extrapolation when the last two increments are equal in λ:
                // Δ_pred = Δ_n + w (Δ_n − Δ_(n−1)) follows the curving load path
                let next_pred = match &last_taken {
                    Some(prev) if (prev.dlambda - taken.dlambda).abs() <= 1e-9 * taken.dlambda => {
                        let w = if taken.max_rotation(model) <= QUADRATIC_PREDICTOR_ROTATION {
                            1.0
                        } else {
                            LARGE_STEP_PREDICTOR_WEIGHT
                        };
                        Increment {
                            dq: taken
                                .dq
                                .iter()
                                .zip(&prev.dq)
                                .map(|(a, b)| (1.0 + w) * a - w * b)
                                .collect(),
                            dqb: taken
                                .dqb
                                .iter()
                                .zip(&prev.dqb)
                                .map(|(a, b)| {
                                    [(1.0 + w) * a[0] - w * b[0], (1.0 + w) * a[1] - w * b[1]]
                                })
                                .collect(),
                            dlambda: taken.dlambda,
                        }
                    }
                    _ => taken.clone(),
                };
                predictor = Some(next_pred);
                last_taken = Some(taken);
                lambda = next;
                step_iters += iters;
                run.stats.increments += 1;
                successes += 1;
                if successes >= 2 {
                    dl = (2.0 * dl).min(dl0);
                }
                if next == target {
                    let report = StepReport {
                        step: k,
                        steps,
                        load_factor: lambda,
                        iterations: step_iters,
                        residual: step_history.last().copied().unwrap_or(0.0),
                    };
                    on_step(&report, model);
                    run.reports.push(report);
                    run.residual_history.push(std::mem::take(&mut step_history));
                    step_iters = 0;
                    k += 1;
                }
            }
            Err(fail) => {
                predictor = None;
                last_taken = None;
                model.restore(&snap);
                run.stats.step_cuts += 1;
                successes = 0;
                dl *= 0.5;
                if dl < opts.min_step_fraction * dl0 {
                    return Err(fail.into_error(next, opts));
                }
            }
        }
    }
    run.stats.wall_time_s = start.elapsed().as_secs_f64();
    Ok(run)
}

/// Linear analysis: one Newton step from the unloaded state to load factor 1 with the full
/// tangent there (load stiffness included), the prescribed DOFs moved first. `on_step` sees
/// the model once, after the step.
pub fn solve_linear(
    model: &mut ShellModel,
    loads: &LoadCase,
    on_step: &mut dyn FnMut(&StepReport, &ShellModel),
) -> Result<StaticRun, SolveError> {
    let start = Instant::now();
    model.chart = RotationChart::Exact;
    for &(dof, value) in &loads.prescribed {
        model.q[dof] += value;
    }
    model.set_field(loads.field);
    model.set_load_factor(1.0);
    let mut run = StaticRun::default();
    let t0 = Instant::now();
    let asm = model.assemble();
    let external = loads.external(model, 1.0);
    let (norms, r) = residual_norms(
        model,
        &asm.internal,
        &external,
        asm.bubble_residual,
        asm.stiffness,
    );
    run.stats.assembly_time_s = t0.elapsed().as_secs_f64();
    run.stats.element_evaluations = model.element_count();
    let t1 = Instant::now();
    let singular = |detail: String| SolveError::Singular {
        load_factor: 1.0,
        detail,
    };
    let mut factor = model.factor(&asm).map_err(|e| singular(e.to_string()))?;
    let mut dq: Vec<f64> = r.iter().map(|v| -v).collect();
    factor.solve_in_place(&mut dq);
    if dq.iter().any(|v| !v.is_finite()) {
        return Err(singular("non-finite solution".into()));
    }
    run.stats.solve_time_s = t1.elapsed().as_secs_f64();
    let dq_full = model.expand(&dq);
    model.apply_correction(&dq_full, &asm);
    model.update_directors();
    run.stats.newton_iterations = 1;
    run.stats.increments = 1;
    let report = StepReport {
        step: 1,
        steps: 1,
        load_factor: 1.0,
        iterations: 1,
        residual: norms.force.max(norms.moment),
    };
    on_step(&report, model);
    run.reports.push(report);
    run.residual_history.push(Vec::new());
    run.stats.wall_time_s = start.elapsed().as_secs_f64();
    Ok(run)
}

/// Residual norms of one iterate: relative force and moment residuals.
pub(super) struct ResidualNorms {
    pub(super) force: f64,
    pub(super) moment: f64,
    /// The round-off floor, relative like the two norms.
    floor: f64,
}

impl ResidualNorms {
    pub(super) fn converged(&self, tol: f64) -> bool {
        let tol = tol.max(self.floor);
        self.force <= tol && self.moment <= tol
    }
}

pub(super) fn residual_norms(
    model: &ShellModel,
    internal: &[f64],
    external: &[f64],
    bubble: f64,
    stiffness: f64,
) -> (ResidualNorms, Vec<f64>) {
    let length = model.length_scale();
    let (mut rf, mut rm, mut reference, mut reactions) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut r_free = vec![0.0; model.free_dofs()];
    for d in 0..internal.len() {
        let scale = if model.is_rotation(d) {
            1.0 / length
        } else {
            1.0
        };
        let r = internal[d] - external[d];
        reference += (external[d] * scale).powi(2);
        match model.free_index(d) {
            Some(f) => {
                r_free[f] = r;
                if model.is_rotation(d) {
                    rm += (r * scale).powi(2);
                } else {
                    rf += r * r;
                }
            }
            None => reactions += (r * scale).powi(2),
        }
    }
    // Positions carry round-off of ε·|x| ≤ ε·L, which the stiffness (up to k = max K_ii, N/mm)
    // turns into residual forces of ε·L·k per DOF however small the load: below this floor
    // (summed over the free DOFs, with a margin of 10) a residual means nothing.
    let floor = 10.0 * f64::EPSILON * length * stiffness * (model.free_dofs() as f64).sqrt();
    let reference = reference.sqrt().max(reactions.sqrt()).max(1e-300);
    let moment = rm.sqrt().max(bubble / length);
    (
        ResidualNorms {
            force: rf.sqrt() / reference,
            moment: moment / reference,
            floor: floor / reference,
        },
        r_free,
    )
}

/// The predictor extrapolates to second order, `Δ_n + w (Δ_n − Δ_(n−1))`, with the full weight
/// w = 1 while the last increment rotated no node by more than this (rad) ...
const QUADRATIC_PREDICTOR_ROTATION: f64 = 0.3;

/// ... and with half of it beyond: when the path curves strongly within a step the full
/// quadratic term overshoots. Measured on the 256-triangle roll-up, Newton iterations for
/// 10 steps (0.63 rad a step): w = 0 → 136, 0.5 → 103, 1 → 189; for 20 steps 179 → 125;
/// for 100 steps (w = 1 there) 401 → 303.
const LARGE_STEP_PREDICTOR_WEIGHT: f64 = 0.5;

/// The DOF change of one converged increment (full numbering, bubbles apart), summed over
/// its iterations; scaled, it predicts the next increment (a secant predictor).
#[derive(Clone, Debug)]
struct Increment {
    dq: Vec<f64>,
    dqb: Vec<[f64; 2]>,
    dlambda: f64,
}

impl Increment {
    fn scaled(&self, factor: f64) -> Increment {
        Increment {
            dq: self.dq.iter().map(|v| v * factor).collect(),
            dqb: self
                .dqb
                .iter()
                .map(|b| [b[0] * factor, b[1] * factor])
                .collect(),
            dlambda: self.dlambda * factor,
        }
    }

    /// Largest nodal rotation of the increment (rad).
    fn max_rotation(&self, model: &ShellModel) -> f64 {
        let slots = self
            .dq
            .iter()
            .enumerate()
            .filter(|(d, _)| model.is_rotation(*d))
            .map(|(_, v)| v.abs());
        slots.fold(0.0, f64::max)
    }

    fn add_pending(&mut self, model: &ShellModel) {
        for (a, b) in self.dq.iter_mut().zip(&model.q) {
            *a += b;
        }
        for (a, b) in self.dqb.iter_mut().zip(&model.qb) {
            a[0] += b[0];
            a[1] += b[1];
        }
    }
}

/// One Newton increment from λ_old to λ_new, started from the predictor when there is one
/// (on free DOFs only); returns the number of linear solves and the increment taken.
#[allow(clippy::too_many_arguments)]
fn increment(
    model: &mut ShellModel,
    loads: &LoadCase,
    lambda_old: f64,
    lambda_new: f64,
    predictor: Option<&Increment>,
    opts: &NewtonOptions,
    stats: &mut RunStats,
    history: &mut Vec<f64>,
) -> Result<(usize, Increment), IncrementFailure> {
    for &(dof, value) in &loads.prescribed {
        model.q[dof] += (lambda_new - lambda_old) * value;
    }
    model.set_field(loads.field * lambda_new);
    model.set_load_factor(lambda_new);
    if let Some(p) = predictor {
        for (d, v) in p.dq.iter().enumerate() {
            if model.free_index(d).is_some() {
                model.q[d] += v;
            }
        }
        for (b, v) in model.qb.iter_mut().zip(&p.dqb) {
            b[0] += v[0];
            b[1] += v[1];
        }
    }
    let mut taken = Increment {
        dq: vec![0.0; model.full_dofs()],
        dqb: vec![[0.0; 2]; model.element_count()],
        dlambda: lambda_new - lambda_old,
    };
    let length = model.length_scale();
    let mut increment_small = false;
    let mut stiffness = 0.0f64;
    for it in 0..=opts.max_iterations {
        let t0 = Instant::now();
        let external = loads.external(model, lambda_new);
        // after a small correction convergence is likely: check it on the force alone first
        if it > 0 && increment_small {
            let forces = model.assemble_force();
            stats.element_evaluations += model.element_count();
            let (norms, _) = residual_norms(
                model,
                &forces.internal,
                &external,
                forces.bubble_residual,
                stiffness,
            );
            if norms.converged(opts.tol_residual) {
                stats.assembly_time_s += t0.elapsed().as_secs_f64();
                history.push(norms.force.max(norms.moment));
                if opts.director_update == DirectorUpdate::Increment {
                    taken.add_pending(model);
                    model.update_directors();
                }
                return Ok((it, taken));
            }
        }
        let asm = model.assemble();
        stats.element_evaluations += model.element_count();
        stiffness = asm.stiffness;
        let (norms, r) = residual_norms(
            model,
            &asm.internal,
            &external,
            asm.bubble_residual,
            stiffness,
        );
        stats.assembly_time_s += t0.elapsed().as_secs_f64();
        let rel = norms.force.max(norms.moment);
        if !rel.is_finite() {
            return Err(IncrementFailure::NoConvergence(rel));
        }
        if it > 0 {
            history.push(rel);
        }
        if it > 0 && increment_small && norms.converged(opts.tol_residual) {
            if opts.director_update == DirectorUpdate::Increment {
                taken.add_pending(model);
                model.update_directors();
            }
            return Ok((it, taken));
        }
        if it == opts.max_iterations {
            return Err(IncrementFailure::NoConvergence(rel));
        }
        let t1 = Instant::now();
        let mut factor = model
            .factor(&asm)
            .map_err(|e| IncrementFailure::Singular(e.to_string()))?;
        let mut dq: Vec<f64> = r.iter().map(|v| -v).collect();
        factor.solve_in_place(&mut dq);
        stats.solve_time_s += t1.elapsed().as_secs_f64();
        stats.newton_iterations += 1;
        if dq.iter().any(|v| !v.is_finite()) {
            return Err(IncrementFailure::Singular(
                "non-finite Newton correction".into(),
            ));
        }
        let dq_full = model.expand(&dq);
        let (mut du, mut dth) = (0.0f64, 0.0f64);
        for (d, v) in dq_full.iter().enumerate() {
            if model.is_rotation(d) {
                dth = dth.max(v.abs());
            } else {
                du = du.max(v.abs());
            }
        }
        increment_small = du <= opts.tol_displacement * length && dth <= opts.tol_rotation;
        // A correction that would rotate a node by more than the guard is shortened to it:
        // far from equilibrium the tangent can be nearly singular in twist, and the full step
        // would leave the basin of convergence; near it the correction is never shortened.
        let shortened;
        let dq_full = if dth > 0.5 * opts.max_rotation_increment {
            let s = 0.5 * opts.max_rotation_increment / dth;
            shortened = dq_full.iter().map(|v| v * s).collect::<Vec<_>>();
            &shortened
        } else {
            &dq_full
        };
        model.apply_correction(dq_full, &asm);
        let rot = model.max_rotation_increment();
        if opts.director_update == DirectorUpdate::Increment && rot > opts.max_rotation_increment {
            return Err(IncrementFailure::RotationGuard(rot));
        }
        if opts.director_update == DirectorUpdate::Iteration {
            taken.add_pending(model);
            // exact rotation (Eq. 6), the same map the element's chart uses
            model.update_directors();
        }
    }
    unreachable!("the loop returns at it == max_iterations")
}
