//! `magswim sweep` and `magswim sweep-merge`: parameter sweeps of a swimmer preset, points
//! in parallel, each point's result written as it finishes (so an interrupted sweep resumes),
//! optionally one shard of the points (for job arrays), and the merge of shards.

use super::default_output_dir;
use crate::campaign::param_sweep::{
    run_defs, Axis, Grid, GridError, PointDef, PointRecord, SweepOptions,
};
use crate::campaign::runner::Jobs;
use crate::output::param_sweep::{
    read_manifest, read_points, write_manifest, write_point, write_tables, Manifest,
};
use crate::output::timestamp::utc_timestamp;
use crate::preset::swimmer::SwimmerPreset;
use crate::preset::{apply_overrides, in_file, read_table, Preset, PresetError};
use anyhow::{bail, Context, Result};
use clap::{ArgAction, ArgMatches, Args};
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use std::time::{Instant, SystemTime};

/// Arguments of `magswim sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The swimmer preset (TOML).
    pub preset: PathBuf,
    /// A preset field to sweep (dotted key, as --set takes it), followed by its --values or
    /// --range; repeat for a grid (the product of the axes).
    #[arg(long, value_name = "KEY", required = true)]
    pub param: Vec<String>,
    /// The values of the --param before it, comma-separated, e.g. --values 0.02,0.0375,0.05.
    #[arg(long, value_name = "A,B,C")]
    pub values: Vec<String>,
    /// The values of the --param before it as FROM:TO:N (N values, both ends included).
    #[arg(long, value_name = "FROM:TO:N")]
    pub range: Vec<String>,
    /// Log-spaced values for the --range before it (both ends > 0).
    #[arg(long, action = ArgAction::Count)]
    pub log: u8,
    /// Override a preset field for every point (repeatable), e.g. --set protocol.t_final=2.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Give every periodic phase (oscillation, rotation) N periods of its period (so a sweep of protocol.period
    /// runs as many periods at every point); default the preset's durations.
    #[arg(long, value_name = "N")]
    pub periods: Option<usize>,
    /// Run every point from scratch; by default points that share phase I (everything
    /// before the first periodic phase) start from one run of it.
    #[arg(long)]
    pub from_scratch: bool,
    /// Stop each point once its swimming velocity has settled: changed by at most TOL·|V|
    /// (relative, in (0, 1)) at each of two successive periodic points; default: run every
    /// point to its end.
    #[arg(long, value_name = "TOL")]
    pub converge: Option<f64>,
    /// Skip the velocity error estimate (its four companion runs per point, about 2.8× the
    /// cost in all); the velocity_error_mm_s column is then empty.
    #[arg(long)]
    pub no_error_estimate: bool,
    /// Points run at once (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only the K-th of N disjoint slices of the points (index mod N = K − 1), e.g. for
    /// a SLURM job array; merge the slices with `magswim sweep-merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output directory; default `output/<preset name>/sweep-<UTC timestamp>/`. Give the
    /// directory of an interrupted sweep to resume it.
    #[arg(
        long,
        value_name = "DIR",
        help = "Output directory [default: output/<preset name>/sweep-<UTC timestamp>/]; an \
                interrupted sweep's directory resumes it"
    )]
    pub out: Option<PathBuf>,
}

/// Arguments of `magswim sweep-merge`.
#[derive(Debug, Args)]
pub struct SweepMergeArgs {
    /// The sweep directories to merge (the shards of one sweep).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory; default `output/<preset name>/sweep-merged-<UTC timestamp>/`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// A --param being read: its key, and its --values, or --range (FROM, TO, N) and --log.
struct Pending {
    key: String,
    values: Option<Axis>,
    range: Option<(f64, f64, usize)>,
    log: bool,
}

/// How a value list was given on the command line.
enum Spec {
    Param(String),
    Values(String),
    Range(String),
    Log,
}

/// Pairs each --param with the --values or --range (and --log) that follow it, in command
/// line order.
fn axes(args: &SweepArgs, matches: Option<&ArgMatches>) -> Result<Vec<Axis>, GridError> {
    let mut specs: Vec<(usize, Spec)> = Vec::new();
    let positions = |id: &str| -> Vec<usize> {
        // a flag's default counts as present without a position on the line
        matches
            .filter(|m| m.value_source(id) == Some(clap::parser::ValueSource::CommandLine))
            .and_then(|m| m.indices_of(id))
            .map(|i| i.collect())
            .unwrap_or_default()
    };
    let (p, v, r, l) = (
        positions("param"),
        positions("values"),
        positions("range"),
        positions("log"),
    );
    let or_order = |pos: Vec<usize>, n: usize, base: usize| {
        if pos.len() == n {
            pos
        } else {
            (0..n).map(|i| base + 2 * i + 1).collect()
        }
    };
    for (i, key) in or_order(p, args.param.len(), 0)
        .into_iter()
        .zip(&args.param)
    {
        specs.push((i, Spec::Param(key.clone())));
    }
    for (i, s) in or_order(v, args.values.len(), 1)
        .into_iter()
        .zip(&args.values)
    {
        specs.push((i, Spec::Values(s.clone())));
    }
    for (i, s) in or_order(r, args.range.len(), 1)
        .into_iter()
        .zip(&args.range)
    {
        specs.push((i, Spec::Range(s.clone())));
    }
    for i in l {
        specs.push((i, Spec::Log));
    }
    specs.sort_by_key(|(i, _)| *i);
    let err = |arg: &str, allowed: &str, got: String| GridError {
        arg: arg.into(),
        allowed: allowed.into(),
        got,
    };
    let mut out: Vec<Pending> = Vec::new();
    for (_, spec) in specs {
        match spec {
            Spec::Param(key) => out.push(Pending {
                key,
                values: None,
                range: None,
                log: false,
            }),
            Spec::Values(text) => {
                let Some(last) = out
                    .last_mut()
                    .filter(|a| a.values.is_none() && a.range.is_none())
                else {
                    return Err(err("--values", "after its --param", format!("'{text}'")));
                };
                let values = text
                    .split(',')
                    .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<Vec<f64>>>()
                    .ok_or_else(|| {
                        err(
                            &format!("--values of {}", last.key),
                            "comma-separated finite numbers",
                            format!("'{text}'"),
                        )
                    })?;
                last.values = Some(Axis {
                    key: last.key.clone(),
                    values,
                    log: false,
                });
            }
            Spec::Range(text) => {
                let Some(last) = out
                    .last_mut()
                    .filter(|a| a.values.is_none() && a.range.is_none())
                else {
                    return Err(err("--range", "after its --param", format!("'{text}'")));
                };
                last.range = Some(parse_range(&last.key, &text)?);
            }
            Spec::Log => match out.last_mut() {
                Some(last) if last.values.is_none() => last.log = true,
                _ => {
                    return Err(err(
                        "--log",
                        "after a --param swept by --range",
                        "--values".into(),
                    ))
                }
            },
        }
    }
    out.into_iter()
        .map(|p| match (p.values, p.range) {
            (Some(a), _) => Ok(a),
            (None, Some((from, to, n))) => Axis::range(&p.key, from, to, n, p.log),
            (None, None) => Err(err(
                &format!("--param {}", p.key),
                "followed by --values or --range",
                "neither".into(),
            )),
        })
        .collect()
}

fn parse_range(key: &str, text: &str) -> Result<(f64, f64, usize), GridError> {
    let parts: Vec<&str> = text.split(':').collect();
    let bad = || GridError {
        arg: format!("--range of {key}"),
        allowed: "FROM:TO:N with numbers FROM, TO and a count N ≥ 1".into(),
        got: format!("'{text}'"),
    };
    let [from, to, n] = parts[..] else {
        return Err(bad());
    };
    match (from.trim().parse(), to.trim().parse(), n.trim().parse()) {
        (Ok(a), Ok(b), Ok(n)) => Ok((a, b, n)),
        _ => Err(bad()),
    }
}

/// A swimmer preset file as a campaign starts from it: its text, its table with the `--set`
/// overrides, and the preset they make.
pub(super) struct SwimmerBase {
    pub text: String,
    pub table: toml::Table,
    pub preset: SwimmerPreset,
}

/// Reads `path` and applies `set`; refuses a preset that is not a swimmer's, naming the
/// `magswim` subcommand.
pub(super) fn swimmer_base(path: &Path, set: &[String], command: &str) -> Result<SwimmerBase> {
    let text = std::fs::read_to_string(path).map_err(|source| PresetError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut table = read_table(path)?;
    apply_overrides(&mut table, set)?;
    match Preset::from_table(table.clone()).map_err(|e| in_file(path, e))? {
        Preset::Swimmer(preset) => Ok(SwimmerBase {
            text,
            table,
            preset: *preset,
        }),
        other => Err(PresetError::Schema(format!(
            "'{}' is a {} preset; `magswim {command}` runs swimmer presets",
            path.display(),
            other.scene().as_str()
        ))
        .into()),
    }
}

/// `K/N` with 1 ≤ K ≤ N.
pub(super) fn parse_shard(text: &str) -> Result<(usize, usize), GridError> {
    let bad = || GridError {
        arg: "--shard".into(),
        allowed: "K/N with 1 ≤ K ≤ N".into(),
        got: format!("'{text}'"),
    };
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    match (k.trim().parse::<usize>(), n.trim().parse::<usize>()) {
        (Ok(k), Ok(n)) if 1 <= k && k <= n => Ok((k, n)),
        _ => Err(bad()),
    }
}

/// Runs `magswim sweep`.
pub fn command_sweep(args: &SweepArgs, matches: Option<&ArgMatches>) -> Result<()> {
    let grid = Grid {
        axes: axes(args, matches)?,
    };
    grid.validate()?;
    if let Some(tol) = args.converge {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(GridError {
                arg: "--converge".into(),
                allowed: "a relative tolerance in (0, 1), e.g. 1e-3".into(),
                got: tol.to_string(),
            }
            .into());
        }
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let SwimmerBase {
        text: preset_text,
        table: base,
        preset: swimmer,
    } = swimmer_base(&args.preset, &args.set, "sweep")?;
    let name = swimmer.name.clone();
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => default_output_dir(&name, SystemTime::now())
            .with_file_name(format!("sweep-{}", utc_timestamp(SystemTime::now()))),
    };
    let manifest = Manifest {
        preset: args.preset.display().to_string(),
        preset_text,
        set: args.set.clone(),
        grid: grid.clone(),
        periods: args.periods,
        converge: args.converge,
    };
    match read_manifest(&dir)? {
        Some(m) if m != manifest => {
            return Err(PresetError::Schema(format!(
                "'{}' holds another sweep (its sweep.json has a different preset, --set or \
                 parameters); give another --out to start this one",
                dir.display()
            ))
            .into())
        }
        _ => write_manifest(&dir, &manifest)?,
    }
    let wanted = match shard {
        Some((k, n)) => grid.shard(k, n),
        None => (0..grid.len()).collect(),
    };
    let done: Vec<usize> = read_points(&dir)?.iter().map(|p| p.index).collect();
    let todo: Vec<usize> = wanted
        .iter()
        .copied()
        .filter(|i| !done.contains(i))
        .collect();
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let shard_text = shard.map_or_else(String::new, |(k, n)| format!(", shard {k}/{n}"));
    eprintln!(
        "{name}: sweep of {} points{shard_text}: {} to run ({} already in {}), {jobs} at a time",
        grid.len(),
        todo.len(),
        wanted.len() - todo.len(),
        dir.display()
    );
    let base_dir = args
        .preset
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let opts = SweepOptions {
        periods: args.periods,
        from_scratch: args.from_scratch,
        converge: args.converge,
        error_estimate: !args.no_error_estimate,
        jobs: Jobs::Threads(jobs),
    };
    let start = Instant::now();
    let keys: Vec<String> = grid.axes.iter().map(|a| a.key.clone()).collect();
    let defs: Vec<PointDef> = todo.iter().map(|&i| grid.def(i)).collect();
    run_todo(&dir, &base, &base_dir, &keys, &defs, &opts)?;
    eprintln!(
        "sweep: {} points in {:.1} s",
        todo.len(),
        start.elapsed().as_secs_f64()
    );
    let all = read_points(&dir)?;
    let (csv, png) = write_tables(&dir, &name, &grid, &all).context("writing the sweep tables")?;
    report(&all, &wanted);
    println!(
        "output: {} ({}, {})",
        dir.display(),
        csv.display(),
        png.display()
    );
    Ok(())
}

/// Runs the points `todo` (`opts.jobs` at a time), writing each point's file into `dir` as it
/// finishes, with a progress line (points done, failed, ETA; each point's values named by
/// `keys`) on stderr.
pub(super) fn run_todo(
    dir: &Path,
    base: &toml::Table,
    base_dir: &Path,
    keys: &[String],
    todo: &[PointDef],
    opts: &SweepOptions,
) -> Result<()> {
    if todo.is_empty() {
        return Ok(());
    }
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let tty = std::io::stderr().is_terminal();
    let state = Mutex::new((0usize, 0usize, None::<anyhow::Error>));
    let on_point = |p: &PointRecord| {
        let written = write_point(dir, p);
        let Ok(mut s) = state.lock() else {
            return;
        };
        if let Err(e) = written {
            // a point that cannot be recorded would be lost: stop the sweep
            s.2 = Some(anyhow::Error::new(e).context("recording a sweep point"));
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            return;
        }
        s.0 += 1;
        if !p.is_ok() {
            s.1 += 1;
        }
        let eta = start.elapsed().as_secs_f64() / s.0 as f64 * (todo.len() - s.0) as f64;
        let values: Vec<String> = keys
            .iter()
            .zip(&p.values)
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let mut result = match (p.velocity, p.stopped_at_s) {
            (Some(v), Some(t)) => format!("V = {v:.4} mm/s (settled, stopped at t = {t:.4} s)"),
            (Some(v), None) => format!("V = {v:.4} mm/s"),
            (None, _) => format!("failed: {}", p.status),
        };
        if let Some(t) = p.self_intersection_from_s {
            result += &format!(" ⚠ passes through itself from t = {t:.4} s");
        }
        let line = format!(
            "[{}/{}{}] ETA {:.0} s · {}: {result} ({:.1} s)",
            s.0,
            todo.len(),
            if s.1 > 0 {
                format!(", {} failed", s.1)
            } else {
                String::new()
            },
            eta,
            values.join(" "),
            p.wall_time_s
        );
        let mut err = std::io::stderr().lock();
        if tty {
            let _ = write!(err, "\r{line}\x1b[K");
        } else {
            let _ = writeln!(err, "{line}");
        }
    };
    run_defs(base, base_dir, todo, opts, &on_point, &cancel)?;
    if tty {
        eprintln!();
    }
    let (_, _, error) = state.into_inner().unwrap_or_else(|e| e.into_inner());
    match error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Prints how many of the wanted points are done and how many failed.
fn report(all: &[PointRecord], wanted: &[usize]) {
    let mine: Vec<&PointRecord> = all.iter().filter(|p| wanted.contains(&p.index)).collect();
    let failed: Vec<&&PointRecord> = mine.iter().filter(|p| p.status != "ok").collect();
    println!(
        "{} of {} points done, {} failed",
        mine.len(),
        wanted.len(),
        failed.len()
    );
    for p in failed {
        println!("  point {}: {}", p.index, p.status);
    }
    for p in mine.iter().filter(|p| p.self_intersection_from_s.is_some()) {
        println!(
            "  warning: point {}: parts of the swimmer pass through each other from t = {:.4} s \
             (no contact model: its V is not physical)",
            p.index,
            p.self_intersection_from_s.unwrap_or_default()
        );
    }
}

/// Runs `magswim sweep-merge`: the shards' manifests must agree; their points are joined.
pub fn command_sweep_merge(args: &SweepMergeArgs) -> Result<()> {
    let mut manifest: Option<Manifest> = None;
    let mut points: BTreeMap<usize, PointRecord> = BTreeMap::new();
    for dir in &args.dirs {
        let Some(m) = read_manifest(dir)? else {
            bail!(PresetError::Schema(format!(
                "'{}' is not a sweep directory (no sweep.json)",
                dir.display()
            )));
        };
        if let Some(first) = &manifest {
            if *first != m {
                bail!(PresetError::Schema(format!(
                    "'{}' is a different sweep from '{}' (their sweep.json differ)",
                    dir.display(),
                    args.dirs[0].display()
                )));
            }
        }
        manifest = Some(m);
        for p in read_points(dir)? {
            points.entry(p.index).or_insert(p);
        }
    }
    let Some(manifest) = manifest else {
        bail!("no sweep directories given");
    };
    let name = manifest
        .preset_text
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
        .unwrap_or_else(|| "sweep".into());
    let out = match &args.out {
        Some(d) => d.clone(),
        None => default_output_dir(&name, SystemTime::now())
            .with_file_name(format!("sweep-merged-{}", utc_timestamp(SystemTime::now()))),
    };
    write_manifest(&out, &manifest)?;
    let all: Vec<PointRecord> = points.into_values().collect();
    for p in &all {
        write_point(&out, p)?;
    }
    let (csv, png) = write_tables(&out, &name, &manifest.grid, &all)?;
    let wanted: Vec<usize> = (0..manifest.grid.len()).collect();
    report(&all, &wanted);
    println!(
        "output: {} ({}, {})",
        out.display(),
        csv.display(),
        png.display()
    );
    Ok(())
}
