//! Files of the paper's studies (`magswim study step-out|field|magnetic-length|arm-spacing`,
//! [`crate::campaign::paper`], and `magswim study z-traces`, Fig. 7):
//! - `study.json`: the manifest (the study, the preset text, every point), which a resumed
//!   run must match; `points/point-NNNNN.json`: one file per finished point;
//! - `study.csv` (one row per point: its series, its values, V, L*, M_n, F_n, costs,
//!   status), `study.md` (the same as Markdown tables per series, with each series' peak
//!   |V|), `study.png` (V against the study's x, one curve per series, the peaks marked);
//! - `z_traces.csv` and `z_traces.png` for Fig. 7: z(t) of protocols A and B and their sum.

use super::atomic::write_atomic;
use super::csv::write_csv;
use super::json::write_json;
use super::param_sweep::{error_bar, result_cells, RESULT_COLUMNS};
use super::plot::{write_png, LegendCorner, Plot, Series, Style};
use super::sweep::{emptiest_corner, number_cell, text_cell};
use super::{error_text, OutputError};
use crate::campaign::paper::{peaks, PaperStudy, StudyPlan};
use crate::campaign::param_sweep::{PointDef, PointRecord};
use crate::solver::coupled::TimeStepReport;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What defines a study run: a resumed one must have the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyManifest {
    pub study: String,
    /// The base preset's text (protocol A, built into the binary).
    pub preset_text: String,
    pub periods: usize,
    pub points: Vec<PointDef>,
}

/// The manifest's path in `dir`.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("study.json")
}

/// Reads `dir`'s manifest, `None` when there is none.
pub fn read_manifest(dir: &Path) -> Result<Option<StudyManifest>, OutputError> {
    super::json::read_json_if_exists(&manifest_path(dir))
}

/// Writes the manifest (atomically), creating `dir`.
pub fn write_manifest(dir: &Path, m: &StudyManifest) -> Result<(), OutputError> {
    super::atomic::create_dir(dir)?;
    write_json(&manifest_path(dir), m)
}

/// The label of a series with the dimensionless number that tells it apart (Eq. 42): M_n
/// for the fields of Fig. 8, F_n for the frequencies of the field study.
fn series_label(study: PaperStudy, plan: &StudyPlan, s: usize, records: &[PointRecord]) -> String {
    let first = records.iter().find(|r| r.values[1] == s as f64);
    let number = match study {
        PaperStudy::StepOut => first.and_then(|r| r.m_n).map(|m| format!(", M_n = {m:.3}")),
        PaperStudy::Field => first.and_then(|r| r.f_n).map(|f| format!(", F_n = {f:.2}")),
        _ => None,
    };
    format!("{}{}", plan.series[s], number.unwrap_or_default())
}

/// What a series' peak |V| means in each study.
fn peak_name(study: PaperStudy) -> &'static str {
    match study {
        PaperStudy::StepOut => "step-out (peak |V|)",
        PaperStudy::Field => "peak |V|",
        PaperStudy::MagneticLength => "critical L* (peak |V|)",
        PaperStudy::ArmSpacing => "peak |V|",
    }
}

/// `(series, x, V)` of every point with a velocity.
fn measured(records: &[PointRecord]) -> Vec<(usize, f64, f64)> {
    records
        .iter()
        .filter_map(|r| Some((r.values[1] as usize, r.values[0], r.velocity?)))
        .collect()
}

/// The text of `study.csv`.
pub fn study_csv(study: PaperStudy, plan: &StudyPlan, records: &[PointRecord]) -> String {
    let mut header = vec!["index".to_string(), "series".to_string()];
    header.push(plan.keys[0].clone());
    header.extend(plan.keys[2..].iter().cloned());
    // a result a study sweeps by name (the L* study's `l_star`) is its key column already:
    // a second column of the same name would be renamed or lost by the tools that read it
    let derived: Vec<bool> = RESULT_COLUMNS
        .iter()
        .map(|c| !header.iter().any(|h| h == c))
        .collect();
    header.extend(
        RESULT_COLUMNS
            .iter()
            .zip(&derived)
            .filter(|(_, &keep)| keep)
            .map(|(c, _)| c.to_string()),
    );
    let mut text = header.join(",") + "\n";
    for r in records {
        let s = r.values[1] as usize;
        let mut cells = vec![
            r.index.to_string(),
            text_cell(&series_label(study, plan, s, records)),
        ];
        cells.push(number_cell(Some(r.values[0])));
        cells.extend(r.values[2..].iter().map(|v| number_cell(Some(*v))));
        cells.extend(
            result_cells(r)
                .into_iter()
                .zip(&derived)
                .filter(|(_, &keep)| keep)
                .map(|(c, _)| c),
        );
        text += &(cells.join(",") + "\n");
    }
    text
}

/// The text of `study.md`: a table per series and each series' peak.
pub fn study_markdown(study: PaperStudy, plan: &StudyPlan, records: &[PointRecord]) -> String {
    let mut md = format!("### {} ({})\n\n", plan.title, plan.figure);
    for s in 0..plan.series.len() {
        let _ = writeln!(md, "{}\n", series_label(study, plan, s, records));
        let _ = writeln!(
            md,
            "| {} | V (mm/s) | ± error (mm/s) | M_n | F_n | status |",
            plan.x_label
        );
        md += "|---|---|---|---|---|---|\n";
        for r in records.iter().filter(|r| r.values[1] == s as f64) {
            let v = r.velocity.map_or("—".into(), |v| format!("{v:.4}"));
            let e = r.velocity_error.map_or("—".into(), error_text);
            let num = |x: Option<f64>| x.map_or("—".into(), |x| format!("{x:.4}"));
            let status = match r.self_intersection_from_s {
                Some(t) => format!("{}; ⚠ passes through itself from t = {t:.4} s", r.status),
                None => r.status.clone(),
            };
            let _ = writeln!(
                md,
                "| {} | {v} | {e} | {} | {} | {} |",
                short(r.values[0]),
                num(r.m_n),
                num(r.f_n),
                status
            );
        }
        md += "\n";
    }
    for (s, x, v, interior) in peaks(&measured(records), plan.series.len()) {
        let at = if interior {
            "inside the range"
        } else {
            "at an end of the range: no peak inside it"
        };
        let _ = writeln!(
            md,
            "- {}: {} at {} = {}, V = {v:.4} mm/s ({at})",
            plan.series[s],
            peak_name(study),
            plan.keys[0],
            short(x)
        );
    }
    md
}

/// Four significant digits, in exponent form outside [10⁻², 10⁵).
fn short(x: f64) -> String {
    if x == 0.0 || (1e-2..1e5).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}

/// V against the study's x, a curve per series, the interior peaks ringed.
pub fn study_plot(study: PaperStudy, plan: &StudyPlan, records: &[PointRecord]) -> Plot {
    let mut plot = Plot::new(
        plan.title.clone(),
        plan.x_label.clone(),
        "swimming velocity V = dz/dt (mm/s)",
    );
    plot.size = (1100, 680);
    plot.log_x = plan.x_log;
    let all = measured(records);
    for s in 0..plan.series.len() {
        let mut pts: Vec<(f64, f64)> = all
            .iter()
            .filter(|p| p.0 == s)
            .map(|p| (p.1, p.2))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        plot.series.push(Series::line(
            series_label(study, plan, s, records),
            pts.clone(),
            s,
        ));
        plot.series.push(Series::markers(String::new(), pts, s));
        let bars: Vec<(f64, f64, f64)> = records
            .iter()
            .filter(|r| r.values[1] == s as f64)
            .filter_map(|r| error_bar(r.values[0], r))
            .collect();
        plot.series
            .push(Series::error_bars(String::new(), &bars, s));
    }
    let marked: Vec<(f64, f64)> = peaks(&all, plan.series.len())
        .into_iter()
        .filter(|p| p.3)
        .map(|p| (p.1, p.2))
        .collect();
    if !marked.is_empty() {
        let mut ring = Series::markers(peak_name(study), marked, 6);
        ring.style = Style::Ring;
        plot.series.push(ring);
    }
    let xy: Vec<(f64, f64)> = all.iter().map(|p| (p.1, p.2)).collect();
    plot.legend = emptiest_corner(&xy);
    plot
}

/// Rewrites `study.csv`, `study.md` and `study.png` in `dir` from `records`; their paths.
pub fn write_study(
    dir: &Path,
    study: PaperStudy,
    plan: &StudyPlan,
    records: &[PointRecord],
) -> Result<Vec<PathBuf>, OutputError> {
    let csv = dir.join("study.csv");
    let md = dir.join("study.md");
    let png = dir.join("study.png");
    write_atomic(&csv, study_csv(study, plan, records).as_bytes())?;
    write_atomic(&md, study_markdown(study, plan, records).as_bytes())?;
    write_png(&study_plot(study, plan, records), &png)?;
    Ok(vec![csv, md, png])
}

/// z of the tracked point at `t`, linear between the steps (z(0) = 0).
fn z_at(steps: &[TimeStepReport], t: f64) -> Option<f64> {
    let mut prev = (0.0, 0.0);
    for s in steps {
        let cur = (s.time, s.tracked[2]);
        if cur.0 >= t {
            let w = if cur.0 > prev.0 {
                (t - prev.0) / (cur.0 - prev.0)
            } else {
                1.0
            };
            return Some(prev.1 + w * (cur.1 - prev.1));
        }
        prev = cur;
    }
    None
}

/// Fig. 7's rows: t, z_A, z_B (B at A's times) and z_A + z_B, which vanishes when B is A
/// mirrored in z.
pub fn z_trace_rows(a: &[TimeStepReport], b: &[TimeStepReport]) -> Vec<Vec<f64>> {
    let mut rows = vec![vec![0.0; 4]];
    rows.extend(a.iter().filter_map(|s| {
        let zb = z_at(b, s.time)?;
        Some(vec![s.time, s.tracked[2], zb, s.tracked[2] + zb])
    }));
    rows
}

/// Writes `z_traces.csv` and `z_traces.png` (Fig. 7) into `dir`; their paths. `velocities`
/// are V of A and B (mm/s) for the legend.
pub fn write_z_traces(
    dir: &Path,
    a: &[TimeStepReport],
    b: &[TimeStepReport],
    velocities: (Option<f64>, Option<f64>),
) -> Result<Vec<PathBuf>, OutputError> {
    super::atomic::create_dir(dir)?;
    let rows = z_trace_rows(a, b);
    let csv = dir.join("z_traces.csv");
    write_csv(&csv, &["t_s", "z_a_mm", "z_b_mm", "z_sum_mm"], &rows)?;
    let v = |x: Option<f64>| x.map_or("no fit".into(), |v| format!("V = {v:.4} mm/s"));
    let mut plot = Plot::new(
        "z(t) of the middle piece: protocol A, protocol B and their sum (paper Fig. 7)",
        "t (s)",
        "z (mm)",
    );
    plot.size = (1100, 620);
    let column = |k: usize| -> Vec<(f64, f64)> { rows.iter().map(|r| (r[0], r[k])).collect() };
    plot.series.push(Series::line(
        format!("protocol A ({})", v(velocities.0)),
        column(1),
        0,
    ));
    plot.series.push(Series::line(
        format!("protocol B ({})", v(velocities.1)),
        column(2),
        1,
    ));
    let worst = rows.iter().map(|r| r[3].abs()).fold(0.0, f64::max);
    plot.series.push(Series::line(
        format!("z_A + z_B (max |·| = {worst:.2e} mm)"),
        column(3),
        2,
    ));
    // A ends below and B above z = 0, both far from their phase I heights: the upper
    // right is empty
    plot.legend = LegendCorner::UpperRight;
    let png = dir.join("z_traces.png");
    write_png(&plot, &png)?;
    Ok(vec![csv, png])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::paper::StudySize;

    fn step(time: f64, z: f64) -> TimeStepReport {
        TimeStepReport {
            step: 0,
            time,
            dt: 0.1,
            iterations: 2,
            residual: 0.0,
            tracked: [0.0, 0.0, z],
            field: [0.0; 3],
            net_fluid_force: 0.0,
            max_nodal_fluid_force: 0.0,
            fluid_power: 0.0,
            bdf2: false,
            bdf3: false,
        }
    }

    #[test]
    fn mirrored_traces_sum_to_zero_and_b_is_interpolated() {
        let a = [step(0.1, -1.0), step(0.2, -2.0)];
        let b = [step(0.05, 0.5), step(0.2, 2.0)];
        let rows = z_trace_rows(&a, &b);
        assert_eq!(rows[0], vec![0.0; 4], "the flat start");
        assert_eq!(rows[1], vec![0.1, -1.0, 1.0, 0.0]);
        assert_eq!(rows[2], vec![0.2, -2.0, 2.0, 0.0]);
    }

    #[test]
    fn the_csv_names_each_series_and_keeps_failed_points() {
        let plan = PaperStudy::StepOut.plan(StudySize::Quick);
        let rec = |i: usize, v: Option<f64>, status: &str| PointRecord {
            index: i,
            values: plan.points[i].values.clone(),
            velocity: v,
            l_star: Some(0.1),
            m_n: Some(12.0),
            f_n: Some(3.0),
            steps: 5,
            newton_iterations: 10,
            wall_time_s: 1.0,
            status: status.into(),
            stopped_at_s: None,
            self_intersection_from_s: None,
            ..PointRecord::new(i, Vec::new())
        };
        let mut with_error = rec(0, Some(-2.0), "ok");
        with_error.velocity_error = Some(0.0456789);
        let records = [with_error, rec(1, None, "Newton failed, t = 1")];
        let csv = study_csv(PaperStudy::StepOut, &plan, &records);
        let lines: Vec<&str> = csv.lines().collect();
        assert!(lines[0].starts_with("index,series,omega_rad_s,field_N_per_mmA,velocity_mm_s"));
        assert!(lines[1].contains("M_n = 12.000"), "{}", lines[1]);
        assert!(
            lines[2].ends_with(",\"Newton failed, t = 1\""),
            "{}",
            lines[2]
        );
        let md = study_markdown(PaperStudy::StepOut, &plan, &records);
        assert!(md.contains("no peak inside it"), "{md}");
        // the L* study sweeps `l_star` by name: one column of it, not two
        let l_plan = PaperStudy::MagneticLength.plan(StudySize::Quick);
        let l_rec = PointRecord {
            values: l_plan.points[0].values.clone(),
            ..rec(0, Some(-1.0), "ok")
        };
        let l_csv = study_csv(PaperStudy::MagneticLength, &l_plan, &[l_rec]);
        let l_lines: Vec<&str> = l_csv.lines().collect();
        let columns: Vec<&str> = l_lines[0].split(',').collect();
        assert_eq!(
            columns.iter().filter(|c| **c == "l_star").count(),
            1,
            "{l_csv}"
        );
        assert!(columns.contains(&"m_n"), "{l_csv}");
        // the row's fields, commas inside the quoted series label not counted
        let fields = 1 + l_lines[1]
            .split('"')
            .step_by(2)
            .map(|outside| outside.matches(',').count())
            .sum::<usize>();
        assert_eq!(fields, columns.len(), "{l_csv}");
        // every V with its error bar, a failed point with neither
        assert!(md.contains("| -2.0000 | 0.0457 |"), "{md}");
        assert!(md.contains("| — | — |"), "{md}");
        // and the plot draws the bar from V − e to V + e
        let plot = study_plot(PaperStudy::StepOut, &plan, &records);
        let bars: Vec<&Series> = plot
            .series
            .iter()
            .filter(|s| s.style == Style::ErrorBars)
            .collect();
        assert!(bars.iter().any(|s| s.points
            == [
                (records[0].values[0], -2.0456789),
                (records[0].values[0], -1.9543211)
            ]));
    }
}
