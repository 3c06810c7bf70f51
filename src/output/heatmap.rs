//! PNG colour maps: a scalar on a regular grid as coloured cells (perceptually uniform,
//! colour-blind-safe viridis, or a blue–white–red diverging map for signed values), a colour bar with its unit, optional overlay line segments
//! (e.g. body outlines), and grey for missing (NaN) values.
//!
//! Text uses the embedded font of [`super::plot`], so nothing depends on system fonts.

use super::atomic::write_atomic_with;
use super::plot::{ensure_font, tick_label};
use super::OutputError;
use plotters::prelude::*;
use std::path::Path;

/// A scalar field on an `nx` × `ny` grid of points spanning `x_range` × `y_range`
/// (inclusive), drawn as one cell around each point.
#[derive(Clone, Debug)]
pub struct Heatmap {
    pub title: String,
    /// Axis labels, with units.
    pub x_label: String,
    pub y_label: String,
    /// The colour bar's label: the quantity and its unit.
    pub value_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Grid points per row and per column, each ≥ 2.
    pub nx: usize,
    pub ny: usize,
    /// `nx · ny` values, x fastest, the first row at `y_range.0`; NaN (or any non-finite
    /// value) is drawn grey.
    pub values: Vec<f64>,
    /// Colour-bar range; default the finite values' minimum and maximum.
    pub value_range: Option<(f64, f64)>,
    /// Polylines drawn over the map (in axis units), clipped to the axes.
    pub lines: Vec<Vec<(f64, f64)>>,
    /// Image size in pixels. Default 900 × 760 (a square plot area beside the colour bar).
    pub size: (u32, u32),
    /// The colour map: viridis for a magnitude, a diverging map for a signed value whose
    /// zero matters (`value_range` then symmetric about it).
    pub palette: Palette,
}

/// The colour maps of a heat map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Palette {
    /// Perceptually uniform, for magnitudes.
    #[default]
    Viridis,
    /// Blue through white to red (ColorBrewer's RdBu, reversed): zero is white, the sign
    /// is the hue, for signed quantities such as a velocity component.
    Diverging,
}

impl Palette {
    /// The colour at `t` ∈ [0, 1] of the colour bar.
    pub fn at(self, t: f64) -> RGBColor {
        match self {
            Palette::Viridis => sample(&VIRIDIS, t),
            Palette::Diverging => sample(&BLUE_WHITE_RED, t),
        }
    }
}

impl Heatmap {
    /// A map of `values` with no overlay, the colour bar spanning the data.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        value_label: impl Into<String>,
        x_range: (f64, f64),
        y_range: (f64, f64),
        (nx, ny): (usize, usize),
        values: Vec<f64>,
    ) -> Heatmap {
        Heatmap {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            value_label: value_label.into(),
            x_range,
            y_range,
            nx,
            ny,
            values,
            value_range: None,
            lines: Vec::new(),
            size: (900, 760),
            palette: Palette::Viridis,
        }
    }

    /// The colour-bar range: `value_range`, or the finite data's; widened when flat.
    pub fn color_range(&self) -> (f64, f64) {
        let (lo, hi) = self.value_range.unwrap_or_else(|| {
            self.values
                .iter()
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                })
        });
        if !(lo.is_finite() && hi.is_finite()) {
            return (0.0, 1.0);
        }
        if hi > lo {
            (lo, hi)
        } else {
            let pad = (0.1 * lo.abs()).max(1e-300);
            (lo - pad, hi + pad)
        }
    }

    fn check(&self) -> Result<(), String> {
        if self.nx < 2 || self.ny < 2 {
            return Err(format!(
                "a heat map needs at least 2 × 2 points, got {} × {}",
                self.nx, self.ny
            ));
        }
        if self.values.len() != self.nx * self.ny {
            return Err(format!(
                "{} values for a {} × {} grid",
                self.values.len(),
                self.nx,
                self.ny
            ));
        }
        let ok = |(a, b): (f64, f64)| a.is_finite() && b.is_finite() && b > a;
        if !ok(self.x_range) || !ok(self.y_range) {
            return Err(format!(
                "axis ranges must be finite and increasing, got {:?} and {:?}",
                self.x_range, self.y_range
            ));
        }
        Ok(())
    }
}

/// Viridis (matplotlib's default map) sampled at nine equally spaced points.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// ColorBrewer's 9-class RdBu (Brewer, colorbrewer2.org), from blue to red.
const BLUE_WHITE_RED: [(u8, u8, u8); 9] = [
    (33, 102, 172),
    (67, 147, 195),
    (146, 197, 222),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (244, 165, 130),
    (214, 96, 77),
    (178, 24, 43),
];

/// The colour of missing values.
const MISSING: RGBColor = RGBColor(170, 170, 170);

/// Viridis at `t` ∈ [0, 1] (clamped), linear between the samples.
pub fn viridis(t: f64) -> RGBColor {
    sample(&VIRIDIS, t)
}

/// The map `samples` at `t` ∈ [0, 1] (clamped; NaN is the low end), linear between them.
fn sample(samples: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (samples.len() - 1) as f64;
    let k = (x.floor() as usize).min(samples.len() - 2);
    let f = x - k as f64;
    let (a, b) = (samples[k], samples[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Renders `map` as a PNG at `path` (temporary file, then rename; directories created).
pub fn write_heatmap_png(map: &Heatmap, path: &Path) -> Result<(), OutputError> {
    let fail = |message: String| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    };
    map.check().map_err(|m| OutputError::Data {
        path: path.to_path_buf(),
        message: m,
    })?;
    ensure_font().map_err(fail)?;
    write_atomic_with(path, |tmp| render(map, tmp).map_err(std::io::Error::other))
}

/// Width of the colour-bar panel (pixels).
const BAR_PANEL: u32 = 150;

fn render(map: &Heatmap, file: &Path) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::new(file, map.size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(&map.title, ("sans-serif", 22))
        .map_err(|e| err(&e))?;
    let width = root.dim_in_pixel().0;
    let (main, bar) = root.split_horizontally(width.saturating_sub(BAR_PANEL));
    let (x0, x1) = map.x_range;
    let (y0, y1) = map.y_range;
    let mut chart = ChartBuilder::on(&main)
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let (x_span, y_span) = (x1 - x0, y1 - y0);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&|v| tick_label(*v, x_span))
        .y_label_formatter(&|v| tick_label(*v, y_span))
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(|e| err(&e))?;
    let (lo, hi) = map.color_range();
    let dx = (x1 - x0) / (map.nx - 1) as f64;
    let dy = (y1 - y0) / (map.ny - 1) as f64;
    let cells = (0..map.ny).flat_map(|j| (0..map.nx).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let (x, y) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
            let v = map.values[j * map.nx + i];
            let color = if v.is_finite() {
                map.palette.at((v - lo) / (hi - lo))
            } else {
                MISSING
            };
            let a = ((x - 0.5 * dx).max(x0), (y - 0.5 * dy).max(y0));
            let b = ((x + 0.5 * dx).min(x1), (y + 0.5 * dy).min(y1));
            Rectangle::new([a, b], color.filled())
        }))
        .map_err(|e| err(&e))?;
    let clipped: Vec<Vec<(f64, f64)>> = map
        .lines
        .iter()
        .flat_map(|line| clip_polyline(line, map.x_range, map.y_range))
        .collect();
    // Black under white, so the lines show on both ends of the colour map.
    for style in [BLACK.stroke_width(4), WHITE.stroke_width(2)] {
        chart
            .draw_series(
                clipped
                    .iter()
                    .map(|line| PathElement::new(line.clone(), style)),
            )
            .map_err(|e| err(&e))?;
    }
    draw_color_bar(&bar, map, (lo, hi)).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

fn draw_color_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    map: &Heatmap,
    (lo, hi): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut bar = ChartBuilder::on(area)
        .margin_top(15)
        .margin_bottom(65)
        .margin_right(30)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    const STEPS: usize = 256;
    let h = (hi - lo) / STEPS as f64;
    bar.draw_series((0..STEPS).map(|k| {
        let v = lo + k as f64 * h;
        let color = map.palette.at((k as f64 + 0.5) / STEPS as f64);
        Rectangle::new([(0.0, v), (1.0, v + h)], color.filled())
    }))?;
    // The labels after the bar, so that the bar never covers them.
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| tick_label(*v, hi - lo))
        .y_desc(&map.value_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()?;
    Ok(())
}

/// The parts of `line` inside the rectangle `xr` × `yr`.
pub fn clip_polyline(line: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in line.windows(2) {
        match clip_segment([w[0], w[1]], xr, yr) {
            Some([p, q]) => {
                if current.last() != Some(&p) {
                    if current.len() > 1 {
                        pieces.push(std::mem::take(&mut current));
                    }
                    current = vec![p];
                }
                current.push(q);
            }
            None => {
                if current.len() > 1 {
                    pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

/// The part of segment `[p, q]` inside the rectangle `xr` × `yr` (Liang–Barsky), if any.
pub fn clip_segment(
    [p, q]: [(f64, f64); 2],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<[(f64, f64); 2]> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    // Each pair: the direction component against a boundary and the distance to it.
    let tests = [
        (-dx, p.0 - xr.0),
        (dx, xr.1 - p.0),
        (-dy, p.1 - yr.0),
        (dy, yr.1 - p.1),
    ];
    for (d, r) in tests {
        if d == 0.0 {
            if r < 0.0 {
                return None;
            }
        } else {
            let t = r / d;
            if d < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some([
        (p.0 + t0 * dx, p.1 + t0 * dy),
        (p.0 + t1 * dx, p.1 + t1 * dy),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_diverging_map_is_white_at_its_centre_and_blue_below_red_above() {
        let d = Palette::Diverging;
        assert_eq!(d.at(0.5), RGBColor(247, 247, 247));
        let (low, high) = (d.at(0.0), d.at(1.0));
        assert!(low.2 > low.0 && high.0 > high.2, "{low:?} {high:?}");
    }

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(2.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(viridis(0.5), RGBColor(33, 144, 141));
    }

    #[test]
    fn segments_are_clipped_to_the_axes() {
        let c = clip_segment([(-2.0, 0.5), (2.0, 0.5)], (0.0, 1.0), (0.0, 1.0)).unwrap();
        assert_eq!(c, [(0.0, 0.5), (1.0, 0.5)]);
        assert!(clip_segment([(2.0, 0.0), (3.0, 1.0)], (0.0, 1.0), (0.0, 1.0)).is_none());
        let inside = [(0.2, 0.2), (0.8, 0.7)];
        assert_eq!(clip_segment(inside, (0.0, 1.0), (0.0, 1.0)), Some(inside));
        // In, out, in again: two pieces.
        let zigzag = [(0.5, 0.5), (0.5, 1.5), (0.7, 0.5), (0.9, 0.5)];
        let pieces = clip_polyline(&zigzag, (0.0, 1.0), (0.0, 1.0));
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0], [(0.5, 0.5), (0.5, 1.0)]);
        assert_eq!(pieces[1].last(), Some(&(0.9, 0.5)));
    }

    #[test]
    fn flat_or_empty_data_get_a_usable_range() {
        let mut map = Heatmap::new(
            "t",
            "x",
            "y",
            "v",
            (0.0, 1.0),
            (0.0, 1.0),
            (2, 2),
            vec![f64::NAN; 4],
        );
        assert_eq!(map.color_range(), (0.0, 1.0));
        map.values = vec![2.0; 4];
        let (lo, hi) = map.color_range();
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn writes_a_png_with_missing_cells_and_lines() {
        let dir = std::env::temp_dir().join(format!("magswim-heatmap-{}", std::process::id()));
        let path = dir.join("map.png");
        let n = 21;
        let values = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 / 10.0 - 1.0, (k / n) as f64 / 10.0 - 1.0);
                if x * x + y * y < 0.25 {
                    f64::NAN
                } else {
                    x * x + y * y
                }
            })
            .collect();
        let mut map = Heatmap::new(
            "r² around a hole",
            "x (mm)",
            "y (mm)",
            "r² (mm²)",
            (-1.0, 1.0),
            (-1.0, 1.0),
            (n, n),
            values,
        );
        map.lines.push(vec![(-2.0, 0.0), (2.0, 0.0), (2.0, 0.5)]);
        write_heatmap_png(&map, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        map.values.pop();
        let e = write_heatmap_png(&map, &path).unwrap_err().to_string();
        assert!(e.contains("440 values for a 21 × 21 grid"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
