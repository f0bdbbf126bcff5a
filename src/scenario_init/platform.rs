//! The platform's part of an initial scenario: the path, its size and rate within the wheels'
//! velocity limits, the initial pose off it and the wheel rates eta.

use super::*;
use mm_runtime::kinematic::{Holonomic, Unicycle};
use mm_runtime::trajectory::{desired_platform, Circle, FigureEight, Line, PlatformTrajectory};
use mm_runtime::{PlatformGeometry, PlatformKind, RobotModel};

/// The platform's part of the scenario (a mobile base).
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformPlan {
    /// The `[trajectory]` table's keys after `kind`, as TOML lines.
    pub keys: Vec<(String, String)>,
    /// A comment on how the path was scaled.
    pub comment: String,
    /// The initial root pose (x, y, theta).
    pub root_pose: [f64; 3],
    /// The initial wheel rates eta.
    pub eta: Vec<f64>,
    /// The wheel rates' names.
    pub eta_names: Vec<String>,
    /// The initial offset of the tracked point behind and beside the path, m.
    pub offset: f64,
}

/// The kinematic law's feedforward of a platform: wheel rates from the desired motion.
pub(super) enum Feedforward {
    Differential(Unicycle),
    Holonomic(Holonomic),
}

impl Feedforward {
    fn new(g: &PlatformGeometry) -> Result<Feedforward, String> {
        let platform = |e: mm_runtime::fault::Fault| format!("the robot's platform: {e}");
        match g.kind {
            PlatformKind::Differential => Ok(Feedforward::Differential(
                Unicycle::new(g).map_err(platform)?,
            )),
            PlatformKind::Omnidirectional => {
                Ok(Feedforward::Holonomic(Holonomic::new(g).map_err(platform)?))
            }
            PlatformKind::Fixed => Err("a fixed base has no platform trajectory".into()),
        }
    }

    /// The tracked point's offset in the root frame and the heading offset of the tracked pose.
    fn point(&self) -> ([f64; 2], f64) {
        match self {
            Feedforward::Differential(u) => (u.midpoint, u.heading_offset),
            Feedforward::Holonomic(h) => (h.point, 0.0),
        }
    }

    /// The root pose whose tracked pose is `p` (x, y, heading).
    fn root_of(&self, p: [f64; 3]) -> [f64; 3] {
        let ([mx, my], off) = self.point();
        let th = p[2] - off;
        let (s, c) = th.sin_cos();
        [p[0] - (c * mx - s * my), p[1] - (s * mx + c * my), th]
    }

    /// The wheel rates that move the platform at the trajectory's velocity at `t` with the root
    /// at `root` (a (3,0) platform's rates depend on its heading; absent: the root whose tracked
    /// pose is on the path).
    fn eta<T: PlatformTrajectory>(&self, traj: &T, t: f64, root: Option<[f64; 3]>) -> Vec<f64> {
        let d = desired_platform(traj, t);
        match self {
            Feedforward::Differential(u) => u.eta(d.v, d.w).to_vec(),
            Feedforward::Holonomic(h) => {
                let root = root.unwrap_or_else(|| self.root_of([d.x, d.y, d.theta]));
                h.eta(0.0, 0.0, root, &d).to_vec()
            }
        }
    }

    /// The largest |eta_i| over `[0, period]` (sampled), per wheel.
    fn peak<T: PlatformTrajectory>(&self, traj: &T, period: f64) -> Vec<f64> {
        let n = 720;
        let mut peak: Vec<f64> = Vec::new();
        for k in 0..=n {
            let e = self.eta(traj, period * k as f64 / n as f64, None);
            peak.resize(e.len(), 0.0);
            for (p, v) in peak.iter_mut().zip(e) {
                *p = p.max(v.abs());
            }
        }
        peak
    }
}

/// The largest factor on a unit motion whose peak wheel rates stay within
/// [`PATH_VELOCITY_FRACTION`] of the limits (infinite without limits).
pub(super) fn velocity_room(peak_unit: &[f64], limits: &[f64]) -> f64 {
    peak_unit
        .iter()
        .zip(limits)
        .filter(|(p, l)| **p > 0.0 && l.is_finite())
        .map(|(p, l)| PATH_VELOCITY_FRACTION * l / p)
        .fold(f64::INFINITY, f64::min)
}

/// The path of `opts` for a base of `size` whose wheel rates have the velocity `limits`: the
/// trajectory, its `[trajectory]` keys after `kind`, and a comment on how it was scaled.
pub(super) fn choose_path(
    ff: &Feedforward,
    opts: &InitOptions,
    size: f64,
    radius: f64,
    limits: &[f64],
) -> (
    crate::scenario::AnyTrajectory,
    Vec<(String, String)>,
    String,
) {
    let two_pi = 2.0 * std::f64::consts::PI;
    match opts.kind() {
        TrajectoryKind::Circle | TrajectoryKind::FigureEight => {
            let circle = opts.kind() == TrajectoryKind::Circle;
            let unit = |w: f64| -> crate::scenario::AnyTrajectory {
                if circle {
                    crate::scenario::AnyTrajectory::Circle(Circle { radius, rate: w })
                } else {
                    crate::scenario::AnyTrajectory::FigureEight(FigureEight {
                        size: radius,
                        rate: w,
                    })
                }
            };
            let room = velocity_room(&ff.peak(&unit(1.0), two_pi), limits);
            let rate = opts
                .rate
                .unwrap_or_else(|| round_down(DEFAULT_RATE.min(room)));
            let (what, whose) = if circle {
                ("radius", "The circle's radius")
            } else {
                ("size", "The figure eight's size")
            };
            let how = match (opts.radius, opts.rate) {
                (Some(_), Some(_)) => format!("{whose} and rate as given"),
                _ => format!(
                    "{}{}",
                    if opts.radius.is_none() {
                        format!(
                            "{whose} {RADIUS_PER_SIZE} times the base's size ({:.3} m)",
                            size
                        )
                    } else {
                        format!("{whose} as given")
                    },
                    if opts.rate.is_none() {
                        format!(", rate {DEFAULT_RATE} rad/s or lower to keep the wheels within {:.0} % of their velocity limits", 100.0 * PATH_VELOCITY_FRACTION)
                    } else {
                        ", rate as given".into()
                    }
                ),
            };
            let keys = vec![
                (what.to_string(), num(radius)),
                ("rate".to_string(), num(rate)),
            ];
            (unit(rate), keys, how)
        }
        TrajectoryKind::Line => {
            let unit = Line {
                start: [0.0, 0.0],
                heading: 0.0,
                speed: 1.0,
            };
            let room = velocity_room(&ff.peak(&unit, 1.0), limits);
            let speed = opts
                .speed
                .unwrap_or_else(|| round_down((RADIUS_PER_SIZE * DEFAULT_RATE * size).min(room)));
            let how = if opts.speed.is_some() {
                "The line's speed as given".to_string()
            } else {
                format!("The line's speed {} times the base's size per second or lower to keep the wheels within {:.0} % of their velocity limits", RADIUS_PER_SIZE * DEFAULT_RATE, 100.0 * PATH_VELOCITY_FRACTION)
            };
            let keys = vec![
                ("start".to_string(), "[0.0, 0.0]".to_string()),
                ("heading".to_string(), "0.0".to_string()),
                ("speed".to_string(), num(speed)),
            ];
            let traj = crate::scenario::AnyTrajectory::Line(Line { speed, ..unit });
            (traj, keys, how)
        }
    }
}

/// The platform's plan on `model` for `opts` (see the module's documentation).
pub fn platform_plan<M: RobotModel>(model: &M, opts: &InitOptions) -> crate::Result<PlatformPlan> {
    let g = model.platform();
    let lay = model.dims().layout;
    let ff = Feedforward::new(&g)?;
    let size = if g.track > 0.0 {
        g.track
    } else {
        4.0 * g.radius
    };
    let limits: Vec<f64> = (0..lay.wheels)
        .map(|i| {
            model
                .velocity_limits()
                .get(i)
                .copied()
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    let two_pi = 2.0 * std::f64::consts::PI;
    let radius = opts
        .radius
        .unwrap_or_else(|| round_sig(RADIUS_PER_SIZE * size, 2));
    let (traj, keys, comment) = choose_path(&ff, opts, size, radius, &limits);
    let period = match &traj {
        crate::scenario::AnyTrajectory::Circle(c) => two_pi / c.rate.abs(),
        crate::scenario::AnyTrajectory::FigureEight(e) => two_pi / e.rate.abs(),
        _ => 1.0,
    };
    let peak = ff.peak(&traj, period);
    let mut comment = format!("{comment}.");
    if let Some((i, p, l)) = peak
        .iter()
        .zip(&limits)
        .enumerate()
        .filter(|(_, (_, l))| l.is_finite())
        .map(|(i, (p, l))| (i, *p, *l))
        .max_by(|a, b| (a.1 / a.2).total_cmp(&(b.1 / b.2)))
    {
        let _ = write!(
            comment,
            " The wheels' peak rate along it: {:.3} rad/s ({}), {:.0} % of its velocity limit {:.3} rad/s.",
            p,
            model.z_names()[i],
            100.0 * p / l,
            l
        );
    }
    let d = desired_platform(&traj, 0.0);
    let offset = round_down((OFFSET_PER_SIZE * size).min(0.1 * radius));
    let (s, c) = d.theta.sin_cos();
    let start = [
        d.x - offset * c + offset * s,
        d.y - offset * s - offset * c,
        d.theta - HEADING_OFFSET,
    ];
    let root = ff.root_of(start).map(round);
    let eta = ff
        .eta(&traj, 0.0, Some(root))
        .into_iter()
        .map(round)
        .collect();
    Ok(PlatformPlan {
        keys,
        comment,
        root_pose: root,
        eta,
        eta_names: model.z_names()[lay.wheels_z()]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        offset,
    })
}
