//! End to end: a swimmer run whose arms really fold through each other is warned about, in
//! the run record, in `summary.json` and on the CLI's output, and is not stopped.
//!
//! The run: `presets/paper-protocol-a.toml` shortened (phase I to 0.1 s, phase II to 0.25 s,
//! 10 cells along each arm) with the field 10× Table 1, α_rot = 1 rad and the arm spacing
//! B = 0.1 mm (Table 1: 2). The arms fold down 0.1 mm apart at the hinges, and the strong,
//! wide swing bends one arm into the other near the top (about 6 s in release).

use magswim::mesh::Mesh;
use magswim::preset::Preset;
use magswim::scene::swimmer;
use nalgebra::Vector3;
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const BIN: &str = env!("CARGO_BIN_EXE_magswim");
const SPACING: f64 = 0.1;

fn overrides() -> Vec<String> {
    [
        "protocol.t_p1=0.1",
        "protocol.t_final=0.25",
        "protocol.field=2.65e-3",
        "protocol.alpha_rot=1.0",
        // the paper's width, 10 cells along: the fold is the same on any mesh
        "geometry.arm_divisions_length=10",
        "geometry.arm_divisions_width=3",
        "geometry.middle_divisions_width=1",
        "geometry.middle_divisions_length=2",
        "geometry.edge_grading=1",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("geometry.middle_length={SPACING}")])
    .collect()
}

/// The node rows of one arm (`side` = ±1) along its length, one per x grid line, each from
/// the root (|y| = B/2) to the tip, as flat-mesh node indices.
fn arm_rows(flat: &Mesh, side: f64) -> Vec<Vec<usize>> {
    let mut on_arm: Vec<usize> = (0..flat.nodes.len())
        .filter(|&n| side * flat.nodes[n].y >= SPACING / 2.0 - 1e-9)
        .collect();
    on_arm.sort_by(|&a, &b| {
        let (p, q) = (flat.nodes[a], flat.nodes[b]);
        p.x.total_cmp(&q.x)
            .then((side * p.y).total_cmp(&(side * q.y)))
    });
    on_arm
        .chunk_by(|&a, &b| (flat.nodes[a].x - flat.nodes[b].x).abs() < 1e-9)
        .map(<[usize]>::to_vec)
        .collect()
}

/// Whether segments p and q of the (y, z) plane cross at a point interior to both.
fn cross_2d(p: [[f64; 2]; 2], q: [[f64; 2]; 2]) -> bool {
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    orient(p[0], p[1], q[0]) * orient(p[0], p[1], q[1]) < 0.0
        && orient(q[0], q[1], p[0]) * orient(q[0], q[1], p[1]) < 0.0
}

/// Whether, seen along x, some row of the + arm crosses the row of the − arm at the same x
/// (the shell is nearly uniform across its width, so this is an independent witness of the
/// arms passing through each other, by a 2D test unrelated to the library's).
fn arms_cross_in_side_view(flat: &Mesh, x: &[Vector3<f64>]) -> bool {
    let yz = |n: usize| [x[n].y, x[n].z];
    let (plus, minus) = (arm_rows(flat, 1.0), arm_rows(flat, -1.0));
    plus.iter().zip(&minus).any(|(p, m)| {
        p.windows(2).any(|a| {
            m.windows(2)
                .any(|b| cross_2d([yz(a[0]), yz(a[1])], [yz(b[0]), yz(b[1])]))
        })
    })
}

#[test]
fn arms_folding_through_each_other_are_recorded_and_the_run_goes_on() {
    let path = Path::new(ROOT).join("presets/paper-protocol-a.toml");
    let spec = match Preset::load_with_overrides(&path, &overrides()) {
        Ok(Preset::Swimmer(p)) => p.to_swimmer_spec(),
        other => panic!("not a swimmer preset: {:?}", other.err()),
    };
    let flat = spec.shell_body().unwrap().mesh;
    // the shapes at each step end (t s, nodes mm)
    let mut shapes: Vec<(f64, Vec<Vector3<f64>>)> = Vec::new();
    let run = swimmer::run(
        &spec,
        &mut |r, m| shapes.push((r.time, m.x.clone())),
        &AtomicBool::new(false),
    )
    .expect("the run is not stopped by the intersection");
    let t_end = spec.protocol.duration();
    assert!((run.steps.last().unwrap().time - t_end).abs() < 1e-9);
    let si = run.self_intersection.as_ref().expect("a self-intersection");
    assert!(si.first_time_s > 0.0 && si.first_time_s <= si.last_time_s);
    assert!(si.last_time_s <= t_end + 1e-9 && si.steps >= 1);
    let mut parts = si.example_parts.clone();
    parts.sort();
    assert_eq!(
        parts,
        ["arm-minus", "arm-plus"],
        "the arms cross each other"
    );

    // independent witness: seen along x, the arms' node rows cross at the end, and did not
    // at the step before the first recorded time (the 3D test may see a crossing between
    // two rows earlier, never later)
    let (_, last) = shapes.last().unwrap();
    assert!(arms_cross_in_side_view(&flat, last));
    let first = shapes
        .iter()
        .position(|(t, _)| (t - si.first_time_s).abs() < 1e-12)
        .expect("the first time is a step end");
    assert!(first > 0);
    assert!(!arms_cross_in_side_view(&flat, &shapes[first - 1].1));
    assert!(!arms_cross_in_side_view(&flat, &flat.nodes));
}

#[test]
fn the_cli_warns_and_summary_json_carries_the_record() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("self-intersection-cli");
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec![
        "run".to_string(),
        format!("{ROOT}/presets/paper-protocol-a.toml"),
        "--out".to_string(),
        dir.display().to_string(),
    ];
    for o in overrides().into_iter().chain([
        "output.vtk_frames=0".to_string(),
        "output.flow_slice=false".to_string(),
        "output.snapshots=0".to_string(),
    ]) {
        args.extend(["--set".to_string(), o]);
    }
    let out = Command::new(BIN).args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let warning = stdout
        .lines()
        .find(|l| l.starts_with("warning: parts of the swimmer pass through each other from t = "))
        .unwrap_or_else(|| panic!("no warning in:\n{stdout}"));
    assert!(warning.contains("there is no contact model"));
    // stdout is a pipe here, so stderr has it too
    assert!(String::from_utf8_lossy(&out.stderr).contains(warning));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let si = &summary["self_intersection"];
    let first = si["first_time_s"].as_f64().unwrap();
    assert!(first > 0.0 && first <= si["last_time_s"].as_f64().unwrap());
    assert!(warning.contains(&format!("from t = {first:.4} s")));
    assert!(si["steps"].as_u64().unwrap() >= 1);
    assert_eq!(si["example_triangles"].as_array().unwrap().len(), 2);
    assert!(
        summary["timings"]["self_intersection_check_s"]
            .as_f64()
            .unwrap()
            >= 0.0
    );
}

/// A sweep records the pass-through per point: B = 0.1 mm crosses (at the time the single
/// run above records), B = 2 mm, Table 1's spacing, does not.
#[test]
fn a_sweep_point_that_passes_through_itself_is_flagged() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("self-intersection-sweep");
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec![
        "sweep".to_string(),
        format!("{ROOT}/presets/paper-protocol-a.toml"),
        "--param".into(),
        "geometry.middle_length".into(),
        "--values".into(),
        format!("{SPACING},2"),
        "--out".into(),
        dir.display().to_string(),
    ];
    for o in overrides()
        .into_iter()
        .filter(|o| !o.starts_with("geometry.middle_length"))
    {
        args.extend(["--set".to_string(), o]);
    }
    let out = Command::new(BIN).args(&args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("warning: point 0: parts of the swimmer pass through"),
        "{stdout}"
    );
    assert!(!stdout.contains("warning: point 1"), "{stdout}");
    let table = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    let col = rows[0]
        .iter()
        .position(|h| *h == "self_intersection_from_s")
        .expect("the column");
    let path = Path::new(ROOT).join("presets/paper-protocol-a.toml");
    let spec = match Preset::load_with_overrides(&path, &overrides()) {
        Ok(Preset::Swimmer(p)) => p.to_swimmer_spec(),
        other => panic!("not a swimmer preset: {:?}", other.err()),
    };
    let run = swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).unwrap();
    let first = run.self_intersection.unwrap().first_time_s;
    let swept: f64 = rows[1][col].parse().unwrap();
    assert!((swept - first).abs() < 1e-9, "{swept} against {first}");
    assert_eq!(rows[2][col], "", "B = 2 mm does not pass through itself");
}
