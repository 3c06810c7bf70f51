//! Monolithic fluid–structure time stepping (paper appendix, Eqs. 43–45).
//!
//! Inertia is absent: at t_{n+1} the elastic, magnetic and viscous forces balance,
//! `f_int(U) − f_m(U, b(t_{n+1})) − f_ext − f_f = 0`, with backward Euler for the structural
//! velocity `U̇ = (U − U_n)/Δt` on the translations (the fluid sees no rotations: A of Eq. 30).
//! The fluid force on the nodes is `f_f = M t`, `t = H⁻¹ U̇` (Eqs. 31–33), so
//! `f_f = K_f (U − U_n)` with `K_f = M H⁻¹ / Δt` (Eq. 44). H and M are assembled on the
//! configuration at the start of the step and kept through its Newton iterations; the
//! tangent is `K_s − K_m − K_f` (Eq. 45), dense because K_f is. H carries the minus sign of
//! Eq. 25, so −K_f is positive: the fluid damps.
//!
//! [`TimeScheme::Bdf2`] replaces both first-order parts, the velocity and the lagged
//! geometry of H, by second-order ones (measured: the swimming velocity at 32 steps per
//! period is as close to the converged value as backward Euler's at about 256), and
//! [`TimeScheme::Bdf3`] by third-order ones (at 32 steps per period closer than BDF2's at
//! 64).
//!
//! The structure may be free (a swimmer): the fluid then supplies the stiffness against
//! rigid-body motion. A failed step is cut in half (and grows back after two successes)
//! down to `min_dt`; progress is reported after every converged step (and, to a
//! [`StepActivity`], inside one), and a cancellation flag is checked between steps and
//! between Newton iterations.

use super::activity::StepActivity;
use super::condense::{single_thread, solo_pools, Condenser};
use super::static_::NewtonOptions;
use crate::mesh::Mesh;
use crate::numerics::linalg::{dot, DenseLu};
use crate::shell::loads::LoadCase;
use crate::shell::model::Snapshot;
use crate::shell::ShellModel;
use crate::stokes::assembly::{assemble_h, assemble_h_mirrored, nodal_forces, Surface};
use crate::stokes::quadrature::Quadrature;
use crate::stokes::scene::solve_dense;
use crate::stokes::{BemOptions, StokesError};
use faer::linalg::solvers::Solve;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The fluid around the shell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Dynamic viscosity μ (N·s/mm²).
    pub viscosity: f64,
    pub bem: BemOptions,
}

/// Time-stepping options.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeOptions {
    /// Time step Δt (s).
    pub dt: f64,
    /// Start and end time (s).
    pub t_start: f64,
    pub t_end: f64,
    /// Smallest step (s) before giving up on a step that does not converge.
    pub min_dt: f64,
    /// Newton options: `max_iterations`, `tol_residual` (relative to the largest of the
    /// internal, fluid and external force norms), `tol_displacement` (relative to the model
    /// size) and `tol_rotation` (rad); the other fields are not used here.
    pub newton: NewtonOptions,
    /// How the structural velocity is discretised in the fluid force.
    pub scheme: TimeScheme,
    /// Where each step's Newton iterations start.
    pub predictor: Predictor,
}

/// The starting guess of a step's Newton iterations. It changes how many iterations a step
/// takes, and what it converges to only through the hinges: their update (Eq. 18) depends on
/// the path of the iterations at second order in their rotations (measured on the paper's
/// preset over 3.0 s: V by 1.0e-3, z(t) by up to 0.011 mm; without hinges the same z(t) to
/// 1e-6 mm).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Predictor {
    /// The state at the start of the step.
    #[default]
    Previous,
    /// Under a field of period `steps` steps: the start state moved as the state moved over
    /// the same step one period earlier (positions by that step's increments, triads by its
    /// rotations, hinge triads rebuilt on the moved axes), once a whole period of equal
    /// steps has been taken; the previous state
    /// before that, and again if Newton does not converge from the prediction within half
    /// its iteration budget (a start it can only correct slowly, and so loosely). In a periodic regime this
    /// guesses the arms' large rotation of each step without the stretch that a linearised
    /// rotation makes, which the first Newton iterations from the previous state spend
    /// undoing.
    Periodic { steps: usize },
}

/// The discretisation of the structural velocity U̇ the fluid sees (appendix, Eq. 43).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeScheme {
    /// The paper's backward Euler: U̇ = (U − U_n)/Δt, first order.
    #[default]
    BackwardEuler,
    /// Second-order backward differences: U̇ = (3U − 4U_n + U_{n−1})/(2Δt) after a step of
    /// the same size, the variable-step form after a change of step ([`structural_velocity`];
    /// backward Euler on the first step of a motion and after a step growth beyond
    /// [`BDF2_MAX_RATIO`]), with H and M assembled on the extrapolated end-of-step
    /// configuration U_n + ω(U_n − U_{n−1}) (2U_n − U_{n−1} for equal steps). The
    /// structure has no inertia, so U̇ is the only time derivative of the problem, and the
    /// lagged geometry of H the other first-order error of backward Euler.
    Bdf2,
    /// Third-order backward differences once three steps of one size have been taken:
    /// U̇ = (11U − 18U_n + 9U_{n−1} − 2U_{n−2})/(6Δt), with H and M on the quadratic
    /// extrapolation 3U_n − 3U_{n−1} + U_{n−2}; BDF2 (variable-step) otherwise: after a
    /// change of step, and on the second step of a motion. BDF3 is stable on the whole
    /// negative real axis (A(86°)), where the eigenvalues of a viscous, inertia-free
    /// structure lie, and its error constant (3/22 Δt³ against BDF2's 2/9 Δt²) makes it
    /// about five times more accurate than BDF2 at 32 steps per period.
    Bdf3,
}

impl TimeScheme {
    /// The scheme's order of accuracy in Δt.
    pub fn order(self) -> usize {
        match self {
            TimeScheme::BackwardEuler => 1,
            TimeScheme::Bdf2 => 2,
            TimeScheme::Bdf3 => 3,
        }
    }
}

/// The last converged step of a run, which a following run's first step continues from
/// with BDF2 or BDF3: its start positions x_{n−1} (mm) and its size (s), and the start
/// x_{n−2} of the step before it when that was of the same size (for BDF3).
#[derive(Clone, Debug, PartialEq)]
pub struct StepHistory {
    pub start: Vec<Vector3<f64>>,
    pub dt: f64,
    pub earlier: Option<Vec<Vector3<f64>>>,
}

impl StepHistory {
    /// The history after a converged step of size `dt` from `start`, following `self` (the
    /// step before it, if any).
    pub fn after(previous: Option<StepHistory>, start: Vec<Vector3<f64>>, dt: f64) -> Self {
        let earlier = previous.filter(|h| same_step(h.dt, dt)).map(|h| h.start);
        StepHistory { start, dt, earlier }
    }

    /// The multistep look-back of a step of size `dt` after this one, if the scheme and the
    /// step ratio allow it: BDF3's two previous starts after equal steps, else BDF2's one.
    fn lookback(&self, scheme: TimeScheme, dt: f64) -> Option<Lookback<'_>> {
        let ratio = dt / self.dt;
        let multistep = matches!(scheme, TimeScheme::Bdf2 | TimeScheme::Bdf3);
        (multistep && ratio <= BDF2_MAX_RATIO * (1.0 + 1e-9)).then(|| Lookback {
            x: &self.start,
            ratio,
            earlier: self
                .earlier
                .as_deref()
                .filter(|_| scheme == TimeScheme::Bdf3 && same_step(self.dt, dt)),
        })
    }
}

/// Whether two step sizes are the same step (to round-off in the times that made them).
fn same_step(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// One converged time step.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct TimeStepReport {
    pub step: usize,
    /// t_{n+1} (s) and the step taken (s).
    pub time: f64,
    pub dt: f64,
    pub iterations: usize,
    /// Final relative residual.
    pub residual: f64,
    /// Position of the tracked node (mm).
    pub tracked: [f64; 3],
    /// Field at t_{n+1} (N/(mm·A)).
    pub field: [f64; 3],
    /// |Σ f_f| over the nodes (N): zero for a force-free swimmer.
    pub net_fluid_force: f64,
    /// max_k |f_f,k| (N).
    pub max_nodal_fluid_force: f64,
    /// The power the whole body spends on the fluid, −Σ_k f_f,k · U̇_k (N·mm/s = 10⁻³ W),
    /// with Eq. 43's velocity U̇ of the step: the discrete ∫ t·u dA, ≥ 0 (Stokes flow
    /// dissipates); zero without a fluid.
    pub fluid_power: f64,
    /// Whether the step used BDF2 (else backward Euler: the first step of a motion, after a
    /// step growth beyond [`BDF2_MAX_RATIO`], or with `TimeScheme::BackwardEuler`).
    pub bdf2: bool,
    /// Whether it used BDF3 (x_{n−2} too; `bdf2` is then set as well).
    pub bdf3: bool,
}

/// Timers of a transient run (s).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct TransientStats {
    pub wall_time_s: f64,
    pub h_assembly_s: f64,
    /// The LU of H and its solve with M / Δt, which gives K_f; the first structural
    /// assembly of each step with fluid runs beside the LU and is counted here.
    pub h_factor_s: f64,
    /// Building M / Δt, the right-hand sides of that solve.
    pub fluid_stiffness_s: f64,
    pub structure_assembly_s: f64,
    pub newton_solve_s: f64,
    pub steps: usize,
    pub newton_iterations: usize,
    pub step_cuts: usize,
    /// Steps whose Newton iterations failed from the periodic prediction (each then redone
    /// from the previous state).
    pub predictor_failures: usize,
}

/// Why a transient solve stopped.
#[derive(Debug, thiserror::Error)]
pub enum TransientError {
    /// The run cannot start or go on: bad time stepping, a model or mesh that cannot be
    /// built (a sliver triangle, a bad magnetic region), a singular BEM matrix. The message
    /// says which; the prefix is neutral, as these are not all time-stepping errors.
    #[error("cannot run: {0}")]
    Setup(String),
    #[error("Newton did not converge at t = {time:.6} s: the time step was cut below min_dt = {min_dt:e} s (last relative residual {residual:.3e})")]
    StepTooSmall {
        time: f64,
        min_dt: f64,
        residual: f64,
    },
    #[error("cancelled at t = {time:.6} s")]
    Cancelled { time: f64 },
}

/// The step before the current one, as BDF2 needs it: its start positions x_{n−1} (mm) and
/// the ratio ω = Δt_n / Δt_{n−1} of the current step to it; for BDF3 also x_{n−2}, present
/// only when the last three steps (the current one included) are of one size (ω = 1).
#[derive(Clone, Copy, Debug)]
pub struct Lookback<'a> {
    pub x: &'a [Vector3<f64>],
    pub ratio: f64,
    pub earlier: Option<&'a [Vector3<f64>]>,
}

/// The largest step growth ω = Δt_n/Δt_{n−1} that takes BDF2: variable-step BDF2 is
/// zero-stable for ω < 1 + √2 (Grigorieff 1983); a larger jump restarts with backward Euler.
pub const BDF2_MAX_RATIO: f64 = 2.0;

/// The configuration a step assembles H and M on: x_n for backward Euler (the paper's
/// choice, a first-order lag), and for BDF2 the linear extrapolation to the step's end,
/// x_n + ω (x_n − x_{n−1}), which is second order like its velocity (Eq. 43); for BDF3 the
/// quadratic one, 3x_n − 3x_{n−1} + x_{n−2}, third order like its velocity.
pub fn fluid_geometry(x_n: &[Vector3<f64>], previous: Option<Lookback>) -> Vec<Vector3<f64>> {
    match previous {
        Some(Lookback {
            x: x1,
            earlier: Some(x2),
            ..
        }) => x_n
            .iter()
            .zip(x1)
            .zip(x2)
            .map(|((x, y), z)| 3.0 * (x - y) + z)
            .collect(),
        Some(p) => x_n
            .iter()
            .zip(p.x)
            .map(|(x, b)| x + p.ratio * (x - b))
            .collect(),
        None => x_n.to_vec(),
    }
}

/// The structural velocity U̇ the fluid sees over a step from x_n to x_{n+1} (Eq. 43):
/// `(x_{n+1} − x_n)/Δt`, or with x_{n−1} (BDF2 with step ratio ω) the variable-step form
/// `[(1 + 2ω)/(1 + ω) x_{n+1} − (1 + ω) x_n + ω²/(1 + ω) x_{n−1}]/Δt`, which is
/// `(3x_{n+1} − 4x_n + x_{n−1})/(2Δt)` for equal steps; with x_{n−2} too (BDF3, equal steps)
/// `(11x_{n+1} − 18x_n + 9x_{n−1} − 2x_{n−2})/(6Δt)`. The Newton iterations use the same
/// U̇ in the form of [`velocity_reference`].
pub fn structural_velocity(
    x_n: &[Vector3<f64>],
    x_end: &[Vector3<f64>],
    previous: Option<Lookback>,
    dt: f64,
) -> Vec<Vector3<f64>> {
    let (weight, reference) = velocity_reference(x_n, previous);
    x_end
        .iter()
        .zip(&reference)
        .map(|(x, r)| weight * (x - r) / dt)
        .collect()
}

/// Eq. 43's U̇ as `w (x − x_ref)/Δt`, linear in the unknown end positions x, for the fluid
/// force `f_f = w K_f (x − x_ref)` of the Newton iterations: backward Euler w = 1, x_ref =
/// x_n; BDF2 with step ratio ω: w = (1 + 2ω)/(1 + ω) and
/// x_ref = [(1 + ω) x_n − ω²/(1 + ω) x_{n−1}]/w (equal steps: w = 3/2,
/// x_ref = x_n + (x_n − x_{n−1})/3); BDF3 w = 11/6, x_ref = (18x_n − 9x_{n−1} + 2x_{n−2})/11.
fn velocity_reference(
    x_n: &[Vector3<f64>],
    previous: Option<Lookback>,
) -> (f64, Vec<Vector3<f64>>) {
    match previous {
        Some(Lookback {
            x: x1,
            earlier: Some(x2),
            ..
        }) => {
            let reference = x_n
                .iter()
                .zip(x1)
                .zip(x2)
                .map(|((x, y), z)| (18.0 * x - 9.0 * y + 2.0 * z) / 11.0)
                .collect();
            (11.0 / 6.0, reference)
        }
        Some(p) => {
            let w = p.ratio;
            let weight = (1.0 + 2.0 * w) / (1.0 + w);
            let (a, b) = ((1.0 + w) / weight, w * w / (1.0 + w) / weight);
            let reference = x_n.iter().zip(p.x).map(|(x, y)| a * x - b * y).collect();
            (weight, reference)
        }
        None => (1.0, x_n.to_vec()),
    }
}

/// The fluid surface of a configuration: the shell's mid-surface triangles on `geometry`.
pub fn fluid_surface(triangles: &[[usize; 3]], geometry: Vec<Vector3<f64>>) -> Mesh {
    Mesh {
        nodes: geometry,
        triangles: triangles.to_vec(),
        ..Default::default()
    }
}

/// The single-layer matrix H of Eq. 29 on `mesh` (row-major, 3N × 3N, with the minus sign
/// of Eq. 25), with the fluid's viscosity and quadrature: the one assembly behind both the
/// step's K_f and its tractions. With `mirror` the mesh is the x ≥ 0 half of a surface
/// mirror symmetric about x = 0, its plane nodes at x = 0 exactly, and H the half's with the
/// images of its elements ([`assemble_h_mirrored`]).
fn assemble_fluid_h(mesh: &Mesh, fluid: &Fluid, mirror: bool) -> (Vec<f64>, usize) {
    let surface = Surface::new([mesh]);
    let n3 = 3 * surface.node_count();
    let mut h = vec![0.0; n3 * n3];
    let quad = Quadrature::new(fluid.bem);
    if mirror {
        let on_plane: Vec<bool> = mesh.nodes.iter().map(|p| p.x == 0.0).collect();
        assemble_h_mirrored(&surface, &on_plane, &quad, fluid.viscosity, &mut h, n3);
    } else {
        assemble_h(&surface, &quad, fluid.viscosity, &mut h, n3);
    }
    (h, n3)
}

/// The whole body's net fluid force (N) and largest nodal one from the nodal forces `ff`:
/// of a mirror half (`mirror`, plane nodes at x = 0 exactly in `x`) the whole has each force
/// off the plane twice, once reflected, and at each plane node twice the half's without
/// its x part (which is the reaction of the symmetry condition).
fn whole_fluid_forces(ff: &[Vector3<f64>], x: &[Vector3<f64>], mirror: bool) -> (f64, f64) {
    if !mirror {
        let net: Vector3<f64> = ff.iter().sum();
        return (net.norm(), ff.iter().map(|f| f.norm()).fold(0.0, f64::max));
    }
    let (mut net, mut largest) = (Vector3::zeros(), 0.0f64);
    for (f, p) in ff.iter().zip(x) {
        let yz = Vector3::new(0.0, f.y, f.z);
        net += 2.0 * yz;
        largest = largest.max(if p.x == 0.0 {
            2.0 * yz.norm()
        } else {
            f.norm()
        });
    }
    (net.norm(), largest)
}

/// The power a body spends on the fluid, −Σ_k f_k · u_k (N·mm/s), from the fluid's nodal
/// forces on it `ff` (N) and its nodal velocities (mm/s): the discrete ∫ t·u dA of the
/// single-layer solution. Of a mirror half (`mirror`, velocities with no x part on the plane)
/// the whole spends twice the half's: each node off the plane has its image with the
/// reflected force and velocity, and at a plane node the whole's force is twice the half's
/// y–z part.
pub fn fluid_power(ff: &[Vector3<f64>], velocity: &[Vector3<f64>], mirror: bool) -> f64 {
    let half: f64 = ff.iter().zip(velocity).map(|(f, u)| -f.dot(u)).sum();
    if mirror {
        2.0 * half
    } else {
        half
    }
}

/// The power (N·mm/s) needed to tow `surface` rigidly at `velocity` (mm/s) through the
/// fluid: the single-layer tractions of the uniform velocity (Eq. 31), their nodal forces
/// (Eq. 33) and [`fluid_power`]. With `mirror` the surface is the x ≥ 0 half of a mirror
/// symmetric one (plane nodes at x = 0 exactly) and `velocity` must have no x part.
pub fn towing_power(
    surface: &Mesh,
    velocity: Vector3<f64>,
    fluid: &Fluid,
    mirror: bool,
) -> Result<f64, StokesError> {
    let (h, n3) = assemble_fluid_h(surface, fluid, mirror);
    let rhs: Vec<f64> = surface
        .nodes
        .iter()
        .flat_map(|_| [velocity.x, velocity.y, velocity.z])
        .collect();
    let t: Vec<Vector3<f64>> = solve_dense(&h, n3, &rhs)?
        .chunks(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect();
    let u = vec![velocity; surface.nodes.len()];
    Ok(fluid_power(&nodal_forces(surface, &t), &u, mirror))
}

/// The fluid tractions `t = H⁻¹ U̇` (Eq. 31) on `surface` for the nodal velocities
/// `velocity` (mm/s): what a step's fluid force `f_f = M t` (Eq. 33) is made of, when the
/// surface is the step's [`fluid_geometry`] and the velocity its [`structural_velocity`].
/// The tractions (N/mm²) are force-free like the step's fluid force.
pub fn fluid_tractions(
    surface: &Mesh,
    velocity: &[Vector3<f64>],
    fluid: &Fluid,
) -> Result<Vec<Vector3<f64>>, StokesError> {
    let (h, n3) = assemble_fluid_h(surface, fluid, false);
    let rhs: Vec<f64> = velocity.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let t = solve_dense(&h, n3, &rhs)?;
    Ok(t.chunks(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect())
}

/// The fluid operator of one step: `K_f = M H⁻¹ / Δt` over the translations (row-major,
/// 3N × 3N) on the surface `current`, and the result of `beside`, which runs on one core
/// while the other factors H (the LU runs on one thread, see below).
fn fluid_stiffness<R: Send>(
    current: &Mesh,
    fluid: &Fluid,
    dt: f64,
    mirror: bool,
    stats: &mut TransientStats,
    beside: impl FnOnce() -> R + Send,
) -> Result<(Vec<f64>, R), TransientError> {
    let start = Instant::now();
    let (h, n3) = assemble_fluid_h(current, fluid, mirror);
    stats.h_assembly_s += start.elapsed().as_secs_f64();
    let start = Instant::now();
    // the right-hand sides: M / Δt with the consistent M_kl = A (1 + δ_kl)/12 (Eq. 33) per
    // component, column 3l + c holding M_kl / Δt in rows 3k + c (column-major)
    let mut kf = vec![0.0; n3 * n3];
    for (l, neighbours) in node_mass(current, dt).iter().enumerate() {
        for c in 0..3 {
            for &(k, m) in neighbours {
                kf[(3 * l + c) * n3 + 3 * k + c] = m;
            }
        }
    }
    stats.fluid_stiffness_s += start.elapsed().as_secs_f64();
    let start = Instant::now();
    // row-major H read column-major is Hᵀ, so solving with its LU in place gives the
    // column-major X = H⁻ᵀ M / Δt, and (M symmetric) X read row-major is Xᵀ = M H⁻¹ / Δt =
    // K_f: the product with M is done by the solve. One thread for the LU (faer's
    // two-thread LU of this size was measured twice as slow), then the columns split among
    // the cores, each block on one thread.
    let pools = solo_pools();
    let (lu, beside) = rayon::join(
        || pools[0].install(|| DenseLu::new(h, n3)),
        || pools[1 % pools.len()].install(beside),
    );
    let mut blocks = Vec::with_capacity(pools.len());
    let mut rest = faer::MatMut::from_column_major_slice_mut(&mut kf, n3, n3);
    for b in 0..pools.len() {
        let width = (b + 1) * n3 / pools.len() - b * n3 / pools.len();
        let (block, tail) = rest.split_at_col_mut(width);
        blocks.push(block);
        rest = tail;
    }
    blocks
        .into_par_iter()
        .zip(pools.par_iter())
        .for_each(|(block, pool)| pool.install(|| lu.solve_in_place(block)));
    if !kf.iter().all(|v| v.is_finite()) {
        return Err(TransientError::Setup(
            "the BEM matrix H is singular (overlapping surfaces?)".into(),
        ));
    }
    stats.h_factor_s += start.elapsed().as_secs_f64();
    Ok((kf, beside))
}

/// The consistent surface mass matrix of Eq. 33 divided by Δt, as per-node lists of
/// (node, M_kl / Δt).
fn node_mass(mesh: &Mesh, dt: f64) -> Vec<Vec<(usize, f64)>> {
    let mut mass: Vec<Vec<(usize, f64)>> = vec![Vec::new(); mesh.nodes.len()];
    for (e, tri) in mesh.triangles.iter().enumerate() {
        let a = mesh.triangle_area(e) / dt;
        for &k in tri {
            for &l in tri {
                let m = a * if k == l { 2.0 } else { 1.0 } / 12.0;
                match mass[k].iter_mut().find(|(n, _)| *n == l) {
                    Some(entry) => entry.1 += m,
                    None => mass[k].push((l, m)),
                }
            }
        }
    }
    mass
}

/// Integrates from `opts.t_start` to `opts.t_end`: the field `field(t)` (N/(mm·A)) acts on the
/// model's magnetic regions, `loads` (at λ = 1) are held constant, and `fluid` (if any)
/// resists the motion. `history` is the step before `opts.t_start` (None at the start of a
/// motion) and holds the last converged step on return, for BDF2 to continue across runs.
/// `progress` sees every converged step; any of the `cancel` flags stops the run between
/// steps or between the Newton iterations of a step (which is then undone).
#[allow(clippy::too_many_arguments)]
pub fn solve_transient(
    model: &mut ShellModel,
    loads: &LoadCase,
    field: &dyn Fn(f64) -> Vector3<f64>,
    fluid: Option<&Fluid>,
    opts: &TimeOptions,
    tracked_node: usize,
    history: &mut Option<StepHistory>,
    progress: &mut dyn FnMut(&TimeStepReport, &ShellModel),
    cancel: &[&AtomicBool],
    activity: Option<&StepActivity>,
) -> Result<TransientStats, TransientError> {
    let cancel = &|| cancel.iter().any(|c| c.load(Ordering::Relaxed));
    let valid = opts.dt > 0.0
        && opts.t_end > opts.t_start
        && opts.min_dt > 0.0
        && opts.min_dt <= opts.dt
        && opts.t_start.is_finite()
        && opts.t_end.is_finite();
    if !valid {
        return Err(TransientError::Setup(format!(
            "need dt > 0, t_end > t_start and 0 < min_dt ≤ dt (got dt = {}, t_start = {}, t_end = {}, min_dt = {})",
            opts.dt, opts.t_start, opts.t_end, opts.min_dt
        )));
    }
    if tracked_node >= model.node_count() {
        return Err(TransientError::Setup(format!(
            "tracked node {tracked_node} does not exist"
        )));
    }
    let wall = Instant::now();
    let condenser = Condenser::new(model);
    // end states of the last converged steps of equal size, oldest first (for the periodic
    // predictor), with the start state of the first of them
    let period = match opts.predictor {
        Predictor::Periodic { steps } if steps > 0 => steps,
        _ => 0,
    };
    let mut states: VecDeque<Snapshot> = VecDeque::new();
    let mut states_dt = 0.0;
    let mut predict = true;
    let mut stats = TransientStats::default();
    let (mut t, mut dt, mut successes, mut step) = (opts.t_start, opts.dt, 0usize, 0usize);
    let eps_t = 1e-12 * opts.t_end.abs().max(opts.dt);
    while t < opts.t_end - eps_t {
        if cancel() {
            return Err(TransientError::Cancelled { time: t });
        }
        let dt_step = dt.min(opts.t_end - t);
        let snapshot = model.snapshot();
        let b = field(t + dt_step);
        let previous = history
            .as_ref()
            .and_then(|h| h.lookback(opts.scheme, dt_step));
        let x_n = model.x.clone();
        let bdf2 = previous.is_some();
        let bdf3 = previous.is_some_and(|p| p.earlier.is_some());
        if period > 0 && (states_dt - dt_step).abs() > 1e-9 * dt_step {
            states.clear();
            states_dt = dt_step;
        }
        if period > 0 && states.is_empty() {
            states.push_back(snapshot.clone());
        }
        // the step one period back runs from states[1] to states[2]
        let guess = (predict && period > 0 && states.len() == period + 2 && periodic(&states))
            .then(|| (&states[1], &states[2]));
        let predicted = guess.is_some();
        // a prediction Newton cannot correct within half its iteration budget is a bad start
        // (it converges slowly, and loosely, where the previous state converges at once):
        // the step is then redone from the previous state
        if let Some(a) = activity {
            a.begin(t + dt_step, fluid.is_some());
        }
        let newton = NewtonOptions {
            max_iterations: if predicted {
                (opts.newton.max_iterations / 2).max(1)
            } else {
                opts.newton.max_iterations
            },
            ..opts.newton.clone()
        };
        match time_step(
            model, loads, b, fluid, dt_step, &newton, previous, guess, &condenser, &mut stats,
            cancel, activity,
        ) {
            Ok((iterations, residual, ff)) => {
                // before the history moves on: the power needs the step's U̇ (Eq. 43)
                let power = fluid.map_or(0.0, |_| {
                    let velocity = structural_velocity(&x_n, &model.x, previous, dt_step);
                    fluid_power(&ff, &velocity, model.is_mirror_half())
                });
                predict = true;
                if period > 0 {
                    states.push_back(model.snapshot());
                    if states.len() > period + 2 {
                        states.pop_front();
                    }
                }
                *history = Some(StepHistory::after(history.take(), x_n, dt_step));
                t += dt_step;
                step += 1;
                stats.steps += 1;
                stats.newton_iterations += iterations;
                let (net, max_nodal) = whole_fluid_forces(&ff, &model.x, model.is_mirror_half());
                let x = model.x[tracked_node];
                progress(
                    &TimeStepReport {
                        step,
                        time: t,
                        dt: dt_step,
                        iterations,
                        residual,
                        tracked: [x.x, x.y, x.z],
                        field: [b.x, b.y, b.z],
                        net_fluid_force: net,
                        max_nodal_fluid_force: max_nodal,
                        fluid_power: power,
                        bdf2,
                        bdf3,
                    },
                    model,
                );
                successes += 1;
                if dt < opts.dt && successes >= 2 {
                    dt = (2.0 * dt).min(opts.dt);
                    successes = 0;
                }
            }
            Err(_) if cancel() => {
                // cancelled inside the step: the state goes back to the step's start
                model.restore(&snapshot);
                return Err(TransientError::Cancelled { time: t });
            }
            Err(_) if predicted => {
                // the same step again from the previous state
                model.restore(&snapshot);
                stats.predictor_failures += 1;
                predict = false;
            }
            Err(residual) => {
                model.restore(&snapshot);
                stats.step_cuts += 1;
                successes = 0;
                dt *= 0.5;
                if dt < opts.min_dt {
                    return Err(TransientError::StepTooSmall {
                        time: t,
                        min_dt: opts.min_dt,
                        residual,
                    });
                }
            }
        }
    }
    stats.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(stats)
}

/// Whether the motion has become periodic enough to predict from: the last step's
/// increments differ from those of the step one period before it (`states` holds the end
/// states of period + 1 steps and the start state of the first) by at most a tenth. Before
/// that (the start-up of an oscillation) a prediction can be worse than none, and Newton
/// from far away wanders.
fn periodic(states: &VecDeque<Snapshot>) -> bool {
    let m = states.len();
    let increments = |i: usize| {
        states[i + 1]
            .positions()
            .iter()
            .zip(states[i].positions())
            .map(|(b, a)| b - a)
    };
    let (mut change, mut size) = (0.0, 0.0);
    for (now, then) in increments(m - 2).zip(increments(0)) {
        change += (now - then).norm_squared();
        size += now.norm_squared();
    }
    change <= 0.01 * size
}

/// The tangent system `(K_s − K_m − K_f) x = rhs` solved whole by dense LU: the fallback
/// when the rotations cannot be condensed without pivoting.
fn solve_full(model: &ShellModel, k: &mut [f64], kf: Option<&[f64]>, rhs: &[f64]) -> Vec<f64> {
    let nfree = model.free_dofs();
    let nn = model.node_count();
    if let Some(kf) = kf {
        for i in 0..nn {
            for c in 0..3 {
                let Some(row) = model.free_index(model.dof_u(i, c)) else {
                    continue;
                };
                let kf_row = &kf[(3 * i + c) * 3 * nn..(3 * i + c + 1) * 3 * nn];
                for j in 0..nn {
                    for e in 0..3 {
                        if let Some(col) = model.free_index(model.dof_u(j, e)) {
                            k[row * nfree + col] -= kf_row[3 * j + e];
                        }
                    }
                }
            }
        }
    }
    // row-major K read column-major is Kᵀ: factor that and solve transposed
    let mut x = faer::Mat::from_fn(nfree, 1, |i, _| rhs[i]);
    let lu = faer::MatRef::from_column_major_slice(k, nfree, nfree).partial_piv_lu();
    lu.solve_transpose_in_place(x.as_mut());
    (0..nfree).map(|i| x[(i, 0)]).collect()
}

/// One time step (backward Euler, or BDF2 with `previous`) by Newton on the dense system; the iterations, final residual and
/// nodal fluid forces, or the last residual on failure. Directors are updated after every
/// iteration (the exact-rotation scheme of the static solver's default).
#[allow(clippy::too_many_arguments)]
fn time_step(
    model: &mut ShellModel,
    loads: &LoadCase,
    b: Vector3<f64>,
    fluid: Option<&Fluid>,
    dt: f64,
    newton: &NewtonOptions,
    previous: Option<Lookback>,
    guess: Option<(&Snapshot, &Snapshot)>,
    condenser: &Condenser,
    stats: &mut TransientStats,
    cancel: &dyn Fn() -> bool,
    activity: Option<&StepActivity>,
) -> Result<(usize, f64, Vec<Vector3<f64>>), f64> {
    model.set_field(b);
    let nn = model.node_count();
    // f_f = M H⁻¹ U̇ = weight · K_f (x − x_start), K_f on the step's fluid geometry
    let (weight, x_start) = velocity_reference(&model.x, previous);
    let geometry = fluid_geometry(&model.x, previous);
    // the Newton iterations start from the prediction, whose assembly runs beside the LU of H
    let start_iterations = |model: &mut ShellModel| {
        if let Some((a, b)) = guess {
            model.advance_like(a, b);
        }
        model.assemble()
    };
    let (kf, first) = match fluid {
        Some(f) => {
            // the surface is built first: the model is lent to the assembly beside the LU
            let current = fluid_surface(&model.mesh.triangles, geometry);
            let mirror = model.is_mirror_half();
            let (kf, first) = fluid_stiffness(&current, f, dt / weight, mirror, stats, || {
                start_iterations(model)
            })
            .map_err(|_| f64::INFINITY)?;
            (Some(kf), first)
        }
        None => {
            let start = Instant::now();
            let first = start_iterations(model);
            stats.structure_assembly_s += start.elapsed().as_secs_f64();
            (None, first)
        }
    };
    let mut first = Some(first);
    let external = loads.external(model, 1.0);
    let length = model.length_scale();
    let nfree = model.free_dofs();
    let mut last_residual = f64::INFINITY;
    let mut last_du = f64::INFINITY;
    let mut last_dr = f64::INFINITY;
    // the residual of an internal force (full numbering): the free components, their norm
    // relative to the largest of the internal, fluid and external force norms (moments
    // divided by the model size), and the nodal fluid forces
    let residual = |model: &ShellModel, internal: &[f64]| {
        // fluid force f_f = K_f (x − x_n) on the translations
        let mut ff = vec![Vector3::zeros(); nn];
        if let Some(kf) = &kf {
            // current positions x + q_u (q ≠ 0 while a predictor is being corrected)
            let mut v = vec![0.0; 3 * nn];
            for k in 0..nn {
                for c in 0..3 {
                    v[3 * k + c] = model.x[k][c] + model.q[4 * k + c] - x_start[k][c];
                }
            }
            for (i, f) in ff.iter_mut().enumerate() {
                for c in 0..3 {
                    let row = &kf[(3 * i + c) * 3 * nn..(3 * i + c + 1) * 3 * nn];
                    f[c] = dot(row, &v);
                }
            }
        }
        // the magnetic couples are inside `internal` (which tends to zero at equilibrium
        // when they are the only load), so they are measured on their own for the reference
        let magnetic = model.element_load_vector();
        let mut r = vec![0.0; nfree];
        let (mut scale_int, mut scale_f, mut scale_ext) = (0.0f64, 0.0f64, 0.0f64);
        let mut norm = 0.0f64;
        for d in 0..model.full_dofs() {
            let Some(i) = model.free_index(d) else {
                continue;
            };
            let s = if model.is_rotation(d) {
                1.0 / length
            } else {
                1.0
            };
            let fluid_part = if d < 4 * nn && d % 4 < 3 {
                ff[d / 4][d % 4]
            } else {
                0.0
            };
            r[i] = internal[d] - external[d] - fluid_part;
            norm += (r[i] * s).powi(2);
            scale_int += (internal[d] * s).powi(2);
            scale_f += fluid_part.powi(2);
            scale_ext += (external[d] * s).powi(2) + (magnetic[d] * s).powi(2);
        }
        let reference = scale_int
            .sqrt()
            .max(scale_f.sqrt())
            .max(scale_ext.sqrt())
            .max(1e-300);
        (r, norm.sqrt() / reference, reference, ff)
    };
    // positions carry round-off ε·L, which the stiffness turns into residual forces (the
    // floor of the static solver, `static_::residual_norms`)
    let floor = |stiffness: f64, reference: f64| {
        10.0 * f64::EPSILON * length * stiffness * (nfree as f64).sqrt() / reference
    };
    let mut stiffness = 0.0f64;
    for it in 0..=newton.max_iterations {
        // a cancel is seen between Newton iterations, not only between steps: a step of a
        // heavy mesh takes seconds
        if it > 0 && cancel() {
            return Err(last_residual);
        }
        if let Some(a) = activity {
            a.newton(it, (it > 0).then_some(last_residual));
        }
        // once the corrections are within their tolerances convergence is likely: check it
        // on the force alone first, which costs a third of an assembly with the tangent (the
        // static solver's check); the bubble residual, which that force leaves out, is held
        // to the same tolerance
        if it > 0 && last_du <= newton.tol_displacement * length && last_dr <= newton.tol_rotation {
            let start = Instant::now();
            let forces = model.assemble_force();
            stats.structure_assembly_s += start.elapsed().as_secs_f64();
            let (_, rel, reference, ff) = residual(model, &forces.internal);
            let rel = rel.max(forces.bubble_residual / length / reference);
            if rel <= newton.tol_residual.max(floor(stiffness, reference)) {
                return Ok((it, rel, ff));
            }
        }
        let asm = first.take().unwrap_or_else(|| {
            let start = Instant::now();
            let asm = model.assemble();
            stats.structure_assembly_s += start.elapsed().as_secs_f64();
            asm
        });
        stiffness = asm.stiffness;
        let (r, rel, reference, ff) = residual(model, &asm.internal);
        last_residual = rel;
        let floor = floor(stiffness, reference);
        if it > 0
            && last_residual <= newton.tol_residual.max(floor)
            && last_du <= newton.tol_displacement * length
            && last_dr <= newton.tol_rotation
        {
            return Ok((it, last_residual, ff));
        }
        if it == newton.max_iterations || !last_residual.is_finite() {
            break;
        }
        let start = Instant::now();
        let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
        let du = condenser
            .solve(&asm.tangent, kf.as_deref(), &rhs)
            .unwrap_or_else(|| {
                single_thread().install(|| {
                    solve_full(model, &mut model.dense_tangent(&asm), kf.as_deref(), &rhs)
                })
            });
        stats.newton_solve_s += start.elapsed().as_secs_f64();
        if du.iter().any(|v| !v.is_finite()) {
            break;
        }
        let full = model.expand(&du);
        last_du = 0.0;
        last_dr = 0.0;
        for (d, v) in full.iter().enumerate() {
            if model.is_rotation(d) {
                last_dr = last_dr.max(v.abs());
            } else {
                last_du = last_du.max(v.abs());
            }
        }
        model.apply_correction(&full, &asm);
        last_dr = last_dr.max(model.max_rotation_increment());
        model.update_directors();
    }
    Err(last_residual)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::stokes_drag;

    /// Positions of three nodes on a curved path, at t_{n−1}, t_n and t_{n+1}.
    fn path(t: f64) -> Vec<Vector3<f64>> {
        (0..3)
            .map(|k| Vector3::new(k as f64 + t * t, (k as f64 * t).sin(), 2.0 * t))
            .collect()
    }

    #[test]
    fn the_newton_form_of_the_velocity_is_eq_43s() {
        // equal steps and unequal ones (a cut step, a step growing back, a phase change)
        for (dt_prev, dt) in [(0.1, 0.1), (0.2, 0.1), (0.05, 0.1), (0.8, 0.1)] {
            let (before, start, end) = (path(0.0), path(dt_prev), path(dt_prev + dt));
            let lookback = Lookback {
                x: &before,
                ratio: dt / dt_prev,
                earlier: None,
            };
            for previous in [None, Some(lookback)] {
                let velocity = structural_velocity(&start, &end, previous, dt);
                let (weight, x_ref) = velocity_reference(&start, previous);
                for ((v, x), r) in velocity.iter().zip(&end).zip(&x_ref) {
                    let newton = weight * (x - r) / dt;
                    assert!((v - newton).norm() <= 1e-12 * v.norm(), "{v} vs {newton}");
                }
            }
            // BDF2 with any step ratio is exact on a quadratic path: d/dt (t², ·, 2t) = (2t, ·, 2)
            let t_end = dt_prev + dt;
            let bdf2 = structural_velocity(&start, &end, Some(lookback), dt);
            assert!(
                (bdf2[0].x - 2.0 * t_end).abs() < 1e-12 && (bdf2[0].z - 2.0).abs() < 1e-12,
                "{dt_prev} → {dt}: {}",
                bdf2[0]
            );
            // and its geometry is the linear extrapolation, exact on the linear z = 2t
            let extrapolated = fluid_geometry(&start, Some(lookback));
            assert!((extrapolated[1].z - 2.0 * t_end).abs() < 1e-12);
        }
        let start = path(0.1);
        assert_eq!(fluid_geometry(&start, None), start);
    }

    /// BDF3 (equal steps) is exact on a cubic path and its geometry, the quadratic
    /// extrapolation, on a quadratic one; its Newton form is the same velocity.
    #[test]
    fn bdf3_is_exact_on_a_cubic() {
        let cubic = |t: f64| -> Vec<Vector3<f64>> {
            (0..2)
                .map(|k| Vector3::new(t * t * t - k as f64 * t, 3.0 * t * t, (1.0 + t).powi(2)))
                .collect()
        };
        let dt = 0.07;
        let (x2, x1, x0, end) = (
            cubic(0.2),
            cubic(0.2 + dt),
            cubic(0.2 + 2.0 * dt),
            cubic(0.2 + 3.0 * dt),
        );
        let lookback = Lookback {
            x: &x1,
            ratio: 1.0,
            earlier: Some(&x2),
        };
        let t = 0.2 + 3.0 * dt;
        let v = structural_velocity(&x0, &end, Some(lookback), dt);
        for (k, v) in v.iter().enumerate() {
            let exact = Vector3::new(3.0 * t * t - k as f64, 6.0 * t, 2.0 * (1.0 + t));
            assert!((v - exact).norm() < 1e-11, "{v} vs {exact}");
        }
        let (weight, x_ref) = velocity_reference(&x0, Some(lookback));
        assert!((weight - 11.0 / 6.0).abs() < 1e-15);
        for ((v, x), r) in v.iter().zip(&end).zip(&x_ref) {
            assert!((v - weight * (x - r) / dt).norm() <= 1e-12 * v.norm());
        }
        // y = 3t² and z = (1 + t)² are quadratic: extrapolated exactly to the step's end
        let g = fluid_geometry(&x0, Some(lookback));
        assert!((g[0].y - end[0].y).abs() < 1e-12 && (g[1].z - end[1].z).abs() < 1e-12);
    }

    /// BDF3 needs three steps of one size: the history keeps x_{n−2} only after equal steps,
    /// and a BDF2 scheme never looks that far back.
    #[test]
    fn the_history_keeps_two_starts_only_after_equal_steps() {
        let x = |v: f64| vec![Vector3::new(v, 0.0, 0.0)];
        let first = StepHistory::after(None, x(0.0), 0.1);
        assert!(first.earlier.is_none());
        let equal = StepHistory::after(Some(first.clone()), x(1.0), 0.1);
        assert_eq!(equal.earlier, Some(x(0.0)));
        assert!(equal
            .lookback(TimeScheme::Bdf3, 0.1)
            .unwrap()
            .earlier
            .is_some());
        // a cut step, or BDF2: one look-back only
        assert!(equal
            .lookback(TimeScheme::Bdf3, 0.05)
            .unwrap()
            .earlier
            .is_none());
        assert!(equal
            .lookback(TimeScheme::Bdf2, 0.1)
            .unwrap()
            .earlier
            .is_none());
        assert!(equal.lookback(TimeScheme::BackwardEuler, 0.1).is_none());
        let changed = StepHistory::after(Some(first), x(1.0), 0.05);
        assert!(changed.earlier.is_none());
    }

    #[test]
    fn towing_a_sphere_takes_stokes_drag_times_speed() {
        // P = F U = 6π μ a U² (Stokes 1851), within the 2% of the drag test below
        let (mu, radius, speed) = (1e-9, 0.5, 4.0);
        let fluid = Fluid {
            viscosity: mu,
            bem: BemOptions::default(),
        };
        let sphere = Mesh::icosphere(Vector3::zeros(), radius, 2);
        let p = towing_power(&sphere, Vector3::new(0.0, 0.0, speed), &fluid, false).unwrap();
        let exact = stokes_drag(mu, radius, speed) * speed;
        assert!((p - exact).abs() < 0.02 * exact, "{p} vs {exact}");
    }

    #[test]
    fn a_mirror_half_tows_like_the_whole() {
        // Table 1's flat swimmer towed along z: the half with the mirrored fluid spends what
        // the whole does (the same single-layer problem, to the solve's round-off)
        let body = crate::mesh::SwimmerGeometry::default().build().unwrap();
        let half = crate::mesh::mirror::MirrorHalf::of(&body.mesh).unwrap();
        let fluid = Fluid {
            viscosity: 1e-9,
            bem: BemOptions::default(),
        };
        let v = Vector3::new(0.0, 0.0, -5.8);
        let whole = towing_power(&body.mesh, v, &fluid, false).unwrap();
        let mirrored = towing_power(&half.mesh, v, &fluid, true).unwrap();
        assert!(whole > 0.0);
        assert!(
            (whole - mirrored).abs() < 1e-9 * whole,
            "{whole} vs {mirrored}"
        );
    }

    #[test]
    fn a_translating_sphere_feels_stokes_drag() {
        let (mu, radius, speed) = (2.0, 0.5, 3.0);
        let fluid = Fluid {
            viscosity: mu,
            bem: BemOptions::default(),
        };
        let sphere = Mesh::icosphere(Vector3::zeros(), radius, 2);
        let velocity = vec![Vector3::new(0.0, 0.0, speed); sphere.nodes.len()];
        let t = fluid_tractions(&sphere, &velocity, &fluid).unwrap();
        let force: Vector3<f64> = nodal_forces(&sphere, &t).iter().sum();
        let drag = stokes_drag(mu, radius, speed);
        assert!(
            (force.z + drag).abs() < 0.02 * drag && force.xy().norm() < 1e-6 * drag,
            "{force} vs −{drag}"
        );
    }
}
