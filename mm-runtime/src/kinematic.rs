//! The Lee-Lee-Teng kinematic controller of section 6.1 (docs/paper-corrections.md, sections 2
//! and 3: sigma with h, and w_d in w_r), and the conversion of the unicycle velocities
//! (v_r, w_r) into drive-wheel rates eta_r.
//!
//! Errors in the robot frame: `(x_e, y_e, theta_e) = Rot(Z, -theta) (x_d - x, y_d - y,
//! theta_d - theta)`, and
//!
//! ```text
//! v_r   = k0 x_e + v_d cos(theta_e)
//! w_r   = w_d + beta / alpha + k1 sigma,        sigma = theta_e + eps h y_e / (1 + L)
//! beta  = eps { (hdot y_e - h w_d x_e + h v_d sin theta_e) / (1 + L)
//!               - h y_e (y_e v_d sin theta_e - k0 x_e^2) / ((1 + L)^2 L) }
//! alpha = 1 + eps h x_e / (1 + L) - eps h theta_e y_e / ((1 + L)^2 L)
//! L     = sqrt(theta_e^2 + x_e^2 + y_e^2 + delta^2)
//! ```
//!
//! with `h(t) = 1 + gamma cos(t - t0)`. The printed "1 +" in w_r is w_d. Everything is generic
//! over dual numbers, so d(eta_r)/dt along the measured motion is one forward-mode evaluation.
//! theta_e is never wrapped.

use crate::fault::Fault;
use crate::real::Real;
use crate::trajectory::DesiredPlatform;
use crate::PlatformGeometry;

/// Gains of the Lee-Lee-Teng law. With the `serde` feature they read from a table whose
/// missing keys take the defaults and whose unknown keys are refused (a scenario's
/// `[kinematic]`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct LltGains {
    /// k0 > 0.
    pub k0: f64,
    /// k1 > 0.
    pub k1: f64,
    /// 0 < eps < 1 / (2 (1 + gamma)).
    pub eps: f64,
    /// 0 <= gamma < 1 (h = 1 + gamma cos(t - t0)).
    pub gamma: f64,
    /// t0 of h.
    pub t0: f64,
    /// Regularization delta > 0 of L (the removable singularity at L = 0).
    pub delta: f64,
}

impl Default for LltGains {
    fn default() -> Self {
        LltGains {
            k0: 2.0,
            k1: 2.0,
            eps: 0.2,
            gamma: 0.0,
            t0: 0.0,
            delta: 1e-6,
        }
    }
}

impl LltGains {
    /// Checks the gains against the bounds of the law.
    pub fn validate(&self) -> Result<(), Fault> {
        let bad = |name: &'static str, value: f64, bound: &'static str, limit: Option<f64>| {
            Err(Fault::Gain {
                name,
                index: None,
                value,
                bound,
                limit,
            })
        };
        if !(self.k0 > 0.0 && self.k0.is_finite()) {
            return bad("k0", self.k0, "k0 > 0", None);
        }
        if !(self.k1 > 0.0 && self.k1.is_finite()) {
            return bad("k1", self.k1, "k1 > 0", None);
        }
        if !(0.0..1.0).contains(&self.gamma) {
            return bad("gamma", self.gamma, "0 <= gamma < 1", None);
        }
        let emax = 1.0 / (2.0 * (1.0 + self.gamma));
        if !(self.eps > 0.0 && self.eps < emax) {
            return bad("eps", self.eps, "0 < eps < 1/(2(1+gamma))", Some(emax));
        }
        if !(self.delta > 0.0 && self.delta.is_finite()) {
            return bad("delta", self.delta, "delta > 0", None);
        }
        if !self.t0.is_finite() {
            return bad("t0", self.t0, "finite", None);
        }
        Ok(())
    }
}

/// The errors and intermediate terms of one evaluation of the law.
#[derive(Clone, Copy, Debug)]
pub struct LltOutput<D> {
    /// x_e.
    pub x_e: D,
    /// y_e.
    pub y_e: D,
    /// theta_e.
    pub theta_e: D,
    /// sigma.
    pub sigma: D,
    /// alpha.
    pub alpha: D,
    /// beta.
    pub beta: D,
    /// v_r.
    pub v_r: D,
    /// w_r.
    pub w_r: D,
}

/// Evaluates the Lee-Lee-Teng law for the unicycle pose (x, y, theta) at time t.
pub fn lee_lee_teng<D: Real>(
    g: &LltGains,
    t: D,
    pose: [D; 3],
    d: &DesiredPlatform<D>,
) -> LltOutput<D> {
    let (s, c) = (pose[2].sin(), pose[2].cos());
    let (dx, dy) = (d.x - pose[0], d.y - pose[1]);
    let x_e = c * dx + s * dy;
    let y_e = -s * dx + c * dy;
    let theta_e = d.theta - pose[2];
    let tt = t - g.t0;
    let h = tt.cos() * g.gamma + 1.0;
    let hdot = -tt.sin() * g.gamma;
    let l = (theta_e * theta_e + x_e * x_e + y_e * y_e + g.delta * g.delta).sqrt();
    let one_l = l + 1.0;
    let one_l2l = one_l * one_l * l;
    let sin_e = theta_e.sin();
    let beta = ((hdot * y_e - h * d.w * x_e + h * d.v * sin_e) / one_l
        - h * y_e * (y_e * d.v * sin_e - x_e * x_e * g.k0) / one_l2l)
        * g.eps;
    let alpha = (h * x_e / one_l - h * theta_e * y_e / one_l2l) * g.eps + 1.0;
    let sigma = theta_e + h * y_e * g.eps / one_l;
    let v_r = x_e * g.k0 + d.v * theta_e.cos();
    let w_r = d.w + beta / alpha + sigma * g.k1;
    LltOutput {
        x_e,
        y_e,
        theta_e,
        sigma,
        alpha,
        beta,
        v_r,
        w_r,
    }
}

/// The unicycle geometry of a (2,0) platform: where the axle midpoint is, which way is forward,
/// and the map between wheel rates and (v, w).
#[derive(Clone, Copy, Debug)]
pub struct Unicycle {
    /// Axle midpoint in the root frame (x, y).
    pub midpoint: [f64; 2],
    /// Heading of the forward direction in the root frame.
    pub heading_offset: f64,
    /// (v, w) = vw_of_eta * eta, row-major 2 x 2.
    pub vw_of_eta: [f64; 4],
    /// eta = eta_of_vw * (v, w), row-major 2 x 2.
    pub eta_of_vw: [f64; 4],
}

impl Unicycle {
    /// Derives the unicycle geometry from a platform's velocity map.
    pub fn new(p: &PlatformGeometry) -> Result<Unicycle, Fault> {
        let s = &p.velocity_map;
        let (mx, my) = (p.tracked_point[0], p.tracked_point[1]);
        // Velocity of the axle midpoint (root frame) per unit rate of each wheel.
        let vm = |i: usize| (s[i][0] - s[i][2] * my, s[i][1] + s[i][2] * mx);
        let (a, b) = (vm(0), vm(1));
        let na = libm::sqrt(a.0 * a.0 + a.1 * a.1);
        if na == 0.0 {
            return Err(Fault::Platform(
                "the first drive wheel does not move the axle midpoint",
            ));
        }
        let n = (a.0 / na, a.1 / na);
        let v_of = |v: (f64, f64)| v.0 * n.0 + v.1 * n.1;
        let m = [v_of(a), v_of(b), s[0][2], s[1][2]];
        let det = m[0] * m[3] - m[1] * m[2];
        if libm::fabs(det) < 1e-12 {
            return Err(Fault::Platform("the wheel rates do not span (v, w)"));
        }
        Ok(Unicycle {
            midpoint: [mx, my],
            heading_offset: libm::atan2(n.1, n.0),
            vw_of_eta: m,
            eta_of_vw: [m[3] / det, -m[1] / det, -m[2] / det, m[0] / det],
        })
    }

    /// The unicycle pose (axle midpoint, forward heading) of a root pose (x, y, theta).
    pub fn pose<D: Real>(&self, root: [D; 3]) -> [D; 3] {
        let (s, c) = (root[2].sin(), root[2].cos());
        [
            root[0] + c * self.midpoint[0] - s * self.midpoint[1],
            root[1] + s * self.midpoint[0] + c * self.midpoint[1],
            root[2] + self.heading_offset,
        ]
    }

    /// Wheel rates for unicycle velocities.
    pub fn eta<D: Real>(&self, v: D, w: D) -> [D; 2] {
        let m = &self.eta_of_vw;
        [v * m[0] + w * m[1], v * m[2] + w * m[3]]
    }

    /// Unicycle velocities of wheel rates.
    pub fn vw(&self, eta: [f64; 2]) -> [f64; 2] {
        let m = &self.vw_of_eta;
        [m[0] * eta[0] + m[1] * eta[1], m[2] * eta[0] + m[3] * eta[1]]
    }
}

/// The holonomic pose-tracking law of a (3,0) platform. The tracked point p (the centroid of
/// the wheel centres, at `point` in the root frame) and the heading theta follow the desired
/// pose with first-order error dynamics:
///
/// ```text
/// pdot_r     = pdot_d + k0 (p_d - p)          (world frame)
/// thetadot_r = thetadot_d + k1 (theta_d - theta)
/// ```
///
/// so that, with the rates tracked exactly, `e_p = p_d - p` and `e_theta = theta_d - theta`
/// decay as `exp(-k0 t)` and `exp(-k1 t)`. The root-frame twist of the root origin,
/// `(R^T (pdot_r - thetadot_r e_z x R point), thetadot_r)`, is mapped to wheel rates by the
/// inverse of the platform's velocity map. theta_e is never wrapped.
#[derive(Clone, Copy, Debug)]
pub struct Holonomic {
    /// The tracked point in the root frame (x, y).
    pub point: [f64; 2],
    /// eta = eta_of_twist * (v_x, v_y, omega), row-major 3 x 3.
    pub eta_of_twist: [f64; 9],
}

impl Holonomic {
    /// Derives the law's geometry from a (3,0) platform's velocity map.
    pub fn new(p: &PlatformGeometry) -> Result<Holonomic, Fault> {
        // M: column i is wheel i's twist per unit rate.
        let m = nalgebra::Matrix3::from_fn(|r, c| p.velocity_map[c][r]);
        let scale = m.amax();
        let det = m.determinant();
        let singular =
            Fault::Platform("the wheel rates do not span the platform's twist (v_x, v_y, omega)");
        if det.is_nan() || libm::fabs(det) <= 1e-12 * scale * scale * scale {
            return Err(singular);
        }
        let Some(inv) = m.try_inverse() else {
            return Err(singular);
        };
        Ok(Holonomic {
            point: [p.tracked_point[0], p.tracked_point[1]],
            eta_of_twist: core::array::from_fn(|k| inv[(k / 3, k % 3)]),
        })
    }

    /// The tracked point's pose (position, heading theta) of a root pose (x, y, theta).
    pub fn pose<D: Real>(&self, root: [D; 3]) -> [D; 3] {
        let (s, c) = (root[2].sin(), root[2].cos());
        [
            root[0] + c * self.point[0] - s * self.point[1],
            root[1] + s * self.point[0] + c * self.point[1],
            root[2],
        ]
    }

    /// Wheel rates of the law at the root pose `root` for the desired pose `d` (with v_d and
    /// w_d), gains k0 (position) and k1 (heading).
    pub fn eta<D: Real>(&self, k0: f64, k1: f64, root: [D; 3], d: &DesiredPlatform<D>) -> [D; 3] {
        let p = self.pose(root);
        // World-frame commands of the tracked point (its whole desired velocity: the platform
        // may move sideways).
        let px = d.xdot + (d.x - p[0]) * k0;
        let py = d.ydot + (d.y - p[1]) * k0;
        let w = d.w + (d.theta - p[2]) * k1;
        // The root origin's world velocity: pdot - w e_z x (R point).
        let (s, c) = (root[2].sin(), root[2].cos());
        let (rx, ry) = (
            c * self.point[0] - s * self.point[1],
            s * self.point[0] + c * self.point[1],
        );
        let (ox, oy) = (px + w * ry, py - w * rx);
        // In the root frame.
        let twist = [c * ox + s * oy, c * oy - s * ox, w];
        let m = &self.eta_of_twist;
        let row =
            |r: usize| twist[0] * m[3 * r] + twist[1] * m[3 * r + 1] + twist[2] * m[3 * r + 2];
        [row(0), row(1), row(2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Dual64;
    use crate::trajectory::{desired_platform, Circle, FigureEight, PlatformTrajectory};
    use proptest::prelude::*;

    fn sigma_identity<T: PlatformTrajectory>(traj: &T, g: &LltGains, t: f64, pose: [f64; 3]) {
        // Along the closed loop (the unicycle moves with v_r, w_r), d(sigma)/dt by AD must be
        // -k1 alpha sigma.
        let d = desired_platform(traj, t);
        let out = lee_lee_teng(g, t, pose, &d);
        let vel = [out.v_r * pose[2].cos(), out.v_r * pose[2].sin(), out.w_r];
        let td = Dual64::new(t, 1.0);
        let pd = [
            Dual64::new(pose[0], vel[0]),
            Dual64::new(pose[1], vel[1]),
            Dual64::new(pose[2], vel[2]),
        ];
        let dd = desired_platform(traj, td);
        let o = lee_lee_teng(g, td, pd, &dd);
        let expected = -g.k1 * out.alpha * out.sigma;
        assert!(
            (o.sigma.eps - expected).abs() <= 1e-9 * expected.abs().max(1.0),
            "dsigma/dt {} vs -k1 alpha sigma {}",
            o.sigma.eps,
            expected
        );
        assert!(out.alpha > 1.0 - g.eps * (1.0 + g.gamma) - 1e-12);
        assert!(out.alpha < 1.0 + g.eps * (1.0 + g.gamma) + 1e-12);
    }

    proptest! {
        #[test]
        fn sigma_decays_as_designed_with_h_in_sigma(
            t in 0.0..50.0f64,
            x in -3.0..3.0f64, y in -3.0..3.0f64, th in -4.0..4.0f64,
            k0 in 0.1..5.0f64, k1 in 0.1..5.0f64, gamma in 0.0..0.9f64, frac in 0.05..0.95f64,
        ) {
            let g = LltGains { k0, k1, gamma, eps: frac / (2.0 * (1.0 + gamma)), t0: 0.3, delta: 1e-6 };
            let c = Circle::default();
            let d = desired_platform(&c, t);
            sigma_identity(&c, &g, t, [d.x + x, d.y + y, d.theta + th]);
            let e = FigureEight { size: 4.0, rate: 0.3 };
            let d = desired_platform(&e, t);
            sigma_identity(&e, &g, t, [d.x + x, d.y + y, d.theta + th]);
        }
    }

    #[test]
    fn gains_outside_bounds_are_rejected() {
        let ok = LltGains::default();
        assert!(ok.validate().is_ok());
        for bad in [
            LltGains { k0: 0.0, ..ok },
            LltGains { k1: -1.0, ..ok },
            LltGains { gamma: 1.0, ..ok },
            LltGains { eps: 0.5, ..ok },
            LltGains {
                eps: 0.3,
                gamma: 0.7,
                ..ok
            },
            LltGains { delta: 0.0, ..ok },
            LltGains { k0: f64::NAN, ..ok },
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains("outside its bounds"), "{e}");
        }
    }

    #[test]
    fn holonomic_law_gives_first_order_error_decay() {
        // Three omni wheels at 120 degrees, radius 0.05, centres 0.2 from a point (0.1, 0).
        let (r, l) = (0.05, 0.2);
        let mut vm = [[0.0; 3]; 3];
        let mut jac = [[0.0; 3]; 3];
        for (i, row) in jac.iter_mut().enumerate() {
            let a = 2.0 * core::f64::consts::PI * i as f64 / 3.0;
            let (cx, cy) = (0.1 + l * a.cos(), l * a.sin());
            let d = [-a.sin(), a.cos()];
            // r phidot = d . (v + w e_z x c)
            *row = [d[0] / r, d[1] / r, (d[0] * -cy + d[1] * cx) / r];
        }
        let inv = nalgebra::Matrix3::from_fn(|i, j| jac[i][j])
            .try_inverse()
            .unwrap();
        for (i, col) in vm.iter_mut().enumerate() {
            *col = [inv[(0, i)], inv[(1, i)], inv[(2, i)]];
        }
        let p = PlatformGeometry {
            radius: r,
            track: l * 3f64.sqrt(),
            kind: crate::PlatformKind::Omnidirectional,
            velocity_map: vm,
            tracked_point: [0.1, 0.0, 0.0],
        };
        let h = Holonomic::new(&p).unwrap();
        // A circle with the heading along the tangent, and a sideways drift at a turning
        // heading (what a (2,0) platform cannot follow).
        struct Sideways;
        impl PlatformTrajectory for Sideways {
            fn pose<D: Real>(&self, t: D) -> [D; 3] {
                [t * 0.2, t * 0.5, (t * 0.3).sin()]
            }
        }
        let (k0, k1) = (2.0, 3.0);
        let cases = [(0.3, 0.2, -0.1, 0.4), (4.0, -1.0, 0.5, -2.0)];
        let ds = cases
            .iter()
            .map(|c| desired_platform(&Circle::default(), c.0))
            .chain(cases.iter().map(|c| desired_platform(&Sideways, c.0)));
        for (&(_, dx, dy, dth), d) in cases.iter().cycle().zip(ds) {
            // A root pose whose tracked point is off the desired one by (dx, dy, dth).
            let th = d.theta - dth;
            let (s, co) = (th.sin(), th.cos());
            let root = [d.x - dx - (co * 0.1), d.y - dy - (s * 0.1), th];
            let eta = h.eta(k0, k1, root, &d);
            // The twist these rates make, in the world frame at the tracked point.
            let tw: [f64; 3] = core::array::from_fn(|k| (0..3).map(|i| vm[i][k] * eta[i]).sum());
            let (vx, vy) = (co * tw[0] - s * tw[1], s * tw[0] + co * tw[1]);
            let (rx, ry) = (co * 0.1, s * 0.1);
            let (px, py) = (vx - tw[2] * ry, vy + tw[2] * rx);
            let want = [d.xdot + k0 * dx, d.ydot + k0 * dy, d.w + k1 * dth];
            for (got, want) in [px, py, tw[2]].iter().zip(want) {
                assert!((got - want).abs() < 1e-12, "{got} vs {want}");
            }
        }
    }

    #[test]
    fn paper_normalization_gives_v_sum_w_difference() {
        // r = 2, b = 1, root 0.3 behind the axle (the rtr_2_0 geometry).
        let p = PlatformGeometry {
            radius: 2.0,
            track: 2.0,
            kind: crate::PlatformKind::Differential,
            velocity_map: [[1.0, -0.3, 1.0], [1.0, 0.3, -1.0], [0.0; 3]],
            tracked_point: [0.3, 0.0, 0.0],
        };
        let u = Unicycle::new(&p).unwrap();
        let [v, w] = u.vw([0.7, 0.2]);
        assert!((v - 0.9).abs() < 1e-15 && (w - 0.5).abs() < 1e-15);
        let eta = u.eta(0.9f64, 0.5f64);
        assert!((eta[0] - 0.7).abs() < 1e-15 && (eta[1] - 0.2).abs() < 1e-15);
        assert_eq!(u.heading_offset, 0.0);
    }
}
