//! `mm animate RUN.csv -o run.gif`: a top view of a run. The platform (its footprint and the
//! two drive wheels) and the arm (a segment from each body's joint to its children's and to its
//! mass centre) are drawn from the description's geometry at the logged coordinates
//! (`q:<name>` columns of the run's CSV), over the desired path and the tracked point's trail.

use mm_codegen::mechanism::{axis_angle, Frame, Mechanism, Motion};
use mm_runtime::animate::{Animation, Frame as AnimFrame, LegendEntry, Shape};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// Options of `mm animate`.
#[derive(Clone, Debug)]
pub struct Options {
    /// Seconds of the run to show (from the start).
    pub seconds: f64,
    /// Frames per second of the GIF.
    pub fps: f64,
    /// Simulated seconds per second of animation.
    pub speed: f64,
    /// Side of the image, pixels.
    pub size: u32,
}

/// A run's CSV log: the header and the rows.
pub struct RunCsv {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl RunCsv {
    /// Reads a run's CSV; errors name the file, the line and the column.
    pub fn read(path: &Path) -> crate::Result<RunCsv> {
        let text =
            std::fs::read_to_string(path).map_err(crate::Error::io(path, "cannot read file"))?;
        // A run log's header starts with its time column; anything else (a summary.json, a
        // scenario) is not one.
        if !text.trim_start().starts_with("t,") {
            return Err(format!(
                "{}: not a run log: mm animate reads the CSV log of one run (<output>/<run>.csv, \
                 whose header starts with 't,'), not a summary or a scenario",
                path.display()
            )
            .into());
        }
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{}: empty file", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            let row: Vec<f64> = l
                .split(',')
                .enumerate()
                .map(|(c, v)| {
                    v.trim().parse::<f64>().map_err(|_| {
                        format!(
                            "{}: line {}, column {} ({}): not a number: '{}'",
                            path.display(),
                            i + 2,
                            c + 1,
                            names.get(c).map_or("?", |s| s.as_str()),
                            v.trim()
                        )
                    })
                })
                .collect::<Result<_, _>>()?;
            if row.len() != names.len() {
                return Err(format!(
                    "{}: line {}: {} fields, the header has {}",
                    path.display(),
                    i + 2,
                    row.len(),
                    names.len()
                )
                .into());
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(format!("{}: no rows", path.display()).into());
        }
        Ok(RunCsv { names, rows })
    }

    fn col(&self, name: &str, path: &Path) -> Result<usize, String> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            format!(
                "{}: no column '{name}' (a run log of mm simulate or the circle study has it)",
                path.display()
            )
        })
    }
}

/// World transforms of every body at coordinates q (the root: (x, y, 0) and Rz(theta), or the
/// world frame for a fixed base).
fn body_frames(mech: &Mechanism, q: &[f64]) -> Vec<Frame> {
    let mut out: Vec<Frame> = Vec::with_capacity(mech.bodies.len());
    for b in &mech.bodies {
        let f = match (&b.joint, b.parent) {
            (Some(j), Some(p)) => {
                let motion = match j.motion {
                    Motion::Revolute => Frame {
                        rot: axis_angle(&j.axis, q[j.coord]),
                        pos: Vector3::zeros(),
                    },
                    Motion::Prismatic => Frame {
                        rot: Matrix3::identity(),
                        pos: j.axis * q[j.coord],
                    },
                };
                let parent = out[p];
                Frame {
                    rot: parent.rot * j.origin.rot * motion.rot,
                    pos: parent.pos + parent.rot * (j.origin.pos + j.origin.rot * motion.pos),
                }
            }
            _ if mech.pose_len() == 0 => Frame::identity(),
            _ => Frame {
                rot: axis_angle(&Vector3::z(), q[2]),
                pos: Vector3::new(q[0], q[1], 0.0),
            },
        };
        out.push(f);
    }
    out
}

fn xy(v: &Vector3<f64>) -> (f64, f64) {
    (v.x, v.y)
}

/// A wheel's rolling direction in the root frame (its axis x e_z).
fn rolling(axis: &Vector3<f64>) -> Vector3<f64> {
    axis.cross(&Vector3::z()).normalize()
}

/// The platform footprint in its own frame: the box around the wheels, the root origin, the
/// platform's mass centre and the arm's base joints.
fn footprint(mech: &Mechanism) -> Vec<Vector3<f64>> {
    let pl = &mech.platform;
    let mut pts: Vec<Vector3<f64>> = vec![Vector3::zeros()];
    for (c, a) in pl.centres.iter().zip(&pl.axes) {
        pts.push(c + rolling(a) * pl.radius);
        pts.push(c - rolling(a) * pl.radius);
    }
    let p = &mech.bodies[0].params;
    if p[0] > 0.0 {
        pts.push(Vector3::new(p[1], p[2], p[3]) / p[0]);
    }
    for b in mech.bodies.iter().skip(1 + pl.wheels.len()) {
        if b.parent == Some(0) {
            if let Some(j) = &b.joint {
                pts.push(j.origin.pos);
            }
        }
    }
    let (mut lo, mut hi) = (pts[0], pts[0]);
    for v in &pts {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    // A fixed base has no track: its size is the extent of the points.
    let size = if pl.track > 0.0 {
        pl.track
    } else {
        (hi - lo).xy().norm().max(0.2)
    };
    let pad = 0.08 * size;
    let (x0, x1, y0, y1) = (lo.x - pad, hi.x + pad, lo.y - pad, hi.y + pad);
    vec![
        Vector3::new(x0, y0, 0.0),
        Vector3::new(x1, y0, 0.0),
        Vector3::new(x1, y1, 0.0),
        Vector3::new(x0, y1, 0.0),
    ]
}

/// The shapes of the robot at q.
fn robot_shapes(mech: &Mechanism, q: &[f64], outline: &[Vector3<f64>]) -> Vec<Shape> {
    let frames = body_frames(mech, q);
    let root = frames[0];
    let world = |f: &Frame, v: &Vector3<f64>| xy(&(f.pos + f.rot * v));
    let mut shapes = vec![Shape::polygon(
        outline.iter().map(|v| world(&root, v)).collect(),
        7,
    )];
    let pl = &mech.platform;
    for (c, a) in pl.centres.iter().zip(&pl.axes) {
        // A rectangle along the wheel's rolling direction, its width along the axis.
        let (n, a) = (rolling(a), Vector3::new(a.x, a.y, 0.0).normalize());
        let (l, w) = (pl.radius, 0.06 * pl.track);
        let corners = [(-l, -w), (l, -w), (l, w), (-l, w)];
        shapes.push(Shape::polygon(
            corners
                .iter()
                .map(|&(dn, da)| world(&root, &(c + n * dn + a * da)))
                .collect(),
            11,
        ));
    }
    for (k, b) in mech.bodies.iter().enumerate().skip(1 + pl.wheels.len()) {
        let p = b.parent.expect("manipulator bodies have a parent");
        let from = xy(&frames[p].pos);
        let to = xy(&frames[k].pos);
        shapes.push(Shape::line(vec![from, to], 0, 4));
        if b.params[0] > 0.0 {
            let c = Vector3::new(b.params[1], b.params[2], b.params[3]) / b.params[0];
            shapes.push(Shape::line(vec![to, world(&frames[k], &c)], 0, 3));
        }
    }
    shapes
}

/// Builds the animation of a run.
pub fn animation(
    mech: &Mechanism,
    csv: &RunCsv,
    csv_path: &Path,
    o: &Options,
) -> crate::Result<Animation> {
    for (name, v, ok) in [
        ("--seconds", o.seconds, o.seconds > 0.0),
        ("--fps", o.fps, o.fps > 0.0 && o.fps <= 100.0),
        ("--speed", o.speed, o.speed > 0.0),
    ] {
        if !(v.is_finite() && ok) {
            return Err(
                format!("{name} = {v}: must be a positive number (fps at most 100)").into(),
            );
        }
    }
    if !(64..=2000).contains(&o.size) {
        return Err(format!("--size = {}: must be 64 to 2000 pixels", o.size).into());
    }
    let t = csv.col("t", csv_path)?;
    let (xd, yd) = (csv.col("x_d", csv_path)?, csv.col("y_d", csv_path)?);
    let (xc, yc) = (csv.col("x", csv_path)?, csv.col("y", csv_path)?);
    let qc: Vec<usize> = mech
        .coords
        .iter()
        .map(|n| csv.col(&format!("q:{n}"), csv_path))
        .collect::<Result<_, _>>()?;
    let end = csv.rows.last().map_or(0.0, |r| r[t]).min(o.seconds);
    let shown: Vec<&Vec<f64>> = csv.rows.iter().filter(|r| r[t] <= end).collect();
    let desired: Vec<(f64, f64)> = shown.iter().map(|r| (r[xd], r[yd])).collect();
    let outline = footprint(mech);
    // The root's position in the log: (x, y) of q, or the origin for a fixed base.
    let root_xy = |r: &Vec<f64>| {
        if mech.pose_len() == 0 {
            (0.0, 0.0)
        } else {
            (r[qc[0]], r[qc[1]])
        }
    };
    // The window: the desired and actual paths, with the robot's size around them.
    let reach = outline.iter().map(|v| v.norm()).fold(0.0f64, f64::max) * 1.2;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &shown {
        for (x, y) in [(r[xd], r[yd]), root_xy(r)] {
            x0 = x0.min(x - reach);
            x1 = x1.max(x + reach);
            y0 = y0.min(y - reach);
            y1 = y1.max(y + reach);
        }
    }
    let count = ((end * o.fps / o.speed).floor() as usize).max(1);
    let mut frames = Vec::with_capacity(count);
    let mut trail: Vec<(f64, f64)> = Vec::new();
    let mut next = 0;
    for k in 0..count {
        let tk = k as f64 * o.speed / o.fps;
        while next < shown.len() && shown[next][t] <= tk + 1e-9 {
            trail.push((shown[next][xc], shown[next][yc]));
            next += 1;
        }
        let row = shown[next.saturating_sub(1)];
        let q: Vec<f64> = qc.iter().map(|&c| row[c]).collect();
        let mut shapes = vec![Shape::line(trail.clone(), 3, 2)];
        shapes.extend(robot_shapes(mech, &q, &outline));
        // The desired point now: a cross (a fixed base has none).
        if mech.pose_len() > 0 {
            let (dx, dy) = (row[xd], row[yd]);
            let arm = 0.02 * (x1 - x0).max(y1 - y0);
            shapes.push(Shape::line(vec![(dx - arm, dy), (dx + arm, dy)], 2, 3));
            shapes.push(Shape::line(vec![(dx, dy - arm), (dx, dy + arm)], 2, 3));
        }
        frames.push(AnimFrame {
            shapes,
            caption: format!("t = {:.1} s", row[t]),
        });
    }
    Ok(Animation {
        title: format!("{} (top view)", mech.name),
        background: vec![Shape::line(desired, 10, 1)],
        frames,
        window: ((x0, x1), (y0, y1)),
        size: o.size,
        delay_cs: (100.0 / o.fps).round().clamp(2.0, 1000.0) as u16,
        legend: legend(!mech.platform.wheels.is_empty(), mech.pose_len() > 0),
    })
}

/// The animation's legend: the shapes `robot_shapes` and the frames draw, in their colours
/// and widths (the wheels only where the platform has some, the paths only on a mobile base).
fn legend(wheels: bool, mobile: bool) -> Vec<LegendEntry> {
    let entry = |label: &str, color: usize, filled: bool, width: u32| LegendEntry {
        label: label.into(),
        color,
        filled,
        width,
    };
    let mut l = vec![entry("platform", 7, true, 1)];
    if wheels {
        l.push(entry("wheels", 11, true, 1));
    }
    l.push(entry("arm links, mass centres", 0, false, 4));
    if mobile {
        l.extend([
            entry("path so far", 3, false, 2),
            entry("desired path", 10, false, 1),
            entry("desired point now", 2, false, 3),
        ]);
    }
    l
}

/// The description a run's directory records (`summary.json`'s `description`), if any.
pub fn recorded_description(csv_path: &Path) -> Option<std::path::PathBuf> {
    let dir = csv_path.parent()?;
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("description")?.as_str().map(std::path::PathBuf::from)
}
