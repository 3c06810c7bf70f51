//! The output files of a swimmer run: `preset.toml` (resolved), `trace.csv` (every step),
//! `summary.json` (velocity, dimensionless numbers, counts, timers, the force-free check),
//! `z_trace.png` (z(t) of the tracked point, paper Fig. 7), `snapshots.png` (deformed shapes
//! in the y–z plane, Fig. 5), `flow_vz.png` (v_z on the plane x = 0 at the final step,
//! Fig. 6) and the VTK series `swimmer.pvd` + `frames/frame_XXXX.vtu`.
//!
//! Formats only: the shapes, the frames' tractions, forces and velocities and the flow slice
//! are computed beside the solver, in [`crate::scene::swimmer_post`].

use super::csv::write_csv;
use super::heatmap::{write_heatmap_png, Heatmap, Palette};
use super::json::write_json;
use super::plot::{write_png_stacked, LegendCorner, Plot, Series};
use super::stokes::cross_section;
use super::vtk::{write_pvd, write_vtu, DataArray, UnstructuredGrid};
use super::OutputError;
use crate::preset::{FieldPlane, Scene, SwimmerPreset};
use crate::scene::self_intersection::SelfIntersection;
use crate::scene::swimmer::{ShellBody, SwimVelocity, SwimmerRun};
use crate::scene::swimmer_post::{FlowSlice, Frame, Shape};
use crate::scene::target_error::TargetOutcome;
use crate::scene::velocity_error::VelocityError;
use crate::solver::coupled::TimeStepReport;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Header of `trace.csv` (units in the names: s, mm, N/(mm·A), N).
pub const TRACE_HEADER: [&str; 13] = [
    "step",
    "t_s",
    "dt_s",
    "x_mm",
    "y_mm",
    "z_mm",
    "bx_N_per_mm_A",
    "by_N_per_mm_A",
    "bz_N_per_mm_A",
    "newton_iterations",
    "residual",
    "net_fluid_force_N",
    "max_nodal_fluid_force_N",
];

/// One row of `trace.csv` per converged step.
pub fn trace_rows(steps: &[TimeStepReport]) -> Vec<Vec<f64>> {
    steps
        .iter()
        .map(|s| {
            let [x, y, z] = s.tracked;
            let [bx, by, bz] = s.field;
            vec![
                s.step as f64,
                s.time,
                s.dt,
                x,
                y,
                z,
                bx,
                by,
                bz,
                s.iterations as f64,
                s.residual,
                s.net_fluid_force,
                s.max_nodal_fluid_force,
            ]
        })
        .collect()
}

/// 1 for each triangle of a magnetic region, 0 otherwise.
pub fn magnetic_flags(body: &ShellBody) -> Vec<i32> {
    let mut flags = vec![0; body.mesh.triangles.len()];
    for region in &body.magnetic {
        for &e in &region.elements {
            if let Some(f) = flags.get_mut(e) {
                *f = 1;
            }
        }
    }
    flags
}

/// One VTK frame: the mesh at x_{n+1}; point data `displacement` (mm), `velocity` (the
/// step's mean velocity, mm/s), `traction` and `traction_magnitude` (N/mm², on the step's
/// fluid surface), `fluid_force` (the nodal forces M t of Eq. 33, N); cell data `magnetic`
/// (1 in a magnetic segment).
pub fn frame_grid(frame: &Frame, triangles: &[[usize; 3]], magnetic: &[i32]) -> UnstructuredGrid {
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let vectors = |name: &str, v: &[Vector3<f64>]| {
        DataArray::vectors(name, &v.iter().map(arr).collect::<Vec<_>>())
    };
    UnstructuredGrid {
        points: frame.positions.iter().map(arr).collect(),
        triangles: triangles.to_vec(),
        point_data: vec![
            vectors("displacement", &frame.displacement),
            vectors("velocity", &frame.velocity),
            vectors("traction", &frame.tractions),
            DataArray::scalars(
                "traction_magnitude",
                frame.tractions.iter().map(|t| t.norm()).collect(),
            ),
            vectors("fluid_force", &frame.fluid_forces),
        ],
        cell_data: vec![DataArray::integers("magnetic", magnetic.to_vec())],
    }
}

/// The v_z colour map, a diverging map symmetric about 0 (white: no vertical flow), with
/// the swimmer's cut drawn over it and, when V is known, an arrow of the swimming direction
/// in the top-left corner.
pub fn flow_map(name: &str, slice: &FlowSlice, velocity: Option<f64>) -> Heatmap {
    let [_, yc, zc] = slice.center;
    let h = slice.half_width;
    let direction = match velocity {
        Some(v) if v < 0.0 => "; arrow: swims towards −z",
        Some(v) if v > 0.0 => "; arrow: swims towards +z",
        _ => "",
    };
    let mut map = Heatmap::new(
        format!(
            "{name}: flow v_z (mm/s) on x = 0 at t = {:.4} s{direction}",
            slice.time_s
        ),
        "y (mm)",
        "z (mm)",
        "v_z (mm/s)",
        (yc - h, yc + h),
        (zc - h, zc + h),
        (slice.points, slice.points),
        slice.vz.clone(),
    );
    let m = slice.max_abs_vz_mm_per_s.max(1e-300);
    map.value_range = Some((-m, m));
    map.palette = Palette::Diverging;
    map.lines = cross_section(&slice.surface, FieldPlane::Yz, 0.0);
    if let Some(v) = velocity.filter(|v| *v != 0.0) {
        map.lines
            .extend(arrow((yc - 0.8 * h, zc + 0.75 * h), 0.25 * h * v.signum()));
    }
    map
}

/// An arrow along z from `tail` (y, z) of signed length `length` (mm): its shaft and head.
fn arrow((y, z): (f64, f64), length: f64) -> Vec<Vec<(f64, f64)>> {
    let tip = (y, z + length);
    let barb = 0.3 * length.abs();
    let back = z + length - 0.3 * length;
    vec![
        vec![(y, z), tip],
        vec![(y - barb, back), tip, (y + barb, back)],
    ]
}

/// z(t) of the tracked point (paper Fig. 7): the trace, the periodic points and the fitted
/// line of the average velocity, and the phase boundaries as vertical lines.
pub fn z_plot(
    name: &str,
    steps: &[TimeStepReport],
    velocity: Option<&SwimVelocity>,
    velocity_error: Option<f64>,
    boundaries: &[f64],
    body_lengths_per_period: Option<f64>,
) -> Plot {
    let error = velocity_error.map_or_else(String::new, |e| format!(" ± {}", super::error_text(e)));
    let mut points: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    points.extend(steps.iter().map(|s| (s.time, s.tracked[2])));
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let title = match (velocity, body_lengths_per_period) {
        (Some(v), Some(bl)) => format!(
            "{name}: z(t) of the middle piece; V = {:.4}{error} mm/s = {bl:.4} body lengths/period",
            v.mm_per_s
        ),
        _ => format!("{name}: z of the middle piece (no velocity fit: too few periods)"),
    };
    let mut plot = Plot::new(title, "t (s)", "z (mm)");
    plot.size = (1100, 620);
    plot.series
        .push(Series::line("z(t), tracked point", points, 0));
    if let Some(&first) = boundaries.first() {
        let label = if boundaries.len() == 1 {
            format!("phase boundary t = {first} s")
        } else {
            "phase boundaries".to_string()
        };
        plot.series.push(Series::vertical(label, boundaries, 6));
    }
    if let Some(v) = velocity {
        plot.series.push(Series::markers(
            "periodic points t_p1 + kT",
            v.points.iter().map(|p| (p[0], p[1])).collect(),
            1,
        ));
        plot.series.push(Series::line(
            format!("fit: V = {:.4}{error} mm/s", v.mm_per_s),
            fitted_line(v),
            2,
        ));
    }
    plot.legend = emptiest_corner(&plot.series[0].points, (lo, hi));
    plot
}

/// Periods of phase II the zoom panel of z_trace.png shows, at most.
pub const ZOOM_PERIODS: usize = 4;

/// The last periods of the fit (at most [`ZOOM_PERIODS`]), where V is read off: z(t) from
/// the periodic point that many periods before the last to the run's end, the periodic
/// points and the fitted line, on axes of their own (the overview gives phase II a few
/// percent of its height). `None` without a velocity fit.
pub fn z_zoom_plot(
    steps: &[TimeStepReport],
    velocity: Option<&SwimVelocity>,
    velocity_error: Option<f64>,
) -> Option<Plot> {
    let v = velocity?;
    let n = v.points.len();
    let shown = ZOOM_PERIODS.min(n.saturating_sub(1)).max(1);
    let from = v.points.get(n.checked_sub(shown + 1)?)?[0];
    let trace: Vec<(f64, f64)> = steps
        .iter()
        .filter(|s| s.time >= from)
        .map(|s| (s.time, s.tracked[2]))
        .collect();
    let error = velocity_error.map_or_else(String::new, |e| format!(" ± {}", super::error_text(e)));
    let mut plot = Plot::new(
        format!("the last {shown} periods of phase II, where V is fitted"),
        "t (s)",
        "z (mm)",
    );
    let (lo, hi) = trace
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let legend = emptiest_corner(&trace, (lo, hi));
    plot.series.push(Series::line("z(t)", trace, 0));
    plot.series.push(Series::markers(
        "periodic points",
        v.points
            .iter()
            .filter(|p| p[0] >= from)
            .map(|p| (p[0], p[1]))
            .collect(),
        1,
    ));
    let end = v.points[n - 1][0];
    plot.series.push(Series::line(
        format!("fit: V = {:.4}{error} mm/s", v.mm_per_s),
        fitted_line_over(v, from, end),
        2,
    ));
    plot.legend = legend;
    Some(plot)
}

/// z_trace.png: the whole run ([`z_plot`]) above, the zoom of phase II ([`z_zoom_plot`])
/// below when there is a fit; each with its share of the image's height.
pub fn z_trace_panels(overview: Plot, zoom: Option<Plot>) -> (Vec<(Plot, f64)>, (u32, u32)) {
    match zoom {
        Some(zoom) => (vec![(overview, 0.56), (zoom, 0.44)], (1100, 1000)),
        None => {
            let size = overview.size;
            (vec![(overview, 1.0)], size)
        }
    }
}

/// The corner of the plot whose box (two fifths of the width, two fifths of the height)
/// holds the fewest of `points` (t, z), z spanning `(lo, hi)`: where the legend covers
/// the least of the trace.
fn emptiest_corner(points: &[(f64, f64)], (lo, hi): (f64, f64)) -> LegendCorner {
    let t0 = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let t1 = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let duration = (t1 - t0).max(1e-300);
    let span = (hi - lo).max(1e-300);
    let count = |left: bool, upper: bool| {
        points
            .iter()
            .filter(|&&(t, z)| {
                let (u, v) = ((t - t0) / duration, (z - lo) / span);
                (if left { u < 0.4 } else { u > 0.6 }) && (if upper { v > 0.6 } else { v < 0.4 })
            })
            .count()
    };
    [
        (LegendCorner::UpperLeft, count(true, true)),
        (LegendCorner::UpperRight, count(false, true)),
        (LegendCorner::LowerLeft, count(true, false)),
        (LegendCorner::LowerRight, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|&(_, n)| n)
    .map_or(LegendCorner::UpperLeft, |(c, _)| c)
}

/// The least-squares line through the periodic points, over their time span.
fn fitted_line(v: &SwimVelocity) -> Vec<(f64, f64)> {
    match (v.points.first(), v.points.last()) {
        (Some(a), Some(b)) => fitted_line_over(v, a[0], b[0]),
        _ => Vec::new(),
    }
}

/// The least-squares line through the periodic points (through their mean, slope V) from
/// `t0` to `t1` (s).
fn fitted_line_over(v: &SwimVelocity, t0: f64, t1: f64) -> Vec<(f64, f64)> {
    let n = v.points.len().max(1) as f64;
    let (mt, mz) = v
        .points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    [t0, t1]
        .iter()
        .map(|&t| (t, mz + v.mm_per_s * (t - mt)))
        .collect()
}

/// Wall times of the run (s): the coupled solver's split, and the post-processing.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Timings {
    pub h_assembly_s: f64,
    pub h_factor_s: f64,
    pub fluid_stiffness_s: f64,
    pub structure_assembly_s: f64,
    pub newton_solve_s: f64,
    /// Tractions of the VTK frames and the flow slice.
    pub post_processing_s: f64,
    /// The self-intersection tests after every step.
    pub self_intersection_check_s: f64,
}

/// What `summary.json` holds. Lengths in mm, times in s, forces in N.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SwimmerSummary {
    pub preset: String,
    pub description: String,
    pub scene: Scene,
    /// Average swimming velocity dz/dt (mm/s) through the periodic points; `null` with
    /// fewer than two of them.
    pub velocity_mm_per_s: Option<f64>,
    /// The estimated error of V (mm/s): the sum of the terms in `velocity_error`; `null`
    /// when not estimated (`--no-error-estimate`, no velocity).
    pub velocity_error_estimate_mm_per_s: Option<f64>,
    /// The estimate's terms (time, mesh, fit) and its companion runs' velocities.
    pub velocity_error: Option<VelocityError>,
    /// With `--target-error`: the target, whether it was met, and every level's resolution,
    /// V and estimate (the files are the last level's); `null` otherwise.
    pub target_error: Option<TargetOutcome>,
    /// V·T / body_length; `null` without a velocity or an oscillation.
    pub body_lengths_per_period: Option<f64>,
    /// B + 2L (mm).
    pub body_length_mm: f64,
    /// Period T of the first oscillation phase (s).
    pub period_s: Option<f64>,
    /// Eq. 42's numbers from the first oscillation phase.
    #[serde(rename = "L_star")]
    pub l_star: Option<f64>,
    #[serde(rename = "M_n")]
    pub m_n: Option<f64>,
    #[serde(rename = "F_n")]
    pub f_n: Option<f64>,
    /// The (t s, z mm) points of the velocity fit.
    pub periodic_points: Vec<[f64; 2]>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub step_cuts: usize,
    /// Whole run: solve, post-processing and writing (s).
    pub wall_time_s: f64,
    /// The coupled solve alone (s).
    pub solve_time_s: f64,
    pub timings: Timings,
    /// Largest |Σ f_f| over the steps (N): zero for a force-free swimmer.
    pub max_net_fluid_force_n: f64,
    /// The largest |Σ f_f| / max_k |f_f,k| over the steps.
    pub max_net_fluid_force_ratio: f64,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    /// Whether the x ≥ 0 half of the mirror-symmetric body was solved (`time.mirror_symmetry`;
    /// `dofs` are then the half's).
    pub mirror_half: bool,
    /// Time (s) and tracked position (mm) at the end.
    pub final_time_s: f64,
    pub final_tracked_mm: [f64; 3],
    /// Times (s) of the shapes in snapshots.png.
    pub snapshot_times_s: Vec<f64>,
    /// Frames written to the VTK series.
    pub vtk_frames: usize,
    /// The flow slice of flow_vz.png; `null` when not written.
    pub flow_slice: Option<FlowSlice>,
    /// When parts of the mid-surface first passed through each other (`first_time_s`,
    /// `last_time_s` in s, `steps`, the pair counts `first_pairs` and `max_pairs`, and an
    /// `example_triangles` pair with its `example_parts`); `null` when they never did. There
    /// is no contact model, so the results after `first_time_s` are not physical.
    pub self_intersection: Option<SelfIntersection>,
}

/// Paths of the files [`write_run`] produced (`None`: not asked for).
#[derive(Clone, Debug)]
pub struct RunFiles {
    pub dir: PathBuf,
    pub preset: PathBuf,
    pub trace: PathBuf,
    pub summary: PathBuf,
    pub z_trace: PathBuf,
    pub snapshots: Option<PathBuf>,
    pub flow: Option<PathBuf>,
    pub pvd: Option<PathBuf>,
}

/// The computed results ready to write.
pub struct RunOutput<'a> {
    pub preset: &'a SwimmerPreset,
    pub run: &'a SwimmerRun,
    pub velocity: Option<&'a SwimVelocity>,
    pub body: &'a ShellBody,
    /// The shapes of `snapshots.png`.
    pub snapshots: &'a [Shape],
    /// The VTK frames.
    pub frames: &'a [Frame],
    pub summary: &'a SwimmerSummary,
}

/// Writes every file into `dir` (created).
pub fn write_run(dir: &Path, out: &RunOutput) -> Result<RunFiles, OutputError> {
    let p = out.preset;
    let files = RunFiles {
        dir: dir.to_path_buf(),
        preset: dir.join("preset.toml"),
        trace: dir.join("trace.csv"),
        summary: dir.join("summary.json"),
        z_trace: dir.join("z_trace.png"),
        snapshots: (p.output.snapshots > 0).then(|| dir.join("snapshots.png")),
        flow: out
            .summary
            .flow_slice
            .as_ref()
            .map(|_| dir.join("flow_vz.png")),
        pvd: (!out.frames.is_empty()).then(|| dir.join("swimmer.pvd")),
    };
    super::write_preset_toml(&files.preset, p.to_toml_string())?;
    write_csv(&files.trace, &TRACE_HEADER, &trace_rows(&out.run.steps))?;
    let plot = z_plot(
        &p.name,
        &out.run.steps,
        out.velocity,
        out.summary.velocity_error_estimate_mm_per_s,
        &p.protocol.phase_boundaries(),
        out.summary.body_lengths_per_period,
    );
    let zoom = z_zoom_plot(
        &out.run.steps,
        out.velocity,
        out.summary.velocity_error_estimate_mm_per_s,
    );
    let (panels, size) = z_trace_panels(plot, zoom);
    write_png_stacked(&panels, size, &files.z_trace)?;
    if let Some(path) = &files.snapshots {
        let magnetic = magnetic_flags(out.body);
        let panels = super::shapes::Panels::new(
            format!("{}: deformed swimmer seen along x (y–z plane)", p.name),
            &out.body.mesh.triangles,
            &magnetic,
            out.snapshots,
        );
        super::shapes::write_panels_png(&panels, path)?;
    }
    if let (Some(path), Some(slice)) = (&files.flow, &out.summary.flow_slice) {
        let velocity = out.velocity.map(|v| v.mm_per_s);
        write_heatmap_png(&flow_map(&p.name, slice, velocity), path)?;
    }
    if let Some(path) = &files.pvd {
        write_frames(dir, path, out)?;
    }
    write_json(&files.summary, out.summary)?;
    Ok(files)
}

/// `frames/frame_XXXX.vtu` for every recorded frame and the `swimmer.pvd` collection
/// listing them with their times.
fn write_frames(dir: &Path, pvd: &Path, out: &RunOutput) -> Result<(), OutputError> {
    let magnetic = magnetic_flags(out.body);
    let mut entries = Vec::new();
    for (k, frame) in out.frames.iter().enumerate() {
        let name = format!("frames/frame_{k:04}.vtu");
        write_vtu(
            &dir.join(&name),
            &frame_grid(frame, &out.body.mesh.triangles, &magnetic),
        )?;
        entries.push((frame.time, name));
    }
    write_pvd(pvd, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_line_spans_the_points() {
        let v = SwimVelocity {
            mm_per_s: -2.0,
            points: vec![[1.0, 0.0], [2.0, -2.0], [3.0, -4.0]],
        };
        assert_eq!(fitted_line(&v), vec![(1.0, 0.0), (3.0, -4.0)]);
    }

    /// z = V t + A sin(2π t/T) sampled 16 times a period over ten periods: the zoom shows
    /// the last four, their five periodic points and a fit of slope V, its legend off the
    /// trace (which runs from upper left to lower right).
    #[test]
    fn the_zoom_shows_the_last_periods_with_their_points_and_fit() {
        let (v, a, period) = (-5.0, 0.05, 0.04);
        let z = |t: f64| v * t + a * (2.0 * std::f64::consts::PI * t / period).sin();
        let steps: Vec<TimeStepReport> = (1..=160)
            .map(|k| {
                let time = k as f64 * period / 16.0;
                TimeStepReport {
                    step: k,
                    time,
                    tracked: [0.0, 0.0, z(time)],
                    ..Default::default()
                }
            })
            .collect();
        let fit = SwimVelocity {
            mm_per_s: v,
            points: (1..=10)
                .map(|k| [k as f64 * period, z(k as f64 * period)])
                .collect(),
        };
        let zoom = z_zoom_plot(&steps, Some(&fit), Some(0.01)).unwrap();
        assert!(zoom.title.contains("last 4 periods"), "{}", zoom.title);
        let from = 6.0 * period;
        let trace = &zoom.series[0].points;
        assert!((trace[0].0 - from).abs() < 1e-12 && trace.len() == 4 * 16 + 1);
        assert_eq!(zoom.series[1].points.len(), 5);
        let line = &zoom.series[2].points;
        let slope = (line[1].1 - line[0].1) / (line[1].0 - line[0].0);
        assert!(
            (slope - v).abs() < 1e-9 && (line[0].0 - from).abs() < 1e-12,
            "{line:?}"
        );
        assert!(
            zoom.series[2].label.contains("± 0.01"),
            "{}",
            zoom.series[2].label
        );
        assert!(
            matches!(
                zoom.legend,
                LegendCorner::UpperRight | LegendCorner::LowerLeft
            ),
            "{:?}",
            zoom.legend
        );
        // two panels with a fit, the overview alone without
        let overview = z_plot("x", &steps, Some(&fit), None, &[], None);
        assert_eq!(z_trace_panels(overview.clone(), Some(zoom)).0.len(), 2);
        assert!(z_zoom_plot(&steps, None, None).is_none());
        assert_eq!(z_trace_panels(overview, None).0.len(), 1);
    }
}
