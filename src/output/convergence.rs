//! Files of `magswim convergence`: `convergence.csv` (one row per run), `convergence.json`
//! (the whole study), `convergence.md` (the Markdown table) and `pareto.png` (wall time
//! against error, both logarithmic, the Pareto front joined by a line).

use super::atomic::write_atomic;
use super::csv::write_csv;
use super::json::write_json;
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::OutputError;
use crate::campaign::convergence::{AxisEstimate, Run, Study};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Header of `convergence.csv` before the quantity's components and the exact errors.
const HEADER: [&str; 17] = [
    "mesh_level",
    "time_level",
    "mesh_value",
    "time_value",
    "elements",
    "nodes",
    "dofs",
    "steps",
    "newton_iterations",
    "wall_time_s",
    "jobs",
    "error_vs_finest",
    "error_vs_richardson",
    "error_separated",
    "error",
    "on_front",
    "is_default",
];

/// Writes the four files into `dir`; returns their paths.
pub fn write_convergence(dir: &Path, study: &Study) -> Result<Vec<PathBuf>, OutputError> {
    let csv = dir.join("convergence.csv");
    let (header, rows) = csv_table(study);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv(&csv, &header, &rows)?;
    let json = dir.join("convergence.json");
    write_json(&json, study)?;
    let md = dir.join("convergence.md");
    write_atomic(&md, markdown(study).as_bytes())?;
    let png = dir.join("pareto.png");
    write_png(&pareto_plot(study), &png)?;
    Ok(vec![csv, json, md, png])
}

fn csv_table(study: &Study) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut header: Vec<String> = HEADER.iter().map(|s| s.to_string()).collect();
    let components = study.runs.first().map_or(0, |r| r.value.len());
    header.extend((0..components).map(|k| format!("value_{k}")));
    header.extend(
        study
            .exact
            .iter()
            .map(|e| format!("error_vs_{}", slug(&e.name))),
    );
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    let rows = study
        .runs
        .iter()
        .map(|r| {
            let mut row = vec![
                r.mesh_level as f64,
                r.time_level as f64,
                study.plan.mesh[r.mesh_level].value,
                study.plan.time[r.time_level].value,
                r.elements as f64,
                r.nodes as f64,
                r.dofs as f64,
                r.steps as f64,
                r.newton_iterations as f64,
                r.wall_time_s,
                study.jobs as f64,
                r.error_vs_finest,
                r.error_vs_richardson.unwrap_or(f64::NAN),
                r.error_separated.unwrap_or(f64::NAN),
                r.error,
                flag(r.on_front),
                flag(r.is_default),
            ];
            row.extend(&r.value);
            row.extend(&r.error_vs_exact);
            row
        })
        .collect();
    (header, rows)
}

/// `Eqs. 46-47` → `eqs_46_47`: a CSV column name.
fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    s.split('_')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

/// Four significant digits (scientific when small or large), `-` for none.
fn sci(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(0.0) => "0".into(),
        Some(v) => format!("{v:.2e}"),
    }
}

fn quantity(value: &[f64]) -> String {
    let parts: Vec<String> = value.iter().map(|v| format!("{v:.6}")).collect();
    match parts.as_slice() {
        [one] => one.clone(),
        _ => format!("({})", parts.join(", ")),
    }
}

fn estimate_line(axis: &str, key: &str, e: &AxisEstimate) -> String {
    let change = e.last_change.map_or(String::new(), |c| {
        format!("; last refinement changed q by {c:.2e}")
    });
    match e.order {
        Some(p) => format!("- {axis} ({key}): observed order p = {p:.2} (Richardson){change}\n"),
        None => format!(
            "- {axis} ({key}): {}{change}{}\n",
            e.status,
            if e.correction.is_none() {
                " (no correction from this axis in the extrapolation)"
            } else {
                ""
            }
        ),
    }
}

/// The study as Markdown: what was run and how the error is measured, then the table.
pub fn markdown(study: &Study) -> String {
    let mut s = format!(
        "Convergence of `{}`: {}; {} mesh × {} time levels, {} run(s) at once.\n\n",
        study.preset,
        study.plan.quantity,
        study.plan.mesh.len(),
        study.plan.time.len(),
        study.jobs
    );
    if let Some(t) = study.t_final {
        let _ = writeln!(s, "- protocol cut to t_final = {t} s");
    }
    s += &estimate_line("mesh", &study.plan.mesh_key, &study.mesh_estimate);
    s += &estimate_line("time", &study.plan.time_key, &study.time_estimate);
    if let Some(x) = &study.extrapolated {
        let _ = writeln!(s, "- Richardson extrapolation: {}", quantity(x));
    }
    for e in &study.exact {
        let _ = writeln!(s, "- exact ({}): {}", e.name, quantity(&e.value));
    }
    let scale = if study.scale_is_length {
        "L"
    } else {
        "|q_ref|"
    };
    let _ = writeln!(
        s,
        "- errors |q − q_ref| / {scale}; the front (★) and `error` are {}\n",
        study.primary
    );
    s += &table(study);
    s
}

/// The Markdown table, one row per run.
pub fn table(study: &Study) -> String {
    let mut s = format!(
        "| mesh | time | triangles | DOFs | steps | Newton its | wall (s) | {} | vs finest | vs Richardson | mesh + time |",
        study.plan.quantity
    );
    for e in &study.exact {
        let _ = write!(s, " vs {} |", e.name);
    }
    s += " front |\n|";
    s += &"---|".repeat(11 + study.exact.len() + 1);
    s.push('\n');
    for r in &study.runs {
        s += &row(r);
    }
    s
}

fn row(r: &Run) -> String {
    let mut s = format!(
        "| {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {} | {} |",
        r.mesh,
        r.time,
        r.elements,
        r.dofs,
        r.steps,
        r.newton_iterations,
        r.wall_time_s,
        quantity(&r.value),
        if r.is_finest {
            "(finest)".into()
        } else {
            sci(Some(r.error_vs_finest))
        },
        sci(r.error_vs_richardson),
        sci(r.error_separated)
    );
    for e in &r.error_vs_exact {
        let _ = write!(s, " {} |", sci(Some(*e)));
    }
    let mut marks = Vec::new();
    if r.on_front {
        marks.push("★");
    }
    if r.is_default {
        marks.push("default");
    }
    let _ = writeln!(s, " {} |", marks.join(" "));
    s
}

/// Wall time against error, both logarithmic: every run a marker, the front a line, the
/// finest and the default runs marked apart. A zero error (the finest against itself) cannot
/// be drawn on a log axis and is left out.
pub fn pareto_plot(study: &Study) -> Plot {
    let mut plot = Plot::new(
        format!("{}: wall time against error", study.preset),
        format!("wall time per run (s), {} at once", study.jobs),
        format!("relative error ({})", study.primary),
    );
    plot.log_x = true;
    plot.log_y = true;
    plot.legend = LegendCorner::UpperRight;
    let point = |r: &Run| (r.wall_time_s, r.error);
    let mut front: Vec<(f64, f64)> = study
        .runs
        .iter()
        .filter(|r| r.on_front)
        .map(point)
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    plot.series.push(Series::markers(
        "runs",
        study.runs.iter().map(point).collect(),
        0,
    ));
    plot.series.push(Series::line("Pareto front", front, 1));
    let marked =
        |pick: fn(&Run) -> bool| study.runs.iter().filter(|r| pick(r)).map(point).collect();
    plot.series
        .push(Series::markers("finest", marked(|r| r.is_finest), 6));
    plot.series.push(Series::markers(
        "preset default",
        marked(|r| r.is_default),
        2,
    ));
    plot
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_are_slugs() {
        assert_eq!(slug("Eqs. 46-47"), "eqs_46_47");
        assert_eq!(slug("6 pi mu a U"), "6_pi_mu_a_u");
    }
}
