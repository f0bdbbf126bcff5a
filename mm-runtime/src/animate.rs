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
    /// The legend: each entry's label and colour (the shapes' colour indices), drawn in the
    /// upper left corner of every frame; none when empty.
    pub legend: Vec<(String, usize)>,
}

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
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}  {}", self.title, frame.caption),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
            .map_err(OutputError::draw)?;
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
        self.draw_legend(&root)?;
        root.present().map_err(OutputError::draw)
    }

    /// The legend box, in pixels from the image's upper left corner (inside the plot area).
    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), OutputError> {
        if self.legend.is_empty() {
            return Ok(());
        }
        let (x, y, line) = (62i32, 42i32, 16i32);
        let width = 40 + 7 * self.legend.iter().map(|l| l.0.len()).max().unwrap_or(0) as i32;
        let height = 8 + line * self.legend.len() as i32;
        root.draw(&Rectangle::new(
            [(x, y), (x + width, y + height)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(OutputError::draw)?;
        root.draw(&Rectangle::new(
            [(x, y), (x + width, y + height)],
            RGBColor(180, 180, 180).stroke_width(1),
        ))
        .map_err(OutputError::draw)?;
        for (i, (label, c)) in self.legend.iter().enumerate() {
            let ly = y + 4 + line * i as i32 + line / 2;
            root.draw(&PathElement::new(
                vec![(x + 6, ly), (x + 26, ly)],
                color(*c).stroke_width(3),
            ))
            .map_err(OutputError::draw)?;
            root.draw(&Text::new(
                label.clone(),
                (x + 32, ly - 6),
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
