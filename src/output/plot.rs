//! PNG plots: several series (lines or markers) over one pair of axes (each linear or
//! logarithmic), with a legend.
//!
//! Text is drawn with the DejaVu Sans font embedded in the binary (registered once as
//! "sans-serif"), so plots render on a machine without any font packages.

use super::atomic::write_atomic_with;
use super::OutputError;
use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::borrow::Borrow;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A polyline through the points (reference curves).
    Line,
    /// One circle per point (computed values).
    Markers,
    /// A large ring per point, around markers (a point singled out, e.g. a peak).
    Ring,
    /// A vertical bar between each pair of consecutive points, `(x, y − e)` and `(x, y + e)`:
    /// error bars ([`Series::error_bars`]).
    ErrorBars,
    /// A vertical line through the whole plot at each point's x (its y is not used and does
    /// not widen the axis): a marked time such as a phase boundary ([`Series::vertical`]).
    Vertical,
}

/// One labelled data series.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    /// `(x, y)` in the axes' units; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Index into the plot palette, so a computed series can share its reference's colour.
    pub color: usize,
}

impl Series {
    /// A line series in palette colour `color`.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series {
            label: label.into(),
            points,
            style: Style::Line,
            color,
        }
    }

    /// Error bars in palette colour `color`, one per `(x, y, e)`: from y − e to y + e.
    /// Bars with a non-finite end are left out.
    pub fn error_bars(label: impl Into<String>, bars: &[(f64, f64, f64)], color: usize) -> Series {
        Series {
            label: label.into(),
            points: bars
                .iter()
                .flat_map(|&(x, y, e)| [(x, y - e), (x, y + e)])
                .collect(),
            style: Style::ErrorBars,
            color,
        }
    }

    /// Vertical lines at each of `xs` across the whole plot, in palette colour `color`.
    pub fn vertical(label: impl Into<String>, xs: &[f64], color: usize) -> Series {
        Series {
            label: label.into(),
            points: xs.iter().map(|&x| (x, f64::NAN)).collect(),
            style: Style::Vertical,
            color,
        }
    }

    /// A marker series in palette colour `color`.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series {
            label: label.into(),
            points,
            style: Style::Markers,
            color,
        }
    }
}

/// Where the legend box sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendCorner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// A 2-D plot: title, axis labels (with units), series and legend placement.
#[derive(Clone, Debug)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub legend: LegendCorner,
    /// Image size in pixels. Default 900 × 600.
    pub size: (u32, u32),
    /// A logarithmic x axis (points with x ≤ 0 are then skipped). Default false.
    pub log_x: bool,
    /// A logarithmic y axis (points with y ≤ 0 are then skipped). Default false.
    pub log_y: bool,
}

impl Plot {
    /// An empty plot with the legend in the upper left and a 900 × 600 image.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Plot {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            legend: LegendCorner::UpperLeft,
            size: (900, 600),
            log_x: false,
            log_y: false,
        }
    }
}

impl Plot {
    /// The corner whose legend box would cover the fewest data points (the first of `order`
    /// on a tie), the box sized from the legend's rows and longest label at the default image
    /// size (a row ≈ 22 px of the ≈ 470 px plot height, a character ≈ 9 px of ≈ 790 px); for
    /// plots whose paths fill different corners from one run to the next.
    pub fn quietest_corner(&self, order: &[LegendCorner]) -> LegendCorner {
        let labels: Vec<&str> = self
            .series
            .iter()
            .map(|s| s.label.as_str())
            .filter(|l| !l.is_empty())
            .collect();
        let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
        let height = ((labels.len() as f64 * 22.0 + 24.0) / 470.0).min(1.0);
        let width = ((longest as f64 * 9.0 + 60.0) / 790.0).min(1.0);
        let (xs, ys) = data_bounds(self);
        let fraction = |v: f64, r: &Range<f64>| (v - r.start) / (r.end - r.start);
        let covered = |corner: LegendCorner| {
            let (left, lower) = match corner {
                LegendCorner::UpperLeft => (true, false),
                LegendCorner::UpperRight => (false, false),
                LegendCorner::LowerLeft => (true, true),
                LegendCorner::LowerRight => (false, true),
            };
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| {
                    let (fx, fy) = (fraction(p.0, &xs), fraction(p.1, &ys));
                    let in_x = if left { fx <= width } else { fx >= 1.0 - width };
                    let in_y = if lower {
                        fy <= height
                    } else {
                        fy >= 1.0 - height
                    };
                    in_x && in_y
                })
                .count()
        };
        order
            .iter()
            .copied()
            .min_by_key(|&c| covered(c))
            .unwrap_or(self.legend)
    }
}

/// Colour-blind-safe categorical colours (Okabe–Ito); indices wrap around.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Registers the embedded font once; later calls return the first result.
pub(crate) fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded DejaVu Sans font was rejected".to_string())
    })
    .clone()
}

/// Renders `plot` as a PNG at `path` (temporary file, then rename; directories created).
pub fn write_png(plot: &Plot, path: &Path) -> Result<(), OutputError> {
    write_png_stacked(&[(plot, 1.0)], plot.size, path)
}

/// The chart of a plot: each axis linear or logarithmic (`X`, `Y`).
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

/// Renders `panels` stacked top to bottom in one PNG at `path`, `size` px in all, each
/// panel given its share of the height (the shares are normalised; each panel's own
/// `size` is not used). Temporary file, then rename; directories created.
pub fn write_png_stacked<P: Borrow<Plot>>(
    panels: &[(P, f64)],
    size: (u32, u32),
    path: &Path,
) -> Result<(), OutputError> {
    ensure_font().map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomic_with(path, |tmp| {
        render_stacked(panels, size, tmp).map_err(std::io::Error::other)
    })
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>;

fn render_stacked<P: Borrow<Plot>>(
    panels: &[(P, f64)],
    size: (u32, u32),
    file: &Path,
) -> Result<(), String> {
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let total: f64 = panels.iter().map(|p| p.1.max(0.0)).sum::<f64>().max(1e-300);
    let mut rest = root.clone();
    for (i, (plot, share)) in panels.iter().enumerate() {
        let area = if i + 1 == panels.len() {
            rest.clone()
        } else {
            let height = (f64::from(size.1) * share.max(0.0) / total).round() as i32;
            let (top, below) = rest.split_vertically(height);
            rest = below;
            top
        };
        render_panel(plot.borrow(), &area, size.0)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// One plot on `area` (`width` px wide): its title lines, then the chart.
fn render_panel(plot: &Plot, area: &Area, width_px: u32) -> Result<(), String> {
    let top = area.margin(10, 0, 0, 0);
    let mut area = top.clone();
    let width = |text: &str, size: u32| {
        top.estimate_text_size(text, &("sans-serif", size).into_font().into())
            .map_or(u32::MAX, |(w, _)| w)
    };
    let (lines, size) = title_lines(&plot.title, width_px.saturating_sub(40), width);
    for line in &lines {
        area = area
            .titled(line, ("sans-serif", size))
            .map_err(|e| e.to_string())?;
    }
    let (xs, ys) = data_bounds(plot);
    let mut builder = ChartBuilder::on(&area);
    builder
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70);
    let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
    match (plot.log_x, plot.log_y) {
        (false, false) => draw_chart(plot, builder.build_cartesian_2d(xs, ys).map_err(e)?)?,
        (true, false) => draw_chart(
            plot,
            builder.build_cartesian_2d(log_axis(xs), ys).map_err(e)?,
        )?,
        (false, true) => draw_chart(
            plot,
            builder.build_cartesian_2d(xs, log_axis(ys)).map_err(e)?,
        )?,
        (true, true) => draw_chart(
            plot,
            builder
                .build_cartesian_2d(log_axis(xs), log_axis(ys))
                .map_err(e)?,
        )?,
    }
    Ok(())
}

/// The title's lines and font size (px) so that each line is at most `room` px wide by
/// `width(text, size)`: one line at 24 px if it fits, else broken before its last
/// parenthesis (the design numbers) onto a second line at 20 px, the size lowered to 12 px
/// at the least until the longer line fits.
fn title_lines(title: &str, room: u32, width: impl Fn(&str, u32) -> u32) -> (Vec<String>, u32) {
    if width(title, 24) <= room {
        return (vec![title.to_string()], 24);
    }
    let lines: Vec<String> = match title.rfind(" (") {
        Some(i) if i > 0 => vec![title[..i].to_string(), title[i + 1..].to_string()],
        _ => vec![title.to_string()],
    };
    let fits = |size: u32| lines.iter().all(|l| width(l, size) <= room);
    let size = (12..=20).rev().find(|&s| fits(s)).unwrap_or(12);
    (lines, size)
}

/// Grid, axis labels, series and legend on a chart with any kind of axes.
fn draw_chart<'a, 'b: 'a, X, Y>(plot: &Plot, mut chart: Chart<'a, 'b, X, Y>) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235));
    let (xs, ys) = data_bounds(plot);
    let (x_span, y_span) = (xs.end - xs.start, ys.end - ys.start);
    let x_label = |v: &f64| tick_label(*v, x_span);
    let y_label = |v: &f64| tick_label(*v, y_span);
    if plot.log_x {
        mesh.x_label_formatter(&log_tick_label);
    } else {
        mesh.x_label_formatter(&x_label);
    }
    if plot.log_y {
        mesh.y_label_formatter(&log_tick_label);
    } else {
        mesh.y_label_formatter(&y_label);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    for series in &plot.series {
        draw_series(
            &mut chart,
            series,
            (plot.log_x, plot.log_y),
            (ys.start, ys.end),
        )?;
    }
    draw_legend(&mut chart, plot.legend)
}

fn draw_series<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    series: &Series,
    log: (bool, bool),
    (bottom, top): (f64, f64),
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let color = palette(series.color);
    let points = series.points.iter().copied().filter(|&p| drawable(p, log));
    let annotation = match series.style {
        Style::Vertical => chart.draw_series(
            series
                .points
                .iter()
                .filter(|p| drawable((p.0, bottom), log))
                .map(|p| dashed(vec![(p.0, bottom), (p.0, top)], color)),
        ),
        Style::Line => chart.draw_series(LineSeries::new(points, color.stroke_width(2))),
        Style::Markers => {
            chart.draw_series(points.map(|p| Circle::new(p, 4, color.stroke_width(2))))
        }
        Style::Ring => chart.draw_series(points.map(|p| Circle::new(p, 10, color.stroke_width(3)))),
        Style::ErrorBars => chart.draw_series(
            series
                .points
                .chunks_exact(2)
                .filter(|bar| drawable(bar[0], log) && drawable(bar[1], log))
                .map(|bar| PathElement::new(vec![bar[0], bar[1]], color.stroke_width(2))),
        ),
    }
    .map_err(|e| e.to_string())?;
    // an unlabelled series (a second phase boundary, the markers of a labelled line) has
    // no legend row
    if series.label.is_empty() {
        return Ok(());
    }
    let style = series.style;
    annotation
        .label(series.label.as_str())
        .legend(move |(x, y)| match style {
            Style::Line => {
                PathElement::new([(x, y), (x + 24, y)], color.stroke_width(2)).into_dyn()
            }
            Style::Vertical => dashed(vec![(x, y), (x + 24, y)], color).into_dyn(),
            Style::Markers => Circle::new((x + 12, y), 4, color.stroke_width(2)).into_dyn(),
            Style::Ring => Circle::new((x + 12, y), 7, color.stroke_width(3)).into_dyn(),
            Style::ErrorBars => {
                PathElement::new([(x + 12, y - 7), (x + 12, y + 7)], color.stroke_width(2))
                    .into_dyn()
            }
        });
    Ok(())
}

fn draw_legend<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    corner: LegendCorner,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let position = match corner {
        LegendCorner::UpperLeft => SeriesLabelPosition::UpperLeft,
        LegendCorner::UpperRight => SeriesLabelPosition::UpperRight,
        LegendCorner::LowerLeft => SeriesLabelPosition::LowerLeft,
        LegendCorner::LowerRight => SeriesLabelPosition::LowerRight,
    };
    chart
        .configure_series_labels()
        .position(position)
        .margin(12)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// A dashed line through `points` (a marked value, not data: phase boundaries, a step-out).
fn dashed<C: Clone>(
    points: Vec<C>,
    color: RGBColor,
) -> DashedPathElement<std::vec::IntoIter<C>, u32> {
    DashedPathElement::new(points, 9, 6, color.stroke_width(2))
}

/// A logarithmic axis' tick label: the value to nine significant digits, without a trailing
/// `.0`, and with an exponent outside [1e-4, 1e6) (`2e-5`, not `0.00002`): its ticks span
/// decades, so no one number of decimals suits them all.
fn log_tick_label(value: &f64) -> String {
    let value: f64 = format!("{value:.8e}").parse().unwrap_or(*value);
    if value == 0.0 {
        "0".to_string()
    } else if (1e-4..1e6).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// A tick label for `v` on an axis spanning `span`: enough decimals for ticks about a
/// tenth of the span apart, trailing zeros dropped, never "-0"; in scientific notation on an
/// axis spanning less than 1e-3 or 1e6 and more, where decimals would run long.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    if span.is_finite() && span > 0.0 && !(1e-3..1e6).contains(&span) {
        return scientific_tick_label(v, span);
    }
    let decimals = if span.is_finite() && span > 0.0 {
        (2.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        &text
    };
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// `v` as `m e k`, the mantissa with the digits ticks a tenth of `span` apart need.
fn scientific_tick_label(v: f64, span: f64) -> String {
    if v.abs() < 1e-9 * span {
        return "0".to_string();
    }
    let digits = (v.abs().log10().floor() - span.log10().floor() + 1.0).clamp(0.0, 12.0) as usize;
    let text = format!("{v:.digits$e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => text,
    }
}

/// A logarithmic axis over `range` with [`log_ticks`]' ticks.
fn log_axis(range: Range<f64>) -> WithKeyPoints<LogCoord<f64>> {
    let (labelled, light) = log_ticks(&range);
    range
        .log_scale()
        .with_key_points(labelled)
        .with_light_points(light)
}

/// The ticks of a logarithmic axis inside `range`: the labelled ones and the light grid lines.
/// Labels at 1, 2 and 5 × 10^k over up to 3.5 decades, at the powers of ten over more (every
/// n-th power beyond ten decades), at every 1 … 9 × 10^k when that would give fewer than two;
/// light lines at 1 … 9 × 10^k (at the powers beyond ten decades). Plotters' own ticks start at
/// the first power of ten inside the range, so a range starting inside a decade had no label
/// there, and put a bold and a light point on each power, drawing its label twice.
fn log_ticks(range: &Range<f64>) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (range.start.min(range.end), range.start.max(range.end));
    if !(lo > 0.0 && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let decades = (hi / lo).log10();
    let step = (decades / 10.0).ceil().max(1.0) as i32;
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12);
    let ticks = |mantissas: &[f64], every: i32| -> Vec<f64> {
        (k0..=k1)
            .filter(|k| k.rem_euclid(every) == 0)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(inside)
            .collect()
    };
    let all = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    let light = if decades > 10.0 {
        ticks(&[1.0], 1)
    } else {
        ticks(&all, 1)
    };
    let mut labelled = if decades <= 3.5 {
        ticks(&[1.0, 2.0, 5.0], 1)
    } else {
        ticks(&[1.0], step)
    };
    if labelled.len() < 2 {
        labelled = ticks(&all, 1);
    }
    (labelled, light)
}

/// Whether a point can be drawn: finite, and > 0 along a logarithmic axis (`log` = x, y).
fn drawable((x, y): (f64, f64), (log_x, log_y): (bool, bool)) -> bool {
    x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0)
}

/// Axis ranges covering every drawable point, padded by 5% (a flat range gets ±1 or ±10%;
/// a logarithmic range 5% of its decades).
fn data_bounds(plot: &Plot) -> (Range<f64>, Range<f64>) {
    let log = (plot.log_x, plot.log_y);
    let (verticals, others): (Vec<&Series>, Vec<&Series>) =
        plot.series.iter().partition(|s| s.style == Style::Vertical);
    let finite: Vec<(f64, f64)> = others
        .iter()
        .flat_map(|s| s.points.iter())
        .copied()
        .filter(|&p| drawable(p, log))
        .collect();
    // a vertical line widens the time axis, never the value axis
    let vertical_xs = verticals
        .iter()
        .flat_map(|s| s.points.iter())
        .map(|p| p.0)
        .filter(|&x| drawable((x, 1.0), log));
    let axis = |log: bool, values: Vec<f64>| {
        if log {
            padded_log(values.into_iter())
        } else {
            padded(values.into_iter())
        }
    };
    let xs = axis(
        plot.log_x,
        finite.iter().map(|p| p.0).chain(vertical_xs).collect(),
    );
    let ys = axis(plot.log_y, finite.iter().map(|p| p.1).collect());
    (xs, ys)
}

/// [`padded`] in log10 of positive values, back in the values (1..10 when there are none).
fn padded_log(values: impl Iterator<Item = f64>) -> Range<f64> {
    let mut values = values.peekable();
    if values.peek().is_none() {
        return 1.0..10.0;
    }
    let logs = padded(values.map(f64::log10));
    10f64.powf(logs.start)..10f64.powf(logs.end)
}

fn padded(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        (0.1 * lo.abs()).max(1.0)
    };
    (lo - pad)..(hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Paths through the lower right and the upper left leave the other two corners free;
    /// the first free one in the order asked for is taken.
    #[test]
    fn the_legend_goes_to_a_corner_the_data_leave_free() {
        let mut plot = Plot::new("t", "x", "y");
        let diagonal: Vec<(f64, f64)> = (0..=20)
            .map(|i| (f64::from(i), f64::from(20 - i)))
            .collect();
        plot.series.push(Series::line("a path", diagonal, 0));
        let order = [
            LegendCorner::UpperLeft,
            LegendCorner::LowerRight,
            LegendCorner::LowerLeft,
            LegendCorner::UpperRight,
        ];
        assert_eq!(plot.quietest_corner(&order), LegendCorner::LowerLeft);
        let rising: Vec<(f64, f64)> = (0..=20).map(|i| (f64::from(i), f64::from(i))).collect();
        plot.series = vec![Series::line("a path", rising, 0)];
        assert_eq!(plot.quietest_corner(&order), LegendCorner::UpperLeft);
    }

    #[test]
    fn bounds_pad_and_handle_flat_and_empty_data() {
        assert_eq!(padded([0.0, 10.0].into_iter()), -0.5..10.5);
        assert_eq!(padded([2.0].into_iter()), 1.0..3.0);
        assert_eq!(padded(std::iter::empty()), 0.0..1.0);
        let r = padded_log([10.0, 1000.0].into_iter());
        assert!((r.start.log10() - 0.9).abs() < 1e-12 && (r.end.log10() - 3.1).abs() < 1e-12);
        assert_eq!(padded_log(std::iter::empty()), 1.0..10.0);
    }

    #[test]
    fn error_bars_span_the_value_plus_minus_its_error_and_widen_the_bounds() {
        let bars = Series::error_bars("e", &[(1.0, -5.0, 0.5), (2.0, -4.0, 2.0)], 0);
        assert_eq!(
            bars.points,
            [(1.0, -5.5), (1.0, -4.5), (2.0, -6.0), (2.0, -2.0)]
        );
        let mut plot = Plot::new("bars", "x", "y");
        plot.series
            .push(Series::markers("V", vec![(1.0, -5.0), (2.0, -4.0)], 0));
        plot.series.push(bars);
        let (_, ys) = data_bounds(&plot);
        assert!(ys.start < -6.0 && ys.end > -2.0, "{ys:?}");
    }

    #[test]
    fn log_ticks_label_one_two_five_inside_the_range_once_each() {
        // the explorer sweep's 50 … 2000 rad/s, padded: labels from 50 on, not from 100
        let (labelled, light) = log_ticks(&(41.5..2411.0));
        assert_eq!(labelled, [50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0]);
        assert_eq!(light.first(), Some(&50.0));
        assert_eq!(light.last(), Some(&2000.0));
        assert_eq!(light.iter().filter(|v| **v == 100.0).count(), 1);
        // many decades: powers of ten only, every second one beyond ten decades
        let (labelled, _) = log_ticks(&(1e-3..1e3));
        assert_eq!(labelled, [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3]);
        let (labelled, light) = log_ticks(&(1.5e-13..2.0));
        assert_eq!(labelled.len(), 7, "{labelled:?}");
        assert_eq!(light.len(), 13, "{light:?}");
        // within one decade: every 1 … 9 × 10^k labelled rather than fewer than two
        assert_eq!(log_ticks(&(3.5..8.5)).0, [4.0, 5.0, 6.0, 7.0, 8.0]);
        assert!(log_ticks(&(0.0..1.0)).0.is_empty());
    }

    #[test]
    fn a_long_title_breaks_before_its_parenthesis_and_shrinks_to_fit() {
        // 10 px a character at 20 px: widths proportional to length and size
        let width = |text: &str, size: u32| (text.chars().count() as u32) * size / 2;
        let short = "sweep: V against ω";
        assert_eq!(
            title_lines(short, 900, width),
            (vec![short.to_string()], 24)
        );
        let long = "paper-protocol-a: swimming velocity against protocol.period (M_n = 100 1/mm, F_n = 7.54–75.4)";
        let (lines, size) = title_lines(long, 700, width);
        assert_eq!(
            lines,
            [
                "paper-protocol-a: swimming velocity against protocol.period",
                "(M_n = 100 1/mm, F_n = 7.54–75.4)"
            ]
        );
        assert!(
            lines.iter().all(|l| width(l, size) <= 700) && size <= 20,
            "{size}"
        );
        // no room at all: the smallest size, not a panic
        assert_eq!(title_lines(long, 10, width).1, 12);
    }

    #[test]
    fn tick_labels_are_short_and_never_negative_zero() {
        assert_eq!(tick_label(-0.0, 0.6), "0");
        assert_eq!(tick_label(-1e-17, 0.6), "0");
        assert_eq!(tick_label(0.1, 0.6), "0.1");
        assert_eq!(tick_label(-0.25, 0.6), "-0.25");
        assert_eq!(tick_label(2.0, 6.0), "2");
        assert_eq!(tick_label(1.5, 6.0), "1.5");
        assert_eq!(tick_label(20.0, 300.0), "20");
        assert_eq!(tick_label(-1.8e-5, 2e-5), "-1.8e-5");
        assert_eq!(tick_label(-2e-6, 2e-5), "-2e-6");
        assert_eq!(tick_label(1e-22, 2e-5), "0");
        assert_eq!(tick_label(2.5e7, 3e7), "2.5e7");
    }

    #[test]
    fn log_tick_labels_are_short_and_keep_small_and_large_values_readable() {
        let labels: Vec<String> = [50.0, 0.1 + 0.2, -3.5, 0.0, 2e-5, 1.5e7, 1000.0, 1e-12]
            .iter()
            .map(log_tick_label)
            .collect();
        assert_eq!(
            labels,
            ["50", "0.3", "-3.5", "0", "2e-5", "1.5e7", "1000", "1e-12"]
        );
    }

    #[test]
    fn a_log_x_plot_skips_points_at_or_below_zero() {
        let mut plot = Plot::new("log", "x", "y");
        plot.log_x = true;
        let points = vec![(-1.0, 5.0), (0.0, 7.0), (10.0, 1.0), (100.0, 2.0)];
        plot.series.push(Series::markers("data", points, 0));
        let (xs, ys) = data_bounds(&plot);
        assert!(
            xs.start > 0.0 && xs.start < 10.0 && xs.end > 100.0,
            "{xs:?}"
        );
        assert_eq!(ys, 0.95..2.05);
    }

    #[test]
    fn a_log_y_plot_skips_points_at_or_below_zero_and_pads_in_decades() {
        let mut plot = Plot::new("log y", "x", "y");
        plot.log_y = true;
        let points = vec![(1.0, 0.0), (2.0, -3.0), (3.0, 1e-4), (4.0, 1e-2)];
        plot.series.push(Series::markers("data", points, 0));
        let (xs, ys) = data_bounds(&plot);
        // only the drawable points count: x from 3 to 4
        assert!(
            (xs.start - 2.95).abs() < 1e-12 && (xs.end - 4.05).abs() < 1e-12,
            "{xs:?}"
        );
        // 5% of the two decades either side
        assert!((ys.start.log10() + 4.1).abs() < 1e-12, "{ys:?}");
        assert!((ys.end.log10() + 1.9).abs() < 1e-12, "{ys:?}");
    }

    #[test]
    fn writes_a_png_with_lines_markers_and_legend() {
        let dir = std::env::temp_dir().join(format!("magswim-plot-{}", std::process::id()));
        let path = dir.join("sine.png");
        let mut plot = Plot::new("sin and samples", "x (rad)", "y (-)");
        let line: Vec<_> = (0..=100)
            .map(|i| i as f64 * 0.0628)
            .map(|x| (x, x.sin()))
            .collect();
        let dots: Vec<_> = (0..=10)
            .map(|i| i as f64 * 0.628)
            .map(|x| (x, x.sin()))
            .collect();
        plot.series.push(Series::line("sin x", line, 0));
        plot.series.push(Series::markers("samples", dots, 1));
        plot.legend = LegendCorner::LowerLeft;
        write_png(&plot, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temp file left"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}
