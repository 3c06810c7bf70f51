//! `magswim convergence PRESET`: the preset over mesh levels × time-step levels, each run's
//! error against the finest, a Richardson extrapolation and any exact solution, written as
//! `convergence.csv`, `.json`, `.md` and `pareto.png` (see [`crate::campaign::convergence`]).

use super::default_output_dir;
use crate::campaign::convergence::{
    check_levels, plan, run_study, swimmer_t_final, Level, Options, SWIMMER_PERIODS,
};
use crate::output::convergence::{markdown, write_convergence};
use crate::preset::Preset;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Instant, SystemTime};

/// Arguments of `magswim convergence`.
#[derive(Debug, Args)]
pub struct ConvergenceArgs {
    /// The preset file (TOML): a swimmer, cantilever or resistance preset.
    pub preset: PathBuf,
    /// Mesh levels, coarse to fine, each doubling the resolution (default: swimmer 3,
    /// cantilever 5, resistance 4; with --quick 2).
    #[arg(long, value_name = "N")]
    pub mesh_levels: Option<usize>,
    /// Time-step (load-step) levels, each halving the step (default 4; with --quick 2; a
    /// resistance scene has 1).
    #[arg(long, value_name = "N")]
    pub dt_levels: Option<usize>,
    /// Override a preset field for every run (repeatable); the levels' keys are set after.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Runs at once (default 1: honest wall times; more runs side by side share the cores
    /// and each one's wall time grows).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub jobs: usize,
    /// Output directory; default `output/convergence-<preset name>/<UTC timestamp>/`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Two levels per axis and (swimmer) two periods past the start-up: a check in seconds.
    #[arg(long)]
    pub quick: bool,
}

/// Runs the study, prints its table and writes its files.
pub fn command_convergence(args: &ConvergenceArgs) -> Result<()> {
    let preset = Preset::load_with_overrides(&args.preset, &args.set)?;
    let quick_or = |quick: usize, full: usize| if args.quick { quick } else { full };
    // the full defaults reach one level past the preset's own settings on each axis
    let (mesh_full, dt_full) = match &preset {
        Preset::Swimmer(_) => (3, 4),
        Preset::Cantilever(_) => (5, 4),
        Preset::Resistance(_) => (4, 1),
        Preset::Shell(p) if p.analysis == crate::scene::shell::Analysis::Linear => (4, 1),
        Preset::Shell(_) => (4, 3),
    };
    let mesh_levels = args.mesh_levels.unwrap_or(quick_or(2, mesh_full));
    let dt_levels = args.dt_levels.unwrap_or(quick_or(2.min(dt_full), dt_full));
    let plan = plan(&preset, mesh_levels, dt_levels)?;
    let skip = match &preset {
        Preset::Swimmer(p) => p.time.skip_periods,
        _ => 0,
    };
    let periods = quick_or(skip + 2, SWIMMER_PERIODS.max(skip + 2));
    let options = Options {
        preset: args.preset.clone(),
        set: args.set.clone(),
        jobs: args.jobs.max(1),
        periods,
    };
    let dir = args.out.clone().unwrap_or_else(|| {
        default_output_dir(&format!("convergence-{}", preset.name()), SystemTime::now())
    });
    check_levels(&plan, &options)?;
    announce(&preset, &plan, &options);
    let total = plan.mesh.len() * plan.time.len();
    let done = AtomicUsize::new(0);
    let start = Instant::now();
    let on_run = |_: usize, _: usize, mesh: &Level, time: &Level, wall: f64| {
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        eprintln!(
            "  [{k}/{total}] mesh {}, time {}: {wall:.2} s (elapsed {:.1} s)",
            mesh.label,
            time.label,
            start.elapsed().as_secs_f64()
        );
    };
    let study = run_study(&plan, &options, &on_run)?;
    eprintln!("{total} runs in {:.1} s", start.elapsed().as_secs_f64());
    println!("{}", markdown(&study));
    let written = write_convergence(&dir, &study).context("writing the convergence files")?;
    eprintln!("output: {}", dir.display());
    for p in written {
        eprintln!("  {}", p.display());
    }
    Ok(())
}

/// Prints what is about to run.
fn announce(preset: &Preset, plan: &crate::campaign::convergence::Plan, options: &Options) {
    eprintln!(
        "{}: convergence of {} over {} mesh levels ({}) × {} time levels ({}), {} at once",
        preset.name(),
        plan.quantity,
        plan.mesh.len(),
        plan.mesh_key,
        plan.time.len(),
        plan.time_key,
        options.jobs
    );
    if let Some(t) = swimmer_t_final(preset, options.periods) {
        eprintln!(
            "  protocol cut to {} periods of its first periodic phase: t_final = {t} s",
            options.periods
        );
    }
}
