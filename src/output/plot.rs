//! PNG plots: several series (lines or markers) over one pair of axes (each linear or
//! logarithmic), with a legend.
//!
//! Text is drawn with the DejaVu Sans font embedded in the binary (registered once as
//! "sans-serif"), so plots render on a machine without any font packages.

use super::atomic::write_atomic_with;
use super::OutputError;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use plotters::style::FontStyle;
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
    ensure_font().map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomic_with(path, |tmp| render(plot, tmp).map_err(std::io::Error::other))
}

/// The chart of a plot: each axis linear or logarithmic (`X`, `Y`).
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

fn render(plot: &Plot, file: &Path) -> Result<(), String> {
    let root = BitMapBackend::new(file, plot.size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (xs, ys) = data_bounds(plot);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&plot.title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70);
    let e = |e: plotters::drawing::DrawingAreaErrorKind<_>| e.to_string();
    match (plot.log_x, plot.log_y) {
        (false, false) => draw_chart(plot, builder.build_cartesian_2d(xs, ys).map_err(e)?)?,
        (true, false) => draw_chart(
            plot,
            builder.build_cartesian_2d(xs.log_scale(), ys).map_err(e)?,
        )?,
        (false, true) => draw_chart(
            plot,
            builder.build_cartesian_2d(xs, ys.log_scale()).map_err(e)?,
        )?,
        (true, true) => draw_chart(
            plot,
            builder
                .build_cartesian_2d(xs.log_scale(), ys.log_scale())
                .map_err(e)?,
        )?,
    }
    root.present().map_err(|e| e.to_string())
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
    if plot.log_x {
        mesh.x_label_formatter(&log_label)
            .x_labels(log_key_points(&xs))
            .x_max_light_lines(1);
    }
    if plot.log_y {
        mesh.y_label_formatter(&log_label)
            .y_labels(log_key_points(&ys))
            .y_max_light_lines(1);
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
                .map(|p| PathElement::new(vec![(p.0, bottom), (p.0, top)], color.stroke_width(2))),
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
            Style::Line | Style::Vertical => {
                PathElement::new([(x, y), (x + 24, y)], color.stroke_width(2)).into_dyn()
            }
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

/// A logarithmic axis' tick label: the value at 1, 2 and 5 × 10^k, no label between (the
/// ticks at 3, 4, 6, … × 10^k crowd together).
fn log_label(value: &f64) -> String {
    let mantissa = value / 10f64.powf(value.log10().floor());
    let shown = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m);
    if shown {
        format!("{}", (value * 1e9).round() / 1e9)
    } else {
        String::new()
    }
}

/// The key-point budget of a logarithmic axis over `range`: plotters puts 1, 2, … 9 × 10^k
/// on each decade when the budget is 10 to 100 per decade (more gives lines at 1.1, 1.2, …,
/// which crowd into a grey band below each power of ten), and [`log_label`] labels 1, 2, 5.
/// One key point per light line keeps the light lines on the same values.
fn log_key_points(range: &Range<f64>) -> usize {
    let decades = (range.end / range.start).log10().floor().max(1.0) as usize;
    12 * decades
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

/// [`padded`] in log10 of positive values, back in the values, the start lowered to a power
/// of ten (1..10 when there are none): plotters puts a logarithmic axis' ticks from the first
/// power of ten in the range on, so a range starting inside a decade would have none there.
fn padded_log(values: impl Iterator<Item = f64>) -> Range<f64> {
    let mut values = values.peekable();
    if values.peek().is_none() {
        return 1.0..10.0;
    }
    let logs = padded(values.map(f64::log10));
    // a hair below the power, so that rounding in powf cannot push plotters' first tick up a decade
    10f64.powf(logs.start.floor()) * (1.0 - 1e-9)..10f64.powf(logs.end)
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

    #[test]
    fn bounds_pad_and_handle_flat_and_empty_data() {
        assert_eq!(padded([0.0, 10.0].into_iter()), -0.5..10.5);
        assert_eq!(padded([2.0].into_iter()), 1.0..3.0);
        assert_eq!(padded(std::iter::empty()), 0.0..1.0);
        let r = padded_log([10.0, 1000.0].into_iter());
        assert!((r.start.log10() - 0.0).abs() < 1e-9 && (r.end.log10() - 3.1).abs() < 1e-12);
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
    fn log_axis_labels_only_one_two_and_five() {
        let labels: Vec<String> = [100.0, 200.0, 300.0, 500.0, 700.0, 1000.0, 0.05, 2000.0]
            .iter()
            .map(log_label)
            .collect();
        assert_eq!(
            labels,
            ["100", "200", "", "500", "", "1000", "0.05", "2000"]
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
        // 10^−4.1 lowered to the decade's power of ten
        assert!((ys.start.log10() + 5.0).abs() < 1e-9, "{ys:?}");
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
