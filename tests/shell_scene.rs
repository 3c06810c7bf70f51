//! The `shell` scene (`scene::shell`, `preset::shell`): its benchmark presets against their
//! published references, the same answers as the scenes they generalise, a follower
//! pressure against a closed form, and bad scenes refused with messages that name the key.
//! Run with `cargo test --release`.
//!
//! The benchmark meshes under `presets/meshes/` are written by `Mesh::write_gmsh_str` from the
//! generators; `shipped_meshes_are_the_generators` checks that, and rewrites them when run
//! with `MAGSWIM_BLESS=1`.

use magswim::mesh::{Diagonal, Mesh};
use magswim::preset::CantileverPreset;
use magswim::preset::{Preset, ShellPreset};
use magswim::reference;
use magswim::scene::cantilever;
use magswim::scene::shell::{self, ShellRun, ShellRunError};
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};

fn presets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("presets")
}

/// The pinched cylinder's octant: R = 300 mm, θ ∈ [0, π/2], z ∈ [0, 300 mm].
fn octant(n: usize) -> Mesh {
    Mesh::cylinder_patch(300.0, FRAC_PI_2, 300.0, n, n, Diagonal::Alternate)
}

/// The magnetized-strip mesh: 10 × 1 mm, 80 × 1 cells, `magnet-tip` on the last tenth.
fn magnetic_strip_mesh() -> Mesh {
    let mut m = Mesh::rectangle(0.0, 0.0, 10.0, 1.0, 80, 1, Diagonal::Alternate);
    let x_start = 0.9 * 10.0 - 1e-9 * 10.0;
    let tip = (0..m.triangles.len())
        .filter(|&e| m.triangles[e].iter().all(|&k| m.nodes[k].x >= x_start))
        .collect();
    m.triangle_sets.insert("magnet-tip".into(), tip);
    m.triangle_sets
        .insert("strip".into(), (0..m.triangles.len()).collect());
    m
}

fn shipped_meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("pinched-cylinder-octant.msh", octant(32)),
        (
            "cantilever-10x1-64x2.msh",
            Mesh::rectangle(0.0, 0.0, 10.0, 1.0, 64, 2, Diagonal::Alternate),
        ),
        (
            "cantilever-12x1-128x1.msh",
            Mesh::rectangle(0.0, 0.0, 12.0, 1.0, 128, 1, Diagonal::Alternate),
        ),
        ("magnetic-strip.msh", magnetic_strip_mesh()),
    ]
}

#[test]
fn shipped_meshes_are_the_generators() {
    for (name, mesh) in shipped_meshes() {
        let path = presets_dir().join("meshes").join(name);
        let text = mesh.write_gmsh_str();
        if std::env::var_os("MAGSWIM_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == text,
            "{} is not the generator's mesh; rewrite it with \
             MAGSWIM_BLESS=1 cargo test --release --test shell_scene shipped_meshes",
            path.display()
        );
    }
}

fn load(name: &str, overrides: &[&str]) -> ShellPreset {
    let path = presets_dir().join(name);
    match Preset::load_with_overrides(&path, overrides).unwrap() {
        Preset::Shell(p) => *p,
        other => panic!("{name} is a {:?} preset", other.scene()),
    }
}

fn run(p: &ShellPreset) -> Result<ShellRun, ShellRunError> {
    let spec = p.to_shell_spec(&presets_dir()).unwrap();
    shell::run(&spec, &mut |_| {})
}

/// Runs a benchmark preset and asserts every one of its reference checks passes.
fn assert_checks_pass(name: &str) -> ShellRun {
    let p = load(name, &[]);
    let r = run(&p).unwrap();
    let checks = p.reference_checks(&r);
    assert!(!checks.is_empty());
    for c in &checks {
        assert!(c.pass, "{name}: {c:?}");
    }
    r
}

/// MacNeal & Harder 1985: the radial displacement under the load is 1.8248e-5 (the shipped
/// 32 × 32 octant within its 5 % check), and the generator's meshes converge to it at second
/// order in the cell size (the linear triangle's displacement error, O(h²)).
#[test]
fn the_pinched_cylinder_converges_to_macneal_harder() {
    assert_checks_pass("pinched-cylinder.toml");
    let errors: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|n| {
            let mesh = format!(
                "mesh={{kind=\"cylinder\", radius=300.0, angle={FRAC_PI_2:?}, length=300.0, \
                 nx={n}, ny={n}}}"
            );
            let p = load("pinched-cylinder.toml", &[mesh.as_str()]);
            p.reference_checks(&run(&p).unwrap())[0].rel_error.unwrap()
        })
        .collect();
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    let order = (errors[1] / errors[2]).log2();
    assert!(
        (1.5..2.5).contains(&order),
        "order {order}, errors {errors:?}"
    );
}

/// The Gmsh-meshed cantilevers are the cantilever scene's, step for step, and pass Sze's
/// table and Eqs. 46–47.
#[test]
fn the_cantilevers_from_gmsh_equal_the_generator() {
    for (shell_preset, cantilever_preset) in [
        (
            "shell-cantilever-end-shear.toml",
            "cantilever-end-shear.toml",
        ),
        (
            "shell-cantilever-end-moment.toml",
            "cantilever-end-moment.toml",
        ),
    ] {
        let r = assert_checks_pass(shell_preset);
        let text = std::fs::read_to_string(presets_dir().join(cantilever_preset)).unwrap();
        let c = CantileverPreset::from_toml_str(&text).unwrap();
        let reference = cantilever::run(&c.to_cantilever_spec(), &mut |_| {}).unwrap();
        assert_eq!(r.load_factors.len(), reference.tip.len());
        let scale = c.geometry.length;
        for (mine, theirs) in r.points[0].displacement.iter().zip(&reference.tip) {
            for k in 0..3 {
                assert!(
                    (mine[k] - theirs[k]).abs() <= 1e-9 * scale,
                    "{shell_preset}: {mine:?} vs {theirs:?}"
                );
            }
        }
    }
}

/// The magnetized strip bends to the elastica's tip angle, and the preset's reference is the
/// function's value (not a number typed in).
#[test]
fn the_magnetic_strip_bends_to_the_elastica() {
    let p = load("magnetic-strip.toml", &[]);
    let elastica = reference::magnetic_strip_tip_angle(20.0, FRAC_PI_2, 0.1);
    assert!((p.checks[0].reference + elastica).abs() < 1e-12 * elastica);
    assert_checks_pass("magnetic-strip.toml");
}

/// A box set on the rectangle generator's mesh picks the same magnetized tip as the Gmsh
/// file's physical surface, so the strip can be refined (`magswim convergence`) with its
/// magnet kept: the same tip angle at every level. A box over a taken name is refused.
#[test]
fn a_box_set_magnetizes_the_generator_s_strip_as_the_gmsh_surface() {
    let mesh = "mesh={kind=\"rectangle\", length=10.0, width=1.0, nx=80, ny=1}";
    let tip = "sets=[{name=\"magnet-tip\", min=[9.0, -1.0, -1.0], max=[10.0, 2.0, 1.0]}]";
    let from_gmsh = run(&load("magnetic-strip.toml", &[])).unwrap();
    let from_box = run(&load("magnetic-strip.toml", &[mesh, tip])).unwrap();
    assert_eq!(from_gmsh.levels.len(), from_box.levels.len());
    for (a, b) in from_gmsh.points[0]
        .rotation
        .iter()
        .zip(&from_box.points[0].rotation)
    {
        assert!((a[1] - b[1]).abs() < 1e-12, "{a:?} vs {b:?}");
    }
    let e = run(&load("magnetic-strip.toml", &[tip]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'sets.0.name'") && e.contains("already has a set 'magnet-tip'"),
        "{e}"
    );
}

/// An open cylinder inflated by a follower internal pressure p (ν = 0, no axial force) is a
/// membrane problem with a closed form: hoop stretch λ = r/R with
/// t E (λ² − 1)/2 = p R, the pressure acting on the current area and normal to it (virtual
/// work: 2πR t S δE = p 2π r δr per unit length, S = E E_θθ, E_θθ = (λ² − 1)/2); a dead
/// pressure of the same value gives the smaller t E (λ² − 1)/2 · λ = p R instead.
#[test]
fn a_follower_pressure_inflates_a_cylinder_to_the_closed_form() {
    let (radius, thickness, modulus) = (10.0, 0.1, 1000.0);
    let stretch: f64 = 1.2;
    let p = thickness * modulus * (stretch * stretch - 1.0) / (2.0 * radius);
    let text = |follower: bool| {
        format!(
            r#"
name = "inflated"
scene = "shell"
steps = 10
[mesh]
kind = "cylinder"
radius = {radius:?}
angle = {FRAC_PI_2:?}
length = 5.0
nx = 24
ny = 4
[material]
youngs_modulus = {modulus:?}
poisson_ratio = 0.0
thickness = {thickness:?}
[[supports]]
set = "start"
kind = "symmetry"
normal = "y"
[[supports]]
set = "end"
kind = "symmetry"
normal = "x"
[[supports]]
set = "bottom"
kind = "symmetry"
normal = "z"
# internal: along the outward normal, so negative
[[loads]]
kind = "pressure"
pressure = {:?}
follower = {follower}
[[points]]
name = "rim"
set = "corner-end"
"#,
            -p
        )
    };
    // The rim's radial displacement and the last level's resultants.
    let radial = |follower: bool| {
        let Preset::Shell(preset) = Preset::from_toml_str(&text(follower)).unwrap() else {
            unreachable!()
        };
        let r = run(&preset).unwrap();
        let resultants = r.frames.last().unwrap().resultants.clone();
        (r.points[0].displacement.last().unwrap()[1], resultants)
    };
    let (follower, resultants) = radial(true);
    let expected = (stretch - 1.0) * radius;
    assert!(
        (follower - expected).abs() < 3e-3 * expected,
        "follower: {follower} vs {expected}"
    );
    // The resultants' first axis is x projected on each triangle, here the hoop direction:
    // N11 = t E E_θθ = p R (the reference-frame membrane force of the closed form above), and
    // the open ends carry no axial force.
    assert_membrane_state(&resultants, p * radius);
    // dead load: t E (λ² − 1) λ / 2 = p R, solved by bisection
    let dead_stretch = {
        let (mut lo, mut hi) = (1.0, stretch);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if thickness * modulus * (mid * mid - 1.0) * mid / 2.0 > p * radius {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    };
    let (dead, resultants) = radial(false);
    let expected_dead = (dead_stretch - 1.0) * radius;
    assert!(
        (dead - expected_dead).abs() < 3e-3 * expected_dead,
        "dead: {dead} vs {expected_dead}"
    );
    // t E (λ² − 1)/2 = p R / λ under the dead pressure
    assert_membrane_state(&resultants, p * radius / dead_stretch);
}

/// Every triangle carries the hoop force `hoop` (N/mm) as N11 within 1 %, and no axial or
/// shear force (below 1 % of it).
fn assert_membrane_state(resultants: &[[f64; 6]], hoop: f64) {
    for r in resultants {
        assert!((r[0] - hoop).abs() < 1e-2 * hoop, "{r:?} vs N11 = {hoop}");
        assert!(
            r[1].abs() < 1e-2 * hoop && r[2].abs() < 1e-2 * hoop,
            "{r:?}"
        );
    }
}

/// Equilibrium fixes the end-moment cantilever's resultants at every rotation. Every
/// cross-section carries the applied couple, so M11 = λ M / b in every triangle (ν = 0: the
/// free edges carry no M22). And it carries no axial force. The resultants are the
/// conjugates of the element's strains (N of E⁰ = ½(g·g − G·G), M of E¹ = g·d′ − G·D′),
/// so on a line curved by κ the force across a section is N11 + κ M11 (the virtual work of a
/// translation, δE⁰ = g·δx′, δE¹ = δx′·d′ with d′ = κ g), and that sum vanishes, not N11.
/// The resultants are post-processing values from each triangle's corner directors, so this
/// checks them against statics, not against the element.
#[test]
fn the_end_moment_resultants_are_the_applied_couple() {
    let p = load("shell-cantilever-end-moment.toml", &["steps=20"]);
    let r = run(&p).unwrap();
    // 2π EI / L over the 1 mm edge (the preset's comment); D = E t³/12 per width (ν = 0)
    let couple = 2.0 * PI * 100.0 / 12.0;
    let bending_stiffness = 1.2e6 * 0.1_f64.powi(3) / 12.0;
    for level in [0.25, 0.5] {
        let frame = r
            .frames
            .iter()
            .find(|f| (f.load_factor - level).abs() < 1e-12)
            .unwrap();
        let expected = level * couple;
        for res in &frame.resultants {
            let [n11, n22, n12, m11, m22, m12] = *res;
            assert!(
                (m11.abs() - expected).abs() < 2e-3 * expected,
                "λ = {level}: M11 = {m11} vs {expected}"
            );
            let curvature = m11 / bending_stiffness;
            let axial = n11 + curvature * m11;
            let scale = curvature * m11;
            assert!(
                axial.abs() < 1e-2 * scale,
                "λ = {level}: N11 + κ M11 = {axial} (κ M11 = {scale})"
            );
            assert!(
                [n22, n12].iter().all(|n| n.abs() < 1e-2 * scale)
                    && [m22, m12].iter().all(|m| m.abs() < 1e-2 * expected),
                "λ = {level}: {res:?}"
            );
        }
    }
}

/// The text of the pinched-cylinder preset with `from` replaced by `to`, run.
fn refusal(edit: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(presets_dir().join("pinched-cylinder.toml")).unwrap();
    for (from, to) in edit {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let mut table = magswim::preset::parse_table(&text).unwrap();
    magswim::preset::apply_overrides(&mut table, &[
        "mesh={kind=\"cylinder\", radius=300.0, angle=1.5707963267948966, length=300.0, nx=4, ny=4}",
    ])
    .unwrap();
    let p = ShellPreset::from_table(table).unwrap();
    match run(&p) {
        Ok(_) => panic!("expected a refusal for {edit:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_missing_group_is_named_with_the_groups_the_mesh_has() {
    let e = refusal(&[("set = \"top\"", "set = \"lid\"")]);
    assert!(
        e.starts_with("'supports.3.set': the mesh has no node, edge or surface set 'lid'"),
        "{e}"
    );
    assert!(e.contains("'corner-end'") && e.contains("'top'"), "{e}");
}

#[test]
fn an_empty_set_is_refused() {
    let mut mesh = octant(2);
    mesh.node_sets.insert("nothing".into(), Vec::new());
    let mut spec = load("pinched-cylinder.toml", &[])
        .to_shell_spec(&presets_dir())
        .unwrap();
    spec.mesh = mesh;
    spec.points[0].set = "nothing".into();
    let e = shell::run(&spec, &mut |_| {}).unwrap_err().to_string();
    assert_eq!(e, "'points.0.set': set 'nothing' has no nodes");
}

#[test]
fn a_load_on_a_held_dof_is_refused() {
    // the load point is on the x = 0 symmetry plane: a force along x there is held
    let e = refusal(&[("force = [0.0, -0.25, 0.0]", "force = [0.1, -0.25, 0.0]")]);
    assert!(
        e.starts_with("'loads.0': the load acts on node")
            && e.contains("along u_x, which a support holds"),
        "{e}"
    );
}

#[test]
fn an_unsupported_model_is_refused_naming_the_free_motion() {
    // without the diaphragm and the z = 0 plane the octant slides along z
    let e = refusal(&[
        (
            "[[supports]]\nset = \"top\"\nkind = \"fixed\"\ndofs = [\"ux\", \"uy\", \"rz\"]\n",
            "",
        ),
        (
            "[[supports]]\nset = \"bottom\"\nkind = \"symmetry\"\nnormal = \"z\"\n",
            "",
        ),
    ]);
    assert!(
        e.starts_with("'supports': the model is not held: the supports leave a rigid-body motion free (translation along z)"),
        "{e}"
    );
}

/// The end moment's roll-up, halfway: the tip turned by π about −y (a check of the rotation
/// output against the arc, independent of the preset's own checks).
#[test]
fn the_rotation_output_follows_the_director() {
    let p = load("shell-cantilever-end-moment.toml", &["steps=20"]);
    let r = run(&p).unwrap();
    assert!((r.load_factors[9] - 0.5).abs() < 1e-12);
    let half = r.points[0].rotation[9][1];
    assert!(
        (half + PI).abs() < 2e-3 || (half - PI).abs() < 2e-3,
        "{half}"
    );
}

/// A hinge along a named line carries no moment: a strip clamped at x = 0, hinged across at
/// x = a and held (pinned) at x = L, with a point load P at the middle of the hinged span, is
/// statically determinate. The span between hinge and support carries P/2 at each end, so the
/// clamped part is a cantilever with P/2 at its tip: w_h = (P/2) a³ / (3 EI), and the load
/// point goes down by w_h / 2 + P b³ / (48 EI), b = L − a (linear beam theory): 13.0 P/EI
/// here (mm, N), met within 2e-3 (shear deformation adds about 5e-4). Without the hinge the
/// strip is a propped cantilever and the load point goes down by 7.1 P/EI, so the check
/// cannot pass with the hinge ignored.
#[test]
fn a_hinge_line_carries_no_moment() {
    let (length, width, thickness, modulus, force): (f64, f64, f64, f64, f64) =
        (10.0, 1.0, 0.1, 1.2e6, 0.01);
    let text = format!(
        r#"
name = "hinged-strip"
scene = "shell"
analysis = "linear"
hinges = ["hinge"]
[mesh]
kind = "rectangle"
length = {length:?}
width = {width:?}
nx = 80
ny = 2
[material]
youngs_modulus = {modulus:?}
poisson_ratio = 0.0
thickness = {thickness:?}
[[supports]]
set = "left"
kind = "clamped"
[[supports]]
set = "right"
kind = "pinned"
[[loads]]
kind = "point"
set = "load"
force = [0.0, 0.0, {:?}]
[[points]]
name = "load"
set = "load"
[[points]]
name = "hinge"
set = "hinge"
"#,
        -force / 3.0
    );
    let Preset::Shell(preset) = Preset::from_toml_str(&text).unwrap() else {
        unreachable!()
    };
    let mut spec = preset.to_shell_spec(Path::new(".")).unwrap();
    // the generator names only its edges: add the hinge and load lines across the strip
    let across = |x: f64| -> Vec<usize> {
        let mut nodes: Vec<usize> = (0..spec.mesh.nodes.len())
            .filter(|&n| (spec.mesh.nodes[n].x - x).abs() < 1e-9)
            .collect();
        nodes.sort_by(|&a, &b| spec.mesh.nodes[a].y.total_cmp(&spec.mesh.nodes[b].y));
        nodes
    };
    let (hinge, load) = (across(5.0), across(7.5));
    assert_eq!((hinge.len(), load.len()), (3, 3));
    spec.mesh.add_polyline_set("hinge", hinge);
    spec.mesh.add_polyline_set("load", load);
    let r = shell::run(&spec, &mut |_| {}).unwrap();
    let ei = modulus * width * thickness.powi(3) / 12.0;
    let (a, b) = (5.0f64, 5.0f64);
    let w_hinge = force / 2.0 * a.powi(3) / (3.0 * ei);
    let w_load = w_hinge / 2.0 + force * b.powi(3) / (48.0 * ei);
    let hinge_w = -r.points[1].displacement[0][2];
    let load_w = -r.points[0].displacement[0][2];
    eprintln!(
        "hinged strip: w at the hinge {hinge_w:.6e} mm vs {w_hinge:.6e}, at the load \
         {load_w:.6e} vs {w_load:.6e}"
    );
    assert!(
        (hinge_w - w_hinge).abs() < 2e-3 * w_hinge,
        "hinge: {hinge_w} vs {w_hinge}"
    );
    assert!(
        (load_w - w_load).abs() < 2e-3 * w_load,
        "load point: {load_w} vs {w_load}"
    );
}

/// Displacement control follows a load–displacement path past its limit point. A strip held
/// in its plane and compressed along x by a dead edge load λ F (F = 1 N/mm over the 1 mm
/// edge) is in uniform uniaxial strain: with St Venant–Kirchhoff (ν = 0) the first
/// Piola–Kirchhoff stress is E s (s² − 1)/2 at the stretch s = 1 + u/L, so equilibrium is
/// λ(s) = t E s (1 − s²) / (2 F), which peaks at s = 1/√3 (λ = t E / (3√3 F)) and falls
/// beyond: load control cannot pass the peak; the end displacement raised to −0.7 L can.
#[test]
fn displacement_control_passes_the_limit_point_of_a_compressed_strip() {
    let (modulus, thickness, force): (f64, f64, f64) = (1000.0, 0.01, 1.0);
    let text = format!(
        r#"
name = "compressed-strip"
scene = "shell"
steps = 14
[mesh]
kind = "rectangle"
length = 1.0
width = 1.0
nx = 4
ny = 1
[material]
youngs_modulus = {modulus:?}
poisson_ratio = 0.0
thickness = {thickness:?}
[[supports]]
set = "left"
kind = "pinned"
# in its plane: no deflection, no director rotation
[[supports]]
set = "all"
kind = "fixed"
dofs = ["uz", "alpha", "beta"]
[[loads]]
kind = "edge"
set = "right"
force = [{:?}, 0.0, 0.0]
[[points]]
name = "end"
set = "right"
[control]
point = "end"
axis = "x"
displacement = -0.7
"#,
        -force
    );
    let Preset::Shell(preset) = Preset::from_toml_str(&text).unwrap() else {
        unreachable!()
    };
    let mut spec = preset.to_shell_spec(Path::new(".")).unwrap();
    let all = (0..spec.mesh.nodes.len()).collect();
    spec.mesh.node_sets.insert("all".into(), all);
    let r = shell::run(&spec, &mut |_| {}).unwrap();
    assert_eq!(r.levels.len(), 14);
    let exact = |s: f64| thickness * modulus * s * (1.0 - s * s) / (2.0 * force);
    for (k, &lambda) in r.load_factors.iter().enumerate() {
        let u = r.points[0].displacement[k][0];
        assert!((u - r.levels[k] * -0.7).abs() < 1e-9, "level {k}: u = {u}");
        let expected = exact(1.0 + u);
        assert!(
            (lambda - expected).abs() < 1e-6 * expected,
            "level {k}: λ = {lambda} vs {expected}"
        );
    }
    eprintln!(
        "compressed strip: λ {:?}, Newton iterations {:?}",
        r.load_factors, r.newton_iterations
    );
    let peak = r.load_factors.iter().copied().fold(0.0, f64::max);
    let last = *r.load_factors.last().unwrap();
    let exact_peak = thickness * modulus / (3.0 * 3f64.sqrt() * force);
    assert!(
        peak <= exact_peak && peak > 0.99 * exact_peak,
        "{peak} vs {exact_peak}"
    );
    assert!(
        last < 0.75 * peak,
        "the path must come down past the peak: {last} vs {peak}"
    );
}

/// Displacement control on a path with large rotations: the end-shear cantilever's tip driven
/// to Sze, Liu & Lo's (2004, §3.1 table) w_tip = 6.698 mm at P/Pmax = 1 takes the load factor
/// to 1 and the tip's u to the table's −3.286 mm, each within the table's 1%.
#[test]
fn displacement_control_reaches_sze_s_end_shear_load() {
    let p = load(
        "shell-cantilever-end-shear.toml",
        &["control={point=\"tip\", axis=\"z\", displacement=6.698}"],
    );
    let r = run(&p).unwrap();
    let lambda = *r.load_factors.last().unwrap();
    let u = r.points[0].displacement.last().unwrap()[0];
    eprintln!("end shear under displacement control: λ = {lambda}, u_tip = {u} mm");
    assert!((lambda - 1.0).abs() < 1e-2, "λ = {lambda}");
    assert!((u + 3.286).abs() < 1e-2 * 3.286, "u = {u}");
}
