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

use mm_runtime::RobotModel;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

mod arm;
mod numbers;
mod platform;
mod text;

use numbers::{array, num, round, round_down, round_sig};

pub use arm::{arm_plan, ArmPlan};
pub use platform::{platform_plan, PlatformPlan};
pub use text::scenario_text;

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
