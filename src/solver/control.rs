//! Displacement control: the load factor λ becomes an unknown, and each step prescribes the
//! mean displacement of a set of nodes along one axis instead. A load–displacement path that
//! turns in λ (a limit point: the load peaks and falls while the structure goes on deforming)
//! cannot be followed by raising λ; by raising the displacement it can.
//!
//! Each Newton iteration solves the bordered system (Batoz & Dhatt 1979)
//!
//! ```text
//! K Δq = −r − Δλ ∂r/∂λ,      c·(u + Δq) = u_target
//! ```
//!
//! by two solves with the one factorisation, `K a = −r` and `K b = −∂r/∂λ`, and
//! `Δλ = (u_target − c·u − c·a) / c·b`, `Δq = a + Δλ b`, with c the averaging functional of the
//! controlled displacement. Every load of the model is linear in λ (nodal loads, pressures,
//! the magnetic field), so ∂r/∂λ is the residual at λ = 1 minus the residual at λ = 0 in the
//! current configuration.

use super::static_::{
    residual_norms, IncrementFailure, NewtonOptions, SolveError, StaticRun, StepReport,
};
use crate::shell::element::RotationChart;
use crate::shell::loads::LoadCase;
use crate::shell::{DirectorUpdate, ShellModel};
use std::time::Instant;

/// The controlled displacement: the mean over `nodes` of the translation along `axis`
/// (0 = x, 1 = y, 2 = z), taken from 0 to `target` (mm) in equal steps.
#[derive(Clone, Debug)]
pub struct DisplacementControl {
    pub nodes: Vec<usize>,
    pub axis: usize,
    pub target: f64,
}

impl DisplacementControl {
    /// The controlled displacement of `model` (mm).
    fn value(&self, model: &ShellModel) -> f64 {
        model.mean_displacement(&self.nodes)[self.axis]
    }

    /// `c·v` for a vector `v` over the free DOFs.
    fn apply(&self, model: &ShellModel, v: &[f64]) -> f64 {
        let weight = 1.0 / self.nodes.len() as f64;
        self.nodes
            .iter()
            .filter_map(|&n| model.free_index(4 * n + self.axis))
            .map(|f| weight * v[f])
            .sum()
    }
}

/// Quasi-static solve of `model` under `loads` with the displacement of `control` raised
/// from 0 to its target in `steps` equal steps; a step that does not converge is halved, as
/// in [`super::solve_static`]. The reports' `load_factor` is the λ found at each step.
pub fn solve_displacement_control(
    model: &mut ShellModel,
    loads: &LoadCase,
    control: &DisplacementControl,
    steps: usize,
    opts: &NewtonOptions,
    on_step: &mut dyn FnMut(&StepReport, &ShellModel),
) -> Result<StaticRun, SolveError> {
    check_control(model, loads, control, steps)?;
    let start = Instant::now();
    model.chart = match opts.director_update {
        DirectorUpdate::Iteration => RotationChart::Exact,
        DirectorUpdate::Increment => RotationChart::SecondOrder,
    };
    let mut run = StaticRun::default();
    let df0 = 1.0 / steps as f64;
    let (mut fraction, mut df, mut successes, mut lambda) = (0.0, df0, 0usize, 0.0);
    let (mut step_iters, mut step_history) = (0usize, Vec::new());
    let mut k = 1;
    while k <= steps {
        let level = k as f64 / steps as f64;
        let mut next = (fraction + df).min(level);
        if level - next < 1e-12 {
            next = level;
        }
        let snap = model.snapshot();
        let lambda_before = lambda;
        let target = next * control.target;
        match control_increment(
            model,
            loads,
            control,
            target,
            &mut lambda,
            opts,
            &mut run,
            &mut step_history,
        ) {
            Ok(iters) => {
                fraction = next;
                step_iters += iters;
                run.stats.increments += 1;
                successes += 1;
                if successes >= 2 {
                    df = (2.0 * df).min(df0);
                }
                if next == level {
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
                model.restore(&snap);
                lambda = lambda_before;
                run.stats.step_cuts += 1;
                successes = 0;
                df *= 0.5;
                if df < opts.min_step_fraction * df0 {
                    return Err(fail.into_error(lambda, opts));
                }
            }
        }
    }
    run.stats.wall_time_s = start.elapsed().as_secs_f64();
    Ok(run)
}

/// A control the solve can follow: a step count, free controlled DOFs, a load to scale and
/// no prescribed displacements (they would move with a λ nobody prescribes).
fn check_control(
    model: &ShellModel,
    loads: &LoadCase,
    control: &DisplacementControl,
    steps: usize,
) -> Result<(), SolveError> {
    let setup = |m: &str| Err(SolveError::Setup(m.to_string()));
    if steps == 0 {
        return setup("steps must be ≥ 1");
    }
    if control.axis > 2 || control.nodes.is_empty() || !control.target.is_finite() {
        return setup(
            "the controlled displacement needs nodes, an axis x, y or z and a finite target",
        );
    }
    if control
        .nodes
        .iter()
        .all(|&n| model.free_index(4 * n + control.axis).is_none())
    {
        return setup("the controlled displacement is held by the supports");
    }
    if !loads.prescribed.is_empty() {
        return setup("displacement control does not combine with prescribed displacements");
    }
    Ok(())
}

/// One displacement increment to `target` (mm), λ updated in place; returns the number of
/// linear solves.
#[allow(clippy::too_many_arguments)]
fn control_increment(
    model: &mut ShellModel,
    loads: &LoadCase,
    control: &DisplacementControl,
    target: f64,
    lambda: &mut f64,
    opts: &NewtonOptions,
    run: &mut StaticRun,
    history: &mut Vec<f64>,
) -> Result<usize, IncrementFailure> {
    let length = model.length_scale();
    let mut increment_small = false;
    for it in 0..=opts.max_iterations {
        let t0 = Instant::now();
        set_level(model, loads, *lambda);
        let external = loads.external(model, *lambda);
        let asm = model.assemble();
        run.stats.element_evaluations += model.element_count();
        let (norms, r) = residual_norms(
            model,
            &asm.internal,
            &external,
            asm.bubble_residual,
            asm.stiffness,
        );
        let slope = load_slope(model, loads, asm.stiffness);
        set_level(model, loads, *lambda);
        run.stats.assembly_time_s += t0.elapsed().as_secs_f64();
        let rel = norms.force.max(norms.moment);
        if !rel.is_finite() {
            return Err(IncrementFailure::NoConvergence(rel));
        }
        if it > 0 {
            history.push(rel);
        }
        let on_target = (control.value(model) - target).abs() <= opts.tol_displacement * length;
        if it > 0 && increment_small && on_target && norms.converged(opts.tol_residual) {
            if opts.director_update == DirectorUpdate::Increment {
                model.update_directors();
            }
            return Ok(it);
        }
        if it == opts.max_iterations {
            return Err(IncrementFailure::NoConvergence(rel));
        }
        let t1 = Instant::now();
        let mut factor = model
            .factor(&asm)
            .map_err(|e| IncrementFailure::Singular(e.to_string()))?;
        let mut a: Vec<f64> = r.iter().map(|v| -v).collect();
        factor.solve_in_place(&mut a);
        let mut b: Vec<f64> = slope.iter().map(|v| -v).collect();
        factor.solve_in_place(&mut b);
        run.stats.solve_time_s += t1.elapsed().as_secs_f64();
        run.stats.newton_iterations += 1;
        let cb = control.apply(model, &b);
        if cb == 0.0 || !cb.is_finite() {
            return Err(IncrementFailure::Singular(
                "the load does not move the controlled displacement".into(),
            ));
        }
        let mut dlambda = (target - control.value(model) - control.apply(model, &a)) / cb;
        let mut dq: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + dlambda * y).collect();
        if !dlambda.is_finite() || dq.iter().any(|v| !v.is_finite()) {
            return Err(IncrementFailure::Singular(
                "non-finite Newton correction".into(),
            ));
        }
        let mut dq_full = model.expand(&dq);
        let (mut du, mut dth) = (0.0f64, 0.0f64);
        for (d, v) in dq_full.iter().enumerate() {
            if model.is_rotation(d) {
                dth = dth.max(v.abs());
            } else {
                du = du.max(v.abs());
            }
        }
        increment_small = du <= opts.tol_displacement * length && dth <= opts.tol_rotation;
        // far from equilibrium a correction that would turn a node by more than the guard is
        // shortened, λ's with it (as in the load-controlled increment)
        if dth > 0.5 * opts.max_rotation_increment {
            let s = 0.5 * opts.max_rotation_increment / dth;
            dq.iter_mut().for_each(|v| *v *= s);
            dq_full.iter_mut().for_each(|v| *v *= s);
            dlambda *= s;
        }
        *lambda += dlambda;
        model.apply_correction(&dq_full, &asm);
        let rot = model.max_rotation_increment();
        if opts.director_update == DirectorUpdate::Increment && rot > opts.max_rotation_increment {
            return Err(IncrementFailure::RotationGuard(rot));
        }
        if opts.director_update == DirectorUpdate::Iteration {
            model.update_directors();
        }
    }
    unreachable!("the loop returns at it == max_iterations")
}

/// Puts the loads of level λ on the model (the field and the element loads' factor).
fn set_level(model: &mut ShellModel, loads: &LoadCase, lambda: f64) {
    model.set_field(loads.field * lambda);
    model.set_load_factor(lambda);
}

/// ∂r/∂λ on the free DOFs in the current configuration: the residual at λ = 1 minus the
/// residual at λ = 0, every load being linear in λ.
fn load_slope(model: &mut ShellModel, loads: &LoadCase, stiffness: f64) -> Vec<f64> {
    let mut at = |lambda: f64| {
        set_level(model, loads, lambda);
        let forces = model.assemble_force();
        let external = loads.external(model, lambda);
        residual_norms(
            model,
            &forces.internal,
            &external,
            forces.bubble_residual,
            stiffness,
        )
        .1
    };
    let (one, zero) = (at(1.0), at(0.0));
    one.iter().zip(&zero).map(|(a, b)| a - b).collect()
}
