//! The explorer's design optimisation: the dialog that picks the panel's fields to vary, their
//! ranges, the objective and the budget ([`OptimizeSetup`]), and the search as it runs
//! ([`OptimizeView`]: the best design so far beside the panel's, taken into the panel by a
//! key). The search is `magswim optimize`'s ([`crate::campaign::optimize`]), its evaluations
//! kept in memory.

use super::form::{Form, Kind, OMEGA_KEY};
use crate::campaign::optimize::{Objective, Outcome, Parameter, Problem};
use crate::scene::schema::Check;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// One field the dialog offers: its panel row, whether it is varied, and its range as typed.
#[derive(Clone, Debug, PartialEq)]
pub struct VaryRow {
    pub row: usize,
    pub key: &'static str,
    pub label: &'static str,
    pub unit: &'static str,
    pub on: bool,
    pub lower: String,
    pub upper: String,
}

/// The fields varied when the dialog first opens: the arm's magnetic length, the arm spacing
/// and the hinge offset (the design questions of the paper's Figs. 10 and 11).
const DEFAULT_ON: [&str; 3] = [
    "geometry.arm_magnetic_length",
    "geometry.middle_length",
    "geometry.hinge_offset",
];

/// Rows of the panel that are not design parameters.
const NOT_DESIGN: [&str; 4] = [
    OMEGA_KEY,
    "geometry.edge_grading",
    "protocol.t_p1",
    "protocol.t_final",
];

/// Which part of the dialog's selected line is being typed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    Lower,
    Upper,
}

/// The optimisation dialog as typed.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSetup {
    pub rows: Vec<VaryRow>,
    pub objective: Objective,
    pub budget: String,
    /// The selected line: a field row, then the objective's (`rows.len()`) and the budget's.
    pub selected: usize,
    pub column: Column,
    /// Whether the next character typed replaces the selected text.
    pub fresh: bool,
}

impl OptimizeSetup {
    /// The dialog for the panel's current design: every real-valued design row of the
    /// geometry, the material and the field (ω left out: T is offered; the mesh grading and
    /// the protocol's times are resolution, not design), each range from half to twice its
    /// value (0 to 1 for a zero) cut to the field's allowed interval, [`DEFAULT_ON`] varied,
    /// speed in 50 evaluations.
    pub fn new(form: &Form) -> OptimizeSetup {
        let rows = form
            .rows
            .iter()
            .enumerate()
            .filter(|(_, r)| {
                let key = r.def.field.key;
                r.enabled
                    && r.def.kind == Kind::Float
                    && !NOT_DESIGN.contains(&key)
                    && ["geometry.", "material.", "protocol."]
                        .iter()
                        .any(|p| key.starts_with(p))
            })
            .map(|(i, r)| {
                let v = r.text.trim().parse::<f64>().unwrap_or(0.0);
                let (lo, hi) = if v > 0.0 {
                    (0.5 * v, 2.0 * v)
                } else {
                    (0.0, 1.0)
                };
                let (lo, hi) = match r.def.field.check {
                    // cut to the interval; an open end is kept 1% of the range inside it
                    Check::Range(a, b) => {
                        let (lo, hi) = (lo.clamp(a.value, b.value), hi.clamp(a.value, b.value));
                        let inset = 0.01 * (hi - lo);
                        let lo = if !a.closed && lo <= a.value {
                            lo + inset
                        } else {
                            lo
                        };
                        let hi = if !b.closed && hi >= b.value {
                            hi - inset
                        } else {
                            hi
                        };
                        (lo, hi)
                    }
                    _ => (lo, hi),
                };
                VaryRow {
                    row: i,
                    key: r.def.field.key,
                    label: r.def.field.label,
                    unit: r.def.field.unit,
                    on: DEFAULT_ON.contains(&r.def.field.key),
                    lower: crate::scene::schema::short(lo),
                    upper: crate::scene::schema::short(hi),
                }
            })
            .collect();
        OptimizeSetup {
            rows,
            objective: Objective::Speed,
            budget: "50".into(),
            selected: 0,
            column: Column::Lower,
            fresh: true,
        }
    }

    /// Lines of the dialog: the field rows, the objective, the budget.
    pub fn lines(&self) -> usize {
        self.rows.len() + 2
    }

    /// The search the dialog describes (seed 1, the CLI's defaults otherwise), or what is
    /// wrong, naming the line.
    pub fn problem(&self) -> Result<(Problem, usize), String> {
        let mut parameters = Vec::new();
        for r in self.rows.iter().filter(|r| r.on) {
            let number = |t: &str| t.trim().parse::<f64>().ok().filter(|x| x.is_finite());
            match (number(&r.lower), number(&r.upper)) {
                (Some(lower), Some(upper)) if lower < upper => parameters.push(Parameter {
                    key: r.key.into(),
                    lower,
                    upper,
                }),
                _ => {
                    return Err(format!(
                    "the range of {} must be two finite numbers from < to ({}), got '{}' to '{}'",
                    r.label, r.unit, r.lower, r.upper
                ))
                }
            }
        }
        if parameters.is_empty() {
            return Err("no field varied: Space marks one".into());
        }
        let budget = self
            .budget
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|b| (2..=10_000).contains(b))
            .ok_or_else(|| {
                format!(
                    "the budget must be a whole number of evaluations in 2..=10000, got '{}'",
                    self.budget
                )
            })?;
        let problem = Problem {
            parameters,
            objective: self.objective,
            constraints: Vec::new(),
            no_self_intersection: true,
            seed: 1,
            population: None,
            sigma: 0.3,
            screen_periods: 4,
        };
        problem.validate().map_err(|e| e.to_string())?;
        if problem.generations(budget) == 0 {
            return Err(format!(
                "the budget must allow a generation: at least 1 + λ = {} evaluations for {} \
                 fields, got {budget}",
                1 + problem.lambda(),
                problem.parameters.len()
            ));
        }
        Ok((problem, budget))
    }

    /// The next objective (Space, ← → on its line).
    pub fn cycle_objective(&mut self, forward: bool) {
        let all = Objective::ALL;
        let at = all.iter().position(|o| *o == self.objective).unwrap_or(0);
        let n = all.len();
        self.objective = all[if forward {
            (at + 1) % n
        } else {
            (at + n - 1) % n
        }];
    }

    /// The text being typed on the selected line, if it takes text.
    pub fn text_mut(&mut self) -> Option<&mut String> {
        let n = self.rows.len();
        match self.selected {
            i if i < n => Some(match self.column {
                Column::Lower => &mut self.rows[i].lower,
                Column::Upper => &mut self.rows[i].upper,
            }),
            i if i == n + 1 => Some(&mut self.budget),
            _ => None,
        }
    }
}

/// Where a search is.
#[derive(Clone, Debug, PartialEq)]
pub enum OptimizeState {
    Running,
    Done,
    Cancelled,
    Failed(String),
}

/// A search as the explorer shows it.
#[derive(Clone, Debug)]
pub struct OptimizeView {
    pub id: u64,
    pub cancel: Arc<AtomicBool>,
    pub problem: Problem,
    pub budget: usize,
    /// The search so far, after its latest generation.
    pub outcome: Option<Outcome>,
    /// Evaluations finished (both levels), for the status line.
    pub evaluations: usize,
    pub state: OptimizeState,
    pub started: Instant,
}

impl OptimizeView {
    pub fn is_active(&self) -> bool {
        self.state == OptimizeState::Running
    }

    /// The incumbent's values (one per parameter), objective and error.
    pub fn best(&self) -> Option<(&[f64], f64, Option<f64>)> {
        let o = self.outcome.as_ref()?;
        let e = &o.evaluations[o.best?];
        Some((&e.record.values, e.objective?, e.objective_error))
    }
}
