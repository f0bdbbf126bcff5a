//! The wheels' geometry in MuJoCo: a drive wheel's tyre, and a wheel with rollers (its hub
//! and its passive rollers).

use super::{
    esc, num, vec3, Mass, Writer, CONTACT_HALF_WIDTH, ROLLERS, ROLLER_MASS_SHARE, ROLLER_RADIUS,
};
use crate::mechanism::axis_angle;
use nalgebra::{Matrix3, Vector3};

impl Writer<'_> {
    /// Wheel `k`'s centre and axis in its body frame, and its frame in the root frame.
    pub(super) fn wheel_in_body(&self, k: usize) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>) {
        let plat = &self.mech.platform;
        let b = self
            .mech
            .bodies
            .iter()
            .find(|b| b.joint.as_ref().is_some_and(|j| j.name == plat.wheels[k]))
            .expect("every wheel carries a body");
        let j = b.joint.as_ref().expect("a wheel body has its joint");
        // Wheels hang on the platform body, whose frame is the root frame.
        let rot = j.origin.rot;
        let centre = rot.transpose() * (plat.centres[k] - j.origin.pos);
        (centre, j.axis, rot)
    }

    /// A drive wheel's tyre: a cylinder of the wheel's radius and width to see, and a narrow
    /// one of the same radius at the wheel's centre to touch the ground with
    /// ([`CONTACT_HALF_WIDTH`]), so that the contact is under the centre where the model puts
    /// it.
    pub(super) fn wheel_cylinder(&mut self, depth: usize, k: usize) {
        let (centre, axis, _) = self.wheel_in_body(k);
        let r = self.mech.platform.radius;
        let half = self.wheel_half_width(k);
        let name = esc(&format!("{}_tyre", self.mech.platform.wheels[k]));
        self.line(
            depth,
            &format!(
                "<geom name=\"{name}_visual\" type=\"cylinder\" size=\"{} {}\" pos=\"{}\" zaxis=\"{}\" mass=\"0\"/>",
                num(r),
                num(half),
                vec3(&centre),
                vec3(&axis)
            ),
        );
        self.line(
            depth,
            &format!(
                "<geom name=\"{name}\" class=\"contact\" type=\"cylinder\" size=\"{} {}\" pos=\"{}\" zaxis=\"{}\" mass=\"0\"/>",
                num(r),
                num(CONTACT_HALF_WIDTH * r),
                vec3(&centre),
                vec3(&axis)
            ),
        );
    }

    /// Half the width of wheel `k`: its collision cylinder's, else a fifth of the radius.
    fn wheel_half_width(&self, k: usize) -> f64 {
        let joint = &self.mech.platform.wheels[k];
        self.desc
            .joints
            .iter()
            .find(|j| &j.name == joint)
            .and_then(|j| self.desc.links.iter().find(|l| l.name == j.child))
            .and_then(|l| l.cylinders.first())
            .map(|c| c.length / 2.0)
            .filter(|h| *h > 0.0)
            .unwrap_or(self.mech.platform.radius / 5.0)
    }

    /// A wheel with rollers: the hub's mass properties less the rollers', then the rollers.
    pub(super) fn rollers(&mut self, depth: usize, k: usize, wheel: &Mass) {
        let plat = &self.mech.platform;
        let (centre, axis, rot) = self.wheel_in_body(k);
        let (r, gamma) = (plat.radius, plat.roller_angles[k]);
        let rs = ROLLER_RADIUS * r;
        let mr = ROLLER_MASS_SHARE * wheel.m / ROLLERS as f64;
        // The bottom roller's place and axis in the body frame: down, and d = cos g n + sin g a
        // with n = a x e_z (both from the root frame).
        let down = rot.transpose() * -Vector3::z();
        let n = rot.transpose() * (rot * axis).cross(&Vector3::z()).normalize();
        let d = n * gamma.cos() + axis * gamma.sin();
        let places: Vec<(Vector3<f64>, Vector3<f64>)> = (0..ROLLERS)
            .map(|i| {
                let turn = axis_angle(
                    &axis,
                    2.0 * std::f64::consts::PI * i as f64 / ROLLERS as f64,
                );
                (centre + turn * down * (r - rs), turn * d)
            })
            .collect();
        let hub = places
            .iter()
            .fold(*wheel, |m, (c, _)| m.less_sphere(mr, rs, c));
        // The rollers take 1 % of the mass, so the hub stays a body MuJoCo takes (positive
        // definite, within the triangle inequality) unless the wheel was at its limit.
        let p = hub.ic.symmetric_eigenvalues();
        let tri = p[0] + p[1] >= p[2] && p[1] + p[2] >= p[0] && p[0] + p[2] >= p[1];
        if !(hub.m > 0.0 && p.min() > 0.0 && tri) {
            self.warnings.push(format!(
                "wheel '{}': its hub without the rollers has principal inertias {:.3e}, {:.3e}, {:.3e}, which MuJoCo may refuse",
                plat.wheels[k], p[0], p[1], p[2]
            ));
        }
        self.mass_and_visual(depth, &hub);
        let wname = plat.wheels[k].clone();
        for (i, (c, d)) in places.iter().enumerate() {
            let name = esc(&format!("{wname}_roller_{i}"));
            self.line(
                depth,
                &format!("<body name=\"{name}\" pos=\"{}\">", vec3(c)),
            );
            self.line(
                depth + 1,
                &format!(
                    "<joint name=\"{name}\" type=\"hinge\" axis=\"{}\"/>",
                    vec3(d)
                ),
            );
            let inertia = 0.4 * mr * rs * rs;
            self.line(
                depth + 1,
                &format!(
                    "<inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{i} {i} {i}\"/>",
                    num(mr),
                    i = num(inertia)
                ),
            );
            self.line(
                depth + 1,
                &format!(
                    "<geom class=\"contact\" type=\"sphere\" size=\"{}\" mass=\"0\"/>",
                    num(rs)
                ),
            );
            self.line(depth, "</body>");
        }
    }
}
