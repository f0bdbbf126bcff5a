//! Desired trajectories with exact time derivatives by forward-mode automatic differentiation.
//!
//! A platform trajectory gives the desired pose (x_d, y_d, theta_d) of the platform's tracked
//! point (the axle midpoint of a (2,0) platform, the unicycle point) as a function of time, generic over dual numbers; [`desired_platform`]
//! differentiates it to get v_d and w_d of the nonholonomic constraint (20),
//! `xdot_d = cos(theta_d) v_d`, `ydot_d = sin(theta_d) v_d`, `thetadot_d = w_d`, and
//! [`constraint_violation`] measures how far a trajectory is from satisfying it.

use crate::real::{Dual, Dual2, Real};
use core::f64::consts::PI;

/// A desired platform motion (x_d(t), y_d(t), theta_d(t)).
pub trait PlatformTrajectory: Send + Sync {
    /// The desired pose at time `t`, for any dual-number scalar.
    fn pose<D: Real>(&self, t: D) -> [D; 3];
}

/// A desired manipulator motion q_rd(t).
pub trait ArmTrajectory: Send + Sync {
    /// Number of joints.
    fn len(&self) -> usize;
    /// Whether there are no joints.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The desired position of joint `joint` (0-based, below [`ArmTrajectory::len`]) at time
    /// `t`.
    fn position<D: Real>(&self, joint: usize, t: D) -> D;
    /// Checks the trajectory's own data (a controller calls it when it is built).
    fn check(&self) -> Result<(), &'static str> {
        Ok(())
    }
}

/// The desired platform state at one time: pose, v_d, w_d (and their derivative parts when the
/// scalar is dual).
#[derive(Clone, Copy, Debug)]
pub struct DesiredPlatform<D> {
    /// x_d.
    pub x: D,
    /// y_d.
    pub y: D,
    /// theta_d.
    pub theta: D,
    /// Forward velocity v_d = xdot_d cos(theta_d) + ydot_d sin(theta_d).
    pub v: D,
    /// Angular velocity w_d = thetadot_d.
    pub w: D,
    /// xdot_d (world frame): with `ydot`, the whole velocity of the point, sideways part
    /// included (a (3,0) platform may move sideways).
    pub xdot: D,
    /// ydot_d (world frame).
    pub ydot: D,
}

/// Evaluates a platform trajectory with its first derivative (by dual numbers over `D`).
pub fn desired_platform<T: PlatformTrajectory, D: Real>(traj: &T, t: D) -> DesiredPlatform<D> {
    let p = traj.pose(Dual::new(t, D::from(1.0)));
    let (x, y, th) = (p[0].re, p[1].re, p[2].re);
    let (xd, yd, thd) = (p[0].eps, p[1].eps, p[2].eps);
    DesiredPlatform {
        x,
        y,
        theta: th,
        v: xd * th.cos() + yd * th.sin(),
        w: thd,
        xdot: xd,
        ydot: yd,
    }
}

/// The lateral velocity `-xdot_d sin(theta_d) + ydot_d cos(theta_d)` of a trajectory at `t`:
/// zero exactly when the nonholonomic constraint (20) holds.
pub fn constraint_violation<T: PlatformTrajectory>(traj: &T, t: f64) -> f64 {
    let p = traj.pose(Dual::new(t, 1.0));
    -p[0].eps * p[2].re.sin() + p[1].eps * p[2].re.cos()
}

/// Position, velocity and acceleration of an arm trajectory at `t` (by second-order duals),
/// written into the first `traj.len()` entries of `q`, `qd` and `qdd`.
pub fn arm_state_into<T: ArmTrajectory>(
    traj: &T,
    t: f64,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) {
    for j in 0..traj.len() {
        let (v, d1, d2) = traj.position(j, Dual2::variable2(t)).parts();
        q[j] = v;
        qd[j] = d1;
        qdd[j] = d2;
    }
}

/// [`arm_state_into`] into new vectors.
#[cfg(feature = "std")]
pub fn arm_state<T: ArmTrajectory>(traj: &T, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = traj.len();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    arm_state_into(traj, t, &mut q, &mut qd, &mut qdd);
    (q, qd, qdd)
}

/// The paper's circle: x_d = R sin(w t), y_d = -R cos(w t), theta_d = w t (R = 10, w = 1 in
/// the paper's study).
#[derive(Clone, Copy, Debug)]
pub struct Circle {
    /// Radius R.
    pub radius: f64,
    /// Angular rate w.
    pub rate: f64,
}

impl Default for Circle {
    fn default() -> Self {
        Circle {
            radius: 10.0,
            rate: 1.0,
        }
    }
}

impl PlatformTrajectory for Circle {
    fn pose<D: Real>(&self, t: D) -> [D; 3] {
        let a = t * self.rate;
        [a.sin() * self.radius, -a.cos() * self.radius, a]
    }
}

/// A straight line from (x0, y0) along heading theta at constant speed v.
#[derive(Clone, Copy, Debug)]
pub struct Line {
    /// Start point.
    pub start: [f64; 2],
    /// Heading.
    pub heading: f64,
    /// Speed.
    pub speed: f64,
}

impl PlatformTrajectory for Line {
    fn pose<D: Real>(&self, t: D) -> [D; 3] {
        let s = t * self.speed;
        [
            s * self.heading.cos() + self.start[0],
            s * self.heading.sin() + self.start[1],
            D::from(self.heading),
        ]
    }
}

/// A figure eight (lemniscate of Gerono), x = A sin(w t), y = A sin(w t) cos(w t), with the
/// heading along the path tangent, so that the constraint (20) holds exactly.
///
/// The heading is continuous (unwrapped): the tangent angle of this curve swings between
/// +pi/4 and -5 pi/4 (for A w > 0) and never winds, so it is taken on the branch that stays
/// continuous instead of atan2's principal value, which jumps by 2 pi wherever the tangent
/// points along -x (t = 3 pi / (4 w) + k 2 pi / w). theta_e is never wrapped, so such a jump
/// would make the kinematic law command a full extra turn.
#[derive(Clone, Copy, Debug)]
pub struct FigureEight {
    /// Size A.
    pub size: f64,
    /// Rate w.
    pub rate: f64,
}

impl PlatformTrajectory for FigureEight {
    fn pose<D: Real>(&self, t: D) -> [D; 3] {
        // Differentiate the position once more inside to get the tangent direction.
        let p = |s: Dual<D>| {
            let a = s * self.rate;
            (a.sin() * self.size, a.sin() * a.cos() * self.size)
        };
        let (x, y) = p(Dual::new(t, D::from(1.0)));
        // The tangent (x', y') never vanishes for this curve (x' = A w cos, y' = A w cos 2).
        // Where x' = 0, y' has the sign of -A w; with x' < 0 the heading is taken from the
        // branch that meets the principal one there, atan2(-y', -x') - sign(A w) pi.
        let (dx, dy) = (x.eps, y.eps);
        let heading = if dx.re() >= 0.0 {
            dy.atan2(dx)
        } else {
            let turn = if self.size * self.rate >= 0.0 {
                PI
            } else {
                -PI
            };
            (-dy).atan2(-dx) - turn
        };
        [x.re, y.re, heading]
    }
}

/// One segment of [`Waypoints`]: its start time and, per coordinate, the quintic coefficients
/// c0..c5 in the local time s = t - start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Segment {
    /// Start time of the segment.
    pub start: f64,
    /// Its length, s.
    pub duration: f64,
    /// Per coordinate (x, y, theta): c0..c5.
    pub coefs: [[f64; 6]; 3],
}

/// A piecewise quintic through waypoints (x, y, theta) at given times, holding the first pose
/// before the first time and the last after the last, with zero velocity and
/// acceleration at the first and last waypoint and velocities at the inner waypoints from the
/// neighbouring slopes. Each coordinate is interpolated on its own, so the nonholonomic
/// constraint (20) holds only where the waypoints are consistent with it: check it with
/// [`constraint_violation`].
///
/// Headings are unwrapped before interpolation: each waypoint's theta is moved by a multiple
/// of 2 pi to lie within pi of the previous one, so that a heading given as 3.0 then -3.0 turns
/// by 0.28 rad, not by -6 rad (theta_e is never wrapped, so the law would follow the long
/// way round).
///
/// `S` holds the segments: a `Vec<Segment>` from [`Waypoints::new`], or a caller's buffer from
/// [`Waypoints::new_in`] (no allocation).
#[derive(Clone, Debug)]
pub struct Waypoints<S> {
    segments: S,
}

/// Checks waypoint times and poses.
fn check_waypoints(times: &[f64], points: &[[f64; 3]]) -> Result<(), &'static str> {
    if times.len() < 2 || times.len() != points.len() {
        return Err("waypoints need at least two times and one point per time");
    }
    if times.windows(2).any(|w| w[1] <= w[0]) || times.iter().any(|t| !t.is_finite()) {
        return Err("waypoint times must be finite and strictly increasing");
    }
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err("waypoint poses must be finite");
    }
    Ok(())
}

/// Waypoint `k` with its heading unwrapped against the previous (unwrapped) one.
fn unwrapped(points: &[[f64; 3]], k: usize, prev_theta: f64) -> [f64; 3] {
    let mut p = points[k];
    if k > 0 {
        let turns = libm::round((prev_theta - p[2]) / (2.0 * PI));
        p[2] += 2.0 * PI * turns;
    }
    p
}

/// Fills `out` (one entry per interval) with the quintic segments.
fn fill_segments(times: &[f64], points: &[[f64; 3]], out: &mut [Segment]) {
    let n = times.len();
    // Unwrapped points k-1, k, k+1 as the loop moves along.
    let mut cur = unwrapped(points, 0, 0.0);
    let mut next = unwrapped(points, 1, cur[2]);
    let mut v_cur = [0.0; 3];
    for k in 0..n - 1 {
        let after = (k + 2 < n).then(|| unwrapped(points, k + 2, next[2]));
        let mut v_next = [0.0; 3];
        if let Some(a) = after {
            for c in 0..3 {
                let s0 = (next[c] - cur[c]) / (times[k + 1] - times[k]);
                let s1 = (a[c] - next[c]) / (times[k + 2] - times[k + 1]);
                v_next[c] = 0.5 * (s0 + s1);
            }
        }
        let h = times[k + 1] - times[k];
        let mut seg = Segment {
            start: times[k],
            duration: h,
            coefs: [[0.0; 6]; 3],
        };
        for c in 0..3 {
            let (p0, p1, v0, v1) = (cur[c], next[c], v_cur[c], v_next[c]);
            // Quintic with zero end accelerations.
            let d = p1 - p0 - v0 * h;
            let e = v1 - v0;
            let c3 = (10.0 * d - 4.0 * e * h) / (h * h * h);
            let c4 = (-15.0 * d + 7.0 * e * h) / (h * h * h * h);
            let c5 = (6.0 * d - 3.0 * e * h) / (h * h * h * h * h);
            seg.coefs[c] = [p0, v0, 0.0, c3, c4, c5];
        }
        out[k] = seg;
        cur = next;
        v_cur = v_next;
        if let Some(a) = after {
            next = a;
        }
    }
}

#[cfg(feature = "std")]
impl Waypoints<Vec<Segment>> {
    /// A trajectory through `points` at `times` (strictly increasing, at least two).
    pub fn new(
        times: &[f64],
        points: &[[f64; 3]],
    ) -> Result<Self, crate::error::InvalidTrajectory> {
        check_waypoints(times, points).map_err(crate::error::InvalidTrajectory)?;
        let mut segments = vec![Segment::default(); times.len() - 1];
        fill_segments(times, points, &mut segments);
        Ok(Waypoints { segments })
    }
}

impl<'a> Waypoints<&'a mut [Segment]> {
    /// [`Waypoints::new`] into a caller's buffer of at least `times.len() - 1` segments, without
    /// allocation.
    pub fn new_in(
        times: &[f64],
        points: &[[f64; 3]],
        buffer: &'a mut [Segment],
    ) -> Result<Self, &'static str> {
        check_waypoints(times, points)?;
        if buffer.len() < times.len() - 1 {
            return Err("the segment buffer is shorter than the number of waypoint intervals");
        }
        let segments = &mut buffer[..times.len() - 1];
        fill_segments(times, points, segments);
        Ok(Waypoints { segments })
    }
}

impl<S: AsRef<[Segment]> + Send + Sync> PlatformTrajectory for Waypoints<S> {
    fn pose<D: Real>(&self, t: D) -> [D; 3] {
        let segs = self.segments.as_ref();
        let tr = t.re();
        let k = segs.iter().rposition(|s| s.start <= tr).unwrap_or(0);
        let seg = &segs[k];
        // Before the first waypoint and after the last the pose holds (zero velocity).
        let s = if tr < seg.start {
            D::from(0.0)
        } else if tr > seg.start + seg.duration {
            D::from(seg.duration)
        } else {
            t - seg.start
        };
        let mut out = [D::from(0.0); 3];
        for (c, o) in out.iter_mut().enumerate() {
            let a = &segs[k].coefs[c];
            let mut acc = D::from(a[5]);
            for i in (0..5).rev() {
                acc = acc * s + a[i];
            }
            *o = acc;
        }
        out
    }
}

/// A constant arm posture; `S` holds the joint positions (a `Vec<f64>`, an array or a slice).
#[derive(Clone, Debug)]
pub struct ConstantArm<S>(pub S);

impl<S: AsRef<[f64]> + Send + Sync> ArmTrajectory for ConstantArm<S> {
    fn len(&self) -> usize {
        self.0.as_ref().len()
    }
    fn position<D: Real>(&self, joint: usize, _t: D) -> D {
        D::from(self.0.as_ref()[joint])
    }
}

/// A sinusoidal arm motion q_i = c_i + A_i sin(w_i t); `S` holds one value per joint.
#[derive(Clone, Debug)]
pub struct SineArm<S> {
    /// Centres c_i.
    pub centre: S,
    /// Amplitudes A_i.
    pub amplitude: S,
    /// Rates w_i.
    pub rate: S,
}

impl<S: AsRef<[f64]> + Send + Sync> ArmTrajectory for SineArm<S> {
    fn len(&self) -> usize {
        self.centre.as_ref().len()
    }
    fn check(&self) -> Result<(), &'static str> {
        let n = self.centre.as_ref().len();
        if self.amplitude.as_ref().len() != n || self.rate.as_ref().len() != n {
            return Err("the sine arm motion needs one centre, amplitude and rate per joint");
        }
        let all = [
            self.centre.as_ref(),
            self.amplitude.as_ref(),
            self.rate.as_ref(),
        ];
        if all.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
            return Err("the sine arm motion's centres, amplitudes and rates must be finite");
        }
        Ok(())
    }
    fn position<D: Real>(&self, joint: usize, t: D) -> D {
        let (c, a, w) = (
            self.centre.as_ref()[joint],
            self.amplitude.as_ref()[joint],
            self.rate.as_ref()[joint],
        );
        (t * w).sin() * a + c
    }
}

/// An arm motion played back from samples of positions and velocities (a designed excitation,
/// a logged motion): cubic Hermite interpolation between samples, so positions and velocities
/// are continuous and the accelerations piecewise linear; repeated with the table's span as
/// its period (the first and last samples should then be the same state). Joints without a
/// column hold a constant position.
#[cfg(feature = "std")]
#[derive(Clone, Debug)]
pub struct TableArm {
    t: Vec<f64>,
    /// Per joint: `Some((q, qd))` samples, or `None` with `hold[joint]`.
    columns: Vec<Option<(Vec<f64>, Vec<f64>)>>,
    hold: Vec<f64>,
}

#[cfg(feature = "std")]
impl TableArm {
    /// A table of times `t` (at least two, strictly increasing) and, per joint, its samples
    /// or a constant position.
    pub fn new(
        t: Vec<f64>,
        columns: Vec<Option<(Vec<f64>, Vec<f64>)>>,
        hold: Vec<f64>,
    ) -> Result<Self, crate::error::InvalidTrajectory> {
        if t.len() < 2 || t.iter().any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
            return Err(crate::error::InvalidTrajectory(
                "a played-back motion needs at least two finite, increasing times",
            ));
        }
        if hold.len() != columns.len() {
            return Err(crate::error::InvalidTrajectory(
                "a played-back motion needs one column or held position per joint",
            ));
        }
        for (q, qd) in columns.iter().flatten() {
            if q.len() != t.len() || qd.len() != t.len() {
                return Err(crate::error::InvalidTrajectory(
                    "a played-back column has another length than its times",
                ));
            }
            if q.iter().chain(qd).any(|x| !x.is_finite()) {
                return Err(crate::error::InvalidTrajectory(
                    "a played-back motion must be finite",
                ));
            }
        }
        Ok(TableArm { t, columns, hold })
    }
}

#[cfg(feature = "std")]
impl ArmTrajectory for TableArm {
    fn len(&self) -> usize {
        self.columns.len()
    }
    fn position<D: Real>(&self, joint: usize, t: D) -> D {
        let Some((q, qd)) = &self.columns[joint] else {
            return D::from(self.hold[joint]);
        };
        let (t0, t1) = (self.t[0], self.t[self.t.len() - 1]);
        let span = t1 - t0;
        // Into one period (a constant shift: the derivatives are unchanged).
        let shift = libm::floor((t.re() - t0) / span) * span;
        let local = t - shift;
        let lr = local.re();
        let i = match self.t.partition_point(|&x| x <= lr) {
            0 => 0,
            k => (k - 1).min(self.t.len() - 2),
        };
        let h = self.t[i + 1] - self.t[i];
        let s = (local - self.t[i]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = s3 * 2.0 - s2 * 3.0 + 1.0;
        let h10 = s3 - s2 * 2.0 + s;
        let h01 = s2 * 3.0 - s3 * 2.0;
        let h11 = s3 - s2;
        h00 * q[i] + h10 * (h * qd[i]) + h01 * q[i + 1] + h11 * (h * qd[i + 1])
    }
}

/// The paper's desired arm posture (pi/2, 1, pi/2).
pub fn paper_arm() -> ConstantArm<[f64; 3]> {
    ConstantArm([PI / 2.0, 1.0, PI / 2.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_satisfies_the_constraint_with_v_10_w_1() {
        let c = Circle::default();
        for k in 0..50 {
            let t = k as f64 * 0.37;
            assert!(constraint_violation(&c, t).abs() < 1e-12);
            let d = desired_platform(&c, t);
            assert!((d.v - 10.0).abs() < 1e-12);
            assert!((d.w - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn line_and_eight_satisfy_the_constraint() {
        let l = Line {
            start: [1.0, 2.0],
            heading: 0.7,
            speed: 0.5,
        };
        let e = FigureEight {
            size: 3.0,
            rate: 0.2,
        };
        for k in 0..50 {
            let t = k as f64 * 0.61;
            assert!(constraint_violation(&l, t).abs() < 1e-12);
            assert!(constraint_violation(&e, t).abs() < 1e-12, "eight at {t}");
        }
    }

    /// The largest change of theta_d between samples `h` apart over `[t0, t1]`.
    fn largest_heading_step<T: PlatformTrajectory>(traj: &T, t0: f64, t1: f64, h: f64) -> f64 {
        let n = ((t1 - t0) / h).ceil() as usize;
        let mut prev = traj.pose(t0)[2];
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            let th = traj.pose(t0 + k as f64 * h)[2];
            worst = worst.max((th - prev).abs());
            prev = th;
        }
        worst
    }

    #[test]
    fn figure_eight_heading_is_continuous_across_the_old_jumps() {
        // atan2's principal value jumps by 2 pi where the tangent points along -x:
        // t = 3 pi / (4 w) + k 2 pi / w (7.854 s for w = 0.3). Sample densely around each such
        // point over two periods, for both signs of A w, and along the whole curve.
        for (size, rate) in [(4.0, 0.3), (4.0, -0.3), (-2.5, 0.7), (1.0, 2.0)] {
            let e = FigureEight { size, rate };
            let w: f64 = rate;
            let period = 2.0 * PI / w.abs();
            // |d theta/dt| is bounded by the curvature times the speed; 1e-4 s steps stay well
            // below 0.01 rad, a 2 pi jump does not.
            for k in 0..3 {
                for base in [3.0 * PI / 4.0, 5.0 * PI / 4.0] {
                    let tj = base / w.abs() + k as f64 * period;
                    let step = largest_heading_step(&e, tj - 0.05, tj + 0.05, 1e-4);
                    assert!(
                        step < 0.01,
                        "A = {size}, w = {rate}: step {step} near t = {tj}"
                    );
                }
            }
            let step = largest_heading_step(&e, 0.0, 2.0 * period, 1e-3);
            assert!(step < 0.05, "A = {size}, w = {rate}: step {step}");
            // Still the tangent direction (mod 2 pi), so (20) holds, and periodic.
            for k in 0..200 {
                let t = k as f64 * 0.0371 * period;
                assert!(constraint_violation(&e, t).abs() < 1e-12, "eight at {t}");
                let d = desired_platform(&e, t);
                assert!(d.v.abs() > 0.0);
                let th0 = e.pose(t)[2];
                let th1 = e.pose(t + period)[2];
                assert!((th0 - th1).abs() < 1e-9, "heading not periodic at {t}");
            }
        }
    }

    #[test]
    fn waypoint_headings_are_unwrapped() {
        // 3.0 then -3.0 is a turn of 2 pi - 6 = 0.283 rad, not of -6 rad.
        let w = Waypoints::new(
            &[0.0, 1.0, 2.0, 3.0],
            &[
                [0.0, 0.0, 3.0],
                [1.0, 0.0, -3.0],
                [2.0, 0.0, 3.1],
                [3.0, 0.0, -3.1],
            ],
        )
        .unwrap();
        let th = |t: f64| w.pose(t)[2];
        assert!((th(1.0) - (2.0 * PI - 3.0)).abs() < 1e-12, "{}", th(1.0));
        assert!((th(2.0) - 3.1).abs() < 1e-12, "{}", th(2.0));
        assert!((th(3.0) - (2.0 * PI - 3.1)).abs() < 1e-12, "{}", th(3.0));
        assert!(largest_heading_step(&w, 0.0, 3.0, 1e-3) < 0.01);
        assert!(Waypoints::new(&[0.0, 1.0], &[[0.0; 3], [f64::NAN, 0.0, 0.0]]).is_err());
    }

    #[test]
    fn waypoints_interpolate_and_violations_are_measured() {
        let w = Waypoints::new(
            &[0.0, 2.0, 4.0, 7.0],
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [3.0, 1.0, 0.5],
            ],
        )
        .unwrap();
        let p = w.pose(2.0f64);
        assert!((p[0] - 1.0).abs() < 1e-12 && p[1].abs() < 1e-12);
        let p = w.pose(7.0f64);
        assert!((p[0] - 3.0).abs() < 1e-12 && (p[2] - 0.5).abs() < 1e-12);
        // The first segment moves along x with theta = 0: consistent with (20).
        assert!(constraint_violation(&w, 1.0).abs() < 1e-12);
        // The last one turns by interpolating theta on its own: not consistent.
        assert!(constraint_violation(&w, 5.5).abs() > 1e-3);
        assert!(Waypoints::new(&[0.0, 0.0], &[[0.0; 3], [1.0; 3]]).is_err());
    }

    #[test]
    fn arm_derivatives_are_exact() {
        let a = SineArm {
            centre: [1.0],
            amplitude: [0.5],
            rate: [2.0],
        };
        let (q, qd, qdd) = arm_state(&a, 0.3);
        assert!((q[0] - (1.0 + 0.5 * (0.6f64).sin())).abs() < 1e-15);
        assert!((qd[0] - (1.0 * (0.6f64).cos())).abs() < 1e-15);
        assert!((qdd[0] + 2.0 * (0.6f64).sin()).abs() < 1e-14);
    }
}
