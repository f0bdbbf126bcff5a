//! Mass properties in one frame (mass, mass centre, inertia about the mass centre), as MJCF's
//! `inertial` writes them, and the sums and differences the export takes of them.

use super::{num, vec3};
use crate::mechanism::Frame;
use crate::params::origin_inertia;
use nalgebra::{Matrix3, Vector3};

/// Mass properties: mass, mass centre, inertia about the mass centre (all in one frame).
#[derive(Clone, Copy, Debug)]
pub(super) struct Mass {
    pub(super) m: f64,
    pub(super) c: Vector3<f64>,
    pub(super) ic: Matrix3<f64>,
}

impl Mass {
    /// From the standard parameters (inertia about the frame origin).
    pub(super) fn of(p: &[f64]) -> Mass {
        let m = p[0];
        let c = if m > 0.0 {
            Vector3::new(p[1], p[2], p[3]) / m
        } else {
            Vector3::zeros()
        };
        let ic = origin_inertia(p) - steiner(m, &c);
        Mass { m, c, ic }
    }

    /// Inertia about the frame origin.
    pub(super) fn origin(&self) -> Matrix3<f64> {
        self.ic + steiner(self.m, &self.c)
    }

    /// No mass.
    pub(super) fn zero() -> Mass {
        Mass {
            m: 0.0,
            c: Vector3::zeros(),
            ic: Matrix3::zeros(),
        }
    }

    /// A link's inertial, the link's frame at `f` in the frame of the result.
    pub(super) fn link(inertial: &crate::description::Inertial, f: &Frame) -> Mass {
        let com = f.then(&Frame::from_pose(&inertial.origin));
        let i = crate::mechanism::validate_tensor(&inertial.inertia);
        Mass {
            m: inertial.mass,
            c: com.pos,
            ic: com.rot * i * com.rot.transpose(),
        }
    }

    /// The two bodies as one (both in the same frame).
    pub(super) fn plus(&self, o: &Mass) -> Mass {
        let m = self.m + o.m;
        if m <= 0.0 {
            return Mass::zero();
        }
        let c = (self.c * self.m + o.c * o.m) / m;
        let io = self.origin() + o.origin();
        Mass {
            m,
            c,
            ic: io - steiner(m, &c),
        }
    }

    /// `self` without `o` (a part of it, in the same frame).
    pub(super) fn less(&self, o: &Mass) -> Mass {
        if o.m == 0.0 {
            return *self;
        }
        let m = self.m - o.m;
        let c = (self.c * self.m - o.c * o.m) / m;
        let io = self.origin() - o.origin();
        Mass {
            m,
            c,
            ic: io - steiner(m, &c),
        }
    }

    /// `self` less a solid sphere of mass `m` and radius `r` centred at `c`.
    pub(super) fn less_sphere(&self, m: f64, r: f64, c: &Vector3<f64>) -> Mass {
        let mt = self.m - m;
        let io = self.origin() - Matrix3::identity() * (0.4 * m * r * r) - steiner(m, c);
        let ct = (self.c * self.m - c * m) / mt;
        Mass {
            m: mt,
            c: ct,
            ic: io - steiner(mt, &ct),
        }
    }

    pub(super) fn inertial(&self) -> String {
        let i = &self.ic;
        format!(
            "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            vec3(&self.c),
            num(self.m),
            num(i[(0, 0)]),
            num(i[(1, 1)]),
            num(i[(2, 2)]),
            num(i[(0, 1)]),
            num(i[(0, 2)]),
            num(i[(1, 2)])
        )
    }
}

/// The parallel-axis term m (|c|^2 I - c c^T).
pub(super) fn steiner(m: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.dot(c) - c * c.transpose()) * m
}
