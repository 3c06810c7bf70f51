//! `magswim run --target-error E`: the swimmer's resolution refined until its velocity's
//! error estimate ([`velocity_error`]) is at most E relative to V.
//!
//! Each level is a run with its error estimate. While the estimate is above the target, the
//! part of the estimate that is largest is refined by two: the steps per period (the time
//! term), the cells along each arm or across it and the middle piece (the mesh terms, on the
//! generator's mesh only), or the periods of the oscillation (the fit term). The refined
//! level's companion in the refined direction is the level before it, whose velocity is
//! reused ([`KnownVelocities`]), so a level costs its own run and three companions. The
//! levels are bounded (`max_levels`): a target the estimate cannot reach within them is
//! reported as not met, with every level's V and estimate, never silently.

use super::swimmer::{
    self, BodySource, Checkpoint, SwimVelocity, SwimmerRun, SwimmerSpec, MAX_STEPS_PER_PERIOD,
    MAX_SWIMMER_NODES,
};
use super::velocity_error::{self, Companion, KnownVelocities, VelocityError};
use crate::mesh::SwimmerGeometry;
use crate::shell::ShellModel;
use crate::solver::coupled::{TimeStepReport, TransientError};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// What a level refines for the next one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Refinement {
    /// Twice the steps per period.
    Time,
    /// Twice the cells along each arm.
    Along,
    /// Twice the cells across each arm and over the middle piece.
    Across,
    /// Twice the periods of each oscillation.
    Periods,
}

impl Refinement {
    /// What it doubles, for progress lines.
    pub fn describe(self) -> &'static str {
        match self {
            Refinement::Time => "the steps per period",
            Refinement::Along => "the cells along each arm",
            Refinement::Across => "the cells across each arm and the middle piece",
            Refinement::Periods => "the periods of the oscillation",
        }
    }
}

/// One level of the refinement: its resolution, V and V's error estimate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Level {
    pub steps_per_period: usize,
    /// Periods of the first oscillation.
    pub periods: usize,
    /// The generator's cell counts (along each arm, across it, across and along the middle
    /// piece); `None` for a Gmsh body.
    pub cells: Option<[usize; 4]>,
    pub velocity_mm_per_s: f64,
    /// The estimate (mm/s) and its ratio to |V|; `None` with too few steps per period.
    pub error_estimate_mm_per_s: Option<f64>,
    pub relative_error: Option<f64>,
    /// What the next level refined (none for the last).
    pub refined_next: Option<Refinement>,
    /// The level's run and companions (s).
    pub wall_time_s: f64,
}

impl Level {
    /// The level's resolution in words, e.g. `32 steps per period, 6 periods, 20 × 6 cells`.
    pub fn describe(&self) -> String {
        let cells = self.cells.map_or(String::new(), |[along, across, ..]| {
            format!(", {along} × {across} cells per arm (along × across)")
        });
        format!(
            "{} steps per period, {} periods{cells}",
            self.steps_per_period, self.periods
        )
    }
}

/// The outcome written to `summary.json` as `target_error`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TargetOutcome {
    /// The target, relative to |V|.
    pub target: f64,
    /// Whether the last level's estimate is within it.
    pub met: bool,
    pub levels: Vec<Level>,
}

/// The last level's run, its V and estimate, with the outcome.
pub struct Refined {
    pub spec: SwimmerSpec,
    pub run: SwimmerRun,
    pub velocity: SwimVelocity,
    pub error: Option<VelocityError>,
    pub outcome: TargetOutcome,
}

#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    #[error("--target-error must be a number in (0, 1) (relative to |V|), got {0}")]
    Target(f64),
    #[error("level {level} ({resolution}): no velocity fit (fewer than two periodic points)")]
    NoVelocity { level: usize, resolution: String },
    #[error(transparent)]
    Solve(#[from] TransientError),
}

/// How a caller runs level `k` of `spec`: its run and, if it kept one, its phase I.
pub type SolveLevel<'a> =
    dyn FnMut(usize, &SwimmerSpec) -> Result<(SwimmerRun, Option<Checkpoint>), TransientError> + 'a;

/// Runs `spec`, then refines it until V's error estimate is at most `target` × |V| or
/// `max_levels` levels have run. `solve` runs a level (the caller records it and shows its
/// progress) and gives back its phase I if it kept one, where the level's time companions
/// start; `companion` sees the estimates' companion runs.
pub fn refine_to_target(
    spec: &SwimmerSpec,
    target: f64,
    max_levels: usize,
    solve: &mut SolveLevel,
    companion: &mut dyn FnMut(Companion, &TimeStepReport, &ShellModel),
    cancel: &AtomicBool,
) -> Result<Refined, TargetError> {
    if !(target > 0.0 && target < 1.0) {
        return Err(TargetError::Target(target));
    }
    let mut known = KnownVelocities::default();
    let mut levels: Vec<Level> = Vec::new();
    let mut spec = spec.clone();
    loop {
        let clock = Instant::now();
        let (run, phase_one) = solve(levels.len() + 1, &spec)?;
        let velocity =
            swimmer::swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods)
                .ok_or_else(|| TargetError::NoVelocity {
                    level: levels.len() + 1,
                    resolution: describe_spec(&spec),
                })?;
        known.insert(&spec, velocity.mm_per_s);
        let start = phase_one.as_ref().map(|c| (&spec, c));
        let error =
            velocity_error::estimate_with(&spec, &velocity, &mut known, start, companion, cancel)?;
        let level = level_of(
            &spec,
            velocity.mm_per_s,
            error.as_ref(),
            clock.elapsed().as_secs_f64(),
        );
        let met = level.relative_error.is_some_and(|r| r <= target);
        let next = (!met && levels.len() + 1 < max_levels)
            .then(|| refinement(&spec, error.as_ref()))
            .flatten();
        levels.push(level);
        match next {
            Some((how, finer)) => {
                levels.last_mut().unwrap().refined_next = Some(how);
                spec = finer;
            }
            None => {
                return Ok(Refined {
                    spec,
                    run,
                    velocity,
                    error,
                    outcome: TargetOutcome {
                        target,
                        met,
                        levels,
                    },
                })
            }
        }
    }
}

/// `spec`'s resolution in words, as a level describes it.
pub fn describe_spec(spec: &SwimmerSpec) -> String {
    level_of(spec, f64::NAN, None, 0.0).describe()
}

fn level_of(spec: &SwimmerSpec, v: f64, error: Option<&VelocityError>, wall_time_s: f64) -> Level {
    let estimate = error.map(|e| e.total_mm_per_s);
    Level {
        steps_per_period: spec.time.steps_per_period,
        periods: periods(spec),
        cells: match &spec.body {
            BodySource::Generator(g) => Some([
                g.arm_divisions_length,
                g.arm_divisions_width,
                g.middle_divisions_width,
                g.middle_divisions_length,
            ]),
            _ => None,
        },
        velocity_mm_per_s: v,
        error_estimate_mm_per_s: estimate,
        relative_error: estimate.map(|e| e / v.abs()),
        refined_next: None,
        wall_time_s,
    }
}

/// Periods of the first oscillation (0 without one).
fn periods(spec: &SwimmerSpec) -> usize {
    let protocol = &spec.protocol;
    protocol
        .first_periodic()
        .and_then(|i| {
            let phase = &protocol.phases[i];
            Some((phase.duration() / phase.period()?).round() as usize)
        })
        .unwrap_or(0)
}

/// The refinement of the estimate's largest term that `spec` allows (within the presets'
/// bounds and the step budget), with the refined spec; `None` when none does.
fn refinement(
    spec: &SwimmerSpec,
    error: Option<&VelocityError>,
) -> Option<(Refinement, SwimmerSpec)> {
    let mut terms: Vec<(f64, Refinement)> = match error {
        Some(e) => vec![
            (e.time_mm_per_s, Refinement::Time),
            (e.mesh_along_mm_per_s.unwrap_or(0.0), Refinement::Along),
            (e.mesh_across_mm_per_s.unwrap_or(0.0), Refinement::Across),
            (e.fit_mm_per_s, Refinement::Periods),
        ],
        // no estimate: too few steps per period to halve
        None => vec![(1.0, Refinement::Time)],
    };
    terms.sort_by(|a, b| b.0.total_cmp(&a.0));
    terms
        .into_iter()
        .filter(|(size, _)| *size > 0.0)
        .find_map(|(_, how)| refined(spec, how).map(|s| (how, s)))
}

/// `spec` refined `how`, if it stays within the presets' bounds and the step budget.
pub fn refined(spec: &SwimmerSpec, how: Refinement) -> Option<SwimmerSpec> {
    let mut out = spec.clone();
    match how {
        Refinement::Time => out.time.steps_per_period *= 2,
        Refinement::Periods if periods(spec) == 0 => return None,
        Refinement::Periods => out.protocol = spec.protocol.with_periods(2 * periods(spec)),
        Refinement::Along | Refinement::Across => {
            let BodySource::Generator(g) = &spec.body else {
                return None;
            };
            out.body = BodySource::Generator(match how {
                Refinement::Along => finer_along(g),
                _ => finer_across(g),
            });
        }
    }
    let fits = out.time.steps_per_period <= MAX_STEPS_PER_PERIOD
        && match &out.body {
            BodySource::Generator(g) => g
                .build()
                .is_ok_and(|s| s.mesh.nodes.len() <= MAX_SWIMMER_NODES),
            _ => true,
        }
        && out.check_step_budget().is_ok();
    fits.then_some(out)
}

/// Twice the cells along each arm: the mesh whose [`velocity_error::coarse_along`] is `g`.
fn finer_along(g: &SwimmerGeometry) -> SwimmerGeometry {
    let mut finer = g.clone();
    finer.arm_divisions_length *= 2;
    finer
}

/// Twice the cells across each arm and over the middle piece, both ways: the mesh whose
/// [`velocity_error::coarse_across`] is `g`.
fn finer_across(g: &SwimmerGeometry) -> SwimmerGeometry {
    let mut finer = g.clone();
    let outer = (g.arm_divisions_width - g.middle_divisions_width) / 2;
    finer.middle_divisions_width = 2 * g.middle_divisions_width;
    finer.arm_divisions_width = finer.middle_divisions_width + 4 * outer;
    finer.middle_divisions_length = 2 * g.middle_divisions_length;
    finer
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::swimmer::ProtocolKind;
    use crate::scene::velocity_error::{coarse_across, coarse_along, coarse_dt_spec};

    fn geometry(spec: &SwimmerSpec) -> &SwimmerGeometry {
        match &spec.body {
            BodySource::Generator(g) => g,
            _ => unreachable!(),
        }
    }

    /// Each refinement is undone by the estimate's coarsening that way, so the level before
    /// is the refined level's companion and its velocity is reused.
    #[test]
    fn a_refined_level_has_the_level_before_as_its_companion() {
        let spec = SwimmerSpec::recommended(ProtocolKind::A);
        let g = geometry(&spec);
        assert_eq!(&coarse_along(&finer_along(g)), g);
        assert_eq!(&coarse_across(&finer_across(g)), g);
        let finer = refined(&spec, Refinement::Time).unwrap();
        assert_eq!(finer.time.steps_per_period, 2 * spec.time.steps_per_period);
        assert_eq!(coarse_dt_spec(&finer, 2).unwrap(), spec);
        // and its 4Δt companion is the level before's 2Δt companion
        assert_eq!(coarse_dt_spec(&finer, 4), coarse_dt_spec(&spec, 2));
        let longer = refined(&spec, Refinement::Periods).unwrap();
        assert_eq!(periods(&longer), 2 * periods(&spec));
        // a protocol without an oscillation has no periods to double
        let mut ramp_only = spec.clone();
        ramp_only.truncate(1.0);
        assert_eq!(periods(&ramp_only), 0);
        assert!(refined(&ramp_only, Refinement::Periods).is_none());
    }

    /// The largest term is refined; a direction that cannot be refined is passed over.
    #[test]
    fn the_largest_term_is_refined() {
        let spec = SwimmerSpec::recommended(ProtocolKind::A);
        let error = |time, along, across, fit| VelocityError {
            total_mm_per_s: time + along + across + fit,
            time_mm_per_s: time,
            time_order: 3.0,
            mesh_mm_per_s: Some(along + across),
            mesh_along_mm_per_s: Some(along),
            mesh_across_mm_per_s: Some(across),
            fit_mm_per_s: fit,
            coarse_dt_velocity_mm_per_s: 0.0,
            coarser_dt_velocity_mm_per_s: None,
            coarse_mesh_velocity_mm_per_s: None,
            coarse_width_velocity_mm_per_s: None,
            wall_time_s: 0.0,
        };
        let how = |e: VelocityError| refinement(&spec, Some(&e)).map(|(h, _)| h);
        assert_eq!(how(error(0.05, 0.1, 0.12, 0.0)), Some(Refinement::Across));
        assert_eq!(how(error(0.2, 0.1, 0.12, 0.0)), Some(Refinement::Time));
        assert_eq!(how(error(0.0, 0.3, 0.12, 0.0)), Some(Refinement::Along));
        assert_eq!(how(error(0.0, 0.0, 0.0, 0.01)), Some(Refinement::Periods));
        assert_eq!(
            refinement(&spec, None).map(|(h, _)| h),
            Some(Refinement::Time)
        );
        // at the bound of 10000 steps per period time cannot be refined: the next term is
        let mut capped = spec.clone();
        capped.time.steps_per_period = MAX_STEPS_PER_PERIOD;
        let e = error(0.2, 0.1, 0.0, 0.0);
        assert_eq!(
            refinement(&capped, Some(&e)).map(|(h, _)| h),
            Some(Refinement::Along)
        );
    }

    #[test]
    fn a_target_outside_zero_one_is_refused() {
        let spec = SwimmerSpec::recommended(ProtocolKind::A);
        for bad in [0.0, -0.1, 1.0, f64::NAN, f64::INFINITY] {
            let r = refine_to_target(
                &spec,
                bad,
                3,
                &mut |_, _| unreachable!("nothing runs"),
                &mut |_, _, _| {},
                &AtomicBool::new(false),
            );
            assert!(matches!(r, Err(TargetError::Target(_))), "{bad}");
        }
    }
}
