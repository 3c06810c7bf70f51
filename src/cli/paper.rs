//! The paper's studies on the command line: `magswim study z-traces` (Fig. 7) and
//! `magswim study step-out|field|magnetic-length|arm-spacing` (Figs. 8–11,
//! [`crate::campaign::paper`]). The swept studies run their points like `magswim sweep`
//! (in parallel, phase I shared, each point written as it finishes, so `--out` of an
//! interrupted study resumes it).

use super::study::StudyArgs;
use super::sweep::run_todo;
use crate::campaign::paper::{PaperStudy, StudySize};
use crate::campaign::param_sweep::{PointDef, SweepOptions};
use crate::campaign::runner::Jobs;
use crate::output::paper::{
    read_manifest, write_manifest, write_study, write_z_traces, StudyManifest,
};
use crate::output::param_sweep::read_points;
use crate::preset::swimmer::SwimmerPreset;
use crate::preset::PresetError;
use crate::scene::swimmer::{self, swimming_velocity, SwimmerRun, SwimmerSpec};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The base of every study: protocol A with Table 1's values, as shipped.
const PAPER_A: &str = include_str!("../../presets/paper-protocol-a.toml");
/// Protocol B, for Fig. 7.
const PAPER_B: &str = include_str!("../../presets/paper-protocol-b.toml");

fn jobs(asked: Option<usize>) -> usize {
    asked
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// Runs a swept study into `dir` (resuming the points already there) and writes its files.
pub fn swept(study: PaperStudy, args: &StudyArgs, dir: &Path) -> Result<Vec<PathBuf>> {
    let size = if args.quick {
        StudySize::Quick
    } else {
        StudySize::Full
    };
    let plan = study.plan(size);
    let manifest = StudyManifest {
        study: plan.name.into(),
        preset_text: PAPER_A.into(),
        periods: plan.periods,
        points: plan.points.clone(),
    };
    match read_manifest(dir)? {
        Some(m) if m != manifest => {
            return Err(PresetError::Schema(format!(
                "'{}' holds another study run (its study.json differs: another study, \
                 --quick, or another version of the preset); give another --out",
                dir.display()
            ))
            .into())
        }
        _ => write_manifest(dir, &manifest)?,
    }
    let done: Vec<usize> = read_points(dir)?.iter().map(|p| p.index).collect();
    let todo: Vec<PointDef> = plan
        .points
        .iter()
        .filter(|p| !done.contains(&p.index))
        .cloned()
        .collect();
    let jobs = jobs(args.jobs);
    eprintln!(
        "{} ({}): {} points, {} to run ({} already in {}), {} periods each, {jobs} at a time",
        plan.title,
        plan.figure,
        plan.points.len(),
        todo.len(),
        plan.points.len() - todo.len(),
        dir.display(),
        plan.periods
    );
    let base: toml::Table = PAPER_A.parse().context("the built-in protocol A preset")?;
    let opts = SweepOptions {
        periods: Some(plan.periods),
        from_scratch: false,
        converge: None,
        error_estimate: !args.no_error_estimate,
        jobs: Jobs::Threads(jobs),
    };
    let start = Instant::now();
    run_todo(dir, &base, Path::new("."), &plan.keys, &todo, &opts)?;
    eprintln!(
        "study: {} points in {:.1} s",
        todo.len(),
        start.elapsed().as_secs_f64()
    );
    let records = read_points(dir)?;
    let files = write_study(dir, study, &plan, &records).context("writing the study")?;
    println!(
        "{}",
        crate::output::paper::study_markdown(study, &plan, &records)
    );
    Ok(files)
}

/// The spec of a built-in preset; `quick` cuts it to a coarse mesh, a 0.2 s ramp and six
/// periods.
fn built_in(text: &str, quick: bool) -> Result<SwimmerSpec> {
    let mut table: toml::Table = text.parse().context("a built-in preset")?;
    if quick {
        let overrides: Vec<&str> = crate::campaign::paper::QUICK_MESH
            .into_iter()
            .chain([
                "protocol.t_p1=0.2",
                "time.ramp_dt=0.05",
                "protocol.t_final=0.425",
            ])
            .collect();
        crate::preset::apply_overrides(&mut table, &overrides)?;
    }
    Ok(SwimmerPreset::from_table(table)?.to_swimmer_spec())
}

/// Fig. 7: protocols A and B side by side (two threads when `jobs` allows), then z_A, z_B
/// and their sum.
pub fn z_traces(quick: bool, jobs_asked: Option<usize>, dir: &Path) -> Result<Vec<PathBuf>> {
    let a = built_in(PAPER_A, quick)?;
    let b = built_in(PAPER_B, quick)?;
    let planned = a.planned_steps();
    eprintln!("Fig. 7: protocols A and B, {planned} steps each");
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let run = |spec: &SwimmerSpec, name: &'static str| {
        let mut n = 0usize;
        let r = swimmer::run(
            spec,
            &mut |s, _| {
                n += 1;
                if n.is_multiple_of((planned / 10).max(1)) {
                    eprintln!("  {name}: t = {:.4} s, z = {:.4} mm", s.time, s.tracked[2]);
                }
            },
            &cancel,
        );
        r.with_context(|| format!("protocol {name}"))
    };
    let (ra, rb): (Result<SwimmerRun>, Result<SwimmerRun>) = if jobs(jobs_asked) > 1 {
        rayon::join(|| run(&a, "A"), || run(&b, "B"))
    } else {
        (run(&a, "A"), run(&b, "B"))
    };
    let (ra, rb) = (ra?, rb?);
    let velocity = |r: &SwimmerRun, s: &SwimmerSpec| {
        swimming_velocity(&r.steps, &s.protocol, s.time.skip_periods).map(|v| v.mm_per_s)
    };
    let (va, vb) = (velocity(&ra, &a), velocity(&rb, &b));
    let files = write_z_traces(dir, &ra.steps, &rb.steps, (va, vb))?;
    let worst = crate::output::paper::z_trace_rows(&ra.steps, &rb.steps)
        .iter()
        .map(|r| r[3].abs())
        .fold(0.0, f64::max);
    let z_end = ra.steps.last().map_or(0.0, |s| s.tracked[2]);
    let show = |v: Option<f64>| v.map_or("no fit".into(), |v| format!("{v:.6} mm/s"));
    println!(
        "Fig. 7: V_A = {}, V_B = {}, z_A(end) = {z_end:.6} mm, max |z_A + z_B| = {worst:.3e} mm \
         ({:.1} s)",
        show(va),
        show(vb),
        start.elapsed().as_secs_f64()
    );
    Ok(files)
}
