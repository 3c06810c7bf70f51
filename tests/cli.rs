//! Integration tests of the `magswim` binary: `run`, `validate`, overrides and bad presets.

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
    let resolved = magswim::preset::Preset::from_toml_str(&resolved).unwrap();
    assert_eq!(resolved.steps, 4);

    let png = std::fs::read(dir.join("tip.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        4,
        "exactly four files, no temp files"
    );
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

#[test]
fn readme_documents_every_preset_field_and_command() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let first = readme
        .find("cargo run --release")
        .expect("README gives `cargo run --release`");
    let test = readme
        .find("cargo test --release")
        .expect("README gives `cargo test --release`");
    assert!(first < 600 && test < 600, "the two commands come first");
    for field in magswim::preset::FIELDS {
        assert!(
            readme.contains(&format!("`{}`", field.key)),
            "README lacks `{}`",
            field.key
        );
    }
    for command in [
        "magswim run",
        "magswim validate",
        "--set",
        "--out",
        "--quick",
        "--json",
        "--markdown",
    ] {
        assert!(readme.contains(command), "README lacks {command}");
    }
    assert!(readme.contains("## Validation"));
}
