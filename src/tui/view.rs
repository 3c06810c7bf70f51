//! Drawing the explorer: a pure function of [`App`] onto a ratatui frame.
//!
//! Colours stay legible on dark and light terminals: text uses the terminal's own
//! foreground, selection is reverse video, the previous run is dark grey, and only errors
//! (red) and finished runs (green) are coloured.

use super::app::{App, ChartKind, Mode, RunState, RunView, SweepState, SweepView, SWEEP_FIELDS};
use super::form::{short, Kind, Row};
use super::optimize::{Column, OptimizeState, OptimizeView};
use crate::campaign::optimize::{Level, Verdict};
use crate::campaign::progress::PointStage;
use crate::campaign::sweep::{measured, step_out};
use crate::output::error_text;
use crate::solver::activity::Stage;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CanvasLine};
use ratatui::widgets::{Axis, Block, Chart, Clear, Dataset, GraphType, Paragraph, Wrap};
use ratatui::Frame;

/// The key map, as the help overlay lists it.
pub const KEYS: &[(&str, &str)] = &[
    ("↑ ↓  j k  PgUp PgDn", "select a parameter"),
    ("0-9 . - (type)", "edit the selected number (replaces it)"),
    ("Enter", "edit the number / toggle a switch"),
    ("Space ← →", "toggle a switch or choice"),
    ("Backspace", "edit, deleting the last character"),
    ("Enter / Esc (editing)", "keep / restore the value"),
    ("u", "revert the parameter to the loaded preset"),
    ("r", "run the design (asks if a run is active)"),
    ("Esc  c", "cancel the run or sweep (within one step)"),
    ("e", "export the chart shown, z(t) or V(ω): PNG + CSV"),
    ("w", "frequency sweep (ω range, points, periods)"),
    ("O  b", "optimise the design / take its best into the panel"),
    ("v", "switch the chart: z(t) / V(ω) / optimisation"),
    ("z", "zoom z(t): all / last 4 periods / last period"),
    (
        "f",
        "the chart full screen / back (with the pinned runs' table)",
    ),
    (
        "p  x",
        "pin the finished run for comparison (up to 3) / clear the pins",
    ),
    ("o  l", "open a preset from presets/"),
    ("s", "save the design as a preset"),
    ("?  F1", "this help; ? again: what the numbers mean"),
    (
        "q  Ctrl-C",
        "quit (asks if a run or unsaved work would be lost)",
    ),
];

/// The help's second page: what a newcomer needs to read the screen, a few lines each.
pub const GUIDE: &[&str] = &[
    "The swimmer: a middle piece (B × S) with an arm on each side (length L = L_e + L_m,",
    "width W, thickness t0); hinges let the arms fold where they meet the middle piece",
    "(or `hinge at` mm into the arms); the last L_m of each arm is magnetic (m_r A/mm).",
    "The field b (N/(mm·A)) first ramps to −z over phase I (t_p1 s), then swings by",
    "±α_rot about −z with period T = 2π/ω (phase II, to t_final): the arms flap, it swims.",
    "Eq. 42 (the paper's design numbers): L* = L_m/L, the magnetic share of the arm;",
    "M_n = 12 m_r b L² L* sin α_rot/(E t0² W), magnetic against elastic (Table 1: 100);",
    "F_n = 12 μ ω L⁴/(E W t0³), viscous against elastic (Table 1: 20; large: too stiff a fluid).",
    "V (mm/s): the slope of the middle piece's z through the periodic points of phase II",
    "after `skip T` periods; V ± e: e estimates its discretisation error (time step, cells",
    "along and across the arms, and the fit), from companion runs after the run.",
];

const ERROR: Style = Style::new().fg(Color::Red);
const WARNING: Style = Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD);
const FAINT: Style = Style::new().fg(Color::DarkGray);
const BOLD: Style = Style::new().add_modifier(Modifier::BOLD);

/// The smallest terminal the explorer draws in (columns, rows): the panel and the chart
/// side by side, each still legible.
pub const MIN_SIZE: (u16, u16) = (64, 20);

/// Draws the whole screen (in ASCII for a terminal without UTF-8).
pub fn render(frame: &mut Frame, app: &App) {
    let area = frame.area();
    if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
        render_too_small(frame, area);
    } else {
        render_screen(frame, area, app);
    }
    if app.ascii {
        super::ascii::asciify(frame.buffer_mut());
    }
}

/// The screen at or above [`MIN_SIZE`].
fn render_screen(frame: &mut Frame, area: Rect, app: &App) {
    // the message and the hint wrap onto more lines rather than lose their ends
    let (message_text, hint_text) = (message_line(app), hint_line(app));
    let status_text = status_line(app);
    let status_rows = wrapped_rows(&status_text, area.width, 2);
    let message_rows = wrapped_rows(&message_text, area.width, 3);
    let hint_rows = wrapped_rows(&hint_text, area.width, 2);
    let [header, body, status, message, hint] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(8),
        Constraint::Length(status_rows),
        Constraint::Length(message_rows),
        Constraint::Length(hint_rows),
    ])
    .areas(area);
    render_header(frame, header, app);
    if app.full_chart && !app.pinned.is_empty() && app.chart == ChartKind::Trace {
        let lines = comparison_lines(&app.pinned);
        let height = (lines.len() as u16 + 2).min(body.height / 2);
        let [chart, table] =
            Layout::vertical([Constraint::Min(6), Constraint::Length(height)]).areas(body);
        render_chart(frame, chart, app);
        let block = Block::bordered().title(" pinned runs (p pins, x clears) ");
        frame.render_widget(Paragraph::new(lines).block(block), table);
    } else if app.full_chart {
        render_chart(frame, body, app);
    } else {
        render_body(frame, body, app);
    }
    let wrap = Wrap { trim: false };
    frame.render_widget(Paragraph::new(status_text).wrap(wrap), status);
    frame.render_widget(Paragraph::new(message_text).wrap(wrap), message);
    frame.render_widget(Paragraph::new(hint_text).wrap(wrap), hint);
    render_overlay(frame, app);
}

/// The panel, the chart, the shape and the numbers.
fn render_body(frame: &mut Frame, body: Rect, app: &App) {
    let panel_width = if body.width >= 100 { 40 } else { 34 };
    let [left, right] =
        Layout::horizontal([Constraint::Length(panel_width), Constraint::Min(20)]).areas(body);
    render_panel(frame, left, app);
    let bottom = if right.height >= 24 { 12 } else { 8 };
    let [top, lower] =
        Layout::vertical([Constraint::Min(6), Constraint::Length(bottom)]).areas(right);
    render_chart(frame, top, app);
    let [view, numbers] =
        Layout::horizontal([Constraint::Min(16), Constraint::Length(22)]).areas(lower);
    render_shape(frame, view, app);
    render_numbers(frame, numbers, app);
}

/// The screen below [`MIN_SIZE`]: what it is and what it needs.
fn render_too_small(frame: &mut Frame, area: Rect) {
    let text = format!(
        "magswim explorer: the terminal is {}×{}; it needs at least {}×{} (columns × rows). \
         Enlarge it, or press q to quit.",
        area.width, area.height, MIN_SIZE.0, MIN_SIZE.1
    );
    frame.render_widget(Paragraph::new(text).wrap(Wrap { trim: true }), area);
}

/// The rows `line` takes when wrapped at word boundaries into `width` columns, at least 1
/// and at most `most` (the rest is cut).
fn wrapped_rows(line: &Line, width: u16, most: u16) -> u16 {
    let width = width.max(1) as usize;
    let text: String = line.spans.iter().map(|s| s.content.as_ref()).collect();
    let (mut rows, mut used) = (1usize, 0usize);
    for word in text.split(' ') {
        let w = word.chars().count();
        let need = if used == 0 { w } else { used + 1 + w };
        if need <= width {
            used = need;
        } else {
            // a word longer than the line is broken over as many rows as it needs
            rows += 1 + w.saturating_sub(1) / width;
            used = w % width;
        }
    }
    (rows as u16).clamp(1, most)
}

fn render_header(frame: &mut Frame, area: Rect, app: &App) {
    let form = &app.form;
    let mut spans = vec![
        Span::styled(" magswim explorer ", BOLD.add_modifier(Modifier::REVERSED)),
        Span::raw(format!(" {} ", form.base.name)),
    ];
    if form.is_edited() {
        spans.push(Span::styled("(edited) ", FAINT));
    }
    let right = "? help  q quit ";
    let used: usize = spans.iter().map(|s| s.content.chars().count()).sum();
    let pad = (area.width as usize).saturating_sub(used + right.chars().count());
    spans.push(Span::raw(" ".repeat(pad)));
    spans.push(Span::raw(right));
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}

/// The parameter panel: group headings and rows, scrolled to keep the selection in view.
fn render_panel(frame: &mut Frame, area: Rect, app: &App) {
    let editing = matches!(app.mode, Mode::Editing { .. });
    let mut lines = Vec::new();
    let mut selected_line = 0;
    let mut group: Option<&str> = None;
    let value_width = if area.width >= 40 { 14 } else { 10 };
    for (i, row) in app.form.rows.iter().enumerate() {
        let heading = row.def.field.group;
        if group != Some(heading) {
            group = Some(heading);
            lines.push(Line::from(Span::styled(heading, BOLD)));
        }
        if i == app.selected {
            selected_line = lines.len();
        }
        lines.push(row_line(row, i == app.selected, editing, value_width));
    }
    let inner = area.height.saturating_sub(2) as usize;
    let offset = selected_line
        .saturating_sub(inner.saturating_sub(2))
        .min(lines.len().saturating_sub(inner));
    let title = if app.form.is_valid() {
        Line::from(" Parameters ")
    } else {
        Line::from(Span::styled(" Parameters (invalid) ", ERROR))
    };
    let panel = Paragraph::new(lines)
        .block(Block::bordered().title(title))
        .scroll((offset as u16, 0));
    frame.render_widget(panel, area);
}

fn row_line(row: &Row, selected: bool, editing: bool, width: usize) -> Line<'static> {
    let mark = match (&row.error, row.is_edited()) {
        (Some(_), _) => "!",
        (None, true) => "*",
        _ => " ",
    };
    let shown = if !row.enabled {
        "—".to_string()
    } else if row.text.is_empty() && row.def.kind == Kind::OptionalFloat {
        "tip".to_string()
    } else {
        row.text.clone()
    };
    let mut value = if selected && editing {
        format!("{shown}▏")
    } else {
        shown
    };
    value = fit_value(&value, width);
    // a word in place of a number (the tip, a disabled row) takes no unit
    let numeric = row.enabled && !(row.text.is_empty() && row.def.kind == Kind::OptionalFloat);
    let unit = if numeric { row.def.field.unit } else { "" };
    let text = format!("{mark}{:<8} {value:>width$} {unit}", row.def.field.label);
    let mut style = Style::new();
    if !row.enabled {
        style = style.add_modifier(Modifier::DIM);
    }
    if row.error.is_some() {
        style = style.fg(Color::Red);
    }
    if selected {
        style = style.add_modifier(Modifier::REVERSED);
        if editing {
            style = style.add_modifier(Modifier::BOLD);
        }
    }
    Line::from(Span::styled(text, style))
}

/// `value` in at most `width` columns: a number too long loses digits of its mantissa,
/// never its exponent (`1.234567e-10` in 9 columns is `1.23…e-10`); other text is cut with
/// an ellipsis.
fn fit_value(value: &str, width: usize) -> String {
    let n = value.chars().count();
    if n <= width {
        return value.to_string();
    }
    if let Some(at) = value.find(['e', 'E']) {
        let (mantissa, exponent) = value.split_at(at);
        let keep = width.saturating_sub(exponent.chars().count() + 1);
        if keep >= 2 && mantissa.parse::<f64>().is_ok() {
            let head: String = mantissa.chars().take(keep).collect();
            return format!("{head}…{exponent}");
        }
    }
    value
        .chars()
        .take(width.saturating_sub(1))
        .collect::<String>()
        + "…"
}

/// z(t) of the tracked point (the current run over the previous one), or the sweep.
fn render_chart(frame: &mut Frame, area: Rect, app: &App) {
    match (app.chart, &app.sweep) {
        (ChartKind::Sweep, Some(sweep)) => render_sweep(frame, area, sweep),
        (ChartKind::Sweep, None) => {
            let text = Paragraph::new("no sweep yet: w sets one up; v shows z(t) again")
                .style(FAINT)
                .block(Block::bordered().title(" velocity against ω "));
            frame.render_widget(text, area);
        }
        (ChartKind::Trace, _) => render_trace(frame, area, app),
        (ChartKind::Optimize, _) => match &app.optimize {
            Some(o) => render_optimize(frame, area, app, o),
            None => {
                let text = Paragraph::new("no optimisation yet: O sets one up; v shows z(t) again")
                    .style(FAINT)
                    .block(Block::bordered().title(" optimisation "));
                frame.render_widget(text, area);
            }
        },
    }
}

/// The objective against the evaluations (screened faint, accurate re-runs bold), and below
/// it the best design so far beside the panel's.
fn render_optimize(frame: &mut Frame, area: Rect, app: &App, o: &OptimizeView) {
    let table = best_lines(app, o);
    let rows = (table.len() as u16 + 2).min(area.height / 2);
    let [top, bottom] =
        Layout::vertical([Constraint::Min(5), Constraint::Length(rows)]).areas(area);
    let evaluations = o.outcome.as_ref().map_or(&[][..], |x| &x.evaluations[..]);
    let at = |level: Level| -> Vec<(f64, f64)> {
        evaluations
            .iter()
            .enumerate()
            .filter(|(_, e)| e.level == level)
            .filter_map(|(i, e)| Some((i as f64, e.objective?)))
            .collect()
    };
    let (screened, accurate) = (at(Level::Screen), at(Level::Accurate));
    let (lo, hi) = screened
        .iter()
        .chain(&accurate)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let (lo, hi) = if lo.is_finite() {
        padded(lo, hi)
    } else {
        (0.0, 1.0)
    };
    let n = (evaluations.len().max(2) - 1) as f64;
    let datasets = vec![
        Dataset::default()
            .name("screened")
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(FAINT)
            .data(&screened),
        Dataset::default()
            .name("accurate")
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(BOLD)
            .data(&accurate),
    ];
    let title = format!(
        " {} ({}) against the evaluation: {} done ",
        o.problem.objective.as_str(),
        o.problem.objective.unit(),
        o.evaluations
    );
    let chart = Chart::new(datasets)
        .block(Block::bordered().title(title))
        .x_axis(
            Axis::default()
                .bounds([0.0, n])
                .labels(["0".to_string(), format!("{n:.0}")]),
        )
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([format!("{lo:.3}"), format!("{hi:.3}")]),
        );
    frame.render_widget(chart, top);
    let p =
        Paragraph::new(table).block(Block::bordered().title(" best so far (accurate) · panel "));
    frame.render_widget(p, bottom);
}

/// One line per varied field: the best design's value against the panel's, then the
/// objective with its error and the verdict counts.
fn best_lines(app: &App, o: &OptimizeView) -> Vec<Line<'static>> {
    let Some((values, objective, error)) = o.best() else {
        return vec![Line::from(Span::styled(
            "no accurate design yet (the start design runs first)",
            FAINT,
        ))];
    };
    let mut lines: Vec<Line> = o
        .problem
        .parameters
        .iter()
        .zip(values)
        .map(|(p, v)| {
            let row = app.form.index_of(&p.key).map(|i| &app.form.rows[i]);
            let (label, unit, panel) = row.map_or((p.key.as_str(), "", String::new()), |r| {
                (r.def.field.label, r.def.field.unit, r.text.clone())
            });
            Line::from(format!(
                "{label:<10} {:>10} {unit:<6} panel {panel}",
                short(*v)
            ))
        })
        .collect();
    let improvements = o.outcome.as_ref().map_or(0, |x| {
        x.evaluations
            .iter()
            .filter(|e| e.verdict == Some(Verdict::Improvement))
            .count()
    });
    lines.push(Line::from(Span::styled(
        format!(
            "{} = {objective:.5} ± {} {} · {improvements} improvement(s) beyond the error bars",
            o.problem.objective.as_str(),
            error.map_or_else(|| "?".into(), error_text),
            o.problem.objective.unit()
        ),
        BOLD,
    )));
    lines
}

fn optimize_status(o: &OptimizeView) -> Line<'static> {
    let generation = o.outcome.as_ref().map_or(0, |x| x.generations);
    let total = o.problem.generations(o.budget);
    let best = o.best().map_or_else(String::new, |(_, b, e)| {
        format!(
            " · best {b:.4} ± {} {}",
            e.map_or_else(|| "?".into(), error_text),
            o.problem.objective.unit()
        )
    });
    match &o.state {
        OptimizeState::Running => Line::from(Span::styled(
            format!(
                "▶ optimising: generation {generation}/{total}, {} evaluations, {:.0} s{best}",
                o.evaluations,
                o.started.elapsed().as_secs_f64()
            ),
            BOLD,
        )),
        OptimizeState::Done => Line::from(Span::styled(
            format!(
                "✓ optimisation done: {} evaluations{best} (b takes it)",
                o.evaluations
            ),
            Style::new().fg(Color::Green),
        )),
        OptimizeState::Cancelled => Line::from(format!(
            "■ optimisation cancelled after {} evaluations{best}",
            o.evaluations
        )),
        OptimizeState::Failed(_) => {
            Line::from(Span::styled("✗ the optimisation failed (see below)", ERROR))
        }
    }
}

/// V against log ω as the points finish, the step-out estimate (the peak |V|) in red.
fn render_sweep(frame: &mut Frame, area: Rect, sw: &SweepView) {
    let data: Vec<(f64, f64)> = measured(&sw.points)
        .into_iter()
        .map(|(w, v)| (w.log10(), v))
        .collect();
    let (lo, hi) = data
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let (lo, hi) = padded(lo.min(0.0), hi.max(0.0));
    let (w0, w1) = (
        sw.sweep.omega_min,
        sw.sweep.omega_max.max(sw.sweep.omega_min * 1.01),
    );
    let peak = step_out(&sw.points);
    let marker: Vec<(f64, f64)> = peak
        .iter()
        .flat_map(|s| [(s.omega.log10(), lo), (s.omega.log10(), hi)])
        .collect();
    let mut datasets = vec![
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(FAINT)
            .data(&data),
        Dataset::default()
            .name("V")
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(BOLD)
            .data(&data),
    ];
    if let Some(s) = &peak {
        let name = if s.interior {
            format!("step-out ≈ {:.0} rad/s", s.omega)
        } else {
            format!("peak at the range edge ({:.0} rad/s)", s.omega)
        };
        datasets.push(
            Dataset::default()
                .name(name)
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(ERROR)
                .data(&marker),
        );
    }
    let mid = (w0 * w1).sqrt();
    // the axes' names and units in the title and the label column, never over the data
    let mut title = format!(
        " V (mm/s) against ω (rad/s, log scale): {}/{} points ",
        sw.points.len(),
        sw.sweep.count
    );
    if title.chars().count() + 2 > usize::from(area.width) {
        title = title.replace("against", "vs").replace(" scale", "");
    }
    let chart = Chart::new(datasets)
        .block(Block::bordered().title(title))
        .x_axis(Axis::default().bounds([w0.log10(), w1.log10()]).labels([
            format!("{w0:.0}"),
            format!("{mid:.0}"),
            format!("{w1:.0}"),
        ]))
        .y_axis(Axis::default().bounds([lo, hi]).labels([
            format!("{lo:.2}"),
            "V".to_string(),
            format!("{hi:.2}"),
        ]));
    frame.render_widget(chart, area);
}

/// z(t) of the tracked point: the current run over the previous one.
fn render_trace(frame: &mut Frame, area: Rect, app: &App) {
    let t_end = app
        .run
        .as_ref()
        .map(|r| r.t_end)
        .or_else(|| {
            let p = app.form.candidate.as_ref().ok()?;
            Some(p.to_swimmer_spec().protocol.duration())
        })
        .unwrap_or(1.0);
    let (t0, t1) = zoom_window(app, t_end);
    let inside = |points: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        points
            .into_iter()
            .filter(|p| p.0 >= t0 && p.0 <= t1)
            .collect()
    };
    let current = inside(app.run.as_ref().map(RunView::trace).unwrap_or_default());
    let previous = inside(app.previous.clone().unwrap_or_default());
    let pins: Vec<Vec<(f64, f64)>> = app.pinned.iter().map(|p| inside(p.trace.clone())).collect();
    let (lo, hi) = current
        .iter()
        .chain(&previous)
        .chain(pins.iter().flatten())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let (lo, hi) = padded(lo, hi);
    let mut datasets = Vec::new();
    if previous.len() > 1 {
        datasets.push(
            Dataset::default()
                .name("previous")
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(FAINT)
                .data(&previous),
        );
    }
    for (k, pin) in pins.iter().enumerate().filter(|(_, p)| p.len() > 1) {
        datasets.push(
            Dataset::default()
                .name(format!("pin {}", k + 1))
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::new().fg(PIN_COLOURS[k % PIN_COLOURS.len()]))
                .data(pin),
        );
    }
    if current.len() > 1 {
        datasets.push(
            Dataset::default()
                .name("z(t)")
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(BOLD)
                .data(&current),
        );
    }
    // the legend in the title, where it covers no data
    let mut title = match (previous.len() > 1, app.zoom.periods()) {
        (true, None) => " z(t) of the middle piece (bold), the run before (grey) ".to_string(),
        (false, None) => " z(t) of the middle piece ".to_string(),
        (_, Some(n)) => format!(" z(t), the last {n} period(s) (z: zoom) "),
    };
    if !app.pinned.is_empty() {
        let colours = ["cyan", "magenta", "yellow"];
        let n = app.pinned.len().min(colours.len());
        title += &format!(
            "· pin{} {} ",
            if n > 1 { "s" } else { "" },
            colours[..n].join(", ")
        );
    }
    // a narrow panel gets the same legend in fewer words rather than a cut one
    if title.chars().count() + 2 > usize::from(area.width) {
        title = title
            .replace(" of the middle piece", "")
            .replace("the run before", "before");
    }
    let t_label = |t: f64| {
        if t == 0.0 {
            "0".to_string()
        } else {
            format!("{t:.3}")
        }
    };
    // the axes' names between their end labels, outside the plot, where no curve reaches
    let chart = Chart::new(datasets)
        .block(Block::bordered().title(title))
        .legend_position(None)
        .x_axis(Axis::default().bounds([t0, t1]).labels([
            t_label(t0),
            "t (s)".to_string(),
            t_label(t1),
        ]))
        .y_axis(Axis::default().bounds([lo, hi]).labels([
            format!("{lo:.2}"),
            "z (mm)".to_string(),
            format!("{hi:.2}"),
        ]));
    frame.render_widget(chart, area);
}

/// The colours of the pinned runs' z(t), in pin order.
const PIN_COLOURS: [Color; 3] = [Color::Cyan, Color::Magenta, Color::Yellow];

/// The comparison of the pinned runs: the design rows that differ between them, V ± its
/// estimate (mm/s), and whether each V differs from pin 1's by more than the two estimates.
fn comparison_lines(pins: &[crate::tui::app::Pinned]) -> Vec<Line<'static>> {
    let cell = |text: String| format!("{text:<18}");
    let mut lines = vec![Line::from(Span::styled(
        std::iter::once(cell(String::new()))
            .chain((1..=pins.len()).map(|k| cell(format!("pin {k}"))))
            .collect::<String>(),
        BOLD,
    ))];
    let rows = pins[0].rows.len();
    for i in 0..rows {
        let differs = pins
            .iter()
            .any(|p| p.rows.get(i).map(|r| &r.2) != pins[0].rows.get(i).map(|r| &r.2));
        if !differs {
            continue;
        }
        let (label, unit, _) = &pins[0].rows[i];
        let values = pins.iter().map(|p| {
            let text = p.rows.get(i).map_or("", |r| r.2.as_str());
            cell(format!("{text} {unit}"))
        });
        lines.push(Line::from(
            std::iter::once(cell(label.to_string()))
                .chain(values)
                .collect::<String>(),
        ));
    }
    if lines.len() == 1 {
        lines.push(Line::from(Span::styled("the designs are the same", FAINT)));
    }
    let v = pins.iter().map(|p| {
        cell(match (p.velocity, p.error) {
            (Some(v), Some(e)) => format!("{v:.4}±{}", error_text(e)),
            (Some(v), None) => format!("{v:.4} (no ±)"),
            (None, _) => "no V".into(),
        })
    });
    lines.push(Line::from(
        std::iter::once(cell("V (mm/s)".into()))
            .chain(v)
            .collect::<String>(),
    ));
    let verdict = pins.iter().enumerate().map(|(k, p)| {
        cell(match (k, p.differs_from(&pins[0])) {
            (0, _) => "—".into(),
            (_, Some(true)) => "beyond the errors".into(),
            (_, Some(false)) => "within the errors".into(),
            (_, None) => "no estimate yet".into(),
        })
    });
    lines.push(Line::from(
        std::iter::once(cell("V vs pin 1".into()))
            .chain(verdict)
            .collect::<String>(),
    ));
    lines
}

/// The time window of z(t) (s): the whole protocol, or the zoom's last periods before the
/// last step reached (the run's first oscillation's period).
fn zoom_window(app: &App, t_end: f64) -> (f64, f64) {
    let Some(n) = app.zoom.periods() else {
        return (0.0, t_end);
    };
    let run = app.run.as_ref();
    let now = run.and_then(|r| r.steps.last()).map_or(t_end, |s| s.time);
    let period = run
        .and_then(|r| r.protocol.first_swing())
        .map(|s| s.period)
        .filter(|p| *p > 0.0);
    match period {
        Some(p) if now > 0.0 => ((now - n * p).max(0.0), now.max(1e-12)),
        _ => (0.0, t_end),
    }
}

/// Bounds around `[lo, hi]` with a margin; ±1 mm when there is no data.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let m = ((hi - lo) * 0.08).max(0.05);
    (lo - m, hi + m)
}

/// The swimmer: its y–z side view while and after it runs.
fn render_shape(frame: &mut Frame, area: Rect, app: &App) {
    let Some(run) = app.run.as_ref().filter(|r| !r.yz.is_empty()) else {
        render_plan(frame, area, app);
        return;
    };
    if !drawable(&run.yz) {
        let text = "no side view: the shape's coordinates are not finite or beyond 1e12 mm";
        render_note(frame, area, " side view y–z (mm) ", text);
        return;
    }
    let ([yc, zc], [half_y, half_z]) = fit(&run.yz, area);
    let title = match run.steps.last() {
        Some(s) => format!(" y–z (mm), t={:.3} s ", s.time),
        None => " side view y–z (mm) ".to_string(),
    };
    let canvas = Canvas::default()
        .block(Block::bordered().title(title))
        .marker(Marker::Braille)
        .x_bounds([yc - half_y, yc + half_y])
        .y_bounds([zc - half_z, zc + half_z])
        .paint(|ctx| {
            for [a, b] in &run.edges {
                if let (Some(p), Some(q)) = (run.yz.get(*a), run.yz.get(*b)) {
                    ctx.draw(&CanvasLine::new(p[0], p[1], q[0], q[1], Color::Reset));
                }
            }
        });
    frame.render_widget(canvas, area);
}

/// The design before any run: the flat swimmer seen from +z, y across and x up, with the
/// magnetic segments in red and the hinge lines in green.
fn render_plan(frame: &mut Frame, area: Rect, app: &App) {
    let Some(p) = &app.form.preview else {
        let text = "no plan view: the design is invalid or comes from a mesh file";
        render_note(frame, area, " plan view ", text);
        return;
    };
    let points: Vec<[f64; 2]> = p.xy.iter().map(|q| [q[1], q[0]]).collect();
    let hinge_ends: Vec<[f64; 2]> = p.hinges.iter().flatten().map(|q| [q[1], q[0]]).collect();
    if !drawable(&points) || !drawable(&hinge_ends) {
        let text = "no plan view: the design's coordinates are not finite or beyond 1e12 mm";
        render_note(frame, area, " plan view ", text);
        return;
    }
    let ([yc, xc], [half_y, half_x]) = fit(&points, area);
    let canvas = Canvas::default()
        .block(Block::bordered().title(if area.width >= 46 {
            " plan y–x (mm): magnet red, hinges green "
        } else {
            " plan y–x (mm) "
        }))
        .marker(Marker::Braille)
        .x_bounds([yc - half_y, yc + half_y])
        .y_bounds([xc - half_x, xc + half_x])
        .paint(|ctx| {
            let draw = |ctx: &mut ratatui::widgets::canvas::Context, e: &[usize; 2], c| {
                let (a, b) = (points[e[0]], points[e[1]]);
                ctx.draw(&CanvasLine::new(a[0], a[1], b[0], b[1], c));
            };
            for e in &p.edges {
                draw(ctx, e, Color::Reset);
            }
            ctx.layer();
            for e in &p.magnetic {
                draw(ctx, e, Color::Red);
            }
            for [a, b] in &p.hinges {
                ctx.draw(&CanvasLine::new(a[1], a[0], b[1], b[0], Color::Green));
            }
        });
    frame.render_widget(canvas, area);
}

/// Whether a canvas can draw `points`: every coordinate finite and within 1e12 mm (the
/// canvas steps along each line dot by dot, so a NaN or an overflowing span never ends).
fn drawable(points: &[[f64; 2]]) -> bool {
    points
        .iter()
        .flatten()
        .all(|c| c.is_finite() && c.abs() <= 1e12)
}

/// A bordered, faint note in place of a view.
fn render_note(frame: &mut Frame, area: Rect, title: &str, text: &str) {
    let note = Paragraph::new(text.to_string())
        .style(FAINT)
        .wrap(Wrap { trim: true })
        .block(Block::bordered().title(title.to_string()));
    frame.render_widget(note, area);
}

/// The centre and half-spans of canvas bounds that show `points` whole with equal scales
/// (Braille dots are about square: a cell is 2 × 4 dots and about twice as tall as wide).
fn fit(points: &[[f64; 2]], area: Rect) -> ([f64; 2], [f64; 2]) {
    let (amin, amax, bmin, bmax) = points.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p[0]), b.max(p[0]), c.min(p[1]), d.max(p[1])),
    );
    let cols = area.width.saturating_sub(2).max(1) as f64 * 2.0;
    let rows = area.height.saturating_sub(2).max(1) as f64 * 4.0;
    let per_dot = (1.1 * (amax - amin) / cols)
        .max(1.1 * (bmax - bmin) / rows)
        .max(1e-6);
    (
        [0.5 * (amin + amax), 0.5 * (bmin + bmax)],
        [0.5 * per_dot * cols, 0.5 * per_dot * rows],
    )
}

/// L*, M_n, F_n (Eq. 42) and the time stepping of the current rows.
fn render_numbers(frame: &mut Frame, area: Rect, app: &App) {
    let f = &app.form;
    let dash = || "—".to_string();
    let d = f.dimensionless();
    let lines = vec![
        Line::from(format!(
            "L*  = {}",
            d.as_ref().map_or_else(dash, |d| format!("{:.4}", d.l_star))
        )),
        Line::from(format!(
            "M_n = {}",
            d.as_ref().map_or_else(dash, |d| sci(d.m_n))
        )),
        Line::from(format!(
            "F_n = {}",
            d.as_ref().map_or_else(dash, |d| sci(d.f_n))
        )),
        Line::from(format!(
            "Δt  = {}",
            f.oscillation_dt()
                .map_or_else(dash, |dt| format!("{} s", sci(dt)))
        )),
        Line::from(format!(
            "steps {}",
            f.planned_steps().map_or_else(dash, |n| n.to_string())
        )),
    ];
    let block = Block::bordered().title(" Eq. 42 ");
    frame.render_widget(Paragraph::new(lines).block(block), area);
}

/// Four significant digits, in exponent form outside [0.01, 1e4).
fn sci(x: f64) -> String {
    if x != 0.0 && !(0.01..1e4).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

/// `m:ss` of a duration in seconds.
fn clock(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}", s / 60, s % 60)
}

/// The run's status, led by a self-intersection warning when there is one (it makes the
/// rest of the run unphysical, so it goes first, where a narrow terminal keeps it).
/// The design's cost before it runs: nodes (solved), unknowns, steps, the expected time on
/// two cores from the measured cost model, and the dense matrices' memory.
fn cost_text(app: &App) -> String {
    match app.form.plan.as_ref().map(|(_, plan)| plan) {
        Some(Ok(p)) => {
            let per_step = crate::campaign::cost_model::predicted_step_s(p.solved_nodes);
            let total = p.planned_steps as f64 * per_step;
            format!(
                "{} triangles, {} nodes ({} solved), {} DOFs, {} steps × {} ≈ {} on 2 cores, {:.0} MB",
                p.triangles,
                p.nodes,
                p.solved_nodes,
                p.free_dofs,
                p.planned_steps,
                step_time_text(per_step),
                duration_text(total),
                p.memory_bytes / 1e6
            )
        }
        Some(Err(e)) => format!("cannot be built: {e}"),
        None => "not planned: the design is invalid".into(),
    }
}

/// A step's expected time: milliseconds below a second, else seconds (two significant digits).
fn step_time_text(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", (1e3 * s).max(1.0))
    } else {
        format!("{s:.1} s")
    }
}

/// A duration (s) as seconds, minutes or hours.
fn duration_text(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn status_line(app: &App) -> Line<'static> {
    let line = run_status(app);
    match app.run.as_ref().and_then(|r| r.self_intersection.as_ref()) {
        Some(si) if !matches!(app.chart, ChartKind::Sweep) || app.sweep.is_none() => {
            let mut spans = vec![Span::styled(
                format!(
                    "⚠ passes through itself from t={:.4} s ({} steps; no contact) · ",
                    si.first_time_s, si.steps
                ),
                WARNING,
            )];
            spans.extend(line.spans);
            Line::from(spans)
        }
        _ => line,
    }
}

fn run_status(app: &App) -> Line<'static> {
    if let (ChartKind::Sweep, Some(sw)) = (app.chart, &app.sweep) {
        return sweep_status(sw);
    }
    if let (ChartKind::Optimize, Some(o)) = (app.chart, &app.optimize) {
        return optimize_status(o);
    }
    let Some(run) = &app.run else {
        return Line::from(Span::styled(
            format!(
                "idle · {} · r runs the design · ? lists the keys",
                cost_text(app)
            ),
            FAINT,
        ));
    };
    let velocity = match (run.velocity, &run.velocity_error, &run.state) {
        (None, ..) => run.preliminary.as_ref().map_or_else(String::new, |(v, _)| {
            format!(" V≈{v:.3} mm/s (preliminary)")
        }),
        (Some(v), Some(Ok(e)), _) => format!(" V={v:.4}±{} mm/s", error_text(*e)),
        (Some(v), Some(Err(_)), _) => format!(" V={v:.4} mm/s (no error)"),
        // the companion runs of the error estimate are still on
        (Some(v), None, RunState::Finished(_)) => format!(" V={v:.4}±… mm/s"),
        (Some(v), None, _) => format!(" V≈{v:.4} mm/s (so far)"),
    };
    // a slow start says how long it has taken (after two seconds, so that quick starts and
    // the snapshots stay as they are)
    let waited = run.started.elapsed().as_secs_f64();
    let waiting = if waited >= 2.0 {
        format!(" ({waited:.0} s; Esc cancels)")
    } else {
        String::new()
    };
    match &run.state {
        RunState::Starting => Line::from(format!("building the model…{waiting}")),
        RunState::Running => {
            let slow = run.last_step_at.elapsed().as_secs_f64();
            let Some(s) = run.steps.last() else {
                return Line::from(match in_step(run, slow) {
                    Some(doing) => format!("running: {doing}{waiting}{velocity}"),
                    None => format!("running: the first step…{waiting}{velocity}"),
                });
            };
            if let Some(doing) = in_step(run, slow) {
                return Line::from(Span::styled(
                    format!(
                        "▶ step {}/{}: {doing} ({slow:.0} s in it; Esc cancels){velocity}",
                        run.steps.len() + 1,
                        run.planned_steps
                    ),
                    BOLD,
                ));
            }
            let rate = run
                .steps_per_s()
                .map_or_else(String::new, |r| format!(" {r:.1} st/s"));
            let eta = run
                .eta_s()
                .map_or_else(String::new, |e| format!(" ETA {}", clock(e)));
            Line::from(Span::styled(
                format!(
                    "▶ step {}/{} t={:.4} s its {} res {:.1e}{rate}{eta}{velocity}",
                    run.steps.len(),
                    run.planned_steps,
                    s.time,
                    s.iterations,
                    s.residual
                ),
                BOLD,
            ))
        }
        RunState::Finished(t) => {
            let per_period = t
                .body_lengths_per_period
                .map_or_else(String::new, |b| format!(" ({b:.4} L/T)"));
            Line::from(Span::styled(
                format!(
                    "✓ done: {} steps, {} its, {:.1} s{velocity}{per_period}",
                    t.steps, t.newton_iterations, t.wall_time_s
                ),
                Style::new().fg(Color::Green),
            ))
        }
        RunState::Cancelled { time } => Line::from(format!(
            "■ cancelled at t = {time:.4} s after {} steps",
            run.steps.len()
        )),
        RunState::Failed(_) => Line::from(Span::styled("✗ the run failed (see below)", ERROR)),
    }
}

/// What a step that has taken `slow` ≥ 2 s so far is doing (the solver's
/// [`crate::solver::activity::StepActivity`]):
/// `to t = 0.0375 s: Newton iteration 3, residual 2.1e-4 (tolerance 1e-6)`; `None` for a
/// quicker step or before any.
fn in_step(run: &RunView, slow: f64) -> Option<String> {
    if slow < 2.0 {
        return None;
    }
    let (time, stage) = run.activity.read();
    let doing = match stage {
        Stage::Idle => return None,
        Stage::FluidMatrices => "forming the fluid matrices (H, then K_f = M H⁻¹/Δt)".to_string(),
        Stage::Newton {
            iteration,
            residual: None,
        } => format!("Newton iteration {}", iteration + 1),
        Stage::Newton {
            iteration,
            residual: Some(r),
        } => format!(
            "Newton iteration {}, residual {r:.1e} (tolerance {:.0e})",
            iteration + 1,
            run.tolerance
        ),
    };
    Some(format!("to t = {time:.4} s: {doing}"))
}

/// The sweep's points under way and how far each has got: ` · ω=168: 72%, ω=300: error
/// estimate` (ω in rad/s; the share of its simulated time); empty when none is.
fn points_under_way(sw: &SweepView) -> String {
    let omegas = sw.sweep.omegas();
    let parts: Vec<String> = sw
        .progress
        .read()
        .into_iter()
        .zip(omegas)
        .filter_map(|(stage, omega)| {
            let how = match stage {
                PointStage::Running { time, end } if end > 0.0 => {
                    format!("{:.0}%", (100.0 * time / end).clamp(0.0, 100.0))
                }
                PointStage::Running { .. } => "running".to_string(),
                PointStage::Estimating => "error estimate".to_string(),
                PointStage::Waiting | PointStage::Done => return None,
            };
            Some(format!("ω={omega:.0}: {how}"))
        })
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(" · {}", parts.join(", "))
    }
}

fn sweep_status(sw: &SweepView) -> Line<'static> {
    let done = sw.points.len();
    let total = sw.sweep.count;
    let failed = sw.points.iter().filter(|p| p.error().is_some()).count();
    let failed = if failed > 0 {
        format!(", {failed} failed")
    } else {
        String::new()
    };
    let peak = step_out(&sw.points).map_or_else(String::new, |s| {
        // a peak at either end of the range is no step-out estimate: say so
        let edge = match (s.interior, &sw.state) {
            (true, _) => "",
            (false, SweepState::Running) => " (so far at the edge of the points done)",
            (false, _) => " (the range's edge: the step-out may lie beyond it)",
        };
        format!(
            " · peak |V| at ω={:.0} rad/s{edge}: V={:.3} mm/s",
            s.omega, s.velocity
        )
    });
    match &sw.state {
        SweepState::Running => {
            // phase I and the first points take a while: the time so far, until one is done
            let waited = sw.started.elapsed().as_secs_f64();
            let waiting = if done == 0 && waited >= 2.0 {
                format!(" · {waited:.0} s so far (phase I first, then the points in parallel)")
            } else {
                String::new()
            };
            let under_way = points_under_way(sw);
            Line::from(Span::styled(
                format!("▶ sweep {done}/{total} points{under_way}{waiting}{failed}{peak}"),
                BOLD,
            ))
        }
        SweepState::Done(_) => Line::from(Span::styled(
            format!("✓ sweep done: {done} points{failed}{peak}"),
            Style::new().fg(Color::Green),
        )),
        SweepState::Cancelled => Line::from(format!(
            "■ sweep cancelled after {done}/{total} points{peak}"
        )),
        SweepState::Failed(_) => Line::from(Span::styled("✗ the sweep failed (see below)", ERROR)),
    }
}

fn message_line(app: &App) -> Line<'static> {
    match &app.message {
        Some(m) if m.error => Line::from(Span::styled(m.text.clone(), ERROR)),
        Some(m) => Line::from(m.text.clone()),
        None => Line::from(""),
    }
}

/// What the selected row is and what it allows, or why its value is refused.
fn hint_line(app: &App) -> Line<'static> {
    let Some(row) = app.form.rows.get(app.selected) else {
        return Line::from("");
    };
    if let Some(e) = &row.error {
        return Line::from(Span::styled(format!("✗ {e}"), ERROR));
    }
    let allowed = app.form.allowed(app.selected);
    let text = match app.mode {
        Mode::Editing { .. } => format!(
            "editing {} ({}): Enter keeps, Esc restores; allowed: {allowed}",
            row.def.field.label, row.def.field.key
        ),
        _ => format!("{}: {}; {allowed}", row.def.field.label, row.def.field.help),
    };
    Line::from(Span::styled(text, FAINT))
}

/// A centred rectangle of at most `w` × `h` cells.
fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

fn render_overlay(frame: &mut Frame, app: &App) {
    let area = frame.area();
    match &app.mode {
        Mode::Help { page: 0 } => {
            let lines: Vec<Line> = KEYS
                .iter()
                .map(|(k, what)| Line::from(format!("{k:<22} {what}")))
                .collect();
            let h = lines.len() as u16 + 2;
            popup(
                frame,
                centered(area, 76, h),
                " Keys (? next page: the numbers; any other key closes) ",
                lines,
            );
        }
        Mode::Help { .. } => {
            let lines: Vec<Line> = GUIDE.iter().map(|l| Line::from(*l)).collect();
            let h = lines.len() as u16 + 2;
            popup(
                frame,
                centered(area, 92, h + 4),
                " What the numbers mean (any key closes) ",
                lines,
            );
        }
        Mode::Picker { entries, selected } => {
            // as many entries as fit, scrolled to keep the selection in view
            let shown = (area.height.saturating_sub(6) as usize).clamp(1, entries.len().max(1));
            let first = selected
                .saturating_sub(shown.saturating_sub(1))
                .min(entries.len().saturating_sub(shown));
            let lines: Vec<Line> = entries
                .iter()
                .enumerate()
                .skip(first)
                .take(shown)
                .map(|(i, e)| {
                    // one row each: the description cut to the popup's width
                    let inner = area.width.min(78).saturating_sub(2) as usize;
                    let text = fit_value(&format!("{:<24} {}", e.name, e.description), inner);
                    let mut style = match e.problem {
                        Some(_) => FAINT,
                        None => Style::new(),
                    };
                    if i == *selected {
                        style = style.add_modifier(Modifier::REVERSED);
                    }
                    Line::from(Span::styled(text, style))
                })
                .collect();
            let note = entries
                .get(*selected)
                .and_then(|e| e.problem.clone())
                .unwrap_or_else(|| "Enter loads, Esc closes".into());
            let mut lines = lines;
            let more = match (first > 0, first + shown < entries.len()) {
                (true, true) => "↑↓ more",
                (true, false) => "↑ more",
                (false, true) => "↓ more",
                (false, false) => "",
            };
            lines.push(Line::from(Span::styled(more, FAINT)));
            lines.push(Line::from(Span::styled(note, FAINT)));
            let h = lines.len() as u16 + 2;
            let title = format!(
                " Open a preset (presets/): {} of {} ",
                selected + 1,
                entries.len()
            );
            popup(frame, centered(area, 78, h), &title, lines);
        }
        Mode::Save { name } => {
            let path = super::files::preset_path(&app.presets_dir, name);
            let lines = vec![
                Line::from(format!("name: {name}▏")),
                Line::from(Span::styled(format!("file: {}", path.display()), FAINT)),
                Line::from(Span::styled(
                    "letters, digits, _ and -; Enter saves, Esc closes",
                    FAINT,
                )),
            ];
            popup(
                frame,
                centered(area, 64, 5),
                " Save the design as a preset ",
                lines,
            );
        }
        Mode::Sweep => {
            let setup = &app.sweep_setup;
            let mut lines: Vec<Line> = SWEEP_FIELDS
                .iter()
                .zip(&setup.texts)
                .enumerate()
                .map(|(i, ((label, unit, _), text))| {
                    let style = if i == setup.selected {
                        Style::new().add_modifier(Modifier::REVERSED)
                    } else {
                        Style::new()
                    };
                    let cursor = if i == setup.selected { "▏" } else { "" };
                    Line::from(Span::styled(
                        format!("{label:<8} {text}{cursor} {unit}"),
                        style,
                    ))
                })
                .collect();
            lines.push(Line::from(Span::styled(
                "log-spaced ω; phase I once, then each ω's periods, in parallel",
                FAINT,
            )));
            lines.push(Line::from(Span::styled(
                "↑ ↓ select, type to edit, Enter starts, Esc closes",
                FAINT,
            )));
            popup(frame, centered(area, 72, 8), " Frequency sweep ", lines);
        }
        Mode::Optimize => {
            if let Some(setup) = &app.optimize_setup {
                let lines = optimize_dialog(setup, area.height.saturating_sub(10) as usize);
                let h = lines.len() as u16 + 2;
                popup(
                    frame,
                    centered(area, 76, h),
                    " Optimise the design (CMA-ES) ",
                    lines,
                );
            }
        }
        Mode::Confirm(q) => {
            let lines = vec![
                Line::from(q.text(&app.presets_dir)),
                Line::from(Span::styled("y / Enter: yes    n / Esc: no", FAINT)),
            ];
            popup(frame, centered(area, 70, 4), " Confirm ", lines);
        }
        Mode::Normal | Mode::Editing { .. } => {}
    }
}

/// The optimisation dialog's lines: as many field rows as `room` allows (scrolled to the
/// selection), the objective, the budget and the keys.
fn optimize_dialog(setup: &super::optimize::OptimizeSetup, room: usize) -> Vec<Line<'static>> {
    let reversed = Style::new().add_modifier(Modifier::REVERSED);
    let n = setup.rows.len();
    let shown = room.clamp(1, n.max(1));
    let first = setup
        .selected
        .min(n.saturating_sub(1))
        .saturating_sub(shown - 1)
        .min(n - shown.min(n));
    let mut lines: Vec<Line> = setup
        .rows
        .iter()
        .enumerate()
        .skip(first)
        .take(shown)
        .map(|(i, r)| {
            let mark = if r.on { "[x]" } else { "[ ]" };
            let sel = i == setup.selected;
            let cell = |text: &str, column: Column| {
                let cursor = if sel && setup.column == column {
                    "▏"
                } else {
                    ""
                };
                let style = if sel && setup.column == column {
                    reversed
                } else {
                    Style::new()
                };
                Span::styled(format!("{text}{cursor}"), style)
            };
            let head = Style::new().add_modifier(if sel {
                Modifier::BOLD
            } else {
                Modifier::empty()
            });
            Line::from(vec![
                Span::styled(format!("{mark} {:<10} from ", r.label), head),
                cell(&r.lower, Column::Lower),
                Span::raw(" to "),
                cell(&r.upper, Column::Upper),
                Span::raw(format!(" {}", r.unit)),
            ])
        })
        .collect();
    let pick = |i: usize| {
        if setup.selected == i {
            reversed
        } else {
            Style::new()
        }
    };
    lines.push(Line::from(Span::styled(
        format!(
            "objective: {} ({})",
            setup.objective.as_str(),
            setup.objective.unit()
        ),
        pick(n),
    )));
    let cursor = if setup.selected == n + 1 { "▏" } else { "" };
    lines.push(Line::from(Span::styled(
        format!("budget: {}{cursor} screened evaluations", setup.budget),
        pick(n + 1),
    )));
    lines.push(Line::from(Span::styled(
        "screened: skipped + 4 periods; the best re-run in full with its error bar",
        FAINT,
    )));
    lines.push(Line::from(Span::styled(
        "↑↓ line · Space on/off, cycle · Tab from/to · type · Enter starts · Esc",
        FAINT,
    )));
    lines
}

fn popup(frame: &mut Frame, area: Rect, title: &str, lines: Vec<Line>) {
    frame.render_widget(Clear, area);
    let p = Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .block(Block::bordered().title(title.to_string()));
    frame.render_widget(p, area);
}
