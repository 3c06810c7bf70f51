//! The explorer's solver thread: it takes one job at a time from a channel, runs it on its
//! own rayon pool and streams what happens back as [`Event::Worker`] messages, tagged with
//! the job's id so that the UI can ignore a job it has replaced.
//!
//! A job is cancelled through its own flag, which the solver reads before every time step
//! ([`crate::solver::coupled`]), so a cancel takes effect within one step. A panic inside
//! the solver is caught and reported as a failed job: the explorer keeps running.

use super::Event;
use crate::campaign::optimize::{
    level_options, search, start_values, Known, Level, OptimizeError, Outcome, Problem, Schedule,
};
use crate::campaign::param_sweep::{run_defs, PointDef};
use crate::campaign::progress::PointsProgress;
use crate::campaign::runner::Jobs;
use crate::campaign::runner::PointRecord;
use crate::campaign::sweep::{run_frequency_sweep, FrequencySweep, SweepError};
use crate::output::sweep::{write_sweep, SweepFiles};
use crate::preset::swimmer::SwimmerPreset;
use crate::scene::self_intersection::{Monitor, SelfIntersection};
use crate::scene::swimmer::{self, SwimVelocity, SwimmerSpec};
use crate::scene::velocity_error;
use crate::solver::activity::StepActivity;
use crate::solver::coupled::{TimeStepReport, TransientError};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::time::Instant;

/// What the explorer asks the worker to do.
#[derive(Clone, Debug)]
pub struct Job {
    /// Increases with every job; messages carry it.
    pub id: u64,
    /// Set to stop the job (read before each time step and between Newton iterations).
    pub cancel: Arc<AtomicBool>,
    /// What a run's current step is doing, written by the solver (the status line of a slow
    /// step reads it); a sweep leaves it idle.
    pub activity: Arc<StepActivity>,
    pub kind: JobKind,
}

/// The kinds of job.
#[derive(Clone, Debug)]
pub enum JobKind {
    /// One coupled run of the preset. `base` is the directory a Gmsh body's path is
    /// relative to.
    Run {
        preset: Box<SwimmerPreset>,
        base: PathBuf,
    },
    /// A frequency sweep of the preset, its points in parallel; the table and plot are
    /// written into `out` when it ends.
    Sweep {
        preset: Box<SwimmerPreset>,
        base: PathBuf,
        sweep: FrequencySweep,
        out: PathBuf,
        /// How far each point has got (indexed as `sweep.omegas()`), for the status line.
        progress: Arc<PointsProgress>,
    },
    /// A design optimisation of the preset ([`crate::campaign::optimize`]), its evaluations
    /// in memory, at most `budget` screened.
    Optimize {
        preset: Box<SwimmerPreset>,
        base: PathBuf,
        problem: Box<Problem>,
        budget: usize,
    },
}

/// How a finished run went.
#[derive(Clone, Debug)]
pub struct RunTotals {
    pub steps: usize,
    pub newton_iterations: usize,
    pub step_cuts: usize,
    /// Wall time of the solve (s).
    pub wall_time_s: f64,
    /// The average swimming velocity (mm/s), when phase II had enough periods.
    pub velocity: Option<SwimVelocity>,
    /// V in body lengths per period, when there is a velocity and an oscillation.
    pub body_lengths_per_period: Option<f64>,
}

/// A message from the worker about job `id`.
#[derive(Clone, Debug)]
pub enum WorkerMsg {
    /// The model is built: the mesh edges (node pairs) for the side view, the planned step
    /// count and the protocol's end time (s).
    Started {
        id: u64,
        edges: Vec<[usize; 2]>,
        planned_steps: usize,
        t_end: f64,
        body_length: f64,
    },
    /// A converged time step, with the (y, z) of every node at its end (mm) and the wall
    /// time since the solve started (s).
    Step {
        id: u64,
        report: TimeStepReport,
        yz: Vec<[f64; 2]>,
        wall: f64,
    },
    /// The step just sent ended with parts of the mid-surface passing through each other:
    /// the run's record so far (first and last time, steps, an example pair).
    SelfIntersection { id: u64, record: SelfIntersection },
    /// A preliminary V (mm/s) from a coarse run before the real one ([`preliminary_spec`]):
    /// what it was (`how`) and its wall time (s); `None` when it had no velocity fit.
    Preliminary {
        id: u64,
        velocity: Option<f64>,
        how: String,
        wall: f64,
    },
    /// The run reached the protocol's end.
    Finished { id: u64, totals: RunTotals },
    /// The velocity's error estimate after a finished run, by its companion runs (mm/s), or
    /// why there is none.
    VelocityError {
        id: u64,
        estimate: Result<f64, String>,
    },
    /// The run was cancelled at time `time` (s).
    Cancelled { id: u64, time: f64 },
    /// The run failed (bad input, Newton divergence, a solver panic): the message.
    Failed { id: u64, message: String },
    /// A frequency of the sweep finished (successfully or with its error).
    SweepPoint { id: u64, point: Box<PointRecord> },
    /// The sweep ended: every point, sorted by ω, and the files written (or why not).
    SweepDone {
        id: u64,
        points: Vec<PointRecord>,
        files: Result<SweepFiles, String>,
    },
    /// An evaluation of the optimisation finished.
    OptimizeEvaluation { id: u64 },
    /// The optimisation after a generation (`done`: after its last).
    OptimizeOutcome {
        id: u64,
        outcome: Box<Outcome>,
        done: bool,
    },
}

impl WorkerMsg {
    /// The job the message is about.
    pub fn id(&self) -> u64 {
        match self {
            WorkerMsg::Started { id, .. }
            | WorkerMsg::Step { id, .. }
            | WorkerMsg::SelfIntersection { id, .. }
            | WorkerMsg::Preliminary { id, .. }
            | WorkerMsg::Finished { id, .. }
            | WorkerMsg::VelocityError { id, .. }
            | WorkerMsg::Cancelled { id, .. }
            | WorkerMsg::Failed { id, .. }
            | WorkerMsg::SweepPoint { id, .. }
            | WorkerMsg::SweepDone { id, .. }
            | WorkerMsg::OptimizeEvaluation { id }
            | WorkerMsg::OptimizeOutcome { id, .. } => *id,
        }
    }
}

/// Starts the worker thread with a rayon pool of `threads` threads; the sender takes jobs.
/// The thread ends when the sender is dropped.
pub fn spawn(events: Sender<Event>, threads: usize) -> std::io::Result<Sender<Job>> {
    let (tx, rx) = mpsc::channel::<Job>();
    std::thread::Builder::new()
        .name("magswim-worker".into())
        .spawn(move || work(&rx, &events, threads))?;
    Ok(tx)
}

fn work(jobs: &Receiver<Job>, events: &Sender<Event>, threads: usize) {
    lower_priority();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("magswim-solver-{i}"))
        .start_handler(|_| lower_priority())
        .build();
    while let Ok(job) = jobs.recv() {
        let id = job.id;
        let send = |m: WorkerMsg| {
            let _ = events.send(Event::Worker(m));
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| match &pool {
            Ok(pool) => pool.install(|| execute(&job, &send)),
            Err(_) => execute(&job, &send),
        }));
        if let Err(payload) = outcome {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown cause".into());
            send(WorkerMsg::Failed {
                id,
                message: format!("internal error: the solver panicked ({what})"),
            });
        }
    }
}

/// Lowers the calling thread's scheduling priority (nice 10; Linux only), so that on a
/// machine whose cores the solver fills, the UI thread still gets a core as soon as a key
/// arrives. Threads inherit it, the solver's own one-thread pools included.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority on the calling thread's id only changes its nice value.
    unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, 10);
    }
}

/// Runs one job, sending its messages.
pub fn execute(job: &Job, send: &(dyn Fn(WorkerMsg) + Sync)) {
    match &job.kind {
        JobKind::Run { preset, base } => run_swimmer(job, preset, base, send),
        JobKind::Sweep {
            preset,
            base,
            sweep,
            out,
            progress,
        } => run_sweep(job, preset, base, sweep, out, progress, send),
        JobKind::Optimize {
            preset,
            base,
            problem,
            budget,
        } => run_optimize(job, preset, base, problem, *budget, send),
    }
}

/// The search of `magswim optimize` on the panel's design, its evaluations in memory and on
/// the worker's pool; an outcome sent after every generation.
fn run_optimize(
    job: &Job,
    preset: &SwimmerPreset,
    base: &std::path::Path,
    problem: &Problem,
    budget: usize,
    send: &(dyn Fn(WorkerMsg) + Sync),
) {
    let id = job.id;
    let table = match preset
        .to_toml_string()
        .and_then(|t| crate::preset::parse_table(&t))
    {
        Ok(t) => t,
        Err(e) => {
            return send(WorkerMsg::Failed {
                id,
                message: error_chain(&e),
            })
        }
    };
    let (start, _) = start_values(problem, &table);
    let skip = preset.time.skip_periods;
    let known = Known::new();
    let mut evaluate = |level: Level, defs: &[PointDef]| {
        let opts = level_options(problem, level, skip, Jobs::Current);
        let on_point = |_: &PointRecord| send(WorkerMsg::OptimizeEvaluation { id });
        run_defs(&table, base, defs, &opts, &on_point, &job.cancel)
            .map_err(|e| OptimizeError::Run(e.to_string()))
    };
    let mut on_generation = |o: &Outcome| {
        send(WorkerMsg::OptimizeOutcome {
            id,
            outcome: Box::new(o.clone()),
            done: false,
        })
    };
    let schedule = Schedule {
        budget,
        shard: None,
    };
    match search(
        problem,
        &table,
        &start,
        schedule,
        &known,
        &mut evaluate,
        &mut on_generation,
    ) {
        Ok(outcome) => send(WorkerMsg::OptimizeOutcome {
            id,
            outcome: Box::new(outcome),
            done: true,
        }),
        Err(_) if job.cancel.load(std::sync::atomic::Ordering::Relaxed) => {
            send(WorkerMsg::Cancelled { id, time: 0.0 })
        }
        Err(e) => send(WorkerMsg::Failed {
            id,
            message: e.to_string(),
        }),
    }
}

fn run_sweep(
    job: &Job,
    preset: &SwimmerPreset,
    base: &std::path::Path,
    sweep: &FrequencySweep,
    out: &std::path::Path,
    progress: &PointsProgress,
    send: &(dyn Fn(WorkerMsg) + Sync),
) {
    let id = job.id;
    let spec = match preset.to_swimmer_spec_in(base) {
        Ok(s) => s,
        Err(e) => {
            return send(WorkerMsg::Failed {
                id,
                message: error_chain(&e),
            })
        }
    };
    let on_point = |p: &PointRecord| {
        send(WorkerMsg::SweepPoint {
            id,
            point: Box::new(p.clone()),
        })
    };
    match run_frequency_sweep(&spec, sweep, &on_point, &job.cancel, Some(progress)) {
        Ok(points) => {
            let files =
                write_sweep(out, &preset.name, &points, sweep.periods).map_err(|e| error_chain(&e));
            send(WorkerMsg::SweepDone { id, points, files });
        }
        Err(SweepError::Cancelled) => send(WorkerMsg::Cancelled { id, time: 0.0 }),
        Err(e) => send(WorkerMsg::Failed {
            id,
            message: e.to_string(),
        }),
    }
}

fn run_swimmer(
    job: &Job,
    preset: &SwimmerPreset,
    base: &std::path::Path,
    send: &(dyn Fn(WorkerMsg) + Sync),
) {
    let id = job.id;
    let fail = |message: String| send(WorkerMsg::Failed { id, message });
    let spec = match preset.to_swimmer_spec_in(base) {
        Ok(s) => s,
        Err(e) => return fail(error_chain(&e)),
    };
    let body = match spec.shell_body() {
        Ok(b) => b,
        Err(e) => return fail(format!("building the swimmer: {}", error_chain(&e))),
    };
    send(WorkerMsg::Started {
        id,
        edges: edges(&body.mesh.triangles),
        planned_steps: spec.planned_steps(),
        t_end: spec.protocol.duration(),
        body_length: body.body_length,
    });
    // the run keeps its own record, but only hands it over at the end; the explorer warns
    // as soon as it happens (the test costs well under a millisecond on Table 1's mesh)
    let mut monitor = Monitor::new(&body.mesh);
    drop(body);
    let start = Instant::now();
    if let Some((coarse, how)) = preliminary_spec(&spec) {
        let velocity =
            match swimmer::run_watched(&coarse, &mut |_, _| {}, &job.cancel, &job.activity) {
                Ok(run) => swimmer::swimming_velocity(
                    &run.steps,
                    &coarse.protocol,
                    coarse.time.skip_periods,
                )
                .map(|v| v.mm_per_s),
                Err(TransientError::Cancelled { time }) => {
                    return send(WorkerMsg::Cancelled { id, time });
                }
                // the real run will say what is wrong
                Err(_) => None,
            };
        send(WorkerMsg::Preliminary {
            id,
            velocity,
            how,
            wall: start.elapsed().as_secs_f64(),
        });
    }
    let start = Instant::now();
    let result = swimmer::run_watched(
        &spec,
        &mut |r, m| {
            send(WorkerMsg::Step {
                id,
                report: r.clone(),
                yz: m.x.iter().map(|p| [p.y, p.z]).collect(),
                wall: start.elapsed().as_secs_f64(),
            });
            if monitor.observe(r.time, &m.x) > 0 {
                if let Some(record) = monitor.record() {
                    send(WorkerMsg::SelfIntersection {
                        id,
                        record: record.clone(),
                    });
                }
            }
        },
        &job.cancel,
        &job.activity,
    );
    match result {
        Ok(run) => {
            let totals = run.totals();
            let velocity =
                swimmer::swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods);
            let per_period = velocity
                .as_ref()
                .and_then(|v| spec.body_lengths_per_period(v.mm_per_s, run.body_length));
            send(WorkerMsg::Finished {
                id,
                totals: RunTotals {
                    steps: totals.steps,
                    newton_iterations: totals.newton_iterations,
                    step_cuts: totals.step_cuts,
                    wall_time_s: start.elapsed().as_secs_f64(),
                    velocity: velocity.clone(),
                    body_lengths_per_period: per_period,
                },
            });
            if let Some(v) = &velocity {
                estimate_error(id, &spec, v, &job.cancel, send);
            }
        }
        Err(TransientError::Cancelled { time }) => send(WorkerMsg::Cancelled { id, time }),
        Err(e) => fail(error_chain(&e)),
    }
}

/// The coarse run whose V the explorer shows first, marked preliminary, while the real one
/// runs (issue 17: a first V within about 5% in seconds): the spec cut to
/// [`PRELIMINARY_FIT_PERIODS`] periods after its skipped ones, at half its steps per period
/// (at least 24: BDF3 at 16 is 5% off for Table 1) and phase I in [`PRELIMINARY_RAMP_STEPS`] steps, the mesh kept. With a
/// description; `None` when the protocol has no oscillation, or the spec is no finer than
/// this already.
pub fn preliminary_spec(spec: &SwimmerSpec) -> Option<(SwimmerSpec, String)> {
    let mut coarse = spec.clone();
    coarse.cut_to_periods(spec.time.skip_periods + PRELIMINARY_FIT_PERIODS);
    coarse.time.steps_per_period = (spec.time.steps_per_period / 2).max(24);
    let ramp: f64 = coarse.protocol.prefix().iter().map(|p| p.duration()).sum();
    if ramp > 0.0 {
        coarse.time.ramp_dt = coarse.time.ramp_dt.max(ramp / PRELIMINARY_RAMP_STEPS);
    }
    let cheaper = coarse.planned_steps() * 2 <= spec.planned_steps();
    (spec.protocol.first_periodic().is_some() && cheaper).then(|| {
        let how = format!(
            "{} periods at {} steps per period",
            spec.time.skip_periods + PRELIMINARY_FIT_PERIODS,
            coarse.time.steps_per_period
        );
        (coarse, how)
    })
}

/// Periods the preliminary run fits V over, after the skipped ones: one, V the tracked
/// point's advance over it (measured on Table 1: −5.995 mm/s against the converged
/// −5.818 ± 0.024, 3.0%, in 2.9 s of a whole CLI run on two cores).
pub const PRELIMINARY_FIT_PERIODS: usize = 1;
/// Steps of the preliminary run's phase I (a slow ramp: nearly static).
pub const PRELIMINARY_RAMP_STEPS: f64 = 15.0;

/// The velocity's error estimate of a finished run by its companion runs
/// ([`velocity_error`]); nothing is sent when the job is cancelled meanwhile (a new run).
fn estimate_error(
    id: u64,
    spec: &SwimmerSpec,
    velocity: &SwimVelocity,
    cancel: &AtomicBool,
    send: &(dyn Fn(WorkerMsg) + Sync),
) {
    let estimate = match velocity_error::estimate(spec, velocity, &mut |_, _, _| {}, cancel) {
        Ok(Some(e)) => Ok(e.total_mm_per_s),
        Ok(None) => Err("too few steps per period to halve".to_string()),
        Err(TransientError::Cancelled { .. }) => return,
        Err(e) => Err(error_chain(&e)),
    };
    send(WorkerMsg::VelocityError { id, estimate });
}

/// The message of `e` and of each of its causes, joined by ": ".
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}

/// The distinct edges of a triangle mesh, each as (smaller, larger) node index.
pub fn edges(triangles: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let mut out: Vec<[usize; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_preliminary_run_is_short_and_coarse_in_time_only() {
        let spec = SwimmerSpec::recommended(swimmer::ProtocolKind::A);
        let (coarse, how) = preliminary_spec(&spec).unwrap();
        // phase I in 15 steps of 0.1 s, then 2 + 1 periods at 24 steps per period (the
        // floor: half the presets' 32 would be 5% off)
        assert_eq!(coarse.time.steps_per_period, 24);
        assert!((coarse.time.ramp_dt - 0.1).abs() < 1e-12);
        assert_eq!(coarse.planned_steps(), 15 + 3 * 24);
        assert_eq!(coarse.body, spec.body);
        assert_eq!(coarse.protocol.periodic_times(2).len(), 2);
        assert_eq!(how, "3 periods at 24 steps per period");
        // a spec that short already has none
        assert!(preliminary_spec(&coarse).is_none());
    }

    #[test]
    fn a_square_of_two_triangles_has_five_edges() {
        assert_eq!(
            edges(&[[0, 1, 2], [0, 2, 3]]),
            vec![[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]
        );
    }
}
