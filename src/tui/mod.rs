//! The interactive design explorer (`magswim`, `magswim tui [PRESET]`): edit a swimmer,
//! run it in the background, watch z(t) and the deforming shape, keep what you found.
//!
//! One event enum and one receiver: a thread reads the terminal, the worker
//! ([`worker`]) streams the solver's progress, export threads report their files; the main
//! thread owns the state ([`app::App`]) and the terminal, and draws ([`view::render`], a
//! pure function of the state) at most [`FRAME`] apart and only when something changed.
//! The loop is generic over the ratatui backend, so whole screens are tested on
//! `TestBackend`.

pub mod app;
pub mod ascii;
pub mod files;
pub mod form;
pub mod optimize;
pub mod view;
pub mod worker;

use app::{App, Effect};
use ratatui::backend::Backend;
use ratatui::crossterm::event::{self, Event as TermEvent, KeyEventKind};
use ratatui::Terminal;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

/// The shortest time between two redraws (about 30 frames per second).
pub const FRAME: Duration = Duration::from_millis(33);
/// How often the screen refreshes while nothing happens but a run is active.
const IDLE_REFRESH: Duration = Duration::from_millis(500);

/// The default preset the explorer opens on: the paper's protocol A.
pub const DEFAULT_PRESET: &str = include_str!("../../presets/paper-protocol-a.toml");

/// Everything the main loop reacts to.
#[derive(Debug)]
pub enum Event {
    /// A terminal event (keys, resizes).
    Terminal(TermEvent),
    /// A message from the worker.
    Worker(worker::WorkerMsg),
    /// An export finished: its files, or why it failed.
    Exported(Result<Vec<PathBuf>, String>),
}

/// Why the explorer could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    #[error("the explorer needs an interactive terminal (stdin and stdout must be a TTY); run a preset headless with `magswim run PRESET`")]
    NotATerminal,
    #[error("cannot open the preset: {0}")]
    Preset(String),
    #[error("TERM=dumb: the explorer needs a terminal that can move its cursor and redraw; run a preset headless with `magswim run PRESET`")]
    DumbTerminal,
    #[error("terminal error: {0}")]
    Io(#[from] std::io::Error),
}

/// Measured by the loop: how long key presses waited for their frame, how often it drew.
#[derive(Clone, Debug, Default)]
pub struct LoopStats {
    /// Key press received → the frame showing it drawn (s), one per key press.
    pub key_latency_s: Vec<f64>,
    pub frames: usize,
    pub events: usize,
}

impl LoopStats {
    /// `count, mean, max` of the key latencies in ms, and the frame count, as one line.
    pub fn summary(&self, wall_s: f64, cpu_s: Option<f64>) -> String {
        let mut sorted = self.key_latency_s.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let max = sorted.last().copied().unwrap_or(0.0);
        let p99 = sorted
            .get((n * 99 / 100).min(n.saturating_sub(1)))
            .copied()
            .unwrap_or(0.0);
        let mean = sorted.iter().sum::<f64>() / n.max(1) as f64;
        let cpu = cpu_s.map_or_else(|| "unknown".into(), |c| format!("{c:.2} s"));
        format!(
            "keys {n}, key-to-frame latency mean {:.1} ms p99 {:.1} ms max {:.1} ms; frames {} \
             in {wall_s:.1} s ({:.1}/s); events {}; UI thread CPU {cpu}",
            mean * 1e3,
            p99 * 1e3,
            max * 1e3,
            self.frames,
            self.frames as f64 / wall_s.max(1e-9),
            self.events
        )
    }
}

/// Opens the explorer on the preset at `path` (default: protocol A) in this terminal, in
/// ASCII when `ascii` or when the locale is not UTF-8 ([`ascii`]).
pub fn run(path: Option<&Path>, ascii: bool) -> Result<(), TuiError> {
    use std::io::IsTerminal;
    let form = initial_form(path)?;
    if !(std::io::stdin().is_terminal() && std::io::stdout().is_terminal()) {
        return Err(TuiError::NotATerminal);
    }
    if std::env::var("TERM").is_ok_and(|t| t == "dumb") {
        return Err(TuiError::DumbTerminal);
    }
    let (tx, rx) = mpsc::channel();
    spawn_input(tx.clone())?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = worker::spawn(tx.clone(), threads)?;
    let mut app = App::new(form, PathBuf::from("presets"), PathBuf::from("output"));
    app.ascii = ascii || !ascii::environment_is_utf8();
    install_panic_hook();
    let mut terminal = ratatui::init();
    let start = Instant::now();
    let result = event_loop(&mut terminal, &mut app, &rx, &|e| perform(e, &jobs, &tx));
    ratatui::restore();
    let stats = result?;
    if let Ok(file) = std::env::var("MAGSWIM_TUI_STATS") {
        let line = stats.summary(start.elapsed().as_secs_f64(), thread_cpu_s());
        let _ = std::fs::write(file, line + "\n");
    }
    Ok(())
}

/// The form of the preset at `path`, or of the embedded default.
fn initial_form(path: Option<&Path>) -> Result<form::Form, TuiError> {
    match path {
        Some(p) => {
            let preset = files::load_swimmer(p).map_err(TuiError::Preset)?;
            Ok(form::Form::new(preset, Some(p.to_path_buf())))
        }
        None => {
            let preset = crate::preset::swimmer::SwimmerPreset::from_toml_str(DEFAULT_PRESET)
                .map_err(|e| TuiError::Preset(e.to_string()))?;
            let source = Path::new("presets/paper-protocol-a.toml");
            Ok(form::Form::new(
                preset,
                source.exists().then(|| source.to_path_buf()),
            ))
        }
    }
}

/// Reads terminal events on their own thread, so the loop never blocks on the terminal.
fn spawn_input(tx: Sender<Event>) -> std::io::Result<()> {
    std::thread::Builder::new()
        .name("magswim-input".into())
        .spawn(move || {
            while let Ok(ev) = event::read() {
                if tx.send(Event::Terminal(ev)).is_err() {
                    break;
                }
            }
        })?;
    Ok(())
}

/// Restores the terminal before a panic on the main thread is reported. A panic on another
/// thread (the solver's) is caught there and shown in the explorer, so it must not reset the
/// terminal under the running UI, nor print over it.
fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some("main") {
            ratatui::restore();
            default(info);
        }
    }));
}

/// Carries out one effect: a job to the worker, an export on its own thread.
fn perform(effect: Effect, jobs: &Sender<worker::Job>, events: &Sender<Event>) {
    match effect {
        Effect::Submit(job) => {
            if let Err(mpsc::SendError(job)) = jobs.send(job) {
                let _ = events.send(Event::Worker(worker::WorkerMsg::Failed {
                    id: job.id,
                    message: "the solver thread has stopped".into(),
                }));
            }
        }
        Effect::ExportTrace(export) => {
            let tx = events.clone();
            std::thread::spawn(move || {
                let _ = tx.send(Event::Exported(files::export_trace(&export)));
            });
        }
        Effect::ExportSweep {
            dir,
            name,
            points,
            periods,
        } => {
            let tx = events.clone();
            std::thread::spawn(move || {
                let result = files::export_sweep(&dir, &name, &points, periods);
                let _ = tx.send(Event::Exported(result));
            });
        }
    }
}

/// Applies one event to the app; whether the screen must be redrawn.
pub fn apply(app: &mut App, event: Event) -> bool {
    match event {
        Event::Terminal(TermEvent::Key(key)) => {
            if key.kind == KeyEventKind::Release {
                return false;
            }
            app.on_key(key);
        }
        Event::Terminal(TermEvent::Resize(..)) => {}
        Event::Terminal(_) => return false,
        Event::Worker(msg) => app.on_worker(msg),
        Event::Exported(result) => app.on_exported(result),
    }
    true
}

/// Runs until the app quits: applies events as they come, draws at most every [`FRAME`].
pub fn event_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    events: &Receiver<Event>,
    perform: &dyn Fn(Effect),
) -> Result<LoopStats, TuiError>
where
    B::Error: Into<std::io::Error>,
{
    let mut stats = LoopStats::default();
    let mut dirty = true;
    let mut last_draw = Instant::now() - FRAME;
    let mut pending_keys: Vec<Instant> = Vec::new();
    loop {
        // a key is drawn at once; a flood of solver steps at most every FRAME
        let urgent = !pending_keys.is_empty();
        if dirty && (urgent || last_draw.elapsed() >= FRAME) {
            terminal
                .draw(|f| view::render(f, app))
                .map_err(|e| TuiError::Io(e.into()))?;
            let now = Instant::now();
            stats
                .key_latency_s
                .extend(pending_keys.drain(..).map(|t| (now - t).as_secs_f64()));
            stats.frames += 1;
            last_draw = now;
            dirty = false;
        }
        if app.quit {
            return Ok(stats);
        }
        let wait = if dirty {
            FRAME.saturating_sub(last_draw.elapsed())
        } else if app.is_busy() {
            IDLE_REFRESH
        } else {
            Duration::from_secs(3600)
        };
        let first = match events.recv_timeout(wait) {
            Ok(ev) => Some(ev),
            Err(RecvTimeoutError::Timeout) => {
                dirty |= app.is_busy();
                None
            }
            Err(RecvTimeoutError::Disconnected) => return Ok(stats),
        };
        for ev in first
            .into_iter()
            .chain(std::iter::from_fn(|| events.try_recv().ok()))
        {
            stats.events += 1;
            if matches!(ev, Event::Terminal(TermEvent::Key(_))) {
                pending_keys.push(Instant::now());
            }
            dirty |= apply(app, ev);
        }
        for effect in app.effects.drain(..) {
            perform(effect);
        }
    }
}

/// CPU time of the calling thread (s), from /proc (Linux); `None` elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // the fields after the command name (which is in parentheses and may hold spaces)
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // clock ticks; 100 per second on Linux
    Some((utime + stime) / 100.0)
}
