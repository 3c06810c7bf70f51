//! Bad input everywhere (issue 18, "Validation that cannot be fooled"): random presets through
//! what `magswim run --dry-run` does (validate, build the model, plan the run, without solving),
//! and random key sequences and numeric edits through the explorer's update logic and its
//! drawing, with the worker's first messages simulated for every run it submits. Nothing may
//! panic, and no number shown or planned may be NaN or infinite. The generator is a fixed
//! splitmix64 stream, so a failure is reproduced by its case number.

use magswim::preset::swimmer::{swimmer_fields, SwimmerPreset};
use magswim::preset::{apply_overrides, Preset};
use magswim::scene::schema::Check;
use magswim::solver::coupled::TimeStepReport;
use magswim::tui::app::{App, Effect};
use magswim::tui::form::Form;
use magswim::tui::worker::{JobKind, WorkerMsg};
use magswim::tui::{apply, view, Event};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{Event as TermEvent, KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

const PAPER_A: &str = include_str!("../presets/paper-protocol-a.toml");

/// splitmix64 (Steele, Lea & Flood 2014): a small, fixed, well-mixed stream.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    /// A value as a user might type it: the absurd ones, the edges, and numbers of any size.
    fn number_text(&mut self) -> String {
        const SPECIAL: &[&str] = &[
            "0",
            "-0",
            "1e308",
            "-1e308",
            "1e-308",
            "5e-324",
            "NaN",
            "nan",
            "inf",
            "-inf",
            "",
            "1e",
            "-",
            ".",
            "1e400",
            "18446744073709551616",
            "-1",
            "1",
            "2",
            "3",
            "4",
            "0.5",
            "1e6",
            "1e9",
            "1e12",
            "1e-9",
            "abc",
            "1,5",
            " 7 ",
        ];
        if self.below(3) == 0 {
            let mantissa = (self.next() % 10_000) as f64 / 1000.0;
            let exponent = self.below(41) as i32 - 20;
            let sign = if self.below(4) == 0 { "-" } else { "" };
            format!("{sign}{mantissa}e{exponent}")
        } else {
            self.pick(SPECIAL).to_string()
        }
    }
}

/// A `--set` value in TOML (a bare word becomes a string, as on the command line).
fn toml_value(rng: &mut Rng) -> String {
    const PLAUSIBLE: &[&str] = &[
        "0.05", "0.1", "0.3", "0.5", "1", "1.5", "2", "3", "4", "6", "8", "10", "12", "16", "24",
        "0.0375", "0.025", "2.65e-4", "62.9", "1e-9",
    ];
    if rng.below(2) == 0 {
        return rng.pick(PLAUSIBLE).to_string();
    }
    match rng.below(8) {
        0 => rng
            .pick(&[
                "true",
                "false",
                "\"bdf3\"",
                "\"custom\"",
                "\"paper-b\"",
                "[1, 0, 0]",
            ])
            .to_string(),
        1 => format!("{}", rng.below(100_000) as i64 - 10),
        _ => {
            let t = rng.number_text();
            match t.as_str() {
                "NaN" | "nan" => "nan".into(),
                "inf" | "1e400" => "inf".into(),
                "-inf" => "-inf".into(),
                _ => t,
            }
        }
    }
}

/// A value for a key of check `check`: mostly of the key's type (a flag, a listed word, an
/// integer near its bounds), sometimes anything.
fn value_for(rng: &mut Rng, check: Check) -> String {
    if rng.below(5) == 0 {
        return toml_value(rng);
    }
    match check {
        Check::Boolean => rng.pick(&["true", "false"]).to_string(),
        Check::OneOf(options) => format!("\"{}\"", rng.pick(options)),
        Check::Integers(lo, hi) => {
            let edges = [
                lo as i64 - 1,
                lo as i64,
                lo as i64 + 1,
                2,
                4,
                6,
                8,
                20,
                hi as i64,
                hi as i64 + 1,
            ];
            rng.pick(&edges).to_string()
        }
        _ => toml_value(rng),
    }
}

/// Every number a dry run reports must be a number.
fn assert_finite(case: usize, what: &str, values: &[f64]) {
    for v in values {
        assert!(v.is_finite(), "case {case}: {what} has {v}");
    }
}

#[test]
fn ten_thousand_random_presets_validate_or_name_their_field_and_never_panic() {
    let keys: Vec<(String, Check)> = swimmer_fields()
        .iter()
        .map(|f| (f.key.replace("<i>", "0"), f.check))
        // a Gmsh body's keys are the mesh-body tests' (tests/mesh_body.rs): here they would
        // only make every other preset a body without a file
        .filter(|(k, _)| {
            !matches!(k.as_str(), "name" | "scene" | "description") && !k.starts_with("body.")
        })
        .collect();
    let mut rng = Rng(0x5EED_0001);
    let (mut accepted, mut refused) = (0usize, 0usize);
    for case in 0..10_000 {
        let overrides: Vec<String> = (0..1 + rng.below(4))
            .map(|_| {
                let (key, check) = rng.pick(&keys).clone();
                format!("{key}={}", value_for(&mut rng, check))
            })
            .collect();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let mut table: toml::Table = PAPER_A.parse().unwrap();
            apply_overrides(&mut table, &overrides).map_err(|e| e.to_string())?;
            let Preset::Swimmer(p) = Preset::from_table(table).map_err(|e| e.to_string())? else {
                return Err("not a swimmer".to_string());
            };
            p.plan(Path::new(".")).map_err(|e| e.to_string())
        }));
        match outcome {
            Err(_) => panic!("case {case} panicked: {overrides:?}"),
            Ok(Err(message)) => {
                refused += 1;
                assert!(!message.is_empty(), "case {case}: an empty error");
            }
            Ok(Ok(plan)) => {
                accepted += 1;
                assert_finite(
                    case,
                    &format!("the plan of {overrides:?}"),
                    &[plan.t_end, plan.memory_bytes, plan.body_length]
                        .into_iter()
                        .chain(
                            plan.dimensionless
                                .iter()
                                .flat_map(|d| [d.l_star, d.m_n, d.f_n]),
                        )
                        .collect::<Vec<_>>(),
                );
                assert!(
                    plan.planned_steps >= 1 && plan.nodes >= 3,
                    "case {case}: {plan:?}"
                );
            }
        }
    }
    eprintln!("random presets: {accepted} accepted, {refused} refused with a message, 0 panics");
    assert!(
        accepted > 1000 && refused > 1000,
        "{accepted} accepted, {refused} refused"
    );
}

fn key(app: &mut App, code: KeyCode) {
    apply(
        app,
        Event::Terminal(TermEvent::Key(KeyEvent::new(code, KeyModifiers::NONE))),
    );
}

/// The worker's first messages for each run the app submitted: the model built, three
/// steps, the last one at the first periodic point of the run's protocol (where the
/// explorer fits V), the way the real worker reports them.
fn answer_jobs(app: &mut App) {
    let jobs: Vec<_> = app
        .effects
        .drain(..)
        .filter_map(|e| match e {
            Effect::Submit(job) => Some(job),
            _ => None,
        })
        .collect();
    for job in jobs {
        let JobKind::Run { preset, .. } = &job.kind else {
            continue;
        };
        let spec = preset.to_swimmer_spec();
        let t_end = spec.protocol.duration();
        apply(
            app,
            Event::Worker(WorkerMsg::Started {
                id: job.id,
                edges: vec![[0, 1]],
                planned_steps: spec.planned_steps(),
                t_end,
                body_length: 22.0,
            }),
        );
        let first_period = spec.protocol.time_after_periods(1).unwrap_or(t_end);
        for (k, t) in [0.01 * t_end, 0.02 * t_end, first_period]
            .into_iter()
            .enumerate()
        {
            let report = TimeStepReport {
                step: k + 1,
                time: t,
                dt: 0.01 * t_end,
                iterations: 2,
                residual: 1e-4,
                tracked: [0.0, 0.0, -0.1 * k as f64],
                field: [0.0, 0.0, -2.65e-4],
                net_fluid_force: 0.0,
                max_nodal_fluid_force: 1e-9,
                fluid_power: 0.0,
                bdf2: true,
                bdf3: false,
            };
            apply(
                app,
                Event::Worker(WorkerMsg::Step {
                    id: job.id,
                    report,
                    yz: vec![[0.0, 0.0], [1.0, -0.5]],
                    wall: 0.1 * (k + 1) as f64,
                }),
            );
        }
    }
}

#[test]
fn ten_thousand_random_key_sequences_never_panic_the_explorer() {
    let presets = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let output = std::env::temp_dir().join(format!("magswim-fuzz-{}", std::process::id()));
    // one form, cloned for every case (its plan is built once)
    let form = Form::new(SwimmerPreset::from_toml_str(PAPER_A).unwrap(), None);
    let plain = [
        KeyCode::Up,
        KeyCode::Down,
        KeyCode::Enter,
        KeyCode::Esc,
        KeyCode::Tab,
        KeyCode::Backspace,
        KeyCode::PageDown,
        KeyCode::End,
        KeyCode::Home,
        KeyCode::Left,
    ];
    // every key but the ones that write files or quit (those are driven by their own tests)
    let letters: Vec<char> = "0123456789.-+eEnaNijkoruvwcy?xzpf ".chars().collect();
    let mut rng = Rng(0x5EED_0002);
    let mut terminal = Terminal::new(TestBackend::new(80, 24)).unwrap();
    let mut runs = 0usize;
    for case in 0..10_000 {
        let mut app = App::new(form.clone(), presets.clone(), output.clone());
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            for _ in 0..1 + rng.below(12) {
                if rng.below(3) == 0 {
                    // a numeric edit of a random row: select it, type, Enter
                    app.selected = rng.below(app.form.rows.len());
                    key(&mut app, KeyCode::Enter);
                    for _ in 0..12 {
                        key(&mut app, KeyCode::Backspace);
                    }
                    for c in rng.number_text().chars() {
                        key(&mut app, KeyCode::Char(c));
                    }
                    key(&mut app, KeyCode::Enter);
                } else if rng.below(2) == 0 {
                    key(&mut app, *rng.pick(&plain));
                } else {
                    key(&mut app, KeyCode::Char(*rng.pick(&letters)));
                }
                let submitted = app.effects.iter().any(|e| matches!(e, Effect::Submit(_)));
                runs += usize::from(submitted);
                answer_jobs(&mut app);
                if app.quit {
                    break;
                }
            }
            if case % 10 == 0 {
                terminal.draw(|f| view::render(f, &app)).unwrap();
            }
        }));
        assert!(outcome.is_ok(), "case {case} panicked");
        let shown = [
            app.form.dimensionless().map(|d| [d.l_star, d.m_n, d.f_n]),
            app.form.oscillation_dt().map(|dt| [dt, dt, dt]),
        ];
        for v in shown.iter().flatten().flatten() {
            assert!(v.is_finite(), "case {case}: a shown value is {v}");
        }
    }
    eprintln!("random key sequences: 10000, {runs} runs submitted, 0 panics");
    assert!(runs > 100, "the sequences ran {runs} designs");
}

const PINCHED: &str = include_str!("../presets/pinched-cylinder.toml");

/// Random shell presets (issue 19): overrides of the pinched cylinder on a 4 × 4 generator mesh
/// through validation, the scene's build (every set, support and load against the mesh) and,
/// for a small linear model, the solve. Each is accepted or refused with a message; none
/// panics, and an accepted linear solve gives finite displacements.
#[test]
fn random_shell_presets_build_or_name_their_field_and_never_panic() {
    use magswim::preset::shell::SHELL_FIELDS;
    use magswim::scene::shell::{self, Analysis};
    let keys: Vec<(String, Check)> = SHELL_FIELDS
        .iter()
        .map(|f| (f.key.replace("<i>", "0"), f.check))
        .filter(|(k, _)| !matches!(k.as_str(), "name" | "scene" | "description" | "mesh.file"))
        .collect();
    let mesh = "mesh={kind=\"cylinder\", radius=300.0, angle=1.5707963267948966, length=300.0, \
                nx=4, ny=4}";
    let mut rng = Rng(0x5EED_0019);
    let (mut accepted, mut refused) = (0usize, 0usize);
    for case in 0..2_000 {
        let overrides: Vec<String> = std::iter::once(mesh.to_string())
            .chain((0..1 + rng.below(3)).map(|_| {
                let (key, check) = rng.pick(&keys).clone();
                format!("{key}={}", value_for(&mut rng, check))
            }))
            .collect();
        let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
            let mut table: toml::Table = PINCHED.parse().unwrap();
            apply_overrides(&mut table, &overrides).map_err(|e| e.to_string())?;
            let Preset::Shell(p) = Preset::from_table(table).map_err(|e| e.to_string())? else {
                return Err("not a shell".to_string());
            };
            let spec = p.to_shell_spec(Path::new(".")).map_err(|e| e.to_string())?;
            // the schema allows large generator meshes; building them says nothing more here
            if spec.mesh.triangles.len() > 20_000 {
                return Ok(());
            }
            shell::build(&spec).map_err(|e| e.to_string())?;
            if spec.analysis == Analysis::Linear && spec.mesh.triangles.len() <= 128 {
                let run = shell::run(&spec, &mut |_| {}).map_err(|e| e.to_string())?;
                for point in &run.points {
                    let u: Vec<f64> = point.displacement.iter().flatten().copied().collect();
                    assert_finite(case, &format!("the displacements of {overrides:?}"), &u);
                }
            }
            Ok(())
        }));
        match outcome {
            Err(_) => panic!("case {case} panicked: {overrides:?}"),
            Ok(Err(message)) => {
                refused += 1;
                assert!(!message.is_empty(), "case {case}: an empty error");
            }
            Ok(Ok(())) => accepted += 1,
        }
    }
    eprintln!(
        "random shell presets: {accepted} accepted, {refused} refused with a message, 0 panics"
    );
    assert!(
        accepted > 200 && refused > 200,
        "{accepted} accepted, {refused} refused"
    );
}
