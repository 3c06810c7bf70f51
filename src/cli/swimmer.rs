//! `magswim run` for swimmer presets: the coupled solve with a progress line, then the
//! post-processing (tractions of the VTK frames, the flow slice) and the output files.

use super::{Accuracy, ProgressLine};
use crate::output::error_text;
use crate::output::swimmer::{write_run, RunOutput, SwimmerSummary, Timings};
use crate::preset::{Preset, PresetError, Scene, SwimmerPreset};
use crate::scene::swimmer::{
    self, Checkpoint, RunPlan, ShellBody, SwimVelocity, SwimmerRun, SwimmerSpec,
    MAX_STEPS_PER_PERIOD, MAX_SWIMMER_NODES, MAX_SWIMMER_STEPS,
};
use crate::scene::swimmer_post::{flow_slice, step_tractions, FlowSlice, Frame, Recorder};
use crate::scene::target_error::{self, TargetOutcome};
use crate::scene::velocity_error::{self, Companion, VelocityError};
use crate::shell::ShellModel;
use crate::solver::coupled::TimeStepReport;
use anyhow::{Context, Result};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// `magswim run --dry-run`: a swimmer preset's plan ([`RunPlan`]) printed, nothing solved or
/// written; other scenes are refused.
pub(super) fn dry_run(preset: &Preset, source: &Path) -> Result<()> {
    let Preset::Swimmer(p) = preset else {
        return Err(PresetError::Invalid {
            key: "--dry-run".into(),
            allowed: "used with a swimmer preset".into(),
            got: format!("a {:?} preset", preset.scene()).to_lowercase(),
        }
        .into());
    };
    let base = source.parent().unwrap_or(Path::new("."));
    let plan = p
        .plan(base)
        .with_context(|| format!("in preset '{}'", source.display()))?;
    println!("{}: {}", p.name, p.description);
    print!("{}", describe_plan(&plan));
    println!("nothing solved or written (--dry-run)");
    Ok(())
}

/// The plan's lines: mesh, unknowns, steps, memory and Eq. 42's numbers, with units.
pub fn describe_plan(plan: &RunPlan) -> String {
    let mut out = format!(
        "  mesh: {} triangles, {} nodes ({} solved{}), {} free DOFs\n",
        plan.triangles,
        plan.nodes,
        plan.solved_nodes,
        if plan.solved_nodes < plan.nodes {
            ", the mirror half"
        } else {
            ""
        },
        plan.free_dofs
    );
    out += &format!(
        "  time: {} steps to t = {} s; dense matrices of a step about {:.1} MB\n",
        plan.planned_steps,
        plan.t_end,
        plan.memory_bytes / 1e6
    );
    out += &format!("  body length {} mm", plan.body_length);
    if let Some(d) = plan.dimensionless {
        out += &format!(
            "; Eq. 42: L* = {:.4}, M_n = {:.4e} (1/mm), F_n = {:.4e}",
            d.l_star, d.m_n, d.f_n
        );
    }
    out + "\n"
}

/// Solves a swimmer preset (and, with `error_estimate`, the companion runs of its velocity's
/// error estimate), writes its files into `dir` and prints a summary.
pub(super) fn run_swimmer(
    preset: &SwimmerPreset,
    source: Option<&Path>,
    dir: &Path,
    accuracy: Accuracy,
) -> Result<()> {
    let start = Instant::now();
    // a Gmsh body's file is relative to the preset's directory
    let base = source
        .and_then(Path::parent)
        .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf);
    let spec = preset
        .check_runnable()
        .and_then(|()| preset.to_swimmer_spec_in(&base))
        .with_context(|| match source {
            Some(p) => format!("in preset '{}'", p.display()),
            None => format!("in preset '{}'", preset.name),
        })?;
    let body = spec
        .shell_body()
        .with_context(|| format!("building the swimmer of preset '{}'", preset.name))?;
    let planned = spec.planned_steps();
    let t_end = spec.protocol.duration();
    eprintln!("{}: {}", preset.name, preset.description);
    eprintln!(
        "  {} triangles, {} nodes; {planned} steps to t = {t_end} s",
        body.mesh.triangles.len(),
        body.mesh.nodes.len()
    );
    if let Some(half) = swimmer::mirror_half_of(&spec, &body) {
        eprintln!(
            "  solved as its mirror half about x = 0: {} of the {} nodes (time.mirror_symmetry)",
            half.mesh.nodes.len(),
            body.mesh.nodes.len()
        );
    }
    let solved = match accuracy {
        Accuracy::Target { target, max_levels } => {
            solve_to_target(preset, &spec, target, max_levels)?
        }
        _ => {
            let (run, recorder, phase_one) = solve_level(preset, &spec)?;
            let solve_time_s = start.elapsed().as_secs_f64();
            let velocity =
                swimmer::swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods);
            let error = match (&velocity, accuracy) {
                (Some(v), Accuracy::Estimated) => estimate_error(&spec, v, phase_one.as_ref())?,
                _ => None,
            };
            Solved {
                spec: spec.clone(),
                run,
                recorder,
                velocity,
                error,
                target: None,
                solve_time_s,
            }
        }
    };
    let Solved {
        spec,
        run,
        recorder,
        velocity,
        error,
        target,
        solve_time_s,
    } = solved;
    // a refined mesh is the last level's
    let body = match target {
        Some(_) => spec
            .shell_body()
            .with_context(|| format!("building the swimmer of preset '{}'", preset.name))?,
        None => body,
    };

    let post = Instant::now();
    let (frames, flow) = post_process(preset, &spec, &body, &recorder)?;
    let post_processing_s = post.elapsed().as_secs_f64();
    let mut resolved = preset.clone();
    if let Some(f) = &flow {
        resolved.output.flow_half_width = Some(f.half_width);
    }
    let mut summary = summarize(&resolved, &spec, &run, velocity.as_ref(), &recorder, flow);
    summary.velocity_error_estimate_mm_per_s = error.as_ref().map(|e| e.total_mm_per_s);
    summary.velocity_error = error;
    summary.target_error = target;
    summary.solve_time_s = solve_time_s;
    summary.timings.post_processing_s = post_processing_s;
    summary.wall_time_s = start.elapsed().as_secs_f64();
    let output = RunOutput {
        preset: &resolved,
        run: &run,
        velocity: velocity.as_ref(),
        body: &body,
        snapshots: &recorder.snapshots,
        frames: &frames,
        summary: &summary,
    };
    let files = write_run(dir, &output).context("writing the results")?;
    print_summary(&summary, velocity.as_ref());
    println!("output: {}", files.dir.display());
    Ok(())
}

/// A finished swimmer solve: the run whose files are written (the last level's with
/// `--target-error`), what recorded it, its V and V's estimate.
struct Solved {
    spec: SwimmerSpec,
    run: SwimmerRun,
    recorder: Recorder,
    velocity: Option<SwimVelocity>,
    error: Option<VelocityError>,
    target: Option<TargetOutcome>,
    /// The main run's wall time (s); with `--target-error` every level's with its
    /// companions.
    solve_time_s: f64,
}

/// Runs `spec` with its progress line, recording the shapes the output files need; phase I
/// (the phases before the first periodic one) is kept as a checkpoint, where the error
/// estimate's time companions start.
fn solve_level(
    preset: &SwimmerPreset,
    spec: &SwimmerSpec,
) -> Result<(SwimmerRun, Recorder, Option<Checkpoint>)> {
    let out = &preset.output;
    let period = spec.protocol.first_swing().map(|s| s.period);
    let t_end = spec.protocol.duration();
    let mut recorder = Recorder::new(out.snapshots, out.vtk_frames, t_end, period);
    let mut progress = Progress::new(std::io::stderr().is_terminal(), spec);
    let cancel = AtomicBool::new(false);
    let mut report = |r: &TimeStepReport, m: &ShellModel| {
        recorder.record(r, m);
        progress.report(r);
    };
    let result = match spec.prefix_spec() {
        Some(prefix) => {
            swimmer::run_prefix(spec, prefix.protocol.phases.len(), &mut report, &cancel).and_then(
                |c| {
                    let run = swimmer::run_from(spec, &c, &mut report, &cancel)?;
                    Ok((run, Some(c)))
                },
            )
        }
        None => swimmer::run(spec, &mut report, &cancel).map(|run| (run, None)),
    };
    progress.finish();
    let (run, checkpoint) = result.with_context(|| format!("solving preset '{}'", preset.name))?;
    Ok((run, recorder, checkpoint))
}

/// `--target-error`: the levels of [`target_error::refine_to_target`], each announced with
/// its resolution and then its V and estimate; the outcome said at the end, met or not.
fn solve_to_target(
    preset: &SwimmerPreset,
    spec: &SwimmerSpec,
    target: f64,
    max_levels: usize,
) -> Result<Solved> {
    eprintln!(
        "target error {}% of |V|: at most {max_levels} levels, each refining the largest term \
         of the error estimate",
        100.0 * target
    );
    let start = Instant::now();
    let mut recorder = None;
    let mut companions = CompanionProgress::default();
    let refined = target_error::refine_to_target(
        spec,
        target,
        max_levels,
        &mut |level, s| {
            eprintln!("level {level}: {}", target_error::describe_spec(s));
            let (run, rec, phase_one) = solve_level(preset, s)
                .map_err(|e| crate::solver::coupled::TransientError::Setup(format!("{e:#}")))?;
            recorder = Some(rec);
            Ok((run, phase_one))
        },
        &mut |which, r, _| companions.report(which, r, spec),
        &AtomicBool::new(false),
    );
    companions.finish();
    let refined = refined.context("refining to the target error")?;
    for (k, l) in refined.outcome.levels.iter().enumerate() {
        let estimate = match (l.error_estimate_mm_per_s, l.relative_error) {
            (Some(e), Some(r)) => format!(" ± {} mm/s ({:.2}%)", error_text(e), 100.0 * r),
            _ => " (no estimate)".into(),
        };
        let next = l.refined_next.map_or(String::new(), |h| {
            format!("; then doubled {}", h.describe())
        });
        eprintln!(
            "  level {}: {}: V = {:.6}{estimate}, {:.1} s{next}",
            k + 1,
            l.describe(),
            l.velocity_mm_per_s,
            l.wall_time_s
        );
    }
    let last = refined.outcome.levels.last().expect("at least one level");
    if refined.outcome.met {
        eprintln!(
            "target met at level {}: {}",
            refined.outcome.levels.len(),
            last.describe()
        );
    } else {
        let levels = refined.outcome.levels.len();
        let why = if levels < max_levels {
            format!(
                "no further refinement fits the presets' bounds ({MAX_STEPS_PER_PERIOD} steps \
                 per period, {MAX_SWIMMER_NODES} nodes, {MAX_SWIMMER_STEPS} steps)"
            )
        } else {
            "more levels (--max-levels) refine further, at 2–8× the cost of a level each".into()
        };
        eprintln!(
            "warning: target of {}% not met in {levels} levels (the last's estimate is {}); \
             its results are written; {why}",
            100.0 * target,
            last.relative_error
                .map_or("not available".into(), |r| format!("{:.2}%", 100.0 * r))
        );
    }
    Ok(Solved {
        spec: refined.spec,
        run: refined.run,
        recorder: recorder.expect("a level ran"),
        velocity: Some(refined.velocity),
        error: refined.error,
        target: Some(refined.outcome),
        solve_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The progress lines of an estimate's companion runs: a heading and a progress line for
/// each.
#[derive(Default)]
struct CompanionProgress {
    current: Option<(Companion, Progress)>,
}

impl CompanionProgress {
    fn report(&mut self, which: Companion, r: &TimeStepReport, spec: &SwimmerSpec) {
        if self.current.as_ref().is_none_or(|(c, _)| *c != which) {
            self.finish();
            eprintln!("error estimate: {}", which.describe());
            self.current = Some((which, Progress::new(std::io::stderr().is_terminal(), spec)));
        }
        if let Some((_, p)) = self.current.as_mut() {
            p.report(r);
        }
    }

    fn finish(&mut self) {
        if let Some((_, mut p)) = self.current.take() {
            p.finish();
        }
    }
}

/// The velocity's error estimate by its companion runs ([`velocity_error`]), each with its
/// progress line; `None` when the run has too few steps per period to halve.
fn estimate_error(
    spec: &SwimmerSpec,
    velocity: &SwimVelocity,
    phase_one: Option<&Checkpoint>,
) -> Result<Option<VelocityError>> {
    let mut companions = CompanionProgress::default();
    let estimate = velocity_error::estimate_with(
        spec,
        velocity,
        &mut velocity_error::KnownVelocities::default(),
        phase_one.map(|c| (spec, c)),
        &mut |which, r, _| companions.report(which, r, spec),
        &AtomicBool::new(false),
    );
    companions.finish();
    estimate.context("the velocity's error estimate")
}

/// The VTK frames and the flow slice at the final step, computed beside the solver
/// ([`crate::scene::swimmer_post`]: one dense BEM solve per frame, and one for the slice
/// unless the last frame is the final step).
fn post_process(
    preset: &SwimmerPreset,
    spec: &SwimmerSpec,
    body: &ShellBody,
    recorder: &Recorder,
) -> Result<(Vec<Frame>, Option<FlowSlice>)> {
    let fluid = spec.fluid();
    let context =
        |step: usize, time: f64| format!("the fluid tractions of step {step} (t = {time} s)");
    if !recorder.frames.is_empty() {
        eprintln!(
            "tractions of {} VTK frames (one BEM solve each)",
            recorder.frames.len()
        );
    }
    let frames = recorder
        .frames
        .iter()
        .map(|s| Frame::solve(s, body, &fluid).with_context(|| context(s.step, s.time)))
        .collect::<Result<Vec<_>>>()?;
    let out = &preset.output;
    let triangles = &body.mesh.triangles;
    let flow = match (&recorder.last, out.flow_slice) {
        (Some(last), true) => {
            let n = out.flow_points;
            eprintln!("flow slice: v_z on {n} x {n} points of the plane x = 0 at the final step");
            let t = match frames.last().filter(|f| f.step == last.step) {
                Some(f) => f.tractions.clone(),
                None => step_tractions(last, triangles, &fluid)
                    .with_context(|| context(last.step, last.time))?,
            };
            Some(flow_slice(
                last,
                triangles,
                &t,
                &fluid,
                n,
                out.flow_half_width,
            ))
        }
        _ => None,
    };
    Ok((frames, flow))
}

/// The summary of a finished run (wall times filled in by the caller).
fn summarize(
    preset: &SwimmerPreset,
    spec: &SwimmerSpec,
    run: &SwimmerRun,
    velocity: Option<&SwimVelocity>,
    recorder: &Recorder,
    flow_slice: Option<FlowSlice>,
) -> SwimmerSummary {
    let totals = run.totals();
    let (max_net, max_ratio) = run.max_net_fluid_force();
    let period = spec.oscillation().map(|(_, t, _)| t);
    let d = spec.dimensionless();
    let last = run.steps.last();
    SwimmerSummary {
        preset: preset.name.clone(),
        description: preset.description.clone(),
        scene: Scene::Swimmer,
        velocity_mm_per_s: velocity.map(|v| v.mm_per_s),
        velocity_error_estimate_mm_per_s: None,
        velocity_error: None,
        target_error: None,
        body_lengths_per_period: velocity
            .and_then(|v| spec.body_lengths_per_period(v.mm_per_s, run.body_length)),
        body_length_mm: run.body_length,
        period_s: period,
        l_star: d.map(|d| d.l_star),
        m_n: d.map(|d| d.m_n),
        f_n: d.map(|d| d.f_n),
        periodic_points: velocity.map(|v| v.points.clone()).unwrap_or_default(),
        steps: run.steps.len(),
        newton_iterations: totals.newton_iterations,
        step_cuts: totals.step_cuts,
        wall_time_s: 0.0,
        solve_time_s: totals.wall_time_s,
        timings: Timings {
            h_assembly_s: totals.h_assembly_s,
            h_factor_s: totals.h_factor_s,
            fluid_stiffness_s: totals.fluid_stiffness_s,
            structure_assembly_s: totals.structure_assembly_s,
            newton_solve_s: totals.newton_solve_s,
            post_processing_s: 0.0,
            self_intersection_check_s: run.self_intersection_check_s,
        },
        max_net_fluid_force_n: max_net,
        max_net_fluid_force_ratio: max_ratio,
        elements: run.elements,
        nodes: run.nodes,
        dofs: run.dofs,
        mirror_half: run.mirror_half,
        final_time_s: last.map_or(0.0, |s| s.time),
        final_tracked_mm: last.map_or([0.0; 3], |s| s.tracked),
        snapshot_times_s: recorder.snapshots.iter().map(|s| s.time).collect(),
        vtk_frames: recorder.frames.len(),
        flow_slice,
        self_intersection: run.self_intersection.clone(),
    }
}

fn print_summary(s: &SwimmerSummary, velocity: Option<&SwimVelocity>) {
    let error = s
        .velocity_error_estimate_mm_per_s
        .map_or_else(String::new, |e| format!(" ± {}", error_text(e)));
    match (s.velocity_mm_per_s, s.body_lengths_per_period) {
        (Some(v), Some(bl)) => println!(
            "{}: V = {v:.6}{error} mm/s = {bl:.6} body lengths per period ({} periodic points)",
            s.preset,
            velocity.map_or(0, |v| v.points.len())
        ),
        _ => println!(
            "{}: no swimming velocity (fewer than two periodic points after the skipped periods)",
            s.preset
        ),
    }
    println!(
        "  {} steps, {} Newton iterations, {} step cuts; wall time {:.2} s (solve {:.2} s)",
        s.steps, s.newton_iterations, s.step_cuts, s.wall_time_s, s.solve_time_s
    );
    println!(
        "  force-free check: max |net fluid force| = {:.3e} N = {:.3e} of the largest nodal fluid force",
        s.max_net_fluid_force_n, s.max_net_fluid_force_ratio
    );
    let [x, y, z] = s.final_tracked_mm;
    println!(
        "  tracked point at t = {:.4} s: ({x:.6}, {y:.6}, {z:.6}) mm",
        s.final_time_s
    );
    if let Some(si) = &s.self_intersection {
        let line = format!("warning: {}", si.warning());
        println!("{line}");
        // the summary may go to a file or pipe: keep the warning where the progress went too
        if !std::io::stdout().is_terminal() {
            eprintln!("{line}");
        }
    }
}

/// The progress line on stderr: step, t (s), z (mm), Newton iterations, elapsed and ETA;
/// rewritten in place on a terminal, otherwise one line per tenth of the protocol's time.
struct Progress {
    line: ProgressLine,
    /// Each phase's (start, end, step) in s, to count the steps still to come.
    phases: Vec<(f64, f64, f64)>,
    start: Instant,
}

impl Progress {
    fn new(tty: bool, spec: &SwimmerSpec) -> Progress {
        let mut t0 = 0.0;
        let phases = spec
            .protocol
            .phases
            .iter()
            .map(|p| {
                let t1 = t0 + p.duration();
                let phase = (t0, t1, spec.phase_dt(p));
                t0 = t1;
                phase
            })
            .collect();
        Progress {
            line: ProgressLine::new(tty),
            phases,
            start: Instant::now(),
        }
    }

    /// Steps still to come after time `t` (s) at the planned step sizes (cuts add more).
    fn remaining_steps(&self, t: f64) -> usize {
        self.phases
            .iter()
            .map(|&(t0, t1, dt)| ((t1 - t.max(t0)).max(0.0) / dt - 1e-9).ceil() as usize)
            .sum()
    }

    fn report(&mut self, r: &TimeStepReport) {
        let done = r.step;
        let left = self.remaining_steps(r.time);
        let elapsed = self.start.elapsed().as_secs_f64();
        // ETA from the mean step time so far
        let eta = elapsed / done.max(1) as f64 * left as f64;
        let t_end = self.phases.last().map_or(0.0, |p| p.1);
        let line = format!(
            "step {done}/{}  t = {:.4}/{t_end} s  z = {:.6} mm  {} Newton iterations  elapsed {elapsed:.1} s  ETA {eta:.1} s",
            done + left,
            r.time,
            r.tracked[2],
            r.iterations
        );
        let decile = (10.0 * r.time / t_end.max(f64::MIN_POSITIVE)) as usize;
        self.line.show(&line, decile, left == 0);
    }

    fn finish(&mut self) {
        self.line.finish();
    }
}
