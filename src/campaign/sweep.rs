//! Frequency sweep of the swimmer: the swimming velocity V against the field's angular
//! frequency ω = 2π/T (paper §3, Fig. 8: V rises with ω up to the step-out frequency ω_c,
//! beyond which the swimmer cannot follow the oscillating field and V falls).
//!
//! Each point is the base swimmer with every oscillation phase given the period 2π/ω and a
//! length of `periods` periods ([`point_spec`]); ramps and holds are kept. The points are
//! independent runs and go in parallel on the current rayon pool. The velocity of a point is
//! the fit of [`swimming_velocity`] after the base's `skip_periods`.

use super::progress::PointsProgress;
use super::runner::{self, Job, Options, Point, PointRecord};
use crate::scene::swimmer::SwimmerSpec;
use std::f64::consts::TAU;
use std::sync::atomic::AtomicBool;

/// The sampled frequencies: `count` values of ω (rad/s) spaced evenly in log ω from
/// `omega_min` to `omega_max`, both included, each run for `periods` field periods.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FrequencySweep {
    /// Lowest ω (rad/s, finite, > 0). Default 50.
    pub omega_min: f64,
    /// Highest ω (rad/s, finite, ≥ `omega_min`). Default 2000.
    pub omega_max: f64,
    /// Number of frequencies (1..=200; 1 runs `omega_min` alone). Default 8.
    pub count: usize,
    /// Oscillation periods simulated per point: phase II lasts `periods`·T (at least
    /// `skip_periods` + 2, at most 1000). Default 6.
    pub periods: usize,
    /// Estimate every point's velocity error by its companion runs
    /// ([`crate::scene::velocity_error`], about 2.8× the cost in all). Default true.
    pub error_estimate: bool,
}

impl Default for FrequencySweep {
    /// 8 points from 50 to 2000 rad/s (T from 126 ms to 3.1 ms; the paper's T = 37.5 ms is
    /// ω ≈ 168 rad/s), 6 periods each.
    fn default() -> FrequencySweep {
        FrequencySweep {
            omega_min: 50.0,
            omega_max: 2000.0,
            count: 8,
            periods: 6,
            error_estimate: true,
        }
    }
}

/// Most points a sweep may hold.
pub const MAX_POINTS: usize = 200;
/// Most periods a point may run.
pub const MAX_PERIODS: usize = 1000;

/// What stops a sweep.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A [`FrequencySweep`] field out of its range: the key, the range and the bad value.
    #[error("'{key}' must be {allowed}, got {got}")]
    Invalid {
        key: &'static str,
        allowed: String,
        got: String,
    },
    /// The base protocol has no phase whose frequency could be swept.
    #[error("a frequency sweep needs a protocol with a periodic phase, and this one has none")]
    NoOscillation,
    /// The cancel flag was set before every point had finished.
    #[error("the frequency sweep was cancelled")]
    Cancelled,
    /// Its threads could not be started.
    #[error("{0}")]
    Pool(String),
}

fn invalid(key: &'static str, allowed: impl Into<String>, got: impl ToString) -> SweepError {
    SweepError::Invalid {
        key,
        allowed: allowed.into(),
        got: got.to_string(),
    }
}

impl FrequencySweep {
    /// The frequencies (rad/s), ascending: `omega_min · (omega_max/omega_min)^(i/(count−1))`
    /// for i = 0 … count − 1, the ends exact; `[omega_min]` when `count` is 1, none when 0.
    pub fn omegas(&self) -> Vec<f64> {
        if self.count <= 1 {
            return vec![self.omega_min; self.count];
        }
        let last = self.count - 1;
        let ratio = self.omega_max / self.omega_min;
        (0..self.count)
            .map(|i| match i {
                0 => self.omega_min,
                i if i == last => self.omega_max,
                i => self.omega_min * ratio.powf(i as f64 / last as f64),
            })
            .collect()
    }

    /// Checks every field; `skip_periods` is the base's periods left out of the velocity
    /// fit, after which two periodic points are needed.
    pub fn validate(&self, skip_periods: usize) -> Result<(), SweepError> {
        if !(self.omega_min.is_finite() && self.omega_min > 0.0) {
            return Err(invalid(
                "sweep.omega_min",
                "finite and > 0 rad/s",
                self.omega_min,
            ));
        }
        if !(self.omega_max.is_finite() && self.omega_max >= self.omega_min) {
            return Err(invalid(
                "sweep.omega_max",
                format!("finite and ≥ sweep.omega_min = {} rad/s", self.omega_min),
                self.omega_max,
            ));
        }
        if !(1..=MAX_POINTS).contains(&self.count) {
            return Err(invalid(
                "sweep.count",
                format!("in 1..={MAX_POINTS}"),
                self.count,
            ));
        }
        let least = skip_periods.saturating_add(2);
        if !(least..=MAX_PERIODS).contains(&self.periods) {
            return Err(invalid(
                "sweep.periods",
                format!(
                    "≥ time.skip_periods + 2 = {least} (two periodic points for the velocity \
                     fit) and ≤ {MAX_PERIODS}"
                ),
                self.periods,
            ));
        }
        Ok(())
    }
}

/// `base` at the frequency `omega` (rad/s): every oscillation phase gets the period
/// T = 2π/ω (s) and the duration `periods`·T; ramps and holds, the time stepping (so
/// `steps_per_period` steps per period at every ω) and the rest are unchanged. ω and
/// `periods` are taken as given ([`FrequencySweep::validate`] checks them; the run checks
/// the protocol).
pub fn point_spec(
    base: &SwimmerSpec,
    omega: f64,
    periods: usize,
) -> Result<SwimmerSpec, SweepError> {
    let mut spec = base.clone();
    let protocol = spec
        .protocol
        .with_period(TAU / omega)
        .ok_or(SweepError::NoOscillation)?;
    spec.protocol = protocol.with_periods(periods);
    Ok(spec)
}

/// ω (rad/s) of a frequency sweep's point: its one coordinate.
pub fn omega(point: &PointRecord) -> f64 {
    point.values[0]
}

/// The field period T = 2π/ω (s) of a frequency sweep's point.
pub fn period(point: &PointRecord) -> f64 {
    TAU / omega(point)
}

/// Runs every frequency of `sweep` on `base` (validated first) through the campaign runner
/// on the current rayon pool (choose it with `ThreadPool::install`), the solver's own
/// parallel loops sharing that pool; phase I runs once for all points. `on_point` sees each
/// point as it finishes, in completion order and from the worker threads. A point whose run
/// fails (Newton diverging, …) is kept with its error and the others go on. Setting `cancel`
/// stops the running points at their next step and skips the ones not started; the sweep
/// then returns [`SweepError::Cancelled`] (those finished were shown to `on_point`).
/// Otherwise the points come back sorted by ω. `progress`, when given, sees how far each
/// point (indexed as [`FrequencySweep::omegas`]) has got.
pub fn run_frequency_sweep(
    base: &SwimmerSpec,
    sweep: &FrequencySweep,
    on_point: &(dyn Fn(&PointRecord) + Sync),
    cancel: &AtomicBool,
    progress: Option<&PointsProgress>,
) -> Result<Vec<PointRecord>, SweepError> {
    sweep.validate(base.time.skip_periods)?;
    let points = sweep
        .omegas()
        .into_iter()
        .enumerate()
        .map(|(index, omega)| {
            Ok(Point {
                index,
                values: vec![omega],
                job: Job::Swimmer(Box::new(point_spec(base, omega, sweep.periods)?)),
            })
        })
        .collect::<Result<Vec<_>, SweepError>>()?;
    let options = Options {
        error_estimate: sweep.error_estimate,
        ..Options::default()
    };
    let mut records = runner::run_watched(&points, &options, on_point, cancel, progress)
        .map_err(|e| SweepError::Pool(e.to_string()))?;
    if records.len() < points.len() {
        return Err(SweepError::Cancelled);
    }
    records.sort_by(|a, b| omega(a).total_cmp(&omega(b)).then(a.index.cmp(&b.index)));
    Ok(records)
}

/// The step-out frequency as read off a sweep.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepOut {
    /// ω of the fastest sampled point (rad/s).
    pub omega: f64,
    /// Its velocity (mm/s, signed).
    pub velocity: f64,
    /// Whether a sampled point lies on each side of it; `false` when the fastest point is
    /// the lowest or highest ω with a velocity (or the only one), so the curve may still be
    /// rising there and the step-out lie outside the range.
    pub interior: bool,
}

/// (ω, V) of the points with a finite velocity, by ω.
pub fn measured(points: &[PointRecord]) -> Vec<(f64, f64)> {
    let mut good: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|p| Some((omega(p), p.velocity?)))
        .filter(|(_, v)| v.is_finite())
        .collect();
    good.sort_by(|a, b| a.0.total_cmp(&b.0));
    good
}

/// The step-out estimate: the ω of the largest |V| among the points with a finite velocity
/// (failed points ignored); `None` when there is none. It is the peak of the sampled curve,
/// not an interpolated maximum: the true step-out frequency lies between the neighbouring
/// sampled ω, so its resolution is the sampling's (a factor
/// (ω_max/ω_min)^(1/(count−1)) on a log-spaced sweep). The first of equal maxima wins.
pub fn step_out(points: &[PointRecord]) -> Option<StepOut> {
    let good = measured(points);
    let mut k = 0;
    for (i, p) in good.iter().enumerate() {
        if p.1.abs() > good[k].1.abs() {
            k = i;
        }
    }
    let &(omega, velocity) = good.get(k)?;
    Some(StepOut {
        omega,
        velocity,
        interior: k > 0 && k + 1 < good.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnet::protocol::{Phase, Protocol};
    use crate::scene::swimmer::{self, BodySource, ProtocolKind};
    use crate::table1::TABLE1;
    use std::sync::atomic::Ordering;
    use std::sync::Mutex;
    use std::time::Instant;

    fn point(index: usize, omega: f64, velocity: Option<f64>) -> PointRecord {
        let mut p = PointRecord::new(index, vec![omega]);
        p.velocity = velocity;
        p.status = match velocity {
            Some(_) => "ok".into(),
            None => "Newton did not converge".into(),
        };
        p
    }

    fn message(sweep: &FrequencySweep, skip: usize) -> String {
        sweep.validate(skip).unwrap_err().to_string()
    }

    #[test]
    fn sweep_omegas_are_log_spaced_with_exact_ends() {
        let sweep = FrequencySweep::default();
        let w = sweep.omegas();
        assert_eq!(w.len(), 8);
        assert_eq!(w[0], 50.0);
        assert_eq!(w[7], 2000.0);
        // constant ratio (2000/50)^(1/7) between neighbours
        let ratio = 40f64.powf(1.0 / 7.0);
        for pair in w.windows(2) {
            assert!((pair[1] / pair[0] / ratio - 1.0).abs() < 1e-12, "{pair:?}");
        }
        let two = FrequencySweep {
            omega_min: 10.0,
            omega_max: 1000.0,
            count: 3,
            ..sweep.clone()
        };
        let w = two.omegas();
        assert_eq!((w[0], w[2]), (10.0, 1000.0));
        assert!((w[1] - 100.0).abs() < 1e-10, "{}", w[1]);
        let one = FrequencySweep { count: 1, ..sweep };
        assert_eq!(one.omegas(), vec![50.0]);
    }

    #[test]
    fn sweep_validate_names_the_field_range_and_value() {
        let ok = FrequencySweep::default();
        assert_eq!(ok.validate(2), Ok(()));
        let bad = FrequencySweep {
            omega_min: -3.0,
            ..ok.clone()
        };
        assert_eq!(
            message(&bad, 2),
            "'sweep.omega_min' must be finite and > 0 rad/s, got -3"
        );
        let bad = FrequencySweep {
            omega_min: f64::NAN,
            ..ok.clone()
        };
        assert!(message(&bad, 2).starts_with("'sweep.omega_min'"));
        let bad = FrequencySweep {
            omega_max: 10.0,
            ..ok.clone()
        };
        assert_eq!(
            message(&bad, 2),
            "'sweep.omega_max' must be finite and ≥ sweep.omega_min = 50 rad/s, got 10"
        );
        let bad = FrequencySweep {
            omega_max: f64::INFINITY,
            ..ok.clone()
        };
        assert!(
            message(&bad, 2).ends_with("got inf"),
            "{}",
            message(&bad, 2)
        );
        for count in [0, 201] {
            let bad = FrequencySweep {
                count,
                ..ok.clone()
            };
            assert_eq!(
                message(&bad, 2),
                format!("'sweep.count' must be in 1..=200, got {count}")
            );
        }
        let bad = FrequencySweep {
            periods: 3,
            ..ok.clone()
        };
        assert_eq!(
            message(&bad, 2),
            "'sweep.periods' must be ≥ time.skip_periods + 2 = 4 (two periodic points for \
             the velocity fit) and ≤ 1000, got 3"
        );
        assert_eq!(bad.validate(1), Ok(()));
        let bad = FrequencySweep {
            periods: 1001,
            ..ok.clone()
        };
        assert!(message(&bad, 2).ends_with("≤ 1000, got 1001"));
        // an equal pair is a one-frequency range
        let flat = FrequencySweep {
            omega_max: 50.0,
            ..ok
        };
        assert_eq!(flat.validate(2), Ok(()));
    }

    #[test]
    fn sweep_point_spec_sets_period_and_duration_and_keeps_ramps() {
        let mut base = SwimmerSpec::recommended(ProtocolKind::A);
        base.protocol.phases.push(Phase::Hold {
            duration: 0.2,
            field: [0.0, 0.0, -TABLE1.field],
        });
        let omega = 400.0;
        let spec = point_spec(&base, omega, 7).unwrap();
        let t = TAU / omega;
        assert_eq!(spec.protocol.phases.len(), 3);
        assert_eq!(spec.protocol.phases[0], base.protocol.phases[0]);
        assert_eq!(spec.protocol.phases[2], base.protocol.phases[2]);
        let Phase::Oscillation {
            duration,
            period,
            amplitude,
            angle_amplitude,
            ..
        } = spec.protocol.phases[1]
        else {
            panic!("phase II is not an oscillation")
        };
        assert_eq!(period, t);
        assert_eq!(duration, 7.0 * t);
        assert_eq!(base.oscillation().map(|o| (o.0, o.2)), {
            Some((amplitude, angle_amplitude))
        });
        // seven periods give the periodic points k = skip..=7
        let skip = base.time.skip_periods;
        assert_eq!(spec.protocol.periodic_times(skip).len(), 8 - skip);
        // F_n ∝ ω
        let (a, b) = (base.dimensionless().unwrap(), spec.dimensionless().unwrap());
        let base_omega = TAU / base.oscillation().unwrap().1;
        assert!((b.f_n / a.f_n - omega / base_omega).abs() < 1e-12);
        assert_eq!(b.m_n, a.m_n);
    }

    #[test]
    fn sweep_point_spec_needs_an_oscillation_phase() {
        let mut base = SwimmerSpec::recommended(ProtocolKind::A);
        base.protocol = Protocol {
            phases: vec![Phase::Hold {
                duration: 1.0,
                field: [0.0, 0.0, -TABLE1.field],
            }],
        };
        let err = point_spec(&base, 100.0, 6).unwrap_err();
        assert_eq!(err, SweepError::NoOscillation);
        assert!(err.to_string().contains("periodic phase"), "{err}");
        let sweep = FrequencySweep::default();
        let result = run_frequency_sweep(&base, &sweep, &|_| {}, &AtomicBool::new(false), None);
        assert_eq!(result.unwrap_err(), SweepError::NoOscillation);
    }

    #[test]
    fn sweep_step_out_is_the_largest_speed() {
        let points = vec![
            point(0, 50.0, Some(-1.0)),
            point(1, 100.0, Some(-4.0)),
            point(2, 200.0, Some(-2.5)),
            point(3, 400.0, Some(-0.5)),
        ];
        let s = step_out(&points).unwrap();
        assert_eq!(
            s,
            StepOut {
                omega: 100.0,
                velocity: -4.0,
                interior: true
            }
        );
        // at the top of the range: outside it
        let rising = vec![point(0, 50.0, Some(1.0)), point(1, 100.0, Some(2.0))];
        let s = step_out(&rising).unwrap();
        assert_eq!((s.omega, s.interior), (100.0, false));
        // at the bottom
        let falling = vec![point(0, 50.0, Some(-3.0)), point(1, 100.0, Some(-2.0))];
        assert!(!step_out(&falling).unwrap().interior);
        // a single good point is no interior peak
        assert!(!step_out(&points[1..2]).unwrap().interior);
    }

    #[test]
    fn sweep_step_out_ignores_failed_points() {
        // the failed points around the peak do not make it interior, nor count as speeds
        let points = vec![
            point(0, 50.0, None),
            point(1, 100.0, Some(-4.0)),
            point(2, 200.0, Some(-2.0)),
            point(3, 400.0, Some(f64::NAN)),
            point(4, 800.0, None),
        ];
        let s = step_out(&points).unwrap();
        assert_eq!((s.omega, s.velocity, s.interior), (100.0, -4.0, false));
        assert_eq!(step_out(&[]), None);
        assert_eq!(step_out(&[point(0, 50.0, None)]), None);
    }

    /// The paper's swimmer on a coarse mesh (the paper's width, 10 × 3 uniform cells per
    /// arm), with phase I cut to a 0.1 s ramp: a point of 4 periods is about 130 steps.
    fn quick_base() -> SwimmerSpec {
        let mut base = SwimmerSpec::recommended(ProtocolKind::A);
        base.body = BodySource::Generator(crate::mesh::SwimmerGeometry {
            arm_divisions_length: 10,
            ..crate::mesh::SwimmerGeometry::paper_mesh()
        });
        base.protocol.phases[0] = Phase::Ramp {
            duration: 0.1,
            from: [0.0; 3],
            to: [0.0, 0.0, -TABLE1.field],
        };
        base
    }

    /// Phase I reuse: a point run from the shared phase-I state takes the same steps to the
    /// same states as its run from scratch (phases restart their time stepping, so only the
    /// model's state carries over, and the checkpoint holds all of it).
    #[test]
    fn sweep_point_from_the_shared_phase_one_equals_its_run_from_scratch() {
        let base = quick_base();
        let spec = point_spec(&base, 300.0, 3).unwrap();
        let other = point_spec(&base, 150.0, 3).unwrap();
        let cancel = AtomicBool::new(false);
        assert_eq!(
            spec.prefix_spec(),
            other.prefix_spec(),
            "they share phase I"
        );
        let c = swimmer::run_prefix(&spec, 1, &mut |_, _| {}, &cancel).unwrap();
        assert!(c.fits(&spec, &other));
        let from = swimmer::run_from(&spec, &c, &mut |_, _| {}, &cancel).unwrap();
        let scratch = swimmer::run(&spec, &mut |_, _| {}, &cancel).unwrap();
        assert_eq!(from.steps.len(), scratch.steps.len());
        // the checkpoint carries the self-intersection record of its phases
        assert_eq!(from.self_intersection, scratch.self_intersection);
        let worst = from
            .steps
            .iter()
            .zip(&scratch.steps)
            .map(|(a, b)| {
                assert_eq!(
                    (a.step, a.time, a.iterations),
                    (b.step, b.time, b.iterations)
                );
                (0..3)
                    .map(|k| (a.tracked[k] - b.tracked[k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-12,
            "largest difference of the tracked point {worst:e} mm"
        );
        // a run whose phase I differs does not fit the checkpoint
        let mut stiffer = spec.clone();
        stiffer.youngs_modulus *= 2.0;
        assert!(!c.fits(&spec, &stiffer));
        // one that differs only in the steps of its oscillation does (the error estimate's
        // time companions), and from the checkpoint it runs as from scratch
        let mut coarser = spec.clone();
        coarser.time.steps_per_period /= 2;
        assert!(c.fits(&spec, &coarser));
        let from = swimmer::run_from(&coarser, &c, &mut |_, _| {}, &cancel).unwrap();
        let scratch = swimmer::run(&coarser, &mut |_, _| {}, &cancel).unwrap();
        assert_eq!(from.steps.len(), scratch.steps.len());
        let (a, b) = (from.steps.last().unwrap(), scratch.steps.last().unwrap());
        assert!(
            (a.tracked[2] - b.tracked[2]).abs() <= 1e-12,
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn sweep_runs_real_points_alike_on_one_and_two_threads_and_cancels() {
        let base = quick_base();
        let paper_omega = TAU / base.oscillation().unwrap().1;
        let sweep = FrequencySweep {
            omega_min: paper_omega,
            omega_max: 2.0 * paper_omega,
            count: 2,
            periods: base.time.skip_periods + 2,
            error_estimate: false,
        };
        let run_on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let shown = Mutex::new(Vec::new());
            let start = Instant::now();
            let points = pool.install(|| {
                let show = |p: &PointRecord| shown.lock().unwrap().push(p.index);
                run_frequency_sweep(&base, &sweep, &show, &AtomicBool::new(false), None)
            });
            (
                points.unwrap(),
                shown.into_inner().unwrap(),
                start.elapsed(),
            )
        };
        // one thread: the points one after the other, not the second inside the first
        let (serial, order, _) = run_on(1);
        assert_eq!(order, vec![0, 1]);
        let (points, shown, full) = run_on(2);
        let full = full.as_secs_f64();
        assert_eq!(shown.len(), 2);
        assert_eq!(points.len(), 2);
        assert_eq!(
            (omega(&points[0]), omega(&points[1])),
            (paper_omega, 2.0 * paper_omega)
        );
        let planned = 4 + 4 * base.time.steps_per_period;
        for (p, q) in points.iter().zip(&serial) {
            assert_eq!(p.error(), None);
            let v = p.velocity.unwrap();
            assert!(v.is_finite() && v < 0.0, "protocol A swims towards −z: {v}");
            let w = q.velocity.unwrap();
            assert!(
                (v - w).abs() <= 1e-12 * v.abs(),
                "1 thread {w}, 2 threads {v}"
            );
            assert_eq!(
                (p.steps, p.newton_iterations),
                (q.steps, q.newton_iterations)
            );
            assert!(
                p.steps >= planned && p.newton_iterations >= p.steps,
                "{p:?}"
            );
            assert!(p.wall_time_s > 0.0 && p.wall_time_s <= full);
        }
        let (a, b) = (&points[0], &points[1]);
        assert!((b.f_n.unwrap() / a.f_n.unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(a.m_n, b.m_n);
        assert!((period(a) - 2.0 * period(b)).abs() < 1e-15);
        // a cancel mid-run stops both points at their next step
        let cancel = AtomicBool::new(false);
        let start = Instant::now();
        let result = std::thread::scope(|scope| {
            scope.spawn(|| {
                std::thread::sleep(std::time::Duration::from_millis(300));
                cancel.store(true, Ordering::Relaxed);
            });
            run_frequency_sweep(&base, &sweep, &|_| {}, &cancel, None)
        });
        let stopped = start.elapsed().as_secs_f64();
        assert_eq!(result.unwrap_err(), SweepError::Cancelled);
        assert!(
            stopped < 0.5 * full,
            "cancel took {stopped} s, the sweep {full} s"
        );
    }
}
