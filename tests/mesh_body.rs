//! Shell bodies from Gmsh meshes (`scene::mesh_body`): the paper swimmer read from a file is
//! the generator's swimmer and swims the same; a clamped strip read from a file bends like
//! the magnetoelastic elastica; bad scenes fail naming the key. Run with
//! `cargo test --release`.
//!
//! The fixtures `tests/meshes/paper-swimmer.msh` and `tests/meshes/magnetic-strip.msh` are
//! written by `Mesh::write_gmsh_str` from the generators; `fixtures_are_current` checks that,
//! and rewrites them when run with `MAGSWIM_BLESS=1`.

use magswim::mesh::{Diagonal, Mesh, SwimmerGeometry};
use magswim::reference;
use magswim::scene::magnetic_strip::{self, MagneticStripSpec, TIP_ANGLE_TOLERANCE};
use magswim::scene::mesh_body::{MagnetSpec, MeshBodyError, MeshBodySpec};
use magswim::scene::swimmer::{self, BodySource, ProtocolKind, ShellBody, SwimmerSpec};
use magswim::shell::loads::{clamp_dofs, LoadCase};
use magswim::shell::{Material, ShellModel};
use magswim::solver::{solve_static, NewtonOptions};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn meshes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/meshes")
}

/// The paper swimmer's mesh (Table 1 geometry) with all its sets.
fn paper_swimmer_mesh() -> Mesh {
    paper_geometry().build().unwrap().mesh
}

/// The paper's §3 mesh, which the fixtures hold: Table 1 with 3 × 20 uniform cells per arm
/// split by the checkerboard pattern (the generator's default mesh is finer and graded, and
/// its mirror pattern adds a centre node to each cell on x = 0; the Gmsh-saved copies of the
/// fixture were made before either).
fn paper_geometry() -> SwimmerGeometry {
    SwimmerGeometry {
        mesh_pattern: magswim::mesh::MeshPattern::Checker,
        ..SwimmerGeometry::paper_mesh()
    }
}

/// The magnetized-strip study's mesh (10 × 1 mm, 80 × 1 cells) with a physical surface
/// `magnet-tip` on its last tenth (the study's selection rule) and `strip` on all of it; the
/// rectangle's edge sets `left`, `right`, `bottom`, `top` become physical lines.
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

#[test]
fn fixtures_are_current() {
    for (name, mesh) in [
        ("paper-swimmer.msh", paper_swimmer_mesh()),
        ("magnetic-strip.msh", magnetic_strip_mesh()),
    ] {
        let path = meshes_dir().join(name);
        let text = mesh.write_gmsh_str();
        if std::env::var_os("MAGSWIM_BLESS").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let stored = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            stored == text,
            "{} differs from the generator's mesh; rewrite it with \
             MAGSWIM_BLESS=1 cargo test --release --test mesh_body fixtures_are_current",
            path.display()
        );
    }
}

/// The Gmsh scene of the paper swimmer: the fixture, its magnetic tips (m0 outward along the
/// arms, given unnormalised), both hinges, the middle piece's centre tracked.
fn paper_swimmer_spec() -> MeshBodySpec {
    MeshBodySpec {
        file: "paper-swimmer.msh".into(),
        thickness: 0.1,
        magnetic: vec![
            MagnetSpec {
                group: "magnetic-plus".into(),
                m0: [0.0, 3.0, 0.0],
            },
            MagnetSpec {
                group: "magnetic-minus".into(),
                m0: [0.0, -0.5, 0.0],
            },
        ],
        hinges: vec!["hinge-minus".into(), "hinge-plus".into()],
        clamped: Vec::new(),
        tracked_point: [1e-3, -2e-3, 0.0],
        body_length: Some(22.0),
    }
}

/// Hinge end points as an unordered pair, for comparing lines regardless of direction.
fn ends(a: Vector3<f64>, b: Vector3<f64>) -> [[f64; 3]; 2] {
    let mut e = [[a.x, a.y, a.z], [b.x, b.y, b.z]];
    e.sort_by(|p, q| p.partial_cmp(q).unwrap());
    e
}

#[test]
fn paper_swimmer_from_gmsh_is_the_generators_swimmer() {
    let body = paper_swimmer_spec().build(&meshes_dir()).unwrap();
    let reference = ShellBody::from_geometry(&paper_geometry()).unwrap();
    assert_eq!(body.mesh.nodes, reference.mesh.nodes);
    assert_eq!(body.mesh.triangles, reference.mesh.triangles);
    assert_eq!(body.magnetic, reference.magnetic);
    assert_eq!(body.hinges.len(), reference.hinges.len());
    for h in &reference.hinges {
        let mine = body.hinges.iter().find(|m| m.name == h.name).unwrap();
        assert_eq!(ends(mine.a, mine.b), ends(h.a, h.b), "{}", h.name);
    }
    assert_eq!(body.tracked_node, reference.tracked_node);
    assert!(body.clamped_nodes.is_empty());
    assert_eq!(body.thickness, reference.thickness);
    assert_eq!(body.body_length, reference.body_length);
    // without body_length, the bounding-box diagonal of the flat 2 × 22 mm swimmer
    let spec = MeshBodySpec {
        body_length: None,
        ..paper_swimmer_spec()
    };
    let diagonal = spec.build(&meshes_dir()).unwrap().body_length;
    assert!((diagonal - (22.0f64.powi(2) + 4.0).sqrt()).abs() < 1e-12);
}

/// The fixture as Gmsh 4.15 itself saves it again (`paper-swimmer-gmsh41.msh`,
/// `paper-swimmer-gmsh22.msh`: opened in Gmsh and written in MSH 4.1 and 2.2): Gmsh groups
/// the triangles by entity, and in 2.2 repeats each triangle once per physical group, so the
/// body is the generator's up to the order of its triangles.
#[test]
fn paper_swimmer_saved_by_gmsh_is_the_generators_swimmer() {
    let reference = ShellBody::from_geometry(&paper_geometry()).unwrap();
    let corners = |b: &ShellBody, elements: &[usize]| {
        let mut t: Vec<[usize; 3]> = elements.iter().map(|&e| b.mesh.triangles[e]).collect();
        t.sort_unstable();
        t
    };
    let all = |b: &ShellBody| corners(b, &(0..b.mesh.triangles.len()).collect::<Vec<_>>());
    for file in ["paper-swimmer-gmsh41.msh", "paper-swimmer-gmsh22.msh"] {
        let spec = MeshBodySpec {
            file: file.into(),
            ..paper_swimmer_spec()
        };
        let body = spec.build(&meshes_dir()).unwrap();
        assert_eq!(body.mesh.nodes, reference.mesh.nodes, "{file}");
        assert_eq!(
            all(&body),
            all(&reference),
            "{file}: same triangles, same orientation"
        );
        for (mine, theirs) in body.magnetic.iter().zip(&reference.magnetic) {
            assert_eq!(mine.m0, theirs.m0);
            assert_eq!(
                corners(&body, &mine.elements),
                corners(&reference, &theirs.elements)
            );
        }
        for h in &reference.hinges {
            let mine = body.hinges.iter().find(|m| m.name == h.name).unwrap();
            assert_eq!(ends(mine.a, mine.b), ends(h.a, h.b), "{file}: {}", h.name);
        }
        assert_eq!(body.tracked_node, reference.tracked_node, "{file}");
    }
}

/// Same mesh, same solver: the swimmer read from Gmsh traces the generator's z(t) to
/// round-off over phase I (Δt = 0.3 s to t = 0.9 s), and rises while its arms fold down
/// under the −z field of protocol A.
#[test]
fn paper_swimmer_from_gmsh_swims_like_the_generators() {
    let run = |body: Option<ShellBody>| {
        let mut spec = SwimmerSpec::paper(ProtocolKind::A, 0.3, 16);
        spec.body = BodySource::Generator(paper_geometry());
        spec.truncate(0.9);
        if let Some(body) = body {
            spec.body = BodySource::Body(Box::new(body));
        }
        swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap()
    };
    let start = Instant::now();
    let gmsh = run(Some(paper_swimmer_spec().build(&meshes_dir()).unwrap()));
    let generator = run(None);
    let elapsed = start.elapsed().as_secs_f64();
    // the step control may cut Δt; it must cut both runs alike
    assert_eq!(gmsh.steps.len(), generator.steps.len());
    let size = 22.0;
    let mut z_before = 0.0;
    for (g, r) in gmsh.steps.iter().zip(&generator.steps) {
        let (zg, zr) = (g.tracked[2], r.tracked[2]);
        assert!(
            (zg - zr).abs() <= 1e-12 * size,
            "t = {}: z {zg} (Gmsh) vs {zr} (generator)",
            g.time
        );
        assert!(zg > z_before, "t = {}: z {zg} after {z_before}", g.time);
        z_before = zg;
    }
    // both runs together, release build on a shared 2-core machine
    assert!(elapsed < 30.0, "two runs took {elapsed:.1} s");
}

/// The clamped, magnetized strip as a Gmsh scene: clamped on the physical line `left`,
/// magnetized along +x on `magnet-tip`, solved statically (no fluid) under a +z field. Its
/// tip angle matches the magnetoelastic elastica and the generator-built strip.
#[test]
fn clamped_strip_from_gmsh_bends_like_the_elastica() {
    let strip = MagneticStripSpec::paper_like(20.0, 0.1, std::f64::consts::FRAC_PI_2);
    let spec = MeshBodySpec {
        file: "magnetic-strip.msh".into(),
        thickness: strip.thickness,
        magnetic: vec![MagnetSpec {
            group: "magnet-tip".into(),
            m0: [1.0, 0.0, 0.0],
        }],
        hinges: Vec::new(),
        clamped: vec!["left".into()],
        tracked_point: [10.0, 0.5, 0.0],
        body_length: None,
    };
    let body = spec.build(&meshes_dir()).unwrap();
    assert_eq!(body.clamped_nodes.len(), 2);
    let tip = body.mesh.node_set("right").unwrap().to_vec();
    let mut model = ShellModel::new(
        body.mesh.clone(),
        Material::new(strip.youngs_modulus, 0.0),
        body.thickness,
        &body.hinges,
    )
    .unwrap();
    model
        .set_fixed(&clamp_dofs(&model, &body.clamped_nodes))
        .unwrap();
    for region in &body.magnetic {
        magswim::magnet::couple::magnetize(
            &mut model,
            &region.elements,
            region.m0,
            strip.remanence,
        )
        .unwrap();
    }
    let loads = LoadCase {
        field: Vector3::z() * strip.field_strength(),
        ..LoadCase::default()
    };
    solve_static(
        &mut model,
        &loads,
        strip.steps,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    for &n in &body.clamped_nodes {
        assert_eq!(model.displacement(n), Vector3::zeros(), "clamped node {n}");
    }
    // tangent angle from the tip directors n = (−sin φ, 0, cos φ), as the study does
    let n: Vector3<f64> = tip
        .iter()
        .flat_map(|&k| model.node_slots[k].iter().map(|&s| model.slots[s].triad.vn))
        .sum();
    let angle = (-n.x).atan2(n.z);
    let elastica = reference::magnetic_strip_tip_angle(strip.lambda, strip.field_angle, 0.1);
    assert!(
        (angle - elastica).abs() <= TIP_ANGLE_TOLERANCE * elastica,
        "tip angle {angle} vs elastica {elastica}"
    );
    let study = magnetic_strip::run(&strip).unwrap();
    assert!(
        (angle - study.tip_angle).abs() <= 1e-10 * elastica,
        "tip angle {angle} vs generator-built strip {}",
        study.tip_angle
    );
    // the tracked point is the tip corner at (10, 1) or (10, 0): nearest to (10, 0.5) first
    assert_eq!(body.mesh.nodes[body.tracked_node].x, 10.0);
}

/// A scratch mesh file for the error cases.
fn scratch(name: &str, mesh: &Mesh) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    mesh.write_gmsh(&path).unwrap();
    path
}

fn message(spec: &MeshBodySpec) -> (MeshBodyError, String) {
    let e = spec.build(&meshes_dir()).unwrap_err();
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn bad_scenes_name_the_key() {
    // unknown groups list what the mesh has, of the right dimension
    let mut spec = paper_swimmer_spec();
    spec.magnetic[1].group = "magnetic-middle".into();
    let (_, msg) = message(&spec);
    assert!(msg.starts_with("'body.magnetic.1.group'"), "{msg}");
    assert!(msg.contains("'magnetic-middle'") && msg.contains("\"magnetic-plus\""));
    assert!(!msg.contains("\"hinge-plus\""), "surfaces only: {msg}");
    let mut spec = paper_swimmer_spec();
    spec.hinges[1] = "hinge-left".into();
    let (_, msg) = message(&spec);
    assert!(msg.starts_with("'body.hinges.1'"), "{msg}");
    assert!(
        msg.contains("physical line") && msg.contains("\"hinge-plus\""),
        "{msg}"
    );
    let mut spec = paper_swimmer_spec();
    spec.clamped = vec!["magnetic-plus".into()];
    let (_, msg) = message(&spec);
    assert!(msg.starts_with("'body.clamped.0'"), "{msg}");

    // m0 along the normal of the flat swimmer
    let mut spec = paper_swimmer_spec();
    spec.magnetic[0].m0 = [0.0, 0.0, 1.0];
    let (e, msg) = message(&spec);
    assert!(msg.starts_with("'body.magnetic.0.m0'"), "{msg}");
    assert!(
        msg.contains("'magnetic-plus'") && msg.contains("90.0000°"),
        "{msg}"
    );
    assert!(
        matches!(e, MeshBodyError::M0OutOfPlane { angle_deg, .. } if (angle_deg - 90.0).abs() < 1e-9)
    );
    // slightly tilted: 1e-3 rad out of plane
    spec.magnetic[0].m0 = [0.0, 1.0, 1e-3];
    let (_, msg) = message(&spec);
    assert!(msg.contains("0.0573°"), "{msg}");

    // missing file, resolved against the base directory
    let mut spec = paper_swimmer_spec();
    spec.file = "no-such-swimmer.msh".into();
    let (_, msg) = message(&spec);
    assert!(msg.starts_with("'body.file'"), "{msg}");
    assert!(msg.contains("tests/meshes/no-such-swimmer.msh"), "{msg}");
    assert!(msg.contains("Gmsh MSH 4.1 or 2.2"), "{msg}");

    // a bent hinge: along the bottom of a 2 × 1 rectangle, then up its right side
    let mut m = Mesh::rectangle(0.0, 0.0, 2.0, 1.0, 2, 1, Diagonal::Right);
    let right_top = m.node_set("right").unwrap()[1];
    let mut bent = m.node_set("bottom").unwrap().to_vec();
    bent.push(right_top);
    m.add_polyline_set("bent", bent);
    // a hinge on the bottom line that skips its middle node
    m.edge_sets.insert("gappy".into(), vec![[0, 2]]);
    let path = scratch("mesh-body-bad-hinges.msh", &m);
    let spec = MeshBodySpec {
        file: path,
        thickness: 0.1,
        magnetic: Vec::new(),
        hinges: vec!["bottom".into(), "bent".into()],
        clamped: Vec::new(),
        tracked_point: [0.0; 3],
        body_length: None,
    };
    let (e, msg) = message(&spec);
    assert!(msg.starts_with("'body.hinges.1'"), "{msg}");
    assert!(
        msg.contains("'bent'") && msg.contains("not straight"),
        "{msg}"
    );
    match e {
        // the farthest pair is (0, 0)–(2, 1); the corner (2, 0) lies 2/√5 mm off it
        MeshBodyError::CurvedHinge { distance, .. } => {
            assert!((distance - 2.0 / 5f64.sqrt()).abs() < 1e-12, "{distance}")
        }
        other => panic!("{other}"),
    }
    let spec = MeshBodySpec {
        hinges: vec!["gappy".into()],
        ..spec
    };
    let (_, msg) = message(&spec);
    assert!(
        msg.starts_with("'body.hinges.0'") && msg.contains("leaves out node 1"),
        "{msg}"
    );
    // the straight bottom line alone is a good hinge
    let spec = MeshBodySpec {
        hinges: vec!["bottom".into()],
        ..spec
    };
    let body = spec.build(&meshes_dir()).unwrap();
    assert_eq!(
        ends(body.hinges[0].a, body.hinges[0].b),
        [[0.0; 3], [2.0, 0.0, 0.0]]
    );
}
