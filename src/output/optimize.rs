//! The files of a design optimisation ([`crate::campaign::optimize`]) in its directory:
//! - `optimize.json`: the manifest (the preset file and its text, the `--set` overrides, the
//!   search's definition without its budget), which a resumed run or a shard must match;
//! - `screen/points/point-NNNNN.json` and `accurate/points/point-NNNNN.json`: one file per
//!   evaluation, written as it finishes, from which an interrupted search is replayed;
//! - `history.csv`: every evaluation in the search's order (level, generation, parameters,
//!   objective and its error, V and its error, feasibility, the re-run's verdict, wall time,
//!   status);
//! - `best.toml`: the incumbent as a runnable preset; `summary.json`: the start design, the
//!   best one, the counts and the stop; `optimize.png`: the objective against the evaluation.

use super::atomic::write_atomic;
use super::json::write_json;
use super::param_sweep::{read_points, write_point};
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::sweep::{number_cell, text_cell};
use super::OutputError;
use crate::campaign::optimize::{Evaluation, Known, Level, Outcome, Problem, Verdict};
use crate::campaign::param_sweep::PointRecord;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What defines an optimisation: a resumed run or a shard must have the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The preset file as given, and its text when the search started.
    pub preset: String,
    pub preset_text: String,
    /// The `--set` overrides applied to every candidate.
    pub set: Vec<String>,
    pub problem: Problem,
}

/// The manifest's path in `dir`.
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("optimize.json")
}

/// Reads `dir`'s manifest, `None` when there is none.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, OutputError> {
    super::json::read_json_if_exists(&manifest_path(dir))
}

/// Writes the manifest (atomically), creating `dir`.
pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), OutputError> {
    super::atomic::create_dir(dir)?;
    write_json(&manifest_path(dir), m)
}

/// The directory of a level's point files.
fn level_dir(dir: &Path, level: Level) -> PathBuf {
    dir.join(level.as_str())
}

/// Writes one evaluation's point file (atomically).
pub fn write_evaluation(dir: &Path, level: Level, p: &PointRecord) -> Result<(), OutputError> {
    write_point(&level_dir(dir, level), p)
}

/// Every recorded evaluation of `dir`.
pub fn read_known(dir: &Path) -> Result<Known, OutputError> {
    let mut known = Known::new();
    for level in [Level::Screen, Level::Accurate] {
        for p in read_points(&level_dir(dir, level))? {
            known.insert((level, p.index), p);
        }
    }
    Ok(known)
}

/// The text of `history.csv`.
pub fn history_csv(problem: &Problem, outcome: &Outcome) -> String {
    let mut header: Vec<String> = ["evaluation", "level", "generation", "index"]
        .map(String::from)
        .to_vec();
    header.extend(problem.parameters.iter().map(|p| p.key.clone()));
    let objective = problem.objective.as_str().replace('-', "_");
    header.extend([
        objective.clone(),
        format!("{objective}_error"),
        "velocity_mm_s".into(),
        "velocity_error_mm_s".into(),
        "feasible".into(),
        "verdict".into(),
        "best_so_far".into(),
        "wall_time_s".into(),
        "status".into(),
    ]);
    let mut text = header.join(",") + "\n";
    let mut best: Option<f64> = None;
    for (i, e) in outcome.evaluations.iter().enumerate() {
        if matches!(e.verdict, Some(Verdict::Start | Verdict::Improvement)) && e.objective.is_some()
        {
            best = e.objective;
        }
        let mut cells = vec![
            i.to_string(),
            e.level.as_str().into(),
            e.generation.map_or_else(String::new, |g| g.to_string()),
            e.record.index.to_string(),
        ];
        cells.extend(e.record.values.iter().map(|v| number_cell(Some(*v))));
        cells.extend([
            number_cell(e.objective),
            number_cell(e.objective_error),
            number_cell(e.record.velocity),
            number_cell(e.record.velocity_error),
            e.infeasible.is_none().to_string(),
            e.verdict.map_or_else(String::new, |v| v.as_str().into()),
            number_cell(best),
            number_cell(Some(e.record.wall_time_s)),
            text_cell(e.infeasible.as_deref().unwrap_or(&e.record.status)),
        ]);
        text += &(cells.join(",") + "\n");
    }
    text
}

/// The objective against the evaluation: screened candidates as markers (the feasible ones),
/// accurate re-runs with their error bars, and the incumbent's accurate value as a line.
pub fn optimize_plot(name: &str, problem: &Problem, outcome: &Outcome) -> Plot {
    let unit = problem.objective.unit();
    let mut plot = Plot::new(
        format!(
            "{name}: {} over {} evaluations (seed {})",
            problem.objective.as_str(),
            outcome.evaluations.len(),
            problem.seed
        ),
        "evaluation",
        format!("{} ({unit})", problem.objective.as_str()),
    );
    let at = |level: Level| -> Vec<(f64, &Evaluation)> {
        outcome
            .evaluations
            .iter()
            .enumerate()
            .filter(|(_, e)| e.level == level)
            .map(|(i, e)| (i as f64, e))
            .collect()
    };
    let screened: Vec<(f64, f64)> = at(Level::Screen)
        .iter()
        .filter_map(|(x, e)| Some((*x, e.objective?)))
        .collect();
    let accurate: Vec<(f64, f64, f64)> = at(Level::Accurate)
        .iter()
        .filter_map(|(x, e)| Some((*x, e.objective?, e.objective_error.unwrap_or(0.0))))
        .collect();
    let mut best_line = Vec::new();
    let mut best: Option<f64> = None;
    for (i, e) in outcome.evaluations.iter().enumerate() {
        if matches!(e.verdict, Some(Verdict::Start | Verdict::Improvement)) {
            if let Some(o) = e.objective {
                if let Some(b) = best {
                    best_line.push((i as f64, b));
                }
                best = Some(o);
            }
        }
        if let Some(b) = best {
            best_line.push((i as f64, b));
        }
    }
    plot.series
        .push(Series::markers("screened candidates", screened, 0));
    plot.series.push(Series::markers(
        "accurate re-runs",
        accurate.iter().map(|&(x, y, _)| (x, y)).collect(),
        1,
    ));
    plot.series
        .push(Series::error_bars("their error estimates", &accurate, 1));
    plot.series
        .push(Series::line("best so far (accurate)", best_line, 2));
    plot.legend = plot.quietest_corner(&[
        LegendCorner::LowerRight,
        LegendCorner::UpperLeft,
        LegendCorner::LowerLeft,
        LegendCorner::UpperRight,
    ]);
    plot
}

/// One design in the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Design {
    pub values: Vec<f64>,
    pub objective: Option<f64>,
    pub objective_error: Option<f64>,
    pub velocity_mm_s: Option<f64>,
    pub velocity_error_mm_s: Option<f64>,
}

impl Design {
    fn of(e: &Evaluation) -> Design {
        Design {
            values: e.record.values.clone(),
            objective: e.objective,
            objective_error: e.objective_error,
            velocity_mm_s: e.record.velocity,
            velocity_error_mm_s: e.record.velocity_error,
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub name: String,
    pub objective: String,
    pub objective_unit: String,
    pub parameters: Vec<String>,
    pub seed: u64,
    pub population: usize,
    pub budget: usize,
    pub generations: usize,
    pub stop: crate::campaign::optimize::Stop,
    pub screened_evaluations: usize,
    pub accurate_evaluations: usize,
    pub infeasible_evaluations: usize,
    /// The counted improvements (accurate re-runs beyond both error estimates).
    pub improvements: usize,
    pub start: Option<Design>,
    pub best: Option<Design>,
    /// best / start objective.
    pub ratio: Option<f64>,
    /// The search distribution's mean and spread at the end (parameters' units).
    pub mean: Vec<f64>,
    pub spread: Vec<f64>,
    /// The evaluations' own wall times added up (s), and this invocation's wall time (s).
    pub evaluations_wall_time_s: f64,
    pub wall_time_s: f64,
}

/// The summary of an outcome.
pub fn summary(
    name: &str,
    problem: &Problem,
    budget: usize,
    outcome: &Outcome,
    wall_time_s: f64,
) -> Summary {
    let count = |level: Level| {
        outcome
            .evaluations
            .iter()
            .filter(|e| e.level == level)
            .count()
    };
    let start = outcome.start.map(|i| Design::of(&outcome.evaluations[i]));
    let best = outcome.best.map(|i| Design::of(&outcome.evaluations[i]));
    let ratio = match (&start, &best) {
        (Some(s), Some(b)) => b.objective.zip(s.objective).map(|(b, s)| b / s),
        _ => None,
    };
    Summary {
        name: name.into(),
        objective: problem.objective.as_str().into(),
        objective_unit: problem.objective.unit().into(),
        parameters: problem.parameters.iter().map(|p| p.key.clone()).collect(),
        seed: problem.seed,
        population: problem.lambda(),
        budget,
        generations: outcome.generations,
        stop: outcome.stop,
        screened_evaluations: count(Level::Screen),
        accurate_evaluations: count(Level::Accurate),
        infeasible_evaluations: outcome
            .evaluations
            .iter()
            .filter(|e| e.infeasible.is_some())
            .count(),
        improvements: outcome
            .evaluations
            .iter()
            .filter(|e| e.verdict == Some(Verdict::Improvement))
            .count(),
        start,
        best,
        ratio,
        mean: outcome.mean.clone(),
        spread: outcome.spread.clone(),
        evaluations_wall_time_s: outcome
            .evaluations
            .iter()
            .map(|e| e.record.wall_time_s)
            .sum(),
        wall_time_s,
    }
}

/// Writes `history.csv`, `summary.json`, `optimize.png` and (with an incumbent) `best.toml`,
/// the latter being `best_preset`'s text; returns the paths written.
pub fn write_outputs(
    dir: &Path,
    name: &str,
    problem: &Problem,
    outcome: &Outcome,
    summary: &Summary,
    best_preset: Option<&str>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut written = Vec::new();
    let csv = dir.join("history.csv");
    write_atomic(&csv, history_csv(problem, outcome).as_bytes())?;
    written.push(csv);
    let json = dir.join("summary.json");
    write_json(&json, summary)?;
    written.push(json);
    let png = dir.join("optimize.png");
    write_png(&optimize_plot(name, problem, outcome), &png)?;
    written.push(png);
    if let Some(text) = best_preset {
        let toml = dir.join("best.toml");
        write_atomic(&toml, text.as_bytes())?;
        written.push(toml);
    }
    Ok(written)
}
