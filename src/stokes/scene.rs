//! Rigid-body resistance problems: bodies moving rigidly with prescribed velocities, walls held
//! still, in an unbounded fluid of viscosity μ. No shell mechanics and no field are built.

use super::assembly::{assemble_h, normal_weights, resultants, Surface};
use super::options::BemOptions;
use super::quadrature::Quadrature;
use super::resistance_matrix::{unit_motion, ResistanceMatrix};
use crate::mesh::Mesh;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Instant;

/// How a body moves (all bodies are rigid in a resistance scene).
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Rigid motion `u(x) = velocity + angular_velocity × (x − center)`
    /// (mm/s, rad/s, mm).
    Rigid {
        velocity: Vector3<f64>,
        angular_velocity: Vector3<f64>,
        center: Vector3<f64>,
    },
    /// Held still: a no-slip wall (u = 0).
    Still,
}

impl Motion {
    /// Surface velocity at `x` (mm/s).
    pub fn velocity_at(&self, x: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Motion::Rigid {
                velocity,
                angular_velocity,
                center,
            } => velocity + angular_velocity.cross(&(x - center)),
            Motion::Still => Vector3::zeros(),
        }
    }

    /// The point torques are taken about (mm): the rotation centre, or the origin for a wall.
    pub fn reference_point(&self) -> Vector3<f64> {
        match self {
            Motion::Rigid { center, .. } => *center,
            Motion::Still => Vector3::zeros(),
        }
    }
}

/// One surface of a scene.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name used in outputs.
    pub name: String,
    /// Triangles of the surface (mm). Closed surfaces must be oriented with outward normals.
    pub mesh: Mesh,
    pub motion: Motion,
}

/// A resistance problem: surfaces in an unbounded Stokes fluid.
#[derive(Clone, Debug)]
pub struct ResistanceScene {
    /// Dynamic viscosity μ (N·s/mm², > 0).
    pub viscosity: f64,
    pub bodies: Vec<Body>,
    pub options: BemOptions,
}

/// Per-body results.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BodyResult {
    pub name: String,
    /// Net force of the fluid on the body (N): ∫ t dA.
    pub force: [f64; 3],
    /// Net torque of the fluid on the body about its reference point (N·mm): ∫ (x − x₀) × t dA.
    pub torque: [f64; 3],
    /// The point the torque is taken about (mm).
    pub torque_point: [f64; 3],
    pub elements: usize,
    pub nodes: usize,
    /// Whether the surface is closed (then ∫ t·n dA = 0 was imposed, see [`ResistanceScene::solve`]).
    pub closed: bool,
}

/// The solved scene.
#[derive(Clone, Debug)]
pub struct ResistanceSolution {
    pub bodies: Vec<BodyResult>,
    /// Nodal fluid tractions on each body (N/mm²), indexed like `scene.bodies[b].mesh.nodes`.
    pub tractions: Vec<Vec<Vector3<f64>>>,
    /// Wall time of the H assembly (s).
    pub assembly_s: f64,
    /// Wall time of the dense LU factorization and solve (s).
    pub solve_s: f64,
    /// Total unknowns of the dense system (3 per node + one per closed surface).
    pub unknowns: usize,
    /// The resistance matrix of the moving (rigid) bodies, from the same factorisation
    /// ([`ResistanceScene::solve_with_resistance`]); `None` from [`ResistanceScene::solve`]
    /// or when every body is a still wall.
    pub resistance: Option<ResistanceMatrix>,
}

/// What can go wrong setting up or solving a Stokes problem.
#[derive(Debug, thiserror::Error)]
pub enum StokesError {
    #[error("viscosity must be > 0 N·s/mm², got {0}")]
    Viscosity(f64),
    #[error("the scene has no bodies")]
    NoBodies,
    #[error("body '{name}': {message}")]
    BadMesh { name: String, message: String },
    #[error("the BEM system is singular or ill-conditioned (relative residual {residual:e}); check for overlapping or duplicated surfaces")]
    Singular { residual: f64 },
}

impl ResistanceScene {
    /// Solves for the nodal tractions: collocation `H t = U` at every node (Eq. 31), with one
    /// extra equation per closed surface, then force and torque per body.
    ///
    /// **Null space.** On a closed surface the single layer maps `t = c n` to zero velocity
    /// (incompressibility: ∮ G n dA = 0), so H is nearly singular and t is fixed only up to
    /// c n. Each closed body b gets a Lagrange multiplier λ_b and the bordered system
    /// `[H  ν_b; ν_bᵀ  0] [t; λ] = [U; 0]` with `ν_b = ∫ N n dA` (Eq. 33's weights times the
    /// normal) selects the traction with `∫ t·n dA = 0`. The net force and torque do not
    /// depend on c (∮ n dA = 0 and ∮ x × n dA = 0), and λ_b returns ≈ 0 for rigid motions
    /// (they are compatible with a closed surface). The border is scaled to the size of H's
    /// diagonal so the LU pivots see comparable entries.
    pub fn solve(&self) -> Result<ResistanceSolution, StokesError> {
        self.solve_motions(false)
    }

    /// [`ResistanceScene::solve`], and with the same factorisation the six unit rigid motions
    /// of every moving body (the others held still) for the [`ResistanceMatrix`]: 6N more
    /// right-hand sides, which the studies that only need the prescribed motion skip.
    pub fn solve_with_resistance(&self) -> Result<ResistanceSolution, StokesError> {
        self.solve_motions(true)
    }

    fn solve_motions(&self, with_matrix: bool) -> Result<ResistanceSolution, StokesError> {
        self.check()?;
        let surface = Surface::new(self.bodies.iter().map(|b| &b.mesh));
        let quad = Quadrature::new(self.options);
        let closed: Vec<bool> = self.bodies.iter().map(|b| b.mesh.is_closed()).collect();
        let n3 = 3 * surface.node_count();
        let n = n3 + closed.iter().filter(|&&c| c).count();

        let start = Instant::now();
        let mut matrix = vec![0.0; n * n];
        assemble_h(&surface, &quad, self.viscosity, &mut matrix, n);
        self.add_null_space_border(&surface, &closed, &mut matrix, n);
        let assembly_s = start.elapsed().as_secs_f64();

        let start = Instant::now();
        let moving: Vec<usize> = (0..self.bodies.len())
            .filter(|&b| with_matrix && matches!(self.bodies[b].motion, Motion::Rigid { .. }))
            .collect();
        let mut columns = vec![self.prescribed_velocities(&surface, n)];
        for &b in &moving {
            columns.extend((0..6).map(|k| self.unit_velocities(&surface, n, b, k)));
        }
        let mut solutions = solve_dense_columns(&matrix, n, &columns)?;
        let solve_s = start.elapsed().as_secs_f64();
        let x = solutions.remove(0);
        let resistance =
            (!moving.is_empty()).then(|| self.resistance_matrix(&surface, &moving, &solutions));

        let mut tractions = Vec::with_capacity(self.bodies.len());
        let mut bodies = Vec::with_capacity(self.bodies.len());
        for (b, body) in self.bodies.iter().enumerate() {
            let t = Self::body_tractions(&surface, &x, b);
            let x0 = body.motion.reference_point();
            let (force, torque) = resultants(&body.mesh, &t, &x0);
            bodies.push(BodyResult {
                name: body.name.clone(),
                force: force.into(),
                torque: torque.into(),
                torque_point: x0.into(),
                elements: body.mesh.triangles.len(),
                nodes: body.mesh.nodes.len(),
                closed: closed[b],
            });
            tractions.push(t);
        }
        Ok(ResistanceSolution {
            bodies,
            tractions,
            assembly_s,
            solve_s,
            unknowns: n,
            resistance,
        })
    }

    /// The nodal tractions of body `b` in the solution `x` (N/mm²).
    fn body_tractions(surface: &Surface, x: &[f64], b: usize) -> Vec<Vector3<f64>> {
        (surface.offsets[b]..surface.offsets[b + 1])
            .map(|j| Vector3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2]))
            .collect()
    }

    /// R from the solutions of the unit motions, six per moving body in `moving`'s order.
    fn resistance_matrix(
        &self,
        surface: &Surface,
        moving: &[usize],
        solutions: &[Vec<f64>],
    ) -> ResistanceMatrix {
        let points: Vec<Vector3<f64>> = moving
            .iter()
            .map(|&b| self.bodies[b].motion.reference_point())
            .collect();
        let columns: Vec<Vec<([f64; 3], [f64; 3])>> = solutions
            .iter()
            .map(|x| {
                moving
                    .iter()
                    .zip(&points)
                    .map(|(&b, x0)| {
                        let t = Self::body_tractions(surface, x, b);
                        let (f, m) = resultants(&self.bodies[b].mesh, &t, x0);
                        (f.into(), m.into())
                    })
                    .collect()
            })
            .collect();
        ResistanceMatrix::new(
            moving
                .iter()
                .map(|&b| self.bodies[b].name.clone())
                .collect(),
            points.iter().map(|&p| p.into()).collect(),
            &columns,
        )
    }

    /// The right-hand side of unit rigid motion `k` ([`unit_motion`]) of body `b` about its
    /// reference point, every other surface still.
    fn unit_velocities(&self, surface: &Surface, n: usize, b: usize, k: usize) -> Vec<f64> {
        let (velocity, angular_velocity) = unit_motion(k);
        let motion = Motion::Rigid {
            velocity,
            angular_velocity,
            center: self.bodies[b].motion.reference_point(),
        };
        let mut rhs = vec![0.0; n];
        for j in surface.offsets[b]..surface.offsets[b + 1] {
            let u = motion.velocity_at(&surface.nodes[j]);
            rhs[3 * j..3 * j + 3].copy_from_slice(u.as_slice());
        }
        rhs
    }

    /// Rejects what the BEM cannot solve, naming the body.
    fn check(&self) -> Result<(), StokesError> {
        if !(self.viscosity.is_finite() && self.viscosity > 0.0) {
            return Err(StokesError::Viscosity(self.viscosity));
        }
        if self.bodies.is_empty() {
            return Err(StokesError::NoBodies);
        }
        for body in &self.bodies {
            let bad = |message: String| StokesError::BadMesh {
                name: body.name.clone(),
                message,
            };
            if body.mesh.triangles.is_empty() {
                return Err(bad("the mesh has no triangles".into()));
            }
            body.mesh.check().map_err(|e| bad(e.to_string()))?;
        }
        Ok(())
    }

    /// Rows and columns 3N + b of the bordered system (see [`ResistanceScene::solve`]).
    fn add_null_space_border(&self, surface: &Surface, closed: &[bool], m: &mut [f64], n: usize) {
        let n3 = 3 * surface.node_count();
        let diag = (0..n3).map(|i| m[i * n + i].abs()).sum::<f64>() / n3 as f64;
        let closed_bodies = (0..self.bodies.len()).filter(|&b| closed[b]);
        for (row, b) in (n3..).zip(closed_bodies) {
            let weights = normal_weights(
                surface,
                surface.element_offsets[b]..surface.element_offsets[b + 1],
            );
            let largest = weights.iter().map(|(_, w)| w.amax()).fold(0.0, f64::max);
            let s = diag / largest;
            for (j, w) in weights {
                for c in 0..3 {
                    m[row * n + 3 * j + c] = s * w[c];
                    m[(3 * j + c) * n + row] = s * w[c];
                }
            }
        }
    }

    /// Right-hand side: the prescribed velocity at every node, zeros on the border rows.
    fn prescribed_velocities(&self, surface: &Surface, n: usize) -> Vec<f64> {
        let mut rhs = vec![0.0; n];
        for (b, body) in self.bodies.iter().enumerate() {
            for j in surface.offsets[b]..surface.offsets[b + 1] {
                let u = body.motion.velocity_at(&surface.nodes[j]);
                rhs[3 * j..3 * j + 3].copy_from_slice(u.as_slice());
            }
        }
        rhs
    }
}

/// Solves the row-major n × n system by faer's dense LU with partial pivoting, and checks
/// the residual (a singular system, e.g. two coincident surfaces, is reported, not returned).
pub fn solve_dense(matrix: &[f64], n: usize, rhs: &[f64]) -> Result<Vec<f64>, StokesError> {
    let mut x = solve_dense_columns(matrix, n, std::slice::from_ref(&rhs.to_vec()))?;
    Ok(x.remove(0))
}

/// [`solve_dense`] for several right-hand sides from one factorisation, each residual checked.
pub fn solve_dense_columns(
    matrix: &[f64],
    n: usize,
    columns: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, StokesError> {
    // the row-major buffer read column-major is Aᵀ: factor Aᵀ = P L U and solve Aᵀᵀ x = b
    let at = faer::MatRef::from_column_major_slice(matrix, n, n);
    let lu = at.partial_piv_lu();
    // one column at a time: faer's solve of all the columns at once made the flow-field
    // evaluation that follows 3× slower on two threads (1.05 s → 3.1 s on the near-wall
    // preset, the same on one thread; cause not found), while 13 single solves cost 0.1–0.3 s
    // more than one
    use faer::linalg::solvers::Solve;
    let solved: Vec<Vec<f64>> = columns
        .iter()
        .map(|column| {
            let mut x = faer::Mat::from_fn(n, 1, |i, _| column[i]);
            lu.solve_transpose_in_place(x.as_mut());
            (0..n).map(|i| x[(i, 0)]).collect()
        })
        .collect();
    solved
        .into_iter()
        .zip(columns)
        .map(|(x, b)| {
            let residual = relative_residual(matrix, n, &x, b);
            if residual.is_nan() || residual > 1e-8 {
                return Err(StokesError::Singular { residual });
            }
            Ok(x)
        })
        .collect()
}

/// ‖A x − b‖ / ‖b‖ (or ‖A x‖ when b = 0) for the row-major A.
fn relative_residual(matrix: &[f64], n: usize, x: &[f64], b: &[f64]) -> f64 {
    let r2: f64 = matrix
        .par_chunks(n)
        .zip(b.par_iter())
        .map(|(row, bi)| {
            let ax: f64 = row.iter().zip(x).map(|(a, x)| a * x).sum();
            (ax - bi) * (ax - bi)
        })
        .sum();
    let b2: f64 = b.iter().map(|v| v * v).sum();
    (r2 / b2.max(f64::MIN_POSITIVE)).sqrt()
}
