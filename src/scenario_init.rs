//! `mm scenario init ROBOT -o S.toml`: a scenario for `mm simulate` written from a robot
//! description, with every length, name and scale taken from the model, so that it runs as
//! written on that robot.
//!
//! What it chooses, and why:
//!
//! - **The arm**: each joint's desired position is 0 moved into the middle 80 % of its range
//!   (its position limits). The initial posture is off it by 0.1 rad (0.02 m for a prismatic
//!   joint) or less: within the limits, `lambda` times the offset within
//!   [`ARM_VELOCITY_FRACTION`] of the joint's velocity limit (the reference rate starts at
//!   `-lambda e`), and the way gravity pulls each loaded joint (D* at the posture), so that the
//!   reference rate opposes the sag that a_hat(0) = 0.6 a leaves. The offsets are halved until
//!   they change no joint's gravity load by more than [`GRAVITY_CHANGE`] of its effort limit
//!   (along a long chain they add up). A mobile manipulator holds the posture; on a fixed base
//!   the arm follows a sine about it, of an amplitude within the range and a peak rate within
//!   [`ARM_VELOCITY_FRACTION`] of the velocity limit.
//! - **The platform** (a mobile base): a circle of radius [`RADIUS_PER_SIZE`] times the base's
//!   size (its track: the largest distance between two wheel centres) at 0.25 rad/s, the rate
//!   lowered until the wheels' peak rate along the path is within [`PATH_VELOCITY_FRACTION`] of
//!   their velocity limits; a figure eight of that size, or a line at the circle's speed. The tracked
//!   point starts a quarter of the base's size behind and to the right of the path's start,
//!   turned 0.1 rad away, and `eta` (the wheel rates in z: 2 on a (2,0) platform, 3 on a (3,0)
//!   one) is the path's initial velocity mapped to the wheels (the kinematic law's feedforward).
//! - **The controllers**: `adaptive` with the gains from the model (`gains = "model"`,
//!   [`mm_runtime::gains`]), a_hat(0) = 0.6 a in the base parameters and a_hat kept within
//!   +-100 % of the description's values, and `kinematic` for reference, sampled at 1 kHz (RK4
//!   in steps of the sample period), with the description's limits on when it gives effort
//!   limits.

use mm_runtime::kinematic::{Holonomic, Unicycle};
use mm_runtime::trajectory::{desired_platform, Circle, FigureEight, Line, PlatformTrajectory};
use mm_runtime::{PlatformGeometry, PlatformKind, RobotModel};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

/// The fraction of a wheel's velocity limit the path's peak wheel rate uses at most (the
/// kinematic law's corrections take part of the rest).
pub const PATH_VELOCITY_FRACTION: f64 = 0.5;

/// The fraction of an arm joint's velocity limit that `lambda` times its initial offset, and
/// (on a fixed base) the sine's peak rate, each use at most.
pub const ARM_VELOCITY_FRACTION: f64 = 0.3;

/// The circle's radius (the figure eight's size) in units of the base's size.
pub const RADIUS_PER_SIZE: f64 = 5.0;

/// The circle's rate when the velocity limits allow it, rad/s.
pub const DEFAULT_RATE: f64 = 0.25;

/// Simulated time of the scenario unless `--t-end` gives it, s.
pub const DEFAULT_T_END: f64 = 60.0;

/// lambda of the dynamic law (the arm's velocity reference `qdot_d - lambda e`).
const LAMBDA: f64 = 2.0;

/// The tracked point's initial offset behind and beside the path, in units of the base's size.
const OFFSET_PER_SIZE: f64 = 0.25;

/// The largest change of a joint's gravity load that the arm's initial offset may cause, as a
/// fraction of the joint's effort limit.
pub const GRAVITY_CHANGE: f64 = 0.25;

/// The platform's initial heading offset, rad.
const HEADING_OFFSET: f64 = 0.1;

/// The platform trajectory kinds `mm scenario init` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrajectoryKind {
    /// A circle (`radius`, `rate`).
    Circle,
    /// A straight line (`speed`).
    Line,
    /// A figure eight (`size`, `rate`).
    FigureEight,
}

impl TrajectoryKind {
    /// Reads `circle`, `line` or `figure_eight` (also `figure-eight`).
    pub fn parse(s: &str) -> crate::Result<TrajectoryKind> {
        match s {
            "circle" => Ok(TrajectoryKind::Circle),
            "line" => Ok(TrajectoryKind::Line),
            "figure_eight" | "figure-eight" => Ok(TrajectoryKind::FigureEight),
            other => Err(format!(
                "--trajectory {other}: unknown trajectory kind (circle, line, figure_eight)"
            )
            .into()),
        }
    }

    /// The kind as scenarios spell it.
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::Circle => "circle",
            TrajectoryKind::Line => "line",
            TrajectoryKind::FigureEight => "figure_eight",
        }
    }
}

/// What `mm scenario init` is asked for beyond the robot and the output file; `None` is
/// "scaled to the robot".
#[derive(Clone, Debug, Default)]
pub struct InitOptions {
    /// The platform trajectory's kind (a mobile base only; a circle when absent).
    pub trajectory: Option<TrajectoryKind>,
    /// The circle's radius or the figure eight's size, m.
    pub radius: Option<f64>,
    /// The circle's or the figure eight's rate, rad/s.
    pub rate: Option<f64>,
    /// The line's speed, m/s.
    pub speed: Option<f64>,
    /// Simulated time, s ([`DEFAULT_T_END`] when absent).
    pub t_end: Option<f64>,
}

impl InitOptions {
    /// The trajectory's kind (a circle unless given).
    pub fn kind(&self) -> TrajectoryKind {
        self.trajectory.unwrap_or(TrajectoryKind::Circle)
    }

    /// Whether any option of the platform's path is given.
    fn any_path_option(&self) -> bool {
        self.trajectory.is_some()
            || self.radius.is_some()
            || self.rate.is_some()
            || self.speed.is_some()
    }

    /// Checks each given number and that it belongs to the trajectory's kind.
    pub fn validate(&self) -> crate::Result<()> {
        let kind = self.kind();
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("--radius {r}: must be a finite number > 0 (m)").into());
            }
            if kind == TrajectoryKind::Line {
                return Err("--radius: a line has no radius (give --speed)".into());
            }
        }
        if let Some(w) = self.rate {
            if !(w.is_finite() && w != 0.0) {
                return Err(
                    format!("--rate {w}: must be a finite number other than 0 (rad/s)").into(),
                );
            }
            if kind == TrajectoryKind::Line {
                return Err("--rate: a line has no rate (give --speed)".into());
            }
        }
        if let Some(v) = self.speed {
            if !(v.is_finite() && v != 0.0) {
                return Err(
                    format!("--speed {v}: must be a finite number other than 0 (m/s)").into(),
                );
            }
            if kind != TrajectoryKind::Line {
                return Err(format!(
                    "--speed: only a line takes a speed (a {} takes --radius and --rate)",
                    kind.name()
                )
                .into());
            }
        }
        if let Some(t) = self.t_end {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("--t-end {t}: must be a finite time > 0 (s)").into());
            }
        }
        Ok(())
    }
}

/// Writes the scenario of `robot` to `output` (see the module's documentation) and returns a
/// line saying so. `command` is the command line recorded in the file's header. The robot path
/// in the file is relative to the output file's directory, which must exist.
pub fn init(
    robot: &Path,
    output: &Path,
    opts: &InitOptions,
    command: &str,
) -> crate::Result<String> {
    opts.validate()?;
    let out = output.display();
    if output.is_dir() {
        return Err(format!("{out}: cannot write file: it is a directory").into());
    }
    let parent = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir = std::fs::canonicalize(parent)
        .map_err(|e| format!("{out}: cannot write file: {}: {e}", parent.display()))?;
    let model = mm_codegen::load_model(robot).map_err(|e| e.to_string())?;
    let robot_abs =
        std::fs::canonicalize(robot).map_err(crate::Error::io(robot, "cannot read file"))?;
    let relative = relative_path(&dir, &robot_abs);
    let evaluator = model.evaluator();
    let text = scenario_text(&evaluator, &relative.to_string_lossy(), opts, command)
        .map_err(|e| format!("{}: {e}", robot.display()))?;
    // The text is a scenario the loader accepts for this robot.
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    let prep = crate::scenario::from_toml(&text, &out.to_string(), &dir, &stem)
        .map_err(|e| format!("the written scenario does not load (a defect): {e}"))?;
    prep.check_platform(evaluator.platform().kind)
        .map_err(|e| format!("the written scenario does not fit the robot (a defect): {e}"))?;
    std::fs::write(output, &text).map_err(|e| format!("{out}: cannot write file: {e}"))?;
    Ok(format!(
        "wrote {out}: a scenario for {} ({}); run it with `mm simulate {out}`",
        evaluator.name(),
        robot.display()
    ))
}

/// `to` relative to the directory `from` (both absolute): `..` up to their common ancestor,
/// then down to `to`; `to` itself when they share no root (another drive).
pub fn relative_path(from: &Path, to: &Path) -> PathBuf {
    let (a, b): (Vec<Component>, Vec<Component>) =
        (from.components().collect(), to.components().collect());
    if a.first() != b.first() {
        return to.to_path_buf();
    }
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut p = PathBuf::new();
    for _ in common..a.len() {
        p.push("..");
    }
    for c in &b[common..] {
        p.push(c.as_os_str());
    }
    p
}

/// The arm's part of the scenario: names, desired posture, initial posture and, on a fixed base,
/// the sine's amplitudes and rates.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmPlan {
    /// The arm joints' names (q order).
    pub names: Vec<String>,
    /// The desired posture (the sine's centre on a fixed base).
    pub posture: Vec<f64>,
    /// The initial posture.
    pub initial: Vec<f64>,
    /// The sine's amplitudes and rates (a fixed base), else none.
    pub sine: Option<(Vec<f64>, Vec<f64>)>,
}

/// One arm joint's limits: position range and velocity limit (infinite where none), and the
/// offset scale of its unit (0.1 rad, 0.02 m).
struct JointBox {
    lo: f64,
    hi: f64,
    vmax: f64,
    step: f64,
}

/// The arm's plan on `model`: see the module's documentation.
pub fn arm_plan<M: RobotModel>(model: &M) -> ArmPlan {
    let d = model.dims();
    let lay = d.layout;
    let fixed = model.platform().kind == PlatformKind::Fixed;
    let (pos, vel, units) = (
        model.position_limits(),
        model.velocity_limits(),
        model.q_units(),
    );
    let mut plan = ArmPlan {
        names: model.q_names()[lay.arm_q()]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        posture: Vec::new(),
        initial: Vec::new(),
        sine: None,
    };
    let (mut amplitude, mut rate) = (Vec::new(), Vec::new());
    let mut boxes = Vec::new();
    for (j, qi) in lay.arm_q().enumerate() {
        let [lo, hi] = pos
            .get(qi)
            .copied()
            .unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        let b = JointBox {
            lo,
            hi,
            vmax: vel.get(lay.wheels + j).copied().unwrap_or(f64::INFINITY),
            step: if units.get(qi) == Some(&"m") {
                0.02
            } else {
                0.1
            },
        };
        let (c, a, w) = joint_plan(&b, j, fixed);
        plan.posture.push(c);
        amplitude.push(a);
        rate.push(w);
        boxes.push(b);
    }
    // The gravity load at the posture (D*, the description's parameters): each loaded joint
    // starts displaced the way gravity pulls it, so that the law lifts it into the posture and
    // its reference rate opposes the sag that a_hat(0) < a leaves.
    let mut q = vec![0.0; d.n];
    q[lay.arm_q()].copy_from_slice(&plan.posture);
    let mut gravity = vec![0.0; d.nz];
    model.d_star(
        &q,
        model.param_values(mm_runtime::ParamSet::Standard),
        &mut gravity,
    );
    let offsets: Vec<f64> = boxes
        .iter()
        .enumerate()
        .map(|(j, b)| joint_offset(b, plan.posture[j], gravity[lay.wheels + j], j))
        .collect();
    let scale = offset_scale(model, &q, &gravity, &offsets);
    plan.initial = plan
        .posture
        .iter()
        .zip(&offsets)
        .map(|(c, o)| round(c + round(scale * o)))
        .collect();
    if fixed {
        plan.sine = Some((amplitude, rate));
    }
    plan
}

/// One joint's posture, and its sine's amplitude and rate (used on a fixed base, where the arm
/// moves).
fn joint_plan(b: &JointBox, j: usize, moving: bool) -> (f64, f64, f64) {
    let (lo, hi) = inner(b);
    let w = 0.5 + 0.2 * (j % 3) as f64;
    if lo > hi {
        return (round(0.5 * (b.lo + b.hi)), 0.0, w);
    }
    if !moving {
        return (round(0.0f64.clamp(lo, hi)), 0.0, w);
    }
    // The sine's amplitude fits in the middle of the range, and its centre is 0 moved in by it.
    let a = round_down(
        (3.0 * b.step)
            .min(0.5 * (hi - lo))
            .min(ARM_VELOCITY_FRACTION * b.vmax / w),
    );
    (round(0.0f64.clamp(lo + a, hi - a)), a, w)
}

/// The middle 80 % of a joint's range (the range less 2 offset steps at an open end).
fn inner(b: &JointBox) -> (f64, f64) {
    let margin = if b.lo.is_finite() && b.hi.is_finite() {
        0.1 * (b.hi - b.lo)
    } else {
        2.0 * b.step
    };
    (b.lo + margin, b.hi - margin)
}

/// The largest of 1, 1/2, .. 1/64 by which the arm's offsets change no joint's gravity load
/// (D*, from `gravity` at the posture `q`) by more than [`GRAVITY_CHANGE`] of its effort limit:
/// on a long chain the offsets add up along it, and the law starts from a_hat(0) < a.
fn offset_scale<M: RobotModel>(model: &M, q: &[f64], gravity: &[f64], offsets: &[f64]) -> f64 {
    let lay = model.dims().layout;
    let efforts = model.effort_limits();
    let mut q0 = q.to_vec();
    let mut g0 = vec![0.0; gravity.len()];
    let a = model.param_values(mm_runtime::ParamSet::Standard);
    let mut scale = 1.0;
    for _ in 0..6 {
        for (j, qi) in lay.arm_q().enumerate() {
            q0[qi] = q[qi] + scale * offsets[j];
        }
        model.d_star(&q0, a, &mut g0);
        let within = (0..lay.arm).all(|j| {
            let limit = efforts.get(lay.arm_u().start + j).copied();
            let change = (g0[lay.wheels + j] - gravity[lay.wheels + j]).abs();
            limit.is_none_or(|l| !l.is_finite() || change <= GRAVITY_CHANGE * l)
        });
        if within {
            break;
        }
        scale *= 0.5;
    }
    scale
}

/// A joint's initial offset from its posture `c`: a step of its unit, at most half the room to
/// the limit on that side and `ARM_VELOCITY_FRACTION` of its velocity limit over lambda; the way
/// gravity pulls it where it carries a load (`gravity`, its entry of D*), else alternating with
/// the joint's index, towards the side with room.
fn joint_offset(b: &JointBox, c: f64, gravity: f64, j: usize) -> f64 {
    let (up, down) = (b.hi - c, c - b.lo);
    let preferred = if gravity.abs() > 1e-9 {
        -gravity.signum()
    } else if j.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    };
    let sign = if (preferred > 0.0 && up > 0.0) || down <= 0.0 {
        1.0
    } else {
        -1.0
    };
    let room = if sign > 0.0 { up } else { down };
    sign * round_down(
        b.step
            .min(0.5 * room.max(0.0))
            .min(ARM_VELOCITY_FRACTION * b.vmax / LAMBDA),
    )
}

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
enum Feedforward {
    Differential(Unicycle),
    Holonomic(Holonomic),
}

impl Feedforward {
    fn new(g: &PlatformGeometry) -> Result<Feedforward, String> {
        let platform = |e: mm_runtime::controller::Fault| format!("the robot's platform: {e}");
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
fn velocity_room(peak_unit: &[f64], limits: &[f64]) -> f64 {
    peak_unit
        .iter()
        .zip(limits)
        .filter(|(p, l)| **p > 0.0 && l.is_finite())
        .map(|(p, l)| PATH_VELOCITY_FRACTION * l / p)
        .fold(f64::INFINITY, f64::min)
}

/// The path of `opts` for a base of `size` whose wheel rates have the velocity `limits`: the
/// trajectory, its `[trajectory]` keys after `kind`, and a comment on how it was scaled.
fn choose_path(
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

/// The scenario's TOML text for `model`, whose description is at `robot` relative to the
/// scenario file; `command` goes into the header.
pub fn scenario_text<M: RobotModel>(
    model: &M,
    robot: &str,
    opts: &InitOptions,
    command: &str,
) -> crate::Result<String> {
    opts.validate()?;
    let g = model.platform();
    let lay = model.dims().layout;
    let mobile = g.kind != PlatformKind::Fixed;
    if !mobile && lay.arm == 0 {
        return Err("a fixed base without arm joints has nothing to control".into());
    }
    if !mobile && opts.any_path_option() {
        return Err("the robot's base is fixed, so it has no platform path (--trajectory, --radius, --rate and --speed are for a mobile base)".into());
    }
    let arm = arm_plan(model);
    let platform = if mobile {
        Some(platform_plan(model, opts)?)
    } else {
        None
    };
    let efforts = crate::scenario::gives_effort_limits(model);
    let mut t = header(model, robot, command, mobile);
    let _ = writeln!(t, "robot = {}", toml_string(robot));
    t.push_str("# Outputs go to target/<this file's name> in the directory mm runs in, unless\n# output = \"...\" (relative to this file) says where.\n");
    t.push_str("algorithms = [\"adaptive\", \"kinematic\"]\n\n");
    if let Some(p) = &platform {
        write_platform(&mut t, opts, p);
    }
    write_arm(&mut t, &arm, platform.as_ref());
    if mobile {
        let text = if g.kind == PlatformKind::Differential {
            "[kinematic]\n\
             # The Lee-Lee-Teng law: k0 on the error along the heading, k1 on the heading error (1/s);\n\
             # the lateral error decays at about eps v_d per second (eps < 0.5).\n\
             k0 = 1.0\nk1 = 1.0\neps = 0.4\n\n"
        } else {
            "[kinematic]\n\
             # The holonomic law: the position and heading errors decay as exp(-k0 t), exp(-k1 t).\n\
             k0 = 1.0\nk1 = 1.0\n\n"
        };
        t.push_str(text);
    }
    t.push_str(
        "[dynamic]\n\
         lambda = 2.0\n\
         # K(0), a bound on K and Gamma per entry from the model at the initial posture and the\n\
         # control rate (docs/controller.md, \"Gains from the model\"); k0_wheels, k0_arm or gamma\n\
         # here replace the rule's.\n\
         gains = \"model\"\n\
         # a_hat within +- 100 % of the description's base parameters.\n\
         projection = 1.0\n\
         params = \"base\"\n\
         # a_hat(0) = 0.6 a: the law starts from estimates 40 % below the description's.\n\
         guess_factor = 0.6\n\n",
    );
    let _ = write!(
        t,
        "[simulation]\n\
         # Sampled-data control at 1 kHz, the plant integrated by RK4 in steps of the sample\n\
         # period with the command held.\n\
         timing = \"sampled\"\n\
         control_rate = 1000.0\n\
         integrator = \"rk4\"\n\
         dt = 1e-3\n\
         t_end = {}\n\
         log_interval = 0.02\n",
        num(opts.t_end.unwrap_or(DEFAULT_T_END))
    );
    if efforts {
        t.push_str("# The description gives effort limits: torques clipped to them (adaptation frozen while\n# clipped), positions and rates outside the joints' limits are faults.\nlimits = true\n");
    } else {
        t.push_str("# The description gives no effort limits.\nlimits = false\n");
    }
    Ok(t)
}

/// The file's header: how it was made, the robot, and what to change.
fn header<M: RobotModel>(model: &M, robot: &str, command: &str, mobile: bool) -> String {
    let g = model.platform();
    let lay = model.dims().layout;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# A scenario for {} ({robot}), written by\n#   {command}\n# and runnable as written: `mm simulate <this file>`.",
        model.name()
    );
    if mobile {
        let _ = writeln!(
            t,
            "# The robot: a {} platform (wheel radius {} m, track {} m, {} wheel rates in eta) and\n# {} arm joints.",
            g.kind.name(),
            num(g.radius),
            num(g.track),
            lay.wheels,
            lay.arm
        );
    } else {
        let _ = writeln!(
            t,
            "# The robot: {} arm joints on a fixed base (no platform trajectory).",
            lay.arm
        );
    }
    t.push_str(if mobile {
        "# What to change: the desired motion ([trajectory], [arm]), the initial offset ([initial];\n\
         # keep eta the wheel rates of the path's initial velocity), t_end, and the runs\n"
    } else {
        "# What to change: the arm's motion ([arm]), its initial posture ([initial]), t_end, and\n\
         # the runs\n"
    });
    t.push_str(
        "# (`algorithms`: adaptive, adaptive_explicit, exact_linearization, slotine_li_known,\n\
         # kinematic). The gains are scaled to the robot by the model (gains = \"model\").\n",
    );
    t
}

fn write_platform(t: &mut String, opts: &InitOptions, p: &PlatformPlan) {
    let _ = writeln!(t, "[trajectory]\n# {}", wrap_comment(&p.comment));
    let _ = writeln!(t, "kind = \"{}\"", opts.kind().name());
    for (k, v) in &p.keys {
        let _ = writeln!(t, "{k} = {v}");
    }
    t.push('\n');
}

fn write_arm(t: &mut String, arm: &ArmPlan, platform: Option<&PlatformPlan>) {
    let names = arm.names.join(", ");
    t.push_str("[arm]\n");
    match &arm.sine {
        None => {
            t.push_str("# Each joint at 0 moved into the middle 80 % of its range, held.\n");
            let _ = writeln!(t, "kind = \"constant\"\n# {}", wrap_comment(&names));
            let _ = writeln!(t, "position = {}", array(&arm.posture));
        }
        Some((amplitude, rate)) => {
            t.push_str("# q_i = centre_i + amplitude_i sin(rate_i t): each centre 0, moved in so that the sine stays\n# in the middle 80 % of the joint's range; the peak rates within 30 % of the velocity limits.\n");
            let _ = writeln!(t, "kind = \"sine\"\n# {}", wrap_comment(&names));
            let _ = writeln!(t, "centre = {}", array(&arm.posture));
            let _ = writeln!(t, "amplitude = {}", array(amplitude));
            let _ = writeln!(t, "rate = {}", array(rate));
        }
    }
    t.push_str("\n[initial]\n");
    if let Some(p) = platform {
        let _ = writeln!(
            t,
            "# The tracked point {} m behind and {} m right of the path's start, turned {HEADING_OFFSET} rad away.\n# x, y, theta\nroot_pose = {}",
            num(p.offset),
            num(p.offset),
            array(&p.root_pose)
        );
    }
    let _ = writeln!(
        t,
        "# Off the posture by 0.1 rad (0.02 m) or less, the way gravity pulls each loaded joint: within\n# the limits, lambda times the offset within 30 % of each velocity limit.\n# {}\narm = {}",
        wrap_comment(&names),
        array(&arm.initial)
    );
    if let Some(p) = platform {
        let _ = writeln!(
            t,
            "# The wheel rates of the path's initial velocity.\n# {}\neta = {}",
            p.eta_names.join(", "),
            array(&p.eta)
        );
    }
    t.push('\n');
}

/// A comment's text wrapped at about 95 columns, continued with `# `.
fn wrap_comment(s: &str) -> String {
    let mut out = String::new();
    let mut line = 0;
    for w in s.split_whitespace() {
        if line > 0 && line + 1 + w.len() > 94 {
            out.push_str("\n# ");
            line = 0;
        } else if line > 0 {
            out.push(' ');
            line += 1;
        }
        out.push_str(w);
        line += w.len();
    }
    out
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A TOML float: the shortest text that reads back as `v` (always with a point or exponent).
fn num(v: f64) -> String {
    format!("{:?}", if v == 0.0 { 0.0 } else { v })
}

/// A TOML array of floats.
fn array(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// `v` to 10 significant digits (no rounding noise in the file).
fn round(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.9e}").parse().unwrap_or(v)
}

/// `v` to `digits` significant digits.
fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// `v` (> 0) rounded down to 2 significant digits.
fn round_down(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return v.max(0.0);
    }
    let scale = 10f64.powi(1 - v.log10().floor() as i32);
    round((v * scale).floor() / scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_to_the_common_ancestor() {
        let p = relative_path(Path::new("/a/b/c"), Path::new("/a/robots/r.urdf"));
        assert_eq!(p, Path::new("../../robots/r.urdf"));
        let p = relative_path(Path::new("/a"), Path::new("/a/r.urdf"));
        assert_eq!(p, Path::new("r.urdf"));
    }

    #[test]
    fn rounding_keeps_numbers_short() {
        assert_eq!(round_down(0.3456), 0.34);
        assert_eq!(round_down(12.9), 12.0);
        assert_eq!(round_sig(2.022, 2), 2.0);
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(2.0), "2.0");
        assert_eq!(num(-0.0), "0.0");
    }

    #[test]
    fn options_are_checked_by_name() {
        let bad = |o: InitOptions, key: &str| {
            let e = o.validate().unwrap_err();
            assert!(e.to_string().contains(key), "{e}");
        };
        let o = InitOptions::default;
        bad(
            InitOptions {
                radius: Some(0.0),
                ..o()
            },
            "--radius",
        );
        bad(
            InitOptions {
                radius: Some(f64::NAN),
                ..o()
            },
            "--radius",
        );
        bad(
            InitOptions {
                rate: Some(f64::INFINITY),
                ..o()
            },
            "--rate",
        );
        bad(
            InitOptions {
                speed: Some(1.0),
                ..o()
            },
            "--speed",
        );
        bad(
            InitOptions {
                t_end: Some(-1.0),
                ..o()
            },
            "--t-end",
        );
        assert!(TrajectoryKind::parse("spiral")
            .unwrap_err()
            .to_string()
            .contains("unknown trajectory kind"));
    }
}
