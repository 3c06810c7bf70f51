//! The explorer without a terminal: its update logic (edit, validate, run, cancel, load and
//! save presets) driven by key events and worker messages, and whole screens drawn on
//! ratatui's `TestBackend` and compared with the committed snapshots in
//! `tests/snapshots/` (`INSTA_UPDATE=always cargo test --release --test tui` accepts new ones
//! after a deliberate change of the screen).

use magswim::campaign::runner::PointRecord;
use magswim::campaign::sweep::omega;
use magswim::mesh::SwimmerGeometry;
use magswim::preset::swimmer::SwimmerPreset;
use magswim::preset::Preset;
use magswim::scene::self_intersection::SelfIntersection;
use magswim::scene::swimmer::{ShellBody, SwimVelocity};
use magswim::solver::coupled::TimeStepReport;
use magswim::table1::TABLE1;
use magswim::tui::app::{App, ChartKind, Effect, Mode, Question, RunState, Start, SweepState};
use magswim::tui::form::Form;
use magswim::tui::worker::{self, edges, Job, JobKind, RunTotals, WorkerMsg};
use magswim::tui::{apply, view, Event};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{Event as TermEvent, KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

const PAPER_A: &str = include_str!("../presets/paper-protocol-a.toml");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magswim-tui-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn app_in(presets: &Path) -> App {
    let preset = SwimmerPreset::from_toml_str(PAPER_A).unwrap();
    App::new(
        Form::new(preset, None),
        presets.to_path_buf(),
        scratch("output"),
    )
}

/// The app after typing `text` into the row of `key` (replacing it) and Enter.
fn edited(key: &str, text: &str) -> App {
    let mut a = app();
    select(&mut a, key);
    typ(&mut a, text);
    press(&mut a, KeyCode::Enter);
    a
}

fn app() -> App {
    app_in(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("presets")
            .as_path(),
    )
}

fn press(app: &mut App, code: KeyCode) {
    apply(
        app,
        Event::Terminal(TermEvent::Key(KeyEvent::new(code, KeyModifiers::NONE))),
    );
}

fn typ(app: &mut App, text: &str) {
    for c in text.chars() {
        press(app, KeyCode::Char(c));
    }
}

fn select(app: &mut App, key: &str) {
    let i = app.form.index_of(key).unwrap();
    while app.selected > i {
        press(app, KeyCode::Up);
    }
    while app.selected < i {
        press(app, KeyCode::Down);
    }
}

/// The jobs the app asked the worker for since the last call.
fn submitted(app: &mut App) -> Vec<Job> {
    app.effects
        .drain(..)
        .filter_map(|e| match e {
            Effect::Submit(job) => Some(job),
            Effect::ExportTrace(_) | Effect::ExportSweep { .. } => None,
        })
        .collect()
}

fn worker(app: &mut App, msg: WorkerMsg) {
    apply(app, Event::Worker(msg));
}

#[test]
fn typing_a_number_edits_the_design_and_the_dimensionless_numbers() {
    let mut a = app();
    select(&mut a, "geometry.arm_magnetic_length");
    typ(&mut a, "3");
    assert!(matches!(a.mode, Mode::Editing { .. }));
    press(&mut a, KeyCode::Enter);
    assert_eq!(a.mode, Mode::Normal);
    let p = a.form.candidate.clone().unwrap();
    assert_eq!(p.geometry.arm_magnetic_length, 3.0);
    // Eq. 42: L* = L_m / (L_e + L_m) = 3 / 12
    assert!((a.form.dimensionless().unwrap().l_star - 0.25).abs() < 1e-12);
}

#[test]
fn escape_while_editing_restores_the_value() {
    let mut a = app();
    select(&mut a, "geometry.thickness");
    press(&mut a, KeyCode::Enter);
    typ(&mut a, "55");
    assert_eq!(a.form.rows[a.selected].text, "0.155");
    press(&mut a, KeyCode::Esc);
    assert_eq!(a.form.rows[a.selected].text, "0.1");
    assert!(!a.form.is_edited());
}

#[test]
fn an_invalid_value_is_flagged_and_cannot_be_run() {
    let mut a = edited("geometry.thickness", "-0.1");
    let e = a.form.rows[a.selected].error.clone().unwrap();
    assert!(
        e.contains("'geometry.thickness' must be in (0, 10000] mm"),
        "{e}"
    );
    press(&mut a, KeyCode::Char('r'));
    assert!(submitted(&mut a).is_empty(), "an invalid design is not run");
    let m = a.message.clone().unwrap();
    assert!(m.error && m.text.starts_with("cannot run"), "{m:?}");
    // the edit is kept for the user to fix
    assert_eq!(a.form.rows[a.selected].text, "-0.1");
}

#[test]
fn a_run_submits_the_edited_design_and_escape_cancels_it() {
    let mut a = app();
    select(&mut a, "protocol.period");
    typ(&mut a, "0.05");
    press(&mut a, KeyCode::Enter);
    press(&mut a, KeyCode::Char('r'));
    let jobs = submitted(&mut a);
    assert_eq!(jobs.len(), 1);
    let JobKind::Run { preset, .. } = &jobs[0].kind else {
        panic!("a run job");
    };
    assert_eq!(**preset, a.form.candidate.clone().unwrap());
    assert!(a.is_busy());
    press(&mut a, KeyCode::Esc);
    assert!(
        jobs[0].cancel.load(Ordering::Relaxed),
        "Esc sets the job's cancel flag"
    );
    worker(
        &mut a,
        WorkerMsg::Cancelled {
            id: jobs[0].id,
            time: 0.1,
        },
    );
    assert!(matches!(
        a.run.as_ref().unwrap().state,
        RunState::Cancelled { .. }
    ));
    assert!(!a.is_busy());
}

#[test]
fn a_new_run_while_one_is_active_asks_then_cancels_the_old_one() {
    let mut a = app();
    press(&mut a, KeyCode::Char('r'));
    let first = submitted(&mut a).remove(0);
    press(&mut a, KeyCode::Char('r'));
    assert_eq!(a.mode, Mode::Confirm(Question::Restart(Start::Run)));
    assert!(submitted(&mut a).is_empty());
    press(&mut a, KeyCode::Char('y'));
    assert!(first.cancel.load(Ordering::Relaxed));
    let second = submitted(&mut a).remove(0);
    assert!(second.id > first.id);
    // the replaced run's late messages are ignored
    worker(
        &mut a,
        WorkerMsg::Cancelled {
            id: first.id,
            time: 0.2,
        },
    );
    assert!(a.is_busy());
    assert_eq!(a.run.as_ref().unwrap().id, second.id);
}

#[test]
fn quitting_asks_while_a_run_is_active() {
    let mut a = app();
    press(&mut a, KeyCode::Char('q'));
    assert!(a.quit, "nothing running: quits at once");
    let mut a = app();
    press(&mut a, KeyCode::Char('r'));
    let job = submitted(&mut a).remove(0);
    press(&mut a, KeyCode::Char('q'));
    assert_eq!(a.mode, Mode::Confirm(Question::Quit));
    press(&mut a, KeyCode::Char('n'));
    assert!(!a.quit && a.is_busy());
    press(&mut a, KeyCode::Char('q'));
    press(&mut a, KeyCode::Char('y'));
    assert!(a.quit && job.cancel.load(Ordering::Relaxed));
}

#[test]
fn a_failed_run_shows_the_error_and_keeps_the_edits() {
    let mut a = edited("geometry.arm_magnetic_length", "2");
    press(&mut a, KeyCode::Char('r'));
    let job = submitted(&mut a).remove(0);
    let message = "Newton did not converge at t = 1.6 s".to_string();
    worker(
        &mut a,
        WorkerMsg::Failed {
            id: job.id,
            message: message.clone(),
        },
    );
    let m = a.message.clone().unwrap();
    assert!(m.error && m.text.contains(&message), "{m:?}");
    assert_eq!(a.form.rows[a.selected].text, "2");
    assert!(!a.is_busy());
    press(&mut a, KeyCode::Char('r'));
    assert_eq!(submitted(&mut a).len(), 1, "the app keeps working");
}

#[test]
fn a_saved_preset_is_valid_input_to_magswim_run_and_is_not_overwritten_unasked() {
    let dir = scratch("presets");
    std::fs::write(dir.join("paper-protocol-a.toml"), PAPER_A).unwrap();
    let mut a = app_in(&dir);
    select(&mut a, "geometry.arm_magnetic_length");
    typ(&mut a, "2");
    press(&mut a, KeyCode::Enter);
    press(&mut a, KeyCode::Char('s'));
    // an edited design is offered a new name, not the preset it came from
    let Mode::Save { name } = a.mode.clone() else {
        panic!("the save dialog");
    };
    assert_eq!(name, "paper-protocol-a-2");
    for _ in 0..name.len() {
        press(&mut a, KeyCode::Backspace);
    }
    typ(&mut a, "longer-magnet");
    press(&mut a, KeyCode::Enter);
    let path = dir.join("longer-magnet.toml");
    let Preset::Swimmer(saved) = Preset::load(&path).unwrap() else {
        panic!("not a swimmer preset");
    };
    assert_eq!(saved.geometry.arm_magnetic_length, 2.0);
    assert_eq!(saved.name, "longer-magnet");
    // its description says what was changed, and from what
    assert!(
        saved
            .description
            .ends_with("edited from paper-protocol-a: L_m = 2 mm"),
        "{}",
        saved.description
    );
    let before = std::fs::read_to_string(&path).unwrap();
    // saving again under the same name asks; "no" leaves the file alone
    select(&mut a, "geometry.arm_magnetic_length");
    typ(&mut a, "3");
    press(&mut a, KeyCode::Enter);
    press(&mut a, KeyCode::Char('s'));
    for _ in 0.."longer-magnet-2".len() {
        press(&mut a, KeyCode::Backspace);
    }
    typ(&mut a, "longer-magnet");
    press(&mut a, KeyCode::Enter);
    assert!(matches!(a.mode, Mode::Confirm(Question::Overwrite { .. })));
    press(&mut a, KeyCode::Char('n'));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
    let m = a.message.clone().unwrap();
    assert_eq!(m.text, "nothing done: nothing saved", "'no' says so");
    // loading the original back replaces the design
    a.load_preset(&dir.join("paper-protocol-a.toml"));
    assert_eq!(
        a.form
            .candidate
            .clone()
            .unwrap()
            .geometry
            .arm_magnetic_length,
        1.0
    );
    // the picker lists both
    press(&mut a, KeyCode::Char('o'));
    let Mode::Picker { entries, .. } = &a.mode else {
        panic!("the picker is open");
    };
    let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["longer-magnet", "paper-protocol-a"]);
}

#[test]
fn a_bad_preset_file_is_refused_with_its_message_and_the_design_kept() {
    let dir = scratch("bad-presets");
    std::fs::write(
        dir.join("bad.toml"),
        PAPER_A.replace("thickness = 0.1", "thickness = -0.1"),
    )
    .unwrap();
    let mut a = app_in(&dir);
    a.load_preset(&dir.join("bad.toml"));
    let m = a.message.clone().unwrap();
    assert!(m.error && m.text.contains("geometry.thickness"), "{m:?}");
    assert_eq!(a.form.base.name, "paper-protocol-a");
}

/// A real, short run through the worker: it streams steps, and a cancel set after the
/// first step stops it before the next one.
#[test]
fn the_worker_streams_steps_and_stops_within_one_step_of_a_cancel() {
    let mut p = SwimmerPreset::from_toml_str(PAPER_A).unwrap();
    if let magswim::preset::swimmer::ProtocolSpec::PaperA(pp) = &mut p.protocol {
        pp.t_p1 = 0.05;
        pp.t_final = 0.05 + 2.0 * pp.period;
    }
    let job = Job {
        id: 7,
        cancel: Default::default(),
        activity: Default::default(),
        kind: JobKind::Run {
            preset: Box::new(p),
            base: PathBuf::from("."),
        },
    };
    let msgs = std::sync::Mutex::new(Vec::new());
    worker::execute(&job, &|m: WorkerMsg| {
        if matches!(m, WorkerMsg::Step { .. }) {
            job.cancel.store(true, Ordering::Relaxed);
        }
        msgs.lock().unwrap().push(m);
    });
    let msgs = msgs.into_inner().unwrap();
    assert!(matches!(msgs[0], WorkerMsg::Started { id: 7, .. }));
    let steps = msgs
        .iter()
        .filter(|m| matches!(m, WorkerMsg::Step { .. }))
        .count();
    assert_eq!(steps, 1, "one step, then the cancel");
    assert!(matches!(
        msgs.last(),
        Some(WorkerMsg::Cancelled { id: 7, .. })
    ));
}

#[test]
fn the_sweep_dialog_names_a_bad_field_then_starts_a_sweep_job() {
    let mut a = app();
    press(&mut a, KeyCode::Char('w'));
    assert_eq!(a.mode, Mode::Sweep);
    press(&mut a, KeyCode::Down);
    press(&mut a, KeyCode::Down);
    typ(&mut a, "0");
    press(&mut a, KeyCode::Enter);
    let m = a.message.clone().unwrap();
    assert!(
        m.error && m.text.contains("'sweep.count' must be in 1..=200, got 0"),
        "{m:?}"
    );
    assert_eq!(a.mode, Mode::Sweep, "the dialog stays open to fix it");
    assert!(submitted(&mut a).is_empty());
    press(&mut a, KeyCode::Backspace);
    typ(&mut a, "3");
    press(&mut a, KeyCode::Enter);
    let job = submitted(&mut a).remove(0);
    let JobKind::Sweep { sweep, .. } = &job.kind else {
        panic!("a sweep job");
    };
    assert_eq!(
        (sweep.omega_min, sweep.omega_max, sweep.count),
        (50.0, 2000.0, 3)
    );
    assert_eq!(a.chart, ChartKind::Sweep);
    assert!(a.is_busy());
    // points arrive in completion order and are kept sorted by ω
    for (i, omega) in [(2, 2000.0), (0, 50.0)] {
        worker(
            &mut a,
            WorkerMsg::SweepPoint {
                id: job.id,
                point: Box::new(point(i, omega, -1.0)),
            },
        );
    }
    let sw = a.sweep.as_ref().unwrap();
    assert_eq!(
        sw.points.iter().map(omega).collect::<Vec<_>>(),
        [50.0, 2000.0]
    );
    press(&mut a, KeyCode::Char('c'));
    assert!(job.cancel.load(Ordering::Relaxed));
    worker(
        &mut a,
        WorkerMsg::Cancelled {
            id: job.id,
            time: 0.0,
        },
    );
    assert!(matches!(
        a.sweep.as_ref().unwrap().state,
        SweepState::Cancelled
    ));
    assert!(!a.is_busy());
}

/// The optimisation dialog (O): a budget too small for a generation is refused, then the
/// search starts as a job on the panel's design with the dialog's fields, ranges, objective
/// and budget; its outcomes show the best design, which b takes into the panel.
#[test]
fn the_optimisation_dialog_starts_a_search_whose_best_b_takes_into_the_panel() {
    let mut a = app();
    press(&mut a, KeyCode::Char('O'));
    assert_eq!(a.mode, Mode::Optimize);
    let setup = a.optimize_setup.clone().unwrap();
    let on: Vec<&str> = setup.rows.iter().filter(|r| r.on).map(|r| r.key).collect();
    assert_eq!(
        on,
        [
            "geometry.arm_magnetic_length",
            "geometry.middle_length",
            "geometry.hinge_offset"
        ]
    );
    // to the budget line: 5 (λ = 7 for three fields needs 8)
    for _ in 0..setup.lines() {
        press(&mut a, KeyCode::Down);
    }
    typ(&mut a, "5");
    press(&mut a, KeyCode::Enter);
    let m = a.message.clone().unwrap();
    assert!(
        m.error
            && m.text
                .contains("at least 1 + λ = 8 evaluations for 3 fields, got 5"),
        "{m:?}"
    );
    assert!(submitted(&mut a).is_empty());
    typ(&mut a, "0");
    // the objective: one line up, cycled once
    press(&mut a, KeyCode::Up);
    press(&mut a, KeyCode::Char(' '));
    press(&mut a, KeyCode::Enter);
    let job = submitted(&mut a).remove(0);
    let JobKind::Optimize {
        problem, budget, ..
    } = &job.kind
    else {
        panic!("an optimisation job");
    };
    assert_eq!(
        (*budget, problem.objective.as_str()),
        (50, "speed-per-field")
    );
    assert_eq!(problem.parameters[0].key, "geometry.arm_magnetic_length");
    assert_eq!(
        (problem.parameters[0].lower, problem.parameters[0].upper),
        (0.5, 2.0)
    );
    assert_eq!(a.chart, ChartKind::Optimize);
    assert!(a.is_busy());
    press(&mut a, KeyCode::Char('b'));
    assert!(a
        .message
        .clone()
        .unwrap()
        .text
        .contains("no feasible design yet"));
    worker(
        &mut a,
        WorkerMsg::OptimizeOutcome {
            id: job.id,
            outcome: Box::new(outcome(problem)),
            done: true,
        },
    );
    assert!(!a.is_busy());
    press(&mut a, KeyCode::Char('b'));
    let text = |a: &App, key: &str| a.form.rows[a.form.index_of(key).unwrap()].text.clone();
    assert_eq!(text(&a, "geometry.arm_magnetic_length"), "1.75");
    assert_eq!(text(&a, "geometry.middle_length"), "1.25");
    assert!(a.form.is_edited() && a.form.is_valid());
}

/// A finished search of `problem` (synthetic numbers): the start design, then a better one
/// at L_m = 1.75, B = 1.25, hinge offset 0.5 mm.
fn outcome(problem: &magswim::campaign::optimize::Problem) -> magswim::campaign::optimize::Outcome {
    use magswim::campaign::optimize::{Evaluation, Level, Outcome, Stop, Verdict};
    let design = |index: usize, values: Vec<f64>, v: f64, e: Option<f64>| PointRecord {
        velocity: Some(v),
        velocity_error: e,
        field: Some(2.65e-4),
        status: "ok".into(),
        ..PointRecord::new(index, values)
    };
    let eval = |level, record: PointRecord, verdict| {
        let (objective, objective_error) = problem.objective.of(&record).unwrap();
        Evaluation {
            level,
            generation: None,
            objective: Some(objective),
            objective_error,
            record,
            infeasible: None,
            verdict,
        }
    };
    let start = vec![1.0, 2.0, 0.0];
    let best = vec![1.75, 1.25, 0.5];
    Outcome {
        evaluations: vec![
            eval(Level::Screen, design(0, start.clone(), -5.81, None), None),
            eval(
                Level::Accurate,
                design(0, start, -5.82, Some(0.27)),
                Some(Verdict::Start),
            ),
            eval(Level::Screen, design(1, best.clone(), -7.1, None), None),
            eval(
                Level::Accurate,
                design(1, best, -7.2, Some(0.3)),
                Some(Verdict::Improvement),
            ),
        ],
        start: Some(1),
        best: Some(3),
        generations: problem.generations(50),
        stop: Stop::Budget,
        mean: vec![1.7, 1.3, 0.5],
        spread: vec![0.1, 0.1, 0.1],
    }
}

fn point(index: usize, omega: f64, velocity: f64) -> PointRecord {
    PointRecord {
        velocity: Some(velocity),
        m_n: Some(100.0),
        f_n: Some(20.1 * omega / 167.55),
        steps: 252,
        newton_iterations: 700,
        wall_time_s: 10.0,
        status: "ok".into(),
        ..PointRecord::new(index, vec![omega])
    }
}

/// A sweep under way: five of eight points, peaked inside the range (synthetic numbers).
fn sweeping() -> App {
    let mut a = app();
    press(&mut a, KeyCode::Char('w'));
    press(&mut a, KeyCode::Enter);
    let id = submitted(&mut a)[0].id;
    let omegas = magswim::campaign::sweep::FrequencySweep::default().omegas();
    for (i, &w) in omegas.iter().enumerate().take(5) {
        let v = -8.0 * (w / 400.0) / (1.0 + (w / 400.0).powi(2));
        worker(
            &mut a,
            WorkerMsg::SweepPoint {
                id,
                point: Box::new(point(i, w, v)),
            },
        );
    }
    a
}

// ---- whole screens ----

/// A synthetic run history shaped like protocol A (rise in phase I, then swimming at about
/// −5.8 mm/s), for drawing; not a solver result.
fn fake_steps(n: usize, scale: f64) -> Vec<(TimeStepReport, f64)> {
    let period = TABLE1.period;
    (1..=n)
        .map(|k| {
            let (t, dt) = if k <= 60 {
                (0.025 * k as f64, 0.025)
            } else {
                (1.5 + (k - 60) as f64 * period / 32.0, period / 32.0)
            };
            let z = scale
                * if t <= 1.5 {
                    6.8 * (t / 1.5).sqrt()
                } else {
                    6.8 - 5.8 * (t - 1.5) + 0.3 * (2.0 * std::f64::consts::PI * t / period).sin()
                };
            let report = TimeStepReport {
                step: k,
                time: t,
                dt,
                iterations: if k <= 60 { 4 } else { 2 },
                residual: 2.5e-4,
                tracked: [0.0, 0.0, z],
                field: [0.0, 0.0, -TABLE1.field],
                net_fluid_force: 0.0,
                max_nodal_fluid_force: 0.0,
                fluid_power: 0.0,
                bdf2: true,
                bdf3: false,
            };
            (report, 0.04 * k as f64)
        })
        .collect()
}

/// Table 1's mesh folded into a U (arms down by a parabola), lifted to `z0`.
fn folded_shape(z0: f64) -> (Vec<[usize; 2]>, Vec<[f64; 2]>) {
    let body = ShellBody::from_geometry(&SwimmerGeometry::paper_mesh()).unwrap();
    let yz = body
        .mesh
        .nodes
        .iter()
        .map(|p| [0.6 * p.y, z0 - 0.04 * p.y * p.y])
        .collect();
    (edges(&body.mesh.triangles), yz)
}

fn running(steps: usize) -> App {
    let mut a = app();
    run_fake(&mut a, steps, 1.0);
    a
}

/// Feeds a fake run of `steps` steps to `a` as if the worker ran it.
fn run_fake(a: &mut App, steps: usize, scale: f64) {
    press(a, KeyCode::Char('r'));
    if a.mode == Mode::Confirm(Question::ReplaceResults) {
        // the run before was not exported: the user answers yes
        press(a, KeyCode::Char('y'));
    }
    let id = submitted(a)[0].id;
    run_fake_steps(a, id, steps, scale);
}

/// The worker's messages of job `id`'s start and `steps` steps.
fn run_fake_steps(a: &mut App, id: u64, steps: usize, scale: f64) {
    let (edges, yz) = folded_shape(6.0);
    worker(
        a,
        WorkerMsg::Started {
            id,
            edges,
            planned_steps: 1340,
            t_end: 3.0,
            body_length: 22.0,
        },
    );
    for (report, wall) in fake_steps(steps, scale) {
        worker(
            a,
            WorkerMsg::Step {
                id,
                report,
                yz: yz.clone(),
                wall,
            },
        );
    }
}

/// A second run under way, the first (cancelled) one kept as the faint overlay.
fn rerun() -> App {
    let mut a = app();
    run_fake(&mut a, 900, 0.7);
    press(&mut a, KeyCode::Char('c'));
    let id = a.run.as_ref().unwrap().id;
    worker(&mut a, WorkerMsg::Cancelled { id, time: 2.2 });
    run_fake(&mut a, 400, 1.0);
    assert_eq!(a.previous.as_ref().map(Vec::len), Some(901));
    a
}

/// The coarse run's V shows first, marked preliminary, until the real run has a fit.
#[test]
fn the_preliminary_velocity_shows_until_the_run_has_its_own() {
    let mut a = app();
    press(&mut a, KeyCode::Char('r'));
    let id = submitted(&mut a)[0].id;
    run_fake_steps(&mut a, id, 0, 1.0);
    worker(
        &mut a,
        WorkerMsg::Preliminary {
            id,
            velocity: Some(-5.9749),
            how: "3 periods at 32 steps per period".into(),
            wall: 2.1,
        },
    );
    let m = a.message.clone().unwrap();
    assert!(m.text.contains("preliminary V ≈ -5.975 mm/s"), "{m:?}");
    let text = screen_text(&a, 120, 40);
    assert!(text.contains("V≈-5.975 mm/s (preliminary)"), "{text}");
    // the run's steps before its fit keep it; its own periodic points replace it
    run_fake_steps(&mut a, id, 10, 1.0);
    assert!(screen_text(&a, 120, 40).contains("(preliminary)"));
    run_fake_steps(&mut a, id, 1340, 1.0);
    let text = screen_text(&a, 120, 40);
    assert!(!text.contains("(preliminary)"), "{text}");
}

fn finished() -> App {
    let mut a = running(1340);
    let id = a.run.as_ref().unwrap().id;
    worker(
        &mut a,
        WorkerMsg::Finished {
            id,
            totals: RunTotals {
                steps: 1340,
                newton_iterations: 3131,
                step_cuts: 0,
                wall_time_s: 52.3,
                velocity: Some(SwimVelocity {
                    mm_per_s: -5.8,
                    points: vec![[1.575, 6.365], [3.0, -1.9]],
                }),
                body_lengths_per_period: Some(-5.8 * TABLE1.period / 22.0),
            },
        },
    );
    a
}

fn invalid() -> App {
    let mut a = edited("geometry.thickness", "-0.1");
    press(&mut a, KeyCode::Char('r'));
    a
}

fn failed() -> App {
    let mut a = running(300);
    let id = a.run.as_ref().unwrap().id;
    worker(
        &mut a,
        WorkerMsg::Failed {
            id,
            message: "Newton did not converge at t = 1.725000 s: the time step was cut below \
                      min_dt = 1.17e-7 s (last relative residual 3.2e-1)"
                .into(),
        },
    );
    a
}

/// A finished run's V shows its error once the worker's companion runs give it, and says so
/// when they cannot; a run still going shows V as provisional.
#[test]
fn the_status_line_shows_the_velocitys_error_once_estimated() {
    let mut a = finished();
    assert!(screen_text(&a, 120, 40).contains("V=-5.8000±… mm/s"));
    let id = a.run.as_ref().unwrap().id;
    worker(
        &mut a,
        WorkerMsg::VelocityError {
            id,
            estimate: Ok(0.1),
        },
    );
    let text = screen_text(&a, 120, 40);
    assert!(text.contains("V=-5.8000±0.100 mm/s"), "{text}");
    assert!(text.contains("V = -5.8000 ± 0.100 mm/s"), "{text}");
    let mut b = finished();
    let id = b.run.as_ref().unwrap().id;
    worker(
        &mut b,
        WorkerMsg::VelocityError {
            id,
            estimate: Err("too few steps per period to halve".into()),
        },
    );
    let text = screen_text(&b, 120, 40);
    assert!(
        text.contains("no error estimate for V: too few steps"),
        "{text}"
    );
    assert!(screen_text(&rerun(), 120, 40).contains("(so far)"));
}

fn screen(app: &App, w: u16, h: u16) -> TestBackend {
    let mut terminal = Terminal::new(TestBackend::new(w, h)).unwrap();
    terminal.draw(|f| view::render(f, app)).unwrap();
    terminal.backend().clone()
}

#[test]
fn tiny_and_odd_terminal_sizes_draw_without_panicking() {
    for app in [app(), rerun(), sweeping(), failed()] {
        for (w, h) in [(1, 1), (20, 5), (40, 12), (80, 10), (200, 60)] {
            let _ = screen(&app, w, h);
        }
    }
}

/// The screen's text, row by row.
fn screen_text(app: &App, w: u16, h: u16) -> String {
    let backend = screen(app, w, h);
    let buf = backend.buffer();
    (0..h)
        .map(|y| (0..w).map(|x| buf[(x, y)].symbol()).collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_self_intersection_is_warned_about_while_running_and_when_finished() {
    let mut a = running(300);
    let id = a.run.as_ref().unwrap().id;
    let record = |last: f64, steps: usize| SelfIntersection {
        first_time_s: 1.2345,
        last_time_s: last,
        steps,
        first_pairs: 3,
        max_pairs: 5,
        example_triangles: [4, 64],
        example_parts: ["arm-plus".into(), "arm-minus".into()],
    };
    assert!(!screen_text(&a, 120, 40).contains("passes through itself"));
    worker(
        &mut a,
        WorkerMsg::SelfIntersection {
            id,
            record: record(1.2345, 1),
        },
    );
    let m = a.message.clone().unwrap();
    assert!(m.error && m.text.contains("from t = 1.2345 s"), "{m:?}");
    assert!(
        m.text.contains("arm-plus") && m.text.contains("no contact model"),
        "{m:?}"
    );
    // later steps update the record, the status line keeps the first time
    worker(
        &mut a,
        WorkerMsg::SelfIntersection {
            id,
            record: record(1.5, 7),
        },
    );
    let text = screen_text(&a, 120, 40);
    assert!(
        text.contains("⚠ passes through itself from t=1.2345 s (7 steps"),
        "{text}"
    );
    worker(
        &mut a,
        WorkerMsg::Finished {
            id,
            totals: RunTotals {
                steps: 300,
                newton_iterations: 900,
                step_cuts: 0,
                wall_time_s: 12.0,
                velocity: None,
                body_lengths_per_period: None,
            },
        },
    );
    let m = a.message.clone().unwrap();
    assert!(
        m.error && m.text.contains("finished") && m.text.contains("warning"),
        "{m:?}"
    );
    assert!(screen_text(&a, 80, 24).contains("⚠ passes through itself from t=1.2345 s"));
}

macro_rules! snapshot {
    ($name:ident, $app:expr) => {
        #[test]
        fn $name() {
            let app = $app;
            insta::assert_snapshot!(concat!(stringify!($name), "_80x24"), screen(&app, 80, 24));
            insta::assert_snapshot!(concat!(stringify!($name), "_120x40"), screen(&app, 120, 40));
        }
    };
}

snapshot!(screen_idle, app());
snapshot!(screen_running, rerun());
snapshot!(screen_finished, finished());
snapshot!(screen_error_invalid_input, invalid());
snapshot!(screen_error_failed_run, failed());
snapshot!(screen_sweep_running, sweeping());
snapshot!(screen_optimize_dialog, {
    let mut a = app();
    press(&mut a, KeyCode::Char('O'));
    a
});
snapshot!(screen_optimize_done, {
    let mut a = app();
    press(&mut a, KeyCode::Char('O'));
    press(&mut a, KeyCode::Enter);
    let job = submitted(&mut a).remove(0);
    let JobKind::Optimize { problem, .. } = &job.kind else {
        panic!("an optimisation job");
    };
    let o = outcome(problem);
    worker(
        &mut a,
        WorkerMsg::OptimizeOutcome {
            id: job.id,
            outcome: Box::new(o),
            done: true,
        },
    );
    a
});
snapshot!(screen_help, {
    let mut a = app();
    press(&mut a, KeyCode::Char('?'));
    a
});
// the help's second page: what L*, M_n, F_n, the phases and V ± e are
snapshot!(screen_help_guide, {
    let mut a = app();
    press(&mut a, KeyCode::Char('?'));
    press(&mut a, KeyCode::Char('?'));
    a
});
// a message longer than the line wraps onto the next rows instead of losing its end
snapshot!(screen_long_error_wrapped, {
    let mut a = edited("geometry.hinge_offset", "9.5");
    press(&mut a, KeyCode::Char('r'));
    a
});
// the picker scrolls to keep its selection in view, with where it is in the title
snapshot!(screen_picker_at_its_last_entry, {
    let dir = scratch("many-presets");
    for k in 0..30 {
        let text = PAPER_A.replacen(
            "name = \"paper-protocol-a\"",
            &format!("name = \"design-{k:02}\""),
            1,
        );
        std::fs::write(dir.join(format!("design-{k:02}.toml")), text).unwrap();
    }
    let mut a = app_in(&dir);
    press(&mut a, KeyCode::Char('o'));
    for _ in 0..40 {
        press(&mut a, KeyCode::Down);
    }
    a
});
// a value with an exponent keeps it in a narrow column
snapshot!(
    screen_exponent_kept,
    edited("fluid.viscosity", "1.23456789e-9")
);

// z zooms the chart to the last four periods, f makes it full screen
snapshot!(screen_chart_zoomed_full_screen, {
    let mut a = rerun();
    press(&mut a, KeyCode::Char('z'));
    press(&mut a, KeyCode::Char('f'));
    a
});
// a heavy design's cost before it runs: nodes, unknowns, steps, expected time and memory
snapshot!(
    screen_cost_of_a_heavy_design,
    edited("geometry.arm_divisions_length", "100")
);

// a terminal without UTF-8: the same screen in ASCII (charts in *, boxes in +-|)
snapshot!(screen_ascii, {
    let mut a = rerun();
    a.ascii = true;
    a
});

#[test]
fn a_terminal_below_the_minimum_says_so() {
    let text = screen_text(&app(), 50, 15);
    assert!(text.contains("the terminal is 50×15; it needs"), "{text}");
    insta::assert_snapshot!("screen_too_small_50x15", screen(&app(), 50, 15));
}

/// Issue 18's crash: ω = 1e308 rad/s passed validation (the planned step count wrapped
/// around to 59) and the first step's velocity fit asked for the 1.6e307 periodic points of
/// phase II at once (`capacity overflow` in `Protocol::periodic_times`, exit code 101). Now
/// the edit is refused on T's row and ω's, naming the step budget, and nothing is run.
#[test]
fn an_absurd_frequency_is_refused_and_never_reaches_the_solver() {
    let mut a = edited("protocol.omega", "1e308");
    let e = a.form.rows[a.selected]
        .error
        .clone()
        .expect("ω's row shows the error");
    assert!(
        e.starts_with(
            "'protocol.period' must be such that the oscillations take at most 1000000 steps"
        ),
        "{e}"
    );
    press(&mut a, KeyCode::Char('r'));
    assert!(submitted(&mut a).is_empty(), "nothing is run");
    assert!(a.message.clone().unwrap().text.starts_with("cannot run"));
    // a fit of such a protocol only lists the periodic points a run has reached
    let mut p = a.form.base.clone();
    if let magswim::preset::swimmer::ProtocolSpec::PaperA(paper) = &mut p.protocol {
        paper.period = 2.0 * std::f64::consts::PI / 1e308;
    }
    let protocol = p.to_swimmer_spec().protocol;
    let steps = ramp_steps(3);
    assert!(magswim::scene::swimmer::swimming_velocity(&steps, &protocol, 2).is_none());
}

/// ω = 0 rad/s used to be shown while the old T ran: now it is refused on its row.
#[test]
fn a_zero_frequency_is_refused_on_its_row() {
    let a = edited("protocol.omega", "0");
    let e = a.form.rows[a.selected].error.clone().unwrap();
    assert!(
        e.contains("must be a finite number > 0 rad/s, got '0'"),
        "{e}"
    );
    assert!(!a.form.is_valid());
}

/// A shape that cannot be drawn (a diverged step's NaN coordinates) shows a note instead
/// of hanging the canvas, which steps along each line dot by dot: before, W = 1e308 mm (now
/// refused, beyond 1e4 mm) hung the plan view so.
#[test]
fn an_undrawable_shape_shows_a_note_instead_of_hanging() {
    let mut a = app();
    press(&mut a, KeyCode::Char('r'));
    let job = submitted(&mut a).remove(0);
    worker(
        &mut a,
        WorkerMsg::Started {
            id: job.id,
            edges: vec![[0, 1]],
            planned_steps: 10,
            t_end: 3.0,
            body_length: 22.0,
        },
    );
    worker(
        &mut a,
        WorkerMsg::Step {
            id: job.id,
            report: ramp_steps(1).remove(0),
            yz: vec![[0.0, 0.0], [f64::NAN, 1e300]],
            wall: 0.1,
        },
    );
    let text = screen_text(&a, 120, 40);
    assert!(text.contains("no side view"), "{text}");
}

/// Three ramp steps from t = 0 (a run's first messages).
fn ramp_steps(n: usize) -> Vec<TimeStepReport> {
    (1..=n)
        .map(|k| TimeStepReport {
            step: k,
            time: 0.025 * k as f64,
            dt: 0.025,
            iterations: 3,
            residual: 1e-4,
            tracked: [0.0, 0.0, 0.0],
            field: [0.0, 0.0, 0.0],
            net_fluid_force: 0.0,
            max_nodal_fluid_force: 0.0,
            fluid_power: 0.0,
            bdf2: true,
            bdf3: false,
        })
        .collect()
}

/// Quitting, loading another preset or starting a new run asks first when it would lose
/// unsaved edits or a run's unexported results; "no" says that nothing was done.
#[test]
fn work_is_not_lost_without_asking() {
    let mut a = edited("geometry.arm_magnetic_length", "2");
    press(&mut a, KeyCode::Char('q'));
    let Mode::Confirm(Question::QuitLosing { what }) = a.mode.clone() else {
        panic!("quitting with edits asks: {:?}", a.mode);
    };
    assert!(what.contains("unsaved edits"), "{what}");
    press(&mut a, KeyCode::Char('n'));
    assert!(!a.quit);
    assert_eq!(
        a.message.clone().unwrap().text,
        "nothing done: not quitting"
    );
    // opening another preset over the edits asks too
    press(&mut a, KeyCode::Char('o'));
    press(&mut a, KeyCode::Enter);
    assert!(
        matches!(a.mode, Mode::Confirm(Question::Replace { .. })),
        "{:?}",
        a.mode
    );
    press(&mut a, KeyCode::Esc);
    assert_eq!(a.form.rows[a.selected].text, "2", "the edit is kept");
    // a finished run that was not exported: a new run and quitting ask
    let mut a = app();
    run_fake(&mut a, 80, 1.0);
    let id = a.run.as_ref().unwrap().id;
    worker(
        &mut a,
        WorkerMsg::Finished {
            id,
            totals: RunTotals {
                steps: 80,
                newton_iterations: 160,
                step_cuts: 0,
                wall_time_s: 3.0,
                velocity: None,
                body_lengths_per_period: None,
            },
        },
    );
    press(&mut a, KeyCode::Char('r'));
    assert_eq!(a.mode, Mode::Confirm(Question::ReplaceResults));
    press(&mut a, KeyCode::Char('n'));
    assert!(submitted(&mut a).is_empty());
    press(&mut a, KeyCode::Char('q'));
    assert!(matches!(a.mode, Mode::Confirm(Question::QuitLosing { .. })));
    press(&mut a, KeyCode::Char('y'));
    assert!(a.quit);
    // once exported, nothing is at risk
    let mut a = app();
    run_fake(&mut a, 80, 1.0);
    a.on_exported(Ok(vec![PathBuf::from("z_trace.png")]));
    assert_eq!(a.work_at_risk(), None);
}

/// An error about the design is cleared once an edit makes the design valid again (the row
/// errors say what is still wrong).
#[test]
fn a_stale_error_is_cleared_when_its_cause_is_fixed() {
    let mut a = edited("geometry.thickness", "-0.1");
    press(&mut a, KeyCode::Char('r'));
    assert!(a.message.clone().unwrap().error);
    press(&mut a, KeyCode::Enter);
    for _ in 0..4 {
        press(&mut a, KeyCode::Backspace);
    }
    typ(&mut a, "0.2");
    press(&mut a, KeyCode::Enter);
    assert!(a.form.is_valid());
    assert_eq!(a.message, None, "the 'cannot run' message is gone");
}

/// A finished sweep whose fastest point is the range's end says that the step-out may lie
/// beyond it (the issue: `peak |V| at ω=1000 rad/s` read as the step-out itself).
#[test]
fn a_peak_at_the_sweeps_edge_is_called_so() {
    let mut a = sweeping();
    let id = a.sweep.as_ref().unwrap().id;
    let points = a.sweep.as_ref().unwrap().points.clone();
    worker(
        &mut a,
        WorkerMsg::SweepDone {
            id,
            points,
            files: Err("not written in this test".into()),
        },
    );
    let text = screen_text(&a, 200, 40);
    assert!(
        text.contains("peak |V| at ω=412 rad/s (the range's edge: the step-out may lie beyond it)"),
        "{text}"
    );
}

/// Three finished runs of L_m = 1, 2, 3 mm pinned, with their V and error estimates
/// (synthetic numbers, for drawing; not solver results).
fn three_pinned() -> App {
    let mut a = app();
    for (k, (lm, v, e)) in [("1", -5.8, 0.27), ("2", -8.1, 0.4), ("3", -7.9, 0.5)]
        .into_iter()
        .enumerate()
    {
        select(&mut a, "geometry.arm_magnetic_length");
        typ(&mut a, lm);
        press(&mut a, KeyCode::Enter);
        run_fake(&mut a, 400, 1.0 + 0.3 * k as f64);
        let id = a.run.as_ref().unwrap().id;
        worker(
            &mut a,
            WorkerMsg::Finished {
                id,
                totals: RunTotals {
                    steps: 400,
                    newton_iterations: 900,
                    step_cuts: 0,
                    wall_time_s: 5.0,
                    velocity: Some(SwimVelocity {
                        mm_per_s: v,
                        points: vec![[1.575, 6.0], [1.725, 5.0]],
                    }),
                    body_lengths_per_period: None,
                },
            },
        );
        worker(
            &mut a,
            WorkerMsg::VelocityError {
                id,
                estimate: Ok(e),
            },
        );
        press(&mut a, KeyCode::Char('p'));
    }
    a
}

/// Pinned runs compare: what differs between their designs, V ± e, and whether each V
/// differs from the first's beyond the two estimates (|V₂ − V₁| = 2.3 > 0.27 + 0.4; the
/// third's 2.1 > 0.77).
#[test]
fn pinned_runs_list_what_differs_and_whether_v_does_beyond_the_errors() {
    let a = three_pinned();
    assert_eq!(a.pinned.len(), 3);
    assert_eq!(a.pinned[1].differs_from(&a.pinned[0]), Some(true));
    let mut b = a.clone();
    press(&mut b, KeyCode::Char('f'));
    let text = screen_text(&b, 120, 40);
    assert!(text.contains("pinned runs"), "{text}");
    assert!(text.contains("L_m"), "{text}");
    assert!(text.contains("beyond the errors"), "{text}");
    // a fourth pin drops the oldest
    let mut c = a;
    press(&mut c, KeyCode::Char('p'));
    assert_eq!(c.pinned.len(), 3);
    press(&mut c, KeyCode::Char('x'));
    assert!(c.pinned.is_empty());
}

snapshot!(screen_three_pinned_runs, {
    let mut a = three_pinned();
    press(&mut a, KeyCode::Char('f'));
    a
});

/// An explorer whose run has started (1340 steps planned, no step yet), and the run's id.
fn started_run() -> (App, u64) {
    let mut a = app();
    press(&mut a, KeyCode::Char('r'));
    let id = submitted(&mut a)[0].id;
    worker(
        &mut a,
        WorkerMsg::Started {
            id,
            edges: vec![[0, 1]],
            planned_steps: 1340,
            t_end: 3.0,
            body_length: 22.0,
        },
    );
    (a, id)
}

/// A slow first step (a heavy mesh) is not silent: after two seconds the status says how
/// long it has taken and that Esc cancels; so does a sweep with no point done yet.
#[test]
fn a_slow_start_shows_its_clock() {
    let (mut a, _) = started_run();
    let five_s_ago = std::time::Instant::now() - std::time::Duration::from_secs(5);
    a.run.as_mut().unwrap().started = five_s_ago;
    let text = screen_text(&a, 120, 40);
    assert!(
        text.contains("running: the first step… (5 s; Esc cancels)"),
        "{text}"
    );
    let mut s = sweeping();
    let sw = s.sweep.as_mut().unwrap();
    sw.points.clear();
    sw.started = five_s_ago;
    let text = screen_text(&s, 120, 40);
    assert!(text.contains("sweep 0/8 points · 5 s so far"), "{text}");
}

/// Inside a slow step the status says what the solver is doing (the solver's StepActivity,
/// written between its stages), and a sweep which of its points are under way and how far
/// each has got.
#[test]
fn a_slow_step_and_a_sweep_say_what_they_are_doing() {
    let (mut a, id) = started_run();
    let five_s_ago = std::time::Instant::now() - std::time::Duration::from_secs(5);
    let run = a.run.as_mut().unwrap();
    (run.started, run.last_step_at) = (five_s_ago, five_s_ago);
    run.activity.begin(0.0011, true);
    let text = screen_text(&a, 120, 40);
    assert!(
        text.contains("running: to t = 0.0011 s: forming the fluid matrices (H, then K_f = M H⁻¹/Δt) (5 s; Esc cancels)"),
        "{text}"
    );
    let tolerance = a.run.as_ref().unwrap().tolerance;
    a.run.as_ref().unwrap().activity.newton(2, Some(2.0e-4));
    let text = screen_text(&a, 120, 40);
    let expected = format!(
        "running: to t = 0.0011 s: Newton iteration 3, residual 2.0e-4 (tolerance {tolerance:.0e})"
    );
    assert!(text.contains(&expected), "{text}");
    // a later step that takes long: its number, what it does and how long it has taken
    let step = TimeStepReport {
        step: 1,
        time: 0.0011,
        dt: 0.0011,
        iterations: 3,
        residual: 1e-7,
        ..Default::default()
    };
    worker(
        &mut a,
        WorkerMsg::Step {
            id,
            report: step,
            yz: vec![[0.0, 0.0], [1.0, 0.0]],
            wall: 5.0,
        },
    );
    a.run.as_mut().unwrap().last_step_at = five_s_ago;
    a.run.as_ref().unwrap().activity.begin(0.0022, true);
    let text = screen_text(&a, 120, 40);
    assert!(
        text.contains("▶ step 2/1340: to t = 0.0022 s: forming the fluid matrices"),
        "{text}"
    );
    assert!(text.contains("(5 s in it; Esc cancels)"), "{text}");
    // a quick step shows the usual line
    a.run.as_mut().unwrap().last_step_at = std::time::Instant::now();
    assert!(screen_text(&a, 120, 40).contains("▶ step 1/1340 t=0.0011 s"));

    let mut s = sweeping();
    let sw = s.sweep.as_mut().unwrap();
    let omegas = sw.sweep.omegas();
    sw.progress.running(2, 0.3, 0.75);
    sw.progress.estimating(5);
    sw.progress.done(6);
    let text = screen_text(&s, 120, 40);
    let expected = format!(
        "· ω={:.0}: 40%, ω={:.0}: error estimate",
        omegas[2], omegas[5]
    );
    assert!(text.contains(&expected), "{text}");
}
