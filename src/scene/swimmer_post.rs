//! The post-processing physics of a swimmer run: the shapes and step configurations captured
//! during the run by a [`Recorder`], and from them the fluid tractions, nodal fluid forces
//! and velocities of the VTK frames ([`Frame`]) and the flow on a slice ([`FlowSlice`]).
//!
//! A step's tractions are recomputed exactly as the coupled solver's step saw them, with the
//! solver's own pieces ([`fluid_geometry`], [`structural_velocity`], [`fluid_tractions`]): H
//! (Eq. 29) on the configuration the step assembled it on, x_n for backward Euler and
//! 2x_n − x_{n−1} for BDF2, solved against the step's structural velocity (Eq. 31 with
//! Eq. 43). So the tractions are force-free like the solver's fluid force, and cannot drift
//! from what the step solved.

use super::swimmer::ShellBody;
use crate::mesh::Mesh;
use crate::shell::ShellModel;
use crate::solver::coupled::{
    fluid_geometry, fluid_surface, fluid_tractions, structural_velocity, Fluid, Lookback,
    TimeStepReport,
};
use crate::stokes::assembly::nodal_forces;
use crate::stokes::field::{flow_of_tractions, plane_grid};
use crate::stokes::StokesError;
use nalgebra::Vector3;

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
    /// x_{n−1} (mm) and the step ratio ω = Δt_n/Δt_{n−1} when the step used BDF2.
    pub before: Option<(Vec<Vector3<f64>>, f64)>,
    /// x_{n−2} (mm) when it used BDF3.
    pub earlier: Option<Vec<Vector3<f64>>>,
}

impl StepShapes {
    /// The surface the step assembled H on (x_n, or x_n + ω(x_n − x_{n−1}) for BDF2), with
    /// the body's `triangles`.
    pub fn fluid_surface(&self, triangles: &[[usize; 3]]) -> Mesh {
        fluid_surface(triangles, fluid_geometry(&self.start, self.lookback()))
    }

    /// The structural velocity the step's fluid saw (Eq. 43, mm/s).
    pub fn velocity(&self) -> Vec<Vector3<f64>> {
        structural_velocity(&self.start, &self.end, self.lookback(), self.dt)
    }

    fn lookback(&self) -> Option<Lookback<'_>> {
        self.before.as_ref().map(|(x, ratio)| Lookback {
            x,
            ratio: *ratio,
            earlier: self.earlier.as_deref(),
        })
    }

    /// The mean velocity over the step, `(x_{n+1} − x_n)/Δt` (mm/s): backward Euler's U̇,
    /// which the VTK frames show even for a BDF2 step.
    pub fn mean_velocity(&self) -> Vec<Vector3<f64>> {
        structural_velocity(&self.start, &self.end, None, self.dt)
    }
}

/// Evenly spaced target times `first·Δ, …, t_end` with Δ = t_end / (count − 1 + first): with
/// `first = 0` the list starts at 0, with `first = 1` one spacing later.
fn targets(count: usize, t_end: f64, first: usize) -> Vec<f64> {
    let intervals = (count + first).saturating_sub(1).max(1) as f64;
    (first..count + first)
        .map(|j| t_end * j as f64 / intervals)
        .collect()
}

/// The snapshot times: `count` evenly from 0 to `t_end`, or with a `period` shorter than
/// the run, the first ⌈count/2⌉ evenly from 0 to `t_end` − period and the rest evenly over
/// the last period, ending at `t_end`.
fn snapshot_targets(count: usize, t_end: f64, period: Option<f64>) -> Vec<f64> {
    let last = count / 2;
    match period.filter(|&p| p > 0.0 && p < t_end && last >= 1) {
        Some(p) => {
            let mut times = targets(count - last, t_end - p, 0);
            times.extend((1..=last).map(|k| t_end - p + p * k as f64 / last as f64));
            times
        }
        None => targets(count, t_end, 0),
    }
}

/// Captures shapes from the progress callback: snapshots at evenly spaced times from 0, VTK
/// frames at evenly spaced times after 0, and always the last step (for the flow slice).
/// A target is taken by the first step ending within half a step of it, so with a step
/// coarser than the spacing several targets share a step (and it is kept once). It keeps
/// x_{n−1} of every step, which a BDF2 step's tractions need.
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
    /// x_{n−1} and Δt_{n−1} of the step before the one being recorded.
    before_previous: Option<(Vec<Vector3<f64>>, f64)>,
    /// x_{n−2}, for a BDF3 step's tractions.
    before_before: Option<Vec<Vector3<f64>>>,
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
    /// With the `period` (s) of a periodic end, half the snapshots (the later ones) show
    /// the last period, where the swimmer swims, and the others the run before it.
    pub fn new(snapshots: usize, frames: usize, t_end: f64, period: Option<f64>) -> Recorder {
        Recorder {
            snapshot_times: snapshot_targets(snapshots, t_end, period),
            frame_times: targets(frames, t_end, 1),
            next_snapshot: 0,
            next_frame: 0,
            snapshots: Vec::new(),
            frames: Vec::new(),
            last: None,
            previous: None,
            before_previous: None,
            before_before: None,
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
        let before_previous = self.before_previous.take();
        let shapes = StepShapes {
            step: r.step,
            time: r.time,
            dt: r.dt,
            start: start.clone(),
            end: model.x.clone(),
            before: if r.bdf2 {
                before_previous
                    .as_ref()
                    .map(|(x, dt)| (x.clone(), r.dt / dt))
            } else {
                None
            },
            earlier: if r.bdf3 {
                self.before_before.take()
            } else {
                None
            },
        };
        if reach(&self.frame_times, &mut self.next_frame, r) {
            self.frames.push(shapes.clone());
        }
        self.before_before = before_previous.map(|(x, _)| x);
        self.before_previous = Some((start, r.dt));
        self.previous = Some(model.x.clone());
        self.last = Some(shapes);
    }
}

/// The fluid tractions (N/mm²) of a step as the coupled solver saw them: H on the step's
/// fluid surface solved against its structural velocity, `H t = U̇` (Eqs. 31, 43); one
/// dense BEM solve.
pub fn step_tractions(
    shapes: &StepShapes,
    triangles: &[[usize; 3]],
    fluid: &Fluid,
) -> Result<Vec<Vector3<f64>>, StokesError> {
    fluid_tractions(&shapes.fluid_surface(triangles), &shapes.velocity(), fluid)
}

/// What a VTK frame shows of a step, at the nodes.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Step number and t_{n+1} (s).
    pub step: usize,
    pub time: f64,
    /// x_{n+1} (mm) and its displacement from the body's reference (mm).
    pub positions: Vec<Vector3<f64>>,
    pub displacement: Vec<Vector3<f64>>,
    /// The step's mean velocity `(x_{n+1} − x_n)/Δt` (mm/s).
    pub velocity: Vec<Vector3<f64>>,
    /// The step's fluid tractions (N/mm², on its fluid surface).
    pub tractions: Vec<Vector3<f64>>,
    /// The nodal fluid forces `f_f = M t` (Eq. 33, N) on the same surface.
    pub fluid_forces: Vec<Vector3<f64>>,
}

impl Frame {
    /// The frame of a recorded step of `body` in `fluid` (one dense BEM solve).
    pub fn solve(
        shapes: &StepShapes,
        body: &ShellBody,
        fluid: &Fluid,
    ) -> Result<Frame, StokesError> {
        let surface = shapes.fluid_surface(&body.mesh.triangles);
        let tractions = fluid_tractions(&surface, &shapes.velocity(), fluid)?;
        Ok(Frame {
            step: shapes.step,
            time: shapes.time,
            positions: shapes.end.clone(),
            displacement: shapes
                .end
                .iter()
                .zip(&body.mesh.nodes)
                .map(|(x, x0)| x - x0)
                .collect(),
            velocity: shapes.mean_velocity(),
            fluid_forces: nodal_forces(&surface, &tractions),
            tractions,
        })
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
    /// v_z (mm/s) at the grid points, y fastest.
    #[serde(skip)]
    pub vz: Vec<f64>,
    /// The surface the tractions act on (the step's fluid surface), whose cut by the plane
    /// is drawn over the map.
    #[serde(skip)]
    pub surface: Mesh,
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

/// The flow u(x) = −∫ G t dA (Eq. 25) of a step's tractions on its fluid surface, its z
/// component on an `n` × `n` grid of the plane x = 0 around the swimmer. `half_width` (mm)
/// defaults to 1.2 × the larger half-extent of x_n in y and z.
pub fn flow_slice(
    shapes: &StepShapes,
    triangles: &[[usize; 3]],
    tractions: &[Vector3<f64>],
    fluid: &Fluid,
    n: usize,
    half_width: Option<f64>,
) -> FlowSlice {
    let surface = shapes.fluid_surface(triangles);
    let ((yc, zc), extent) = yz_box(&shapes.start);
    let h = half_width.unwrap_or(1.2 * extent);
    let origin = Vector3::new(0.0, yc - h, zc - h);
    let grid = plane_grid(
        origin,
        Vector3::new(0.0, 2.0 * h, 0.0),
        Vector3::new(0.0, 0.0, 2.0 * h),
        n,
        n,
    );
    let u = flow_of_tractions([&surface], tractions, fluid.viscosity, fluid.bem, &grid);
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
        surface,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_the_snapshots_show_the_last_period() {
        let t = snapshot_targets(8, 1.725, Some(0.0375));
        assert_eq!(t.len(), 8);
        assert_eq!(t[0], 0.0);
        assert!((t[3] - (1.725 - 0.0375)).abs() < 1e-12);
        for k in 1..=4 {
            assert!((t[3 + k] - (1.725 - 0.0375 + 0.0375 * k as f64 / 4.0)).abs() < 1e-12);
        }
        // without a period (or one as long as the run) they spread from 0
        assert_eq!(snapshot_targets(3, 3.0, None), vec![0.0, 1.5, 3.0]);
        assert_eq!(snapshot_targets(3, 3.0, Some(5.0)), vec![0.0, 1.5, 3.0]);
    }

    #[test]
    fn targets_are_evenly_spaced() {
        assert_eq!(targets(3, 1.0, 0), vec![0.0, 0.5, 1.0]);
        assert_eq!(targets(4, 2.0, 1), vec![0.5, 1.0, 1.5, 2.0]);
        assert_eq!(targets(1, 2.0, 0), vec![0.0]);
        assert_eq!(targets(1, 2.0, 1), vec![2.0]);
        assert!(targets(0, 2.0, 1).is_empty());
    }

    #[test]
    fn the_flow_box_holds_the_shape_in_y_and_z() {
        let x = [Vector3::new(5.0, -1.0, 2.0), Vector3::new(-5.0, 3.0, 3.0)];
        assert_eq!(yz_box(&x), ((1.0, 2.5), 2.0));
        assert_eq!(yz_box(&x[..1]), ((-1.0, 2.0), 1e-9));
    }
}
