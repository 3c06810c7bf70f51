//! Design optimisation: the swimmer preset's fields that maximise an objective (|V|, |V|/b,
//! body lengths a period) within their ranges and the constraints, searched by CMA-ES
//! ([`crate::numerics::cmaes`]) through the campaign runner.
//!
//! Two accuracy levels, because an evaluation is a whole swimmer run:
//! - **screen**: every candidate, the preset cut to its skipped periods plus
//!   [`Problem::screen_periods`] fitted ones (resolution unchanged), no error estimate. The
//!   search ranks candidates by these values alone (CMA-ES uses only ranks, so a bias the
//!   candidates share does not mislead it).
//! - **accurate**: the preset as given (all its periods) with its velocity error estimate
//!   ([`crate::scene::velocity_error`]). The start design is run at both levels; after each
//!   generation, its best screened candidate is re-run accurately when it screens better than
//!   the incumbent, and it takes the incumbent's place only when its accurate objective
//!   exceeds the incumbent's by more than the two error estimates together
//!   (`a − e_a > b + e_b`): a step inside the error bars is not counted as an improvement.
//!
//! Evaluations are known by level and index (screen: 0 the start design, then `1 + gλ + i` for
//! member `i` of generation `g`; accurate: 0 the start, `g + 1` the re-run after generation
//! `g`), so the search is replayed from recorded evaluations: a resumed run takes every
//! recorded value instead of running it and continues exactly as an uninterrupted run with
//! the same seed would, and a shard runs its part of the first generation that is incomplete.

use super::param_sweep::{Axis, Grid, PointDef, PointRecord, SweepOptions};
use super::runner::Jobs;
use crate::numerics::cmaes::{Cmaes, CmaesError};
use crate::preset::swimmer::swimmer_fields;
use crate::preset::{apply_overrides, doc_key, field_doc, Preset};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What is maximised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// |V| (mm/s).
    Speed,
    /// |V| / b (mm/s per N/(mm·A)): speed for the field spent.
    SpeedPerField,
    /// |V| T / L: body lengths swum per field period.
    BodyLengthsPerPeriod,
    /// η = P_tow / P̄: the power to tow the mean shape at V over the mean power spent on the
    /// fluid ([`crate::scene::efficiency`]).
    Efficiency,
}

impl Objective {
    pub const ALL: [Objective; 4] = [
        Objective::Speed,
        Objective::SpeedPerField,
        Objective::BodyLengthsPerPeriod,
        Objective::Efficiency,
    ];

    /// The name on the command line and in the files.
    pub fn as_str(self) -> &'static str {
        match self {
            Objective::Speed => "speed",
            Objective::SpeedPerField => "speed-per-field",
            Objective::BodyLengthsPerPeriod => "body-lengths-per-period",
            Objective::Efficiency => "efficiency",
        }
    }

    pub fn parse(text: &str) -> Option<Objective> {
        Objective::ALL.into_iter().find(|o| o.as_str() == text)
    }

    /// The objective's unit, for labels.
    pub fn unit(self) -> &'static str {
        match self {
            Objective::Speed => "mm/s",
            Objective::SpeedPerField => "mm/s per N/(mm·A)",
            Objective::BodyLengthsPerPeriod => "body lengths per period",
            Objective::Efficiency => "dimensionless",
        }
    }

    /// The factor that turns |V| (mm/s) into this objective for a measured point: 1, 1/b,
    /// T/L or η/|V|; `None` when the point lacks what it needs (no oscillation, b = 0, no
    /// efficiency).
    fn scale(self, p: &PointRecord) -> Option<f64> {
        let s = match self {
            Objective::Speed => 1.0,
            Objective::SpeedPerField => 1.0 / p.field?,
            Objective::BodyLengthsPerPeriod => p.period_s? / p.body_length_mm?,
            Objective::Efficiency => p.efficiency? / p.velocity?.abs(),
        };
        s.is_finite().then_some(s)
    }

    /// The objective of a measured point and its error from V's error estimate e: e times
    /// the scale, and for the efficiency, whose towing power goes as V², 2e/|V| of it (the
    /// mean power's own error is not estimated). `None` without a velocity.
    pub fn of(self, p: &PointRecord) -> Option<(f64, Option<f64>)> {
        let scale = self.scale(p)?;
        let v = p.velocity?;
        let order = if self == Objective::Efficiency {
            2.0
        } else {
            1.0
        };
        Some((v.abs() * scale, p.velocity_error.map(|e| order * e * scale)))
    }
}

/// A varied preset field and its range (in the field's unit).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    pub key: String,
    pub lower: f64,
    pub upper: f64,
}

/// Which side of a bound a field must stay.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    AtMost,
    AtLeast,
}

/// The measured quantity a bound may name instead of a preset field: the stroke amplitude
/// (mm, [`PointRecord::stroke_mm`]), checked after the candidate ran.
pub const STROKE: &str = "stroke";

/// A bound on any preset field of a candidate (`KEY<=X` or `KEY>=X`), checked before it runs,
/// or on its stroke amplitude ([`STROKE`], mm), checked after.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldBound {
    pub key: String,
    pub side: Side,
    pub value: f64,
}

impl FieldBound {
    /// `KEY<=X` or `KEY>=X`.
    pub fn parse(text: &str) -> Result<FieldBound, ProblemError> {
        let bad = || {
            problem_error(
                "--constraint",
                "KEY<=X or KEY>=X with a swimmer preset key (or stroke, the stroke amplitude in \
                 mm) and a finite number",
                format!("'{text}'"),
            )
        };
        let (key, side, value) = if let Some((k, v)) = text.split_once("<=") {
            (k, Side::AtMost, v)
        } else if let Some((k, v)) = text.split_once(">=") {
            (k, Side::AtLeast, v)
        } else {
            return Err(bad());
        };
        let value: f64 = value.trim().parse().map_err(|_| bad())?;
        let key = key.trim().to_string();
        let known = key == STROKE || field_doc(swimmer_fields(), &doc_key(&key)).is_some();
        if !value.is_finite() || !known {
            return Err(bad());
        }
        Ok(FieldBound { key, side, value })
    }

    /// Whether `value` keeps the bound.
    pub fn holds(&self, value: f64) -> bool {
        match self.side {
            Side::AtMost => value <= self.value,
            Side::AtLeast => value >= self.value,
        }
    }

    pub fn describe(&self) -> String {
        let op = match self.side {
            Side::AtMost => "<=",
            Side::AtLeast => ">=",
        };
        format!("{}{op}{}", self.key, self.value)
    }
}

/// An invalid optimisation definition: the argument, what it allows, and what it got.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("'{arg}' must be {allowed}, got {got}")]
pub struct ProblemError {
    pub arg: String,
    pub allowed: String,
    pub got: String,
}

fn problem_error(arg: &str, allowed: impl Into<String>, got: impl ToString) -> ProblemError {
    ProblemError {
        arg: arg.into(),
        allowed: allowed.into(),
        got: got.to_string(),
    }
}

/// Most parameters one optimisation may vary.
pub const MAX_PARAMETERS: usize = 20;
/// Most screened evaluations one optimisation may ask for.
pub const MAX_BUDGET: usize = 100_000;

/// What an optimisation searches: everything but its budget, so that a run can be resumed
/// with a larger one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    pub parameters: Vec<Parameter>,
    pub objective: Objective,
    pub constraints: Vec<FieldBound>,
    /// Whether a candidate whose parts pass through each other is infeasible (there is no
    /// contact model: its V is not physical). Default true.
    pub no_self_intersection: bool,
    pub seed: u64,
    /// λ, candidates per generation (`None`: 4 + ⌊3 ln n⌋).
    pub population: Option<usize>,
    /// The initial step size as a fraction of each range.
    pub sigma: f64,
    /// Periods fitted after the skipped ones at the screening level.
    pub screen_periods: usize,
}

impl Problem {
    /// Checks the parameters (known keys, each once, finite ranges with lower < upper), the
    /// step size, the population and the screening periods.
    pub fn validate(&self) -> Result<(), ProblemError> {
        if self.parameters.is_empty() {
            return Err(problem_error("--vary", "given at least once", "none"));
        }
        if self.parameters.len() > MAX_PARAMETERS {
            return Err(problem_error(
                "--vary",
                format!("given at most {MAX_PARAMETERS} times"),
                self.parameters.len(),
            ));
        }
        for (i, p) in self.parameters.iter().enumerate() {
            if field_doc(swimmer_fields(), &doc_key(&p.key)).is_none() {
                return Err(problem_error(
                    "--vary",
                    "KEY=LO:HI with a swimmer preset field (see docs/presets.md)",
                    format!("'{}'", p.key),
                ));
            }
            if !(p.lower.is_finite() && p.upper.is_finite() && p.lower < p.upper) {
                return Err(problem_error(
                    &format!("--vary {}", p.key),
                    "a range LO:HI of finite numbers with LO < HI",
                    format!("{}:{}", p.lower, p.upper),
                ));
            }
            if self.parameters[..i].iter().any(|q| q.key == p.key) {
                return Err(problem_error(
                    "--vary",
                    "each key once",
                    format!("'{}' twice", p.key),
                ));
            }
        }
        if !(self.sigma > 0.0 && self.sigma <= 1.0) {
            return Err(problem_error(
                "--sigma",
                "a fraction of each range in (0, 1]",
                self.sigma,
            ));
        }
        if let Some(l) = self.population {
            if !(2..=1000).contains(&l) {
                return Err(problem_error("--population", "in 2..=1000", l));
            }
        }
        if !(1..=1000).contains(&self.screen_periods) {
            return Err(problem_error(
                "--screen-periods",
                "in 1..=1000",
                self.screen_periods,
            ));
        }
        Ok(())
    }

    /// λ.
    pub fn lambda(&self) -> usize {
        self.population
            .unwrap_or_else(|| crate::numerics::cmaes::default_population(self.parameters.len()))
    }

    /// Generations a budget of screened evaluations allows (the start design's counts).
    pub fn generations(&self, budget: usize) -> usize {
        budget.saturating_sub(1) / self.lambda()
    }

    /// The parameters' values from the search's unit cube.
    fn to_values(&self, unit: &[f64]) -> Vec<f64> {
        self.parameters
            .iter()
            .zip(unit)
            .map(|(p, u)| p.lower + (p.upper - p.lower) * u)
            .collect()
    }

    /// The run of point `index` at `values`: the `--set` overrides (integers for integer
    /// fields, exact floats otherwise).
    pub fn def(&self, index: usize, values: &[f64]) -> PointDef {
        let grid = Grid {
            axes: self
                .parameters
                .iter()
                .zip(values)
                .map(|(p, &v)| Axis {
                    key: p.key.clone(),
                    values: vec![v],
                    log: false,
                })
                .collect(),
        };
        PointDef {
            index,
            ..grid.def(0)
        }
    }
}

/// The accuracy at which a candidate is evaluated (the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    Screen,
    Accurate,
}

impl Level {
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Screen => "screen",
            Level::Accurate => "accurate",
        }
    }
}

/// What an accurate re-run concluded against the incumbent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The start design, the first incumbent.
    Start,
    /// Better by more than the two error estimates: the new incumbent.
    Improvement,
    /// Better, but within the error estimates: not counted.
    WithinErrors,
    /// No better.
    NoBetter,
    /// Infeasible or failed at the accurate level.
    Failed,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Start => "start",
            Verdict::Improvement => "improvement",
            Verdict::WithinErrors => "within the error estimates",
            Verdict::NoBetter => "no better",
            Verdict::Failed => "failed",
        }
    }
}

/// One evaluation of the search, as the history lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    pub level: Level,
    /// The generation whose candidate it is; `None` for the start design.
    pub generation: Option<usize>,
    pub record: PointRecord,
    /// The objective and its error (accurate level), `None` when infeasible or failed.
    pub objective: Option<f64>,
    pub objective_error: Option<f64>,
    /// Why it is infeasible (a constraint, a failed run), `None` when feasible.
    pub infeasible: Option<String>,
    /// For accurate re-runs, what they concluded.
    pub verdict: Option<Verdict>,
}

/// Why a search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// The budget of screened evaluations is spent.
    Budget,
    /// The search's spread fell below [`CONVERGED_SPREAD`] of every range.
    Converged,
    /// A shard ran its part; other parts (or the next generation) remain.
    ShardDone,
}

/// The spread (σ √C_ii as a fraction of the range) below which every parameter counts as
/// settled: the search then resolves differences far below any range a designer sets.
pub const CONVERGED_SPREAD: f64 = 1e-3;

/// The outcome of a search so far.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// Every evaluation in the order the search made them.
    pub evaluations: Vec<Evaluation>,
    /// The index in `evaluations` of the start design's accurate run and of the incumbent
    /// (the best accurate design, counted by the rule of the module docs).
    pub start: Option<usize>,
    pub best: Option<usize>,
    pub generations: usize,
    pub stop: Stop,
    /// The search distribution's mean and spread at the end (in the parameters' units).
    pub mean: Vec<f64>,
    pub spread: Vec<f64>,
}

/// Why a search could not go on.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("the search cannot start: {0}")]
    Start(#[from] CmaesError),
    #[error(
        "recorded {level} evaluation {index} was made at {recorded:?}, but the search asks for \
         {asked:?} there: the directory holds another search (another magswim version?)"
    )]
    Mismatch {
        level: &'static str,
        index: usize,
        recorded: Vec<f64>,
        asked: Vec<f64>,
    },
    #[error("{0}")]
    Run(String),
}

impl OptimizeError {
    /// Whether the user's input is at fault (exit code 2): a bad definition, or a directory
    /// holding another search.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            OptimizeError::Problem(_) | OptimizeError::Start(_) | OptimizeError::Mismatch { .. }
        )
    }
}

/// Runs candidates at a level and returns their records (recording them is the caller's:
/// a resumed search must find them); `Err` stops the search.
pub type Evaluate<'a> =
    dyn FnMut(Level, &[PointDef]) -> Result<Vec<PointRecord>, OptimizeError> + 'a;

/// The recorded evaluations by level and index.
pub type Known = BTreeMap<(Level, usize), PointRecord>;

/// The search state a generation updates.
struct Search<'a> {
    problem: &'a Problem,
    base: &'a toml::Table,
    known: &'a Known,
    evaluate: &'a mut Evaluate<'a>,
    shard: Option<(usize, usize)>,
    evaluations: Vec<Evaluation>,
    start: Option<usize>,
    best: Option<usize>,
    /// The incumbent's screened objective: what a candidate must screen above to be re-run.
    best_screen: Option<f64>,
}

/// How much of a search one invocation runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// Screened evaluations in all, the start design's included.
    pub budget: usize,
    /// `Some((k, n))`: only the `k`-th of `n` slices of the first incomplete generation's
    /// missing candidates (member `i` with `i mod n = k − 1`; an accurate re-run by shard 1),
    /// then stop ([`Stop::ShardDone`]).
    pub shard: Option<(usize, usize)>,
}

/// Searches `problem` from `start` (the preset's values, in the parameters' units) on the
/// swimmer preset table `base`, as far as `schedule` says. Recorded evaluations (`known`)
/// are taken as they are; the rest go to `evaluate`. `on_generation` sees the outcome after
/// every generation.
pub fn search<'a>(
    problem: &'a Problem,
    base: &'a toml::Table,
    start: &[f64],
    schedule: Schedule,
    known: &'a Known,
    evaluate: &'a mut Evaluate<'a>,
    on_generation: &mut dyn FnMut(&Outcome),
) -> Result<Outcome, OptimizeError> {
    let Schedule { budget, shard } = schedule;
    problem.validate()?;
    let n = problem.parameters.len();
    let unit_start: Vec<f64> = problem
        .parameters
        .iter()
        .zip(start)
        .map(|(p, &x)| ((x - p.lower) / (p.upper - p.lower)).clamp(0.0, 1.0))
        .collect();
    let mut es = Cmaes::new(
        &unit_start,
        &vec![0.0; n],
        &vec![1.0; n],
        problem.sigma,
        Some(problem.lambda()),
        problem.seed,
    )?;
    let mut s = Search {
        problem,
        base,
        known,
        evaluate,
        shard,
        evaluations: Vec::new(),
        start: None,
        best: None,
        best_screen: None,
    };
    let start_values = problem.to_values(&unit_start);
    let outcome = |s: &Search, es: &Cmaes, generations: usize, stop: Stop| Outcome {
        evaluations: s.evaluations.clone(),
        start: s.start,
        best: s.best,
        generations,
        stop,
        mean: problem.to_values(&es.mean()),
        spread: problem
            .parameters
            .iter()
            .zip(es.spread())
            .map(|(p, d)| d * (p.upper - p.lower))
            .collect(),
    };
    // the start design at both levels: the first incumbent
    let Some(screened) = s.ensure(Level::Screen, &[problem.def(0, &start_values)])? else {
        return Ok(outcome(&s, &es, 0, Stop::ShardDone));
    };
    s.push(Level::Screen, None, screened[0].clone(), None);
    let Some(accurate) = s.ensure(Level::Accurate, &[problem.def(0, &start_values)])? else {
        return Ok(outcome(&s, &es, 0, Stop::ShardDone));
    };
    let at = s.push(
        Level::Accurate,
        None,
        accurate[0].clone(),
        Some(Verdict::Start),
    );
    if s.evaluations[at].objective.is_some() {
        (s.start, s.best) = (Some(at), Some(at));
        s.best_screen = s.evaluations[at - 1].objective;
    } else {
        s.evaluations[at].verdict = Some(Verdict::Failed);
    }
    let lambda = problem.lambda();
    let generations = problem.generations(budget);
    for g in 0..generations {
        let units = es.ask();
        let defs: Vec<PointDef> = units
            .iter()
            .enumerate()
            .map(|(i, u)| problem.def(1 + g * lambda + i, &problem.to_values(u)))
            .collect();
        let Some(records) = s.ensure(Level::Screen, &defs)? else {
            return Ok(outcome(&s, &es, g, Stop::ShardDone));
        };
        let first = s.evaluations.len();
        for r in records {
            s.push(Level::Screen, Some(g), r, None);
        }
        let screened = &s.evaluations[first..];
        // CMA-ES minimises: the objective negated, an infeasible candidate last
        let values: Vec<f64> = screened
            .iter()
            .map(|e| e.objective.map_or(f64::NAN, |o| -o))
            .collect();
        let leader = screened
            .iter()
            .enumerate()
            .filter_map(|(i, e)| e.objective.map(|o| (i, o)))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        es.tell(&units, &values);
        if let Some((i, o)) = leader {
            if s.best_screen.is_none_or(|b| o > b) {
                let def = problem.def(g + 1, &defs[i].values);
                let Some(accurate) = s.ensure(Level::Accurate, &[def])? else {
                    return Ok(outcome(&s, &es, g, Stop::ShardDone));
                };
                s.judge(g, accurate[0].clone(), o);
            }
        }
        on_generation(&outcome(&s, &es, g + 1, Stop::Budget));
        if es.spread().iter().all(|&d| d < CONVERGED_SPREAD) {
            return Ok(outcome(&s, &es, g + 1, Stop::Converged));
        }
    }
    Ok(outcome(&s, &es, generations, Stop::Budget))
}

impl Search<'_> {
    /// The records of `defs` at `level`: recorded ones as they are (their values checked),
    /// the rest checked against the constraints and evaluated. `None` when a shard leaves
    /// some to others.
    fn ensure(
        &mut self,
        level: Level,
        defs: &[PointDef],
    ) -> Result<Option<Vec<PointRecord>>, OptimizeError> {
        let mut out: Vec<Option<PointRecord>> = Vec::with_capacity(defs.len());
        let mut missing = Vec::new();
        for (member, d) in defs.iter().enumerate() {
            match self.known.get(&(level, d.index)) {
                Some(r) if r.values != d.values => {
                    return Err(OptimizeError::Mismatch {
                        level: level.as_str(),
                        index: d.index,
                        recorded: r.values.clone(),
                        asked: d.values.clone(),
                    })
                }
                Some(r) => out.push(Some(r.clone())),
                None => match (self.violation(d), self.earlier(level, &d.values)) {
                    (Some(why), _) => out.push(Some(PointRecord {
                        status: why,
                        ..PointRecord::new(d.index, d.values.clone())
                    })),
                    // a candidate projected onto a bound often repeats one already run
                    (None, Some(r)) => out.push(Some(PointRecord {
                        index: d.index,
                        wall_time_s: 0.0,
                        ..r
                    })),
                    (None, None) => {
                        out.push(None);
                        missing.push((member, d.clone()));
                    }
                },
            }
        }
        let mine: Vec<(usize, PointDef)> = match self.shard {
            None => missing.clone(),
            Some((k, n)) => missing
                .iter()
                .filter(|(m, _)| match level {
                    Level::Screen => m % n == k - 1,
                    Level::Accurate => k == 1,
                })
                .cloned()
                .collect(),
        };
        if !mine.is_empty() {
            let todo: Vec<PointDef> = mine.iter().map(|(_, d)| d.clone()).collect();
            let records = (self.evaluate)(level, &todo)?;
            for (member, d) in &mine {
                out[*member] = records.iter().find(|r| r.index == d.index).cloned();
            }
        }
        if self.shard.is_some() && !missing.is_empty() {
            return Ok(None);
        }
        // a candidate the runner left out (cancelled) stops the search as a failure would
        out.into_iter()
            .collect::<Option<Vec<_>>>()
            .map(Some)
            .ok_or_else(|| OptimizeError::Run("the evaluations were cancelled".into()))
    }

    /// The record of an earlier evaluation at `level` of exactly `values`, which a repeated
    /// candidate takes instead of running again (its wall time then 0).
    fn earlier(&self, level: Level, values: &[f64]) -> Option<PointRecord> {
        self.evaluations
            .iter()
            .find(|e| e.level == level && e.record.values == values)
            .map(|e| e.record.clone())
    }

    /// Why a candidate breaks a constraint on a preset field, `None` when it keeps them all
    /// (or its preset is invalid: the run then says why).
    fn violation(&self, def: &PointDef) -> Option<String> {
        if self.problem.constraints.is_empty() {
            return None;
        }
        let mut table = self.base.clone();
        apply_overrides(&mut table, &def.overrides).ok()?;
        let resolved = resolved_table(table)?;
        self.problem
            .constraints
            .iter()
            .filter(|c| c.key != STROKE)
            .find_map(|c| {
                let value = lookup(&resolved, &c.key)?;
                (!c.holds(value)).then(|| {
                    format!(
                        "violates --constraint {}: {} = {value}",
                        c.describe(),
                        c.key
                    )
                })
            })
    }

    /// Why a run breaks a bound on its stroke amplitude (or has none to check), `None` when
    /// it keeps them.
    fn stroke_violation(&self, record: &PointRecord) -> Option<String> {
        self.problem
            .constraints
            .iter()
            .filter(|c| c.key == STROKE)
            .find_map(|c| match record.stroke_mm {
                Some(a) if c.holds(a) => None,
                Some(a) => Some(format!(
                    "violates --constraint {}: the stroke amplitude is {a:.4} mm",
                    c.describe()
                )),
                None => Some(format!(
                    "--constraint {}: no stroke amplitude (fewer than two fitted periodic points)",
                    c.describe()
                )),
            })
    }

    /// Appends an evaluation with its objective (or why it has none); returns its position.
    fn push(
        &mut self,
        level: Level,
        generation: Option<usize>,
        record: PointRecord,
        verdict: Option<Verdict>,
    ) -> usize {
        let infeasible = if !record.is_ok() {
            Some(record.status.clone())
        } else if self.problem.no_self_intersection && record.self_intersection_from_s.is_some() {
            Some(format!(
                "parts pass through each other from t = {:.4} s",
                record.self_intersection_from_s.unwrap_or_default()
            ))
        } else {
            self.stroke_violation(&record)
        };
        let measured = self.problem.objective.of(&record);
        let (objective, objective_error) = match (&infeasible, measured) {
            (None, Some((o, e))) => (Some(o), e),
            _ => (None, None),
        };
        let infeasible = match (infeasible, objective) {
            (None, None) => Some(format!(
                "no {} objective (no oscillation, b = 0, or no efficiency)",
                self.problem.objective.as_str()
            )),
            (i, _) => i,
        };
        self.evaluations.push(Evaluation {
            level,
            generation,
            record,
            objective,
            objective_error,
            infeasible,
            verdict,
        });
        self.evaluations.len() - 1
    }

    /// Records generation `g`'s accurate re-run (screened at `screened`) and whether it
    /// replaces the incumbent: only when better by more than both error estimates.
    fn judge(&mut self, g: usize, record: PointRecord, screened: f64) {
        let at = self.push(Level::Accurate, Some(g), record, None);
        let e = &self.evaluations[at];
        let verdict = match (e.objective, self.best.map(|b| &self.evaluations[b])) {
            (None, _) => Verdict::Failed,
            (Some(_), None) => Verdict::Improvement,
            (Some(a), Some(inc)) => {
                let b = inc.objective.unwrap_or(f64::NEG_INFINITY);
                let margin = e.objective_error.unwrap_or(0.0) + inc.objective_error.unwrap_or(0.0);
                if a - b > margin {
                    Verdict::Improvement
                } else if a > b {
                    Verdict::WithinErrors
                } else {
                    Verdict::NoBetter
                }
            }
        };
        self.evaluations[at].verdict = Some(verdict);
        if verdict == Verdict::Improvement {
            self.best = Some(at);
            self.best_screen = Some(screened);
        }
    }
}

/// How the campaign runner runs a level's candidates, `jobs` at a time: the screen cuts each
/// periodic phase to the preset's `skip` periods plus [`Problem::screen_periods`] and skips
/// the error estimate; the accurate level runs the preset as it is, with its estimate.
pub fn level_options(problem: &Problem, level: Level, skip: usize, jobs: Jobs) -> SweepOptions {
    match level {
        Level::Screen => SweepOptions {
            periods: Some(skip + problem.screen_periods),
            error_estimate: false,
            jobs,
            ..SweepOptions::default()
        },
        Level::Accurate => SweepOptions {
            error_estimate: true,
            jobs,
            ..SweepOptions::default()
        },
    }
}

/// The start design: the preset's value of each varied field (`base` resolved), clamped into
/// its range, or the range's middle where the preset has none; with a note for each value
/// that had to be clamped.
pub fn start_values(problem: &Problem, base: &toml::Table) -> (Vec<f64>, Vec<String>) {
    let resolved = resolved_table(base.clone());
    let mut notes = Vec::new();
    let values = problem
        .parameters
        .iter()
        .map(
            |p| match resolved.as_ref().and_then(|t| lookup(t, &p.key)) {
                Some(v) if (p.lower..=p.upper).contains(&v) => v,
                Some(v) => {
                    let c = v.clamp(p.lower, p.upper);
                    notes.push(format!(
                        "the preset's {} = {v} lies outside [{}, {}]: the search starts at {c}",
                        p.key, p.lower, p.upper
                    ));
                    c
                }
                None => 0.5 * (p.lower + p.upper),
            },
        )
        .collect();
    (values, notes)
}

/// The preset table with every default filled in (`None` when it is not a valid swimmer
/// preset).
pub fn resolved_table(table: toml::Table) -> Option<toml::Table> {
    match Preset::from_table(table).ok()? {
        Preset::Swimmer(s) => s.to_toml_string().ok()?.parse().ok(),
        _ => None,
    }
}

/// The number at a dotted key of a table (integers as floats).
pub fn lookup(table: &toml::Table, key: &str) -> Option<f64> {
    let mut parts = key.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = match value {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    match value {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    fn base() -> toml::Table {
        include_str!("../../presets/paper-protocol-a.toml")
            .parse()
            .unwrap()
    }

    fn problem() -> Problem {
        Problem {
            parameters: vec![
                Parameter {
                    key: "geometry.arm_magnetic_length".into(),
                    lower: 0.5,
                    upper: 3.0,
                },
                Parameter {
                    key: "geometry.middle_length".into(),
                    lower: 1.0,
                    upper: 4.0,
                },
            ],
            objective: Objective::Speed,
            constraints: Vec::new(),
            no_self_intersection: true,
            seed: 1,
            population: None,
            sigma: 0.3,
            screen_periods: 4,
        }
    }

    /// A stand-in for the solver: V = −(5 − (L_m − 2)² − (B − 3)²/4) mm/s, largest at
    /// (2, 3), screened with a bias of +0.1 mm/s and accurate with a 0.02 mm/s error bar.
    fn fake(level: Level, defs: &[PointDef]) -> Vec<PointRecord> {
        defs.iter()
            .map(|d| {
                let (lm, b) = (d.values[0], d.values[1]);
                let v = 5.0 - (lm - 2.0).powi(2) - (b - 3.0).powi(2) / 4.0;
                let mut r = PointRecord::new(d.index, d.values.clone());
                r.status = "ok".into();
                match level {
                    Level::Screen => r.velocity = Some(-(v + 0.1)),
                    Level::Accurate => {
                        r.velocity = Some(-v);
                        r.velocity_error = Some(0.02);
                    }
                }
                r
            })
            .collect()
    }

    /// Runs the search with the fake, recording into `known`; returns the outcome and the
    /// count of evaluations run (not replayed).
    fn run(
        p: &Problem,
        budget: usize,
        known: &RefCell<Known>,
        shard: Option<(usize, usize)>,
    ) -> (Outcome, usize) {
        let snapshot = known.borrow().clone();
        let base = base();
        let mut ran = 0;
        let mut evaluate = |level: Level, defs: &[PointDef]| {
            ran += defs.len();
            let records = fake(level, defs);
            for r in &records {
                known.borrow_mut().insert((level, r.index), r.clone());
            }
            Ok(records)
        };
        let out = search(
            p,
            &base,
            &[1.0, 2.0],
            Schedule { budget, shard },
            &snapshot,
            &mut evaluate,
            &mut |_| {},
        )
        .unwrap();
        (out, ran)
    }

    #[test]
    fn the_search_finds_the_stand_in_optimum_and_counts_only_real_improvements() {
        let p = problem();
        let known = RefCell::new(Known::new());
        let (out, ran) = run(&p, 1 + 12 * p.lambda(), &known, None);
        let best = &out.evaluations[out.best.unwrap()];
        let (lm, b) = (best.record.values[0], best.record.values[1]);
        assert!(
            (lm - 2.0).abs() < 0.15 && (b - 3.0).abs() < 0.3,
            "{lm}, {b}"
        );
        assert_eq!(best.level, Level::Accurate);
        assert_eq!(best.verdict, Some(Verdict::Improvement));
        // every accepted step beat the incumbent before it by more than 0.02 + 0.02
        let mut last = out.evaluations[out.start.unwrap()].objective.unwrap();
        for e in out
            .evaluations
            .iter()
            .filter(|e| e.verdict == Some(Verdict::Improvement))
        {
            assert!(e.objective.unwrap() - last > 0.04);
            last = e.objective.unwrap();
        }
        let screened = out
            .evaluations
            .iter()
            .filter(|e| e.level == Level::Screen)
            .count();
        assert_eq!(screened, 1 + 12 * p.lambda());
        assert_eq!(ran, out.evaluations.len());
    }

    #[test]
    fn a_resumed_search_equals_an_uninterrupted_one() {
        let p = problem();
        let budget = 1 + 8 * p.lambda();
        let whole = RefCell::new(Known::new());
        let (uninterrupted, _) = run(&p, budget, &whole, None);
        // stopped after 3 generations, a record of the 4th's lost, then resumed
        let part = RefCell::new(Known::new());
        run(&p, 1 + 3 * p.lambda(), &part, None);
        part.borrow_mut().remove(&(Level::Screen, 2));
        let (resumed, ran) = run(&p, budget, &part, None);
        assert_eq!(resumed, uninterrupted);
        assert!(ran < uninterrupted.evaluations.len());
        // two shards, each run in turn until nothing is left, end where the whole did
        let sharded = RefCell::new(Known::new());
        for _ in 0..100 {
            let (a, _) = run(&p, budget, &sharded, Some((1, 2)));
            let (b, _) = run(&p, budget, &sharded, Some((2, 2)));
            if a.stop != Stop::ShardDone && b.stop != Stop::ShardDone {
                break;
            }
        }
        let (merged, ran) = run(&p, budget, &sharded, None);
        assert_eq!(ran, 0);
        assert_eq!(merged, uninterrupted);
    }

    #[test]
    fn a_constraint_keeps_the_search_inside_it_and_a_changed_search_is_refused() {
        let mut p = problem();
        p.constraints = vec![FieldBound::parse("geometry.arm_magnetic_length<=1.5").unwrap()];
        let known = RefCell::new(Known::new());
        let (out, _) = run(&p, 1 + 10 * p.lambda(), &known, None);
        let best = &out.evaluations[out.best.unwrap()];
        assert!(best.record.values[0] <= 1.5);
        assert!(
            best.record.values[0] > 1.3,
            "pressed against the bound: {:?}",
            best.record.values
        );
        let refused = out
            .evaluations
            .iter()
            .find(|e| e.record.values[0] > 1.5)
            .unwrap();
        assert!(refused.infeasible.as_deref().unwrap().starts_with(
            "violates --constraint geometry.arm_magnetic_length<=1.5: \
             geometry.arm_magnetic_length = "
        ));
        // another seed asks for other candidates than the ones recorded
        p.seed = 2;
        let snapshot = known.borrow().clone();
        let base = base();
        let mut evaluate = |l: Level, d: &[PointDef]| Ok(fake(l, d));
        let e = search(
            &p,
            &base,
            &[1.0, 2.0],
            Schedule {
                budget: 50,
                shard: None,
            },
            &snapshot,
            &mut evaluate,
            &mut |_| {},
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                OptimizeError::Mismatch {
                    level: "screen",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn a_stroke_bound_is_checked_on_the_measured_amplitude() {
        // the fake's stroke grows with L_m (0.5 L_m mm); bounded at 0.8 mm, the best L_m
        // stays at or below 1.6 mm although the speed peaks at 2
        let mut p = problem();
        p.constraints = vec![FieldBound::parse("stroke<=0.8").unwrap()];
        let known = RefCell::new(Known::new());
        let base = base();
        let mut evaluate = |level: Level, defs: &[PointDef]| {
            let mut records = fake(level, defs);
            for r in &mut records {
                r.stroke_mm = Some(0.5 * r.values[0]);
            }
            for r in &records {
                known.borrow_mut().insert((level, r.index), r.clone());
            }
            Ok(records)
        };
        let empty = Known::new();
        let schedule = Schedule {
            budget: 1 + 10 * p.lambda(),
            shard: None,
        };
        let out = search(
            &p,
            &base,
            &[1.0, 2.0],
            schedule,
            &empty,
            &mut evaluate,
            &mut |_| {},
        )
        .unwrap();
        let best = &out.evaluations[out.best.unwrap()];
        assert!(best.record.values[0] <= 1.6, "{:?}", best.record.values);
        assert!(
            best.record.values[0] > 1.4,
            "pressed against the bound: {:?}",
            best.record.values
        );
        let refused = out
            .evaluations
            .iter()
            .find(|e| e.record.values[0] > 1.6)
            .unwrap();
        assert!(refused
            .infeasible
            .as_deref()
            .unwrap()
            .starts_with("violates --constraint stroke<=0.8: the stroke amplitude is"));
    }

    #[test]
    fn a_candidate_repeating_an_evaluation_is_not_run_again() {
        // the stand-in's optimum moved beyond the box's corner (L_m ≤ 1.5, B ≤ 2.0 against
        // its peak at (2, 3)): projected candidates pile up on the corner, and each design is
        // run once per level however often the search asks for it
        let mut p = problem();
        p.parameters[0].upper = 1.5;
        p.parameters[1].upper = 2.0;
        let known = RefCell::new(Known::new());
        let (out, ran) = run(&p, 1 + 12 * p.lambda(), &known, None);
        let best = &out.evaluations[out.best.unwrap()];
        assert_eq!(best.record.values, [1.5, 2.0]);
        let mut distinct: Vec<(Level, Vec<u64>)> = out
            .evaluations
            .iter()
            .map(|e| {
                (
                    e.level,
                    e.record.values.iter().map(|v| v.to_bits()).collect(),
                )
            })
            .collect();
        distinct.sort();
        distinct.dedup();
        assert_eq!(ran, distinct.len());
        assert!(
            ran < out.evaluations.len(),
            "{ran} runs for {} evaluations",
            out.evaluations.len()
        );
    }

    #[test]
    fn bad_definitions_name_the_argument() {
        let mut p = problem();
        p.parameters[1].key = "geometry.nope".into();
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("'geometry.nope'"));
        let mut p = problem();
        p.parameters[0].upper = 0.1;
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("'--vary geometry.arm_magnetic_length' must be a range"),
            "{e}"
        );
        for bad in [
            "geometry.arm_width<3",
            "geometry.arm_width<=x",
            "nope>=1",
            "geometry.arm_width<=inf",
        ] {
            assert!(FieldBound::parse(bad).is_err(), "{bad}");
        }
        let c = FieldBound::parse("geometry.arm_width >= 1.5").unwrap();
        assert!(c.holds(1.5) && !c.holds(1.4));
    }

    #[test]
    fn the_objectives_scale_the_speed_and_its_error() {
        let mut r = PointRecord::new(0, vec![]);
        (r.velocity, r.velocity_error) = (Some(-6.0), Some(0.3));
        (r.field, r.period_s, r.body_length_mm) = (Some(2e-4), Some(0.04), Some(24.0));
        assert_eq!(Objective::Speed.of(&r), Some((6.0, Some(0.3))));
        let (o, e) = Objective::SpeedPerField.of(&r).unwrap();
        assert!((o - 3e4).abs() < 1e-9 && (e.unwrap() - 1.5e3).abs() < 1e-9);
        let (o, _) = Objective::BodyLengthsPerPeriod.of(&r).unwrap();
        assert!((o - 0.01).abs() < 1e-15);
        r.efficiency = Some(0.004);
        let (o, e) = Objective::Efficiency.of(&r).unwrap();
        assert!((o - 0.004).abs() < 1e-15 && (e.unwrap() - 0.004 * 0.1).abs() < 1e-15);
        r.field = Some(0.0);
        assert_eq!(Objective::SpeedPerField.of(&r), None);
    }

    #[test]
    fn a_field_is_read_from_the_resolved_preset() {
        let t = resolved_table(base()).unwrap();
        assert_eq!(lookup(&t, "geometry.arm_width"), Some(2.0));
        assert_eq!(lookup(&t, "time.steps_per_period"), Some(32.0));
        assert_eq!(lookup(&t, "geometry.hinge_offset"), Some(0.0));
        assert_eq!(lookup(&t, "geometry.nope"), None);
    }
}
