//! Rigid-body resistance benchmarks (paper appendix, Figs. 16–19): a sphere translating in
//! unbounded fluid (Stokes' law) and parallel to a plane no-slip wall (Goldman, Cox & Brenner
//! 1967); and a flat body, the infinitely thin disk translating and rotating (Lamb 1932 §339),
//! whose traction is singular at the rim. A resistance scene builds only the surfaces and the
//! BEM: no shell, no field.

use crate::mesh::Mesh;
use crate::reference;
use crate::stokes::{BemOptions, Body, Motion, ResistanceScene, StokesError};
use nalgebra::Vector3;
use std::time::Instant;

/// A sphere mesh family, refined by `level`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SphereMesh {
    /// Subdivided icosahedron, `level` subdivisions (20·4^level triangles).
    Icosphere,
    /// Cube mapped to the sphere, `level` × `level` cells per face (12·level² triangles).
    CubeSphere,
    /// Icosphere with every node moved tangentially by up to 25% of the local edge length
    /// (seeded): an unstructured, non-uniform mesh.
    Perturbed,
}

impl SphereMesh {
    /// The mesh of radius `radius` (mm) centred at `center`.
    pub fn build(self, level: usize, center: Vector3<f64>, radius: f64) -> Mesh {
        match self {
            SphereMesh::Icosphere => Mesh::icosphere(center, radius, level),
            SphereMesh::CubeSphere => Mesh::cube_sphere(center, radius, level),
            SphereMesh::Perturbed => {
                Mesh::perturbed_icosphere(center, radius, level, 0.25, 0x5eed + level as u64)
            }
        }
    }
}

/// One sphere-drag solve against F = 6πμaU.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DragResult {
    pub mesh: SphereMesh,
    pub level: usize,
    pub elements: usize,
    pub nodes: usize,
    /// Computed drag F_x (N, the force of the fluid is −x for U along +x; reported positive).
    pub drag: f64,
    /// Stokes' law 6πμaU (N).
    pub reference: f64,
    /// |F_x − 6πμaU| / 6πμaU.
    pub rel_error: f64,
    /// |F_y| / |F_x| and |F_z| / |F_x|: spurious transverse forces.
    pub fy_over_fx: f64,
    pub fz_over_fx: f64,
    pub assembly_s: f64,
    pub solve_s: f64,
    pub wall_time_s: f64,
}

/// The paper's sphere (appendix): radius a = 0.1 mm, U = 0.5 mm/s along x, μ = 2 N·s/mm².
pub const PAPER_RADIUS: f64 = 0.1;
pub const PAPER_SPEED: f64 = 0.5;
pub const PAPER_VISCOSITY: f64 = 2.0;

/// Drag on the paper's sphere with one mesh.
pub fn sphere_drag(
    mesh: SphereMesh,
    level: usize,
    options: BemOptions,
) -> Result<DragResult, StokesError> {
    let start = Instant::now();
    let (a, u, mu) = (PAPER_RADIUS, PAPER_SPEED, PAPER_VISCOSITY);
    let scene = ResistanceScene {
        viscosity: mu,
        bodies: vec![Body {
            name: "sphere".into(),
            mesh: mesh.build(level, Vector3::zeros(), a),
            motion: translation(Vector3::new(u, 0.0, 0.0), Vector3::zeros()),
        }],
        options,
    };
    let sol = scene.solve()?;
    let f = sol.bodies[0].force;
    let reference = reference::stokes_drag(mu, a, u);
    Ok(DragResult {
        mesh,
        level,
        elements: sol.bodies[0].elements,
        nodes: sol.bodies[0].nodes,
        drag: -f[0],
        reference,
        rel_error: (-f[0] - reference).abs() / reference,
        fy_over_fx: (f[1] / f[0]).abs(),
        fz_over_fx: (f[2] / f[0]).abs(),
        assembly_s: sol.assembly_s,
        solve_s: sol.solve_s,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// Rigid translation with velocity `u` (mm/s), torques about `center`.
pub fn translation(u: Vector3<f64>, center: Vector3<f64>) -> Motion {
    Motion::Rigid {
        velocity: u,
        angular_velocity: Vector3::zeros(),
        center,
    }
}

/// Observed order of convergence between successive results, in terms of the element size
/// h ∝ N_elements^(−1/2): p = ln(e₁/e₂) / ln(h₁/h₂).
pub fn observed_orders(results: &[DragResult]) -> Vec<f64> {
    results
        .windows(2)
        .map(|w| {
            let h = (w[1].elements as f64 / w[0].elements as f64).sqrt();
            (w[0].rel_error / w[1].rel_error).ln() / h.ln()
        })
        .collect()
}

/// Meshes of the near-wall benchmark: the sphere graded towards the wall, the wall a square
/// plate graded towards the point under the sphere.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NearWallMesh {
    /// Icosphere subdivisions of the sphere.
    pub sphere_level: usize,
    /// Element size at the sphere's wall-facing pole relative to the uniform icosphere.
    pub sphere_ratio: f64,
    /// Wall side relative to the radius (the paper: 32).
    pub wall_side: f64,
    /// Wall divisions per side.
    pub wall_n: usize,
    /// Element size under the sphere relative to the uniform side/n.
    pub wall_ratio: f64,
}

/// One near-wall solve against Goldman–Cox–Brenner.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NearWallResult {
    pub h_over_a: f64,
    pub mesh: NearWallMesh,
    pub elements: usize,
    pub nodes: usize,
    /// F_x / (6πμaU) on the sphere.
    pub f_star: f64,
    /// The GCB value, if tabulated at this h/a.
    pub reference: Option<f64>,
    pub rel_error: Option<f64>,
    /// The near-singular rule's subdivision depth used (0 = off).
    pub max_depth: usize,
    pub assembly_s: f64,
    pub solve_s: f64,
    pub wall_time_s: f64,
}

/// Sphere of radius 1 mm at height h above the wall z = 0, translating along x at 1 mm/s,
/// μ = 1 N·s/mm² (F* is dimensionless, so the units drop out).
pub fn sphere_near_wall(
    h_over_a: f64,
    mesh: NearWallMesh,
    options: BemOptions,
) -> Result<NearWallResult, StokesError> {
    let start = Instant::now();
    let center = Vector3::new(0.0, 0.0, h_over_a);
    let motion = translation(Vector3::new(1.0, 0.0, 0.0), center);
    let scene = near_wall_scene(h_over_a, mesh, options, motion);
    let sol = scene.solve()?;
    let f_star = -sol.bodies[0].force[0] / reference::stokes_drag(1.0, 1.0, 1.0);
    let reference = reference::goldman_cox_brenner(h_over_a);
    Ok(NearWallResult {
        h_over_a,
        mesh,
        elements: sol.bodies.iter().map(|b| b.elements).sum(),
        nodes: sol.bodies.iter().map(|b| b.nodes).sum(),
        f_star,
        reference,
        rel_error: reference.map(|r| (f_star - r).abs() / r),
        max_depth: options.max_depth,
        assembly_s: sol.assembly_s,
        solve_s: sol.solve_s,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The near-wall scene: the sphere of radius 1 mm centred at height `h_over_a` above the
/// still wall z = 0, moving by `motion`, μ = 1 N·s/mm², meshed by `mesh`.
pub fn near_wall_scene(
    h_over_a: f64,
    mesh: NearWallMesh,
    options: BemOptions,
    motion: Motion,
) -> ResistanceScene {
    let sphere = Mesh::graded_icosphere(
        Vector3::new(0.0, 0.0, h_over_a),
        1.0,
        mesh.sphere_level,
        Vector3::new(0.0, 0.0, -1.0),
        mesh.sphere_ratio,
    );
    let wall = Mesh::square_plate(
        Vector3::zeros(),
        mesh.wall_side,
        mesh.wall_n,
        mesh.wall_ratio,
    );
    ResistanceScene {
        viscosity: 1.0,
        bodies: vec![
            Body {
                name: "sphere".into(),
                mesh: sphere,
                motion,
            },
            Body {
                name: "wall".into(),
                mesh: wall,
                motion: Motion::Still,
            },
        ],
        options,
    }
}

/// The tabulated heights h/a of the near-wall study, closest first (GCB; `reference-data.md` §4).
pub const NEAR_WALL_HEIGHTS: [f64; 4] = [1.04534, 1.12763, 1.54308, 2.35241];

/// The near-wall mesh that meets the 2% target at h/a = 1.1276 and 3% at 1.0453 with
/// margin (measured 0.3% at both): icosphere level 3 graded to 0.3 at the wall-facing pole,
/// wall 32a with 40 × 40 cells graded to 0.1 under the sphere (4,480 triangles in all).
pub const NEAR_WALL_MESH: NearWallMesh = NearWallMesh {
    sphere_level: 3,
    sphere_ratio: 0.3,
    wall_side: 32.0,
    wall_n: 40,
    wall_ratio: 0.1,
};

/// A coarser near-wall mesh for quick checks (3,080 triangles; 0.4% at h/a = 1.1276,
/// 1.5% at 1.0453).
pub const NEAR_WALL_MESH_COARSE: NearWallMesh = NearWallMesh {
    sphere_level: 3,
    sphere_ratio: 0.5,
    wall_side: 32.0,
    wall_n: 30,
    wall_ratio: 0.2,
};

/// A rigid motion of the thin disk (normal +z), each with a closed-form resistance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiskMotion {
    /// Translation along the normal at 1 mm/s: F = 16 μ a U.
    Broadside,
    /// Translation in the plane (along x) at 1 mm/s: F = (32/3) μ a U.
    Edgewise,
    /// Rotation about the normal at 1 rad/s: T = (32/3) μ a³ Ω.
    AxialRotation,
    /// Rotation about a diameter (the x axis) at 1 rad/s: T = (32/3) μ a³ Ω.
    DiametralRotation,
}

impl DiskMotion {
    pub const ALL: [DiskMotion; 4] = [
        DiskMotion::Broadside,
        DiskMotion::Edgewise,
        DiskMotion::AxialRotation,
        DiskMotion::DiametralRotation,
    ];

    /// The motion in words, for case names.
    pub fn label(self) -> &'static str {
        match self {
            DiskMotion::Broadside => "broadside",
            DiskMotion::Edgewise => "edgewise",
            DiskMotion::AxialRotation => "rotation about the axis",
            DiskMotion::DiametralRotation => "rotation about a diameter",
        }
    }

    /// Velocity (mm/s) and angular velocity (rad/s).
    fn velocities(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            DiskMotion::Broadside => (Vector3::z(), Vector3::zeros()),
            DiskMotion::Edgewise => (Vector3::x(), Vector3::zeros()),
            DiskMotion::AxialRotation => (Vector3::zeros(), Vector3::z()),
            DiskMotion::DiametralRotation => (Vector3::zeros(), Vector3::x()),
        }
    }

    /// The component of the force (translations) or torque (rotations) along the motion,
    /// with the sign flipped: the drag, positive when it opposes the motion.
    fn resistance(self, force: [f64; 3], torque: [f64; 3]) -> f64 {
        match self {
            DiskMotion::Broadside => -force[2],
            DiskMotion::Edgewise => -force[0],
            DiskMotion::AxialRotation => -torque[2],
            DiskMotion::DiametralRotation => -torque[0],
        }
    }
}

/// One thin-disk solve against its closed form.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DiskResult {
    pub motion: DiskMotion,
    pub rings: usize,
    pub grading: f64,
    pub elements: usize,
    pub nodes: usize,
    /// The computed drag (N) or resisting torque (N·mm) along the motion, positive.
    pub value: f64,
    /// 16 μ a U, (32/3) μ a U or (32/3) μ a³ Ω (N or N·mm).
    pub reference: f64,
    /// |value − reference| / reference.
    pub rel_error: f64,
    pub wall_time_s: f64,
}

/// The benchmark disk: radius a = 1 mm, μ = 1 N·s/mm², unit speeds (the resistance
/// coefficients themselves, in N and N·mm).
pub const DISK_RADIUS: f64 = 1.0;

/// The thin disk of [`Mesh::disk`] (`rings`, `grading`) in `motion`.
pub fn thin_disk(
    motion: DiskMotion,
    rings: usize,
    grading: f64,
    options: BemOptions,
) -> Result<DiskResult, StokesError> {
    let start = Instant::now();
    let (velocity, angular_velocity) = motion.velocities();
    let scene = ResistanceScene {
        viscosity: 1.0,
        bodies: vec![Body {
            name: "disk".into(),
            mesh: Mesh::disk(Vector3::zeros(), DISK_RADIUS, rings, grading),
            motion: Motion::Rigid {
                velocity,
                angular_velocity,
                center: Vector3::zeros(),
            },
        }],
        options,
    };
    let sol = scene.solve()?;
    let body = &sol.bodies[0];
    let (force, torque) = reference::thin_disk_resistance(
        1.0,
        DISK_RADIUS,
        [0.0, 0.0, 1.0],
        velocity.into(),
        angular_velocity.into(),
    );
    let reference = motion.resistance(force, torque);
    let value = motion.resistance(body.force, body.torque);
    Ok(DiskResult {
        motion,
        rings,
        grading,
        elements: body.elements,
        nodes: body.nodes,
        value,
        reference,
        rel_error: (value - reference).abs() / reference,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The validation disk: 16 rings graded by p = 2 (1,908 triangles, 1,003 nodes, about a
/// second a solve): 0.048% on both translations, 0.14% on both rotations.
pub const DISK_RINGS: usize = 16;
/// Its grading exponent.
pub const DISK_GRADING: f64 = 2.0;
