//! Stokes BEM against analytic solutions (Stokes 1851; Happel & Brenner 1965 §4.2–4.3;
//! Goldman, Cox & Brenner 1967). Run with `cargo test --release`.

use magswim::mesh::Mesh;
use magswim::scene::drag;
use magswim::stokes::{field, BemOptions, Body, Motion, ResistanceScene};
use nalgebra::Vector3;
use std::f64::consts::PI;

const MU: f64 = 2.0; // N·s/mm²
const A: f64 = 0.1; // mm

fn sphere_scene(level: usize, motion: Motion) -> ResistanceScene {
    ResistanceScene {
        viscosity: MU,
        bodies: vec![Body {
            name: "sphere".into(),
            mesh: Mesh::icosphere(Vector3::zeros(), A, level),
            motion,
        }],
        options: BemOptions::default(),
    }
}

fn translating(u: Vector3<f64>) -> Motion {
    Motion::Rigid {
        velocity: u,
        angular_velocity: Vector3::zeros(),
        center: Vector3::zeros(),
    }
}

/// Stokes' law: F = −6πμaU, opposing the motion (the sign check of Eq. 25).
#[test]
fn translating_sphere_obeys_stokes_law() {
    let u = Vector3::new(0.5, 0.0, 0.0);
    let sol = sphere_scene(3, translating(u)).solve().unwrap();
    let f = Vector3::from(sol.bodies[0].force);
    let exact = 6.0 * PI * MU * A * 0.5;
    assert!(f.x < 0.0, "drag must oppose the motion: {f:?}");
    assert!(
        (-f.x / exact - 1.0).abs() < 0.01,
        "F_x = {} vs {exact}",
        f.x
    );
    assert!(
        f.y.abs() < 1e-3 * exact && f.z.abs() < 1e-3 * exact,
        "{f:?}"
    );
    // no torque on a translating sphere
    assert!(Vector3::from(sol.bodies[0].torque).norm() < 1e-3 * exact * A);
}

/// The traction on a translating sphere is uniform, t = −3μU/(2a) (Happel & Brenner §4.2):
/// the closed-surface constraint ∫ t·n dA = 0 must select exactly this member of t + c n.
#[test]
fn closed_surface_constraint_selects_the_uniform_traction() {
    let u = Vector3::new(0.0, 0.0, 1.0);
    let sol = sphere_scene(3, translating(u)).solve().unwrap();
    let exact = -1.5 * MU / A;
    let worst = sol.tractions[0]
        .iter()
        .map(|t| (t - Vector3::new(0.0, 0.0, exact)).norm() / exact.abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.03, "worst nodal traction error {worst}");
}

/// A sphere rotating at Ω feels the torque −8πμa³Ω (Happel & Brenner §4.3) and no force.
#[test]
fn rotating_sphere_torque() {
    let omega = Vector3::new(0.0, 3.0, 0.0);
    let motion = Motion::Rigid {
        velocity: Vector3::zeros(),
        angular_velocity: omega,
        center: Vector3::zeros(),
    };
    let sol = sphere_scene(3, motion).solve().unwrap();
    let torque = Vector3::from(sol.bodies[0].torque);
    let exact = -8.0 * PI * MU * A.powi(3) * omega.y;
    assert!(
        (torque.y / exact - 1.0).abs() < 0.01,
        "T_y = {} vs {exact}",
        torque.y
    );
    assert!(Vector3::from(sol.bodies[0].force).norm() < 1e-3 * exact.abs() / A);
}

/// Exact velocity outside a sphere of radius a translating at U (Stokes 1851; Happel &
/// Brenner 1965 Eq. 4-17.2): `u = (3a/4)(U/r + (U·x) x/r³) + (a³/4)(U/r³ − 3 (U·x) x/r⁵)`.
fn stokes_flow(x: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    let r = x.norm();
    let ux = u.dot(x);
    (u / r + x * (ux / r.powi(3))) * (0.75 * A)
        + (u / r.powi(3) - x * (3.0 * ux / r.powi(5))) * (0.25 * A.powi(3))
}

fn fibonacci_directions(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let z = -1.0 + (2.0 * k as f64 + 1.0) / n as f64;
            let phi = 2.399963 * k as f64;
            Vector3::new(
                (1.0 - z * z).sqrt() * phi.cos(),
                (1.0 - z * z).sqrt() * phi.sin(),
                z,
            )
        })
        .collect()
}

/// Off the surface the single layer reproduces the exact Stokes flow, also close to the
/// surface (1% and 0.1% of the radius away: within 1% of U), so it tends to the no-slip
/// velocity there; far away it decays like the Stokeslet of the net force, u → −G(x) F with F
/// the fluid's force on the body. (At 1% of the radius the exact flow itself differs from U
/// by up to 1.5%: the wall shear 3U/(2a) times the distance.)
#[test]
fn flow_field_meets_no_slip_and_decays_like_a_stokeslet() {
    let u = Vector3::new(0.5, 0.0, 0.0);
    let scene = sphere_scene(3, translating(u));
    let sol = scene.solve().unwrap();
    let dirs = fibonacci_directions(60);
    for gap in [1e-2, 1e-3] {
        let near: Vec<_> = dirs.iter().map(|d| d * (A * (1.0 + gap))).collect();
        let mut worst = (0.0f64, 0.0f64);
        for (x, v) in near.iter().zip(field::velocity(&scene, &sol, &near)) {
            let exact = stokes_flow(x, &u);
            worst.0 = worst.0.max((v - exact).norm() / u.norm());
            worst.1 = worst.1.max((v - u).norm() / u.norm());
            assert!(
                (v - exact).norm() / u.norm() < 0.01,
                "at {x:?}: {v:?} vs {exact:?}"
            );
            assert!(
                (v - u).norm() / u.norm() < 1.6 * gap + 0.005,
                "at {x:?}: {v:?}"
            );
        }
        eprintln!(
            "gap {gap} a: worst |u - exact| / U = {:.3e}, worst |u - U| / U = {:.3e}",
            worst.0, worst.1
        );
    }
    // the paper's scheme (no subdivision) cannot do this: off by more than 2% of U at 0.1% of a
    let paper = ResistanceScene {
        options: BemOptions {
            max_depth: 0,
            ..BemOptions::default()
        },
        ..scene.clone()
    };
    let near: Vec<_> = dirs.iter().map(|d| d * (A * 1.001)).collect();
    let worst = field::velocity(&paper, &sol, &near)
        .iter()
        .zip(&near)
        .map(|(v, x)| (v - stokes_flow(x, &u)).norm() / u.norm())
        .fold(0.0, f64::max);
    eprintln!("worst error without subdivision at 1.001 a: {worst:.3e}");
    assert!(worst > 0.02, "worst {worst}");
    // at the nodes themselves the collocation condition holds exactly
    let nodes = &scene.bodies[0].mesh.nodes[..50];
    for v in field::velocity(&scene, &sol, nodes) {
        assert!((v - u).norm() / u.norm() < 1e-8, "{v:?}");
    }
    // far: compare with the Stokeslet of the net force
    let f = Vector3::from(sol.bodies[0].force);
    let far: Vec<_> = [20.0, 100.0]
        .iter()
        .flat_map(|&r| dirs.iter().map(move |d| d * (r * A)))
        .collect();
    let v = field::velocity(&scene, &sol, &far);
    for (x, v) in far.iter().zip(&v) {
        let r = x.norm();
        let g = (-f / r - x * (x.dot(&f) / r.powi(3))) / (8.0 * PI * MU);
        // the next term (source dipole) is relatively O(a²/r²)
        let tol = 5.0 * (A / r).powi(2) + 2e-3;
        assert!(
            (v - g).norm() / g.norm() < tol,
            "at r = {} a: {v:?} vs {g:?}",
            r / A
        );
    }
}

/// Rows of H are computed one thread each in a fixed order: 1 and 2 threads agree.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let scene = sphere_scene(2, translating(Vector3::new(0.5, 0.2, -0.1)));
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| scene.solve().unwrap())
    };
    let (one, two) = (run(1), run(2));
    let (f1, f2) = (
        Vector3::from(one.bodies[0].force),
        Vector3::from(two.bodies[0].force),
    );
    assert!((f1 - f2).norm() <= 1e-12 * f1.norm(), "{f1:?} vs {f2:?}");
    for (a, b) in one.tractions[0].iter().zip(&two.tractions[0]) {
        assert!((a - b).norm() <= 1e-12 * f1.norm() / A.powi(2));
    }
}

fn rigid_at(center: Vector3<f64>) -> Motion {
    Motion::Rigid {
        velocity: Vector3::zeros(),
        angular_velocity: Vector3::zeros(),
        center,
    }
}

/// The resistance matrix of one sphere from the scene's one factorisation: 6πμa on the
/// translations (Stokes 1851) and 8πμa³ on the rotations (Lamb 1932 §334), no coupling, and
/// the same numbers as the scene's own single-motion solves.
#[test]
fn the_sphere_resistance_matrix_has_its_closed_forms() {
    let sol = sphere_scene(3, rigid_at(Vector3::zeros()))
        .solve_with_resistance()
        .unwrap();
    let r = sol.resistance.expect("a moving body has a matrix");
    let (t, w) = (6.0 * PI * MU * A, 8.0 * PI * MU * A.powi(3));
    for i in 0..3 {
        assert!(
            (r.at(i, i) / t - 1.0).abs() < 1e-2,
            "R_{i}{i} = {}",
            r.at(i, i)
        );
        assert!(
            (r.at(3 + i, 3 + i) / w - 1.0).abs() < 1e-2,
            "{}",
            r.at(3 + i, 3 + i)
        );
    }
    for i in 0..6 {
        for j in (0..6).filter(|&j| j != i) {
            let scaled = r.at(i, j).abs() / (r.at(i, i) * r.at(j, j)).sqrt();
            assert!(scaled < 1e-3, "R_{i}{j} = {}", r.at(i, j));
        }
    }
    assert!(r.positive_definite);
    // column 0 is the unit translation along x: Stokes' law of the single solve, per mm/s
    let single = sphere_scene(3, translating(Vector3::new(0.5, 0.0, 0.0)))
        .solve()
        .unwrap();
    let fx = single.bodies[0].force[0] / 0.5;
    assert!(
        (r.at(0, 0) + fx).abs() < 1e-9 * fx.abs(),
        "{} vs {fx}",
        r.at(0, 0)
    );
}

/// Two spheres ten radii apart along x: the 12 × 12 matrix is symmetric (Lorentz reciprocity)
/// and positive definite, and its coupling of the two spheres' translations is the inverse of
/// the two-sphere mobility (Batchelor 1976, J. Fluid Mech. 74, Eq. 3.13 for equal spheres,
/// s = d/a: A₁₁ = 1 − 15/(4s⁴), A₁₂ = 3/(2s) − 1/s³ along the line; B₁₁ = 1 − 17/(16s⁶),
/// B₁₂ = 3/(4s) + 1/(2s³) across it; next terms O(s⁻⁶) and O(s⁻⁷)): per 6πμa, the 2 × 2
/// inverse, R₁₁ = m₁₁/(m₁₁² − m₁₂²) and R₁₂ = −m₁₂/(m₁₁² − m₁₂²).
#[test]
fn two_spheres_are_reciprocal_and_couple_as_their_mobility_says() {
    let s = 10.0;
    let centres = [Vector3::zeros(), Vector3::new(s * A, 0.0, 0.0)];
    let scene = ResistanceScene {
        viscosity: MU,
        bodies: centres
            .iter()
            .enumerate()
            .map(|(k, &c)| Body {
                name: format!("sphere {k}"),
                mesh: Mesh::icosphere(c, A, 3),
                motion: rigid_at(c),
            })
            .collect(),
        options: BemOptions::default(),
    };
    let r = scene.solve_with_resistance().unwrap().resistance.unwrap();
    assert_eq!(r.matrix.len(), 12);
    assert!(r.asymmetry < 1e-3, "asymmetry {}", r.asymmetry);
    assert!(r.positive_definite, "{}", r.min_scaled_eigenvalue);
    let inverse = |m11: f64, m12: f64| {
        let det = m11 * m11 - m12 * m12;
        (m11 / det, -m12 / det)
    };
    let along = inverse(1.0 - 15.0 / (4.0 * s.powi(4)), 1.5 / s - 1.0 / s.powi(3));
    let across = inverse(1.0 - 17.0 / (16.0 * s.powi(6)), 0.75 / s + 0.5 / s.powi(3));
    let t = 6.0 * PI * MU * A;
    let checks = [
        (0, 0, along.0),
        (0, 6, along.1),
        (6, 0, along.1),
        (1, 1, across.0),
        (1, 7, across.1),
        (2, 8, across.1),
    ];
    // the mesh's single-sphere drag is 0.14% low (the test above); the rest is the coupling
    for (i, j, reference) in checks {
        let value = r.at(i, j) / t;
        assert!(
            (value / reference - 1.0).abs() < 5e-3,
            "R_{i},{j}/(6 pi mu a) = {value} vs {reference}"
        );
    }
}

/// A sphere 1.54308 radii from a still wall (h/a = cosh 1): its parallel translation
/// resistance is Goldman, Cox & Brenner (1967) Table 2's F*_t = 1.56746 (per 6πμa; within
/// 1%, the near-wall validation's tolerance on this coarser mesh); a translation parallel to
/// the wall makes it turn and a rotation makes it drift, and reciprocity ties the two (F_x
/// from Ω_y equals T_y from U_x); the wall is not in the matrix (6 × 6) and the whole is
/// positive definite.
#[test]
fn a_sphere_near_a_wall_couples_translation_and_rotation_reciprocally() {
    let centre = Vector3::new(0.0, 0.0, 1.54308);
    let scene = drag::near_wall_scene(
        1.54308,
        drag::NEAR_WALL_MESH_COARSE,
        BemOptions::default(),
        rigid_at(centre),
    );
    let r = scene.solve_with_resistance().unwrap().resistance.unwrap();
    assert_eq!(
        (r.matrix.len(), r.bodies.clone()),
        (6, vec!["sphere".to_string()])
    );
    let f_t = r.at(0, 0) / (6.0 * PI);
    assert!((f_t / 1.56746 - 1.0).abs() < 1e-2, "F*_t = {f_t}");
    let coupling = r.at(0, 4) / (r.at(0, 0) * r.at(4, 4)).sqrt();
    assert!(
        coupling.abs() > 1e-2,
        "the wall couples U_x and Omega_y: {coupling}"
    );
    assert!(r.asymmetry < 1e-2, "asymmetry {}", r.asymmetry);
    assert!(r.positive_definite, "{}", r.min_scaled_eigenvalue);
}
