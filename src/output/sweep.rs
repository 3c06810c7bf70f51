//! The files of a frequency sweep ([`crate::campaign::sweep`]): `sweep.csv` (one row per ω,
//! units in the header) and `sweep.png` (V against ω on a logarithmic ω axis, the step-out
//! estimate marked).

use super::atomic::{create_dir, write_atomic};
use super::param_sweep::{error_bar, numbers_caption, result_cells, RESULT_COLUMNS};
use super::plot::{write_png, LegendCorner, Plot, Series, Style};
use super::OutputError;
use crate::campaign::runner::PointRecord;
use crate::campaign::sweep::{measured, omega, period, step_out, StepOut};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The leading columns of a frequency sweep's `sweep.csv`: ω (rad/s) and T = 2π/ω (s); the
/// point's results follow under [`super::param_sweep::RESULT_COLUMNS`], as in every sweep
/// and study table.
pub const SWEEP_KEYS: [&str; 2] = ["omega_rad_s", "period_s"];

/// Paths of the files [`write_sweep`] wrote.
#[derive(Clone, Debug)]
pub struct SweepFiles {
    pub csv: PathBuf,
    pub png: PathBuf,
}

/// A text cell: as is when plain, else in double quotes with inner quotes doubled (RFC
/// 4180), line breaks turned into spaces.
pub(crate) fn text_cell(text: &str) -> String {
    let text = text.replace(['\r', '\n'], " ");
    if text.contains([',', '"']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// A number in shortest round-trip form (as [`super::csv`] writes it), empty for `None`.
pub(crate) fn number_cell(value: Option<f64>) -> String {
    value.map(|v| format!("{v:?}")).unwrap_or_default()
}

/// The CSV text of `sweep.csv`: [`SWEEP_KEYS`] and the result columns, then one row per
/// point in the given order.
pub fn sweep_csv(points: &[PointRecord]) -> String {
    let header: Vec<&str> = SWEEP_KEYS.iter().chain(&RESULT_COLUMNS).copied().collect();
    let mut text = header.join(",");
    text.push('\n');
    for p in points {
        let mut cells = vec![number_cell(Some(omega(p))), number_cell(Some(period(p)))];
        cells.extend(result_cells(p));
        let _ = writeln!(text, "{}", cells.join(","));
    }
    text
}

/// Whether a logarithmic ω axis gets at least two tick labels: plotters' log axis ticks
/// start at the first power of ten P above the range's start and [`Plot::log_x`] labels
/// 1, 2 and 5 × 10^k, so the range must reach 2P.
fn log_axis_readable(omegas: impl Iterator<Item = f64>) -> bool {
    let (lo, hi) = omegas
        .filter(|w| w.is_finite() && *w > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), w| {
            (lo.min(w), hi.max(w))
        });
    lo.is_finite() && hi >= 2.0 * 10f64.powf(lo.log10().ceil())
}

/// V (mm/s) against ω (rad/s): the sampled points joined by straight lines, failed points as
/// markers on V = 0, and the step-out estimate as a vertical line (labelled as lying outside
/// the range when the peak is at its edge). The ω axis is logarithmic when that gives at
/// least two labelled ticks (from 50 to 2000 rad/s: 100, 200, 500, 1000, 2000), else linear.
/// The caption carries M_n, the range of F_n and the `periods` of phase II each point ran.
pub fn sweep_plot(
    name: &str,
    points: &[PointRecord],
    step_out: Option<&StepOut>,
    periods: usize,
) -> Plot {
    let good = measured(points);
    let failed: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| !p.velocity.is_some_and(f64::is_finite))
        .map(|p| (omega(p), 0.0))
        .collect();
    let log_x = log_axis_readable(points.iter().map(omega));
    let mut plot = Plot::new(
        format!(
            "{name}: swimming velocity against ω{}",
            numbers_caption(points, Some(periods))
        ),
        if log_x {
            "field frequency ω = 2π/T (rad/s, log scale)"
        } else {
            "field frequency ω = 2π/T (rad/s)"
        },
        "swimming velocity V = dz/dt (mm/s)",
    );
    plot.size = (1100, 620);
    plot.log_x = log_x;
    plot.series.push(Series::line(
        "V(ω), straight between points",
        good.clone(),
        0,
    ));
    plot.series
        .push(Series::markers("V at each sampled ω", good.clone(), 0));
    let bars: Vec<(f64, f64, f64)> = points
        .iter()
        .filter_map(|p| error_bar(omega(p), p))
        .collect();
    if !bars.is_empty() {
        plot.series.push(Series::error_bars(
            "± the velocity's error estimate",
            &bars,
            0,
        ));
    }
    if !failed.is_empty() {
        plot.series.push(Series::markers(
            "failed point (no velocity), drawn at V = 0",
            failed.clone(),
            3,
        ));
    }
    if let Some(s) = step_out {
        let label = if s.interior {
            format!(
                "step-out ≈ {:.0} rad/s (fastest sampled point, V = {:.4} mm/s)",
                s.omega, s.velocity
            )
        } else if good.len() < 2 {
            format!(
                "only one point with a velocity (ω = {:.0} rad/s): no step-out estimate",
                s.omega
            )
        } else {
            let top = good.last().is_some_and(|p| s.omega >= p.0);
            format!(
                "peak at range edge ω = {:.0} rad/s: step-out {} the range",
                s.omega,
                if top { "above" } else { "below" }
            )
        };
        // a marked value, not data: a dashed line across the plot inside the range, a ring
        // round the edge point when the step-out may lie beyond it
        plot.series.push(if s.interior {
            Series::vertical(label, &[s.omega], 1)
        } else {
            Series {
                style: Style::Ring,
                ..Series::markers(label, vec![(s.omega, s.velocity)], 1)
            }
        });
    }
    let all: Vec<(f64, f64)> = good.iter().chain(&failed).copied().collect();
    plot.legend = emptiest_corner(&all);
    plot
}

/// The corner of the data's box (log x, linear y) with the fewest points in its quarter;
/// ties go to the upper right, then upper left, lower right, lower left.
pub(crate) fn emptiest_corner(points: &[(f64, f64)]) -> LegendCorner {
    let bounds = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
    };
    let (x0, x1) = bounds(&mut points.iter().map(|p| p.0.log10()));
    let (y0, y1) = bounds(&mut points.iter().map(|p| p.1));
    let (xm, ym) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let count = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|p| (p.0.log10() >= xm) == right && (p.1 >= ym) == upper)
            .count()
    };
    [
        (LegendCorner::UpperRight, count(true, true)),
        (LegendCorner::UpperLeft, count(false, true)),
        (LegendCorner::LowerRight, count(true, false)),
        (LegendCorner::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .reduce(|best, c| if c.1 < best.1 { c } else { best })
    .map_or(LegendCorner::UpperRight, |c| c.0)
}

/// Writes `<dir>/sweep.csv` and `<dir>/sweep.png` (each atomically; `dir` created) of a sweep
/// whose points ran `periods` periods of phase II each.
pub fn write_sweep(
    dir: &Path,
    name: &str,
    points: &[PointRecord],
    periods: usize,
) -> Result<SweepFiles, OutputError> {
    create_dir(dir)?;
    let files = SweepFiles {
        csv: dir.join("sweep.csv"),
        png: dir.join("sweep.png"),
    };
    write_atomic(&files.csv, sweep_csv(points).as_bytes())?;
    let peak = step_out(points);
    write_png(
        &sweep_plot(name, points, peak.as_ref(), periods),
        &files.png,
    )?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A peaked curve V = −ω / (1 + (ω/300)²) on 50 … 2000 rad/s, the fourth point failed.
    fn synthetic() -> Vec<PointRecord> {
        let count = 8;
        (0..count)
            .map(|i| {
                let omega = 50.0 * 40f64.powf(i as f64 / (count - 1) as f64);
                let failed = i == 3;
                let mut p = PointRecord::new(i, vec![omega]);
                p.velocity = (!failed).then(|| -omega / (1.0 + (omega / 300.0).powi(2)) * 0.03);
                (p.m_n, p.f_n) = (Some(2.5), Some(0.01 * omega));
                (p.steps, p.newton_iterations, p.wall_time_s) = (200 + i, 450 + i, 3.5);
                p.status = if failed {
                    "Newton did not converge at t = 0.1 s, \"cut\" below min_dt".to_string()
                } else {
                    "ok".to_string()
                };
                p
            })
            .collect()
    }

    #[test]
    fn sweep_csv_has_units_in_the_header_and_one_row_per_point() {
        let points = synthetic();
        let text = sweep_csv(&points[..1]);
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some(
                "omega_rad_s,period_s,velocity_mm_s,velocity_error_mm_s,l_star,m_n,f_n,steps,newton_iterations,\
                 self_intersection_from_s,wall_time_s,status"
            )
        );
        let p = &points[0];
        let row = format!(
            "50.0,{:?},{:?},,,2.5,0.5,200,450,,3.5,ok",
            period(p),
            p.velocity.unwrap()
        );
        assert_eq!(lines.next(), Some(row.as_str()));
        assert_eq!(lines.next(), None);
    }

    #[test]
    fn sweep_csv_quotes_errors_and_leaves_missing_values_empty() {
        let mut p = synthetic()[3].clone();
        p.m_n = None;
        p.f_n = None;
        let text = sweep_csv(&[p.clone()]);
        let row = text.lines().nth(1).unwrap();
        let expected = format!(
            "{:?},{:?},,,,,,203,453,,3.5,\"Newton did not converge at t = 0.1 s, \"\"cut\"\" \
             below min_dt\"",
            omega(&p),
            period(&p)
        );
        assert_eq!(row, expected);
        p.status = "plain\nmessage".into();
        assert!(sweep_csv(&[p]).ends_with(",plain message\n"));
    }

    #[test]
    fn sweep_plot_marks_the_step_out() {
        let points = synthetic();
        let s = step_out(&points).unwrap();
        assert!(s.interior);
        let plot = sweep_plot("paper-protocol-a", &points, Some(&s), 6);
        assert!(plot.log_x);
        assert!(plot.title.starts_with("paper-protocol-a: "));
        assert!(plot.x_label.contains("(rad/s"));
        assert!(plot.y_label.contains("(mm/s)"));
        let marker = plot.series.last().unwrap();
        assert!(marker.label.starts_with("step-out ≈ "), "{}", marker.label);
        assert!(marker.points.iter().all(|p| p.0 == s.omega));
        assert_eq!(
            marker.style,
            Style::Vertical,
            "a dashed marked value, not a data line"
        );
        assert!(
            plot.title.ends_with(", 6 periods a point)"),
            "{}",
            plot.title
        );
        assert_eq!(plot.series[0].points.len(), 7, "the failed point is no V");
        assert_eq!(plot.series[2].points, vec![(omega(&points[3]), 0.0)]);
        let edge = StepOut {
            interior: false,
            ..s
        };
        let plot = sweep_plot("x", &points, Some(&edge), 6);
        let label = &plot.series.last().unwrap().label;
        assert!(label.starts_with("peak at range edge"), "{label}");
        assert!(label.ends_with("step-out below the range"), "{label}");
        let ring = plot.series.last().unwrap();
        assert_eq!(
            (ring.style, ring.points.clone()),
            (Style::Ring, vec![(s.omega, s.velocity)])
        );
        assert_eq!(sweep_plot("x", &[], None, 6).series.len(), 2);
    }

    #[test]
    fn sweep_plot_uses_a_log_axis_only_with_two_labelled_ticks() {
        let range = |lo: f64, hi: f64| log_axis_readable([lo, hi].into_iter());
        assert!(range(50.0, 2000.0));
        assert!(range(100.0, 200.0));
        assert!(!range(50.0, 150.0), "100 alone");
        assert!(!range(300.0, 1500.0), "1000 alone");
        assert!(!range(100.0, 100.0));
        assert!(!log_axis_readable(std::iter::empty()));
        let points = synthetic();
        assert!(sweep_plot("x", &points, None, 6).log_x);
        let plot = sweep_plot("x", &points[..3], step_out(&points[..3]).as_ref(), 6);
        assert!(!plot.log_x);
        assert!(!plot.x_label.contains("log"));
        let label = &plot.series.last().unwrap().label;
        assert!(label.ends_with("step-out above the range"), "{label}");
    }

    #[test]
    fn sweep_files_are_written() {
        let dir = std::env::temp_dir().join(format!("magswim-sweep-{}", std::process::id()));
        let points = synthetic();
        let files = write_sweep(&dir, "synthetic", &points, 6).unwrap();
        assert_eq!(files.csv, dir.join("sweep.csv"));
        let csv = std::fs::read_to_string(&files.csv).unwrap();
        assert_eq!(csv, sweep_csv(&points));
        let png = std::fs::read(&files.png).unwrap();
        assert!(png.len() > 1000);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2, "no temp files");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
