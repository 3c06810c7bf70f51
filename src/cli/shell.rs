//! `magswim run` on a shell preset: build the scene (every set, support and load checked
//! against the mesh), solve it with a progress line, write the files and print the points
//! and the reference checks.

use super::{fmt_vec, Progress};
use crate::output::shell::{summary, write_run, ShellSummary};
use crate::preset::{in_file, PresetError, ShellPreset};
use crate::scene::shell::{self, ShellRunError};
use anyhow::{Context, Result};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// Solves a shell preset read from `source` (its errors name the file) into `dir`.
pub fn run_shell(preset: &ShellPreset, source: Option<&Path>, dir: &Path) -> Result<()> {
    let start = Instant::now();
    match preset.description.as_str() {
        "" => eprintln!("{}", preset.name),
        d => eprintln!("{}: {d}", preset.name),
    }
    let base = source.and_then(Path::parent).unwrap_or(Path::new(""));
    let in_source = |e: PresetError| match source {
        Some(path) => in_file(path, e),
        None => e,
    };
    let spec = preset.to_shell_spec(base).map_err(in_source)?;
    eprintln!(
        "{} triangles, {} nodes; {} analysis, {} load level{}",
        spec.mesh.triangles.len(),
        spec.mesh.nodes.len(),
        format!("{:?}", preset.analysis).to_lowercase(),
        preset.level_count(),
        if preset.level_count() == 1 { "" } else { "s" }
    );
    let mut progress = Progress::new(std::io::stderr().is_terminal());
    let result = shell::run(&spec, &mut |r| progress.report(r));
    progress.finish();
    let run = match result {
        Ok(run) => run,
        // a set, a support or a load that does not fit the mesh is the input's fault
        Err(ShellRunError::Scene(e)) => {
            return Err(in_source(PresetError::Schema(e.to_string())).into())
        }
        Err(e) => return Err(e).with_context(|| format!("solving preset '{}'", preset.name)),
    };
    let summary = summary(preset, &run, start.elapsed().as_secs_f64());
    let files = write_run(dir, preset, &run, &summary).context("writing the results")?;
    print_shell_summary(&summary);
    println!("output: {}", files.dir.display());
    Ok(())
}

fn print_shell_summary(s: &ShellSummary) {
    println!(
        "{}: {} elements, {} nodes, {} dofs, {} Newton iterations, wall time {:.3} s",
        s.preset, s.elements, s.nodes, s.dofs, s.stats.newton_iterations, s.wall_time_s
    );
    let lambda = s.load_factors.last().copied().unwrap_or(0.0);
    for p in &s.points {
        if let Some(u) = p.displacement.last() {
            println!(
                "  {} at load factor {lambda:.4}: u = {} mm",
                p.name,
                fmt_vec(u)
            );
        }
    }
    for r in &s.reactions {
        if let Some(f) = r.force.last() {
            println!("  reaction on {} ({}): {} N", r.set, r.kind, fmt_vec(f));
        }
    }
    for c in &s.reference_checks {
        let value = c.value.map_or("not reached".into(), |v| format!("{v:.6e}"));
        let error = c.rel_error.map_or("-".into(), |e| format!("{e:.3e}"));
        println!(
            "  check {}: {value} vs {:.6e} ({}), error {error} (tolerance {:e}) {}",
            c.quantity,
            c.reference,
            c.source,
            c.tolerance,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
}
