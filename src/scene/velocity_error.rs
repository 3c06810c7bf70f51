//! An error estimate for the swimming velocity V, from four cheaper companion runs and the fit.
//!
//! V carries three errors a designer cannot see in V itself:
//! - **time**: the step Δt = T/n. Companion runs at n/2 and n/4 steps per period (every
//!   other part of the specification alike) give V(2Δt) and V(4Δt), and with them the
//!   observed order p = log₂[(V(4Δt) − V(2Δt))/(V(2Δt) − V(Δt))], clamped to [1, the
//!   scheme's order] (BDF2 2, backward Euler 1); Richardson's estimate of V(Δt)'s error is
//!   then |V(Δt) − V(2Δt)|/(2^p − 1). The observed order matters: at 16 to 32 steps per
//!   period BDF2 is not yet in its asymptotic range (observed 1.4 to 1.6 between 16 and 32
//!   steps, 1.8 to 1.9 between 32 and 128), and assuming 2 would under-estimate the error by
//!   a third. Without a monotone sequence of the three (or with n < 4) p = 1, the safe side.
//! - **mesh**: the arms are plates with free edges, where the fluid traction is singular
//!   (∝ d^−1/2 at distance d from an edge), so on a mesh that does not grade towards them V
//!   converges at first order in the cell size h. Two companions, each coarsening one
//!   direction of the generator's mesh by about two (a Gmsh body has neither and no mesh
//!   term): half the cells **along** each arm ([`coarse_along`]) and half the cells
//!   **across** the arm and over the middle piece ([`coarse_across`]), each giving V(2h) for
//!   its direction and the first-order estimate |V(h) − V(2h)|/(2¹ − 1) = |V(h) − V(2h)|;
//!   the mesh term is their sum. Two companions rather than one coarsened both ways,
//!   because the two directions' errors have opposite signs on Table 1's swimmer (across
//!   −5%, along +2.5% on the paper's 3 × 20 cells, docs/validation.md, "Across the arm") and
//!   cancel in a mesh coarsened both ways. First order over-estimates where the mesh is
//!   graded and the convergence faster (observed orders 1.2 to 2.2 along the arm on the
//!   graded default, five designs).
//! - **fit**: V is the slope of z through the periodic points after the skipped start-up
//!   periods. If the start-up has not died out, the slope through the later half of those
//!   points differs from the slope through all of them; that difference is the fit term.
//!
//! The estimate is their sum (each term taken as a magnitude: they are not independent and
//! may have either sign). It is validated against converged references on five designs in
//! docs/validation.md ("The velocity's error estimate").

use super::swimmer::{
    self, least_squares_slope, swimming_velocity, BodySource, Checkpoint, SwimVelocity, SwimmerSpec,
};
use crate::mesh::SwimmerGeometry;
use crate::shell::ShellModel;
use crate::solver::coupled::{TimeStepReport, TransientError};
use std::sync::atomic::AtomicBool;

/// Which companion run a progress report belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Companion {
    /// Half the steps per period.
    Time,
    /// A quarter of the steps per period.
    Time4,
    /// Half the cells along each arm ([`coarse_along`]).
    MeshAlong,
    /// Half the cells across each arm and the middle piece ([`coarse_across`]).
    MeshAcross,
}

impl Companion {
    /// What the companion is, for progress lines.
    pub fn describe(self) -> &'static str {
        match self {
            Companion::Time => "the 2Δt companion run (half the steps per period)",
            Companion::Time4 => "the 4Δt companion run (a quarter of the steps per period)",
            Companion::MeshAlong => "the coarse-mesh companion run (half the cells along each arm)",
            Companion::MeshAcross => {
                "the coarse-mesh companion run (half the cells across each arm)"
            }
        }
    }
}

/// The estimated error of a swimming velocity (all in mm/s, magnitudes).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VelocityError {
    /// time + mesh + fit.
    pub total_mm_per_s: f64,
    /// Richardson in Δt: |V − V(2Δt)|/(2^p − 1).
    pub time_mm_per_s: f64,
    /// The order p it used (observed, clamped to [1, the scheme's]).
    pub time_order: f64,
    /// First order in h, along + across: |V − V(2h along)| + |V − V(2h across)|, each term
    /// present when its coarser mesh exists; `None` without either (a Gmsh body, or arms of
    /// one cell per segment both ways).
    pub mesh_mm_per_s: Option<f64>,
    /// The two terms of `mesh_mm_per_s`.
    pub mesh_along_mm_per_s: Option<f64>,
    pub mesh_across_mm_per_s: Option<f64>,
    /// |V − V(later half of the periodic points)|.
    pub fit_mm_per_s: f64,
    /// The companions' velocities (mm/s): V(2Δt), V(4Δt) (`None` with fewer than four steps
    /// per period), V(2h along) and V(2h across).
    pub coarse_dt_velocity_mm_per_s: f64,
    pub coarser_dt_velocity_mm_per_s: Option<f64>,
    pub coarse_mesh_velocity_mm_per_s: Option<f64>,
    pub coarse_width_velocity_mm_per_s: Option<f64>,
    /// The companions' wall time (s).
    pub wall_time_s: f64,
}

/// `spec` at 1/`factor` of its steps per period (rounded up), or `None` when it has fewer
/// than `factor` steps per period.
pub fn coarse_dt_spec(spec: &SwimmerSpec, factor: usize) -> Option<SwimmerSpec> {
    let n = spec.time.steps_per_period;
    (n >= factor).then(|| {
        let mut coarse = spec.clone();
        coarse.time.steps_per_period = n.div_ceil(factor);
        coarse
    })
}

/// The order of V's convergence in Δt observed from V(Δt), V(2Δt), V(4Δt) with step ratio
/// `ratio`, clamped to [1, `max`]; 1 when the three are not monotone or there is no third.
pub fn observed_order(v1: f64, v2: f64, v4: Option<f64>, ratio: f64, max: f64) -> f64 {
    let Some(v4) = v4 else {
        return 1.0;
    };
    let q = (v4 - v2) / (v2 - v1);
    if q.is_finite() && q > 1.0 {
        (q.ln() / ratio.ln()).clamp(1.0, max)
    } else {
        1.0
    }
}

/// The generator's mesh with half the cells along each arm (rounded up).
pub fn coarse_along(g: &SwimmerGeometry) -> SwimmerGeometry {
    let mut coarse = g.clone();
    coarse.arm_divisions_length = g.arm_divisions_length.div_ceil(2);
    coarse
}

/// The generator's mesh with half the cells across each arm and over the middle piece, both
/// ways (rounded up; the arm keeps at least one cell per outer segment beyond the middle
/// strip, the middle piece an even count along, so that y = 0 stays a grid line).
pub fn coarse_across(g: &SwimmerGeometry) -> SwimmerGeometry {
    let mut coarse = g.clone();
    let outer = (g.arm_divisions_width - g.middle_divisions_width) / 2;
    coarse.middle_divisions_width = g.middle_divisions_width.div_ceil(2);
    // arms as wide as the middle piece have no outer segments: the counts stay equal
    coarse.arm_divisions_width = match outer {
        0 => coarse.middle_divisions_width,
        _ => coarse.middle_divisions_width + 2 * outer.div_ceil(2),
    };
    coarse.middle_divisions_length = (g.middle_divisions_length / 2).max(2).next_multiple_of(2);
    coarse
}

/// `spec` on `coarsen`'s mesh, or `None` for a body that is not the generator's or has no
/// coarser mesh that way (every count already at its least).
pub fn coarse_mesh_spec(
    spec: &SwimmerSpec,
    coarsen: fn(&SwimmerGeometry) -> SwimmerGeometry,
) -> Option<SwimmerSpec> {
    let BodySource::Generator(g) = &spec.body else {
        return None;
    };
    let coarse = coarsen(g);
    // the generator keeps at least one cell per segment between its grid lines, so halved
    // counts can come out no coarser: then there is no coarser mesh
    let nodes = |g: &SwimmerGeometry| g.build().map(|s| s.mesh.nodes.len()).ok();
    if nodes(&coarse)? >= nodes(g)? {
        return None;
    }
    let mut out = spec.clone();
    out.body = BodySource::Generator(coarse);
    Some(out)
}

/// The slope of z through the later half of the fit's periodic points (at least two).
fn later_half_slope(v: &SwimVelocity) -> Option<f64> {
    let n = v.points.len();
    let tail = &v.points[n.saturating_sub((n / 2).max(2))..];
    (tail.len() >= 2).then(|| least_squares_slope(tail))
}

/// Velocities of runs already solved, by their specification: a run at a resolution that a
/// later estimate needs as a companion (the refinements of `--target-error`) is not solved
/// again.
#[derive(Clone, Debug, Default)]
pub struct KnownVelocities(Vec<(SwimmerSpec, f64)>);

impl KnownVelocities {
    /// V (mm/s) of a run of `spec`, if known.
    pub fn get(&self, spec: &SwimmerSpec) -> Option<f64> {
        self.0.iter().find(|(s, _)| s == spec).map(|(_, v)| *v)
    }

    /// Records V (mm/s) of a run of `spec`.
    pub fn insert(&mut self, spec: &SwimmerSpec, v: f64) {
        if self.get(spec).is_none() {
            self.0.push((spec.clone(), v));
        }
    }
}

/// A solved phase I and the spec it was solved for: where the time companions, which
/// differ from the run only in their oscillations' steps, start ([`Checkpoint::fits`]).
pub type PhaseOne<'a> = (&'a SwimmerSpec, &'a Checkpoint);

/// The velocity of a companion run (from `known` if that run was solved before; from
/// `start` when its phase I fits), or why it has none.
fn companion_velocity(
    spec: &SwimmerSpec,
    which: Companion,
    known: &mut KnownVelocities,
    start: Option<PhaseOne>,
    progress: &mut dyn FnMut(Companion, &TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<f64, TransientError> {
    if let Some(v) = known.get(spec) {
        return Ok(v);
    }
    let report = &mut |r: &TimeStepReport, m: &ShellModel| progress(which, r, m);
    let run = match start.filter(|(base, c)| c.fits(base, spec)) {
        Some((_, c)) => swimmer::run_from(spec, c, report, cancel)?,
        None => swimmer::run(spec, report, cancel)?,
    };
    let v = swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods)
        .map(|v| v.mm_per_s)
        .ok_or_else(|| {
            TransientError::Setup(format!(
                "{} has no velocity fit (fewer than two periodic points)",
                which.describe()
            ))
        })?;
    known.insert(spec, v);
    Ok(v)
}

/// V of `spec` on `coarsen`'s mesh, or `None` when there is no coarser mesh that way.
fn mesh_companion(
    spec: &SwimmerSpec,
    coarsen: fn(&SwimmerGeometry) -> SwimmerGeometry,
    which: Companion,
    known: &mut KnownVelocities,
    progress: &mut dyn FnMut(Companion, &TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<Option<f64>, TransientError> {
    match coarse_mesh_spec(spec, coarsen) {
        Some(coarse) => companion_velocity(&coarse, which, known, None, progress, cancel).map(Some),
        None => Ok(None),
    }
}

/// Estimates the error of `velocity`, the fitted V of a finished run of `spec`, by its
/// companion runs (module docs). `None` when `spec` has fewer than two steps per period
/// (no coarser Δt to compare with).
pub fn estimate(
    spec: &SwimmerSpec,
    velocity: &SwimVelocity,
    progress: &mut dyn FnMut(Companion, &TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<Option<VelocityError>, TransientError> {
    estimate_with(
        spec,
        velocity,
        &mut KnownVelocities::default(),
        None,
        progress,
        cancel,
    )
}

/// [`estimate`], taking the companions' velocities from `known` where their runs were
/// solved before, and adding those it solves. The two time companions start from the
/// run's own phase I when `start` holds it (the caller's run of `spec`), else from one
/// phase I solved for both: they differ from the run only in their oscillations' steps.
pub fn estimate_with(
    spec: &SwimmerSpec,
    velocity: &SwimVelocity,
    known: &mut KnownVelocities,
    start: Option<PhaseOne>,
    progress: &mut dyn FnMut(Companion, &TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<Option<VelocityError>, TransientError> {
    let clock = std::time::Instant::now();
    let Some(coarse_dt) = coarse_dt_spec(spec, 2) else {
        return Ok(None);
    };
    let v = velocity.mm_per_s;
    let coarser_dt = coarse_dt_spec(spec, 4);
    let both_known = known.get(&coarse_dt).is_some()
        && coarser_dt.as_ref().is_none_or(|s| known.get(s).is_some());
    let own = match (start, coarse_dt.prefix_spec()) {
        (Some((base, c)), _) if c.fits(base, &coarse_dt) => None,
        (_, Some(prefix)) if !both_known => {
            let n = prefix.protocol.phases.len();
            let report = &mut |r: &TimeStepReport, m: &ShellModel| progress(Companion::Time, r, m);
            Some(swimmer::run_prefix(&coarse_dt, n, report, cancel)?)
        }
        _ => None,
    };
    let start = match &own {
        Some(c) => Some((&coarse_dt, c)),
        None => start,
    };
    let v_dt = companion_velocity(&coarse_dt, Companion::Time, known, start, progress, cancel)?;
    // the coarsest companion only sharpens the order: if it fails (Newton at Δt = 4T/n),
    // the estimate goes on at first order
    let v_dt4 = match coarser_dt {
        Some(coarser) => {
            match companion_velocity(&coarser, Companion::Time4, known, start, progress, cancel) {
                Ok(v) => Some(v),
                Err(TransientError::Cancelled { time }) => {
                    return Err(TransientError::Cancelled { time })
                }
                Err(_) => None,
            }
        }
        None => None,
    };
    let ratio = spec.time.steps_per_period as f64 / coarse_dt.time.steps_per_period as f64;
    let p = observed_order(v, v_dt, v_dt4, ratio, spec.time.scheme.order() as f64);
    let time = (v - v_dt).abs() / (ratio.powf(p) - 1.0);
    let v_along = mesh_companion(
        spec,
        coarse_along,
        Companion::MeshAlong,
        known,
        progress,
        cancel,
    )?;
    let v_across = mesh_companion(
        spec,
        coarse_across,
        Companion::MeshAcross,
        known,
        progress,
        cancel,
    )?;
    let along = v_along.map(|w| (v - w).abs());
    let across = v_across.map(|w| (v - w).abs());
    let mesh = match (along, across) {
        (None, None) => None,
        _ => Some(along.unwrap_or(0.0) + across.unwrap_or(0.0)),
    };
    let fit = later_half_slope(velocity).map_or(0.0, |w| (v - w).abs());
    Ok(Some(VelocityError {
        total_mm_per_s: time + mesh.unwrap_or(0.0) + fit,
        time_mm_per_s: time,
        time_order: p,
        mesh_mm_per_s: mesh,
        mesh_along_mm_per_s: along,
        mesh_across_mm_per_s: across,
        fit_mm_per_s: fit,
        coarse_dt_velocity_mm_per_s: v_dt,
        coarser_dt_velocity_mm_per_s: v_dt4,
        coarse_mesh_velocity_mm_per_s: v_along,
        coarse_width_velocity_mm_per_s: v_across,
        wall_time_s: clock.elapsed().as_secs_f64(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::coupled::TimeScheme;

    #[test]
    fn the_later_half_slope_sees_an_unsettled_start_up() {
        // z = −5 t on a line: both slopes agree
        let line: Vec<[f64; 2]> = (0..8).map(|k| [k as f64, -5.0 * k as f64]).collect();
        let v = SwimVelocity {
            mm_per_s: least_squares_slope(&line),
            points: line.clone(),
        };
        assert!((v.mm_per_s + 5.0).abs() < 1e-12);
        assert!((later_half_slope(&v).unwrap() + 5.0).abs() < 1e-12);
        // a start-up that decays: the later half is closer to the settled −5
        let decaying: Vec<[f64; 2]> = (0..8)
            .map(|k| {
                let t = k as f64;
                [t, -5.0 * t + 2.0 * (-t).exp()]
            })
            .collect();
        let v = SwimVelocity {
            mm_per_s: least_squares_slope(&decaying),
            points: decaying,
        };
        let later = later_half_slope(&v).unwrap();
        assert!((later + 5.0).abs() < (v.mm_per_s + 5.0).abs());
    }

    fn spec_geometry(spec: &SwimmerSpec) -> &SwimmerGeometry {
        match &spec.body {
            BodySource::Generator(g) => g,
            BodySource::Body(_) => panic!("a generator body"),
        }
    }

    #[test]
    fn companions_halve_the_step_and_the_arm_cells() {
        let spec = SwimmerSpec::paper(swimmer::ProtocolKind::A, 0.025, 32);
        assert_eq!(coarse_dt_spec(&spec, 2).unwrap().time.steps_per_period, 16);
        assert_eq!(coarse_dt_spec(&spec, 4).unwrap().time.steps_per_period, 8);
        let coarse = coarse_mesh_spec(&spec, coarse_along).unwrap();
        let BodySource::Generator(g) = &coarse.body else {
            panic!("a generator body")
        };
        let counts = |g: &SwimmerGeometry| {
            (
                g.arm_divisions_length,
                g.arm_divisions_width,
                g.middle_divisions_width,
                g.middle_divisions_length,
            )
        };
        assert_eq!(
            g.arm_divisions_length,
            spec_geometry(&spec).arm_divisions_length.div_ceil(2)
        );
        // 6 cells across (2 + 2 × 2) with a 2 × 4 middle piece halve to 3 (1 + 2 × 1), 1 × 2;
        // 3 across (one cell per segment) cannot be halved, and 1 × 2 is the least middle
        let mut fine = spec_geometry(&spec).clone();
        (fine.arm_divisions_length, fine.arm_divisions_width) = (20, 6);
        (fine.middle_divisions_width, fine.middle_divisions_length) = (2, 4);
        let half = coarse_across(&fine);
        assert_eq!(counts(&half), (20, 3, 1, 2));
        half.validate().unwrap();
        assert_eq!(counts(&coarse_along(&fine)), (10, 6, 2, 4));
        let mut narrow = spec.clone();
        narrow.body = BodySource::Generator(half);
        assert!(coarse_mesh_spec(&narrow, coarse_across).is_none());
        assert!(coarse_mesh_spec(&narrow, coarse_along).is_some());
        let mut one = spec.clone();
        one.time.steps_per_period = 1;
        assert!(coarse_dt_spec(&one, 2).is_none());
    }

    #[test]
    fn the_observed_order_is_the_richardson_order_clamped() {
        // V(h) = V∞ + c h^p: V(Δt), V(2Δt), V(4Δt) give p back
        for p in [1.0, 1.5, 2.0] {
            let v = |h: f64| -5.0 + 0.3 * h.powf(p);
            let got = observed_order(v(1.0), v(2.0), Some(v(4.0)), 2.0, 2.0);
            assert!((got - p).abs() < 1e-12, "{got} vs {p}");
        }
        // faster than the scheme can be: clamped; not monotone or no third level: 1
        let v = |h: f64| -5.0 + 0.3 * h.powi(3);
        assert_eq!(observed_order(v(1.0), v(2.0), Some(v(4.0)), 2.0, 2.0), 2.0);
        assert_eq!(observed_order(-5.0, -5.1, Some(-5.05), 2.0, 2.0), 1.0);
        assert_eq!(observed_order(-5.0, -5.1, None, 2.0, 2.0), 1.0);
    }

    #[test]
    fn richardson_orders_of_the_schemes() {
        assert_eq!(TimeScheme::BackwardEuler.order(), 1);
        assert_eq!(TimeScheme::Bdf2.order(), 2);
        assert_eq!(TimeScheme::Bdf3.order(), 3);
    }
}
