//! The explorer's state and how keys and worker messages change it. Nothing here touches
//! the terminal or a thread: what the app wants done outside (start a job, write an
//! export) it queues as [`Effect`]s for the event loop, so the logic is tested as is.

use super::files::{self, PresetEntry, TraceExport};
use super::form::{Form, Kind};
use super::optimize::{Column, OptimizeSetup, OptimizeState, OptimizeView};
use super::worker::{Job, JobKind, RunTotals, WorkerMsg};
use crate::campaign::progress::PointsProgress;
use crate::campaign::runner::PointRecord;
use crate::campaign::sweep::{omega, FrequencySweep};
use crate::magnet::protocol::Protocol;
use crate::output::sweep::SweepFiles;
use crate::preset::swimmer::SwimmerPreset;
use crate::scene::self_intersection::SelfIntersection;
use crate::scene::swimmer::swimming_velocity;
use crate::solver::activity::StepActivity;
use crate::solver::coupled::TimeStepReport;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Steps over which the status line measures steps per second.
const RATE_WINDOW: usize = 20;

/// Something the event loop does for the app.
#[derive(Clone, Debug)]
pub enum Effect {
    /// Send the job to the worker.
    Submit(Job),
    /// Write a z(t) export (off the UI thread); the result comes back as
    /// [`super::Event::Exported`].
    ExportTrace(Box<TraceExport>),
    /// Write a sweep's table and plot into `dir` (off the UI thread), likewise.
    ExportSweep {
        dir: PathBuf,
        name: String,
        points: Vec<PointRecord>,
        /// Periods of phase II each point ran (the plot's caption says it).
        periods: usize,
    },
}

/// The sweep dialog's rows: label, unit, the key its errors name.
pub const SWEEP_FIELDS: [(&str, &str, &str); 4] = [
    ("ω from", "rad/s", "sweep.omega_min"),
    ("ω to", "rad/s", "sweep.omega_max"),
    ("points", "", "sweep.count"),
    ("periods", "per point", "sweep.periods"),
];

/// The sweep dialog as typed: one text per [`SWEEP_FIELDS`] row.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSetup {
    pub texts: [String; 4],
    pub selected: usize,
    /// Whether the next character typed replaces the selected text (just selected).
    pub fresh: bool,
}

impl Default for SweepSetup {
    fn default() -> SweepSetup {
        let d = FrequencySweep::default();
        SweepSetup {
            texts: [
                d.omega_min.to_string(),
                d.omega_max.to_string(),
                d.count.to_string(),
                d.periods.to_string(),
            ],
            selected: 0,
            fresh: true,
        }
    }
}

impl SweepSetup {
    /// The sweep the texts describe, checked against the rules of
    /// [`FrequencySweep::validate`] (`skip_periods` from the design).
    pub fn parse(&self, skip_periods: usize) -> Result<FrequencySweep, String> {
        let number = |i: usize| {
            let (_, unit, key) = SWEEP_FIELDS[i];
            self.texts[i]
                .trim()
                .parse::<f64>()
                .map_err(|_| format!("'{key}' must be a number {unit}, got '{}'", self.texts[i]))
        };
        let whole = |i: usize| {
            let (_, _, key) = SWEEP_FIELDS[i];
            self.texts[i]
                .trim()
                .parse::<usize>()
                .map_err(|_| format!("'{key}' must be a whole number, got '{}'", self.texts[i]))
        };
        let sweep = FrequencySweep {
            omega_min: number(0)?,
            omega_max: number(1)?,
            count: whole(2)?,
            periods: whole(3)?,
            error_estimate: true,
        };
        sweep.validate(skip_periods).map_err(|e| e.to_string())?;
        Ok(sweep)
    }
}

/// Which chart the right-hand panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChartKind {
    /// z(t) of the tracked point.
    Trace,
    /// Velocity against frequency, from the last sweep.
    Sweep,
    /// The optimisation's objective against its evaluations, the best design beside the
    /// panel's.
    Optimize,
}

impl ChartKind {
    /// The chart `v` switches to.
    fn next(self) -> ChartKind {
        match self {
            ChartKind::Trace => ChartKind::Sweep,
            ChartKind::Sweep => ChartKind::Optimize,
            ChartKind::Optimize => ChartKind::Trace,
        }
    }
}

/// Where a sweep is.
#[derive(Clone, Debug)]
pub enum SweepState {
    Running,
    /// Ended; its files (or why they were not written).
    Done(Result<SweepFiles, String>),
    Cancelled,
    Failed(String),
}

/// A frequency sweep as the explorer shows it.
#[derive(Clone, Debug)]
pub struct SweepView {
    pub id: u64,
    pub cancel: Arc<AtomicBool>,
    /// How far each point has got (indexed as `sweep.omegas()`).
    pub progress: Arc<PointsProgress>,
    pub name: String,
    pub sweep: FrequencySweep,
    /// The points finished so far, sorted by ω.
    pub points: Vec<PointRecord>,
    pub state: SweepState,
    /// When it was started: the status shows the time it has taken while no point is done.
    pub started: Instant,
}

impl SweepView {
    /// Whether the worker is still on it.
    pub fn is_active(&self) -> bool {
        matches!(self.state, SweepState::Running)
    }
}

/// The most runs pinned for comparison at once.
pub const MAX_PINS: usize = 3;

/// A finished run kept for comparison: its z(t), V ± its estimate, and every row of its
/// design as the panel shows it (label, unit, text), to list what differs.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinned {
    pub trace: Vec<(f64, f64)>,
    pub velocity: Option<f64>,
    pub error: Option<f64>,
    pub rows: Vec<(&'static str, &'static str, String)>,
}

impl Pinned {
    /// Whether this run's V differs from `other`'s by more than their two error estimates
    /// together; None without both velocities and both estimates.
    pub fn differs_from(&self, other: &Pinned) -> Option<bool> {
        let (a, b) = (self.velocity?, other.velocity?);
        let (ea, eb) = (self.error?, other.error?);
        Some((a - b).abs() > ea + eb)
    }
}

/// The time span of the z(t) chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Zoom {
    /// The whole protocol.
    All,
    /// The last four field periods reached (phase II's stroke and drift).
    LastPeriods,
    /// The last field period reached.
    LastPeriod,
}

impl Zoom {
    /// The next span of `z`.
    pub fn next(self) -> Zoom {
        match self {
            Zoom::All => Zoom::LastPeriods,
            Zoom::LastPeriods => Zoom::LastPeriod,
            Zoom::LastPeriod => Zoom::All,
        }
    }

    /// The periods shown, None for all.
    pub fn periods(self) -> Option<f64> {
        match self {
            Zoom::All => None,
            Zoom::LastPeriods => Some(4.0),
            Zoom::LastPeriod => Some(1.0),
        }
    }
}

/// What the keyboard is talking to.
#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    /// Moving through the parameters.
    Normal,
    /// Typing into the selected row; `backup` is its text before, for Esc.
    Editing { backup: String },
    /// The key map (page 0), then what the numbers mean (page 1).
    Help { page: usize },
    /// Choosing a preset to load.
    Picker {
        entries: Vec<PresetEntry>,
        selected: usize,
    },
    /// Typing the name to save the design under.
    Save { name: String },
    /// The frequency sweep dialog (its texts are [`App::sweep_setup`]).
    Sweep,
    /// The optimisation dialog (its texts are [`App::optimize_setup`]).
    Optimize,
    /// A yes/no question.
    Confirm(Question),
}

/// The questions the app asks before doing something it cannot undo.
#[derive(Clone, Debug, PartialEq)]
pub enum Question {
    /// Quit while a job is running?
    Quit,
    /// Cancel the running job and start a new one?
    Restart(Start),
    /// Overwrite the preset file of this name?
    Overwrite { name: String },
    /// Quit although `what` would be lost?
    QuitLosing { what: String },
    /// Load the preset at `path` over unsaved edits?
    Replace { path: PathBuf },
    /// Start a new run although the finished one was not exported?
    ReplaceResults,
}

impl Question {
    /// The question as shown.
    pub fn text(&self, presets_dir: &Path) -> String {
        match self {
            Question::Quit => "A run is active. Cancel it and quit?".into(),
            Question::Restart(Start::Run) => {
                "A job is running. Cancel it and start the new run?".into()
            }
            Question::Restart(Start::Sweep) => {
                "A job is running. Cancel it and start the sweep?".into()
            }
            Question::Restart(Start::Optimize) => {
                "A job is running. Cancel it and start the optimisation?".into()
            }
            Question::Overwrite { name } => format!(
                "'{}' exists. Overwrite it?",
                files::preset_path(presets_dir, name).display()
            ),
            Question::QuitLosing { what } => format!("Quit and lose {what}?"),
            Question::Replace { path } => format!(
                "Load '{}' and lose the unsaved edits (s saves them)?",
                path.display()
            ),
            Question::ReplaceResults => {
                "The last run was not exported (e exports it). Start a new run anyway?".into()
            }
        }
    }

    /// What declining the question leaves as it was, for the message that says so.
    fn declined(&self) -> &'static str {
        match self {
            Question::Quit | Question::QuitLosing { .. } => "not quitting",
            Question::Restart(_) | Question::ReplaceResults => "the current job and results kept",
            Question::Overwrite { .. } => "nothing saved",
            Question::Replace { .. } => "the edited design kept",
        }
    }
}

/// What a confirmed restart starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    Run,
    Sweep,
    Optimize,
}

/// Where a run is.
#[derive(Clone, Debug)]
pub enum RunState {
    /// Submitted; the model is being built.
    Starting,
    Running,
    Finished(RunTotals),
    Cancelled {
        time: f64,
    },
    Failed(String),
}

/// One run as the explorer shows it.
#[derive(Clone, Debug)]
pub struct RunView {
    pub id: u64,
    pub cancel: Arc<AtomicBool>,
    /// What the solver's current step is doing (the status line of a slow step).
    pub activity: Arc<StepActivity>,
    /// The run's Newton tolerance on the relative residual, shown beside it.
    pub tolerance: f64,
    /// The preset it runs.
    pub preset: SwimmerPreset,
    pub protocol: Protocol,
    pub state: RunState,
    pub planned_steps: usize,
    pub t_end: f64,
    pub body_length: f64,
    pub edges: Vec<[usize; 2]>,
    /// (y, z) of every node after the last step (mm).
    pub yz: Vec<[f64; 2]>,
    pub steps: Vec<TimeStepReport>,
    /// Wall time since the run started at each step (s), for steps/s and the ETA.
    pub wall: Vec<f64>,
    /// The swimming velocity fit so far (mm/s), once phase II has two periodic points.
    pub velocity: Option<f64>,
    /// The preliminary V of the coarse run before it (mm/s) and what that run was
    /// (`worker::preliminary_spec`), shown until the run's own fit exists.
    pub preliminary: Option<(f64, String)>,
    /// Its estimated error (mm/s) once the run has finished and the companion runs have
    /// given it, or why there is none; `None` while they run (or before the end).
    pub velocity_error: Option<Result<f64, String>>,
    /// When the mid-surface first passed through itself, if it has (no contact model).
    pub self_intersection: Option<SelfIntersection>,
    /// Whether its z(t) has been exported (`e`).
    pub exported: bool,
    /// When it was submitted: the status shows the time a slow first step has taken.
    pub started: Instant,
    /// When the last step arrived (or the run was submitted): a step slower than two
    /// seconds shows what it is doing.
    pub last_step_at: Instant,
}

impl RunView {
    /// Whether the worker is still on it.
    pub fn is_active(&self) -> bool {
        matches!(self.state, RunState::Starting | RunState::Running)
    }

    /// Steps per second over the last few steps.
    pub fn steps_per_s(&self) -> Option<f64> {
        let n = self.wall.len();
        if n < 2 {
            return None;
        }
        let k = (n - 1).min(RATE_WINDOW);
        let dt = self.wall[n - 1] - self.wall[n - 1 - k];
        (dt > 0.0).then(|| k as f64 / dt)
    }

    /// Seconds left at the current rate.
    pub fn eta_s(&self) -> Option<f64> {
        let left = self.planned_steps.saturating_sub(self.steps.len());
        self.steps_per_s().map(|r| left as f64 / r)
    }

    /// The tracked point's (t, z) (s, mm), from the flat start.
    pub fn trace(&self) -> Vec<(f64, f64)> {
        std::iter::once((0.0, 0.0))
            .chain(self.steps.iter().map(|s| (s.time, s.tracked[2])))
            .collect()
    }
}

/// A line of feedback under the panels.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// The whole explorer.
#[derive(Clone, Debug)]
pub struct App {
    pub form: Form,
    /// The selected row of the panel.
    pub selected: usize,
    pub mode: Mode,
    pub run: Option<RunView>,
    /// The (t, z) of the run before, drawn faintly under the current one.
    pub previous: Option<Vec<(f64, f64)>>,
    pub sweep: Option<SweepView>,
    pub sweep_setup: SweepSetup,
    /// The last optimisation, and its dialog as last typed (made from the panel when first
    /// opened).
    pub optimize: Option<OptimizeView>,
    pub optimize_setup: Option<OptimizeSetup>,
    pub chart: ChartKind,
    pub message: Option<Message>,
    pub presets_dir: PathBuf,
    pub output_dir: PathBuf,
    /// Work for the event loop.
    pub effects: Vec<Effect>,
    pub quit: bool,
    /// Draw in ASCII only (`tui::ascii`): a terminal without UTF-8.
    pub ascii: bool,
    /// How much of z(t) the chart shows (`z` cycles).
    pub zoom: Zoom,
    /// The chart over the whole body of the screen (`f` toggles).
    pub full_chart: bool,
    /// Finished runs pinned for comparison (`p` pins, `x` clears), at most [`MAX_PINS`].
    pub pinned: Vec<Pinned>,
    next_id: u64,
}

impl App {
    /// The explorer on `form`, reading presets from `presets_dir` and exporting to
    /// `output_dir`.
    pub fn new(form: Form, presets_dir: PathBuf, output_dir: PathBuf) -> App {
        App {
            form,
            selected: 0,
            mode: Mode::Normal,
            run: None,
            previous: None,
            sweep: None,
            sweep_setup: SweepSetup::default(),
            optimize: None,
            optimize_setup: None,
            chart: ChartKind::Trace,
            message: None,
            presets_dir,
            output_dir,
            effects: Vec::new(),
            quit: false,
            ascii: false,
            zoom: Zoom::All,
            full_chart: false,
            pinned: Vec::new(),
            next_id: 1,
        }
    }

    /// Whether a job is running.
    pub fn is_busy(&self) -> bool {
        self.run.as_ref().is_some_and(RunView::is_active)
            || self.sweep.as_ref().is_some_and(SweepView::is_active)
            || self.optimize.as_ref().is_some_and(OptimizeView::is_active)
    }

    fn info(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            text: text.into(),
            error: false,
        });
    }

    fn error(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            text: text.into(),
            error: true,
        });
    }

    /// Handles one key press.
    pub fn on_key(&mut self, key: KeyEvent) {
        if key.kind == KeyEventKind::Release {
            return;
        }
        let texts: Vec<String> = self.form.rows.iter().map(|r| r.text.clone()).collect();
        self.dispatch(key);
        // an error (a refused design, a failed run) is stale once an edit leaves the design
        // valid: the row errors say what is still wrong
        let changed = self.form.rows.iter().zip(&texts).any(|(r, t)| &r.text != t);
        if changed && self.form.is_valid() && self.message.as_ref().is_some_and(|m| m.error) {
            self.message = None;
        }
    }

    fn dispatch(&mut self, key: KeyEvent) {
        let ctrl_c =
            key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c');
        match self.mode.clone() {
            _ if ctrl_c => self.ask_quit(),
            Mode::Normal => self.key_normal(key.code),
            Mode::Editing { backup } => self.key_editing(key.code, backup),
            Mode::Help { page: 0 } if matches!(key.code, KeyCode::Char('?') | KeyCode::F(1)) => {
                self.mode = Mode::Help { page: 1 }
            }
            Mode::Help { .. } => self.mode = Mode::Normal,
            Mode::Picker { entries, selected } => self.key_picker(key.code, entries, selected),
            Mode::Save { name } => self.key_save(key.code, name),
            Mode::Sweep => self.key_sweep(key.code),
            Mode::Optimize => self.key_optimize(key.code),
            Mode::Confirm(q) => self.key_confirm(key.code, q),
        }
    }

    fn key_normal(&mut self, code: KeyCode) {
        let rows = self.form.rows.len();
        match code {
            KeyCode::Up | KeyCode::Char('k') => self.selected = self.selected.saturating_sub(1),
            KeyCode::Down | KeyCode::Char('j') => self.selected = (self.selected + 1).min(rows - 1),
            KeyCode::PageUp => self.selected = self.selected.saturating_sub(10),
            KeyCode::PageDown => self.selected = (self.selected + 10).min(rows - 1),
            KeyCode::Home => self.selected = 0,
            KeyCode::End => self.selected = rows - 1,
            KeyCode::Enter | KeyCode::Char(' ') | KeyCode::Left | KeyCode::Right => {
                self.activate_row(code == KeyCode::Enter)
            }
            KeyCode::Backspace => self.begin_edit(None, true),
            KeyCode::Char(c) if c.is_ascii_digit() || matches!(c, '.' | '-' | '+') => {
                self.begin_edit(Some(c), false)
            }
            KeyCode::Char('u') => {
                self.form.revert(self.selected);
                self.info("reverted to the loaded value");
            }
            KeyCode::Char('r') => self.request_run(),
            KeyCode::Esc | KeyCode::Char('c') => self.cancel_run(),
            KeyCode::Char('e') => match self.chart {
                ChartKind::Trace => self.export_trace(),
                ChartKind::Sweep => self.export_sweep(),
                ChartKind::Optimize => self.error(
                    "the optimisation is not exported from here: `magswim optimize` writes its \
                     history, best.toml and plot (b takes the best design into the panel, s saves it)",
                ),
            },
            KeyCode::Char('w') => {
                self.sweep_setup.fresh = true;
                self.mode = Mode::Sweep;
                if self.is_busy() {
                    self.info(
                        "a job is running: Enter in the sweep dialog asks before cancelling it",
                    );
                }
            }
            KeyCode::Char('v') => self.chart = self.chart.next(),
            KeyCode::Char('O') => {
                if self.optimize_setup.is_none() {
                    self.optimize_setup = Some(OptimizeSetup::new(&self.form));
                }
                self.mode = Mode::Optimize;
                if self.is_busy() {
                    self.info(
                        "a job is running: Enter in the optimisation dialog asks before \
                         cancelling it",
                    );
                }
            }
            KeyCode::Char('b') => self.take_best(),
            KeyCode::Char('o') | KeyCode::Char('l') => self.open_picker(),
            KeyCode::Char('s') => {
                self.mode = Mode::Save {
                    name: self.suggested_name(),
                }
            }
            KeyCode::Char('?') | KeyCode::F(1) => self.mode = Mode::Help { page: 0 },
            KeyCode::Char('z') => {
                self.zoom = self.zoom.next();
                self.info(match self.zoom.periods() {
                    None => "z(t): the whole protocol".to_string(),
                    Some(n) => format!("z(t): the last {n} field period(s) reached"),
                });
            }
            KeyCode::Char('f') => self.full_chart = !self.full_chart,
            KeyCode::Char('p') => self.pin_run(),
            KeyCode::Char('x') => {
                let n = self.pinned.len();
                self.pinned.clear();
                self.info(format!("{n} pinned run(s) cleared"));
            }
            KeyCode::Char('q') => self.ask_quit(),
            _ => {}
        }
    }

    /// Enter / Space on a row: toggle a switch, or start editing a number.
    fn activate_row(&mut self, enter: bool) {
        let Some(row) = self.form.rows.get(self.selected) else {
            return;
        };
        if !row.enabled {
            self.error(format!(
                "{} is not used by this preset (its body comes from a mesh file or its protocol is custom)",
                row.def.field.label
            ));
            return;
        }
        if self.form.cycle(self.selected) {
            return;
        }
        if enter {
            self.begin_edit(None, false);
        }
    }

    /// Starts typing into the selected row: appending, or replacing it by `first`.
    fn begin_edit(&mut self, first: Option<char>, backspace: bool) {
        let Some(row) = self.form.rows.get(self.selected) else {
            return;
        };
        if !row.enabled || matches!(row.def.kind, Kind::Bool | Kind::Choice(_)) {
            return;
        }
        let backup = row.text.clone();
        let mut text = match first {
            Some(c) => c.to_string(),
            None => backup.clone(),
        };
        if backspace {
            text.pop();
        }
        self.form.set_text(self.selected, text);
        self.mode = Mode::Editing { backup };
    }

    fn key_editing(&mut self, code: KeyCode, backup: String) {
        let i = self.selected;
        let mut text = self.form.rows[i].text.clone();
        match code {
            KeyCode::Char(c) => {
                text.push(c);
                self.form.set_text(i, text);
            }
            KeyCode::Backspace => {
                text.pop();
                self.form.set_text(i, text);
            }
            KeyCode::Enter => self.mode = Mode::Normal,
            KeyCode::Esc => {
                self.form.set_text(i, backup);
                self.mode = Mode::Normal;
            }
            KeyCode::Up | KeyCode::Down => {
                self.mode = Mode::Normal;
                self.key_normal(code);
            }
            _ => {}
        }
    }

    fn key_picker(&mut self, code: KeyCode, entries: Vec<PresetEntry>, selected: usize) {
        let last = entries.len().saturating_sub(1);
        match code {
            KeyCode::Up | KeyCode::Char('k') => {
                self.mode = Mode::Picker {
                    entries,
                    selected: selected.saturating_sub(1),
                }
            }
            KeyCode::Down | KeyCode::Char('j') => {
                self.mode = Mode::Picker {
                    entries,
                    selected: (selected + 1).min(last),
                }
            }
            KeyCode::Enter => {
                self.mode = Mode::Normal;
                if let Some(e) = entries.get(selected) {
                    let path = e.path.clone();
                    if self.form.is_edited() {
                        self.mode = Mode::Confirm(Question::Replace { path });
                    } else {
                        self.load_preset(&path);
                    }
                }
            }
            KeyCode::Esc | KeyCode::Char('q') => self.mode = Mode::Normal,
            _ => self.mode = Mode::Picker { entries, selected },
        }
    }

    fn key_save(&mut self, code: KeyCode, mut name: String) {
        match code {
            KeyCode::Char(c) => {
                name.push(c);
                self.mode = Mode::Save { name };
            }
            KeyCode::Backspace => {
                name.pop();
                self.mode = Mode::Save { name };
            }
            KeyCode::Enter => self.save(&name, false),
            KeyCode::Esc => self.mode = Mode::Normal,
            _ => self.mode = Mode::Save { name },
        }
    }

    fn key_confirm(&mut self, code: KeyCode, q: Question) {
        let yes = matches!(
            code,
            KeyCode::Char('y') | KeyCode::Char('Y') | KeyCode::Enter
        );
        let no = matches!(code, KeyCode::Char('n') | KeyCode::Char('N') | KeyCode::Esc);
        if !(yes || no) {
            return;
        }
        self.mode = Mode::Normal;
        if no {
            self.info(format!("nothing done: {}", q.declined()));
            return;
        }
        match q {
            Question::Quit | Question::QuitLosing { .. } => {
                self.cancel_run();
                self.quit = true;
            }
            Question::Replace { path } => self.load_preset(&path),
            Question::ReplaceResults => self.start_run(),
            Question::Restart(start) => {
                self.cancel_run();
                match start {
                    Start::Run => self.start_run(),
                    Start::Sweep => self.start_sweep(),
                    Start::Optimize => self.start_optimize(),
                }
            }
            Question::Overwrite { name } => self.save(&name, true),
        }
    }

    fn ask_quit(&mut self) {
        if self.is_busy() {
            self.mode = Mode::Confirm(Question::Quit);
        } else if let Some(what) = self.work_at_risk() {
            self.mode = Mode::Confirm(Question::QuitLosing { what });
        } else {
            self.quit = true;
        }
    }

    /// `p`: pins the finished run for comparison (the oldest pin goes beyond [`MAX_PINS`]).
    fn pin_run(&mut self) {
        let Some(run) = self.run.as_ref() else {
            self.error("nothing to pin: run the design first (r)");
            return;
        };
        let RunState::Finished(totals) = &run.state else {
            self.error("only a finished run can be pinned (wait for ✓ done)");
            return;
        };
        let form = Form::new(run.preset.clone(), None);
        let pin = Pinned {
            trace: run.trace(),
            velocity: totals.velocity.as_ref().map(|v| v.mm_per_s),
            error: run.velocity_error.clone().and_then(Result::ok),
            rows: form
                .rows
                .iter()
                .map(|r| (r.def.field.label, r.def.field.unit, r.text.clone()))
                .collect(),
        };
        if self.pinned.len() == MAX_PINS {
            self.pinned.remove(0);
        }
        self.pinned.push(pin);
        self.info(format!(
            "pinned as run {} of {} (f shows the comparison, x clears the pins)",
            self.pinned.len(),
            MAX_PINS
        ));
    }

    /// What quitting now would lose: unsaved edits, a finished run not exported.
    pub fn work_at_risk(&self) -> Option<String> {
        let mut lost = Vec::new();
        if self.form.is_edited() {
            lost.push("the unsaved edits (s saves them)");
        }
        if self.unexported_results() {
            lost.push("the last run's results (e exports them)");
        }
        (!lost.is_empty()).then(|| lost.join(" and "))
    }

    /// Whether the last run ended with a trace worth keeping that was not exported.
    fn unexported_results(&self) -> bool {
        self.run.as_ref().is_some_and(|r| {
            !r.exported
                && r.steps.len() > 1
                && matches!(r.state, RunState::Finished(_) | RunState::Cancelled { .. })
        })
    }

    /// `r`: runs the design, asking first when a run is active.
    pub fn request_run(&mut self) {
        if let Err(e) = &self.form.candidate {
            let e = e.clone();
            self.error(format!("cannot run: {e}"));
            return;
        }
        if self.is_busy() {
            self.mode = Mode::Confirm(Question::Restart(Start::Run));
            return;
        }
        if self.unexported_results() {
            self.mode = Mode::Confirm(Question::ReplaceResults);
            return;
        }
        self.start_run();
    }

    fn key_sweep(&mut self, code: KeyCode) {
        let setup = &mut self.sweep_setup;
        let i = setup.selected;
        match code {
            KeyCode::Up => {
                setup.selected = i.saturating_sub(1);
                setup.fresh = true;
            }
            KeyCode::Down | KeyCode::Tab => {
                setup.selected = (i + 1) % SWEEP_FIELDS.len();
                setup.fresh = true;
            }
            KeyCode::Char(c) => {
                if setup.fresh {
                    setup.texts[i].clear();
                }
                setup.fresh = false;
                setup.texts[i].push(c);
            }
            KeyCode::Backspace => {
                setup.fresh = false;
                setup.texts[i].pop();
            }
            KeyCode::Enter => self.request_sweep(),
            KeyCode::Esc => self.mode = Mode::Normal,
            _ => {}
        }
    }

    /// Enter in the sweep dialog: starts the sweep (asking when a job is running).
    pub fn request_sweep(&mut self) {
        let design = match &self.form.candidate {
            Ok(p) => p,
            Err(e) => {
                let e = e.clone();
                self.error(format!("cannot sweep: {e}"));
                return;
            }
        };
        if let Err(e) = self.sweep_setup.parse(design.time.skip_periods) {
            self.error(e);
            return;
        }
        self.mode = Mode::Normal;
        if self.is_busy() {
            self.mode = Mode::Confirm(Question::Restart(Start::Sweep));
            return;
        }
        self.start_sweep();
    }

    fn start_sweep(&mut self) {
        let Ok(preset) = self.form.candidate.clone() else {
            return;
        };
        let Ok(sweep) = self.sweep_setup.parse(preset.time.skip_periods) else {
            return;
        };
        let id = self.next_id;
        self.next_id += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        let stamp = crate::output::timestamp::utc_timestamp(std::time::SystemTime::now());
        let out = unique_dir(
            &self
                .output_dir
                .join(&preset.name)
                .join(format!("sweep-{stamp}")),
        );
        let progress = Arc::new(PointsProgress::new(sweep.count));
        self.sweep = Some(SweepView {
            id,
            cancel: cancel.clone(),
            progress: progress.clone(),
            name: preset.name.clone(),
            sweep: sweep.clone(),
            points: Vec::new(),
            state: SweepState::Running,
            started: Instant::now(),
        });
        self.chart = ChartKind::Sweep;
        self.info(format!(
            "sweep of {} frequencies started (Esc or c cancels; v switches the chart)",
            sweep.count
        ));
        self.effects.push(Effect::Submit(Job {
            id,
            cancel,
            activity: Default::default(),
            kind: JobKind::Sweep {
                preset: Box::new(preset),
                base: self.base_dir(),
                sweep,
                out,
                progress,
            },
        }));
    }

    /// The directory a Gmsh body's mesh path is relative to.
    fn base_dir(&self) -> PathBuf {
        self.form
            .source
            .as_deref()
            .and_then(Path::parent)
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// `e` on the sweep chart: writes the sweep's points so far.
    pub fn export_sweep(&mut self) {
        let Some(sw) = self.sweep.as_ref().filter(|s| !s.points.is_empty()) else {
            self.error("no sweep points yet: start a sweep (w)");
            return;
        };
        let stamp = crate::output::timestamp::utc_timestamp(std::time::SystemTime::now());
        let dir = unique_dir(
            &self
                .output_dir
                .join(&sw.name)
                .join(format!("sweep-{stamp}")),
        );
        let effect = Effect::ExportSweep {
            dir: dir.clone(),
            name: sw.name.clone(),
            points: sw.points.clone(),
            periods: sw.sweep.periods,
        };
        self.info(format!("exporting to {} …", dir.display()));
        self.effects.push(effect);
    }

    fn start_run(&mut self) {
        let Ok(preset) = self.form.candidate.clone() else {
            return;
        };
        if let Some(old) = &self.run {
            if old.steps.len() > 1 {
                self.previous = Some(old.trace());
            }
        }
        let id = self.next_id;
        self.next_id += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        let activity = Arc::new(StepActivity::default());
        let base = self.base_dir();
        let spec = preset.to_swimmer_spec();
        self.run = Some(RunView {
            id,
            cancel: cancel.clone(),
            activity: activity.clone(),
            tolerance: spec.newton.tol_residual,
            protocol: spec.protocol.clone(),
            preset: preset.clone(),
            state: RunState::Starting,
            planned_steps: spec.planned_steps(),
            t_end: spec.protocol.duration(),
            body_length: 0.0,
            edges: Vec::new(),
            yz: Vec::new(),
            steps: Vec::new(),
            wall: Vec::new(),
            velocity: None,
            preliminary: None,
            velocity_error: None,
            self_intersection: None,
            exported: false,
            started: Instant::now(),
            last_step_at: Instant::now(),
        });
        self.effects.push(Effect::Submit(Job {
            id,
            cancel,
            activity,
            kind: JobKind::Run {
                preset: Box::new(preset),
                base,
            },
        }));
        self.chart = ChartKind::Trace;
        self.info("run started (Esc or c cancels)");
    }

    /// `Esc` / `c`: asks the running job to stop (it stops within one time step).
    pub fn cancel_run(&mut self) {
        let mut any = false;
        if let Some(run) = self.run.as_ref().filter(|r| r.is_active()) {
            run.cancel.store(true, Ordering::Relaxed);
            any = true;
        }
        if let Some(sweep) = self.sweep.as_ref().filter(|s| s.is_active()) {
            sweep.cancel.store(true, Ordering::Relaxed);
            any = true;
        }
        if let Some(o) = self.optimize.as_ref().filter(|o| o.is_active()) {
            o.cancel.store(true, Ordering::Relaxed);
            any = true;
        }
        if any {
            self.info("cancelling…");
        } else {
            self.message = None;
        }
    }

    /// Handles a message from the worker; messages of a replaced job are dropped.
    pub fn on_worker(&mut self, msg: WorkerMsg) {
        if self.sweep.as_ref().is_some_and(|s| s.id == msg.id()) {
            self.on_sweep(msg);
            return;
        }
        if self.optimize.as_ref().is_some_and(|o| o.id == msg.id()) {
            self.on_optimize(msg);
            return;
        }
        let Some(run) = self.run.as_mut().filter(|r| r.id == msg.id()) else {
            return;
        };
        match msg {
            WorkerMsg::Started {
                edges,
                planned_steps,
                t_end,
                body_length,
                ..
            } => {
                run.edges = edges;
                run.planned_steps = planned_steps;
                run.t_end = t_end;
                run.body_length = body_length;
                run.state = RunState::Running;
            }
            WorkerMsg::Step {
                report, yz, wall, ..
            } => {
                run.steps.push(report);
                run.wall.push(wall);
                run.last_step_at = Instant::now();
                run.yz = yz;
                let skip = run.preset.time.skip_periods;
                run.velocity =
                    swimming_velocity(&run.steps, &run.protocol, skip).map(|v| v.mm_per_s);
            }
            WorkerMsg::Preliminary {
                velocity,
                how,
                wall,
                ..
            } => {
                if let Some(v) = velocity {
                    let text = format!(
                        "preliminary V ≈ {v:.3} mm/s ({how}, {wall:.1} s); the full run follows"
                    );
                    run.preliminary = Some((v, how));
                    self.info(text);
                }
            }
            WorkerMsg::SelfIntersection { record, .. } => {
                if run.self_intersection.is_none() {
                    let text = format!("warning: {}", record.warning());
                    run.self_intersection = Some(record);
                    self.error(text);
                } else {
                    run.self_intersection = Some(record);
                }
            }
            WorkerMsg::Finished { totals, .. } => {
                let text = match &totals.velocity {
                    Some(v) => format!(
                        "finished: V = {:.4} mm/s over {} steps ({:.1} s)",
                        v.mm_per_s, totals.steps, totals.wall_time_s
                    ),
                    None => format!(
                        "finished: {} steps ({:.1} s); too few periods for a velocity",
                        totals.steps, totals.wall_time_s
                    ),
                };
                run.velocity = totals.velocity.as_ref().map(|v| v.mm_per_s);
                run.state = RunState::Finished(totals);
                match &run.self_intersection {
                    // the warning matters more than the velocity it invalidates
                    Some(si) => {
                        let warning = format!("{text} · warning: {}", si.warning());
                        self.error(warning);
                    }
                    None => self.info(text),
                }
            }
            WorkerMsg::VelocityError { estimate, .. } => {
                let text = match (&estimate, run.velocity) {
                    (Ok(e), Some(v)) => format!(
                        "V = {v:.4} ± {} mm/s (error estimated by companion runs at 2Δt, \
                         4Δt and half the arm cells along and across)",
                        crate::output::error_text(*e)
                    ),
                    (Err(why), _) => format!("no error estimate for V: {why}"),
                    _ => String::new(),
                };
                run.velocity_error = Some(estimate);
                if run.self_intersection.is_none() && !text.is_empty() {
                    self.info(text);
                }
            }
            WorkerMsg::Cancelled { time, .. } => {
                run.state = RunState::Cancelled { time };
                self.info(format!("cancelled at t = {time:.4} s"));
            }
            WorkerMsg::Failed { message, .. } => {
                run.state = RunState::Failed(message.clone());
                self.error(format!("run failed: {message}"));
            }
            WorkerMsg::SweepPoint { .. }
            | WorkerMsg::SweepDone { .. }
            | WorkerMsg::OptimizeEvaluation { .. }
            | WorkerMsg::OptimizeOutcome { .. } => {}
        }
    }

    fn on_optimize(&mut self, msg: WorkerMsg) {
        let Some(o) = self.optimize.as_mut() else {
            return;
        };
        match msg {
            WorkerMsg::OptimizeEvaluation { .. } => o.evaluations += 1,
            WorkerMsg::OptimizeOutcome { outcome, done, .. } => {
                o.evaluations = o.evaluations.max(outcome.evaluations.len());
                o.outcome = Some(*outcome);
                if done {
                    o.state = OptimizeState::Done;
                    let text = match o.best() {
                        Some((_, best, e)) => format!(
                            "optimisation done: best {} = {best:.5} ± {} {} (b takes it into \
                             the panel)",
                            o.problem.objective.as_str(),
                            e.map_or_else(|| "?".into(), crate::output::error_text),
                            o.problem.objective.unit()
                        ),
                        None => "optimisation done: no feasible design".to_string(),
                    };
                    self.info(text);
                }
            }
            WorkerMsg::Cancelled { .. } => {
                o.state = OptimizeState::Cancelled;
                self.info("optimisation cancelled (b still takes its best design so far)");
            }
            WorkerMsg::Failed { message, .. } => {
                o.state = OptimizeState::Failed(message.clone());
                self.error(format!("optimisation failed: {message}"));
            }
            _ => {}
        }
    }

    fn key_optimize(&mut self, code: KeyCode) {
        let Some(setup) = self.optimize_setup.as_mut() else {
            self.mode = Mode::Normal;
            return;
        };
        let n = setup.lines();
        let on_rows = setup.selected < setup.rows.len();
        match code {
            KeyCode::Up => {
                setup.selected = setup.selected.saturating_sub(1);
                setup.fresh = true;
            }
            KeyCode::Down => {
                setup.selected = (setup.selected + 1).min(n - 1);
                setup.fresh = true;
            }
            KeyCode::Tab | KeyCode::Left | KeyCode::Right if on_rows => {
                setup.column = match setup.column {
                    Column::Lower => Column::Upper,
                    Column::Upper => Column::Lower,
                };
                setup.fresh = true;
            }
            KeyCode::Left | KeyCode::Right | KeyCode::Char(' ')
                if setup.selected == setup.rows.len() =>
            {
                setup.cycle_objective(code != KeyCode::Left)
            }
            KeyCode::Char(' ') if on_rows => {
                let row = &mut setup.rows[setup.selected];
                row.on = !row.on;
            }
            KeyCode::Char(c) if c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e') => {
                let fresh = setup.fresh;
                if let Some(text) = setup.text_mut() {
                    if fresh {
                        text.clear();
                    }
                    text.push(c);
                    setup.fresh = false;
                }
            }
            KeyCode::Backspace => {
                setup.fresh = false;
                if let Some(text) = setup.text_mut() {
                    text.pop();
                }
            }
            KeyCode::Enter => self.request_optimize(),
            KeyCode::Esc => self.mode = Mode::Normal,
            _ => {}
        }
    }

    /// Enter in the optimisation dialog: starts the search (asking when a job is running).
    pub fn request_optimize(&mut self) {
        if let Err(e) = &self.form.candidate {
            let e = e.clone();
            self.error(format!("cannot optimise: {e}"));
            return;
        }
        let Some(setup) = &self.optimize_setup else {
            return;
        };
        if let Err(e) = setup.problem() {
            self.error(e);
            return;
        }
        self.mode = Mode::Normal;
        if self.is_busy() {
            self.mode = Mode::Confirm(Question::Restart(Start::Optimize));
            return;
        }
        self.start_optimize();
    }

    fn start_optimize(&mut self) {
        let Ok(preset) = self.form.candidate.clone() else {
            return;
        };
        let Some(Ok((problem, budget))) = self.optimize_setup.as_ref().map(|s| s.problem()) else {
            return;
        };
        let id = self.next_id;
        self.next_id += 1;
        let cancel = Arc::new(AtomicBool::new(false));
        self.info(format!(
            "optimising {} over {} fields, {budget} evaluations (Esc or c cancels; b takes the \
             best so far into the panel)",
            problem.objective.as_str(),
            problem.parameters.len()
        ));
        self.optimize = Some(OptimizeView {
            id,
            cancel: cancel.clone(),
            problem: problem.clone(),
            budget,
            outcome: None,
            evaluations: 0,
            state: OptimizeState::Running,
            started: Instant::now(),
        });
        self.chart = ChartKind::Optimize;
        self.effects.push(Effect::Submit(Job {
            id,
            cancel,
            activity: Default::default(),
            kind: JobKind::Optimize {
                preset: Box::new(preset),
                base: self.base_dir(),
                problem: Box::new(problem),
                budget,
            },
        }));
    }

    /// `b`: the optimisation's best design so far into the panel (its varied rows set; the
    /// design is then edited, and `s` saves it).
    pub fn take_best(&mut self) {
        let Some(o) = &self.optimize else {
            self.error("no optimisation yet: O sets one up");
            return;
        };
        let Some((values, objective, _)) = o.best() else {
            self.error("the optimisation has no feasible design yet");
            return;
        };
        let mut set = Vec::new();
        for (p, v) in o.problem.parameters.iter().zip(values.to_vec()) {
            if let Some(i) = self.form.index_of(&p.key) {
                let text = format!("{v}");
                self.form.set_text(i, text.clone());
                set.push(format!("{} = {text}", self.form.rows[i].def.field.label));
            }
        }
        let what = o.problem.objective.as_str();
        self.info(format!(
            "best design taken into the panel ({what} {objective:.5}): {}",
            set.join(", ")
        ));
    }

    fn on_sweep(&mut self, msg: WorkerMsg) {
        let Some(sw) = self.sweep.as_mut() else {
            return;
        };
        match msg {
            WorkerMsg::SweepPoint { point, .. } => {
                let at = sw.points.partition_point(|p| omega(p) < omega(&point));
                sw.points.insert(at, *point);
            }
            WorkerMsg::SweepDone { points, files, .. } => {
                sw.points = points;
                let text = match &files {
                    Ok(f) => format!("sweep done: {}, {}", f.png.display(), f.csv.display()),
                    Err(e) => format!("sweep done, but its files were not written: {e}"),
                };
                let failed = files.is_err();
                sw.state = SweepState::Done(files);
                if failed {
                    self.error(text);
                } else {
                    self.info(text);
                }
            }
            WorkerMsg::Cancelled { .. } => {
                let n = sw.points.len();
                sw.state = SweepState::Cancelled;
                self.info(format!("sweep cancelled after {n} points (e exports them)"));
            }
            WorkerMsg::Failed { message, .. } => {
                sw.state = SweepState::Failed(message.clone());
                self.error(format!("sweep failed: {message}"));
            }
            _ => {}
        }
    }

    /// `e`: writes the current run's z(t) as PNG and CSV under the output directory.
    pub fn export_trace(&mut self) {
        let Some(run) = self.run.as_ref().filter(|r| !r.steps.is_empty()) else {
            self.error("nothing to export yet: run the design first (r)");
            return;
        };
        let velocity = match &run.state {
            RunState::Finished(t) => t.velocity.clone(),
            _ => swimming_velocity(&run.steps, &run.protocol, run.preset.time.skip_periods),
        };
        let per_period = match &velocity {
            Some(v) if run.body_length > 0.0 => {
                let spec = run.preset.to_swimmer_spec();
                spec.body_lengths_per_period(v.mm_per_s, run.body_length)
            }
            _ => None,
        };
        let stamp = crate::output::timestamp::utc_timestamp(std::time::SystemTime::now());
        let name = run.preset.name.clone();
        let export = TraceExport {
            dir: unique_dir(
                &self
                    .output_dir
                    .join(&name)
                    .join(format!("explorer-{stamp}")),
            ),
            name,
            steps: run.steps.clone(),
            previous: self.previous.clone(),
            velocity,
            velocity_error: run.velocity_error.clone().and_then(Result::ok),
            boundaries: run.preset.protocol.phase_boundaries(),
            body_lengths_per_period: per_period,
        };
        self.info(format!("exporting to {} …", export.dir.display()));
        self.effects.push(Effect::ExportTrace(Box::new(export)));
    }

    /// The result of an export.
    pub fn on_exported(&mut self, result: Result<Vec<PathBuf>, String>) {
        match result {
            Ok(paths) => {
                if let Some(run) = self.run.as_mut() {
                    run.exported = true;
                }
                let list: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
                self.info(format!("exported: {}", list.join(", ")));
            }
            Err(e) => self.error(format!("export failed: {e}")),
        }
    }

    fn open_picker(&mut self) {
        match files::list_presets(&self.presets_dir) {
            Ok(entries) if entries.is_empty() => {
                self.error(format!("no presets in '{}'", self.presets_dir.display()))
            }
            Ok(entries) => {
                let selected = entries
                    .iter()
                    .position(|e| e.name == self.form.base.name)
                    .unwrap_or(0);
                self.mode = Mode::Picker { entries, selected };
            }
            Err(e) => self.error(e),
        }
    }

    /// Replaces the design by the preset at `path` (an error keeps the current one).
    pub fn load_preset(&mut self, path: &Path) {
        match files::load_swimmer(path) {
            Ok(p) => {
                let name = p.name.clone();
                self.form = Form::new(p, Some(path.to_path_buf()));
                self.selected = self.selected.min(self.form.rows.len() - 1);
                self.info(format!("loaded '{name}' from {}", path.display()));
            }
            Err(e) => self.error(format!("cannot load: {e}")),
        }
    }

    /// The name `s` offers: the loaded one for an unedited design, else the first of
    /// `<name>-2`, `<name>-3`, … without a preset file, so that saving an edit does not
    /// overwrite the preset it came from unless asked to.
    fn suggested_name(&self) -> String {
        let base = &self.form.base.name;
        if !self.form.is_edited() {
            return base.clone();
        }
        let stem = match base.rsplit_once('-') {
            Some((stem, n)) if n.parse::<u32>().is_ok() => stem,
            _ => base.as_str(),
        };
        (2..1000)
            .map(|n| format!("{stem}-{n}"))
            .find(|name| !files::preset_path(&self.presets_dir, name).exists())
            .unwrap_or_else(|| base.clone())
    }

    /// Saves the design as `name` (asking before overwriting unless `overwrite`).
    pub fn save(&mut self, name: &str, overwrite: bool) {
        let preset = match &self.form.candidate {
            Ok(p) => {
                let mut p = p.clone();
                p.description = self.form.edited_description();
                p
            }
            Err(e) => {
                let e = e.clone();
                self.mode = Mode::Normal;
                self.error(format!("cannot save: {e}"));
                return;
            }
        };
        if let Err(e) = files::check_name(name) {
            self.mode = Mode::Save { name: name.into() };
            self.error(e);
            return;
        }
        let path = files::preset_path(&self.presets_dir, name);
        if path.exists() && !overwrite {
            self.mode = Mode::Confirm(Question::Overwrite { name: name.into() });
            return;
        }
        self.mode = Mode::Normal;
        match files::save_preset(&self.presets_dir, name, &preset, overwrite) {
            Ok((path, saved)) => {
                self.form = Form::new(saved, Some(path.clone()));
                self.info(format!(
                    "saved {} (run it headless: magswim run {})",
                    path.display(),
                    path.display()
                ));
            }
            Err(e) => self.error(format!("cannot save: {e}")),
        }
    }
}

/// `dir`, or `dir-2`, `dir-3`, … if it exists.
fn unique_dir(dir: &Path) -> PathBuf {
    let mut out = dir.to_path_buf();
    let mut n = 2;
    while out.exists() {
        out = PathBuf::from(format!("{}-{n}", dir.display()));
        n += 1;
    }
    out
}
