//! The command-line front end: `magswim run` (cantilever, resistance and swimmer presets),
//! `magswim validate`, `magswim study`, `magswim convergence`, and `magswim tui` (also the command-less default),
//! which opens the explorer ([`crate::tui`]).
//!
//! Exit codes: 0 success; 1 a run, a write or a validation case failed; 2 a bad preset,
//! a bad `--set` override or bad command-line usage.

mod convergence;
mod optimize;
mod paper;
mod shell;
mod study;
mod sweep;
mod swimmer;

use crate::campaign::validate::{self, CaseResult};
use crate::output::cantilever::{summary, write_run, CantileverSummary};
use crate::output::stokes::{self as stokes_output, ResistanceSummary, Timings};
use crate::output::timestamp::utc_timestamp;
use crate::preset::{in_file, CantileverPreset, Preset, PresetError, ResistancePreset};
use crate::scene::cantilever;
use crate::solver::StepReport;
use crate::stokes::field::evaluate_field;
use crate::stokes::resistance_matrix::ResistanceMatrix;
use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Instant, SystemTime};

/// Magnetically driven foldable shell swimmers at Stokes flow (units mm, N, s).
///
/// Without a command, opens the explorer on the default preset (protocol A).
#[derive(Debug, Parser)]
#[command(name = "magswim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a preset headless: a cantilever writes preset.toml, summary.json, trace.csv and
    /// tip.png; a resistance scene preset.toml, summary.json, surface.vtu, field.csv and
    /// field.png; a swimmer preset.toml, trace.csv, summary.json, z_trace.png,
    /// snapshots.png, flow_vz.png and swimmer.pvd with frames/*.vtu.
    Run(RunArgs),
    /// Run the validation suite against published references; exit code 1 if a case fails.
    Validate(ValidateArgs),
    /// Run a convergence study (drag: sphere drag against Stokes' law for three mesh
    /// families; near-wall: the sphere near a wall against Goldman–Cox–Brenner) and write its
    /// tables (CSV, JSON) and plots (PNG).
    Study(study::StudyArgs),
    /// Run a preset over mesh levels × time-step levels: each run's error against the
    /// finest, a Richardson extrapolation and any exact solution, against its wall time;
    /// writes convergence.csv, .json, .md and pareto.png.
    Convergence(convergence::ConvergenceArgs),
    /// Sweep swimmer preset fields over a grid of values, points in parallel; each point is
    /// written as it finishes (an interrupted sweep resumes with the same --out), then
    /// sweep.csv and sweep.png.
    Sweep(sweep::SweepArgs),
    /// Merge the directories of one sweep's shards (--shard K/N) into one.
    SweepMerge(sweep::SweepMergeArgs),
    /// Search swimmer preset fields for the design that maximises an objective (CMA-ES:
    /// candidates screened in parallel on a shortened run, the best re-run accurately with
    /// its error estimate, an improvement counted only beyond the error estimates); each
    /// evaluation is written as it finishes (the same --out resumes), then history.csv,
    /// best.toml, summary.json and optimize.png.
    Optimize(optimize::OptimizeArgs),
    /// Open the interactive explorer (the default without a command) on a swimmer preset,
    /// by default protocol A (presets/paper-protocol-a.toml).
    Tui(TuiArgs),
}

/// Arguments of `magswim tui`.
#[derive(Debug, Args)]
pub struct TuiArgs {
    /// The swimmer preset to open (TOML); default the paper's protocol A.
    pub preset: Option<PathBuf>,
    /// Draw in ASCII only (charts in `*`, boxes in `+-|`, units spelled in ASCII): chosen
    /// by itself when the locale (LC_ALL, LC_CTYPE, LANG) is not UTF-8.
    #[arg(long)]
    pub ascii: bool,
}

/// Arguments of `magswim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The preset file (TOML), e.g. presets/cantilever-end-moment.toml or
    /// presets/sphere-drag.toml.
    pub preset: PathBuf,
    /// Override a preset field by its dotted path, e.g. --set steps=10 or
    /// --set bodies.0.mesh.subdivisions=2 (array entries by 0-based index; repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory; default `output/<preset name>/<UTC timestamp>/`.
    #[arg(
        long,
        value_name = "DIR",
        help = "Output directory [default: output/<preset name>/<UTC timestamp>/]"
    )]
    pub out: Option<PathBuf>,
    /// A swimmer: skip the velocity error estimate (its four companion runs: at half and a
    /// quarter of the steps per period, with half the cells along the arms, and with half
    /// the cells across the arms and the middle piece; about 2.4× the run's cost with the
    /// mirror half, the default, the time companions starting from the run's phase I and
    /// the across companion, one cell across its middle piece, solved whole).
    #[arg(long)]
    pub no_error_estimate: bool,
    /// A swimmer: refine the resolution until the velocity's error estimate is at most this
    /// fraction of |V| (e.g. 0.05): each level doubles the steps per period, the cells along
    /// or across the arms, or the periods, whichever term of the estimate is largest, and
    /// reuses the level before as that companion; at most --max-levels levels, and the
    /// outcome (every level's V and estimate, met or not) is printed and written to
    /// summary.json as target_error.
    #[arg(long, value_name = "E", conflicts_with = "no_error_estimate")]
    pub target_error: Option<f64>,
    /// With --target-error: the most levels run (each costs about 2–8× the one before).
    #[arg(long, value_name = "N", default_value_t = 4, requires = "target_error")]
    pub max_levels: usize,
    /// A swimmer: validate the preset, build its body and model and print the plan (mesh,
    /// unknowns, steps, memory, Eq. 42's numbers) without solving or writing anything.
    #[arg(long, conflicts_with_all = ["target_error", "out"])]
    pub dry_run: bool,
}

/// How a swimmer run's velocity is checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Accuracy {
    /// V without an estimate (`--no-error-estimate`).
    Unestimated,
    /// V with its error estimate (the default).
    Estimated,
    /// The resolution refined until the estimate is at most `target` × |V|, in at most
    /// `max_levels` levels (`--target-error`).
    Target { target: f64, max_levels: usize },
}

/// Arguments of `magswim validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Only the cases that run in a few seconds.
    #[arg(long)]
    pub quick: bool,
    /// Print the results as a JSON list.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// Print the results as a Markdown table.
    #[arg(long)]
    pub markdown: bool,
}

/// Parses the command line, runs it and reports errors; the process exit code.
pub fn main() -> ExitCode {
    let matches = <Cli as clap::CommandFactory>::command().get_matches();
    let cli = match <Cli as clap::FromArgMatches>::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    match execute(cli, Some(&matches)) {
        Ok(code) => code,
        Err(err) => {
            report_error(&err);
            exit_code(&err)
        }
    }
}

/// Runs one parsed command line; `matches` (when parsed from arguments) gives the order of
/// `magswim sweep`'s --param, --values and --range.
pub fn execute(cli: Cli, matches: Option<&clap::ArgMatches>) -> Result<ExitCode> {
    match cli.command {
        Some(Command::Run(args)) => command_run(&args).map(|()| ExitCode::SUCCESS),
        Some(Command::Validate(args)) => command_validate(&args),
        Some(Command::Study(args)) => study::command_study(&args).map(|()| ExitCode::SUCCESS),
        Some(Command::Convergence(args)) => {
            convergence::command_convergence(&args).map(|()| ExitCode::SUCCESS)
        }
        Some(Command::Sweep(args)) => {
            let m = matches.and_then(|m| m.subcommand_matches("sweep"));
            sweep::command_sweep(&args, m).map(|()| ExitCode::SUCCESS)
        }
        Some(Command::SweepMerge(args)) => {
            sweep::command_sweep_merge(&args).map(|()| ExitCode::SUCCESS)
        }
        Some(Command::Optimize(args)) => {
            optimize::command_optimize(&args).map(|()| ExitCode::SUCCESS)
        }
        Some(Command::Tui(args)) => command_tui(args.preset.as_deref(), args.ascii),
        None => command_tui(None, false),
    }
}

/// Prints `error: ...` and the cause chain on stderr.
pub fn report_error(err: &anyhow::Error) {
    eprintln!("error: {err}");
    for cause in err.chain().skip(1) {
        eprintln!("  caused by: {cause}");
    }
}

/// 2 for preset, override and level errors (the input is wrong), 1 otherwise.
pub fn exit_code(err: &anyhow::Error) -> ExitCode {
    let input = |c: &(dyn std::error::Error + 'static)| {
        c.is::<PresetError>()
            || c.is::<crate::campaign::param_sweep::GridError>()
            || c.is::<crate::campaign::optimize::ProblemError>()
            || c.downcast_ref::<crate::campaign::optimize::OptimizeError>()
                .is_some_and(|e| e.is_input())
            || c.downcast_ref::<crate::campaign::convergence::ConvergenceError>()
                .is_some_and(|e| e.is_input())
    };
    if err.chain().any(input) {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    }
}

fn command_run(args: &RunArgs) -> Result<()> {
    let preset = Preset::load_with_overrides(&args.preset, &args.set)?;
    if args.dry_run {
        return swimmer::dry_run(&preset, &args.preset);
    }
    let accuracy = match (args.target_error, args.no_error_estimate) {
        (Some(target), _) => {
            let invalid = |key: &str, allowed: &str, got: String| PresetError::Invalid {
                key: key.into(),
                allowed: allowed.into(),
                got,
            };
            if !(target > 0.0 && target < 1.0) {
                let allowed = "in (0, 1), a fraction of |V| (e.g. 0.05)";
                return Err(invalid("--target-error", allowed, target.to_string()).into());
            }
            if args.max_levels == 0 {
                return Err(invalid("--max-levels", "≥ 1", "0".into()).into());
            }
            if !matches!(preset, Preset::Swimmer(_)) {
                let allowed = "used with a swimmer preset";
                let got = format!("a {:?} preset", preset.scene()).to_lowercase();
                return Err(invalid("--target-error", allowed, got).into());
            }
            Accuracy::Target {
                target,
                max_levels: args.max_levels,
            }
        }
        (None, true) => Accuracy::Unestimated,
        (None, false) => Accuracy::Estimated,
    };
    run_preset(&preset, Some(&args.preset), args.out.as_deref(), accuracy)
}

/// Opens the explorer; a terminal that is not interactive or a preset that cannot be opened
/// is an input error (exit code 2).
fn command_tui(preset: Option<&Path>, ascii: bool) -> Result<ExitCode> {
    use crate::tui::TuiError;
    match crate::tui::run(preset, ascii) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e @ (TuiError::NotATerminal | TuiError::DumbTerminal | TuiError::Preset(_))) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(2))
        }
        Err(e) => Err(e.into()),
    }
}

/// Runs `preset` (read from the file `source`, if any, which errors then name) and writes its
/// files into `out` (default [`default_output_dir`]); a swimmer's velocity checked as
/// `accuracy` says.
fn run_preset(
    preset: &Preset,
    source: Option<&Path>,
    out: Option<&Path>,
    accuracy: Accuracy,
) -> Result<()> {
    let dir = match out {
        Some(dir) => dir.to_path_buf(),
        None => default_output_dir(preset.name(), SystemTime::now()),
    };
    match preset {
        Preset::Cantilever(p) => run_cantilever(p, &dir),
        Preset::Resistance(p) => run_resistance(p, source, &dir),
        Preset::Swimmer(p) => swimmer::run_swimmer(p, source, &dir, accuracy),
        Preset::Shell(p) => shell::run_shell(p, source, &dir),
    }
}

/// Solves a cantilever with a progress line, writes the output files and prints a summary.
fn run_cantilever(preset: &CantileverPreset, dir: &Path) -> Result<()> {
    let spec = preset.to_cantilever_spec();
    eprintln!(
        "{}: {} ({} steps)",
        preset.name, preset.description, spec.steps
    );
    let mut progress = Progress::new(std::io::stderr().is_terminal());
    let start = Instant::now();
    let result = cantilever::run(&spec, &mut |r| progress.report(r));
    progress.finish();
    let run = result.with_context(|| format!("solving preset '{}'", preset.name))?;
    let summary = summary(preset, &run, start.elapsed().as_secs_f64());
    let files = write_run(dir, preset, &run, &summary).context("writing the results")?;
    print_summary(&summary);
    println!("output: {}", files.dir.display());
    Ok(())
}

/// Builds the meshes, solves the resistance problem, evaluates the field slice (a progress
/// line per stage on stderr), writes the output files and prints a summary.
fn run_resistance(preset: &ResistancePreset, source: Option<&Path>, dir: &Path) -> Result<()> {
    let start = Instant::now();
    eprintln!("{}: {}", preset.name, preset.description);
    let kinds: Vec<String> = preset
        .bodies
        .iter()
        .map(|b| format!("{} ({})", b.name, b.mesh.kind()))
        .collect();
    eprintln!("building meshes: {}", kinds.join(", "));
    let scene = preset.build_scene().map_err(|e| match source {
        Some(path) => in_file(path, e),
        None => e,
    })?;
    let mesh_s = start.elapsed().as_secs_f64();
    let triangles: usize = scene.bodies.iter().map(|b| b.mesh.triangles.len()).sum();
    let nodes: usize = scene.bodies.iter().map(|b| b.mesh.nodes.len()).sum();
    let closed = scene.bodies.iter().filter(|b| b.mesh.is_closed()).count();
    eprintln!("  {triangles} triangles, {nodes} nodes ({mesh_s:.2} s)");
    eprintln!(
        "assembling and solving the dense BEM system: {} unknowns",
        3 * nodes + closed
    );
    let solution = scene
        .solve_with_resistance()
        .with_context(|| format!("solving preset '{}'", preset.name))?;
    eprintln!(
        "  assembled in {:.2} s, solved in {:.2} s",
        solution.assembly_s, solution.solve_s
    );
    let slice = preset.field_slice(&scene);
    eprintln!(
        "field: {n} x {n} points on the {} plane through {:?} mm, half-width {} mm",
        slice.plane.as_str(),
        slice.center,
        slice.half_width,
        n = slice.points
    );
    let field_start = Instant::now();
    let field = evaluate_field(&scene, &solution, &slice);
    let field_s = field_start.elapsed().as_secs_f64();
    eprintln!(
        "  {} points evaluated, {} inside bodies skipped ({field_s:.2} s)",
        field.points.len() - field.masked(),
        field.masked()
    );
    let mut resolved = preset.clone();
    resolved.field = slice.spec();
    let timings = Timings {
        mesh_s,
        assembly_s: solution.assembly_s,
        solve_s: solution.solve_s,
        field_s,
    };
    let wall = start.elapsed().as_secs_f64();
    let summary = stokes_output::summary(&resolved, &scene, &solution, &field, timings, wall);
    let files = stokes_output::write_run(dir, &resolved, &scene, &solution, &field, &summary)
        .context("writing the results")?;
    print_resistance_summary(&summary);
    println!("output: {}", files.dir.display());
    Ok(())
}

fn print_summary(s: &CantileverSummary) {
    println!(
        "{}: {} steps, {} elements, {} nodes, {} dofs",
        s.preset, s.steps, s.elements, s.nodes, s.dofs
    );
    println!(
        "  Newton iterations: {} ({:.2} per step), wall time {:.3} s",
        s.newton_iterations, s.mean_newton_iterations_per_step, s.wall_time_s
    );
    let [ux, uy, uz] = s.final_tip;
    println!(
        "  tip at load factor {:.4}: ux = {ux:.6} mm, uy = {uy:.6} mm, uz = {uz:.6} mm",
        s.final_load_factor
    );
    match s.max_error {
        Some(e) => println!("  reference error {e:.3e}: {}", s.max_error_definition),
        None => println!("  reference error: {}", s.max_error_definition),
    }
    if let Some(e) = s.max_error_shell_solution {
        println!("  discretisation error {e:.3e}: max over steps of |(u_x, u_z) - shell closed form| / L (reference::end_moment_shell)");
    }
}

/// `(x, y, z)` with six decimals, round-off below them shown as 0 (not -0.000000).
fn fmt_vec(v: &[f64; 3]) -> String {
    let c = |x: f64| {
        let s = format!("{x:.6}");
        if s.trim_start_matches('-')
            .trim_matches(['0', '.'])
            .is_empty()
        {
            "0.000000".to_string()
        } else {
            s
        }
    };
    format!("({}, {}, {})", c(v[0]), c(v[1]), c(v[2]))
}

fn print_resistance_summary(s: &ResistanceSummary) {
    println!(
        "{}: {} bodies, {} elements, {} nodes, {} unknowns, wall time {:.3} s",
        s.preset,
        s.bodies.len(),
        s.elements,
        s.nodes,
        s.unknowns,
        s.wall_time_s
    );
    for b in &s.bodies {
        println!(
            "  {}: force {} N, torque {} N·mm about {} mm",
            b.name,
            fmt_vec(&b.force),
            fmt_vec(&b.torque),
            fmt_vec(&b.torque_point)
        );
    }
    if let Some(r) = &s.reference {
        let fx = match r.rel_error_fx {
            Some(e) => format!("relative error of F_x {e:.3e}, "),
            None => String::new(),
        };
        println!(
            "  Stokes' law -6 pi mu a U = {} N: {fx}of |F| {:.3e}",
            fmt_vec(&r.stokes_drag_n),
            r.rel_error_force
        );
    }
    if let Some(r) = &s.resistance_matrix {
        print_resistance_matrix(r);
    }
    let t = &s.timings;
    println!(
        "  timings: meshes {:.3} s, assembly {:.3} s, solve {:.3} s, field {:.3} s",
        t.mesh_s, t.assembly_s, t.solve_s, t.field_s
    );
    println!(
        "  field: max |u| = {:.6} mm/s on the {} plane",
        s.field.max_speed,
        s.field.slice.plane.as_str()
    );
}

/// The resistance matrix's diagonal blocks' diagonals and its checks, a line per body.
fn print_resistance_matrix(r: &ResistanceMatrix) {
    println!(
        "  resistance matrix ({n} × {n}, (F, T) = -R (U, Omega)): asymmetry {:.2e}, {}",
        r.asymmetry,
        if r.positive_definite {
            format!(
                "positive definite (smallest scaled eigenvalue {:.3})",
                r.min_scaled_eigenvalue
            )
        } else {
            format!(
                "NOT positive definite (smallest scaled eigenvalue {:.3e})",
                r.min_scaled_eigenvalue
            )
        },
        n = r.matrix.len()
    );
    for (b, name) in r.bodies.iter().enumerate() {
        let d = |i: usize| r.at(6 * b + i, 6 * b + i);
        println!(
            "    {name}: R_UU diagonal ({:.6e}, {:.6e}, {:.6e}) N·s/mm, R_ΩΩ diagonal ({:.6e}, {:.6e}, {:.6e}) N·mm·s",
            d(0),
            d(1),
            d(2),
            d(3),
            d(4),
            d(5)
        );
    }
}

/// The progress line on stderr: rewritten in place on a terminal, otherwise one line per
/// tenth of the steps.
/// A progress line on stderr: redrawn in place on a terminal, else one line per tenth of the
/// run (and the last), so logs of long runs stay short.
pub(crate) struct ProgressLine {
    tty: bool,
    last_decile: usize,
    drawn: bool,
}

impl ProgressLine {
    pub(crate) fn new(tty: bool) -> ProgressLine {
        ProgressLine {
            tty,
            last_decile: 0,
            drawn: false,
        }
    }

    /// Shows `line`, which is `decile` tenths into the run; `last` for the final one.
    pub(crate) fn show(&mut self, line: &str, decile: usize, last: bool) {
        let mut err = std::io::stderr().lock();
        if self.tty {
            let _ = write!(err, "\r{line}\x1b[K");
            let _ = err.flush();
            self.drawn = true;
            return;
        }
        if decile > self.last_decile || last {
            self.last_decile = decile;
            let _ = writeln!(err, "{line}");
        }
    }

    /// Ends a redrawn line.
    pub(crate) fn finish(&mut self) {
        if self.tty && self.drawn {
            eprintln!();
        }
    }
}

/// The static solver's progress: step, load factor, iterations, residual.
struct Progress(ProgressLine);

impl Progress {
    fn new(tty: bool) -> Progress {
        Progress(ProgressLine::new(tty))
    }

    fn report(&mut self, r: &StepReport) {
        let line = format!(
            "step {}/{}  load factor {:.4}  {} Newton iterations  residual {:.2e}",
            r.step, r.steps, r.load_factor, r.iterations, r.residual
        );
        self.0
            .show(&line, r.step * 10 / r.steps.max(1), r.step == r.steps);
    }

    fn finish(&mut self) {
        self.0.finish();
    }
}

/// `output/<name>/<UTC timestamp>/`, with `-2`, `-3`, ... appended if it already exists.
pub fn default_output_dir(name: &str, now: SystemTime) -> PathBuf {
    let base = Path::new("output").join(name);
    let stamp = utc_timestamp(now);
    let mut dir = base.join(&stamp);
    let mut n = 2;
    while dir.exists() {
        dir = base.join(format!("{stamp}-{n}"));
        n += 1;
    }
    dir
}

fn command_validate(args: &ValidateArgs) -> Result<ExitCode> {
    let results = validate::run(args.quick);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    } else if args.markdown {
        print!("{}", markdown_table(&results));
    } else {
        print!("{}", text_table(&results));
    }
    let failed = results.iter().filter(|r| !r.pass).count();
    if failed > 0 {
        eprintln!("validation: {failed} of {} cases failed", results.len());
        return Ok(ExitCode::FAILURE);
    }
    eprintln!("validation: all {} cases passed", results.len());
    Ok(ExitCode::SUCCESS)
}

const COLUMNS: [&str; 8] = [
    "case",
    "quantity",
    "value",
    "reference",
    "rel. error",
    "tolerance",
    "pass",
    "time (s)",
];

fn cells(r: &CaseResult) -> [String; 8] {
    let pass = match (&r.error, r.pass) {
        (Some(e), _) => format!("FAIL ({e})"),
        (None, true) => "ok".into(),
        (None, false) => "FAIL".into(),
    };
    [
        r.case.clone(),
        r.quantity.clone(),
        fmt_value(r.value),
        fmt_value(r.reference),
        format!("{:.2e}", r.rel_error),
        format!("{:.1e}", r.tolerance),
        pass,
        format!("{:.2}", r.wall_time_s),
    ]
}

/// Six significant digits, in scientific notation when small or large.
fn fmt_value(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() < 1e-3 || v.abs() >= 1e6 {
        format!("{v:.3e}")
    } else {
        format!("{v:.6}")
    }
}

/// A Markdown table of the results (for docs/validation.md, The validation suite).
pub fn markdown_table(results: &[CaseResult]) -> String {
    let mut out = format!("| {} |\n", COLUMNS.join(" | "));
    out.push_str(&format!("|{}\n", "---|".repeat(COLUMNS.len())));
    for r in results {
        let escaped = cells(r).map(|c| c.replace('|', "\\|"));
        out.push_str(&format!("| {} |\n", escaped.join(" | ")));
    }
    out
}

/// A plain-text table with aligned columns.
pub fn text_table(results: &[CaseResult]) -> String {
    let rows: Vec<[String; 8]> = results.iter().map(cells).collect();
    let header = COLUMNS.map(String::from);
    let widths: Vec<usize> = (0..COLUMNS.len())
        .map(|c| {
            rows.iter()
                .chain([&header])
                .map(|r| r[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |r: &[String; 8]| {
        let padded: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(s, w)| format!("{s:<w$}"))
            .collect();
        format!("{}\n", padded.join("  ").trim_end())
    };
    std::iter::once(&header).chain(&rows).map(line).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn default_output_dir_is_under_output_and_named_after_the_preset() {
        let dir = default_output_dir(
            "cantilever-end-moment",
            UNIX_EPOCH + Duration::from_secs(1_797_089_400),
        );
        assert!(
            dir.starts_with("output/cantilever-end-moment/20261212T153000Z"),
            "{dir:?}"
        );
    }

    #[test]
    fn tables_have_one_line_per_case() {
        let r = CaseResult {
            case: "end moment".into(),
            quantity: "max |u|".into(),
            value: 1e-4,
            reference: 0.0,
            rel_error: 1e-4,
            tolerance: 5e-4,
            pass: true,
            wall_time_s: 1.5,
            error: None,
        };
        let md = markdown_table(&[r.clone(), r.clone()]);
        assert!(md.contains("| max \\|u\\| |"), "pipes escaped: {md}");
        assert_eq!(md.lines().count(), 4);
        assert!(md.starts_with("| case | quantity |"), "{md}");
        assert!(md.contains("| ok | 1.50 |"), "{md}");
        let text = text_table(&[r]);
        assert_eq!(text.lines().count(), 2);
    }

    #[test]
    fn preset_errors_exit_with_2_others_with_1() {
        let preset = anyhow::Error::new(PresetError::Schema("x".into())).context("reading");
        assert_eq!(exit_code(&preset), ExitCode::from(2));
        assert_eq!(exit_code(&anyhow::anyhow!("solver")), ExitCode::FAILURE);
    }

    #[test]
    fn the_command_line_parses() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
        let cli = Cli::try_parse_from([
            "magswim", "run", "p.toml", "--set", "steps=4", "--set", "a=b",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Run(args)) => assert_eq!(args.set, ["steps=4", "a=b"]),
            other => panic!("parsed {other:?}"),
        }
        assert!(Cli::try_parse_from(["magswim", "validate", "--json", "--markdown"]).is_err());
    }
}
