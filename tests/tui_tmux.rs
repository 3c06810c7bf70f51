//! The explorer end to end, as a new user drives it, through tmux (`send-keys` /
//! `capture-pane`): open it, change L_m and T, run, watch the trace grow, cancel, run a
//! shortened protocol to completion, export the z(t) PNG, save a preset, quit (asked, an edit
//! being unsaved); an absurd ω refused on the way. Skipped (with
//! a note on stderr) when tmux is not installed.
//!
//! It also measures, while a run is active, how long a key press takes to show on the
//! screen (the help overlay opening), as seen from outside through tmux.

use magswim::tui::form::fields;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    session: String,
}

impl Tmux {
    fn keys(&self, keys: &[&str]) {
        let status = Command::new("tmux")
            .args(["send-keys", "-t", &self.session])
            .args(keys)
            .status()
            .unwrap();
        assert!(status.success());
    }

    fn screen(&self) -> String {
        let out = Command::new("tmux")
            .args(["capture-pane", "-p", "-t", &self.session])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn alive(&self) -> bool {
        Command::new("tmux")
            .args(["has-session", "-t", &self.session])
            .output()
            .is_ok_and(|o| o.status.success())
    }

    /// Waits until the screen satisfies `ok`; the screen, or a panic showing the last one.
    fn wait_for(&self, what: &str, timeout: Duration, ok: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen();
            if ok(&s) {
                return s;
            }
            if start.elapsed() > timeout {
                panic!("timed out waiting for {what}; the screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Moves the selection from row `from` to row `to` of the panel.
    fn select(&self, from: usize, to: usize) {
        let key = if to > from { "Down" } else { "Up" };
        for _ in 0..from.abs_diff(to) {
            self.keys(&[key]);
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", &self.session])
            .output();
    }
}

fn row(key: &str) -> usize {
    fields().iter().position(|f| f.field.key == key).unwrap()
}

/// The step count in the status line (`▶ step 123/1340 …`).
fn step_count(screen: &str) -> Option<usize> {
    let at = screen.find("▶ step ")? + "▶ step ".len();
    screen[at..].split('/').next()?.trim().parse().ok()
}

fn workspace() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magswim-tmux-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("presets")).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(
        root.join("presets/paper-protocol-a.toml"),
        dir.join("presets/paper-protocol-a.toml"),
    )
    .unwrap();
    dir
}

#[test]
fn the_explorer_end_to_end_through_tmux() {
    if Command::new("tmux").arg("-V").output().is_err() {
        eprintln!("tmux is not installed: the end-to-end explorer test is skipped");
        return;
    }
    let dir = workspace();
    let stats = dir.join("stats.txt");
    let session = format!("magswim-e2e-{}", std::process::id());
    let command = format!(
        "MAGSWIM_TUI_STATS={} {}",
        stats.display(),
        env!("CARGO_BIN_EXE_magswim")
    );
    let status = Command::new("tmux")
        .args([
            "new-session",
            "-d",
            "-s",
            &session,
            "-x",
            "100",
            "-y",
            "30",
            "-c",
        ])
        .arg(&dir)
        .arg(&command)
        .status()
        .unwrap();
    assert!(status.success());
    let t = Tmux { session };
    let long = Duration::from_secs(120);
    t.wait_for("the explorer", Duration::from_secs(20), |s| {
        s.contains("magswim explorer") && s.contains("paper-protocol-a")
    });

    // L_m = 2 mm: L* = 2/11
    t.select(0, row("geometry.arm_magnetic_length"));
    t.keys(&["2", "Enter"]);
    t.wait_for("L* = 2/11", long, |s| s.contains("L*  = 0.1818"));
    // ω = 1e308 rad/s is refused on its row, naming the step budget (it used to crash the
    // explorer at the first step, issue 18); u reverts it
    t.select(row("geometry.arm_magnetic_length"), row("protocol.omega"));
    t.keys(&["1", "e", "3", "0", "8", "Enter"]);
    t.wait_for("ω = 1e308 refused", long, |s| {
        s.contains("'protocol.period' must be such that the oscillations")
    });
    t.keys(&["u"]);
    t.wait_for("ω reverted", long, |s| {
        s.contains("167.552") && !s.contains("must be such that")
    });
    // T = 0.05 s: ω = 2π/T
    t.select(row("protocol.omega"), row("protocol.period"));
    t.keys(&["0", ".", "0", "5", "Enter"]);
    t.wait_for("ω = 2π/0.05", long, |s| s.contains("125.664"));

    // run; the trace grows
    t.keys(&["r"]);
    let first = t.wait_for("steps", long, |s| step_count(s).is_some_and(|n| n >= 3));
    let n1 = step_count(&first).unwrap();
    let later = t.wait_for("more steps", long, |s| {
        step_count(s).is_some_and(|n| n > n1 + 5)
    });
    assert!(
        later
            .chars()
            .any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)),
        "the chart draws the trace"
    );

    // a key press while the run is active, seen from outside: the help overlay
    let pressed = Instant::now();
    t.keys(&["?"]);
    t.wait_for("the help overlay", long, |s| {
        s.contains("Keys (? next page")
    });
    let seen_ms = pressed.elapsed().as_secs_f64() * 1e3;
    eprintln!("key press to screen through tmux, during a run: {seen_ms:.1} ms");
    t.keys(&["Escape"]);
    t.wait_for("the help overlay closed", long, |s| {
        !s.contains("Keys (? next")
    });

    // cancel
    t.keys(&["Escape"]);
    t.wait_for("the cancel", long, |s| s.contains("■ cancelled at t ="));

    // a short protocol to completion: t_p1 = 0.25 s, t_final = t_p1 + 4 T = 0.45 s
    t.select(row("protocol.period"), row("protocol.t_p1"));
    t.keys(&[
        "0", ".", "2", "5", "Enter", "Down", "0", ".", "4", "5", "Enter",
    ]);
    // the cancelled run was not exported: a new run asks first
    t.keys(&["r"]);
    t.wait_for("the question", long, |s| s.contains("was not exported"));
    t.keys(&["y"]);
    let done = t.wait_for("the run to finish", Duration::from_secs(300), |s| {
        s.contains("✓ done")
    });
    assert!(
        done.contains("V="),
        "a velocity after four periods:\n{done}"
    );

    // export the z(t) PNG and CSV
    t.keys(&["e"]);
    let exported = t.wait_for("the export", long, |s| s.contains("exported:"));
    let png = std::fs::read_dir(dir.join("output/paper-protocol-a"))
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path().join("z_trace.png"))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no z_trace.png; the screen:\n{exported}"));
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "{}", png.display());

    // save as a preset: the name prompt offers a new name for the edited design
    t.keys(&["s"]);
    t.wait_for("the save prompt", long, |s| {
        s.contains("Save the design") && s.contains("paper-protocol-a-2")
    });
    for _ in 0.."paper-protocol-a-2".len() {
        t.keys(&["BSpace"]);
    }
    t.keys(&["e", "2", "e", "-", "d", "e", "s", "i", "g", "n", "Enter"]);
    t.wait_for("the save", long, |s| {
        s.contains("saved presets/e2e-design.toml")
    });
    let saved = std::fs::read_to_string(dir.join("presets/e2e-design.toml")).unwrap();
    let saved: toml::Table = saved.parse().unwrap();
    assert_eq!(
        saved["geometry"]["arm_magnetic_length"].as_float(),
        Some(2.0)
    );
    assert_eq!(saved["protocol"]["period"].as_float(), Some(0.05));

    // quitting with an unsaved edit asks; yes quits
    t.select(row("protocol.t_final"), row("geometry.arm_magnetic_length"));
    t.keys(&["3", "Enter"]);
    t.keys(&["q"]);
    t.wait_for("the quit question", long, |s| {
        s.contains("Quit and lose the unsaved edits")
    });
    t.keys(&["y"]);
    let start = Instant::now();
    while t.alive() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!t.alive(), "the explorer quit");
    let line = std::fs::read_to_string(&stats).unwrap_or_default();
    eprintln!("explorer loop: {line}");
    assert!(
        line.contains("latency"),
        "the explorer wrote its loop statistics"
    );
}
