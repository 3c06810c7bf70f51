//! The one campaign runner: points in, outcomes out. A frequency sweep, a parameter sweep,
//! the paper's studies, a convergence study and the explorer's sweep all hand their points
//! here.
//!
//! - **Jobs.** Points run in parallel, pulled one at a time by each thread of the pool
//!   ([`Jobs`]; the only place a campaign builds a thread pool).
//! - **Shared prefix.** Swimmer points whose specs are equal up to their first periodic phase
//!   (protocol A's phase I, compared by value, [`SwimmerSpec::prefix_spec`]) start from one
//!   run of it; a group of one too, so that a point is computed alike in a whole sweep, a
//!   resumed one or a shard (equal to the last bit).
//! - **Early stop.** With `converge`, a swimmer point stops once its velocity has settled
//!   ([`VelocityWatch`]); the run itself ends there and hands back its records.
//! - **Cancel.** Setting the flag stops the running points at their next step and skips the
//!   rest; cancelled points are left out of the outcomes.
//! - **Resume and shards.** A point is known by its index: the caller passes only the points
//!   it wants (a shard's, those without a point file) and records each outcome as
//!   `on_point` sees it.

use super::progress::PointsProgress;
use crate::scene::efficiency::PowerMeter;
use crate::scene::swimmer::{self, swimming_velocity, Checkpoint, SwimmerRun, SwimmerSpec};
use crate::scene::velocity_error;
use crate::solver::coupled::{TimeStepReport, TransientError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What a campaign records of one point: the same record for every campaign, written as a
/// point file (JSON) and read back to resume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub index: usize,
    /// The point's coordinates in the campaign (swept values, ω, levels), one per axis.
    pub values: Vec<f64>,
    /// The swimming velocity (mm/s), `None` when the point failed or is not a swimmer run.
    pub velocity: Option<f64>,
    /// Its estimated error (mm/s, [`velocity_error`]), `None` when not estimated.
    #[serde(default)]
    pub velocity_error: Option<f64>,
    /// The measured quantity: `[V]` (mm/s) for a swimmer, otherwise the scene's (a
    /// cantilever's tip (u_x, u_z) in mm, a body's force in N).
    #[serde(default)]
    pub quantity: Vec<f64>,
    /// L*, M_n and F_n of the point (Eq. 42; generator bodies with a periodic phase).
    pub l_star: Option<f64>,
    pub m_n: Option<f64>,
    pub f_n: Option<f64>,
    /// The model's size: triangles, nodes and free DOFs.
    #[serde(default)]
    pub elements: usize,
    #[serde(default)]
    pub nodes: usize,
    #[serde(default)]
    pub dofs: usize,
    /// Converged steps and their Newton iterations (a shared prefix's included).
    pub steps: usize,
    pub newton_iterations: usize,
    /// The point's own wall time (s): a shared prefix's is left out.
    pub wall_time_s: f64,
    /// `ok`, or why the point has no result (an invalid value, a failed solve).
    pub status: String,
    /// When the run stopped because V had settled (s), `None` when it ran to the end.
    #[serde(default)]
    pub stopped_at_s: Option<f64>,
    /// When parts of the swimmer first passed through each other (s; there is no contact
    /// model, so V after it is not physical), `None` when they never did.
    #[serde(default)]
    pub self_intersection_from_s: Option<f64>,
    /// The field intensity b (N/(mm·A)) and period T (s) of the first oscillation, and the
    /// body length (mm; B + 2L for the generator's swimmer): what the design objectives
    /// scale V by ([`crate::campaign::optimize`]).
    #[serde(default)]
    pub field: Option<f64>,
    #[serde(default)]
    pub period_s: Option<f64>,
    #[serde(default)]
    pub body_length_mm: Option<f64>,
    /// The mean power spent on the fluid over the fitted periods and the power to tow the
    /// mean shape at V (N·mm/s), and their ratio, the efficiency
    /// ([`crate::scene::efficiency`]); `None` when the run ended before two fitted points.
    #[serde(default)]
    pub swimming_power: Option<f64>,
    #[serde(default)]
    pub towing_power: Option<f64>,
    #[serde(default)]
    pub efficiency: Option<f64>,
    /// The stroke amplitude (mm): half the extent of the arm tip's path in the y–z plane
    /// relative to the tracked point over the fitted periods ([`crate::scene::efficiency::Efficiency::stroke_mm`]).
    #[serde(default)]
    pub stroke_mm: Option<f64>,
}

impl PointRecord {
    /// A record of point `index` at `values` with nothing measured yet.
    pub fn new(index: usize, values: Vec<f64>) -> PointRecord {
        PointRecord {
            index,
            values,
            velocity: None,
            velocity_error: None,
            quantity: Vec::new(),
            l_star: None,
            m_n: None,
            f_n: None,
            elements: 0,
            nodes: 0,
            dofs: 0,
            steps: 0,
            newton_iterations: 0,
            wall_time_s: 0.0,
            status: String::new(),
            stopped_at_s: None,
            self_intersection_from_s: None,
            field: None,
            period_s: None,
            body_length_mm: None,
            swimming_power: None,
            towing_power: None,
            efficiency: None,
            stroke_mm: None,
        }
    }

    /// Whether the point has its result.
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }

    /// Why the point has no result, `None` for a good point.
    pub fn error(&self) -> Option<&str> {
        (!self.is_ok()).then_some(self.status.as_str())
    }
}

/// What a scene other than the swimmer measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneMeasure {
    pub quantity: Vec<f64>,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub steps: usize,
    pub newton_iterations: usize,
}

/// A scene run measured by a closure (cantilever tip, resistance force).
pub type SceneJob<'a> = Box<dyn Fn() -> Result<SceneMeasure, String> + Send + Sync + 'a>;

/// What a point runs.
pub enum Job<'a> {
    /// A swimmer run measured by its swimming velocity after its `skip_periods`.
    Swimmer(Box<SwimmerSpec>),
    /// Any other scene.
    Scene(SceneJob<'a>),
    /// A point that cannot run (an invalid value): recorded with this message.
    Invalid(String),
}

/// One point of a campaign.
pub struct Point<'a> {
    pub index: usize,
    pub values: Vec<f64>,
    pub job: Job<'a>,
}

/// How many points run at once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Jobs {
    /// In parallel on the current rayon pool (the caller's, e.g. the explorer's worker pool).
    #[default]
    Current,
    /// One after another, in order, on the current pool: each run's own parallel loops use
    /// all of it and its wall time is its own (convergence studies).
    Sequential,
    /// On a pool of this many threads built for the campaign.
    Threads(usize),
}

/// How the points are run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Options {
    pub jobs: Jobs,
    /// Run every swimmer point from scratch instead of sharing its prefix.
    pub from_scratch: bool,
    /// Stop a swimmer point once its V has settled to this relative tolerance.
    pub converge: Option<f64>,
    /// Estimate each swimmer point's velocity error by its companion runs
    /// ([`crate::scene::velocity_error`]; about 2.8× the point's cost in all).
    pub error_estimate: bool,
}

#[derive(Debug, thiserror::Error)]
#[error("cannot start the campaign's {threads} threads: {message}")]
pub struct PoolError {
    threads: usize,
    message: String,
}

/// Runs `points` and returns their records sorted by index (cancelled points left out).
/// `on_point` sees each record as it finishes, in completion order, from the pool's threads.
///
/// The points are pulled in order by one loop per thread (`par_bridge`), not split up
/// front (`par_iter`): the solver waits on its own one-thread pools
/// ([`crate::solver::condense::solo_pools`]), and a rayon thread waiting on another pool
/// runs queued jobs of its own meanwhile. Split jobs would be whole points, so every point
/// would start inside the previous one on the same stack and finish in reverse order (all of
/// them in memory at once, the first reported last, its wall time counting the others).
/// `par_bridge` never starts a second loop on a thread that runs one.
pub fn run(
    points: &[Point<'_>],
    options: &Options,
    on_point: &(dyn Fn(&PointRecord) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<PointRecord>, PoolError> {
    run_watched(points, options, on_point, cancel, None)
}

/// [`run`], telling `progress` (indexed by [`Point::index`]) how far each swimmer point
/// under way has got.
pub fn run_watched(
    points: &[Point<'_>],
    options: &Options,
    on_point: &(dyn Fn(&PointRecord) + Sync),
    cancel: &AtomicBool,
    progress: Option<&PointsProgress>,
) -> Result<Vec<PointRecord>, PoolError> {
    in_pool(options.jobs, || {
        let shared = if options.from_scratch {
            Vec::new()
        } else {
            shared_prefixes(points, cancel)
        };
        let one = |point: &Point<'_>| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let record = measure(point, &shared, options, cancel, progress);
            if let Some(p) = progress {
                p.done(point.index);
            }
            let record = record?;
            on_point(&record);
            Some(record)
        };
        let mut done: Vec<PointRecord> = match options.jobs {
            Jobs::Sequential => points.iter().filter_map(one).collect(),
            Jobs::Current | Jobs::Threads(_) => {
                points.iter().par_bridge().filter_map(one).collect()
            }
        };
        done.sort_by_key(|r| r.index);
        done
    })
}

/// A run of a study that yields its own row (a convergence table's line).
pub type RowJob<'a, R, E> = Box<dyn Fn() -> Result<R, E> + Send + Sync + 'a>;

/// Runs `jobs` one after another, in order, through [`run`] ([`Jobs::Sequential`]: each run's
/// own parallel loops use the whole current pool, its wall time is its own) and returns their
/// rows; `done` sees each row as it finishes. The first failure stops the study and is
/// returned.
pub fn run_rows<R: Send, E: Send>(
    jobs: Vec<RowJob<'_, R, E>>,
    done: &mut (dyn FnMut(&R) + Send),
) -> Result<Vec<R>, E> {
    let slots: Vec<Mutex<Option<Result<R, E>>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let failed = AtomicBool::new(false);
    let points: Vec<Point<'_>> = jobs
        .iter()
        .enumerate()
        .map(|(index, job)| {
            let (slot, failed) = (&slots[index], &failed);
            let measure = move || {
                let row = job();
                let status = match &row {
                    Ok(_) => Ok(SceneMeasure::default()),
                    Err(_) => {
                        failed.store(true, Ordering::Relaxed);
                        Err("failed".to_string())
                    }
                };
                *lock(slot) = Some(row);
                status
            };
            Point {
                index,
                values: vec![index as f64],
                job: Job::Scene(Box::new(measure)),
            }
        })
        .collect();
    let done = Mutex::new(done);
    let on_point = |r: &PointRecord| {
        if let Some(Ok(row)) = lock(&slots[r.index]).as_ref() {
            (lock(&done))(row);
        }
    };
    let options = Options {
        jobs: Jobs::Sequential,
        ..Options::default()
    };
    // a sequential run builds no pool, so it cannot fail to start one
    let _ = run(&points, &options, &on_point, &failed);
    drop(points);
    let mut rows = Vec::new();
    for slot in slots {
        match slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(row) => rows.push(row?),
            None => break,
        }
    }
    Ok(rows)
}

/// The mutex's value, also after a panic elsewhere (the data is a finished row).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f` on the pool `jobs` asks for.
pub fn in_pool<R: Send>(jobs: Jobs, f: impl FnOnce() -> R + Send) -> Result<R, PoolError> {
    match jobs {
        Jobs::Current | Jobs::Sequential => Ok(f()),
        Jobs::Threads(threads) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.max(1))
                .build()
                .map_err(|e| PoolError {
                    threads,
                    message: e.to_string(),
                })?;
            Ok(pool.install(f))
        }
    }
}

/// A prefix run shared by the swimmer points whose [`SwimmerSpec::prefix_spec`] equals its
/// `prefix`.
struct Shared {
    prefix: SwimmerSpec,
    checkpoint: Checkpoint,
}

/// One run of the prefix of every group of swimmer points that share it (the groups in
/// parallel). A prefix that fails is left out: its points repeat it and report the failure.
fn shared_prefixes(points: &[Point<'_>], cancel: &AtomicBool) -> Vec<Shared> {
    let mut groups: Vec<(SwimmerSpec, &SwimmerSpec)> = Vec::new();
    for point in points {
        let Job::Swimmer(spec) = &point.job else {
            continue;
        };
        let Some(prefix) = spec.prefix_spec() else {
            continue;
        };
        if !groups.iter().any(|(p, _)| *p == prefix) {
            groups.push((prefix, spec));
        }
    }
    groups
        .into_iter()
        .par_bridge()
        .filter_map(|(prefix, spec)| {
            let n = prefix.protocol.phases.len();
            let checkpoint = swimmer::run_prefix(spec, n, &mut |_, _| {}, cancel).ok()?;
            Some(Shared { prefix, checkpoint })
        })
        .collect()
}

/// Measures one point; `None` when cancelled.
fn measure(
    point: &Point<'_>,
    shared: &[Shared],
    options: &Options,
    cancel: &AtomicBool,
    progress: Option<&PointsProgress>,
) -> Option<PointRecord> {
    let mut record = PointRecord::new(point.index, point.values.clone());
    match &point.job {
        Job::Invalid(message) => record.status = message.clone(),
        Job::Scene(job) => {
            let clock = Instant::now();
            match job() {
                Ok(m) => {
                    record.quantity = m.quantity;
                    (record.elements, record.nodes, record.dofs) = (m.elements, m.nodes, m.dofs);
                    (record.steps, record.newton_iterations) = (m.steps, m.newton_iterations);
                    record.status = "ok".into();
                }
                Err(e) => record.status = e,
            }
            record.wall_time_s = clock.elapsed().as_secs_f64();
        }
        Job::Swimmer(spec) => {
            let start = spec.prefix_spec().and_then(|prefix| {
                shared
                    .iter()
                    .find(|s| s.prefix == prefix)
                    .map(|s| &s.checkpoint)
            });
            let (converge, estimate) = (options.converge, options.error_estimate);
            let watch = progress.map(|p| (p, point.index));
            measure_swimmer(spec, start, converge, estimate, cancel, watch, &mut record)?;
        }
    }
    Some(record)
}

/// Runs `spec` (from `start` when given: its steps count, its wall time does not) and fits
/// its swimming velocity after its `skip_periods` into `record`; `None` when cancelled. A
/// failed run is recorded with its error and the counts up to it. With `converge = Some(tol)`
/// the run stops once the fitted V has changed by at most `tol · |V|` over each of two
/// successive periods ([`VelocityWatch`]). With `error_estimate` the velocity's error is
/// estimated by its companion runs ([`velocity_error`]) into `record.velocity_error`, which
/// stays `None` if they fail. `progress`, with the point's index in it, sees the simulated
/// time after every step (from `start`'s end) and the start of the error estimate.
pub fn measure_swimmer(
    spec: &SwimmerSpec,
    start: Option<&Checkpoint>,
    converge: Option<f64>,
    error_estimate: bool,
    cancel: &AtomicBool,
    progress: Option<(&PointsProgress, usize)>,
    record: &mut PointRecord,
) -> Option<()> {
    // the share shown is of the point's own part: after a shared phase I, from its end
    let begin = start.and_then(|c| c.steps.last()).map_or(0.0, |r| r.time);
    let end = spec.protocol.duration() - begin;
    let clock = Instant::now();
    if let Some(d) = spec.dimensionless() {
        (record.l_star, record.m_n, record.f_n) = (Some(d.l_star), Some(d.m_n), Some(d.f_n));
    }
    if let Some((b, period, _)) = spec.oscillation() {
        (record.field, record.period_s) = (Some(b), Some(period));
    }
    let (mut steps, mut iterations) = start.map_or((0, 0), |c| {
        (c.steps.len(), c.steps.iter().map(|r| r.iterations).sum())
    });
    let mut meter = PowerMeter::new(spec);
    let mut count = |r: &TimeStepReport, model: &crate::shell::ShellModel| {
        meter.step(r, model);
        steps += 1;
        iterations += r.iterations;
        if let Some((p, index)) = progress {
            p.running(index, r.time - begin, end);
        }
    };
    let mut watch = converge.map(|tol| VelocityWatch::new(spec, start, tol));
    let mut stop = |r: &TimeStepReport| watch.as_mut().is_some_and(|w| w.step(r));
    let result = swimmer::run_until(spec, start, &mut count, &mut stop, cancel);
    record.steps = steps;
    record.newton_iterations = iterations;
    match result {
        Err(TransientError::Cancelled { .. }) => return None,
        Err(e) => record.status = e.to_string(),
        Ok(run) => {
            record_run(spec, &run, watch.and_then(|w| w.velocity), record);
            if let Some(v) = record.velocity {
                // a towing solve that fails leaves the efficiency out, not the point
                if let Ok(Some(e)) = meter.finish(v, &spec.fluid()) {
                    record.swimming_power = Some(e.swimming_power);
                    record.towing_power = Some(e.towing_power);
                    record.efficiency = Some(e.efficiency);
                    record.stroke_mm = Some(e.stroke_mm);
                }
            }
            if error_estimate && record.velocity.is_some() {
                if let Some((p, index)) = progress {
                    p.estimating(index);
                }
                estimate_error(spec, &run, cancel, record)?;
            }
        }
    }
    record.wall_time_s = clock.elapsed().as_secs_f64();
    Some(())
}

/// The companion runs of a measured point (over the same time span as its run, which may
/// have stopped early), their estimate into `record`; `None` when cancelled.
fn estimate_error(
    spec: &SwimmerSpec,
    run: &SwimmerRun,
    cancel: &AtomicBool,
    record: &mut PointRecord,
) -> Option<()> {
    let mut span = spec.clone();
    if let Some(t) = run.stopped_at {
        span.truncate(t);
    }
    let fit = swimming_velocity(&run.steps, &span.protocol, span.time.skip_periods)?;
    match velocity_error::estimate(&span, &fit, &mut |_, _, _| {}, cancel) {
        Err(TransientError::Cancelled { .. }) => return None,
        // V stands without its error bar (an empty cell) when a companion fails
        Err(_) => {}
        Ok(estimate) => record.velocity_error = estimate.map(|e| e.total_mm_per_s),
    }
    Some(())
}

/// The velocity, sizes and records of a finished (or settled) swimmer run.
fn record_run(
    spec: &SwimmerSpec,
    run: &SwimmerRun,
    settled: Option<f64>,
    record: &mut PointRecord,
) {
    (record.elements, record.nodes, record.dofs) = (run.elements, run.nodes, run.dofs);
    record.body_length_mm = Some(run.body_length);
    record.self_intersection_from_s = run.self_intersection.as_ref().map(|r| r.first_time_s);
    record.stopped_at_s = run.stopped_at;
    let skip = spec.time.skip_periods;
    let velocity = match run.stopped_at {
        Some(_) => settled,
        None => swimming_velocity(&run.steps, &spec.protocol, skip).map(|v| v.mm_per_s),
    };
    match velocity {
        Some(v) => {
            record.velocity = Some(v);
            record.quantity = vec![v];
            record.status = "ok".into();
        }
        None => {
            record.status = format!(
                "no velocity fit: fewer than two periodic points after skipping {skip} periods"
            )
        }
    }
}

/// Watches a run's periodic points (t_p1 + kT after the skipped periods) and says when the
/// least-squares V through them has settled: changed by at most `tol · |V|` at each of the
/// last two new points (so at least four points: three slopes).
pub struct VelocityWatch {
    tol: f64,
    skip: usize,
    protocol: crate::magnet::protocol::Protocol,
    times: Vec<f64>,
    /// The steps so far (the checkpoint's first), for the fit.
    steps: Vec<TimeStepReport>,
    next: usize,
    /// The latest fitted V (mm/s).
    pub velocity: Option<f64>,
    calm: usize,
    /// The time (s) at which V had settled.
    pub converged_at: Option<f64>,
}

impl VelocityWatch {
    pub fn new(spec: &SwimmerSpec, start: Option<&Checkpoint>, tol: f64) -> VelocityWatch {
        let skip = spec.time.skip_periods;
        VelocityWatch {
            tol,
            skip,
            protocol: spec.protocol.clone(),
            times: spec.protocol.periodic_times(skip),
            steps: start.map_or_else(Vec::new, |c| c.steps.clone()),
            next: 0,
            velocity: None,
            calm: 0,
            converged_at: None,
        }
    }

    /// Takes one converged step; true once V has settled.
    pub fn step(&mut self, r: &TimeStepReport) -> bool {
        self.steps.push(r.clone());
        let eps = 1e-9 * r.time.abs().max(1.0);
        let mut reached = false;
        while self
            .times
            .get(self.next)
            .is_some_and(|&t| t <= r.time + eps)
        {
            self.next += 1;
            reached = true;
        }
        if !reached || self.next < 2 || self.converged_at.is_some() {
            return self.converged_at.is_some();
        }
        let v = swimming_velocity(&self.steps, &self.protocol, self.skip).map(|v| v.mm_per_s);
        if let (Some(new), Some(old)) = (v, self.velocity) {
            if (new - old).abs() <= self.tol * new.abs() {
                self.calm += 1;
            } else {
                self.calm = 0;
            }
        }
        self.velocity = v;
        if self.calm >= 2 {
            self.converged_at = Some(r.time);
        }
        self.converged_at.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::swimmer::ProtocolKind;
    use std::f64::consts::TAU;
    use std::sync::Mutex;

    /// A trace z(t) sampled at every step of the paper protocol (T/8 steps in phase II).
    fn trace(spec: &SwimmerSpec, z: impl Fn(f64) -> f64) -> Vec<TimeStepReport> {
        let (_, period, _) = spec.oscillation().unwrap();
        let t_p1 = spec.protocol.phases[0].duration();
        let end: f64 = spec.protocol.phases.iter().map(|p| p.duration()).sum();
        let mut out = Vec::new();
        let mut t = t_p1;
        while t < end - 1e-12 {
            t += period / 8.0;
            out.push(TimeStepReport {
                step: out.len(),
                time: t,
                dt: period / 8.0,
                iterations: 2,
                residual: 0.0,
                tracked: [0.0, 0.0, z(t)],
                field: [0.0; 3],
                net_fluid_force: 0.0,
                max_nodal_fluid_force: 0.0,
                fluid_power: 0.0,
                bdf2: true,
                bdf3: false,
            });
        }
        out
    }

    #[test]
    fn the_watch_stops_at_the_fourth_point_of_a_steady_swim_and_waits_out_a_transient() {
        let spec = SwimmerSpec::recommended(ProtocolKind::A);
        let (_, period, _) = spec.oscillation().unwrap();
        let t_p1 = spec.protocol.phases[0].duration();
        let skip = spec.time.skip_periods as f64;
        // periodic z = V t + wobble: every fit is exact, V settles at the 4th point
        let steady = trace(&spec, |t| {
            -5.0 * t + 0.1 * (TAU * (t - t_p1) / period).sin()
        });
        let mut w = VelocityWatch::new(&spec, None, 1e-6);
        let stop = steady.iter().position(|r| w.step(r)).unwrap();
        let expected = t_p1 + (skip + 3.0) * period;
        assert!(
            (steady[stop].time - expected).abs() < 1e-9,
            "{}",
            steady[stop].time
        );
        assert!((w.velocity.unwrap() + 5.0).abs() < 1e-9);
        // a start-up transient 0.02 e^{-(t - t_p1)/τ} mm with τ = 3T: the fit's slope
        // drifts by more than 1e-3 |V| per period for a while, then settles
        let tau = 3.0 * period;
        let transient = trace(&spec, |t| -5.0 * t + 0.02 * (-(t - t_p1) / tau).exp());
        let mut w = VelocityWatch::new(&spec, None, 1e-3);
        let stop = transient.iter().position(|r| w.step(r)).unwrap();
        assert!(
            transient[stop].time > expected + 1.5 * period,
            "{}",
            transient[stop].time
        );
        let v = w.velocity.unwrap();
        assert!(
            (v + 5.0).abs() < 1e-2 * 5.0,
            "V = {v}: within 1% of the true −5 mm/s"
        );
    }

    /// A point whose job stands in for a solve: it measures `value`, or fails for `None`.
    fn fake(index: usize, value: Option<f64>, ran: &'static AtomicBool) -> Point<'static> {
        Point {
            index,
            values: vec![index as f64],
            job: Job::Scene(Box::new(move || {
                ran.store(true, Ordering::Relaxed);
                value
                    .map(|v| SceneMeasure {
                        quantity: vec![v],
                        ..Default::default()
                    })
                    .ok_or_else(|| "Newton did not converge".to_string())
            })),
        }
    }

    #[test]
    fn the_runner_keeps_failed_and_invalid_points_and_sorts_by_index() {
        static RAN: AtomicBool = AtomicBool::new(false);
        let mut points: Vec<Point> = (0..5)
            .rev()
            .map(|i| fake(i, (i != 2).then_some(-(i as f64)), &RAN))
            .collect();
        points.push(Point {
            index: 5,
            values: vec![5.0],
            job: Job::Invalid("'geometry.thickness' must be > 0 mm, got 0".into()),
        });
        let seen = Mutex::new(Vec::new());
        let opts = Options {
            jobs: Jobs::Threads(2),
            ..Options::default()
        };
        let done = run(
            &points,
            &opts,
            &|p| seen.lock().unwrap().push(p.index),
            &AtomicBool::new(false),
        )
        .unwrap();
        let order: Vec<usize> = done.iter().map(|p| p.index).collect();
        assert_eq!(order, [0, 1, 2, 3, 4, 5]);
        assert_eq!(done[3].quantity, [-3.0]);
        assert_eq!(done[2].error(), Some("Newton did not converge"));
        assert!(done[5].error().unwrap().starts_with("'geometry.thickness'"));
        assert_eq!(done.iter().filter(|p| p.is_ok()).count(), 4);
        let mut seen = seen.into_inner().unwrap();
        seen.sort();
        assert_eq!(seen, [0, 1, 2, 3, 4, 5], "every point shown once");
    }

    #[test]
    fn a_cancelled_campaign_runs_nothing_more() {
        static RAN: AtomicBool = AtomicBool::new(false);
        let points: Vec<Point> = (0..4).map(|i| fake(i, Some(1.0), &RAN)).collect();
        let cancel = AtomicBool::new(true);
        let done = run(&points, &Options::default(), &|_| {}, &cancel).unwrap();
        assert!(done.is_empty());
        assert!(
            !RAN.load(Ordering::Relaxed),
            "a point ran although cancelled"
        );
        // cancelled by the second point to finish, one thread: the rest never start
        let cancel = AtomicBool::new(false);
        let shown = Mutex::new(0);
        let opts = Options {
            jobs: Jobs::Threads(1),
            ..Options::default()
        };
        let on_point = |_: &PointRecord| {
            let mut n = shown.lock().unwrap();
            *n += 1;
            if *n == 2 {
                cancel.store(true, Ordering::Relaxed);
            }
        };
        let done = run(&points, &opts, &on_point, &cancel).unwrap();
        assert_eq!(done.len(), 2);
        assert_eq!(*shown.lock().unwrap(), 2);
    }

    #[test]
    fn points_share_a_prefix_only_when_it_is_equal() {
        let a = SwimmerSpec::recommended(ProtocolKind::A);
        let faster = SwimmerSpec {
            protocol: a.protocol.with_period(0.01).unwrap(),
            ..a.clone()
        };
        let mut stiffer = a.clone();
        stiffer.youngs_modulus *= 2.0;
        assert_eq!(a.prefix_spec(), faster.prefix_spec());
        assert_ne!(a.prefix_spec(), stiffer.prefix_spec());
        assert_eq!(a.prefix_spec().unwrap().protocol.phases.len(), 1);
    }
}
