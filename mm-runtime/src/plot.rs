//! Figures: panels of line plots drawn with plotters into an RGB buffer and written as PNG (or
//! as GIF frames by the animation).
//!
//! Conventions every figure follows: axes carry units in their labels; tick labels never read
//! `-0.0`; log-scale panels plot |value| with decade labels; a figure's legend sits in the corner
//! of its panel that the data leaves free; colours come from one ten-colour palette, so curves in
//! one panel never share a colour while there are at most ten.

use crate::error::OutputError;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font once (plotters' ab_glyph text needs one).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The palette (Matplotlib's tab10).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// How a panel's y axis is scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Logarithmic in |y| (zeros are drawn at the lower bound).
    Log,
}

/// One curve.
pub struct Series<'a> {
    /// Legend label (no legend entry when empty).
    pub label: String,
    /// (x, y) points.
    pub points: &'a [(f64, f64)],
    /// Palette index.
    pub color: usize,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// A circle at every point (for curves of a few points).
    pub markers: bool,
    /// Line width, pixels.
    pub width: u32,
    /// Black instead of the palette colour (a reference curve drawn over the others).
    pub black: bool,
}

impl<'a> Series<'a> {
    /// A solid curve with a label and a palette colour.
    pub fn new(label: impl Into<String>, points: &'a [(f64, f64)], color: usize) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            dashed: false,
            markers: false,
            width: 2,
            black: false,
        }
    }

    /// The same curve in black.
    pub fn black(mut self) -> Self {
        self.black = true;
        self
    }

    /// The same curve, `width` pixels wide.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// The same curve, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same curve with a circle at every point.
    pub fn markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// One panel of a figure.
pub struct Panel<'a> {
    /// Title.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// y scale.
    pub scale: Scale,
    /// x range; from the data when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Equal scales on both axes (for x-y paths).
    pub equal_aspect: bool,
    /// y is a count: ticks at integers only.
    pub integer_y: bool,
}

impl<'a> Panel<'a> {
    /// A linear panel.
    pub fn new(title: impl Into<String>, x_label: &str, y_label: &str) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            scale: Scale::Linear,
            x_range: None,
            equal_aspect: false,
            integer_y: false,
        }
    }

    /// y is a count (a histogram's): ticks at integers only.
    pub fn counts(mut self) -> Self {
        self.integer_y = true;
        self
    }

    /// Adds a curve.
    pub fn with(mut self, s: Series<'a>) -> Self {
        self.series.push(s);
        self
    }

    /// Log scale in |y|.
    pub fn log(mut self) -> Self {
        self.scale = Scale::Log;
        self
    }

    /// Restricts the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
}

/// A figure: panels on a grid, filled row by row.
pub struct Figure<'a> {
    /// Panels.
    pub panels: Vec<Panel<'a>>,
    /// Number of columns.
    pub cols: usize,
    /// Size of one panel, pixels.
    pub panel_size: (u32, u32),
    /// Font size of panel titles, pixels.
    pub title_size: u32,
}

impl<'a> Figure<'a> {
    /// A figure with one column of 900 x 300 panels.
    pub fn column(panels: Vec<Panel<'a>>) -> Self {
        Figure {
            panels,
            cols: 1,
            panel_size: (900, 300),
            title_size: 20,
        }
    }

    /// A figure with `cols` columns of panels of `size`.
    pub fn grid(panels: Vec<Panel<'a>>, cols: usize, size: (u32, u32)) -> Self {
        Figure {
            panels,
            cols: cols.max(1),
            panel_size: size,
            title_size: if size.0 < 400 { 14 } else { 20 },
        }
    }

    /// Size of the whole figure, pixels.
    pub fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().div_ceil(self.cols).max(1);
        (
            self.panel_size.0 * self.cols as u32,
            self.panel_size.1 * rows as u32,
        )
    }

    /// Renders the figure and writes it as a PNG file.
    pub fn save(&self, path: &Path) -> Result<(), OutputError> {
        let (w, h) = self.size();
        let mut buf = vec![255u8; (w * h * 3) as usize];
        self.render(&mut buf)?;
        write_png(path, &buf, w, h)
    }

    /// Renders the figure into an RGB buffer of [`Figure::size`].
    pub fn render(&self, buf: &mut [u8]) -> Result<(), OutputError> {
        register_font();
        let (w, h) = self.size();
        let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(OutputError::draw)?;
        let rows = self.panels.len().div_ceil(self.cols).max(1);
        let areas = root.split_evenly((rows, self.cols));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(area, panel, self.title_size)?;
        }
        root.present().map_err(OutputError::draw)
    }
}

/// A histogram of the log10 of the positive finite `values` as a step curve (x: log10 value,
/// y: count), with `bins` bins spanning the data.
pub fn log_histogram(values: &[f64], bins: usize) -> Vec<(f64, f64)> {
    let logs: Vec<f64> = values
        .iter()
        .filter(|v| v.is_finite() && **v > 0.0)
        .map(|v| v.log10())
        .collect();
    if logs.is_empty() {
        return Vec::new();
    }
    let lo = logs.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &logs {
        let b = (((x - lo) / w) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let mut pts = vec![(lo, 0.0)];
    for (b, c) in counts.iter().enumerate() {
        let (a, z) = (lo + b as f64 * w, lo + (b + 1) as f64 * w);
        pts.push((a, *c as f64));
        pts.push((z, *c as f64));
    }
    pts.push((hi, 0.0));
    pts
}

/// Writes an RGB buffer as a PNG file.
pub fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), OutputError> {
    let err = |e: &dyn std::fmt::Display| OutputError::file(path, e);
    let file = std::fs::File::create(path).map_err(|e| err(&e))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = enc.write_header().map_err(|e| err(&e))?;
    writer.write_image_data(rgb).map_err(|e| err(&e))
}

/// A tick label for `v` on an axis whose ticks are about `step` apart: the fewest decimals that
/// show the tick value (ticks sit at round values), scientific notation for very large or small
/// magnitudes, and never `-0`.
pub fn tick_label(v: f64, step: f64) -> String {
    let step = step.abs().max(f64::MIN_POSITIVE);
    if v.abs() < 1e-9 * step {
        return "0".into();
    }
    let mag = v.abs();
    if !(1e-3..1e5).contains(&mag) {
        let digits = ((mag / step).log10().ceil().max(1.0) as usize).min(6);
        return format!("{:.*e}", digits.saturating_sub(1), v);
    }
    let decimals = (0..=9)
        .find(|&d| {
            let p = 10f64.powi(d);
            ((v * p).round() / p - v).abs() <= 1e-6 * step
        })
        .unwrap_or(9) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

fn data_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    lo.is_finite().then_some((lo, hi))
}

fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let pad = ((hi - lo) * frac).max(1e-9 * hi.abs().max(lo.abs()).max(1.0));
    (lo - pad, hi + pad)
}

/// The place for the legend: of the eight border cells of a 3 x 3 grid over the plot area, the
/// one where the fewest points fall (corners first on ties).
fn free_corner(points: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
    let mut count = [[0usize; 3]; 3];
    for &(x, y) in points {
        let fx = ((x - xr.0) / (xr.1 - xr.0)).clamp(0.0, 0.999);
        let fy = ((y - yr.0) / (yr.1 - yr.0)).clamp(0.0, 0.999);
        count[(fy * 3.0) as usize][(fx * 3.0) as usize] += 1;
    }
    use SeriesLabelPosition as P;
    // (row from the bottom, column from the left, position), corners first.
    let cells = [
        (2, 2, P::UpperRight),
        (2, 0, P::UpperLeft),
        (0, 2, P::LowerRight),
        (0, 0, P::LowerLeft),
        (1, 2, P::MiddleRight),
        (2, 1, P::UpperMiddle),
        (0, 1, P::LowerMiddle),
        (1, 0, P::MiddleLeft),
    ];
    let mut best = 0;
    for (i, c) in cells.iter().enumerate() {
        if count[c.0][c.1] < count[cells[best].0][cells[best].1] {
            best = i;
        }
    }
    match best {
        0 => P::UpperRight,
        1 => P::UpperLeft,
        2 => P::LowerRight,
        3 => P::LowerLeft,
        4 => P::MiddleRight,
        5 => P::UpperMiddle,
        6 => P::LowerMiddle,
        _ => P::MiddleLeft,
    }
}

/// The y values a panel plots: as given, or log10 |y| clamped at `floor` for a log panel.
fn transformed(panel: &Panel<'_>, floor: f64) -> Vec<Vec<(f64, f64)>> {
    panel
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|&(x, y)| match panel.scale {
                    Scale::Linear => (x, y),
                    Scale::Log => (x, y.abs().max(floor).log10()),
                })
                .collect()
        })
        .collect()
}

/// The smallest value a log panel shows: it spans at most 14 decades below its largest value
/// (0 for a linear panel).
fn log_floor(panel: &Panel<'_>) -> f64 {
    let in_x = |x: f64| panel.x_range.is_none_or(|(a, b)| x >= a && x <= b);
    match panel.scale {
        Scale::Linear => 0.0,
        Scale::Log => {
            let values = || {
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter().filter(|p| in_x(p.0)).map(|p| p.1.abs()))
            };
            let top = values().fold(0.0f64, f64::max);
            let low = values().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
            low.max(top * 1e-14).max(f64::MIN_POSITIVE)
        }
    }
}

/// The axes' ranges of a panel showing `visible` (transformed) points in an area `height`
/// pixels high: the data's, padded, with headroom above for a legend unless it goes to a
/// corner (`corner_legend`), square for equal scales.
fn ranges(
    panel: &Panel<'_>,
    visible: &[(f64, f64)],
    height: u32,
    corner_legend: bool,
) -> ((f64, f64), (f64, f64)) {
    let xr = panel
        .x_range
        .or_else(|| data_range(visible.iter().map(|p| p.0)))
        .unwrap_or((0.0, 1.0));
    let mut yr = data_range(visible.iter().map(|p| p.1)).unwrap_or((-1.0, 1.0));
    let mut xr = if panel.x_range.is_some() {
        xr
    } else {
        padded(xr, 0.0)
    };
    match panel.scale {
        Scale::Linear => yr = padded(yr, 0.05),
        Scale::Log => yr = (yr.0.floor(), (yr.1 + 0.05).ceil().max(yr.0.floor() + 1.0)),
    }
    // Headroom above the data for the legend (about 18 px per entry in a plot area of the
    // panel's height less its margins), so that it never covers a curve.
    // (A log panel has none: its axis stays fitted to the data, within a decade above it,
    // and its legend goes to the emptiest corner, like an x-y path's.)
    let entries = panel.series.iter().filter(|s| !s.label.is_empty()).count();
    if entries > 0 && !corner_legend {
        let plot_h = (height as f64 - 90.0).max(50.0);
        let frac = ((18.0 * entries as f64 + 16.0) / plot_h).min(0.7);
        let top = yr.1 + (yr.1 - yr.0) * frac / (1.0 - frac);
        yr.1 = top;
    }
    if panel.equal_aspect {
        let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
        let half = 0.5 * (xr.1 - xr.0).max(yr.1 - yr.0) * 1.25;
        xr = (cx - half, cx + half);
        yr = (cy - half, cy + half);
    }
    (xr, yr)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel<'_>,
    title_size: u32,
) -> Result<(), OutputError> {
    let in_x = |x: f64| panel.x_range.is_none_or(|(a, b)| x >= a && x <= b);
    let data = transformed(panel, log_floor(panel));
    let visible: Vec<(f64, f64)> = data
        .iter()
        .flatten()
        .copied()
        .filter(|p| in_x(p.0))
        .collect();
    let corner_legend = panel.equal_aspect || panel.scale == Scale::Log;
    let (xr, yr) = ranges(panel, &visible, area.dim_in_pixel().1, corner_legend);
    let (w, h) = area.dim_in_pixel();
    let (plot_w, plot_h) = (w.saturating_sub(90).max(50), h.saturating_sub(90).max(50));
    let area = if panel.equal_aspect {
        // A square plot area, centred.
        let side = plot_w.min(plot_h);
        let mx = (w - side - 80) / 2;
        let my = (h - side - 80) / 2;
        area.margin(my, my, mx, mx)
    } else {
        area.clone()
    };
    let mut chart = ChartBuilder::on(&area)
        .caption(&panel.title, ("sans-serif", title_size))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(if panel.equal_aspect { 60 } else { 75 })
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(OutputError::draw)?;
    let x_step = (xr.1 - xr.0) / 8.0;
    let y_step = (yr.1 - yr.0) / 6.0;
    let log = panel.scale == Scale::Log;
    let integer = panel.integer_y;
    let x_fmt = move |v: &f64| tick_label(*v, x_step);
    let y_fmt = move |v: &f64| {
        if integer {
            // Counts: integer labels only.
            if (v - v.round()).abs() < 1e-6 {
                format!("{}", v.round() as i64)
            } else {
                String::new()
            }
        } else if log {
            // Decade labels only.
            if (v - v.round()).abs() < 1e-6 {
                format!("1e{}", v.round() as i64)
            } else {
                String::new()
            }
        } else {
            tick_label(*v, y_step)
        }
    };
    let y_labels = if log {
        ((yr.1 - yr.0).round() as usize + 1).clamp(2, 15)
    } else if integer {
        // At most one label per integer.
        ((yr.1 - yr.0).floor() as usize + 1).clamp(2, 7)
    } else {
        7
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(9)
        .y_labels(y_labels)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(OutputError::draw)?;
    let mut labelled = false;
    for (s, pts) in panel.series.iter().zip(&data) {
        let color = if s.black {
            BLACK
        } else {
            PALETTE[s.color % PALETTE.len()]
        };
        let (style, width) = (color.stroke_width(s.width), s.width);
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| in_x(p.0)).collect();
        if s.markers {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(OutputError::draw)?;
        }
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(OutputError::draw)?
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(OutputError::draw)?
        };
        if !s.label.is_empty() {
            labelled = true;
            anno.label(s.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(width))
            });
        }
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(if corner_legend {
                free_corner(&visible, xr, yr)
            } else {
                SeriesLabelPosition::UpperRight
            })
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(OutputError::draw)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn tick_labels_never_read_minus_zero() {
        assert_eq!(tick_label(-0.0, 0.1), "0");
        assert_eq!(tick_label(-1e-17, 0.1), "0");
        assert_eq!(tick_label(-1e-12, 0.5), "0");
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(0.5, 0.1), "0.5");
        assert_eq!(tick_label(-1.25, 0.25), "-1.25");
        assert_eq!(tick_label(20.0, 10.0), "20");
        assert_eq!(tick_label(2e-5, 1e-5), "2e-5");
        for k in -50..50 {
            let v = k as f64 * 0.1 - 1e-15;
            let s = tick_label(v, 0.1);
            assert!(
                !s.starts_with("-0") || s.len() > 2 && s != "-0.0",
                "{v}: {s}"
            );
            assert_ne!(s, "-0.0");
            assert_ne!(s, "-0");
        }
    }
}
