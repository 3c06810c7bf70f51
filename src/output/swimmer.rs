//! The output files of a swimmer run: `preset.toml` (resolved), `trace.csv` (every step),
//! `summary.json` (velocity, dimensionless numbers, counts, timers, the force-free check),
//! `z_trace.png` (z(t) of the tracked point, paper Fig. 7), `snapshots.png` (deformed shapes
//! in the y–z plane, Fig. 5), `flow_vz.png` (v_z on the plane x = 0 at the final step,
//! Fig. 6) and the VTK series `swimmer.pvd` + `frames/frame_XXXX.vtu`.
//!
//! The shapes at chosen times are captured during the run by a [`Recorder`] fed from the
//! solver's progress callback. Tractions are recomputed exactly as the solver's backward
//! Euler step saw them: H on the configuration at the step's start, `H t = (x_{n+1} − x_n)/Δt`
//! (Eqs. 31, 43), so the written tractions are force-free like the solver's.

use super::atomic::write_atomic;
use super::csv::write_csv;
use super::heatmap::{write_heatmap_png, Heatmap};
use super::json::write_json;
use super::plot::{write_png, LegendCorner, Plot, Series};
use super::stokes::cross_section;
use super::vtk::{write_pvd, write_vtu, DataArray, UnstructuredGrid};
use super::OutputError;
use crate::mesh::Mesh;
use crate::preset::{FieldPlane, Scene, SwimmerPreset};
use crate::scene::self_intersection::SelfIntersection;
use crate::scene::swimmer::{ShellBody, SwimVelocity, SwimmerRun};
use crate::shell::ShellModel;
use crate::solver::coupled::TimeStepReport;
use crate::stokes::assembly::{assemble_h, nodal_forces, Surface};
use crate::stokes::quadrature::Quadrature;
use crate::stokes::scene::solve_dense;
use crate::stokes::{BemOptions, Body, Motion, ResistanceScene, ResistanceSolution, StokesError};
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

/// The swimmer's shape at one time (mm).
#[derive(Clone, Debug)]
pub struct Shape {
    pub time: f64,
    pub x: Vec<Vector3<f64>>,
}

/// A converged step's start and end configurations: enough to recompute its tractions.
#[derive(Clone, Debug)]
pub struct StepShapes {
    /// Step number (from 1, as in `trace.csv`).
    pub step: usize,
    /// t_{n+1} and Δt (s).
    pub time: f64,
    pub dt: f64,
    /// x_n and x_{n+1} (mm).
    pub start: Vec<Vector3<f64>>,
    pub end: Vec<Vector3<f64>>,
    /// x_{n−1} (mm) when the step used BDF2.
    pub before: Option<Vec<Vector3<f64>>>,
}

/// Evenly spaced target times `first·Δ, …, t_end` with Δ = t_end / (count − 1 + first): with
/// `first = 0` the list starts at 0, with `first = 1` one spacing later.
fn targets(count: usize, t_end: f64, first: usize) -> Vec<f64> {
    let intervals = (count + first).saturating_sub(1).max(1) as f64;
    (first..count + first)
        .map(|j| t_end * j as f64 / intervals)
        .collect()
}

/// Captures shapes from the progress callback: snapshots at evenly spaced times from 0, VTK
/// frames at evenly spaced times after 0, and always the last step (for the flow slice).
/// A target is taken by the first step ending within half a step of it, so with a step
/// coarser than the spacing several targets share a step (and it is kept once).
#[derive(Clone, Debug)]
pub struct Recorder {
    snapshot_times: Vec<f64>,
    frame_times: Vec<f64>,
    next_snapshot: usize,
    next_frame: usize,
    pub snapshots: Vec<Shape>,
    pub frames: Vec<StepShapes>,
    /// The most recent step (the final one once the run is over).
    pub last: Option<StepShapes>,
    previous: Option<Vec<Vector3<f64>>>,
    before_previous: Option<Vec<Vector3<f64>>>,
}

/// Moves `next` past every target that step `r` reaches; whether it reached any.
fn reach(targets: &[f64], next: &mut usize, r: &TimeStepReport) -> bool {
    let first = *next;
    while *next < targets.len() && r.time >= targets[*next] - 0.5 * r.dt {
        *next += 1;
    }
    *next > first
}

impl Recorder {
    /// `snapshots` shapes (the first at t = 0) and `frames` frames over [0, `t_end`] (s).
    pub fn new(snapshots: usize, frames: usize, t_end: f64) -> Recorder {
        Recorder {
            snapshot_times: targets(snapshots, t_end, 0),
            frame_times: targets(frames, t_end, 1),
            next_snapshot: 0,
            next_frame: 0,
            snapshots: Vec::new(),
            frames: Vec::new(),
            last: None,
            previous: None,
            before_previous: None,
        }
    }

    /// Sees one converged step with the model at its end.
    pub fn record(&mut self, r: &TimeStepReport, model: &ShellModel) {
        let start = match self.previous.take() {
            Some(x) => x,
            None => {
                // the first step starts from the flat reference: the t = 0 snapshot
                if self.snapshot_times.first() == Some(&0.0) {
                    self.next_snapshot = 1;
                    self.snapshots.push(Shape {
                        time: 0.0,
                        x: model.reference.clone(),
                    });
                }
                model.reference.clone()
            }
        };
        if reach(&self.snapshot_times, &mut self.next_snapshot, r) {
            self.snapshots.push(Shape {
                time: r.time,
                x: model.x.clone(),
            });
        }
        let shapes = StepShapes {
            step: r.step,
            time: r.time,
            dt: r.dt,
            start: start.clone(),
            end: model.x.clone(),
            before: if r.bdf2 {
                self.before_previous.take()
            } else {
                None
            },
        };
        if reach(&self.frame_times, &mut self.next_frame, r) {
            self.frames.push(shapes.clone());
        }
        self.before_previous = Some(start);
        self.previous = Some(model.x.clone());
        self.last = Some(shapes);
    }
}

/// The fluid tractions (N/mm²) of a step as the coupled solver saw them: backward Euler
/// assembles H (Eq. 29) on the start configuration x_n and solves
/// `H t = (x_{n+1} − x_n)/Δt` at the nodes (Eq. 31 with the velocity of Eq. 43); BDF2 on
/// 2x_n − x_{n−1} with `H t = (3x_{n+1} − 4x_n + x_{n−1})/(2Δt)`.
pub fn step_tractions(
    shapes: &StepShapes,
    triangles: &[[usize; 3]],
    viscosity: f64,
    bem: BemOptions,
) -> Result<Vec<Vector3<f64>>, StokesError> {
    let mesh = start_mesh(shapes, triangles);
    let surface = Surface::new([&mesh]);
    let n3 = 3 * surface.node_count();
    let mut h = vec![0.0; n3 * n3];
    assemble_h(&surface, &Quadrature::new(bem), viscosity, &mut h, n3);
    let velocity: Vec<f64> = (0..shapes.start.len())
        .flat_map(|k| {
            let (a, b) = (shapes.start[k], shapes.end[k]);
            let v = match &shapes.before {
                Some(p) => (3.0 * b - 4.0 * a + p[k]) / (2.0 * shapes.dt),
                None => (b - a) / shapes.dt,
            };
            [v.x, v.y, v.z]
        })
        .collect();
    let t = solve_dense(&h, n3, &velocity)?;
    Ok(t.chunks(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect())
}

/// The configuration H was assembled on: x_n, or 2x_n − x_{n−1} for BDF2.
fn start_mesh(shapes: &StepShapes, triangles: &[[usize; 3]]) -> Mesh {
    let nodes = match &shapes.before {
        Some(p) => shapes
            .start
            .iter()
            .zip(p)
            .map(|(a, p)| 2.0 * a - p)
            .collect(),
        None => shapes.start.clone(),
    };
    Mesh {
        nodes,
        triangles: triangles.to_vec(),
        ..Default::default()
    }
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
/// step's backward Euler velocity, mm/s), `traction` and `traction_magnitude` (N/mm², on
/// the step-start surface), `fluid_force` (the nodal forces M t of Eq. 33, N); cell data
/// `magnetic` (1 in a magnetic segment).
pub fn frame_grid(
    shapes: &StepShapes,
    body: &ShellBody,
    magnetic: &[i32],
    tractions: &[Vector3<f64>],
) -> UnstructuredGrid {
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let displacement: Vec<[f64; 3]> = shapes
        .end
        .iter()
        .zip(&body.mesh.nodes)
        .map(|(x, x0)| arr(&(x - x0)))
        .collect();
    let velocity: Vec<[f64; 3]> = shapes
        .start
        .iter()
        .zip(&shapes.end)
        .map(|(a, b)| arr(&((b - a) / shapes.dt)))
        .collect();
    let forces = nodal_forces(&start_mesh(shapes, &body.mesh.triangles), tractions);
    UnstructuredGrid {
        points: shapes.end.iter().map(arr).collect(),
        triangles: body.mesh.triangles.clone(),
        point_data: vec![
            DataArray::vectors("displacement", &displacement),
            DataArray::vectors("velocity", &velocity),
            DataArray::vectors("traction", &tractions.iter().map(arr).collect::<Vec<_>>()),
            DataArray::scalars(
                "traction_magnitude",
                tractions.iter().map(|t| t.norm()).collect(),
            ),
            DataArray::vectors("fluid_force", &forces.iter().map(arr).collect::<Vec<_>>()),
        ],
        cell_data: vec![DataArray::integers("magnetic", magnetic.to_vec())],
    }
}

/// v_z on a square of the plane x = 0 at the end of a step.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FlowSlice {
    /// Time t_{n+1} of the step (s).
    pub time_s: f64,
    /// Centre (0, y, z) of the square (mm) and half its side (mm).
    pub center: [f64; 3],
    pub half_width: f64,
    /// Grid points per side.
    pub points: usize,
    /// Largest |v_z| on the slice (mm/s).
    pub max_abs_vz_mm_per_s: f64,
    #[serde(skip)]
    pub vz: Vec<f64>,
    /// The swimmer's cut by the plane (y, z in mm).
    #[serde(skip)]
    pub outline: Vec<Vec<(f64, f64)>>,
}

/// Centre (y, z) and the larger half-extent (mm) of a shape in the y–z plane.
fn yz_box(x: &[Vector3<f64>]) -> ((f64, f64), f64) {
    let (lo, hi) = x.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let c = (lo + hi) / 2.0;
    ((c.y, c.z), ((hi.y - lo.y).max(hi.z - lo.z) / 2.0).max(1e-9))
}

/// The flow u(x) = −∫ G t dA (Eq. 25) of a step's tractions on the start surface, its z
/// component on an `n` × `n` grid of the plane x = 0 around the swimmer. `half_width` (mm)
/// defaults to 1.2 × the larger half-extent of the swimmer in y and z.
pub fn flow_slice(
    shapes: &StepShapes,
    triangles: &[[usize; 3]],
    tractions: &[Vector3<f64>],
    viscosity: f64,
    bem: BemOptions,
    n: usize,
    half_width: Option<f64>,
) -> FlowSlice {
    let mesh = start_mesh(shapes, triangles);
    let ((yc, zc), extent) = yz_box(&shapes.start);
    let h = half_width.unwrap_or(1.2 * extent);
    let origin = Vector3::new(0.0, yc - h, zc - h);
    let grid = crate::stokes::field::plane_grid(
        origin,
        Vector3::new(0.0, 2.0 * h, 0.0),
        Vector3::new(0.0, 0.0, 2.0 * h),
        n,
        n,
    );
    let outline = cross_section(&mesh, FieldPlane::Yz, 0.0);
    let scene = ResistanceScene {
        viscosity,
        bodies: vec![Body {
            name: "swimmer".into(),
            mesh,
            motion: Motion::Still,
        }],
        options: bem,
    };
    let solution = ResistanceSolution {
        bodies: Vec::new(),
        tractions: vec![tractions.to_vec()],
        assembly_s: 0.0,
        solve_s: 0.0,
        unknowns: 3 * tractions.len(),
    };
    let u = crate::stokes::field::velocity(&scene, &solution, &grid);
    let vz: Vec<f64> = u.iter().map(|v| v.z).collect();
    let max = vz
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0, |m, v| v.abs().max(m));
    FlowSlice {
        time_s: shapes.time,
        center: [0.0, yc, zc],
        half_width: h,
        points: n,
        max_abs_vz_mm_per_s: max,
        vz,
        outline,
    }
}

/// The v_z colour map, symmetric about 0, with the swimmer's cut drawn over it.
pub fn flow_map(name: &str, slice: &FlowSlice) -> Heatmap {
    let [_, yc, zc] = slice.center;
    let h = slice.half_width;
    let mut map = Heatmap::new(
        format!(
            "{name}: flow v_z (mm/s) on the plane x = 0 at t = {:.4} s",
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
    map.lines = slice.outline.clone();
    map
}

/// z(t) of the tracked point (paper Fig. 7): the trace, the periodic points and the fitted
/// line of the average velocity, and the phase boundaries as vertical lines.
pub fn z_plot(
    name: &str,
    steps: &[TimeStepReport],
    velocity: Option<&SwimVelocity>,
    boundaries: &[f64],
    body_lengths_per_period: Option<f64>,
) -> Plot {
    let mut points: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    points.extend(steps.iter().map(|s| (s.time, s.tracked[2])));
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let title = match (velocity, body_lengths_per_period) {
        (Some(v), Some(bl)) => format!(
            "{name}: z(t) of the middle piece; V = {:.4} mm/s = {bl:.4} body lengths/period",
            v.mm_per_s
        ),
        _ => format!("{name}: z of the middle piece (no velocity fit: too few periods)"),
    };
    let mut plot = Plot::new(title, "t (s)", "z (mm)");
    plot.size = (1100, 620);
    plot.series
        .push(Series::line("z(t), tracked point", points, 0));
    for (k, &t) in boundaries.iter().enumerate() {
        let label = format!("phase boundary t = {t} s");
        let label = if k == 0 { label } else { String::new() };
        plot.series
            .push(Series::line(label, vec![(t, lo), (t, hi)], 6));
    }
    if let Some(v) = velocity {
        plot.series.push(Series::markers(
            "periodic points t_p1 + kT",
            v.points.iter().map(|p| (p[0], p[1])).collect(),
            1,
        ));
        plot.series.push(Series::line(
            format!("fit: V = {:.4} mm/s", v.mm_per_s),
            fitted_line(v),
            2,
        ));
    }
    let last = steps.last().map_or(0.0, |s| s.tracked[2]);
    plot.legend = if last < (lo + hi) / 2.0 {
        LegendCorner::LowerLeft
    } else {
        LegendCorner::UpperLeft
    };
    plot
}

/// The least-squares line through the periodic points, over their time span.
fn fitted_line(v: &SwimVelocity) -> Vec<(f64, f64)> {
    let n = v.points.len().max(1) as f64;
    let (mt, mz) = v
        .points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let ends = [v.points.first(), v.points.last()];
    ends.iter()
        .flatten()
        .map(|p| (p[0], mz + v.mm_per_s * (p[0] - mt)))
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
    pub recorder: &'a Recorder,
    /// Tractions of each recorded frame (N/mm²).
    pub frame_tractions: &'a [Vec<Vector3<f64>>],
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
        pvd: (!out.recorder.frames.is_empty()).then(|| dir.join("swimmer.pvd")),
    };
    let toml = p.to_toml_string().map_err(|e| OutputError::Serialize {
        path: files.preset.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&files.preset, toml.as_bytes())?;
    write_csv(&files.trace, &TRACE_HEADER, &trace_rows(&out.run.steps))?;
    let plot = z_plot(
        &p.name,
        &out.run.steps,
        out.velocity,
        &p.protocol.phase_boundaries(),
        out.summary.body_lengths_per_period,
    );
    write_png(&plot, &files.z_trace)?;
    if let Some(path) = &files.snapshots {
        let magnetic = magnetic_flags(out.body);
        let panels = super::shapes::Panels::new(
            format!("{}: deformed swimmer seen along x (y–z plane)", p.name),
            &out.body.mesh.triangles,
            &magnetic,
            &out.recorder.snapshots,
        );
        super::shapes::write_panels_png(&panels, path)?;
    }
    if let (Some(path), Some(slice)) = (&files.flow, &out.summary.flow_slice) {
        write_heatmap_png(&flow_map(&p.name, slice), path)?;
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
    for (k, (shapes, t)) in out
        .recorder
        .frames
        .iter()
        .zip(out.frame_tractions)
        .enumerate()
    {
        let name = format!("frames/frame_{k:04}.vtu");
        write_vtu(
            &dir.join(&name),
            &frame_grid(shapes, out.body, &magnetic, t),
        )?;
        entries.push((shapes.time, name));
    }
    write_pvd(pvd, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_are_evenly_spaced() {
        assert_eq!(targets(3, 1.0, 0), vec![0.0, 0.5, 1.0]);
        assert_eq!(targets(4, 2.0, 1), vec![0.5, 1.0, 1.5, 2.0]);
        assert_eq!(targets(1, 2.0, 0), vec![0.0]);
        assert_eq!(targets(1, 2.0, 1), vec![2.0]);
        assert!(targets(0, 2.0, 1).is_empty());
    }

    #[test]
    fn the_fitted_line_spans_the_points() {
        let v = SwimVelocity {
            mm_per_s: -2.0,
            points: vec![[1.0, 0.0], [2.0, -2.0], [3.0, -4.0]],
        };
        assert_eq!(fitted_line(&v), vec![(1.0, 0.0), (3.0, -4.0)]);
    }
}
