//! The thin disk against its closed-form resistance: an infinitely thin disk of radius a in
//! an unbounded Stokes fluid of viscosity μ feels F = 16 μ a U translating broadside (along its
//! normal), F = (32/3) μ a U edgewise, and T = (32/3) μ a³ Ω rotating about its axis or a
//! diameter (Lamb 1932 §339; Happel & Brenner 1965 §4.26; Kim & Karrila 1991 §3.3). The
//! traction jump is singular at the rim, ∝ d^(−1/2), which is what the rim-graded
//! `Mesh::disk` is for. Tolerances come from the convergence study of docs/validation.md
//! ("Thin disk"). Run with `cargo test --release`.

use magswim::preset::{apply_overrides, parse_table, BodyMesh, ResistancePreset};
use magswim::reference::{DISK_BROADSIDE, DISK_EDGEWISE, DISK_ROTATION};

const THIN_DISK: &str = include_str!("../presets/thin-disk.toml");

/// The shipped preset (a = 1 mm, μ = 1 N·s/mm², broadside U = 1 mm/s) with `overrides`.
fn preset(overrides: &[&str]) -> ResistancePreset {
    let mut table = parse_table(THIN_DISK).unwrap();
    apply_overrides(&mut table, overrides).unwrap();
    ResistancePreset::from_table(table).unwrap()
}

/// Force (N) and torque (N·mm, about the centre) on the disk of `rings` rings graded by
/// `grading`, moving at `velocity` (mm/s) and `angular_velocity` (rad/s).
fn solve(rings: usize, grading: f64, velocity: &str, angular_velocity: &str) -> [[f64; 3]; 2] {
    let p = preset(&[
        &format!("bodies.0.mesh.rings={rings}"),
        &format!("bodies.0.mesh.grading={grading}"),
        &format!("bodies.0.velocity={velocity}"),
        &format!("bodies.0.angular_velocity={angular_velocity}"),
    ]);
    let sol = p.build_scene().unwrap().solve().unwrap();
    [sol.bodies[0].force, sol.bodies[0].torque]
}

/// Signed relative error of the drag −F_k against `reference` (> 0).
fn drag_error(value: f64, reference: f64) -> f64 {
    (-value - reference) / reference
}

/// Broadside relative error of the force on the given mesh.
fn broadside_error(rings: usize, grading: f64) -> f64 {
    let [f, _] = solve(rings, grading, "[0, 0, 1]", "[0, 0, 0]");
    drag_error(f[2], DISK_BROADSIDE)
}

#[test]
fn the_preset_is_the_broadside_disk_and_offers_the_closed_form() {
    let p = preset(&[]);
    let BodyMesh::Disk(disk) = &p.bodies[0].mesh else {
        panic!("a disk: {:?}", p.bodies[0].mesh);
    };
    assert_eq!((disk.radius, disk.rings, disk.grading), (1.0, 24, 2.0));
    assert_eq!(p.fluid.viscosity, 1.0);
    let r = p.disk_reference(([0.0, 0.0, -16.0], [0.0; 3])).unwrap();
    assert_eq!(r.force_n, [0.0, 0.0, -16.0]);
    assert_eq!(r.rel_error_force, Some(0.0));
    assert_eq!(r.rel_error_torque, None);
    // off-centre rotation couples translation: no closed form offered
    let off = preset(&["bodies.0.center=[0.5, 0, 0]"]);
    assert!(off.disk_reference(([0.0; 3], [0.0; 3])).is_none());
}

/// 16 rings graded by p = 2 (1003 nodes, about 1 s a solve): the study measured +0.048% on
/// both translations and +0.14% on both rotations (second order in 1/n, from above), so
/// 0.1% and 0.2% hold with a margin of 2 and 1.4 and fail if the rim grading is lost (the
/// uniform 16-ring disk is 1.2% off).
#[test]
fn translations_and_rotations_match_the_closed_form() {
    let (rings, grading) = (16, 2.0);
    let [broad, broad_t] = solve(rings, grading, "[0, 0, 1]", "[0, 0, 0]");
    let [edge, edge_t] = solve(rings, grading, "[1, 0, 0]", "[0, 0, 0]");
    let [axis_f, axis] = solve(rings, grading, "[0, 0, 0]", "[0, 0, 1]");
    let [diam_f, diam] = solve(rings, grading, "[0, 0, 0]", "[1, 0, 0]");
    let errors = [
        ("broadside F_z", drag_error(broad[2], DISK_BROADSIDE), 1e-3),
        ("edgewise F_x", drag_error(edge[0], DISK_EDGEWISE), 1e-3),
        ("axial T_z", drag_error(axis[2], DISK_ROTATION), 2e-3),
        ("diametral T_x", drag_error(diam[0], DISK_ROTATION), 2e-3),
    ];
    for (what, e, tol) in errors {
        assert!(e.abs() < tol, "{what}: relative error {e:.3e} ≥ {tol:e}");
    }
    // No coupling: the disk is centrosymmetric, so a translation makes no torque about the
    // centre and a rotation no force; nor does a motion push sideways.
    let scale = DISK_EDGEWISE;
    let spurious = [
        broad[0], broad[1], edge[1], edge[2], axis_f[0], axis_f[1], axis_f[2], diam_f[0],
        diam_f[1], diam_f[2], broad_t[0], broad_t[1], broad_t[2], edge_t[0], edge_t[1], edge_t[2],
        axis[0], axis[1], diam[1], diam[2],
    ];
    let worst = spurious.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        worst < 1e-4 * scale,
        "spurious force/torque {worst:e}: {spurious:?}"
    );
}

/// The rim singularity makes the uniform disk first order in 1/n (the error halves from 8 to
/// 16 rings: measured 2.47% → 1.24%, order 1.00), the p = 2 grading second order (0.19% →
/// 0.048%, order 2.00). Fails if the grading stops helping or the rates change.
#[test]
fn rim_grading_turns_first_order_into_second() {
    let order = |coarse: f64, fine: f64| (coarse / fine).log2();
    let (u8, u16) = (broadside_error(8, 1.0), broadside_error(16, 1.0));
    let (g8, g16) = (broadside_error(8, 2.0), broadside_error(16, 2.0));
    let (uniform, graded) = (order(u8, u16), order(g8, g16));
    assert!(
        (0.8..1.2).contains(&uniform),
        "uniform order {uniform:.2} ({u8:e}, {u16:e})"
    );
    assert!(
        (1.8..2.2).contains(&graded),
        "graded order {graded:.2} ({g8:e}, {g16:e})"
    );
    assert!(
        g16 < u16 / 10.0,
        "graded {g16:e} vs uniform {u16:e} at 16 rings"
    );
}
