//! Parameter sweeps of a swimmer preset over any of its fields (dotted keys, as `--set`
//! takes them): one axis of values per parameter, the points their product (the last axis
//! varying fastest). Each point is the preset with the point's values set, run to the end of
//! its protocol, and measured by its swimming velocity ([`runner::measure_swimmer`]).
//!
//! A point is identified by its index in the grid, so a sweep can be split into disjoint
//! shards (`index mod N = K − 1`) run anywhere, and resumed: the caller records each point
//! as it finishes and passes only the missing indices ([`Grid::shard`]).

use super::runner::{self, Job, Jobs, Options, Point, PoolError};
use crate::preset::swimmer::swimmer_fields;
use crate::preset::{apply_overrides, doc_key, field_doc, Preset};
use crate::scene::schema::Check;
use crate::scene::swimmer::SwimmerSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Most points one sweep may hold.
pub const MAX_GRID_POINTS: usize = 100_000;

/// An invalid sweep definition: the argument, what it allows, and what it got.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("'{arg}' must be {allowed}, got {got}")]
pub struct GridError {
    pub arg: String,
    pub allowed: String,
    pub got: String,
}

fn grid_error(arg: &str, allowed: impl Into<String>, got: impl ToString) -> GridError {
    GridError {
        arg: arg.into(),
        allowed: allowed.into(),
        got: got.to_string(),
    }
}

/// One swept parameter: its preset key and its values (in the key's unit).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub key: String,
    pub values: Vec<f64>,
    /// Whether the values are log-spaced (plots then use a log axis).
    pub log: bool,
}

impl Axis {
    /// `count` values from `from` to `to`, both included, evenly or (with `log`) evenly in
    /// log spacing (then both ends must be > 0).
    pub fn range(
        key: &str,
        from: f64,
        to: f64,
        count: usize,
        log: bool,
    ) -> Result<Axis, GridError> {
        let arg = format!("--range of {key}");
        if !(from.is_finite() && to.is_finite()) {
            return Err(grid_error(
                &arg,
                "finite ends FROM:TO:N",
                format!("{from}:{to}"),
            ));
        }
        if count == 0 {
            return Err(grid_error(&arg, "N ≥ 1 values", count));
        }
        if log && !(from > 0.0 && to > 0.0) {
            return Err(grid_error(
                &arg,
                "> 0 at both ends with --log",
                format!("{from}:{to}"),
            ));
        }
        let at = |i: usize| {
            if count == 1 {
                return from;
            }
            let s = i as f64 / (count - 1) as f64;
            if i + 1 == count {
                to
            } else if log {
                from * (to / from).powf(s)
            } else {
                from + (to - from) * s
            }
        };
        Ok(Axis {
            key: key.into(),
            values: (0..count).map(at).collect(),
            log,
        })
    }

    /// The value of a point as `--set` text: an integer for the preset's integer fields.
    fn override_text(&self, value: f64) -> String {
        let integer = field_doc(swimmer_fields(), &doc_key(&self.key))
            .is_some_and(|d| matches!(d.check, Check::Integers(..)));
        if integer {
            format!("{}={}", self.key, value.round() as i64)
        } else {
            format!("{}={value:?}", self.key)
        }
    }
}

/// The points of a sweep: the product of its axes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Checks that there is an axis, every axis has values and a known swimmer key, no key
    /// is swept twice, and the grid is not too large.
    pub fn validate(&self) -> Result<(), GridError> {
        if self.axes.is_empty() {
            return Err(grid_error("--param", "given at least once", "none"));
        }
        for (i, a) in self.axes.iter().enumerate() {
            if field_doc(swimmer_fields(), &doc_key(&a.key)).is_none() {
                return Err(grid_error(
                    "--param",
                    "a swimmer preset field (see docs/presets.md, Swimmer presets)",
                    format!("'{}'", a.key),
                ));
            }
            if a.values.is_empty() {
                return Err(grid_error(
                    &format!("--param {}", a.key),
                    "given values",
                    "none",
                ));
            }
            if self.axes[..i].iter().any(|b| b.key == a.key) {
                return Err(grid_error(
                    "--param",
                    "each key once",
                    format!("'{}' twice", a.key),
                ));
            }
        }
        let n = self
            .axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
        match n {
            Some(n) if n <= MAX_GRID_POINTS => Ok(()),
            _ => Err(grid_error(
                "the grid",
                format!("at most {MAX_GRID_POINTS} points"),
                "more",
            )),
        }
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether the grid has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values of point `index`, one per axis (the last axis varies fastest).
    pub fn point(&self, index: usize) -> Vec<f64> {
        let mut rest = index;
        let mut out = vec![0.0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len();
            out[k] = a.values[rest % n];
            rest /= n;
        }
        out
    }

    /// The `--set` overrides of point `index`.
    pub fn overrides(&self, index: usize) -> Vec<String> {
        self.axes
            .iter()
            .zip(self.point(index))
            .map(|(a, v)| a.override_text(v))
            .collect()
    }

    /// The indices of shard `k` of `n` (1-based `k`): those with `index mod n = k − 1`.
    pub fn shard(&self, k: usize, n: usize) -> Vec<usize> {
        (0..self.len()).filter(|i| i % n == k - 1).collect()
    }
}

pub use super::runner::PointRecord;

/// How the points of a sweep are run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SweepOptions {
    /// Give every oscillation phase this many periods of its (swept) period, so that a
    /// sweep of `protocol.period` runs the same number of periods at every point; `None`
    /// keeps the durations of the preset.
    pub periods: Option<usize>,
    /// Run every point from scratch instead of starting the points that share their phases
    /// before the first oscillation (phase I) from one run of them.
    pub from_scratch: bool,
    /// Stop a point's run once its V has settled to this relative tolerance
    /// ([`super::runner::VelocityWatch`]); `None` runs every point to its end.
    pub converge: Option<f64>,
    /// Estimate every point's velocity error by its companion runs
    /// ([`crate::scene::velocity_error`]).
    pub error_estimate: bool,
    /// How many points run at once.
    pub jobs: Jobs,
}

/// One point to run: its index (the name of its file), the values it records (one per
/// swept quantity) and the `--set` overrides that make it from the base preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointDef {
    pub index: usize,
    pub values: Vec<f64>,
    pub overrides: Vec<String>,
}

impl Grid {
    /// The definition of point `index`.
    pub fn def(&self, index: usize) -> PointDef {
        PointDef {
            index,
            values: self.point(index),
            overrides: self.overrides(index),
        }
    }
}

/// Runs the points `indices` of `grid` on the swimmer preset table `base` (file paths
/// relative to `base_dir`); see [`run_defs`].
pub fn run_points(
    base: &toml::Table,
    base_dir: &Path,
    grid: &Grid,
    indices: &[usize],
    opts: &SweepOptions,
    on_point: &(dyn Fn(&PointRecord) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<PointRecord>, PoolError> {
    let defs: Vec<PointDef> = indices.iter().map(|&i| grid.def(i)).collect();
    run_defs(base, base_dir, &defs, opts, on_point, cancel)
}

/// Runs the points `defs` on the swimmer preset table `base` (file paths relative to
/// `base_dir`) through the campaign runner ([`runner::run`]: points in parallel, a shared
/// phase I, the early stop), calling `on_point` as each finishes (from the pool's threads).
/// A point whose values make an invalid preset is recorded with the preset's message and not
/// run. Points cancelled are left out; the rest come back sorted by index.
pub fn run_defs(
    base: &toml::Table,
    base_dir: &Path,
    defs: &[PointDef],
    opts: &SweepOptions,
    on_point: &(dyn Fn(&PointRecord) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<PointRecord>, PoolError> {
    let points: Vec<Point> = defs
        .iter()
        .map(|d| point(d, prepare(base, base_dir, &d.overrides, opts.periods)))
        .collect();
    let options = Options {
        jobs: opts.jobs,
        from_scratch: opts.from_scratch,
        converge: opts.converge,
        error_estimate: opts.error_estimate,
    };
    runner::run(&points, &options, on_point, cancel)
}

/// A point of the runner from its definition and its spec (or why it has none).
fn point(def: &PointDef, spec: Result<SwimmerSpec, String>) -> Point<'static> {
    Point {
        index: def.index,
        values: def.values.clone(),
        job: match spec {
            Ok(spec) => Job::Swimmer(Box::new(spec)),
            Err(message) => Job::Invalid(message),
        },
    }
}

/// The spec of a point: the preset with the point's `overrides` set and validated, each
/// periodic phase given `periods` periods when asked. The step budget is checked when the
/// point runs, on this final spec.
fn prepare(
    base: &toml::Table,
    base_dir: &Path,
    overrides: &[String],
    periods: Option<usize>,
) -> Result<SwimmerSpec, String> {
    let mut table = base.clone();
    let mut spec = apply_overrides(&mut table, overrides)
        .and_then(|()| Preset::from_table(table))
        .and_then(|p| match p {
            Preset::Swimmer(s) => s.to_swimmer_spec_in(base_dir),
            other => Err(crate::preset::PresetError::Schema(format!(
                "a sweep runs swimmer presets, not {} presets",
                other.scene().as_str()
            ))),
        })
        .map_err(|e| e.to_string())?;
    if let Some(n) = periods {
        spec.protocol = spec.protocol.with_periods(n);
    }
    Ok(spec)
}

/// One point from scratch: the preset with its values, run and measured (with its error
/// estimate when asked); `None` when cancelled.
pub fn run_point(
    base: &toml::Table,
    base_dir: &Path,
    grid: &Grid,
    index: usize,
    error_estimate: bool,
    cancel: &AtomicBool,
) -> Option<PointRecord> {
    let def = grid.def(index);
    let spec = prepare(base, base_dir, &def.overrides, None);
    let mut record = PointRecord::new(def.index, def.values.clone());
    match spec {
        Ok(spec) => {
            runner::measure_swimmer(&spec, None, None, error_estimate, cancel, None, &mut record)?
        }
        Err(message) => record.status = message,
    }
    Some(record)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid {
            axes: vec![
                Axis::range("protocol.period", 0.02, 0.08, 3, true).unwrap(),
                Axis {
                    key: "time.steps_per_period".into(),
                    values: vec![16.0, 32.0],
                    log: false,
                },
            ],
        }
    }

    #[test]
    fn a_log_range_has_exact_ends_and_a_constant_ratio() {
        let a = Axis::range("protocol.period", 0.02, 0.08, 3, true).unwrap();
        assert_eq!(a.values[0], 0.02);
        assert_eq!(a.values[2], 0.08);
        assert!((a.values[1] - 0.04).abs() < 1e-15, "the geometric mean");
        let lin = Axis::range("geometry.arm_width", 1.0, 2.0, 5, false).unwrap();
        assert_eq!(lin.values, [1.0, 1.25, 1.5, 1.75, 2.0]);
        let e = Axis::range("protocol.period", 0.0, 1.0, 3, true).unwrap_err();
        assert!(e.to_string().contains("> 0 at both ends with --log"), "{e}");
    }

    #[test]
    fn points_run_through_the_product_last_axis_fastest() {
        let g = grid();
        assert_eq!(g.len(), 6);
        assert_eq!(g.point(0), [0.02, 16.0]);
        assert_eq!(g.point(1), [0.02, 32.0]);
        assert_eq!(g.point(5), [0.08, 32.0]);
        // integer fields are set as integers, others in their exact float form
        let o = g.overrides(3);
        assert!(o[0].starts_with("protocol.period=0.04"), "{o:?}");
        assert_eq!(o[1], "time.steps_per_period=32");
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_grid() {
        let g = grid();
        let (a, b) = (g.shard(1, 2), g.shard(2, 2));
        assert_eq!(a, [0, 2, 4]);
        assert_eq!(b, [1, 3, 5]);
    }

    #[test]
    fn a_bad_grid_names_the_argument() {
        let mut g = grid();
        g.axes[1].key = "time.no_such".into();
        assert!(g
            .validate()
            .unwrap_err()
            .to_string()
            .contains("'time.no_such'"));
        let mut g = grid();
        g.axes[1].key = "protocol.period".into();
        assert!(g.validate().unwrap_err().to_string().contains("twice"));
        assert!(Grid { axes: vec![] }.validate().is_err());
    }

    #[test]
    fn the_step_budget_is_checked_on_the_point_as_it_runs() {
        // protocol A's 3 s at T = 10⁻⁶ s would be 9.6·10⁷ steps, over the limit; six
        // periods of it are not
        let base: toml::Table = include_str!("../../presets/paper-protocol-a.toml")
            .parse()
            .unwrap();
        let o = ["protocol.period=1e-6".to_string()];
        let spec = prepare(&base, Path::new("."), &o, Some(6)).unwrap();
        let end = spec
            .protocol
            .phases
            .iter()
            .map(|p| p.duration())
            .sum::<f64>();
        assert!((end - (1.5 + 6e-6)).abs() < 1e-12, "{end}");
        assert_eq!(spec.check_step_budget(), Ok(()));
        let whole = prepare(&base, Path::new("."), &o, None).unwrap();
        assert!(whole.check_step_budget().is_err());
    }

    #[test]
    fn an_invalid_point_is_recorded_with_the_preset_message_and_not_run() {
        let text = include_str!("../../presets/paper-protocol-a.toml");
        let base: toml::Table = text.parse().unwrap();
        let g = Grid {
            axes: vec![Axis {
                key: "geometry.thickness".into(),
                values: vec![-0.1],
                log: false,
            }],
        };
        let r = run_point(&base, Path::new("."), &g, 0, false, &AtomicBool::new(false)).unwrap();
        assert!(
            r.status
                .contains("'geometry.thickness' must be in (0, 10000] mm"),
            "{}",
            r.status
        );
        assert_eq!((r.velocity, r.steps), (None, 0));
    }
}
