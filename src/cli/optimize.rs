//! `magswim optimize`: the swimmer preset fields that maximise an objective, searched by
//! CMA-ES at two accuracy levels ([`crate::campaign::optimize`]); every evaluation written as
//! it finishes, so the same `--out` resumes, and `--shard K/N` runs a slice of a generation
//! for a job array.

use super::default_output_dir;
use super::sweep::{parse_shard, swimmer_base, SwimmerBase};
use crate::campaign::optimize::{
    level_options, search, start_values, FieldBound, Level, Objective, OptimizeError, Outcome,
    Parameter, Problem, ProblemError, Schedule, Stop,
};
use crate::campaign::param_sweep::{run_defs, PointDef, PointRecord};
use crate::campaign::runner::Jobs;
use crate::output::optimize::{
    read_known, read_manifest, summary, write_evaluation, write_manifest, write_outputs, Manifest,
};
use crate::output::timestamp::utc_timestamp;
use crate::preset::{apply_overrides, Preset, PresetError};
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Instant, SystemTime};

/// Arguments of `magswim optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// The swimmer preset (TOML): the start design and the accurate level.
    pub preset: PathBuf,
    /// A preset field to vary and its range, KEY=LO:HI in the field's unit (repeatable), e.g.
    /// --vary geometry.arm_magnetic_length=0.5:3.
    #[arg(long, value_name = "KEY=LO:HI", required = true)]
    pub vary: Vec<String>,
    /// What to maximise: speed (|V|, mm/s), speed-per-field (|V|/b, mm/s per N/(mm·A)),
    /// body-lengths-per-period (|V| T / (B + 2L)) or efficiency (the power to tow the mean
    /// shape at V over the mean power spent on the fluid).
    #[arg(long, value_name = "O", default_value = "speed")]
    pub objective: String,
    /// A bound on any preset field of a candidate, KEY<=X or KEY>=X (repeatable; a candidate
    /// outside it is not run), or on its stroke amplitude, stroke<=X or stroke>=X (mm: half
    /// the extent of the arm tip's path in the y–z plane relative to the middle over the
    /// fitted periods, checked after the run); an infeasible candidate ranks last.
    #[arg(long, value_name = "C")]
    pub constraint: Vec<String>,
    /// Count candidates whose parts pass through each other as feasible (by default they are
    /// not: there is no contact model, so their V is not physical).
    #[arg(long)]
    pub allow_self_intersection: bool,
    /// Screened evaluations in all, the start design's included: the search runs
    /// ⌊(N − 1)/λ⌋ generations. Raise it on the same --out to continue a search.
    #[arg(long, value_name = "N", default_value_t = 50)]
    pub budget: usize,
    /// Candidates per generation λ (default 4 + ⌊3 ln n⌋ for n varied fields).
    #[arg(long, value_name = "N")]
    pub population: Option<usize>,
    /// The initial step size as a fraction of each range, in (0, 1].
    #[arg(long, value_name = "F", default_value_t = 0.3)]
    pub sigma: f64,
    /// Periods fitted at the screening level, after the preset's skipped ones (the screening
    /// run is the preset cut to those periods, no error estimate).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub screen_periods: usize,
    /// The seed of the search: the same seed, preset and arguments give the same search.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Override a preset field for every candidate (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Candidates run at once (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only the K-th of N slices of the first incomplete generation's candidates (member
    /// i with i mod N = K − 1; the accurate re-run by K = 1) and stop: for a job array whose
    /// tasks share --out (docs/manual.md, "Optimising a design").
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output directory; default `output/<preset name>/optimize-<UTC timestamp>/`. Give the
    /// directory of an interrupted search to resume it.
    #[arg(
        long,
        value_name = "DIR",
        help = "Output directory [default: output/<preset name>/optimize-<UTC timestamp>/]; an \
                interrupted search's directory resumes it"
    )]
    pub out: Option<PathBuf>,
}

/// `KEY=LO:HI`.
fn parse_vary(text: &str) -> Result<Parameter, ProblemError> {
    let bad = || ProblemError {
        arg: "--vary".into(),
        allowed: "KEY=LO:HI with a preset key and two numbers".into(),
        got: format!("'{text}'"),
    };
    let (key, range) = text.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    match (lo.trim().parse(), hi.trim().parse()) {
        (Ok(lower), Ok(upper)) => Ok(Parameter {
            key: key.trim().into(),
            lower,
            upper,
        }),
        _ => Err(bad()),
    }
}

/// The search the arguments define.
fn problem(args: &OptimizeArgs) -> Result<Problem, ProblemError> {
    let objective = Objective::parse(&args.objective).ok_or_else(|| ProblemError {
        arg: "--objective".into(),
        allowed: Objective::ALL.map(|o| o.as_str()).join(", "),
        got: format!("'{}'", args.objective),
    })?;
    let problem = Problem {
        parameters: args
            .vary
            .iter()
            .map(|v| parse_vary(v))
            .collect::<Result<_, _>>()?,
        objective,
        constraints: args
            .constraint
            .iter()
            .map(|c| FieldBound::parse(c))
            .collect::<Result<_, _>>()?,
        no_self_intersection: !args.allow_self_intersection,
        seed: args.seed,
        population: args.population,
        sigma: args.sigma,
        screen_periods: args.screen_periods,
    };
    problem.validate()?;
    if !(1..=crate::campaign::optimize::MAX_BUDGET).contains(&args.budget) {
        return Err(ProblemError {
            arg: "--budget".into(),
            allowed: format!("in 1..={}", crate::campaign::optimize::MAX_BUDGET),
            got: args.budget.to_string(),
        });
    }
    Ok(problem)
}

/// Runs `magswim optimize`.
pub fn command_optimize(args: &OptimizeArgs) -> Result<()> {
    let problem = problem(args)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let SwimmerBase {
        text: preset_text,
        table: base,
        preset: swimmer,
    } = swimmer_base(&args.preset, &args.set, "optimize")?;
    let name = swimmer.name.clone();
    let (start, notes) = start_values(&problem, &base);
    for note in notes {
        eprintln!("note: {note}");
    }
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => default_output_dir(&name, SystemTime::now())
            .with_file_name(format!("optimize-{}", utc_timestamp(SystemTime::now()))),
    };
    let manifest = Manifest {
        preset: args.preset.display().to_string(),
        preset_text,
        set: args.set.clone(),
        problem: problem.clone(),
    };
    match read_manifest(&dir)? {
        Some(m) if m != manifest => {
            return Err(PresetError::Schema(format!(
                "'{}' holds another search (its optimize.json has a different preset, --set or \
                 search definition); give another --out to start this one",
                dir.display()
            ))
            .into())
        }
        Some(_) => {}
        None => write_manifest(&dir, &manifest)?,
    }
    let known = read_known(&dir)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let lambda = problem.lambda();
    eprintln!(
        "{name}: maximising {} over {} fields, λ = {lambda}, {} generations (budget {}), seed \
         {}; {} evaluations already in {}, {jobs} at a time",
        problem.objective.as_str(),
        problem.parameters.len(),
        problem.generations(args.budget),
        args.budget,
        problem.seed,
        known.len(),
        dir.display()
    );
    let base_dir = args
        .preset
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let clock = Instant::now();
    let skip = swimmer.time.skip_periods;
    let mut evaluate = |level: Level, defs: &[PointDef]| {
        run_level(&dir, &base, &base_dir, &problem, level, defs, skip, jobs)
    };
    let mut on_generation = |o: &Outcome| {
        report_generation(&problem, o);
        if shard.is_none() {
            // the outputs are current after every generation: an interrupted search has them
            if let Err(e) = write_all(&dir, &name, &problem, args.budget, o, &base, &clock) {
                eprintln!("warning: {e:#}");
            }
        }
    };
    let outcome = search(
        &problem,
        &base,
        &start,
        Schedule {
            budget: args.budget,
            shard,
        },
        &known,
        &mut evaluate,
        &mut on_generation,
    )?;
    if outcome.stop == Stop::ShardDone {
        println!(
            "shard {}: its part of generation {} is done in {:.1} s; run the next round \
             (or the command without --shard for the outputs)",
            args.shard.as_deref().unwrap_or_default(),
            outcome.generations,
            clock.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let written = write_all(&dir, &name, &problem, args.budget, &outcome, &base, &clock)?;
    print_result(&problem, &outcome);
    let files: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    println!("output: {} ({})", dir.display(), files.join(", "));
    Ok(())
}

/// Runs `defs` at `level` through the campaign runner, `jobs` at a time, writing each
/// evaluation's file as it finishes (a failure to write stops the search: it would be lost).
#[allow(clippy::too_many_arguments)]
fn run_level(
    dir: &Path,
    base: &toml::Table,
    base_dir: &Path,
    problem: &Problem,
    level: Level,
    defs: &[PointDef],
    skip: usize,
    jobs: usize,
) -> Result<Vec<PointRecord>, OptimizeError> {
    let opts = level_options(problem, level, skip, Jobs::Threads(jobs));
    let cancel = AtomicBool::new(false);
    let failure = Mutex::new(None::<String>);
    let done = Mutex::new(0usize);
    let on_point = |p: &PointRecord| {
        if let Err(e) = write_evaluation(dir, level, p) {
            *failure.lock().unwrap_or_else(|e| e.into_inner()) = Some(format!(
                "recording {} evaluation {}: {e}",
                level.as_str(),
                p.index
            ));
            cancel.store(true, Ordering::Relaxed);
            return;
        }
        let mut n = done.lock().unwrap_or_else(|e| e.into_inner());
        *n += 1;
        let values: Vec<String> = problem
            .parameters
            .iter()
            .zip(&p.values)
            .map(|(q, v)| format!("{}={v:.4}", short_key(&q.key)))
            .collect();
        let result = match (p.velocity, p.velocity_error) {
            (Some(v), Some(e)) => format!("V = {v:.4} ± {e:.4} mm/s"),
            (Some(v), None) => format!("V = {v:.4} mm/s"),
            (None, _) => format!("failed: {}", p.status),
        };
        let _ = writeln!(
            std::io::stderr().lock(),
            "  {} {}/{} · {}: {result} ({:.1} s)",
            level.as_str(),
            *n,
            defs.len(),
            values.join(" "),
            p.wall_time_s
        );
    };
    let records = run_defs(base, base_dir, defs, &opts, &on_point, &cancel)
        .map_err(|e| OptimizeError::Run(e.to_string()))?;
    match failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(message) => Err(OptimizeError::Run(message)),
        None => Ok(records),
    }
}

/// The key's last segment (progress lines name fields briefly).
fn short_key(key: &str) -> &str {
    key.rsplit('.').next().unwrap_or(key)
}

/// One line per generation: the incumbent and the search's mean.
fn report_generation(problem: &Problem, o: &Outcome) {
    let best = o.best.map(|i| &o.evaluations[i]);
    let best_text = best.map_or_else(
        || "none yet".to_string(),
        |e| {
            format!(
                "{:.5} ± {:.5} {}",
                e.objective.unwrap_or(f64::NAN),
                e.objective_error.unwrap_or(f64::NAN),
                problem.objective.unit()
            )
        },
    );
    let mean: Vec<String> = problem
        .parameters
        .iter()
        .zip(o.mean.iter().zip(&o.spread))
        .map(|(p, (m, s))| format!("{}={m:.4}±{s:.3}", short_key(&p.key)))
        .collect();
    eprintln!(
        "generation {}: best {best_text}; search at {}",
        o.generations,
        mean.join(" ")
    );
}

/// The runnable preset of the incumbent: the base with its values set, named
/// `<name>-best`, its description saying where it came from.
fn best_preset(problem: &Problem, base: &toml::Table, o: &Outcome) -> Result<Option<String>> {
    let Some(best) = o.best.map(|i| &o.evaluations[i]) else {
        return Ok(None);
    };
    let def = problem.def(0, &best.record.values);
    let mut table = base.clone();
    apply_overrides(&mut table, &def.overrides)?;
    let name = table
        .get("name")
        .and_then(|n| n.as_str())
        .unwrap_or("swimmer")
        .to_string();
    let values: Vec<String> = def.overrides.clone();
    let description = format!(
        "best {} found by magswim optimize (seed {}): {}, {} = {:.6} ± {:.6} {}",
        problem.objective.as_str(),
        problem.seed,
        values.join(", "),
        problem.objective.as_str(),
        best.objective.unwrap_or(f64::NAN),
        best.objective_error.unwrap_or(f64::NAN),
        problem.objective.unit()
    );
    table.insert("name".into(), toml::Value::String(format!("{name}-best")));
    table.insert("description".into(), toml::Value::String(description));
    Preset::from_table(table.clone()).context("the best design's preset")?;
    let body = toml::to_string(&table).context("writing the best design's preset")?;
    Ok(Some(format!(
        "# The best design of `magswim optimize` (units mm, N, s): run it with\n# `magswim run \
         best.toml`.\n{body}"
    )))
}

fn write_all(
    dir: &Path,
    name: &str,
    problem: &Problem,
    budget: usize,
    o: &Outcome,
    base: &toml::Table,
    clock: &Instant,
) -> Result<Vec<PathBuf>> {
    let s = summary(name, problem, budget, o, clock.elapsed().as_secs_f64());
    let best = best_preset(problem, base, o)?;
    Ok(write_outputs(dir, name, problem, o, &s, best.as_deref())?)
}

/// The start and the best design with their errors, and the counts.
fn print_result(problem: &Problem, o: &Outcome) {
    let unit = problem.objective.unit();
    let show = |label: &str, i: Option<usize>| {
        let Some(e) = i.map(|i| &o.evaluations[i]) else {
            println!("{label}: none (its accurate run failed)");
            return;
        };
        let values: Vec<String> = problem
            .parameters
            .iter()
            .zip(&e.record.values)
            .map(|(p, v)| format!("{} = {v:.5}", p.key))
            .collect();
        println!(
            "{label}: {} = {:.5} ± {:.5} {unit} (V = {:.5} mm/s) at {}",
            problem.objective.as_str(),
            e.objective.unwrap_or(f64::NAN),
            e.objective_error.unwrap_or(f64::NAN),
            e.record.velocity.unwrap_or(f64::NAN),
            values.join(", ")
        );
    };
    show("start", o.start);
    show("best ", o.best);
    let screened = o
        .evaluations
        .iter()
        .filter(|e| e.level == Level::Screen)
        .count();
    let stop = match o.stop {
        Stop::Budget => "the budget spent",
        Stop::Converged => "the search converged",
        Stop::ShardDone => "a shard's part done",
    };
    println!(
        "{} generations ({stop}): {screened} screened, {} accurate evaluations",
        o.generations,
        o.evaluations.len() - screened
    );
}
