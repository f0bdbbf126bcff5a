//! The model trait that generated code implements.
//!
//! Quantities are passed as row-major slices so that the trait works the same for a model
//! emitted by `robot_model!` (statically sized underneath) and for one evaluated at run time
//! from a description. Slices must be at least as long as the model's dimensions ([`Dims`]);
//! the emitted implementations panic on shorter slices (a programming error, not an input
//! value).

use nalgebra::{SMatrix, SVector};

/// Which parameter vector a regressor is expressed in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ParamSet {
    /// The standard parameters: the inertial ones (10 per body), then the friction and actuator
    /// ones of the model's terms ([`RobotModel::actuator_params`]).
    #[default]
    Standard,
    /// The base (minimal) parameters.
    Base,
}

/// Where the platform and the manipulator sit in q, z and u: q = (pose, wheel angles, arm
/// joints), z = (eta, qdot_r) = (wheel rates, arm rates), u = (wheel torques, arm efforts). The
/// (2,0) platform has a planar pose (x, y, theta) and m = 2 drive wheels, the (3,0) platform the
/// planar pose and m = 3 wheels with rollers, and a fixed base neither (q, z and u are the arm
/// joints).
///
/// An over-actuated (3,0) platform (four mecanum wheels) has more wheel angles in q, and wheel
/// torques in u, than wheel rates in eta: eta holds the first m = 3 wheels' rates and the others
/// follow from them (`wheel_angles` > `wheels`), so B* is (m+p) x (wheel_angles+p).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Layout {
    /// Entries of the platform pose at the start of q (3 for a planar pose).
    pub pose: usize,
    /// m: the wheel rates at the start of z (eta).
    pub wheels: usize,
    /// The wheel angles in q after the pose, and the wheel torques at the start of u: m, or
    /// more on an over-actuated platform.
    pub wheel_angles: usize,
    /// p: the manipulator joints, at the end of q and of z.
    pub arm: usize,
}

impl Layout {
    /// The (2,0) differential-drive platform with `p` manipulator joints.
    pub const fn differential(p: usize) -> Layout {
        Layout {
            pose: 3,
            wheels: 2,
            wheel_angles: 2,
            arm: p,
        }
    }

    /// The layout of a platform kind with `p` manipulator joints (as many wheel angles as wheel
    /// rates).
    pub const fn of(kind: PlatformKind, p: usize) -> Layout {
        Layout {
            pose: kind.pose_len(),
            wheels: kind.wheels(),
            wheel_angles: kind.wheels(),
            arm: p,
        }
    }

    /// The layout of a platform kind with `wheel_angles` driven wheels (at least the kind's m;
    /// more on an over-actuated platform) and `p` manipulator joints.
    pub const fn driven(kind: PlatformKind, wheel_angles: usize, p: usize) -> Layout {
        Layout {
            pose: kind.pose_len(),
            wheels: kind.wheels(),
            wheel_angles,
            arm: p,
        }
    }

    /// N, the length of q.
    pub const fn n(&self) -> usize {
        self.pose + self.wheel_angles + self.arm
    }

    /// The length of u: one entry per actuated joint (the wheels, then the manipulator joints).
    pub const fn nu(&self) -> usize {
        self.wheel_angles + self.arm
    }

    /// m + p, the length of z.
    pub const fn nz(&self) -> usize {
        self.wheels + self.arm
    }

    /// The platform pose's entries of q.
    pub const fn pose_q(&self) -> core::ops::Range<usize> {
        0..self.pose
    }

    /// The manipulator joints' entries of q.
    pub const fn arm_q(&self) -> core::ops::Range<usize> {
        self.pose + self.wheel_angles..self.n()
    }

    /// The wheels' entries of z (eta).
    pub const fn wheels_z(&self) -> core::ops::Range<usize> {
        0..self.wheels
    }

    /// The manipulator joints' entries of z (qdot_r).
    pub const fn arm_z(&self) -> core::ops::Range<usize> {
        self.wheels..self.nz()
    }

    /// The wheels' entries of u (every driven wheel).
    pub const fn wheels_u(&self) -> core::ops::Range<usize> {
        0..self.wheel_angles
    }

    /// The manipulator joints' entries of u.
    pub const fn arm_u(&self) -> core::ops::Range<usize> {
        self.wheel_angles..self.nu()
    }

    /// The entry of q that entry `i` of z is the rate of (a wheel or a manipulator joint).
    pub const fn q_of_z(&self, i: usize) -> usize {
        if i < self.wheels {
            self.pose + i
        } else {
            self.pose + self.wheel_angles + (i - self.wheels)
        }
    }

    /// The entry of u that drives the joint of entry `i` of z.
    pub const fn u_of_z(&self, i: usize) -> usize {
        self.q_of_z(i) - self.pose
    }

    /// The entry of z that holds the rate of actuator `j` of u, `None` for a wheel whose rate
    /// follows from eta (on an over-actuated platform).
    pub const fn z_of_u(&self, j: usize) -> Option<usize> {
        if j < self.wheels {
            Some(j)
        } else if j < self.wheel_angles {
            None
        } else {
            Some(j - self.wheel_angles + self.wheels)
        }
    }

    /// One value per entry of z: `wheels` for the wheels, `arm` for the manipulator joints
    /// (per-entry gains such as K(0)).
    pub fn per_z(&self, wheels: f64, arm: f64) -> impl Iterator<Item = f64> {
        core::iter::repeat_n(wheels, self.wheels).chain(core::iter::repeat_n(arm, self.arm))
    }

    /// The manipulator joints of q.
    pub fn arm<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[self.arm_q()]
    }

    /// The wheel rates eta of z.
    pub fn wheels<'a>(&self, z: &'a [f64]) -> &'a [f64] {
        &z[self.wheels_z()]
    }

    /// The manipulator rates qdot_r of z.
    pub fn arm_rates<'a>(&self, z: &'a [f64]) -> &'a [f64] {
        &z[self.arm_z()]
    }
}

/// The model's dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// Number of generalized coordinates N.
    pub n: usize,
    /// Size of z = (eta, qdot_r): m + p (m wheels: 2 on a (2,0) platform, 3 on a (3,0) one, 0
    /// for a fixed base).
    pub nz: usize,
    /// Size of u: one entry per actuated joint; nz, or more on an over-actuated platform.
    pub nu: usize,
    /// Number of standard parameters.
    pub p: usize,
    /// Number of base parameters.
    pub p_base: usize,
    /// Where the platform and the manipulator sit in q, z and u.
    pub layout: Layout,
}

impl Dims {
    /// Number of parameters of a parameter set.
    pub fn params(&self, set: ParamSet) -> usize {
        match set {
            ParamSet::Standard => self.p,
            ParamSet::Base => self.p_base,
        }
    }
}

/// The largest number of wheels in eta of any platform kind.
pub const MAX_WHEELS: usize = 3;

/// How the platform moves: the drive kind (docs/design.md, "Platform kinds").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlatformKind {
    /// (2,0): two coaxial drive wheels; the platform cannot move sideways.
    Differential,
    /// (3,0): three omni or Swedish wheels, or four (a mecanum base, over-actuated); G has full
    /// rank 3 on the platform.
    Omnidirectional,
    /// A fixed base: an arm alone, or a mobile manipulator with its base parked.
    Fixed,
}

impl PlatformKind {
    /// Entries of the platform pose at the start of q: 3 (x, y, theta), or 0 for a fixed base.
    pub const fn pose_len(self) -> usize {
        match self {
            PlatformKind::Fixed => 0,
            _ => 3,
        }
    }

    /// m, the wheels in eta: 2, 3 or 0.
    pub const fn wheels(self) -> usize {
        match self {
            PlatformKind::Differential => 2,
            PlatformKind::Omnidirectional => 3,
            PlatformKind::Fixed => 0,
        }
    }

    /// The kind's name as descriptions spell it.
    pub const fn name(self) -> &'static str {
        match self {
            PlatformKind::Differential => "differential",
            PlatformKind::Omnidirectional => "omnidirectional",
            PlatformKind::Fixed => "fixed",
        }
    }
}

/// The platform's geometry: what the kinematic layer needs of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlatformGeometry {
    /// The drive kind.
    pub kind: PlatformKind,
    /// Wheel radius r (0 for a fixed base).
    pub radius: f64,
    /// The largest distance between two wheel centres (2 b on a (2,0) platform; 0 for a fixed
    /// base).
    pub track: f64,
    /// Root-frame (v_x, v_y, omega) per unit rate of each wheel: entry i is the column of
    /// eta_i; entries past the kind's wheels are zero.
    pub velocity_map: [[f64; 3]; MAX_WHEELS],
    /// The point the kinematic law tracks, in the root frame: the axle midpoint of a (2,0)
    /// platform (the unicycle point), the centroid of the wheel centres of a (3,0) one.
    pub tracked_point: [f64; 3],
}

/// One friction or actuator term of an actuated joint (the parameter's meaning).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ActuatorTerm {
    /// Viscous friction f_v: `f_v v` (N m s/rad or N s/m).
    Viscous,
    /// Coulomb friction f_c: `f_c sign(v)`, or `f_c tanh(v / v_s)` (N m or N).
    Coulomb,
    /// A constant offset f_o (N m or N).
    Offset,
    /// Reflected rotor inertia I_a: `I_a qdd` on the joint (kg m^2 or kg).
    Armature,
}

impl ActuatorTerm {
    /// Whether a physical value is non-negative (every term but the offset).
    pub fn non_negative(self) -> bool {
        self != ActuatorTerm::Offset
    }
}

/// One friction or actuator parameter: the actuated joint (its entry of z) and the term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ActuatorParam {
    /// Index of the actuated joint in u (its entry of z, unless the platform is
    /// over-actuated).
    pub u: usize,
    /// The term.
    pub term: ActuatorTerm,
}

/// Every model term of one adaptive control step, as the emitted `step_terms` functions compute
/// them in one evaluation that shares trigonometry and subexpressions across the quantities:
/// Gbar(q), Q*(q, a), C*(q, z, a), D*(q, a), F*(q, z, a), B*(q) and the regressor
/// Y_k(zd_dot, zd, e_z, z, q) (`PY` columns: the standard or the base parameters). `NU` is the
/// length of u (NZ unless the platform is over-actuated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTerms<const N: usize, const NZ: usize, const NU: usize, const PY: usize> {
    /// Gbar(q), N x (m+p): qdot = Gbar(q) z.
    pub gbar: SMatrix<f64, N, NZ>,
    /// Q*(q, a): the reduced inertia matrix.
    pub q_star: SMatrix<f64, NZ, NZ>,
    /// C*(q, z, a): the reduced Coriolis matrix.
    pub c_star: SMatrix<f64, NZ, NZ>,
    /// D*(q, a): the reduced gravity vector.
    pub d_star: SVector<f64, NZ>,
    /// F*(q, z, a): the reduced friction and offset forces (zero without friction terms).
    pub f_star: SVector<f64, NZ>,
    /// B*(q): the reduced input matrix, NZ x NU.
    pub b_star: SMatrix<f64, NZ, NU>,
    /// Y_k(zd_dot, zd, e_z, z, q): Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z.
    pub y_k: SMatrix<f64, NZ, PY>,
}

impl<const N: usize, const NZ: usize, const NU: usize, const PY: usize> Default
    for StepTerms<N, NZ, NU, PY>
{
    fn default() -> Self {
        Self {
            gbar: SMatrix::zeros(),
            q_star: SMatrix::zeros(),
            c_star: SMatrix::zeros(),
            d_star: SVector::zeros(),
            f_star: SVector::zeros(),
            b_star: SMatrix::zeros(),
            y_k: SMatrix::zeros(),
        }
    }
}

/// The product forms of one adaptive control step, as the emitted `control_terms` functions
/// compute them without forming a matrix of NZ x P: `y_a = Y_k a_hat`
/// (`= Q* zd_dot + C* zd + D* - C_k e_z`), `y_t_e = Y_k^T e_z` (the adaptation law (13) is
/// `d a_hat/dt = -Gamma^-1 y_t_e`) and B*. `P` is the number of parameters of the set, `NU` the
/// length of u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlTerms<const NZ: usize, const NU: usize, const P: usize> {
    /// Y_k(zd_dot, zd, e_z, z, q) a_hat.
    pub y_a: SVector<f64, NZ>,
    /// Y_k(zd_dot, zd, e_z, z, q)^T e_z.
    pub y_t_e: SVector<f64, P>,
    /// B*(q), NZ x NU.
    pub b_star: SMatrix<f64, NZ, NU>,
}

impl<const NZ: usize, const NU: usize, const P: usize> Default for ControlTerms<NZ, NU, P> {
    fn default() -> Self {
        Self {
            y_a: SVector::zeros(),
            y_t_e: SVector::zeros(),
            b_star: SMatrix::zeros(),
        }
    }
}

impl<const NZ: usize, const NU: usize, const P: usize> ControlTerms<NZ, NU, P> {
    /// Copies the terms into slices (B* row-major), as [`RobotModel::control_terms`] returns
    /// them.
    pub fn write_into(&self, y_a: &mut [f64], y_t_e: &mut [f64], b_star: &mut [f64]) {
        y_a[..NZ].copy_from_slice(self.y_a.as_slice());
        y_t_e[..P].copy_from_slice(self.y_t_e.as_slice());
        for r in 0..NZ {
            for c in 0..NU {
                b_star[r * NU + c] = self.b_star[(r, c)];
            }
        }
    }
}

/// A mobile manipulator's reduced dynamics, model (6)-(7) of the paper:
/// `Q*(q) zdot + C*(q, z) z + D*(q) + F*(q, z) = B*(q) u`, `qdot = Gbar(q) z`, where F* holds
/// the friction and offset forces of the actuated joints when the model has those terms (and is
/// zero otherwise). u has one entry per actuated joint ([`Dims::nu`]): as many as z, or more on
/// an over-actuated platform, where B* has more columns than rows.
///
/// All matrices are row-major. `a` is a standard parameter vector: 10 inertial parameters per
/// body, then the friction and actuator parameters ([`RobotModel::actuator_params`]).
pub trait RobotModel {
    /// The robot's name.
    fn name(&self) -> &str;
    /// Dimensions.
    fn dims(&self) -> Dims;
    /// Names of q: `x`, `y`, `theta`, then joint names.
    fn q_names(&self) -> &[&str];
    /// Names of z: the drive-wheel and manipulator joint names.
    fn z_names(&self) -> &[&str];
    /// Names of u: the actuated joints (every drive wheel, then the manipulator joints); the
    /// same as [`RobotModel::z_names`] (the default) unless the platform is over-actuated, where
    /// an implementation must list every wheel.
    fn u_names(&self) -> &[&str] {
        self.z_names()
    }
    /// Units of q: `m` for x, y and prismatic joints, `rad` for theta and revolute joints (z is
    /// in the same units per second).
    fn q_units(&self) -> &[&str];
    /// Names of a parameter set.
    fn param_names(&self, set: ParamSet) -> &[&str];
    /// The description's values of a parameter set.
    fn param_values(&self, set: ParamSet) -> &[f64];
    /// The standard-to-base map K (p_base x p, row-major): a_base = K a.
    fn base_map(&self) -> &[f64];
    /// The platform geometry.
    fn platform(&self) -> PlatformGeometry;
    /// Gbar(q), N x (m+p): qdot = Gbar(q) z.
    fn gbar(&self, q: &[f64], out: &mut [f64]);
    /// Q*(q, a), (m+p) x (m+p).
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]);
    /// C*(q, z, a), (m+p) x (m+p).
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]);
    /// D*(q, a), m+p.
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]);
    /// F*(q, z, a), m+p: the reduced friction and offset forces.
    fn f_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]);
    /// B*(q), (m+p) x NU.
    fn b_star(&self, q: &[f64], out: &mut [f64]);
    /// C_k(q, z, a), (m+p) x (m+p): dQ*/dt = (C* + C_k) + (C* + C_k)^T.
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]);
    /// Y_k(zd_dot, zd, e_z, z, q), (m+p) x P in the given parameter set:
    /// `Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z`. It must agree with
    /// [`RobotModel::control_terms`] (`Y_k a` its `y_a`, `Y_k^T e_z` its `y_t_e`, to
    /// round-off): the adaptive law's normalized sampled step takes its command from Y_k.
    #[allow(clippy::too_many_arguments)]
    fn y_k(
        &self,
        set: ParamSet,
        zd_dot: &[f64],
        zd: &[f64],
        e_z: &[f64],
        z: &[f64],
        q: &[f64],
        out: &mut [f64],
    );
    /// The product forms of one control step in a parameter set: `y_a = Y_k a` (NZ),
    /// `y_t_e = Y_k^T e_z` (the set's parameter count) and B* (NZ x NU, row-major); `a` is in
    /// the same set.
    #[allow(clippy::too_many_arguments)]
    fn control_terms(
        &self,
        set: ParamSet,
        q: &[f64],
        z: &[f64],
        zd: &[f64],
        zd_dot: &[f64],
        e_z: &[f64],
        a: &[f64],
        y_a: &mut [f64],
        y_t_e: &mut [f64],
        b_star: &mut [f64],
    );
    /// The reduced forward dynamics `zdot = Q*^-1 (B* u - C* z - D* - F*)` for standard parameters
    /// `a` and torques `u` (NU).
    fn plant_terms(&self, q: &[f64], z: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]);
    /// The largest |u_j| per entry of u (N m or N), from the description's effort limits;
    /// infinite where it gives none. Empty: no limits known.
    fn effort_limits(&self) -> &[f64] {
        &[]
    }
    /// The largest |z_i| per entry of z, from the description's velocity limits; infinite where
    /// it gives none. Empty: no limits known.
    fn velocity_limits(&self) -> &[f64] {
        &[]
    }
    /// `[lower, upper]` per entry of q, from the description's joint limits; infinite for the
    /// platform pose, the wheels and unlimited joints. Empty: no limits known.
    fn position_limits(&self) -> &[[f64; 2]] {
        &[]
    }
    /// The friction and actuator parameters, the last entries of the standard parameters, in
    /// order. Empty: the model has none (the default).
    fn actuator_params(&self) -> &[ActuatorParam] {
        &[]
    }
}

/// The first `K` entries of a slice as an array reference.
///
/// # Panics
/// If the slice is shorter than `K`.
#[inline(always)]
pub fn fixed<const K: usize>(s: &[f64]) -> &[f64; K] {
    match s.get(..K).and_then(|h| <&[f64; K]>::try_from(h).ok()) {
        Some(a) => a,
        None => panic!("slice shorter than the model dimension"),
    }
}
