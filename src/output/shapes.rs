//! PNG panels of a triangle mesh's deformed shapes projected onto the y–z plane (paper
//! Fig. 5): one panel per time, every triangle's edges drawn (the magnetic segments thick,
//! with a legend), the panels after t = 0 on the same axes with equal scales in y and z, so
//! shapes, folds and the drift in z compare at a glance; the flat start on its own.
//!
//! Text uses the embedded font of [`super::plot`].

use super::atomic::write_atomic_with;
use super::plot::{ensure_font, tick_label};
use super::OutputError;
use crate::scene::swimmer_post::Shape;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Pixel size of one panel.
const PANEL: (u32, u32) = (420, 400);
/// Height of the figure title (pixels).
const TITLE: u32 = 44;
/// Panels per row, at most.
const COLUMNS: usize = 4;

/// The shapes to draw and how.
pub struct Panels<'a> {
    pub title: String,
    pub triangles: &'a [[usize; 3]],
    /// 1 for triangles drawn in the highlight colour (the magnetic segments).
    pub highlight: &'a [i32],
    pub shapes: &'a [Shape],
}

impl<'a> Panels<'a> {
    pub fn new(
        title: String,
        triangles: &'a [[usize; 3]],
        highlight: &'a [i32],
        shapes: &'a [Shape],
    ) -> Panels<'a> {
        Panels {
            title,
            triangles,
            highlight,
            shapes,
        }
    }

    /// Rows and columns of the panel grid.
    fn grid(&self) -> (usize, usize) {
        let n = self.shapes.len().max(1);
        let cols = n.min(COLUMNS);
        (n.div_ceil(cols), cols)
    }

    /// The (y, z) box holding the shapes after t = 0, or every shape when there are none
    /// (mm): the flat start is twice as wide as a folded swimmer, and would leave the
    /// folded shapes a sixth of their panels.
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let later: Vec<&Shape> = self.shapes.iter().filter(|s| s.time > 0.0).collect();
        if later.is_empty() {
            return shapes_box(self.shapes.iter());
        }
        shapes_box(later.into_iter())
    }
}

/// The (y, z) box of `shapes` (mm).
fn shapes_box<'s>(shapes: impl Iterator<Item = &'s Shape>) -> ((f64, f64), (f64, f64)) {
    let mut b = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for p in shapes.flat_map(|s| &s.x) {
        b.0 = (b.0 .0.min(p.y), b.0 .1.max(p.y));
        b.1 = (b.1 .0.min(p.z), b.1 .1.max(p.z));
    }
    b
}

/// Axis ranges around `(y, z)` bounds with equal mm per pixel on a `w` × `h` pixel area,
/// padded by 5%.
fn equal_aspect((y, z): ((f64, f64), (f64, f64)), (w, h): (u32, u32)) -> (Range<f64>, Range<f64>) {
    let (sy, sz) = ((y.1 - y.0).max(1e-9), (z.1 - z.0).max(1e-9));
    let scale = 1.05 * (sy / w.max(1) as f64).max(sz / h.max(1) as f64);
    let (cy, cz) = ((y.0 + y.1) / 2.0, (z.0 + z.1) / 2.0);
    let (hy, hz) = (scale * w as f64 / 2.0, scale * h as f64 / 2.0);
    ((cy - hy)..(cy + hy), (cz - hz)..(cz + hz))
}

/// Renders the panels as a PNG at `path` (temporary file, then rename).
pub fn write_panels_png(panels: &Panels, path: &Path) -> Result<(), OutputError> {
    if panels.shapes.is_empty() {
        return Err(OutputError::Data {
            path: path.to_path_buf(),
            message: "no shapes to draw".into(),
        });
    }
    ensure_font().map_err(|message| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomic_with(path, |tmp| {
        render(panels, tmp).map_err(std::io::Error::other)
    })
}

/// Margins and label areas of a panel (pixels).
const MARGIN: u32 = 12;
const X_LABELS: u32 = 40;
const Y_LABELS: u32 = 56;

fn render(panels: &Panels, file: &Path) -> Result<(), String> {
    let (rows, cols) = panels.grid();
    let size = (PANEL.0 * cols as u32, PANEL.1 * rows as u32 + TITLE);
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(&panels.title, ("sans-serif", 24))
        .map_err(|e| e.to_string())?;
    let bounds = panels.bounds();
    let cells = root.split_evenly((rows, cols));
    for (k, (shape, cell)) in panels.shapes.iter().zip(&cells).enumerate() {
        // the flat start on its own axes, every later shape on the shared ones
        let own = shape.time <= 0.0 && panels.shapes.len() > 1;
        let b = if own {
            shapes_box(std::iter::once(shape))
        } else {
            bounds
        };
        // the legend once, in the first panel (the flat start leaves it room)
        draw_panel(panels, shape, cell, b, k == 0)?;
    }
    root.present().map_err(|e| e.to_string())
}

fn draw_panel(
    panels: &Panels,
    shape: &Shape,
    cell: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    bounds: ((f64, f64), (f64, f64)),
    legend: bool,
) -> Result<(), String> {
    let body = cell
        .titled(&format!("t = {:.3} s", shape.time), ("sans-serif", 18))
        .map_err(|e| e.to_string())?;
    // The plot area left after the margins and label areas: equal mm per pixel in y and z.
    let (w, h) = body.dim_in_pixel();
    let area = (
        w.saturating_sub(2 * MARGIN + Y_LABELS),
        h.saturating_sub(2 * MARGIN + X_LABELS),
    );
    let (ys, zs) = equal_aspect(bounds, area);
    let (y_span, z_span) = (ys.end - ys.start, zs.end - zs.start);
    let mut chart = ChartBuilder::on(&body)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(ys, zs)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("y (mm)")
        .y_desc("z (mm)")
        .x_label_formatter(&|v| tick_label(*v, y_span))
        .y_label_formatter(&|v| tick_label(*v, z_span))
        .x_labels(5)
        .y_labels(5)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(|e| e.to_string())?;
    let elastic = RGBColor(0, 114, 178);
    let magnetic = RGBColor(213, 94, 0);
    let edges = panels.triangles.iter().enumerate().map(|(e, t)| {
        let color = if panels.highlight.get(e) == Some(&1) {
            magnetic
        } else {
            elastic
        };
        let p = |k: usize| (shape.x[t[k]].y, shape.x[t[k]].z);
        PathElement::new(vec![p(0), p(1), p(2), p(0)], color.stroke_width(1))
    });
    chart.draw_series(edges).map_err(|e| e.to_string())?;
    // the magnetic segments again, thick and on top, so the short tips show
    let tips = panels
        .triangles
        .iter()
        .enumerate()
        .filter(|(e, _)| panels.highlight.get(*e) == Some(&1));
    let tips = tips.map(|(_, t)| {
        let p = |k: usize| (shape.x[t[k]].y, shape.x[t[k]].z);
        PathElement::new(vec![p(0), p(1), p(2), p(0)], magnetic.stroke_width(3))
    });
    chart
        .draw_series(tips)
        .map_err(|e| e.to_string())?
        .label("magnetic segment")
        .legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 16, y)], magnetic.stroke_width(3))
        });
    chart
        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
        .map_err(|e| e.to_string())?
        .label("elastic")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], elastic.stroke_width(1)));
    if !legend {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_equal_mm_per_pixel() {
        let (y, z) = equal_aspect(((-10.0, 10.0), (-1.0, 1.0)), (200, 100));
        let per_px_y = (y.end - y.start) / 200.0;
        let per_px_z = (z.end - z.start) / 100.0;
        assert!((per_px_y - per_px_z).abs() < 1e-12);
        assert!(y.start < -10.0 && y.end > 10.0 && z.start < -1.0 && z.end > 1.0);
    }
}
