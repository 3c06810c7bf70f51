//! Physics checks of the MITC3+ shell and its static solver against analytic or published
//! references (design notes §3; issue 2, "Must show").
//!
//! Every assertion compares with a closed-form or published solution named next to it; no
//! expected value here was taken from the code's own output. Run with
//! `cargo test --release --test shell_physics -- --nocapture` to see the measured numbers.
//!
//! Conventions used below (flat plate in the xy-plane, normal +z, nodal triad V1 = +x,
//! V2 = +y): the director increment is `−α V2 + β V1`, and the director of the deformed surface
//! is, to first order, `(−w_x, −w_y, 1)`; hence β = −w_x and α = w_y.

#![allow(clippy::needless_range_loop)] // index loops mirror the DOF numbering

use magswim::mesh::HingeLine;
use magswim::mesh::{Diagonal, Mesh};
use magswim::reference::{elastica_tip_load, end_moment_exact};
use magswim::scene::cantilever::{self, CantileverSpec, EndLoad};
use magswim::shell::loads::{clamp_dofs, LoadCase, NodalLoad};
use magswim::shell::{Material, ShellModel};
use magswim::solver::{solve_static, NewtonOptions, SolveError};
use nalgebra::{DMatrix, Vector3};
use std::f64::consts::PI;
use std::time::Instant;

// ---------------------------------------------------------------------------------------------
// helpers (no data)
// ---------------------------------------------------------------------------------------------

/// Deterministic pseudo-random numbers in [−1, 1) (64-bit LCG, Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Relative Frobenius error ‖a − b‖ / ‖b‖.
fn rel_frobenius(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

/// The boundary nodes of a structured rectangle (union of its four edge sets, sorted).
fn boundary_nodes(mesh: &Mesh) -> Vec<usize> {
    let mut b: Vec<usize> = ["left", "right", "bottom", "top"]
        .iter()
        .flat_map(|s| mesh.node_set(s).unwrap().to_vec())
        .collect();
    b.sort_unstable();
    b.dedup();
    b
}

/// The 2 × 1 mm patch with 4 × 2 cells, its three interior nodes moved by about 0.1 mm in x
/// and y so that no element is a right or isosceles triangle of the structured grid.
/// The distorted patch as a model (E = 1e3 N/mm², ν = 0.3, t = 0.01 mm) with its boundary
/// and interior nodes.
fn patch_model() -> (ShellModel, Vec<usize>, Vec<usize>) {
    let mesh = distorted_patch();
    let boundary = boundary_nodes(&mesh);
    let interior = interior_nodes(&mesh);
    let model = ShellModel::new(mesh, Material::new(1e3, 0.3), 0.01, &[]).unwrap();
    (model, boundary, interior)
}

fn distorted_patch() -> Mesh {
    let mut mesh = Mesh::rectangle(0.0, 0.0, 2.0, 1.0, 4, 2, Diagonal::Alternate);
    let interior = interior_nodes(&mesh);
    assert_eq!(interior.len(), 3, "a 4 × 2 grid has three interior nodes");
    let shifts = [(0.10, 0.08), (-0.09, 0.11), (0.07, -0.10)];
    for (&n, (dx, dy)) in interior.iter().zip(shifts) {
        mesh.nodes[n] += Vector3::new(dx, dy, 0.0);
    }
    // still a valid, counter-clockwise triangulation
    for t in &mesh.triangles {
        let a = (mesh.nodes[t[1]] - mesh.nodes[t[0]]).cross(&(mesh.nodes[t[2]] - mesh.nodes[t[0]]));
        assert!(a.z > 0.02, "distortion inverted or flattened an element");
    }
    mesh
}

fn interior_nodes(mesh: &Mesh) -> Vec<usize> {
    let b = boundary_nodes(mesh);
    (0..mesh.nodes.len()).filter(|n| !b.contains(n)).collect()
}

/// Angle (rad) between two unit vectors, accurate for all angles.
fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

// ---------------------------------------------------------------------------------------------
// 1. consistent tangent in a strongly deformed, folded state
// ---------------------------------------------------------------------------------------------

/// The uncondensed tangent equals the central finite-difference derivative of the uncondensed
/// internal force, in a state with large rotations and a hinge folded by more than 30°.
/// Reference: the tangent is by definition ∂f_int/∂q (design notes §3; issue 2 asks for a
/// relative error ≤ 1e-6), and f_int = ∂W/∂q of a strain energy W(q) (hyperelastic St
/// Venant–Kirchhoff, the second-order director of Eq. 7 being an explicit function of q), so the
/// tangent is also a Hessian and must be symmetric.
#[test]
fn tangent_matches_finite_differences_with_hinges() {
    let t0 = Instant::now();
    let (lx, nx, ny) = (2.0, 6, 2);
    let mesh = Mesh::rectangle(0.0, 0.0, lx, 1.0, nx, ny, Diagonal::Alternate);
    let hinge = HingeLine {
        name: "mid".into(),
        a: Vector3::new(1.0, 0.0, 0.0),
        b: Vector3::new(1.0, 1.0, 0.0),
    };
    let mut model = ShellModel::new(mesh, Material::new(1e4, 0.3), 0.05, &[hinge]).unwrap();
    let nn = model.node_count();

    // --- hinge DOF structure (Fig. 3 of the paper: translations and α shared, β per side) ---
    let hinge_nodes = model.hinges[0].nodes.clone();
    assert_eq!(
        hinge_nodes.len(),
        ny + 1,
        "every grid node on x = 1 is a hinge node"
    );
    for n in 0..nn {
        let on_hinge = hinge_nodes.contains(&n);
        assert_eq!(
            model.node_slots[n].len(),
            if on_hinge { 2 } else { 1 },
            "slots of node {n}"
        );
        let dofs = model.node_dofs(n);
        let n_alpha = dofs.iter().filter(|&&d| d < 4 * nn && d % 4 == 3).count();
        let n_beta = dofs.iter().filter(|&&d| d >= 4 * nn).count();
        assert_eq!(n_alpha, 1, "one α at node {n}");
        assert_eq!(n_beta, if on_hinge { 2 } else { 1 }, "β DOFs at node {n}");
    }
    assert_eq!(model.full_dofs(), 4 * nn + nn + hinge_nodes.len());
    // each side of the hinge uses its own slot, consistently for all its elements
    for &n in &hinge_nodes {
        let (s0, s1) = (model.node_slots[n][0], model.node_slots[n][1]);
        assert_ne!(model.dof_beta(s0), model.dof_beta(s1));
        let mut side_slot = [None, None];
        for e in 0..model.element_count() {
            if let Some(s) = model.slot_in_element(e, n) {
                let t = model.mesh.triangles[e];
                let cx = t.iter().map(|&k| model.reference[k].x).sum::<f64>() / 3.0;
                let side = usize::from(cx > 1.0);
                assert!(
                    side_slot[side].is_none_or(|p| p == s),
                    "node {n}: one slot per side"
                );
                side_slot[side] = Some(s);
            }
        }
        assert!(side_slot[0].is_some() && side_slot[1].is_some() && side_slot[0] != side_slot[1]);
        // V2 is the hinge axis (+y) on both slots
        for s in [s0, s1] {
            assert!(
                (model.slots[s].triad.v2 - Vector3::y()).norm() < 1e-12,
                "V2 along the hinge axis"
            );
        }
    }

    // --- supports: clamp the left edge ---
    let fixed = clamp_dofs(&model, model.mesh.node_set("left").unwrap());
    model.set_fixed(&fixed).unwrap();
    let is_free: Vec<bool> = (0..model.full_dofs())
        .map(|d| model.free_index(d).is_some())
        .collect();

    // --- stage 1: an exact fold. Left half bent to a cylinder of curvature k1 (angle θ = k1 X),
    // right half kinked up by ψ at the hinge and bent back with curvature k2. Directors are the
    // surface normals (−sin θ, 0, cos θ): a rotation about V2 = +y by β = −θ.
    let (k1, psi, k2): (f64, f64, f64) = (0.5, 1.0, -0.3);
    let theta_h = k1 * 1.0;
    let hinge_pt = Vector3::new(theta_h.sin() / k1, 0.0, (1.0 - theta_h.cos()) / k1);
    let shape = |x: f64, right: bool| -> (Vector3<f64>, f64) {
        if !right {
            let th = k1 * x;
            (Vector3::new(th.sin() / k1, 0.0, (1.0 - th.cos()) / k1), th)
        } else {
            let th1 = theta_h + psi;
            let th = th1 + k2 * (x - 1.0);
            (
                hinge_pt
                    + Vector3::new(
                        (th.sin() - th1.sin()) / k2,
                        0.0,
                        -(th.cos() - th1.cos()) / k2,
                    ),
                th,
            )
        }
    };
    for n in 0..nn {
        let xr = model.reference[n];
        let (p, _) = shape(xr.x, xr.x > 1.0 + 1e-12);
        let u = p + Vector3::new(0.0, xr.y, 0.0) - xr;
        for i in 0..3 {
            let d = model.dof_u(n, i);
            model.q[d] = u[i];
        }
    }
    for e in 0..model.element_count() {
        let t = model.mesh.triangles[e];
        let right = t.iter().map(|&k| model.reference[k].x).sum::<f64>() / 3.0 > 1.0;
        for k in 0..3 {
            let s = model.elem_slots[e][k];
            let (_, th) = shape(model.reference[t[k]].x, right);
            let d = model.dof_beta(s);
            model.q[d] = -th;
        }
    }
    model.update_directors();
    for &n in &hinge_nodes {
        let (s0, s1) = (model.node_slots[n][0], model.node_slots[n][1]);
        let fold = angle_between(&model.slots[s0].triad.vn, &model.slots[s1].triad.vn);
        assert!(
            (fold - psi).abs() < 1e-12,
            "stage 1 folds the hinge by ψ exactly: {fold}"
        );
    }

    // --- stage 2: a large generic perturbation (translations ±0.04 mm, rotations ±0.3 rad) ---
    let mut rng = Lcg(0x5eed);
    for d in 0..model.full_dofs() {
        if is_free[d] {
            model.q[d] = if model.is_rotation(d) { 0.2 } else { 0.04 } * rng.next();
        }
    }
    model.update_directors();
    let mut min_fold = f64::INFINITY;
    for &n in &hinge_nodes {
        let (s0, s1) = (model.node_slots[n][0], model.node_slots[n][1]);
        min_fold = min_fold.min(angle_between(
            &model.slots[s0].triad.vn,
            &model.slots[s1].triad.vn,
        ));
    }
    assert!(
        min_fold > 30f64.to_radians(),
        "hinge folded by > 30°: {:.1}°",
        min_fold.to_degrees()
    );

    // --- stage 3: evaluate at a nonzero pending increment (second-order director terms active)
    for d in 0..model.full_dofs() {
        if is_free[d] {
            model.q[d] = if model.is_rotation(d) { 0.1 } else { 0.02 } * rng.next();
        }
    }
    for b in model.qb.iter_mut() {
        *b = [0.05 * rng.next(), 0.05 * rng.next()];
    }

    let (_, k) = model.assemble_dense_uncondensed();
    let free: Vec<usize> = (0..model.full_dofs()).filter(|&d| is_free[d]).collect();
    let nf = model.full_dofs();
    let mut k_fd = DMatrix::zeros(nf, free.len());
    let mut k_an = DMatrix::zeros(nf, free.len());
    let h = 1e-6;
    for (c, &j) in free.iter().enumerate() {
        let q0 = model.q[j];
        model.q[j] = q0 + h;
        let (fp, _) = model.assemble_dense_uncondensed();
        model.q[j] = q0 - h;
        let (fm, _) = model.assemble_dense_uncondensed();
        model.q[j] = q0;
        for i in 0..nf {
            k_fd[(i, c)] = (fp[i] - fm[i]) / (2.0 * h);
            k_an[(i, c)] = k[(i, j)];
        }
    }
    let err = rel_frobenius(&k_an, &k_fd);
    // the same over the rotation rows and columns alone (bending and hinge terms are orders of
    // magnitude smaller than the membrane ones and would hide in the full norm)
    let rot_rows: Vec<usize> = (0..nf).filter(|&i| model.is_rotation(i)).collect();
    let rot_cols: Vec<usize> = (0..free.len())
        .filter(|&c| model.is_rotation(free[c]))
        .collect();
    let sub = |m: &DMatrix<f64>| {
        DMatrix::from_fn(rot_rows.len(), rot_cols.len(), |a, b| {
            m[(rot_rows[a], rot_cols[b])]
        })
    };
    let err_rot = rel_frobenius(&sub(&k_an), &sub(&k_fd));
    // symmetry over the free DOFs (Hessian of the strain energy)
    let kff = DMatrix::from_fn(free.len(), free.len(), |a, b| k[(free[a], free[b])]);
    let asym = (&kff - kff.transpose()).norm() / kff.norm();
    println!(
        "tangent: {} free DOFs, rel. Frobenius error {err:.3e} (rotation block {err_rot:.3e}), asymmetry {asym:.3e}, min hinge fold {:.1}°, {:.2} s",
        free.len(),
        min_fold.to_degrees(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        err <= 1e-6,
        "tangent vs finite differences: relative Frobenius error {err:.3e} > 1e-6"
    );
    assert!(
        err_rot <= 1e-6,
        "rotation block vs finite differences: relative Frobenius error {err_rot:.3e} > 1e-6"
    );
    // round-off level: ~1e-16 per entry times the number of summed terms, far below 1e-10
    assert!(
        asym <= 1e-10,
        "tangent not symmetric: ‖K − Kᵀ‖/‖K‖ = {asym:.3e}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2–3. patch tests
// ---------------------------------------------------------------------------------------------

/// Constant membrane strain on a distorted patch. Reference: a homogeneous deformation
/// u = ε·X solves the elasticity equations exactly (uniform stress, zero divergence), also in
/// the geometrically nonlinear theory (uniform F, uniform Green strain); a conforming element
/// must reproduce it exactly (the patch test, Irons & Razzaque 1972; MacNeal & Harder 1985,
/// Finite Elem. Anal. Des. 1:3–20, membrane patch; Lee, Lee & Bathe 2014, Comput. Struct.
/// 138:12–23, report that MITC3+ passes it). Flat, midplane-symmetric: no out-of-plane response.
#[test]
fn patch_constant_membrane_strain() {
    let t0 = Instant::now();
    let (mut model, boundary, interior) = patch_model();
    let (exx, eyy, gxy) = (1e-6, -4e-7, 3e-7);
    let field = |x: &Vector3<f64>| {
        Vector3::new(
            exx * x.x + 0.5 * gxy * x.y,
            0.5 * gxy * x.x + eyy * x.y,
            0.0,
        )
    };
    model.set_fixed(&clamp_dofs(&model, &boundary)).unwrap();
    let mut loads = LoadCase::default();
    for &n in &boundary {
        let u = field(&model.reference[n]);
        for i in 0..3 {
            loads.prescribed.push((model.dof_u(n, i), u[i]));
        }
    }
    let run = solve_static(
        &mut model,
        &loads,
        1,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    let scale = (0..model.node_count())
        .map(|n| field(&model.reference[n]).norm())
        .fold(0.0, f64::max);
    let mut err = 0.0f64;
    let mut tilt = 0.0f64;
    for &n in &interior {
        err = err.max((model.displacement(n) - field(&model.reference[n])).norm() / scale);
        let s = model.node_slots[n][0];
        tilt = tilt.max((model.slots[s].triad.vn - Vector3::z()).norm());
    }
    let strain = exx.abs().max(eyy.abs()).max(gxy.abs());
    println!(
        "membrane patch: max interior displacement error {err:.3e} (relative), director tilt {tilt:.3e} rad, {} iterations, {:.3} s",
        run.stats.newton_iterations,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        err <= 1e-9,
        "membrane patch: interior displacement error {err:.3e} > 1e-9 relative"
    );
    // directors must stay normal: any tilt is spurious membrane–bending coupling
    assert!(
        tilt <= 1e-9 * strain,
        "membrane patch: director tilt {tilt:.3e} rad (strain {strain:.1e})"
    );
}

/// Constant bending and twisting curvature on the distorted patch, ν ≠ 0. Reference: plate
/// theory (Timoshenko & Woinowsky-Krieger, Theory of Plates and Shells, 2nd ed. 1959, ch. 2
/// and §10): w = −(κx X² + κy Y²)/2 − κxy X Y gives constant moments, zero shear forces, hence
/// zero transverse shear strain (rotations equal to slopes) and equilibrium with no load in
/// the interior — an exact solution of both the Kirchhoff and the Reissner–Mindlin plate, which
/// the element must reproduce from boundary data (bending patch test: MacNeal & Harder 1985;
/// passed by MITC3+ per Lee, Lee & Bathe 2014). Curvatures are tiny so that the geometric
/// nonlinearity is far below the tolerance (relative effect ~ (κL)², i.e. 1e-12).
#[test]
fn patch_constant_bending() {
    let t0 = Instant::now();
    let (mut model, boundary, interior) = patch_model();
    let (kx, ky, kxy) = (1e-6, -6e-7, 4e-7);
    let w = |x: &Vector3<f64>| -0.5 * (kx * x.x * x.x + ky * x.y * x.y) - kxy * x.x * x.y;
    let w_x = |x: &Vector3<f64>| -kx * x.x - kxy * x.y;
    let w_y = |x: &Vector3<f64>| -ky * x.y - kxy * x.x;
    model.set_fixed(&clamp_dofs(&model, &boundary)).unwrap();
    let mut loads = LoadCase::default();
    for &n in &boundary {
        let x = model.reference[n];
        // triads at a flat node: V1 = +x, V2 = +y
        assert!((model.slots[model.node_slots[n][0]].triad.v1 - Vector3::x()).norm() < 1e-14);
        loads.prescribed.push((model.dof_u(n, 2), w(&x)));
        loads.prescribed.push((model.dof_alpha(n), w_y(&x)));
        loads
            .prescribed
            .push((model.dof_beta(model.node_slots[n][0]), -w_x(&x)));
    }
    let run = solve_static(
        &mut model,
        &loads,
        1,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    let w_scale = (0..model.node_count())
        .map(|n| w(&model.reference[n]).abs())
        .fold(0.0, f64::max);
    let slope_scale = (0..model.node_count())
        .map(|n| w_x(&model.reference[n]).hypot(w_y(&model.reference[n])))
        .fold(0.0, f64::max);
    let (mut err_w, mut err_rot, mut err_inplane) = (0.0f64, 0.0f64, 0.0f64);
    for &n in &interior {
        let x = model.reference[n];
        let u = model.displacement(n);
        err_w = err_w.max((u.z - w(&x)).abs() / w_scale);
        err_inplane = err_inplane.max(u.x.hypot(u.y) / w_scale);
        // director of the deformed surface (−w_x, −w_y, 1)/‖·‖
        let vn = model.slots[model.node_slots[n][0]].triad.vn;
        let exact = Vector3::new(-w_x(&x), -w_y(&x), 1.0).normalize();
        err_rot = err_rot.max((vn - exact).norm() / slope_scale);
    }
    println!(
        "bending patch: interior w error {err_w:.3e}, rotation error {err_rot:.3e}, in-plane {err_inplane:.3e} (relative), {} iterations, {:.3} s",
        run.stats.newton_iterations,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        err_w <= 1e-6,
        "bending patch: interior w error {err_w:.3e} > 1e-6 relative"
    );
    assert!(
        err_rot <= 1e-6,
        "bending patch: interior rotation error {err_rot:.3e} > 1e-6 relative"
    );
    assert!(
        err_inplane <= 1e-6,
        "bending patch: spurious in-plane displacement {err_inplane:.3e} relative to w"
    );
}

// ---------------------------------------------------------------------------------------------
// 4. a hinge transmits no moment
// ---------------------------------------------------------------------------------------------

const LH: f64 = 5.0;
const BEAM_T: f64 = 0.05;
/// E such that EI = E·b·t³/12 = 1 N·mm² with b = 1 mm, t = 0.05 mm.
const BEAM_E: f64 = 12.0 / (BEAM_T * BEAM_T * BEAM_T);

struct BeamResult {
    w: f64,
    u: f64,
    /// Angle between the two directors of each hinge node (rad; 0 without a hinge).
    kink: Vec<f64>,
    /// Angle of each side's director from +z at the hinge nodes (rad).
    side_tilt: Vec<f64>,
    iterations: usize,
}

/// Beam of span 2·Lh, width 1, clamped at x = 0, guided at x = 2Lh (u_y = u_z = 0, all
/// rotations 0, u_x free), total dead force `p` (+z) shared by the nodes of the line x = Lh,
/// with or without a hinge there; `nx_half` cells per half, one across.
fn hinged_beam(with_hinge: bool, p: f64, steps: usize, nx_half: usize) -> BeamResult {
    let mesh = Mesh::rectangle(0.0, 0.0, 2.0 * LH, 1.0, 2 * nx_half, 1, Diagonal::Alternate);
    let (a, b) = (Vector3::new(LH, 0.0, 0.0), Vector3::new(LH, 1.0, 0.0));
    let mid = mesh.nodes_on_segment(a, b, 1e-9);
    assert_eq!(mid.len(), 2);
    let hinges = if with_hinge {
        vec![HingeLine {
            name: "h".into(),
            a,
            b,
        }]
    } else {
        vec![]
    };
    let mut model = ShellModel::new(mesh, Material::new(BEAM_E, 0.0), BEAM_T, &hinges).unwrap();
    if with_hinge {
        assert_eq!(model.hinges[0].nodes, mid);
    }
    let mut fixed = clamp_dofs(&model, model.mesh.node_set("left").unwrap());
    for &n in model.mesh.node_set("right").unwrap() {
        fixed.extend([model.dof_u(n, 1), model.dof_u(n, 2), model.dof_alpha(n)]);
        fixed.extend(model.node_slots[n].iter().map(|&s| model.dof_beta(s)));
    }
    model.set_fixed(&fixed).unwrap();
    let mut loads = LoadCase::default();
    for &n in &mid {
        let force = Vector3::new(0.0, 0.0, p / mid.len() as f64);
        loads.nodal.push(NodalLoad {
            node: n,
            slot: model.node_slots[n][0],
            force,
            moment: Vector3::zeros(),
        });
    }
    let run = solve_static(
        &mut model,
        &loads,
        steps,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )
    .unwrap_or_else(|e| {
        panic!("beam with_hinge = {with_hinge}, P = {p:e} N, {steps} steps: solve failed: {e}")
    });
    let d = model.mean_displacement(&mid);
    let mut kink = Vec::new();
    let mut side_tilt = Vec::new();
    for &n in &mid {
        let vns: Vec<Vector3<f64>> = model.node_slots[n]
            .iter()
            .map(|&s| model.slots[s].triad.vn)
            .collect();
        kink.push(if vns.len() == 2 {
            angle_between(&vns[0], &vns[1])
        } else {
            0.0
        });
        side_tilt.extend(vns.iter().map(|v| angle_between(v, &Vector3::z())));
    }
    BeamResult {
        w: d.z,
        u: d.x,
        kink,
        side_tilt,
        iterations: run.stats.newton_iterations,
    }
}

/// Reference: with a moment-free hinge at midspan and a guided far end that takes no axial
/// force, symmetry and equilibrium make each half a cantilever of length Lh with a dead tip
/// force P/2 perpendicular to the undeformed axis and no tip moment. Small load: linear beam
/// theory, w = (P/2) Lh³/(3EI) (shear deformation ~ t²/Lh² ≈ 1e-4, negligible). Large load,
/// (P/2) Lh²/EI = 4: the inextensible elastica (Bisshopp & Drucker 1945; Mattiasson 1981:
/// w/L = 0.669964, −u/L = 0.328941), evaluated by `elastica_tip_load`; the hinge kink is twice
/// the elastica's tip angle. Without the hinge the beam is clamped at both ends (the guided end
/// adds no axial force in linear theory): w = P (2Lh)³/(192 EI), a quarter of the hinged one.
#[test]
fn hinge_transmits_no_moment_small_and_large_rotation() {
    let t0 = Instant::now();
    let ei = BEAM_E * 1.0 * BEAM_T.powi(3) / 12.0;
    assert!((ei - 1.0).abs() < 1e-12);
    let nx_half = 40;

    // the reference implementation agrees with the published elastica numbers (Mattiasson 1981)
    let el4 = elastica_tip_load(4.0);
    assert!((el4.w_over_l - 0.669964).abs() < 2e-6 && (el4.minus_u_over_l - 0.328941).abs() < 2e-6);

    // small load: k = (P/2) Lh² / EI = 1e-3
    let k_small = 1e-3;
    let p_small = 2.0 * k_small * ei / (LH * LH);
    let stiff = hinged_beam(false, p_small, 1, nx_half);
    let w_ff = p_small * (2.0 * LH).powi(3) / (192.0 * ei);
    let err_ff = (stiff.w - w_ff).abs() / w_ff;
    println!(
        "no hinge, small load: w = {:.6e} vs P(2Lh)³/192EI = {w_ff:.6e} (err {err_ff:.3e})",
        stiff.w
    );
    let hinged = hinged_beam(true, p_small, 1, nx_half);
    let w_lin = 0.5 * p_small * LH.powi(3) / (3.0 * ei);
    let err_small = (hinged.w - w_lin).abs() / w_lin;
    let kink_small = hinged
        .kink
        .iter()
        .map(|k| (k - 2.0 * 0.5 * k_small).abs() / k_small)
        .fold(0.0, f64::max);
    let ratio = hinged.w / stiff.w;
    println!(
        "hinge small load: w = {:.6e} vs (P/2)Lh³/3EI = {w_lin:.6e} (err {err_small:.3e}), kink err {kink_small:.3e}; \
         ratio to no hinge {ratio:.4} (exact 4)",
        hinged.w
    );
    assert!(
        err_small <= 0.01,
        "hinged beam, small load: w error {err_small:.3e} > 1%"
    );
    assert!(
        err_ff <= 0.01,
        "beam without hinge, small load: w error {err_ff:.3e} > 1%"
    );
    assert!(
        (ratio / 4.0 - 1.0).abs() <= 0.01,
        "hinged / unhinged deflection {ratio:.4}, expected 4"
    );
    // linear theory: each side rotates by θ_tip = (P/2) Lh²/(2EI) = k/2, the kink is k
    assert!(
        kink_small <= 0.02,
        "small-load hinge kink off by {kink_small:.3e} (relative)"
    );
    assert!(stiff.kink.iter().all(|&k| k == 0.0));

    // large load: k = 4
    let k_big = 4.0;
    let p_big = 2.0 * k_big * ei / (LH * LH);
    let big = hinged_beam(true, p_big, 16, nx_half);
    let err_w = (big.w / LH - el4.w_over_l).abs() / el4.w_over_l;
    let err_u = (-big.u / LH - el4.minus_u_over_l).abs() / el4.minus_u_over_l;
    let kink_err = big
        .kink
        .iter()
        .map(|k| (k - 2.0 * el4.tip_angle).abs() / (2.0 * el4.tip_angle))
        .fold(0.0, f64::max);
    let tilt_err = big
        .side_tilt
        .iter()
        .map(|t| (t - el4.tip_angle).abs() / el4.tip_angle)
        .fold(0.0, f64::max);
    println!(
        "hinge k = 4: w/Lh = {:.6} (elastica {:.6}, err {err_w:.3e}), −u/Lh = {:.6} (elastica {:.6}, err {err_u:.3e}), \
         kink {:.4} rad vs 2θ_tip = {:.4} (err {kink_err:.3e}), side tilt err {tilt_err:.3e}, {} iterations; {:.2} s",
        big.w / LH,
        el4.w_over_l,
        -big.u / LH,
        el4.minus_u_over_l,
        big.kink[0],
        2.0 * el4.tip_angle,
        big.iterations,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        err_w <= 0.01,
        "hinged beam, k = 4: w/Lh error {err_w:.3e} > 1%"
    );
    assert!(
        err_u <= 0.01,
        "hinged beam, k = 4: −u/Lh error {err_u:.3e} > 1%"
    );
    assert!(
        kink_err <= 0.02,
        "hinged beam, k = 4: kink off by {kink_err:.3e} > 2%"
    );
    assert!(
        tilt_err <= 0.02,
        "hinged beam, k = 4: side director tilt off by {tilt_err:.3e} > 2%"
    );
}

// ---------------------------------------------------------------------------------------------
// 5–6. Newton and step control on the end-moment roll-up (Sze, Liu & Lo 2004 §3.2)
// ---------------------------------------------------------------------------------------------

/// Sze et al. (2004) §3.2: L = 12, b = 1, t = 0.1, E = 1.2e6, ν = 0 (EI = 100), M = 2π EI/L
/// rolls the strip into a full circle; coarse 32 × 1 mesh.
fn rollup_spec(steps: usize, newton: NewtonOptions) -> CantileverSpec {
    CantileverSpec {
        length: 12.0,
        width: 1.0,
        thickness: 0.1,
        nx: 32,
        ny: 1,
        diagonal: Diagonal::Alternate,
        youngs_modulus: 1.2e6,
        poisson_ratio: 0.0,
        load: EndLoad::Moment,
        magnitude: 2.0 * PI * 100.0 / 12.0,
        steps,
        newton,
        thickness_strain: Default::default(),
    }
}

/// Reference: Newton–Raphson with the exact Jacobian converges quadratically near a regular
/// solution (Kantorovich; e.g. Dennis & Schnabel 1983, Numerical Methods for Unconstrained
/// Optimization and Nonlinear Equations, Thm. 5.2.1): ‖r_{k+1}‖ ≤ C ‖r_k‖². Checked as an order
/// bound on every pair of consecutive iterates with 1e-7 ≤ r_k ≤ 1e-2 (the asymptotic range):
/// r_{k+1} ≤ C r_k² with C = 1e3 in these relative-residual units (a linear rate ρ would break it
/// as soon as r_k < ρ/C), unless r_{k+1} is already below 1e-7 or 10× the step's converged
/// residual, where
/// round-off dominates and no order can be measured (position round-off ε·L ≈ 3e-15 mm times the
/// membrane stiffness E t / h ≈ 3e5 N/mm gives ~1e-9 N per DOF, ~1e-8–1e-7 relative to the
/// loads of the first steps).
#[test]
fn newton_converges_quadratically() {
    let t0 = Instant::now();
    // the case: the 256-triangle strip (128 × 1) rolled up in 100 steps
    let spec = CantileverSpec {
        nx: 128,
        ..rollup_spec(100, NewtonOptions::default())
    };
    let run = cantilever::run(&spec, &mut |_| {}).unwrap();
    let mut pairs = 0;
    let mut worst = f64::INFINITY;
    let mut max_c = 0.0f64;
    let mut failures = Vec::new();
    for (step, h) in run.residual_history.iter().enumerate() {
        // the step's converged residual marks its round-off floor (it grows as the load shrinks)
        let floor = 10.0 * h.last().copied().unwrap_or(0.0);
        for w in h.windows(2) {
            let (r0, r1) = (w[0], w[1]);
            if (1e-7..=1e-2).contains(&r0) {
                pairs += 1;
                let order = r1.ln() / r0.ln();
                if r1 >= 1e-7 {
                    worst = worst.min(order);
                    max_c = max_c.max(r1 / (r0 * r0));
                }
                if r1 > (1e3 * r0 * r0).max(1e-7).max(floor) {
                    failures.push(format!(
                        "step {}: {r0:.3e} → {r1:.3e} (order {order:.2})",
                        step + 1
                    ));
                }
            }
        }
    }
    let iters: usize = run.newton_iterations.iter().sum();
    let avg = iters as f64 / run.newton_iterations.len() as f64;
    println!(
        "newton: {} steps, {iters} iterations (avg {avg:.2}/step), {} cuts, {pairs} pairs checked, worst order {worst:.2}, max r_k+1/r_k² {max_c:.3e}; \
         {:.2} s",
        run.newton_iterations.len(),
        run.stats.step_cuts,
        t0.elapsed().as_secs_f64()
    );
    for (step, h) in run.residual_history.iter().enumerate() {
        let h: Vec<String> = h.iter().map(|r| format!("{r:.2e}")).collect();
        println!("  step {:2}: {}", step + 1, h.join(" "));
    }
    assert_eq!(run.newton_iterations.len(), 100);
    // collect every violated check, so that one run reports all of them
    let mut violated = Vec::new();
    if !failures.is_empty() {
        violated.push(format!("convergence not quadratic: {failures:?}"));
    }
    // enough pairs in the asymptotic range to measure the order at all
    if pairs < 10 {
        violated.push(format!(
            "too few iterates in the asymptotic range to measure the order ({pairs})"
        ));
    }
    if avg > 5.0 {
        violated.push(format!("average Newton iterations per step {avg:.2} > 5"));
    }
    // and the roll-up itself: the tip closes the circle (Sze et al. 2004, Eqs. 46–47)
    let exact = end_moment_exact(12.0, 2.0 * PI);
    let tip = run.tip.last().unwrap();
    let err = (tip[0] - exact[0]).hypot(tip[2] - exact[1]) / 12.0;
    println!("  full-circle tip error {err:.3e} L");
    if err > 0.02 {
        violated.push(format!("full-circle tip error {err:.3e} L > 2%"));
    }
    assert!(violated.is_empty(), "{}", violated.join("; "));
}

/// Reference for the tip: the circular arc of Sze et al. (2004) Eqs. 46–47 at M/M0 = 2π (the
/// tip returns to the clamp: u_x = −L, u_z = 0). Step control: a half-circle increment cannot
/// be solved in ≤ 4 Newton iterations, so the driver must cut it and still reach λ = 1; with a
/// floor of half a step and only 2 iterations it must give up with an error naming λ.
#[test]
fn step_cutting_recovers_and_floor_errors_clearly() {
    let t0 = Instant::now();
    let opts = NewtonOptions {
        max_iterations: 4,
        ..NewtonOptions::default()
    };
    let run = cantilever::run(&rollup_spec(2, opts), &mut |_| {}).unwrap();
    let exact = end_moment_exact(12.0, 2.0 * PI);
    let tip = run.tip.last().unwrap();
    let err = (tip[0] - exact[0]).hypot(tip[2] - exact[1]) / 12.0;
    println!(
        "step cutting: {} cuts, {} increments, {} iterations, final tip ({:.4}, {:.4}) vs exact ({:.4}, {:.4}): err {err:.3e} L; {:.2} s",
        run.stats.step_cuts,
        run.stats.increments,
        run.stats.newton_iterations,
        tip[0],
        tip[2],
        exact[0],
        exact[1],
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(run.load_factors.len(), 2);
    assert!((run.load_factors[1] - 1.0).abs() < 1e-12);
    assert!(
        run.stats.step_cuts > 0,
        "a half-circle increment with 4 iterations should have been cut"
    );
    assert!(
        err <= 0.02,
        "after step cutting, full-circle tip error {err:.3e} L > 2%"
    );

    let opts = NewtonOptions {
        max_iterations: 2,
        min_step_fraction: 0.5,
        ..NewtonOptions::default()
    };
    match cantilever::run(&rollup_spec(2, opts), &mut |_| {}) {
        Err(e @ SolveError::StepTooSmall { load_factor, .. }) => {
            let msg = e.to_string();
            println!("floor: {msg}");
            assert!(
                load_factor > 0.0 && load_factor <= 1.0,
                "load factor {load_factor}"
            );
            assert!(
                msg.contains("load factor") && msg.contains(&format!("{load_factor:.6}")),
                "message: {msg}"
            );
        }
        Err(e) => panic!("expected StepTooSmall, got {e}"),
        Ok(r) => panic!(
            "expected StepTooSmall, but the run converged ({} steps)",
            r.load_factors.len()
        ),
    }
}

/// The paper's scheme (Eq. 7 inside the element, exact director update only after a converged
/// increment) converges, as the increments shrink, to the discrete solution that the default
/// (exact rotation chart, update after every iteration) reaches at any step size. Eq. 7 turns
/// a director by atan(β / (1 − β²/2)) rather than β, so a fixed end couple M·β does O(β²) too
/// much work per increment: the paper's scheme is second order in the load step. Reference: the
/// closed-form roll-up of the shell model (`end_moment_shell`, derived in `reference`).
#[test]
fn paper_director_update_converges_to_the_default_as_steps_shrink() {
    use magswim::reference::end_moment_shell;
    use magswim::shell::DirectorUpdate;
    let tip_error = |steps: usize, update: DirectorUpdate| {
        let newton = NewtonOptions {
            director_update: update,
            max_rotation_increment: 1.5,
            ..NewtonOptions::default()
        };
        let run = cantilever::run(&rollup_spec(steps, newton), &mut |_| {}).unwrap();
        let tip = run.tip.last().unwrap();
        let exact = end_moment_shell(12.0, 0.1, 2.0 * PI);
        (tip[0] - exact[0]).hypot(tip[2] - exact[1]) / 12.0
    };
    let default_10 = tip_error(10, DirectorUpdate::Iteration);
    let default_100 = tip_error(100, DirectorUpdate::Iteration);
    let paper: Vec<f64> = [10, 100, 200]
        .iter()
        .map(|&n| tip_error(n, DirectorUpdate::Increment))
        .collect();
    println!(
        "tip error / L: default 10 steps {default_10:.3e}, 100 steps {default_100:.3e}; paper 10/100/200 steps {:.3e} {:.3e} {:.3e}",
        paper[0], paper[1], paper[2]
    );
    // the default does not depend on the step size
    assert!(
        (default_10 - default_100).abs() < 1e-9,
        "{default_10:e} vs {default_100:e}"
    );
    // the paper's scheme approaches it at second order in the step: halving divides the gap by 4
    let (gap_100, gap_200) = (
        (paper[1] - default_100).abs(),
        (paper[2] - default_100).abs(),
    );
    assert!(
        gap_200 < 0.35 * gap_100 && gap_200 > 0.15 * gap_100,
        "gaps {gap_100:e} → {gap_200:e}"
    );
    assert!(
        paper[0] > 10.0 * default_10,
        "{:e} vs {default_10:e}",
        paper[0]
    );
}
