//! The files of a parameter sweep ([`crate::campaign::param_sweep`]) in its directory:
//! - `sweep.json`: the manifest (the preset file and its text, the `--set` overrides, the
//!   axes), which a resumed run or a shard merge must match;
//! - `points/point-NNNNN.json`: one file per finished point, written as it finishes, so an
//!   interrupted sweep resumes where it stopped;
//! - `sweep.csv` (parameters, velocity, L*, M_n, F_n, steps, Newton iterations, wall time,
//!   status, one row per point by index) and `sweep.png` (velocity against the first
//!   parameter, one curve per combination of the others), rewritten from the point files.

use super::atomic::{create_dir, write_atomic};
use super::json::write_json;
use super::plot::{write_png, Plot, Series};
use super::sweep::{emptiest_corner, number_cell, text_cell};
use super::OutputError;
use crate::campaign::param_sweep::{Grid, PointRecord};
use crate::preset::swimmer::swimmer_fields;
use crate::preset::{doc_key, field_doc};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What defines a sweep: a resumed run or a merged shard must have the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The preset file as given, and its text when the sweep started.
    pub preset: String,
    pub preset_text: String,
    /// The `--set` overrides applied to every point.
    pub set: Vec<String>,
    pub grid: Grid,
    /// `--periods`: the oscillation periods of every point (`None`: the preset's durations).
    #[serde(default)]
    pub periods: Option<usize>,
    /// `--converge`: the relative tolerance on V that stops a point early.
    #[serde(default)]
    pub converge: Option<f64>,
}

fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> OutputError + 'a {
    move |source| OutputError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

fn data(path: &Path, message: impl ToString) -> OutputError {
    OutputError::Data {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// The manifest's path in `dir`.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("sweep.json")
}

/// The point file of `index` in `dir`.
pub fn point_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("points").join(format!("point-{index:05}.json"))
}

/// Reads `dir`'s manifest, `None` when there is none.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, OutputError> {
    super::json::read_json_if_exists(&manifest_path(dir))
}

/// Writes the manifest (atomically).
pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), OutputError> {
    create_dir(dir)?;
    write_json(&manifest_path(dir), m)
}

/// Writes one point's file (atomically).
pub fn write_point(dir: &Path, p: &PointRecord) -> Result<(), OutputError> {
    write_json(&point_path(dir, p.index), p)
}

/// Every point file of `dir`, by index.
pub fn read_points(dir: &Path) -> Result<Vec<PointRecord>, OutputError> {
    let points = dir.join("points");
    if !points.exists() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&points).map_err(io("list", &points))? {
        let path = entry.map_err(io("list", &points))?.path();
        let is_point = path.extension().is_some_and(|e| e == "json")
            && path
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("point-"));
        if !is_point {
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(io("read", &path))?;
        out.push(serde_json::from_str::<PointRecord>(&text).map_err(|e| data(&path, e))?);
    }
    out.sort_by_key(|p| p.index);
    Ok(out)
}

/// The text of `sweep.csv`: `index`, one column per swept key, then the results.
pub fn sweep_csv(grid: &Grid, points: &[PointRecord]) -> String {
    let mut header = vec!["index".to_string()];
    header.extend(grid.axes.iter().map(|a| a.key.clone()));
    header.extend(RESULT_COLUMNS.map(String::from));
    let mut text = header.join(",") + "\n";
    for p in points {
        let mut cells = vec![p.index.to_string()];
        cells.extend(p.values.iter().map(|v| number_cell(Some(*v))));
        cells.extend(result_cells(p));
        text += &(cells.join(",") + "\n");
    }
    text
}

/// The columns after a point's values, in sweep and study tables.
pub const RESULT_COLUMNS: [&str; 10] = [
    "velocity_mm_s",
    "velocity_error_mm_s",
    "l_star",
    "m_n",
    "f_n",
    "steps",
    "newton_iterations",
    "self_intersection_from_s",
    "wall_time_s",
    "status",
];

/// A point's cells under [`RESULT_COLUMNS`].
pub fn result_cells(p: &PointRecord) -> [String; 10] {
    [
        number_cell(p.velocity),
        number_cell(p.velocity_error),
        number_cell(p.l_star),
        number_cell(p.m_n),
        number_cell(p.f_n),
        p.steps.to_string(),
        p.newton_iterations.to_string(),
        number_cell(p.self_intersection_from_s),
        number_cell(Some(p.wall_time_s)),
        text_cell(&p.status),
    ]
}

/// The error bar `(x, V, e)` of a point at abscissa `x`: `None` without a velocity or an
/// error estimate.
pub(super) fn error_bar(x: f64, p: &PointRecord) -> Option<(f64, f64, f64)> {
    Some((x, p.velocity?, p.velocity_error?))
}

/// The caption's design numbers (Eq. 42) over the points: M_n (1/mm; one value when the
/// sweep does not change it) and the range of F_n (∝ ω), then the periods each point ran when
/// they are the same for all; empty without any.
pub(super) fn numbers_caption(points: &[PointRecord], periods: Option<usize>) -> String {
    let range = |values: Vec<f64>| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    };
    let m = range(points.iter().filter_map(|p| p.m_n).collect());
    let f = range(points.iter().filter_map(|p| p.f_n).collect());
    // three significant digits: the caption has room for little
    let sig = |x: f64| {
        let decimals = (2 - x.abs().max(1e-300).log10().floor() as i32).clamp(0, 12) as usize;
        format!("{x:.decimals$}")
    };
    let text = |name: &str, unit: &str, (lo, hi): (f64, f64)| {
        if (hi - lo).abs() <= 1e-9 * hi.abs() {
            format!("{name} = {}{unit}", sig(lo))
        } else {
            format!("{name} = {}–{}{unit}", sig(lo), sig(hi))
        }
    };
    let mut parts = Vec::new();
    if let (Some(m), Some(f)) = (m, f) {
        parts.push(text("M_n", " 1/mm", m));
        parts.push(text("F_n", "", f));
    }
    parts.extend(periods.map(|n| format!("{n} periods a point")));
    if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join(", "))
    }
}

/// V against the first axis: one curve per combination of the other axes' values.
pub fn sweep_plot(name: &str, grid: &Grid, points: &[PointRecord]) -> Plot {
    let first = &grid.axes[0];
    let unit = field_doc(swimmer_fields(), &doc_key(&first.key))
        .map(|d| d.unit)
        .filter(|u| !u.is_empty())
        .map_or_else(String::new, |u| format!(" ({u})"));
    let mut plot = Plot::new(
        format!(
            "{name}: swimming velocity against {}{}",
            first.key,
            numbers_caption(points, None)
        ),
        format!("{}{unit}", first.key),
        "swimming velocity V = dz/dt (mm/s)",
    );
    plot.log_x = first.log;
    // one curve per combination of the other axes' values (`rest`)
    struct Curve {
        rest: Vec<f64>,
        points: Vec<(f64, f64)>,
        bars: Vec<(f64, f64, f64)>,
    }
    let mut curves: Vec<Curve> = Vec::new();
    for p in points {
        let (Some(v), Some(&x)) = (p.velocity, p.values.first()) else {
            continue;
        };
        let rest = &p.values[1..];
        let i = curves
            .iter()
            .position(|c| c.rest == rest)
            .unwrap_or_else(|| {
                curves.push(Curve {
                    rest: rest.to_vec(),
                    points: Vec::new(),
                    bars: Vec::new(),
                });
                curves.len() - 1
            });
        curves[i].points.push((x, v));
        curves[i].bars.extend(error_bar(x, p));
    }
    let all: Vec<(f64, f64)> = curves
        .iter()
        .flat_map(|c| c.points.iter().copied())
        .collect();
    for (i, c) in curves.into_iter().enumerate() {
        let (rest, mut pts, bars) = (c.rest, c.points, c.bars);
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let label = if rest.is_empty() {
            "V".to_string()
        } else {
            grid.axes[1..]
                .iter()
                .zip(&rest)
                .map(|(a, v)| format!("{} = {v}", a.key))
                .collect::<Vec<_>>()
                .join(", ")
        };
        plot.series
            .push(Series::line(label.clone(), pts.clone(), i));
        plot.series.push(Series::markers(String::new(), pts, i));
        plot.series
            .push(Series::error_bars(String::new(), &bars, i));
    }
    plot.legend = emptiest_corner(&all);
    plot
}

/// Rewrites `sweep.csv` and `sweep.png` in `dir` from `points`; their paths.
pub fn write_tables(
    dir: &Path,
    name: &str,
    grid: &Grid,
    points: &[PointRecord],
) -> Result<(PathBuf, PathBuf), OutputError> {
    let csv = dir.join("sweep.csv");
    let png = dir.join("sweep.png");
    write_atomic(&csv, sweep_csv(grid, points).as_bytes())?;
    write_png(&sweep_plot(name, grid, points), &png)?;
    Ok((csv, png))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::param_sweep::Axis;

    fn record(index: usize, values: Vec<f64>, v: Option<f64>, status: &str) -> PointRecord {
        PointRecord {
            index,
            values,
            velocity: v,
            l_star: Some(0.1),
            m_n: Some(100.0),
            f_n: Some(20.0),
            steps: 10,
            newton_iterations: 30,
            wall_time_s: 1.5,
            status: status.into(),
            stopped_at_s: None,
            self_intersection_from_s: None,
            ..PointRecord::new(index, Vec::new())
        }
    }

    #[test]
    fn points_written_one_by_one_read_back_by_index() {
        let dir = std::env::temp_dir().join(format!("magswim-psweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let grid = Grid {
            axes: vec![Axis::range("protocol.period", 0.02, 0.04, 2, false).unwrap()],
        };
        let m = Manifest {
            preset: "p.toml".into(),
            preset_text: "name = \"p\"".into(),
            set: vec![],
            grid: grid.clone(),
            periods: None,
            converge: None,
        };
        write_manifest(&dir, &m).unwrap();
        assert_eq!(read_manifest(&dir).unwrap(), Some(m));
        let b = record(1, vec![0.04], None, "Newton did not converge, at t = 1 s");
        let a = record(0, vec![0.02], Some(-5.0), "ok");
        write_point(&dir, &b).unwrap();
        write_point(&dir, &a).unwrap();
        let back = read_points(&dir).unwrap();
        assert_eq!(back, [a, b]);
        let csv = sweep_csv(&grid, &back);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "index,protocol.period,velocity_mm_s,velocity_error_mm_s,l_star,m_n,f_n,steps,newton_iterations,self_intersection_from_s,wall_time_s,status"
        );
        assert_eq!(lines[1], "0,0.02,-5.0,,0.1,100.0,20.0,10,30,,1.5,ok");
        assert!(
            lines[2].ends_with(",\"Newton did not converge, at t = 1 s\""),
            "{}",
            lines[2]
        );
        let (_, png) = write_tables(&dir, "p", &grid, &back).unwrap();
        assert!(std::fs::read(png).unwrap().starts_with(b"\x89PNG"));
    }
}
