//! The monolithic fluid–structure solver (paper appendix, Eqs. 43–45) against physics it must
//! reproduce. Run with `cargo test --release`.

use magswim::magnet::couple::magnetization_directions;
use magswim::mesh::{Diagonal, Mesh, SwimmerGeometry};
use magswim::scene::swimmer::{self, ProtocolKind, SwimmerSpec};
use magswim::shell::loads::{LoadCase, NodalLoad};
use magswim::shell::{Material, ShellModel};
use magswim::solver::activity::{Stage, StepActivity};
use magswim::solver::coupled::TimeScheme;
use magswim::solver::coupled::{solve_transient, Fluid, TimeOptions};
use magswim::solver::NewtonOptions;
use magswim::stokes::{BemOptions, Body, Motion, ResistanceScene};
use magswim::table1::TABLE1;
use nalgebra::Vector3;
use std::sync::atomic::AtomicBool;

/// Table 1 on the paper's mesh (3 × 20 uniform cells per arm, 209 nodes): these tests check
/// the solver's physics (force balance, mirror images, symmetry, path independence), which
/// holds on any mesh, at less than half the default mesh's cost a run.
fn paper_mesh_spec(kind: ProtocolKind, ramp_dt: f64, steps_per_period: usize) -> SwimmerSpec {
    let mut spec = SwimmerSpec::paper(kind, ramp_dt, steps_per_period);
    spec.body = swimmer::BodySource::Generator(SwimmerGeometry::paper_mesh());
    spec
}

/// Stokes flow has no inertia, so a stiff plate pulled by a constant force F moves at once
/// with the velocity V that the resistance problem gives for it (F = R V, the sign check of
/// K_f in Eq. 45): after one backward-Euler step of Δt it has moved V Δt.
#[test]
fn pulled_plate_moves_at_its_resistance_velocity() {
    let mu = 1e-3;
    let mesh = Mesh::rectangle(-0.5, -0.5, 1.0, 1.0, 8, 8, Diagonal::Alternate);
    // resistance of the rigid plate moving along z (independent BEM solve)
    let scene = ResistanceScene {
        viscosity: mu,
        bodies: vec![Body {
            name: "plate".into(),
            mesh: mesh.clone(),
            motion: Motion::Rigid {
                velocity: Vector3::z(),
                angular_velocity: Vector3::zeros(),
                center: Vector3::zeros(),
            },
        }],
        options: BemOptions::default(),
    };
    let resistance = -scene.solve().unwrap().bodies[0].force[2]; // N per (mm/s)
    assert!(resistance > 0.0);

    let mut model = ShellModel::new(mesh, Material::new(1e8, 0.3), 0.05, &[]).unwrap();
    model.set_fixed(&[]).unwrap();
    let force = 1e-4; // N in all, spread over the nodes
    let nn = model.node_count();
    let loads = LoadCase {
        nodal: (0..nn)
            .map(|k| NodalLoad {
                node: k,
                slot: model.node_slots[k][0],
                force: Vector3::new(0.0, 0.0, force / nn as f64),
                moment: Vector3::zeros(),
            })
            .collect(),
        ..LoadCase::default()
    };
    let fluid = Fluid {
        viscosity: mu,
        bem: BemOptions::default(),
    };
    let dt = 0.01;
    let opts = TimeOptions {
        dt,
        t_start: 0.0,
        t_end: dt,
        min_dt: 1e-6,
        newton: NewtonOptions::default(),
        scheme: Default::default(),
        predictor: Default::default(),
    };
    let activity = StepActivity::default();
    solve_transient(
        &mut model,
        &loads,
        &|_| Vector3::zeros(),
        Some(&fluid),
        &opts,
        0,
        &mut None,
        &mut |_, _| {},
        &[&AtomicBool::new(false)],
        Some(&activity),
    )
    .unwrap();
    // the monitor saw the last step's Newton iterations, towards its end time
    let (time, stage) = activity.read();
    assert!((time - opts.t_end).abs() < 1e-12, "{time}");
    assert!(
        matches!(stage, Stage::Newton { iteration, residual: Some(_) } if iteration >= 1),
        "{stage:?}"
    );
    let moved: f64 = (0..nn).map(|k| model.displacement(k).z).sum::<f64>() / nn as f64;
    let expected = force / resistance * dt;
    // the uniform nodal load differs from the rigid plate's traction, so the plate bends a
    // little (E = 1e8 N/mm² keeps that below 1e-4)
    assert!(
        (moved / expected - 1.0).abs() < 1e-4,
        "moved {moved:e} mm vs {expected:e} mm"
    );
}

/// BDF3 converges at third order in Δt, BDF2 at second: V over three periods after a
/// skipped one (the ramp's steps fixed at 0.15 s, so only the oscillation's Δt = T/n
/// changes) on the paper's mesh with 10 cells along each arm, at n = 16, 32 and 64 and the
/// observed order log₂[(V₁₆ − V₃₂)/(V₃₂ − V₆₄)]. A scheme has its order here only if every
/// part of the step has: the velocity of Eq. 43 and the geometry H is assembled on.
#[test]
fn bdf3_converges_at_third_order_in_the_step() {
    let order = |scheme: TimeScheme| {
        let v: Vec<f64> = [16, 32, 64]
            .iter()
            .map(|&n| {
                let mut spec = paper_mesh_spec(ProtocolKind::A, 0.15, n);
                if let swimmer::BodySource::Generator(g) = &mut spec.body {
                    g.arm_divisions_length = 10;
                }
                spec.time.scheme = scheme;
                spec.time.skip_periods = 1;
                spec.truncate(TABLE1.t_p1 + 4.0 * TABLE1.period);
                let run = swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap();
                swimmer::swimming_velocity(&run.steps, &spec.protocol, 1)
                    .expect("three periodic points")
                    .mm_per_s
            })
            .collect();
        eprintln!("{scheme:?}: V = {v:?} mm/s");
        ((v[0] - v[1]) / (v[1] - v[2])).log2()
    };
    let (bdf3, bdf2) = (order(TimeScheme::Bdf3), order(TimeScheme::Bdf2));
    assert!(
        (2.6..3.6).contains(&bdf3),
        "BDF3's observed order {bdf3:.2}"
    );
    assert!(
        (1.4..2.4).contains(&bdf2),
        "BDF2's observed order {bdf2:.2}"
    );
}

/// The swimmer is force-free at every converged step, spends power on the fluid at every
/// one (Stokes flow dissipates: ∫ t·u dA ≥ 0, the discrete form positive where the swimmer
/// moves), and protocols A and B mirror each other (z_A = −z_B, the same power). Phase I at Δt = 0.15 s and a few steps of phase II (Δt = T/16).
#[test]
fn swimmer_is_force_free_and_protocols_mirror() {
    for scheme in [TimeScheme::BackwardEuler, TimeScheme::Bdf2] {
        force_free_and_mirrored(scheme);
    }
}

fn force_free_and_mirrored(scheme: TimeScheme) {
    let run = |kind| {
        let mut spec = paper_mesh_spec(kind, 0.15, 16);
        spec.time.scheme = scheme;
        spec.truncate(TABLE1.t_p1 + 4.0 * TABLE1.period / 16.0);
        swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap()
    };
    let (a, b) = (run(ProtocolKind::A), run(ProtocolKind::B));
    if scheme == TimeScheme::Bdf2 {
        assert!(a.steps.iter().any(|s| s.bdf2), "no step used BDF2");
    }
    assert_eq!(a.steps.len(), b.steps.len());
    let length = 10.0;
    for (sa, sb) in a.steps.iter().zip(&b.steps) {
        for s in [sa, sb] {
            assert!(
                s.net_fluid_force <= 1e-8 * s.max_nodal_fluid_force,
                "t = {}: net {:e} vs nodal {:e}",
                s.time,
                s.net_fluid_force,
                s.max_nodal_fluid_force
            );
        }
        assert!(
            sa.fluid_power > 0.0,
            "t = {}: power {:e}",
            sa.time,
            sa.fluid_power
        );
        assert!(
            (sa.fluid_power - sb.fluid_power).abs() <= 1e-6 * sa.fluid_power,
            "t = {}: power {:e} (A) against {:e} (B)",
            sa.time,
            sa.fluid_power,
            sb.fluid_power
        );
        assert!(
            (sa.tracked[2] + sb.tracked[2]).abs() <= 1e-6 * length,
            "t = {}: z_A = {}, z_B = {}",
            sa.time,
            sa.tracked[2],
            sb.tracked[2]
        );
    }
    // protocol A folds the arms down (−z field): the middle piece rises while they fold
    assert!(a.steps[9].tracked[2] > 0.0);
}

/// The periodic predictor changes where Newton starts, not where it ends: on a swimmer
/// without hinges (whose state does not depend on the path of the iterations; the hinge
/// update of Eq. 18 does, at second order in each iteration's rotations) z(t) is the same
/// with and without it, within the Newton tolerance, and the periodic steps take fewer
/// iterations (measured: a fifth fewer over the last two periods). A coarse arm (10 cells),
/// six periods at T/32.
#[test]
fn periodic_predictor_keeps_the_solution_and_saves_iterations() {
    let run = |predict: bool| {
        let mut spec = paper_mesh_spec(ProtocolKind::A, 0.15, 32);
        if let swimmer::BodySource::Generator(g) = &mut spec.body {
            g.arm_divisions_length = 10;
            g.hinge_plus = false;
            g.hinge_minus = false;
        }
        spec.time.scheme = TimeScheme::Bdf2;
        spec.time.periodic_predictor = predict;
        spec.truncate(TABLE1.t_p1 + 6.0 * TABLE1.period);
        swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap()
    };
    let (with, without) = (run(true), run(false));
    assert_eq!(with.steps.len(), without.steps.len());
    let worst = with
        .steps
        .iter()
        .zip(&without.steps)
        .map(|(a, b)| {
            (0..3)
                .map(|c| (a.tracked[c] - b.tracked[c]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    // Newton stops once its last correction is ≤ 1e-5 of the 22 mm model (2.2e-4 mm); with
    // quadratic convergence either run ends well within a tenth of that of the solution
    let tolerance = swimmer::swimmer_newton().tol_displacement * 22.0;
    assert!(
        worst <= 0.1 * tolerance,
        "tracked point differs by {worst:e} mm"
    );
    let iterations = |r: &swimmer::SwimmerRun| -> usize {
        r.steps.iter().rev().take(32).map(|s| s.iterations).sum()
    };
    assert!(
        100 * iterations(&with) <= 85 * iterations(&without),
        "last two periods: {} iterations with the predictor, {} without",
        iterations(&with),
        iterations(&without)
    );
}

/// A short hinged run on a coarse arm (10 cells; the mirror pattern unless `checker`):
/// phase I at Δt = 0.15 s and four periods at T/16, BDF2, with the given predictor and
/// Newton tolerances divided by `tighten`.
fn short_hinged_run(predict: bool, tighten: f64, checker: bool) -> swimmer::SwimmerRun {
    let spec = short_hinged_spec(predict, tighten, checker);
    swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap()
}

fn short_hinged_spec(predict: bool, tighten: f64, checker: bool) -> SwimmerSpec {
    let mut spec = paper_mesh_spec(ProtocolKind::A, 0.15, 16);
    if let swimmer::BodySource::Generator(g) = &mut spec.body {
        g.arm_divisions_length = 10;
        if checker {
            g.mesh_pattern = magswim::mesh::MeshPattern::Checker;
        }
    }
    spec.time.scheme = TimeScheme::Bdf2;
    spec.time.skip_periods = 1;
    spec.time.periodic_predictor = predict;
    spec.newton.tol_residual /= tighten;
    spec.newton.tol_displacement /= tighten;
    spec.newton.tol_rotation /= tighten;
    spec.truncate(TABLE1.t_p1 + 4.0 * TABLE1.period);
    spec
}

fn velocity_of(run: &swimmer::SwimmerRun) -> f64 {
    let spec = {
        let mut s = paper_mesh_spec(ProtocolKind::A, 0.15, 16);
        s.time.skip_periods = 1;
        s.truncate(TABLE1.t_p1 + 4.0 * TABLE1.period);
        s
    };
    swimmer::swimming_velocity(&run.steps, &spec.protocol, 1)
        .expect("three periodic points")
        .mm_per_s
}

/// The swimmer and its field are mirror symmetric in x (the field lies in the y–z plane,
/// the arms' mesh is mirrored about x = 0), so the tracked point, on the mirror plane, must
/// stay there: to round-off, |x| ≤ 1e-9 mm at every step. The checkerboard mesh, which is
/// not mirror symmetric, lets it drift by far more (the test can fail).
#[test]
fn the_mirror_symmetric_swimmer_stays_on_its_mirror_plane() {
    let max_x = |r: &swimmer::SwimmerRun| {
        r.steps
            .iter()
            .map(|s| s.tracked[0].abs())
            .fold(0.0, f64::max)
    };
    // the whole body solved (its half would stay on the plane by construction)
    let mut whole = short_hinged_spec(true, 1.0, false);
    whole.time.mirror_symmetry = false;
    let mirror = swimmer::run(&whole, &mut |_, _| {}, &AtomicBool::new(false)).unwrap();
    assert!(!mirror.mirror_half);
    assert!(max_x(&mirror) <= 1e-9, "max |x| = {:e} mm", max_x(&mirror));
    let checker = short_hinged_run(true, 1.0, true);
    assert!(
        max_x(&checker) >= 1e-6,
        "the checkerboard stayed at max |x| = {:e} mm",
        max_x(&checker)
    );
}

/// Solving the x ≥ 0 half of the mirror-symmetric swimmer (symmetry conditions on the plane,
/// the fluid with each element's mirror image) is solving the whole body: the same steps,
/// Newton iterations and tracked positions, and the whole body's shape and magnetization
/// that the callers see, to round-off.
#[test]
fn the_mirror_half_moves_like_the_whole_body() {
    assert_the_half_moves_like_the_whole(short_hinged_spec(true, 1.0, false));
}

/// The same with magnetic arms of L* = L_m/L = 0.6 on the hinges: they fold past 90°, where
/// a director along e2 makes Eq. 8's `V1 = e2 × Vn` singular. Axes rebuilt by Eq. 8 after
/// every update turned about the director by an angle set by round-off there, and the half
/// and the whole then took different Newton paths into the oscillation (V −6.14 against
/// −8.09 mm/s at 32 steps a period); axes that turn with the material keep them together.
#[test]
fn the_mirror_half_moves_like_the_whole_body_past_a_right_angle_fold() {
    // the default mesh (made even across) and ramp into the oscillation's first eighth
    let mut spec = SwimmerSpec::paper(ProtocolKind::A, 0.025, 32);
    if let swimmer::BodySource::Generator(g) = &mut spec.body {
        (g.arm_elastic_length, g.arm_magnetic_length) = (4.0, 6.0);
    }
    spec.truncate(TABLE1.t_p1 + TABLE1.period / 8.0);
    let along_e2 = assert_the_half_moves_like_the_whole(spec);
    assert!(
        along_e2 > 0.999,
        "the arms should fold through 90° (a director along ±y): max |Vn·e2| = {along_e2}"
    );
}

/// Runs `spec` as the mirror half and whole and asserts they agree (see
/// [`the_mirror_half_moves_like_the_whole_body`]) within round-off: 1e-8 mm, where the whole
/// body alone keeps its tracked point on the plane x = 0 to about 1e-9 mm over a ramp of 11
/// Newton iterations a step. Returns the largest |Vn·e2| of any director over the whole body's
/// run.
fn assert_the_half_moves_like_the_whole(spec: SwimmerSpec) -> f64 {
    const ROUND_OFF: f64 = 1e-8;
    let run = |mirror: bool| {
        let mut spec = spec.clone();
        // an even count across the middle piece: x = 0 a grid line, no cell across it
        if let swimmer::BodySource::Generator(g) = &mut spec.body {
            (g.middle_divisions_width, g.arm_divisions_width) = (2, 4);
        }
        spec.time.mirror_symmetry = mirror;
        let mut last = (Vec::new(), Vec::new());
        let mut along_e2 = 0.0f64;
        let run = swimmer::run(
            &spec,
            &mut |_, m| {
                last = (m.x.clone(), magnetization_directions(m));
                for s in &m.slots {
                    along_e2 = along_e2.max(s.triad.vn.y.abs());
                }
            },
            &AtomicBool::new(false),
        )
        .unwrap();
        (run, last, along_e2)
    };
    let ((half, (x_half, m_half), _), (whole, (x_whole, m_whole), along_e2)) =
        (run(true), run(false));
    assert!(half.mirror_half && !whole.mirror_half);
    assert!(half.dofs < whole.dofs);
    assert_eq!(half.steps.len(), whole.steps.len());
    assert_eq!(
        half.totals().newton_iterations,
        whole.totals().newton_iterations
    );
    for (a, b) in half.steps.iter().zip(&whole.steps) {
        for c in 0..3 {
            assert!(
                (a.tracked[c] - b.tracked[c]).abs() <= ROUND_OFF,
                "t = {}: {:?} vs {:?}",
                a.time,
                a.tracked,
                b.tracked
            );
        }
    }
    let worst = x_half
        .iter()
        .zip(&x_whole)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        worst <= ROUND_OFF,
        "the whole shape differs by {worst:e} mm"
    );
    // the magnetization follows the triads (Eq. 34): those the whole takes from the half
    assert_eq!(m_half.len(), m_whole.len());
    for ((e, a), (f, b)) in m_half.iter().zip(&m_whole) {
        assert_eq!(e, f);
        assert!((a - b).norm() <= 1e-9, "element {e}: m = {a} vs {b}");
    }
    along_e2
}

/// The converged state of a hinged swimmer does not depend on where Newton started: V with
/// the periodic predictor and without it agree within ten times the Newton tolerance's own
/// effect on V (V at the preset's tolerances against V at tolerances ten times tighter).
/// The hinge update (Eq. 18, the shared α on each side's own V1) is path-dependent at second
/// order; on the mirror-symmetric mesh that no longer feeds a sideways drift, and it stays
/// below the tolerance's effect.
#[test]
fn hinged_velocity_does_not_depend_on_the_predictor() {
    let v = |predict, tighten| velocity_of(&short_hinged_run(predict, tighten, false));
    let (on, off) = (v(true, 1.0), v(false, 1.0));
    let (on_tight, off_tight) = (v(true, 10.0), v(false, 10.0));
    let tolerance_effect = (on - on_tight).abs().max((off - off_tight).abs());
    assert!(
        (on - off).abs() <= 10.0 * tolerance_effect.max(1e-12 * on.abs()),
        "V = {on} mm/s with the predictor, {off} without; the tolerance moves V by {tolerance_effect:e}"
    );
}
