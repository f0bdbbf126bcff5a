//! Animations: frames of 2-D scenes (polylines and polygons in world coordinates) drawn with
//! plotters on equal axes and written as an animated GIF.

use crate::error::OutputError;
use crate::plot::{register_font, tick_label, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// A polyline or polygon in world coordinates.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Its points.
    pub points: Vec<(f64, f64)>,
    /// Closed (a polygon) or open (a polyline).
    pub closed: bool,
    /// Filled (closed shapes only).
    pub filled: bool,
    /// Palette index ([`PALETTE`]); 10 draws in light grey, 11 and above in dark grey.
    pub color: usize,
    /// Line width, pixels.
    pub width: u32,
}

impl Shape {
    /// An open polyline.
    pub fn line(points: Vec<(f64, f64)>, color: usize, width: u32) -> Shape {
        Shape {
            points,
            closed: false,
            filled: false,
            color,
            width,
        }
    }

    /// A filled polygon.
    pub fn polygon(points: Vec<(f64, f64)>, color: usize) -> Shape {
        Shape {
            points,
            closed: true,
            filled: true,
            color,
            width: 1,
        }
    }
}

/// One frame: its shapes and a caption (the time, say).
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// Shapes, drawn in order.
    pub shapes: Vec<Shape>,
    /// The caption under the title.
    pub caption: String,
}

/// A whole animation.
#[derive(Clone, Debug)]
pub struct Animation {
    /// Title of every frame.
    pub title: String,
    /// Shapes drawn under every frame's (a desired path, say).
    pub background: Vec<Shape>,
    /// The frames.
    pub frames: Vec<Frame>,
    /// The world window: (x range, y range); drawn with equal scales.
    pub window: ((f64, f64), (f64, f64)),
    /// Side of the square image, pixels.
    pub size: u32,
    /// Delay between frames, hundredths of a second.
    pub delay_cs: u16,
    /// The legend, drawn in the upper left corner of every frame; none when empty.
    pub legend: Vec<LegendEntry>,
}

/// One entry of an animation's legend: drawn as the shapes it names are.
#[derive(Clone, Debug)]
pub struct LegendEntry {
    /// Its label.
    pub label: String,
    /// The shapes' colour index.
    pub color: usize,
    /// A filled square (for filled polygons) instead of a line.
    pub filled: bool,
    /// The line's width, pixels.
    pub width: u32,
}

/// The height of a legend row, pixels.
const LEGEND_LINE: i32 = 16;

fn color(i: usize) -> RGBColor {
    match i {
        i if i < PALETTE.len() => PALETTE[i],
        10 => RGBColor(150, 150, 150),
        _ => RGBColor(50, 50, 50),
    }
}

fn draw_shapes<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    shapes: &[Shape],
) -> Result<(), OutputError> {
    for s in shapes {
        let c = color(s.color);
        if s.closed && s.filled {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    s.points.clone(),
                    c.mix(0.6).filled(),
                )))
                .map_err(OutputError::draw)?;
        }
        let mut pts = s.points.clone();
        if s.closed {
            if let Some(&p) = pts.first() {
                pts.push(p);
            }
        }
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(s.width)))
            .map_err(OutputError::draw)?;
    }
    Ok(())
}

impl Animation {
    /// Renders frame `k` into an RGB buffer of `size x size`.
    fn render(&self, k: usize, buf: &mut [u8]) -> Result<(), OutputError> {
        register_font();
        let root = BitMapBackend::with_buffer(buf, (self.size, self.size)).into_drawing_area();
        root.fill(&WHITE).map_err(OutputError::draw)?;
        let ((x0, x1), (y0, y1)) = self.window;
        let half = 0.5 * (x1 - x0).max(y1 - y0);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let frame = &self.frames[k];
        let step = half / 4.0;
        let fmt = move |v: &f64| tick_label(*v, step);
        // The legend in a strip under the plot (two entries a row), so that it never covers
        // the robot; the plot keeps equal scales by widening its x range.
        let rows = self.legend.len().div_ceil(2) as u32;
        let strip = if rows == 0 {
            0
        } else {
            10 + LEGEND_LINE as u32 * rows
        };
        let (plot, under) = root.split_vertically(self.size - strip);
        let build = |xh: f64| {
            ChartBuilder::on(&plot)
                .caption(
                    format!("{}  {}", self.title, frame.caption),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(cx - xh..cx + xh, cy - half..cy + half)
                .map_err(OutputError::draw)
        };
        let (pw, ph) = build(half)?.plotting_area().dim_in_pixel();
        let mut chart = build(half * pw as f64 / ph.max(1) as f64)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_labels(7)
            .y_labels(7)
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style(("sans-serif", 12))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(OutputError::draw)?;
        draw_shapes(&mut chart, &self.background)?;
        draw_shapes(&mut chart, &frame.shapes)?;
        self.draw_legend(&under)?;
        root.present().map_err(OutputError::draw)
    }

    /// The legend, in two columns, in `area` (the strip under the plot).
    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), OutputError> {
        if self.legend.is_empty() {
            return Ok(());
        }
        let (w, _) = area.dim_in_pixel();
        let col = (w as i32 - 60) / 2;
        for (i, e) in self.legend.iter().enumerate() {
            let x = 55 + col * (i % 2) as i32;
            let ly = 6 + LEGEND_LINE * (i / 2) as i32 + LEGEND_LINE / 2;
            let c = color(e.color);
            if e.filled {
                area.draw(&Rectangle::new(
                    [(x + 2, ly - 5), (x + 18, ly + 5)],
                    c.mix(0.6).filled(),
                ))
                .map_err(OutputError::draw)?;
            } else {
                area.draw(&PathElement::new(
                    vec![(x, ly), (x + 20, ly)],
                    c.stroke_width(e.width),
                ))
                .map_err(OutputError::draw)?;
            }
            area.draw(&Text::new(
                e.label.clone(),
                (x + 26, ly - 6),
                ("sans-serif", 12).into_font(),
            ))
            .map_err(OutputError::draw)?;
        }
        Ok(())
    }

    /// Writes the animation as a looping GIF.
    pub fn write_gif(&self, path: &Path) -> Result<(), OutputError> {
        if self.frames.is_empty() {
            return Err(OutputError::Input(
                "an animation needs at least one frame".into(),
            ));
        }
        let err = |e: &dyn std::fmt::Display| OutputError::file(path, e);
        let file = std::fs::File::create(path).map_err(|e| err(&e))?;
        let side = u16::try_from(self.size).map_err(|e| err(&e))?;
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), side, side, &[])
            .map_err(|e| err(&e))?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| err(&e))?;
        let mut buf = vec![255u8; (self.size * self.size * 3) as usize];
        for k in 0..self.frames.len() {
            buf.fill(255);
            self.render(k, &mut buf)?;
            let mut f = gif::Frame::from_rgb_speed(side, side, &buf, 10);
            f.delay = self.delay_cs;
            enc.write_frame(&f).map_err(|e| err(&e))?;
        }
        Ok(())
    }
}
