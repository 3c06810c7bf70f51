//! Integration tests of the `magswim` binary: `run`, `validate`, overrides and bad presets.

use magswim::output::vtk::{parse_vtu, Values};
use magswim::preset::{Preset, Scene};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_magswim");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn magswim(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(ROOT)
        .output()
        .expect("the magswim binary starts")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A fresh directory under target/ for one test.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn preset(name: &str) -> String {
    format!("{ROOT}/presets/{name}.toml")
}

/// Asserts that `out` failed with exit code 2 and an `error:` line containing `message`.
fn assert_input_error(out: &Output, message: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{err}");
    assert!(err.starts_with("error: "), "stderr:\n{err}");
    assert!(
        err.contains(message),
        "expected {message:?} in stderr:\n{err}"
    );
    assert!(!err.contains("panicked"), "stderr:\n{err}");
}

/// Needs the solver: `cantilever::run` must succeed.
#[test]
fn run_writes_preset_summary_trace_and_plot() {
    let dir = scratch_dir("run-four-steps");
    let out_dir = dir.to_str().unwrap();
    let out = magswim(&[
        "run",
        &preset("cantilever-end-shear"),
        "--set",
        "steps=4",
        "--out",
        out_dir,
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("output: {out_dir}")),
        "stdout:\n{stdout}"
    );

    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    assert_eq!(lines.next(), Some("load_factor,tip_ux,tip_uy,tip_uz"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r.len() == 4));
    assert!(
        (rows[3][0] - 1.0).abs() < 1e-12 && rows[3][3] > 0.0,
        "{rows:?}"
    );

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "preset",
        "wall_time_s",
        "steps",
        "newton_iterations",
        "elements",
        "nodes",
        "dofs",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    assert_eq!(summary["preset"], "cantilever-end-shear");
    assert_eq!(summary["steps"], 4);
    assert_eq!(summary["elements"], 256);
    assert_eq!(summary["final_tip"].as_array().map(Vec::len), Some(3));

    let resolved = std::fs::read_to_string(dir.join("preset.toml")).unwrap();
    let resolved = magswim::preset::CantileverPreset::from_toml_str(&resolved).unwrap();
    assert_eq!(resolved.steps, 4);

    let png = std::fs::read(dir.join("tip.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        4,
        "exactly four files, no temp files"
    );
}

/// Needs the BEM solver and the field evaluation. The paper's sphere on a coarse mesh (2
/// subdivisions: 320 triangles): the files, the summary's keys, Stokes' law within 5%, and
/// the surface file read back.
#[test]
fn run_resistance_writes_summary_surface_and_field() {
    let dir = scratch_dir("run-sphere-drag");
    let out_dir = dir.to_str().unwrap();
    let out = magswim(&[
        "run",
        &preset("sphere-drag"),
        "--set",
        "bodies.0.mesh.subdivisions=2",
        "--set",
        "field.points=41",
        "--out",
        out_dir,
    ]);
    let err = stderr(&out);
    assert!(out.status.success(), "stderr:\n{err}");
    for stage in ["building meshes", "assembling and solving", "field:"] {
        assert!(err.contains(stage), "no {stage:?} progress line in:\n{err}");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("sphere: force (") && stdout.contains(" N, torque ("),
        "stdout:\n{stdout}"
    );
    assert!(stdout.contains("Stokes' law"), "stdout:\n{stdout}");
    assert!(
        stdout.contains(&format!("output: {out_dir}")),
        "stdout:\n{stdout}"
    );

    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "field.csv",
            "field.png",
            "preset.toml",
            "summary.json",
            "surface.vtu"
        ],
        "exactly these files, no temp files"
    );

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "preset",
        "scene",
        "wall_time_s",
        "elements",
        "nodes",
        "unknowns",
        "timings",
        "bodies",
        "reference",
        "field",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    assert_eq!(summary["preset"], "sphere-drag");
    assert_eq!(summary["scene"], "resistance");
    assert_eq!(summary["elements"], 320);
    assert_eq!(summary["nodes"], 162);
    assert_eq!(summary["unknowns"], 3 * 162 + 1);
    for key in ["mesh_s", "assembly_s", "solve_s", "field_s"] {
        assert!(summary["timings"][key].is_f64(), "timings.{key}: {summary}");
    }
    // the 6 × 6 resistance matrix of the one moving sphere: its R_xx is the run's drag per
    // mm/s (the preset moves it at U = 0.5 mm/s along x), and it is reciprocal and definite
    let r = &summary["resistance_matrix"];
    assert_eq!(r["bodies"], serde_json::json!(["sphere"]), "{r}");
    let rows = r["matrix"].as_array().unwrap();
    assert!(rows.len() == 6 && rows.iter().all(|row| row.as_array().unwrap().len() == 6));
    let rxx = rows[0][0].as_f64().unwrap();
    let fx_run = summary["bodies"][0]["force"][0].as_f64().unwrap();
    assert!(
        (rxx + fx_run / 0.5).abs() < 1e-9 * rxx,
        "R_xx {rxx} vs F_x {fx_run}"
    );
    assert_eq!(r["positive_definite"], true);
    assert!(r["asymmetry"].as_f64().unwrap() < 1e-6, "{r}");
    assert!(
        stdout.contains("resistance matrix (6 × 6"),
        "stdout:
{stdout}"
    );
    let body = &summary["bodies"][0];
    for key in [
        "name",
        "force",
        "torque",
        "torque_point",
        "elements",
        "nodes",
        "closed",
    ] {
        assert!(body.get(key).is_some(), "bodies[0] lacks {key}: {body}");
    }
    assert_eq!(body["closed"], true);
    // Stokes' law: the drag on the sphere is −6πμaU, here −6π · 2 · 0.1 · 0.5 N along x.
    let stokes = 6.0 * std::f64::consts::PI * 2.0 * 0.1 * 0.5;
    let fx = body["force"][0].as_f64().unwrap();
    assert!(
        ((fx + stokes) / stokes).abs() < 0.05,
        "F_x = {fx} N, Stokes' law -{stokes} N"
    );
    let reference = &summary["reference"];
    assert!((reference["stokes_drag_n"][0].as_f64().unwrap() + stokes).abs() < 1e-12);
    assert!(
        reference["rel_error_fx"].as_f64().unwrap() < 0.05,
        "{reference}"
    );

    let vtu = parse_vtu(&std::fs::read_to_string(dir.join("surface.vtu")).unwrap()).unwrap();
    assert_eq!((vtu.points.len(), vtu.triangles.len()), (162, 320));
    let names: Vec<&str> = vtu.point_data.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["traction", "traction_magnitude", "velocity"]);
    let Values::Float64(velocity) = &vtu.point_data[2].values else {
        panic!("Float64 velocities");
    };
    assert!(
        velocity.chunks(3).all(|u| u == [0.5, 0.0, 0.0]),
        "prescribed U"
    );
    assert_eq!(vtu.cell_data[0].name, "body");
    for p in &vtu.points {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - 0.1).abs() < 1e-12, "a node off the sphere: {p:?}");
    }

    let csv = std::fs::read_to_string(dir.join("field.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x,y,z,ux,uy,uz"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 41 * 41);
    let centre = &rows[20 * 41 + 20];
    assert_eq!(&centre[..3], &[0.0, 0.0, 0.0]);
    assert!(centre[3].is_nan(), "inside the sphere: not evaluated");
    let corner = &rows[0];
    assert!(
        corner[3].is_finite() && corner[3] > 0.0 && corner[3] < 0.5,
        "{corner:?}"
    );

    let png = std::fs::read(dir.join("field.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    let resolved = std::fs::read_to_string(dir.join("preset.toml")).unwrap();
    let Preset::Resistance(resolved) = Preset::from_toml_str(&resolved).unwrap() else {
        panic!("a resistance preset");
    };
    assert_eq!(resolved.field.points, Some(41));
}

/// Reads a CSV file written by `magswim run`: its header and rows of numbers.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn assert_png(path: &Path) {
    let png = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(png.len() > 1000, "{}: {} bytes", path.display(), png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
}

/// `∫ t dA` over the frame's surface (N) and the largest nodal force `|M t|_k` (N), from the
/// points, triangles and `traction` array of a `.vtu` frame (linear tractions, the
/// consistent P1 mass matrix M^e_kl = A_e (1 + δ_kl) / 12).
/// |Σ_k f_k| and max_k |f_k| of the frame's `fluid_force` array (the nodal forces M t of
/// Eq. 33 on the surface the tractions act on).
fn frame_nodal_forces(path: &Path) -> (f64, f64) {
    let grid = parse_vtu(&std::fs::read_to_string(path).unwrap()).unwrap();
    let forces = grid
        .point_data
        .iter()
        .find(|a| a.name == "fluid_force")
        .expect("a fluid_force array");
    let Values::Float64(f) = &forces.values else {
        panic!("Float64 forces");
    };
    let norm = |v: &[f64]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let mut net = [0.0; 3];
    for c in f.chunks(3) {
        for i in 0..3 {
            net[i] += c[i];
        }
    }
    (norm(&net), f.chunks(3).map(norm).fold(0.0, f64::max))
}

/// Needs the coupled solver. Protocol A on a coarse graded mesh, cut at 1.6 s (phase I at
/// Δt = 0.15 s, then 0.1 s of oscillation at T/16): every file, the trace's columns, z rising while the arms fold down
/// in phase I, the summary's keys, valid PNGs, and a VTK frame whose tractions are
/// force-free (the swimmer has no external force: ∫ t dA ≈ 0 against the nodal forces).
#[test]
fn run_swimmer_writes_trace_summary_plots_and_frames() {
    let dir = scratch_dir("run-swimmer");
    let out_dir = dir.to_str().unwrap();
    let out = magswim(&[
        "run",
        &preset("paper-protocol-a"),
        "--set",
        "protocol.t_final=1.6",
        "--set",
        "time.ramp_dt=0.15",
        "--set",
        "time.skip_periods=0",
        "--set",
        "output.vtk_frames=4",
        "--set",
        "output.flow_points=31",
        // a coarse mesh of the default's family (graded, a 2 × 4 middle piece), 4 cells
        // across and 10 along, that each mesh companion can still halve
        "--set",
        "geometry.arm_divisions_width=4",
        "--set",
        "geometry.arm_divisions_length=10",
        "--out",
        out_dir,
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("mm/s") && stdout.contains("body lengths per period"),
        "{stdout}"
    );

    let (header, rows) = read_csv(&dir.join("trace.csv"));
    assert_eq!(
        header.join(","),
        "step,t_s,dt_s,x_mm,y_mm,z_mm,bx_N_per_mm_A,by_N_per_mm_A,bz_N_per_mm_A,\
         newton_iterations,residual,net_fluid_force_N,max_nodal_fluid_force_N"
    );
    assert!(rows.iter().all(|r| r.len() == 13));
    // 10 ramp steps of 0.15 s (the first ones cut by the step control) and 0.1 s at T/16
    assert!(rows.len() >= 53, "{} rows", rows.len());
    let steps: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert!(steps.iter().enumerate().all(|(i, &s)| s == (i + 1) as f64));
    assert!((rows.last().unwrap()[1] - 1.6).abs() < 1e-9);
    let phase_one: Vec<f64> = rows
        .iter()
        .filter(|r| r[1] <= 1.5 + 1e-9)
        .map(|r| r[5])
        .collect();
    assert!(phase_one.len() >= 10);
    assert!(phase_one[0] > 0.0, "z rises from the start: {phase_one:?}");
    // z rises while the arms fold and settles as they reach their folded shape; BDF2 at
    // Δt = 0.15 s may overshoot the settled z by its own (second-order) error, a few 1e-5 mm
    let settle = 1e-4 * phase_one.last().unwrap().abs();
    assert!(
        phase_one.windows(2).all(|w| w[1] > w[0] - settle),
        "{phase_one:?}"
    );

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "velocity_mm_per_s",
        "velocity_error_estimate_mm_per_s",
        "velocity_error",
        "body_lengths_per_period",
        "M_n",
        "F_n",
        "L_star",
        "steps",
        "newton_iterations",
        "step_cuts",
        "wall_time_s",
        "timings",
        "max_net_fluid_force_n",
        "max_net_fluid_force_ratio",
        "elements",
        "nodes",
        "dofs",
        "periodic_points",
        "flow_slice",
        "self_intersection",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    // Table 1's swimmer folds its arms down B = 2 mm apart: nothing passes through anything
    assert!(summary["self_intersection"].is_null(), "{summary}");
    assert!(
        !stdout.contains("warning: parts of the swimmer"),
        "{stdout}"
    );
    for key in [
        "h_assembly_s",
        "h_factor_s",
        "fluid_stiffness_s",
        "structure_assembly_s",
        "newton_solve_s",
        "self_intersection_check_s",
    ] {
        assert!(summary["timings"].get(key).is_some(), "timings lack {key}");
    }
    assert_eq!(summary["steps"], rows.len());
    // 4 × 10 cells per arm and a 2 × 4 middle piece, two triangles a cell
    assert_eq!(summary["elements"], 2 * (2 * 4 * 10 + 2 * 4));
    assert!(summary["velocity_mm_per_s"].is_f64(), "{summary}");
    // the error estimate: positive, and its terms add up to it
    let error = summary["velocity_error_estimate_mm_per_s"]
        .as_f64()
        .unwrap();
    let terms = &summary["velocity_error"];
    let sum = ["time_mm_per_s", "mesh_mm_per_s", "fit_mm_per_s"]
        .iter()
        .map(|k| terms[k].as_f64().unwrap())
        .sum::<f64>();
    assert!(
        error > 0.0 && (error - sum).abs() <= 1e-12 * error,
        "{terms}"
    );
    // the mesh term is the two directions' companions together, both present
    let mesh = ["mesh_along_mm_per_s", "mesh_across_mm_per_s"]
        .iter()
        .map(|k| terms[k].as_f64().unwrap())
        .sum::<f64>();
    assert!(
        (terms["mesh_mm_per_s"].as_f64().unwrap() - mesh).abs() <= 1e-12 * error,
        "{terms}"
    );
    assert!((summary["L_star"].as_f64().unwrap() - 0.1).abs() < 1e-12);

    let resolved = std::fs::read_to_string(dir.join("preset.toml")).unwrap();
    let resolved = magswim::preset::SwimmerPreset::from_toml_str(&resolved).unwrap();
    assert_eq!(resolved.time.ramp_dt, 0.15);
    assert!(resolved.output.flow_half_width.is_some());

    for png in ["z_trace.png", "snapshots.png", "flow_vz.png"] {
        assert_png(&dir.join(png));
    }
    let pvd = std::fs::read_to_string(dir.join("swimmer.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 4, "{pvd}");
    for k in 0..4 {
        let frame = dir.join(format!("frames/frame_{k:04}.vtu"));
        assert!(pvd.contains(&format!("frames/frame_{k:04}.vtu")), "{pvd}");
        // the free swimmer feels no net hydrodynamic force: Σ f_f = 0 up to round-off
        let (net, nodal) = frame_nodal_forces(&frame);
        assert!(nodal > 0.0, "{}: no fluid force", frame.display());
        assert!(
            net <= 1e-8 * nodal,
            "{}: net {net:e} N vs largest nodal {nodal:e} N",
            frame.display()
        );
        // (the tractions themselves act on the shape H was assembled on, x_n or, for BDF2,
        // 2x_n − x_{n−1}, not on the frame's x_{n+1}: integrated over x_{n+1} they are off by
        // the areas' difference, measured up to 8% of the nodal force at Δt = T/32)
    }
}

/// `--target-error` refines until the estimate meets the target, and says so in the summary:
/// a loose target (60%) is met at once by a coarse swimmer, a tight one (0.1%) is not within
/// two levels, and both are written with every level's V and estimate.
#[test]
fn run_to_a_target_error_reports_its_levels() {
    let coarse = [
        "--set",
        "protocol.t_final=1.6125",
        "--set",
        "time.ramp_dt=0.15",
        "--set",
        "time.steps_per_period=8",
        "--set",
        "time.skip_periods=1",
        "--set",
        "geometry.arm_divisions_width=4",
        "--set",
        "geometry.arm_divisions_length=6",
        "--set",
        "output.vtk_frames=0",
        "--set",
        "output.flow_slice=false",
    ];
    let a = preset("paper-protocol-a");
    let run = |target: &str, name: &str| {
        let dir = scratch_dir(name);
        let mut args = vec!["run", &a[..]];
        args.extend(coarse);
        args.extend(["--target-error", target, "--max-levels", "2", "--out"]);
        args.push(dir.to_str().unwrap());
        let out = magswim(&args);
        assert!(out.status.success(), "stderr:\n{}", stderr(&out));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        (summary["target_error"].clone(), stderr(&out))
    };
    let (loose, err) = run("0.6", "target-loose");
    assert_eq!(loose["met"], true, "{loose}");
    assert_eq!(loose["levels"].as_array().unwrap().len(), 1);
    assert!(err.contains("target met at level 1"), "{err}");
    let (tight, err) = run("0.001", "target-tight");
    assert_eq!(tight["met"], false, "{tight}");
    let levels = tight["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    // the first level's largest term was refined, and the second level's estimate is smaller
    assert!(levels[0]["refined_next"].is_string(), "{tight}");
    let relative = |l: &serde_json::Value| l["relative_error"].as_f64().unwrap();
    assert!(relative(&levels[1]) < relative(&levels[0]), "{tight}");
    assert!(
        err.contains("warning: target of 0.1% not met in 2 levels"),
        "{err}"
    );
}

#[test]
fn a_bad_target_error_is_named() {
    let a = preset("paper-protocol-a");
    for (args, message) in [
        (
            vec!["run", &a[..], "--target-error", "0"],
            "'--target-error' must be in (0, 1)",
        ),
        (
            vec!["run", &a[..], "--target-error", "1.5"],
            "'--target-error' must be in (0, 1)",
        ),
        (
            vec!["run", &a[..], "--target-error", "0.1", "--max-levels", "0"],
            "'--max-levels' must be ≥ 1",
        ),
        (
            vec!["run", &preset("sphere-drag")[..], "--target-error", "0.1"],
            "'--target-error' must be used with a swimmer preset, got a resistance preset",
        ),
    ] {
        assert_input_error(&magswim(&args), message);
    }
    // and it cannot be asked for without the estimate it refines on
    let out = magswim(&["run", &a, "--target-error", "0.1", "--no-error-estimate"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("cannot be used with"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_bad_resistance_override_names_the_indexed_key() {
    let sphere = preset("sphere-drag");
    let out = magswim(&["run", &sphere, "--set", "bodies.0.mesh.subdivisions=9"]);
    assert_input_error(&out, "'bodies.0.mesh.subdivisions' must be in 0..=7, got 9");
    let out = magswim(&["run", &sphere, "--set", "bodies.2.name=x"]);
    assert_input_error(
        &out,
        "'bodies' has 1 entries, so its index must be in 0..=1",
    );
    let out = magswim(&["run", &sphere, "--set", "steps=3"]);
    assert_input_error(&out, "unknown key 'steps'");
}

#[test]
fn an_unknown_override_key_is_named() {
    let out = magswim(&[
        "run",
        &preset("cantilever-end-moment"),
        "--set",
        "newton.tolerance=1e-8",
    ]);
    assert_input_error(&out, "unknown key 'newton.tolerance'");
}

#[test]
fn a_bad_override_value_names_the_key() {
    let out = magswim(&[
        "run",
        &preset("cantilever-end-moment"),
        "--set",
        "steps=abc",
    ]);
    assert_input_error(&out, "'steps': invalid type: string \"abc\"");
    let out = magswim(&[
        "run",
        &preset("cantilever-end-moment"),
        "--set",
        "geometry.thickness=-1",
    ]);
    assert_input_error(&out, "'geometry.thickness' must be > 0 mm, got -1.0");
    let out = magswim(&["run", &preset("cantilever-end-moment"), "--set", "steps"]);
    assert_input_error(&out, "override 'steps' is not of the form KEY=VALUE");
}

#[test]
fn a_missing_preset_file_is_named() {
    let out = magswim(&["run", "presets/no-such-preset.toml"]);
    assert_input_error(&out, "cannot read preset 'presets/no-such-preset.toml'");
}

/// Every file in tests/bad-presets/ carries a `# expect: MESSAGE` line; running it must fail
/// with exit code 2 and that message, naming the file.
#[test]
fn each_bad_preset_gives_its_message() {
    let dir = Path::new(ROOT).join("tests/bad-presets");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "bad presets found: {files:?}");
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let expect = text
            .lines()
            .find_map(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} has no '# expect: ' line", file.display()));
        let out = magswim(&[
            "run",
            file.to_str().unwrap(),
            "--out",
            "target/never-written",
        ]);
        let err = stderr(&out);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: stderr:\n{err}",
            file.display()
        );
        assert!(
            err.contains(expect),
            "{}: expected {expect:?} in:\n{err}",
            file.display()
        );
        assert!(
            err.contains(&file.display().to_string()),
            "{}: file not named:\n{err}",
            file.display()
        );
    }
    assert!(!Path::new(ROOT).join("target/never-written").exists());
}

/// `magswim` alone opens the explorer; without a terminal (as here) it says so and exits 2.
#[test]
fn the_explorer_needs_a_terminal_and_names_a_missing_preset() {
    let out = magswim(&[]);
    assert_eq!(out.status.code(), Some(2), "stderr:\n{}", stderr(&out));
    assert!(
        stderr(&out).contains("needs an interactive terminal"),
        "{}",
        stderr(&out)
    );
    let out = magswim(&["tui", "presets/no-such.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("presets/no-such.toml"),
        "{}",
        stderr(&out)
    );
    let out = magswim(&["tui", "presets/sphere-drag.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("resistance preset"),
        "{}",
        stderr(&out)
    );
}

/// A two-point sweep of the period on a coarse, short run (about 5 s of solving).
const SWEEP: &[&str] = &[
    "sweep",
    "presets/paper-protocol-a.toml",
    "--param",
    "protocol.period",
    "--values",
    "0.03,0.05",
    "--set",
    "protocol.t_p1=0.1",
    "--set",
    "protocol.t_final=0.25",
    // the paper's width, 10 cells along: a check that the sweep runs, at a third of the
    // default mesh's nodes
    "--set",
    "geometry.arm_divisions_length=10",
    "--set",
    "geometry.arm_divisions_width=3",
    "--set",
    "geometry.middle_divisions_width=1",
    "--set",
    "geometry.middle_divisions_length=2",
    "--set",
    "geometry.edge_grading=1",
    "--jobs",
    "1",
];

fn sweep_into(dir: &Path, extra: &[&str]) -> Output {
    let mut args = SWEEP.to_vec();
    args.extend(extra);
    args.extend(["--out", dir.to_str().unwrap()]);
    let out = magswim(&args);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    out
}

/// `sweep.csv` without its wall-time column (the one thing a rerun changes).
fn sweep_table(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_time_s").unwrap();
    text.lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(wall);
            cells.join(",")
        })
        .collect()
}

/// Needs the solver. A sweep writes one file per point and its table; a resumed sweep runs
/// only the missing point and gives the same table; two shards merged give it too.
#[test]
fn a_sweep_resumes_and_its_shards_merge_into_the_same_table() {
    let root = scratch_dir("sweep");
    let full = root.join("full");
    sweep_into(&full, &[]);
    let table = sweep_table(&full);
    assert_eq!(table.len(), 3, "{table:?}");
    assert!(
        table[0]
            .starts_with("index,protocol.period,velocity_mm_s,velocity_error_mm_s,l_star,m_n,f_n"),
        "{table:?}"
    );
    for row in &table[1..] {
        assert!(row.ends_with(",ok"), "{row}");
        // protocol A swims towards −z (paper Fig. 7)
        let v: f64 = row.split(',').nth(2).unwrap().parse().unwrap();
        assert!(v < 0.0, "{row}");
    }
    assert_png(&full.join("sweep.png"));

    // an interrupted sweep: its last point never written
    std::fs::remove_file(full.join("points/point-00001.json")).unwrap();
    std::fs::remove_file(full.join("sweep.csv")).unwrap();
    let out = sweep_into(&full, &[]);
    assert!(
        stderr(&out).contains("1 to run (1 already in"),
        "{}",
        stderr(&out)
    );
    assert_eq!(sweep_table(&full), table);

    // two shards, merged
    let (a, b) = (root.join("shard1"), root.join("shard2"));
    sweep_into(&a, &["--shard", "1/2"]);
    sweep_into(&b, &["--shard", "2/2"]);
    let merged = root.join("merged");
    let out = magswim(&[
        "sweep-merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    assert_eq!(sweep_table(&merged), table);

    // the same directory cannot take another sweep
    let mut other = SWEEP.to_vec();
    other[5] = "0.03,0.04";
    other.extend(["--out", full.to_str().unwrap()]);
    let out = magswim(&other);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("holds another sweep"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_sweep_arguments_name_the_argument() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--param", "protocol.period"],
            "'--param protocol.period' must be followed by --values or --range, got neither",
        ),
        (
            &["--param", "protocol.nope", "--values", "1"],
            "'--param' must be a swimmer preset field",
        ),
        (
            &["--param", "protocol.period", "--range", "0:1:3", "--log"],
            "must be > 0 at both ends with --log",
        ),
        (
            &["--param", "protocol.period", "--values", "0.03,x"],
            "comma-separated finite numbers, got '0.03,x'",
        ),
        (
            &[
                "--param",
                "protocol.period",
                "--values",
                "0.03",
                "--shard",
                "3/2",
            ],
            "'--shard' must be K/N with 1 ≤ K ≤ N, got '3/2'",
        ),
    ];
    for (extra, message) in cases {
        let mut args = vec!["sweep", "presets/paper-protocol-a.toml"];
        args.extend(*extra);
        let out = magswim(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
    }
}

/// A two-parameter search on a coarse, short run (the paper's mesh width, 10 cells along,
/// 16 steps per period, one skipped and two fitted periods at the accurate level): λ = 3.
fn optimize_into(dir: &Path, budget: &str) -> Output {
    let mut args = vec![
        "optimize",
        "presets/paper-protocol-a.toml",
        "--vary",
        "geometry.arm_magnetic_length=0.5:2",
        "--vary",
        "geometry.middle_length=1:3",
        "--population",
        "3",
        "--screen-periods",
        "1",
        "--seed",
        "5",
        "--budget",
        budget,
        "--jobs",
        "1",
    ];
    for set in [
        "protocol.t_p1=0.1",
        "protocol.t_final=0.2125",
        "time.skip_periods=1",
        "time.steps_per_period=16",
        "geometry.arm_divisions_length=10",
        "geometry.arm_divisions_width=3",
        "geometry.middle_divisions_width=1",
        "geometry.middle_divisions_length=2",
        "geometry.edge_grading=1",
    ] {
        args.extend(["--set", set]);
    }
    args.extend(["--out", dir.to_str().unwrap()]);
    let out = magswim(&args);
    assert!(out.status.success(), "{args:?}\nstderr:\n{}", stderr(&out));
    out
}

/// Copies the files of directory `from` (and its subdirectories) into `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

/// `history.csv`'s rows, each split into its cells, the wall-time column left out (the one
/// thing a rerun changes).
fn history_table(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_time_s").unwrap();
    text.lines()
        .map(|l| {
            let mut cells: Vec<String> = l.split(',').map(String::from).collect();
            cells.remove(wall);
            cells
        })
        .collect()
}

/// Whether two history tables describe the same search: every candidate's parameters, level,
/// generation, feasibility and verdict alike, and every measured number within 1e-12
/// relative (the same point solved in two processes can differ in its last bit).
fn assert_same_search(a: &[Vec<String>], b: &[Vec<String>]) {
    assert_eq!(a.len(), b.len());
    let params = 4..6;
    for (ra, rb) in a.iter().zip(b) {
        for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) if !params.contains(&k) => {
                    assert!(
                        (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                        "{ra:?}\n{rb:?}"
                    )
                }
                _ => assert_eq!(x, y, "column {k}: {ra:?}\n{rb:?}"),
            }
        }
    }
}

/// Needs the solver. A search writes its history, best design, summary and plot, and the
/// best design is a runnable preset; the search resumed from its directory with files
/// missing (a candidate of the second generation, the first generation's accurate re-run)
/// runs only those and gives the uninterrupted search's history.
#[test]
fn an_optimisation_resumes_into_the_same_search() {
    let root = scratch_dir("optimize");
    let whole = root.join("whole");
    optimize_into(&whole, "7");
    let table = history_table(&whole);
    assert_eq!(
        table[0][..9].join(","),
        "evaluation,level,generation,index,geometry.arm_magnetic_length,\
         geometry.middle_length,speed,speed_error,velocity_mm_s"
    );
    let screened = table.iter().filter(|r| r[1] == "screen").count();
    assert_eq!(
        screened, 7,
        "the budget counts screened evaluations: {table:?}"
    );
    let start = (&*table[2][1], &*table[2][3], &*table[2][11]);
    assert_eq!(start, ("accurate", "0", "start"), "{:?}", table[2]);
    for f in ["best.toml", "summary.json", "optimize.json"] {
        assert!(whole.join(f).exists(), "{f}");
    }
    assert_png(&whole.join("optimize.png"));
    let best = whole.join("best.toml");
    let out = magswim(&["run", best.to_str().unwrap(), "--dry-run"]);
    assert!(out.status.success(), "{}", stderr(&out));

    // files lost: a candidate of the second generation, the first generation's re-run
    let part = root.join("part");
    copy_dir(&whole, &part);
    std::fs::remove_file(part.join("screen/points/point-00005.json")).unwrap();
    let _ = std::fs::remove_file(part.join("accurate/points/point-00001.json"));
    std::fs::remove_file(part.join("history.csv")).unwrap();
    let out = optimize_into(&part, "7");
    let ran = stderr(&out).matches("  screen ").count();
    assert_eq!(ran, 1, "only the lost candidate: {}", stderr(&out));
    assert_same_search(&history_table(&part), &table);

    let out = magswim(&[
        "optimize",
        "presets/paper-protocol-a.toml",
        "--vary",
        "geometry.arm_width=1:3",
        "--out",
        part.to_str().unwrap(),
    ]);
    assert_input_error(&out, "holds another search");
}

#[test]
fn bad_optimize_arguments_name_the_argument() {
    let cases: &[(&[&str], &str)] = &[
        (&["--vary", "geometry.arm_width"], "'--vary' must be KEY=LO:HI"),
        (&["--vary", "geometry.nope=1:2"], "'--vary' must be KEY=LO:HI with a swimmer preset field"),
        (
            &["--vary", "geometry.arm_width=3:1"],
            "'--vary geometry.arm_width' must be a range LO:HI of finite numbers with LO < HI, got 3:1",
        ),
        (&["--vary", "geometry.arm_width=1:3", "--objective", "fast"], "'--objective' must be speed, speed-per-field"),
        (&["--vary", "geometry.arm_width=1:3", "--constraint", "geometry.arm_width<3"], "'--constraint' must be KEY<=X or KEY>=X"),
        (&["--vary", "geometry.arm_width=1:3", "--budget", "0"], "'--budget' must be in 1..=100000, got 0"),
        (&["--vary", "geometry.arm_width=1:3", "--sigma", "2"], "'--sigma' must be a fraction of each range in (0, 1], got 2"),
        (&["--vary", "geometry.arm_width=1:3", "--shard", "0/2"], "'--shard' must be K/N with 1 ≤ K ≤ N, got '0/2'"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["optimize", "presets/paper-protocol-a.toml"];
        args.extend(*extra);
        assert_input_error(&magswim(&args), message);
    }
    let out = magswim(&[
        "optimize",
        "presets/sphere-drag.toml",
        "--vary",
        "geometry.arm_width=1:3",
    ]);
    assert_input_error(&out, "`magswim optimize` runs swimmer presets");
}

#[test]
fn help_lists_the_commands() {
    let out = magswim(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("run") && text.contains("validate"), "{text}");
    let out = magswim(&["validate", "--json", "--markdown"]);
    assert_eq!(out.status.code(), Some(2), "clap usage error");
}

/// Needs the solver. The JSON list has the documented fields and the exit code agrees with them.
#[test]
fn validate_quick_json_lists_cases() {
    let out = magswim(&["validate", "--quick", "--json"]);
    let cases: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}); stderr:\n{}", stderr(&out)));
    let cases = cases.as_array().expect("a JSON list");
    assert!(cases.len() >= 5, "{cases:?}");
    let fields = [
        "case",
        "quantity",
        "value",
        "reference",
        "rel_error",
        "tolerance",
        "pass",
        "wall_time_s",
    ];
    for case in cases {
        for key in fields {
            assert!(case.get(key).is_some(), "{key} missing in {case}");
        }
    }
    let all_pass = cases.iter().all(|c| c["pass"] == true);
    assert_eq!(out.status.success(), all_pass, "stderr:\n{}", stderr(&out));
}

fn read_doc(path: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The Markdown files of the documentation: README.md and every docs/*.md, as paths from the
/// repository root.
fn doc_files() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".md"))
        .map(|name| format!("docs/{name}"))
        .collect();
    files.sort();
    files.insert(0, "README.md".to_string());
    files
}

/// The anchors GitHub gives the headings of a Markdown text (outside code fences): lower
/// case, letters, digits, `-` and `_` kept, spaces turned into `-`, the rest dropped; a
/// repeated heading gets `-1`, `-2`, ….
fn heading_anchors(text: &str) -> Vec<String> {
    let mut anchors: Vec<String> = Vec::new();
    let mut seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut in_fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        let title = line.trim_start_matches('#');
        if in_fence || title.len() == line.len() || !title.starts_with(' ') {
            continue;
        }
        let slug: String = title
            .trim()
            .to_lowercase()
            .chars()
            .filter_map(|c| match c {
                ' ' => Some('-'),
                c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                _ => None,
            })
            .collect();
        let earlier = seen.entry(slug.clone()).or_insert(0);
        anchors.push(match *earlier {
            0 => slug,
            n => format!("{slug}-{n}"),
        });
        *earlier += 1;
    }
    anchors
}

/// The targets of the Markdown links `[text](target)` of a text.
fn link_targets(text: &str) -> Vec<&str> {
    text.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &text[i + 2..];
            rest.find(')').map(|end| &rest[..end])
        })
        .collect()
}

/// The front door and the manual are kept in step with the code: the README starts with the
/// two commands, stays short and links every page of docs/; docs/presets.md names every
/// preset key of every scene and every shipped preset, docs/manual.md every command, flag
/// and output file, docs/validation.md the validation suite. Reads files only.
/// docs/presets.md's key tables are rendered from the schema
/// (`magswim::preset::reference_markdown`), each scene's between `<!-- schema:SCENE begin -->`
/// and `<!-- schema:SCENE end -->`. With `MAGSWIM_BLESS=1` the test writes the rendering into
/// the file instead of comparing.
#[test]
fn the_preset_reference_is_generated_from_the_schema() {
    let path = Path::new(ROOT).join("docs/presets.md");
    let text = read_doc("docs/presets.md");
    let mut rendered = text.clone();
    for scene in Scene::ALL {
        let begin = format!("<!-- schema:{} begin -->\n", scene.as_str());
        let end = format!("<!-- schema:{} end -->", scene.as_str());
        let a = rendered
            .find(&begin)
            .unwrap_or_else(|| panic!("no {begin:?}"))
            + begin.len();
        let b = a + rendered[a..]
            .find(&end)
            .unwrap_or_else(|| panic!("no {end:?}"));
        let table = magswim::preset::reference_markdown(scene);
        rendered.replace_range(a..b, &format!("\n{table}\n"));
    }
    if std::env::var_os("MAGSWIM_BLESS").is_some() {
        std::fs::write(&path, &rendered).unwrap();
        return;
    }
    assert!(
        text == rendered,
        "docs/presets.md's key tables differ from the schema; regenerate them with \
         `MAGSWIM_BLESS=1 cargo test --release --test cli preset_reference`"
    );
}

#[test]
fn readme_and_docs_document_every_preset_field_and_command() {
    let readme = read_doc("README.md");
    let first = readme
        .find("cargo run --release")
        .expect("README gives `cargo run --release`");
    let test = readme
        .find("cargo test --release")
        .expect("README gives `cargo test --release`");
    assert!(first < 600 && test < 600, "the two commands come first");
    let lines = readme.lines().count();
    assert!(
        lines <= 300,
        "README.md is the front door: {lines} lines, at most 300"
    );
    for page in doc_files().iter().skip(1) {
        assert!(
            readme.contains(&format!("]({page}")),
            "README does not link {page}"
        );
    }

    let presets = read_doc("docs/presets.md");
    for scene in Scene::ALL {
        for field in magswim::preset::fields(scene) {
            assert!(
                presets.contains(&format!("`{}`", field.key)),
                "docs/presets.md lacks `{}`",
                field.key
            );
        }
    }
    for entry in std::fs::read_dir(Path::new(ROOT).join("presets")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".toml") {
            assert!(
                presets.contains(&format!("presets/{name}")),
                "docs/presets.md lacks presets/{name}"
            );
        }
    }

    let manual = read_doc("docs/manual.md");
    for file in [
        "surface.vtu",
        "field.png",
        "field.csv",
        "`scene = \"resistance\"`",
        "`scene = \"swimmer\"`",
        "presets/paper-protocol-a.toml",
        "z_trace.png",
        "snapshots.png",
        "flow_vz.png",
        "swimmer.pvd",
        "sweep.csv",
        "convergence.csv",
        "study.csv",
        "history.csv",
        "best.toml",
        "optimize.png",
        "optimize.json",
    ] {
        assert!(manual.contains(file), "docs/manual.md lacks {file}");
    }
    for command in [
        "magswim run",
        "magswim validate",
        "--set",
        "--out",
        "--quick",
        "--json",
        "--markdown",
        "magswim sweep",
        "magswim sweep-merge",
        "--converge",
        "--target-error",
        "--max-levels",
        "--shard",
        "--jobs",
        "magswim convergence",
        "magswim study drag|near-wall|swimmer-dt|swimmer-mesh",
        "magswim study z-traces|step-out|field|magnetic-length|arm-spacing",
        "self_intersection_from_s",
        "magswim optimize",
        "--vary",
        "--objective",
        "--constraint",
        "--budget",
        "--seed",
        "--screen-periods",
    ] {
        assert!(manual.contains(command), "docs/manual.md lacks {command}");
    }

    let validation = read_doc("docs/validation.md");
    assert!(validation.starts_with("# Validation"));
    assert!(validation.contains("validate --markdown"));
}

/// Every relative link of README.md and docs/*.md points to a file that exists and, into a
/// Markdown file, to one of its headings. Reads files only.
#[test]
fn readme_and_docs_links_resolve() {
    let mut checked = 0;
    for page in doc_files() {
        let text = read_doc(&page);
        let dir = Path::new(&page).parent().unwrap();
        for target in link_targets(&text) {
            if target.starts_with("http://")
                || target.starts_with("https://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((path, anchor)) => (path, Some(anchor)),
                None => (target, None),
            };
            let file = if path.is_empty() {
                page.clone()
            } else {
                dir.join(path).to_string_lossy().into_owned()
            };
            assert!(
                Path::new(ROOT).join(&file).is_file(),
                "{page}: the link ({target}) points to {file}, which does not exist"
            );
            if let Some(anchor) = anchor {
                if file.ends_with(".md") {
                    let anchors = heading_anchors(&read_doc(&file));
                    assert!(
                        anchors.iter().any(|a| a == anchor),
                        "{page}: the link ({target}) names no heading of {file}: {anchors:?}"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked > 20, "only {checked} links found");
}

/// Needs the solver. Paper §3, Fig. 7: "reversing the external magnetic field leads to an
/// identical motion in the opposite direction", so z_B = −z_A to round-off at every step;
/// a swept study writes one row per point and resumes from its point files.
#[test]
fn the_paper_studies_run_quick_mirror_protocols_and_resume() {
    let dir = scratch_dir("study-z-traces");
    let out = magswim(&[
        "study",
        "z-traces",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    let (header, rows) = read_csv(&dir.join("z_traces.csv"));
    assert_eq!(header, ["t_s", "z_a_mm", "z_b_mm", "z_sum_mm"]);
    let scale = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    assert!(scale > 1e-3, "the swimmer moved: max |z_A| = {scale} mm");
    for r in &rows {
        assert!(
            r[3].abs() <= 1e-9 * scale,
            "z_A + z_B = {} at t = {}",
            r[3],
            r[0]
        );
    }
    assert_png(&dir.join("z_traces.png"));

    let dir = scratch_dir("study-arm-spacing");
    let args = [
        "study",
        "arm-spacing",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ];
    let out = magswim(&args);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    let table = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert_eq!(table.lines().count(), 5, "header and 4 points:\n{table}");
    assert!(table.lines().skip(1).all(|l| l.ends_with(",ok")), "{table}");
    assert_png(&dir.join("study.png"));
    std::fs::remove_file(dir.join("points/point-00002.json")).unwrap();
    let out = magswim(&args);
    assert!(
        stderr(&out).contains("1 to run (3 already in"),
        "{}",
        stderr(&out)
    );
    let again = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    let without_time = |t: &str| -> Vec<String> {
        // the wall time column differs between runs; everything else is equal
        t.lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').collect();
                let n = c.len();
                c.remove(n - 2);
                c.join(",")
            })
            .collect()
    };
    assert_eq!(without_time(&again), without_time(&table));
}

/// Needs the solver. A quick convergence study of the roll-up writes its four files; the
/// finer mesh is closer to the exact roll-up (Eqs. 46–47) than the coarser, by about the
/// factor 4 of an error ∝ (κ·Δx)² (the preset's comment on its mesh), and the table names
/// the exact solutions and the front.
#[test]
fn convergence_quick_writes_the_table_and_the_pareto_plot() {
    let dir = scratch_dir("convergence-quick");
    let out = magswim(&[
        "convergence",
        &preset("cantilever-end-moment"),
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    for file in [
        "convergence.csv",
        "convergence.json",
        "convergence.md",
        "pareto.png",
    ] {
        assert!(dir.join(file).is_file(), "{file} written");
    }
    let png = std::fs::read(dir.join("pareto.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let md = std::fs::read_to_string(dir.join("convergence.md")).unwrap();
    assert!(md.contains("vs Eqs. 46-47") && md.contains("★"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("convergence.json")).unwrap())
            .unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "2 mesh × 2 load-step levels");
    // the Eqs. 46–47 error of the coarse and fine mesh at the same load steps
    let beam = |k: usize| runs[k]["error_vs_exact"][1].as_f64().unwrap();
    let ratio = beam(0) / beam(2);
    assert!(
        (3.0..5.0).contains(&ratio),
        "error ratio {ratio} for Δx halved"
    );
    // the end state does not depend on the load steps (a conservative elastic problem)
    let tip = |k: usize| runs[k]["value"][0].as_f64().unwrap();
    assert!((tip(0) - tip(1)).abs() < 1e-8, "{} vs {}", tip(0), tip(1));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn convergence_names_a_missing_preset_and_bad_levels() {
    let out = magswim(&["convergence", "presets/no-such-preset.toml"]);
    assert_input_error(&out, "cannot read preset 'presets/no-such-preset.toml'");
    let drag = preset("sphere-drag");
    let out = magswim(&["convergence", &drag, "--mesh-levels", "0"]);
    assert_input_error(&out, "'--mesh-levels' must be an integer in 1..=6");
    let out = magswim(&["convergence", &drag, "--dt-levels", "2"]);
    assert_input_error(&out, "'--dt-levels' must be an integer in 1..=1");
    // levels 3 … 8 from subdivisions 5: the last is past 7, refused before any run
    let out = magswim(&[
        "convergence",
        &drag,
        "--mesh-levels",
        "6",
        "--set",
        "bodies.0.mesh.subdivisions=5",
    ]);
    assert_input_error(&out, "'bodies.0.mesh.subdivisions' must be in 0..=7, got 8");
    assert!(stderr(&out).contains("at mesh level 8"), "{}", stderr(&out));
}

/// Needs the solver. The cost model's quick study times the three smaller meshes whole and
/// as their mirror half: the half of the default mesh solves 174 of its 303 nodes (the 45 on
/// the plane x = 0 and half the others), 784 free DOFs against 1521 (each plane node loses
/// u_x and one rotation).
#[test]
fn the_cost_model_runs_quick_and_halves_the_mirrored_meshes() {
    let dir = scratch_dir("study-cost-model");
    let out = magswim(&[
        "study",
        "cost-model",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "stderr:\n{}", stderr(&out));
    let (header, rows) = read_csv(&dir.join("cost-model.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (nodes, solved, dofs, mirror) = (
        col("nodes"),
        col("solved_nodes"),
        col("dofs"),
        col("mirror_half"),
    );
    // the paper's mesh whole only (one cell across its middle piece), then two meshes each way
    assert_eq!(rows.len(), 5, "{rows:?}");
    let default: Vec<&Vec<f64>> = rows.iter().filter(|r| r[nodes] == 303.0).collect();
    assert_eq!(default.len(), 2);
    let (half, whole) = if default[0][mirror] == 1.0 {
        (default[0], default[1])
    } else {
        (default[1], default[0])
    };
    assert_eq!((half[solved], half[dofs]), (174.0, 784.0));
    assert_eq!((whole[solved], whole[dofs]), (303.0, 1521.0));
    for r in &rows {
        assert!(
            r[col("periodic_step_s")] > 0.0 && r[col("h_factor_s")] > 0.0,
            "{r:?}"
        );
    }
    assert_png(&dir.join("cost-model.png"));
}

/// `run --dry-run` builds the swimmer without solving: the default mesh's counts (the
/// generator's 6 × 20 cells per arm and 2 × 4 over the middle piece, merged at the
/// junctions; its mirror half solved) and Eq. 42's numbers for Table 1 (L* = 1/10).
#[test]
fn a_dry_run_plans_the_swimmer_without_solving() {
    let dir = Path::new(ROOT).join("target/dry-run-never-written");
    let _ = std::fs::remove_dir_all(&dir);
    let out = magswim(&["run", "presets/paper-protocol-a.toml", "--dry-run"]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(
        text.contains("mesh: 496 triangles, 303 nodes (174 solved, the mirror half)"),
        "{text}"
    );
    assert!(text.contains("L* = 0.1000"), "{text}");
    assert!(text.contains("nothing solved or written"), "{text}");
    let bad = magswim(&[
        "run",
        "presets/paper-protocol-a.toml",
        "--dry-run",
        "--set",
        "protocol.period=6.283185307179586e-308",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("'protocol.period' must be such that"),
        "{}",
        stderr(&bad)
    );
}
