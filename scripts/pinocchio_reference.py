#!/usr/bin/env python3
"""Independent Pinocchio reference for the mobile-manipulator dynamics generator.

For each robot (rtr_2_0, tiago_no_hand, tiago_dual) this script builds the full and the reduced
(nonholonomic, rolling-without-slip) dynamics with Pinocchio and writes a JSON fixture to
tests/fixtures/pinocchio/<robot>.json (or --out DIR).  See scripts/README.md.

Conventions (the project's):
  * world z up, gravity 9.81 along -z;
  * q = (x, y, theta, drive wheel angles [right, left], manipulator joints [URDF document order]);
    (x, y, theta) is the planar pose of the URDF root link frame: translation (x, y, 0), Rz(theta),
    realised as the Pinocchio root joint JointModelComposite(PX, PY, RZ);
  * passive casters (continuous joints that are not drive wheels, whose parent is the root body
    or another caster) are locked at 0, as are the joints locked by the robot's overrides;
  * qdot = G(q) eta (wheel rows of G = identity), z = (eta, qdot_r), qdot = Gbar z;
  * Q* = Gbar^T M Gbar, C* = Gbar^T (C Gbar + M dGbar/dt), D* = Gbar^T g, B* = Gbar^T B,
    C_k = (dQ*/dt - C* - C*^T)/2, Y_k a = Q* zd_dot + C* zd + D* (- C_k e_z, C_k ~ 0).

Pinocchio's computeCoriolisMatrix is not used (it is wrong with a composite root joint).
The Christoffel C is computed exactly via the polarization identity of RNEA's velocity terms, and
cross-checked against Christoffel symbols of Richardson-extrapolated central differences of M.
"""

import argparse
import fnmatch
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
GRAVITY = 9.81
SEED = 20261213
N_RANDOM_STATES = 8

ROBOTS = [
    # name, urdf (relative to repo), optional overrides json (relative to repo), expected wheels
    ("rtr_2_0", "robots/rtr_2_0.urdf", None, ["wheel_right_joint", "wheel_left_joint"]),
    ("tiago_no_hand", "robots/tiago_no_hand.urdf", None, ["wheel_right_joint", "wheel_left_joint"]),
    ("tiago_dual", "robots/tiago_dual.urdf", "robots/tiago_dual.json",
     ["wheel_right_joint", "wheel_left_joint"]),
    # TIAGo with friction and actuator terms: damping and friction from the URDF's <dynamics>
    # (as Pinocchio parses them), offsets and armatures from the JSON's "actuators" block.
    ("tiago_friction", "robots/tiago_no_hand.urdf", "robots/tiago_friction.json",
     ["wheel_right_joint", "wheel_left_joint"]),
    # (3,0) platforms: three wheels with rollers, the roller angles from the JSON's
    # "platform.roller_angles" (omni wheels, then Swedish wheels at three different angles).
    ("omni_3_0", "robots/omni_3_0.urdf", "robots/omni_3_0.json",
     ["wheel_a_joint", "wheel_b_joint", "wheel_c_joint"]),
    ("omni_3_0_swedish", "robots/omni_3_0.urdf", "robots/omni_3_0_swedish.json",
     ["wheel_a_joint", "wheel_b_joint", "wheel_c_joint"]),
    # A fixed base: rtr_2_0 parked, its wheels and caster locked ("platform.kind": "fixed").
    # The root joint stays in the Pinocchio model with zero velocity; q and z are the arm's.
    ("rtr_parked", "robots/rtr_2_0.urdf", "robots/rtr_parked.json", []),
    # An over-actuated (3,0) platform: four mecanum wheels (rollers at +-pi/4). z holds the first
    # three wheels' rates; the fourth wheel's rate follows from them, and u has one torque per
    # wheel, so B* = Gbar^T B has one more column than rows on the platform.
    ("mecanum_4_0", "robots/mecanum_4_0.urdf", "robots/mecanum_4_0.json",
     ["wheel_fl_joint", "wheel_fr_joint", "wheel_rl_joint", "wheel_rr_joint"]),
    # The same with every friction and actuator term on every actuated joint, the fourth wheel
    # included (its rate is its row of G times eta).
    ("mecanum_friction", "robots/mecanum_4_0.urdf", "robots/mecanum_friction.json",
     ["wheel_fl_joint", "wheel_fr_joint", "wheel_rl_joint", "wheel_rr_joint"]),
]
# Friction and actuator terms, in the project's parameter order, with their parameter suffixes.
ACTUATOR_TERMS = [("viscous", "fv"), ("coulomb", "fc"), ("offset", "fo"), ("armature", "Ia")]

# Tolerances of the asserted self-checks (relative: max|a-b| / max(1, max|b|)).
TOL_ROUNDOFF = 1e-11       # identities that hold to round-off
TOL_FD = 1e-10             # Richardson-extrapolated finite differences
EZ_CROSS = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # [e_z]_x


def rel_err(a, b):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))) if a.size else 0.0


def richardson(f, h0, levels=4):
    """Derivative f'(0) of a (vector/matrix-valued) function: central differences with steps
    h0, h0/2, ..., Richardson-extrapolated (error O(h0^(2 levels)))."""
    table = []
    for i in range(levels):
        h = h0 / 2.0 ** i
        row = [(f(h) - f(-h)) / (2.0 * h)]
        for j in range(1, i + 1):
            row.append(row[j - 1] + (row[j - 1] - table[i - 1][j - 1]) / (4.0 ** j - 1.0))
        table.append(row)
    return table[-1][-1]


# --------------------------------------------------------------------------------------------
# URDF (XML) facts that Pinocchio does not keep: document order, child links, limits, collisions
# --------------------------------------------------------------------------------------------
class UrdfInfo:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.joints = {}        # name -> dict(type, parent, child, lower, upper)
        self.joint_order = []   # document order
        for j in root.findall("joint"):
            name = j.get("name")
            lim = j.find("limit")
            self.joints[name] = dict(
                type=j.get("type"),
                parent=j.find("parent").get("link"),
                child=j.find("child").get("link"),
                lower=float(lim.get("lower", "nan")) if lim is not None else float("nan"),
                upper=float(lim.get("upper", "nan")) if lim is not None else float("nan"),
            )
            self.joint_order.append(name)
        self.links = {}
        for l in root.findall("link"):
            self.links[l.get("name")] = l
        children = {j["child"] for j in self.joints.values()}
        roots = [l for l in self.links if l not in children]
        assert len(roots) == 1, roots
        self.root_link = roots[0]

    def collision_cylinder_radius(self, link):
        radii = []
        for col in self.links[link].findall("collision"):
            cyl = col.find("geometry/cylinder")
            if cyl is not None:
                radii.append(float(cyl.get("radius")))
        if len(radii) != 1:
            raise ValueError("link %s: expected exactly one collision cylinder, found %d"
                             % (link, len(radii)))
        return radii[0]


def is_continuous(jmodel):
    return jmodel.nq == 2 and jmodel.nv == 1


def root_joint_model():
    jc = pin.JointModelComposite()
    jc.addJoint(pin.JointModelPX())
    jc.addJoint(pin.JointModelPY())
    jc.addJoint(pin.JointModelRZ())
    return jc


def reference_config(model, zero_joints):
    """Neutral configuration with the given joints (ids) at angle / displacement 0."""
    q = pin.neutral(model)
    for jid in zero_joints:
        jm = model.joints[jid]
        if is_continuous(jm):
            q[jm.idx_q:jm.idx_q + 2] = [1.0, 0.0]
        else:
            assert jm.nq == 1, model.names[jid]
            q[jm.idx_q] = 0.0
    return q


# --------------------------------------------------------------------------------------------
# The robot: reduced Pinocchio model + our coordinate ordering
# --------------------------------------------------------------------------------------------
class Robot:
    def __init__(self, name, urdf_rel, overrides_rel, expected_wheels):
        self.name = name
        self.urdf_rel = urdf_rel
        path = os.path.join(REPO, urdf_rel)
        self.urdf = UrdfInfo(path)
        overrides = {}
        if overrides_rel is not None:
            with open(os.path.join(REPO, overrides_rel)) as f:
                overrides = json.load(f)

        # Model only (no geometry: mesh filenames do not matter).
        full = pin.buildModelFromUrdf(path, root_joint_model(), "root_joint")
        full.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY, 0.0, 0.0, 0.0]))
        assert full.names[1] == "root_joint" and full.joints[1].nq == 3

        # 1. joints locked by the overrides (exact names or fnmatch patterns), all at 0
        lock_patterns = overrides.get("lock", {})
        for pat, val in lock_patterns.items():
            assert val == 0.0, "only locking at 0 is supported (%s=%r)" % (pat, val)
        override_locked = []
        for jid in range(2, full.njoints):
            n = full.names[jid]
            if any(fnmatch.fnmatchcase(n, pat) for pat in lock_patterns):
                override_locked.append(n)
        for pat in lock_patterns:
            assert any(fnmatch.fnmatchcase(n, pat) for n in override_locked), \
                "override lock %s matches no movable joint" % pat
        stage1 = pin.buildReducedModel(
            full, [full.getJointId(n) for n in override_locked],
            reference_config(full, [full.getJointId(n) for n in override_locked]))
        stage1.gravity = full.gravity

        # 2. drive wheels: continuous joints whose parent is the root body, horizontal axes;
        #    (2,0): two, collinear; (3,0): three, each with a roller angle (geometry from
        #    Pinocchio at the root pose = identity)
        platform = overrides.get("platform", {})
        self.kind = platform.get("kind", "differential")
        d1 = stage1.createData()
        q1 = pin.neutral(stage1)
        pin.computeJointJacobians(stage1, d1, q1)
        pin.forwardKinematics(stage1, d1, q1)
        candidates = []
        for jid in range(2, stage1.njoints):
            jm = stage1.joints[jid]
            if is_continuous(jm) and stage1.parents[jid] == 1:
                J = pin.getJointJacobian(stage1, d1, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                axis = J[3:, jm.idx_v].copy()
                if abs(axis[2]) < 1e-9:
                    candidates.append((stage1.names[jid], d1.oMi[jid].translation.copy(), axis))
        if self.kind == "fixed":
            candidates = []
            wheels = []
            self.rollers = []
        elif self.kind == "omnidirectional":
            assert len(candidates) in (3, 4), [c[0] for c in candidates]
            order = platform.get("drive_wheels", [c[0] for c in candidates])
            wheels = [next(c for c in candidates if c[0] == n) for n in order]
            self.rollers = [float(platform["roller_angles"][n]) for n in order]
        else:
            assert self.kind == "differential", self.kind
            assert len(candidates) == 2, [c[0] for c in candidates]
            (n_a, c_a, a_a), (n_b, c_b, a_b) = candidates
            assert np.linalg.norm(np.cross(a_a, a_b)) < 1e-9, "wheel axes not parallel"
            assert np.linalg.norm(np.cross(c_b - c_a, a_a)) < 1e-9, "wheel axes not collinear"
            wheels = sorted(candidates, key=lambda c: c[1][1])  # right = smaller y in root frame
            self.rollers = [0.0, 0.0]
        self.wheels = [w[0] for w in wheels]
        assert self.wheels == expected_wheels, self.wheels
        if "platform" in overrides and "drive_wheels" in overrides["platform"]:
            assert overrides["platform"]["drive_wheels"] == self.wheels
        self.wheel_centres = [w[1] for w in wheels]
        self.wheel_axes = [w[2] for w in wheels]

        # 3. casters: continuous, not a drive wheel, parent = root body or another caster
        casters = []
        for jid in range(2, stage1.njoints):  # parents precede children
            n = stage1.names[jid]
            if is_continuous(stage1.joints[jid]) and n not in self.wheels:
                p = stage1.parents[jid]
                if p == 1 or stage1.names[p] in casters:
                    casters.append(n)
        self.locked = override_locked + casters

        # 4. reduced model (locked joints at 0), built from the full model in one go
        lock_ids = [full.getJointId(n) for n in self.locked]
        self.model = pin.buildReducedModel(full, lock_ids, reference_config(full, lock_ids))
        self.model.gravity = full.gravity
        self.data = self.model.createData()
        model = self.model

        # wheel radius
        wheel_links = [self.urdf.joints[w]["child"] for w in self.wheels]
        if self.kind == "fixed":
            self.r = 0.0
        elif "platform" in overrides and "wheel_radius" in overrides["platform"]:
            self.r = float(overrides["platform"]["wheel_radius"])
        else:
            radii = [self.urdf.collision_cylinder_radius(l) for l in wheel_links]
            assert max(radii) - min(radii) < 1e-12, radii
            self.r = radii[0]

        # coordinates: x, y, theta, wheels, manipulator joints in URDF document order
        movable = [model.names[j] for j in range(2, model.njoints)]
        self.manip = [n for n in self.urdf.joint_order if n in movable and n not in self.wheels]
        assert sorted(self.manip + self.wheels) == sorted(movable)
        # mw wheel angles in q and torques in u; m wheel rates in z (the first three of four
        # mecanum wheels; all of them otherwise)
        self.q_names = ["x", "y", "theta"] + self.wheels + self.manip
        self.mw = len(self.wheels)
        self.m = min(self.mw, 3)
        self.z_names = self.wheels[:self.m] + self.manip
        self.u_names = self.wheels + self.manip
        self.N = len(self.q_names)
        self.p = len(self.manip)
        self.nz = self.m + self.p
        self.nu = self.mw + self.p
        assert model.nv == self.N

        # our coordinate index -> pinocchio velocity index (and q conversion info)
        self.coord = []  # (kind, idx_q) per our coordinate
        perm = []
        rj = model.joints[1]
        for k in range(3):
            perm.append(rj.idx_v + k)
            self.coord.append(("scalar", rj.idx_q + k))
        for n in self.wheels + self.manip:
            jm = model.joints[model.getJointId(n)]
            assert jm.nv == 1
            perm.append(jm.idx_v)
            self.coord.append(("angle" if is_continuous(jm) else "scalar", jm.idx_q))
        self.perm = np.array(perm)           # ours[i] = pin[perm[i]]
        assert sorted(perm) == list(range(self.N))

        # manipulator sampling ranges (URDF limits shrunk by 5% at each end)
        self.ranges = []
        for n in self.manip:
            u = self.urdf.joints[n]
            if u["type"] == "continuous":
                lo, hi = -math.pi, math.pi
            else:
                lo, hi = u["lower"], u["upper"]
                assert math.isfinite(lo) and math.isfinite(hi) and hi > lo, n
                jid = model.getJointId(n)
                iq = model.joints[jid].idx_q
                assert abs(model.lowerPositionLimit[iq] - lo) < 1e-12
                assert abs(model.upperPositionLimit[iq] - hi) < 1e-12
            w = hi - lo
            self.ranges.append((lo + 0.05 * w, hi - 0.05 * w))

        # parameters: 10 per body, pinocchio joint order; body name = child link of the joint
        self.param_names = []
        values = []
        for jid in range(1, model.njoints):
            if jid == 1:
                link = self.urdf.root_link
            else:
                link = self.urdf.joints[model.names[jid]]["child"]
            fid = model.getFrameId(link, pin.FrameType.BODY)
            assert fid < len(model.frames), link
            fr = model.frames[fid]
            assert fr.parentJoint == jid, link
            assert np.allclose(fr.placement.homogeneous, np.eye(4), atol=1e-14), link
            for s in ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"):
                self.param_names.append("%s.%s" % (link, s))
            values.extend(model.inertias[jid].toDynamicParameters().tolist())
        self.param_values = np.array(values)
        self.P_inertial = len(values)
        urdf_mass = sum(float(l.find("inertial/mass").get("value"))
                        for l in self.urdf.links.values() if l.find("inertial") is not None)
        assert abs(sum(values[0::10]) - urdf_mass) < 1e-9 * urdf_mass, "total mass mismatch"
        self.total_mass = urdf_mass
        self.setup_actuators(overrides.get("actuators"))
        self.P = len(self.param_names)
        assert len(set(self.param_names)) == self.P

        # body-frame platform kinematics K (constant): [u_x, u_y, theta_dot] = K eta, where
        # (u_x, u_y) is the root-origin velocity in the root frame.  Derived from Pinocchio's
        # Jacobians at theta = 0 by the general routine G_numeric; the theta dependence of G
        # is the planar rotation of the (x, y) rows (checked below by finite differences).
        if self.kind == "fixed":
            self.K = np.zeros((3, 0))
            self.F = np.zeros((0, 0))
        else:
            G0 = self.G_numeric(np.zeros(self.N))
            self.K = G0[:3, :].copy()
            # the rates of the wheels after the first m per unit eta (constant)
            self.F = G0[3 + self.m:, :].copy()

    def setup_actuators(self, block):
        """Friction and actuator parameters of the actuated joints (u order, each joint's enabled
        terms in ACTUATOR_TERMS order): viscous and Coulomb values from Pinocchio's
        model.damping / model.friction (its URDF parser's <dynamics>), offsets and armatures
        from the JSON block (which may also replace the first two). The armature goes into
        model.armature, which Pinocchio's CRBA adds to the mass matrix."""
        self.act = []  # (u index, term)
        if block is None:
            return
        terms = [t for t, _ in ACTUATOR_TERMS if t in block.get("terms", [])]
        assert len(terms) == len(block.get("terms", [])), block.get("terms")
        assert block.get("coulomb_velocity", 0.0) == 0.0, "only sign(v) is referenced"
        per_joint = block.get("joints", {})
        model = self.model
        for zi, name in enumerate(self.u_names):
            iv = model.joints[model.getJointId(name)].idx_v
            given = per_joint.get(name, {})
            values = {
                "viscous": given.get("damping", float(model.damping[iv])),
                "coulomb": given.get("friction", float(model.friction[iv])),
                "offset": given.get("offset", 0.0),
                "armature": given.get("armature", 0.0),
            }
            model.armature[iv] = values["armature"] if "armature" in terms else 0.0
            for t, suffix in ACTUATOR_TERMS:
                if t in terms:
                    self.act.append((zi, t))
                    self.param_names.append("%s.%s" % (name, suffix))
                    self.param_values = np.append(self.param_values, values[t])
        self.data = model.createData()

    def actuator_columns(self, zd, zd_dot, Gbar, dGbar):
        """Regressor columns of the actuator parameters (m+p x K): Gbar^T e_i times
        qdot_i (viscous), sign(qdot_i) (Coulomb), 1 (offset), qdd_i (armature) for the joint's
        coordinate i, with qdot = Gbar zd and qdd = Gbar zd_dot + dGbar zd."""
        qdot = Gbar @ zd
        qdd = Gbar @ zd_dot + dGbar @ zd
        cols = np.zeros((self.nz, len(self.act)))
        for k, (zi, t) in enumerate(self.act):
            i = 3 + zi
            shape = {"viscous": qdot[i], "coulomb": float(np.sign(qdot[i])), "offset": 1.0,
                     "armature": qdd[i]}[t]
            cols[:, k] = Gbar[i, :] * shape
        return cols

    def friction_forces(self, z, Gbar):
        """F*(z) = Gbar^T tau_f with tau_f,i = f_v qdot_i + f_c sign(qdot_i) + f_o."""
        k0 = self.P - len(self.act)
        zero = np.zeros(self.nz)
        cols = self.actuator_columns(z, zero, Gbar, np.zeros_like(Gbar))
        keep = np.array([t != "armature" for _, t in self.act], dtype=bool)
        return cols[:, keep] @ self.param_values[k0:][keep] if keep.any() else zero

    # ---------------- configuration conversion ----------------
    def to_pin(self, q):
        qp = pin.neutral(self.model)
        for (kind, iq), val in zip(self.coord, q):
            if kind == "angle":
                qp[iq] = math.cos(val)
                qp[iq + 1] = math.sin(val)
            else:
                qp[iq] = val
        return qp

    def to_pin_v(self, v):
        vp = np.zeros(self.N)
        vp[self.perm] = v
        return vp

    # ---------------- dynamics in our ordering ----------------
    def M(self, q):
        Mp = pin.crba(self.model, self.data, self.to_pin(q))
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        return Mp[np.ix_(self.perm, self.perm)]

    def g(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, self.to_pin(q))[self.perm].copy()

    def rnea(self, q, v, a):
        return pin.rnea(self.model, self.data, self.to_pin(q), self.to_pin_v(v),
                        self.to_pin_v(a))[self.perm].copy()

    def regressor(self, q, v, a):
        Y = pin.computeJointTorqueRegressor(self.model, self.data, self.to_pin(q),
                                            self.to_pin_v(v), self.to_pin_v(a))
        return Y[self.perm, :].copy()

    def c(self, q, v):
        """C(q, v) v = rnea(q, v, 0) - g(q)."""
        return self.rnea(q, v, np.zeros(self.N)) - self.g(q)

    def C_exact(self, q, v):
        """Christoffel C(q, v), column j = [c(q, v + e_j) - c(q, v - e_j)] / 4 (exact)."""
        C = np.zeros((self.N, self.N))
        for j in range(self.N):
            e = np.zeros(self.N)
            e[j] = 1.0
            C[:, j] = (self.c(q, v + e) - self.c(q, v - e)) / 4.0
        return C

    def dM_fd(self, q, h0=0.05, levels=4):
        """dM/dq_k for all k (Richardson-extrapolated central differences)."""
        dM = np.zeros((self.N, self.N, self.N))  # dM[k] = dM/dq_k
        for k in range(self.N):
            e = np.zeros(self.N)
            e[k] = 1.0
            dM[k] = richardson(lambda t: self.M(q + t * e), h0, levels)
        return dM

    def C_christoffel(self, dM, v):
        # Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i); C_ij = sum_k Gamma_ijk v_k
        dMk = np.transpose(dM, (1, 2, 0))      # [i, j, k] = dM_ij / dq_k
        Gam = 0.5 * (dMk + np.transpose(dMk, (0, 2, 1)) - np.transpose(dMk, (2, 1, 0)))
        return np.einsum("ijk,k->ij", Gam, v)

    # ---------------- nonholonomic kinematics ----------------
    def contact_jacobians(self, q):
        """Velocity of each wheel's material point at its contact (centre - r e_z), in world
        axes: one 3 x N block (rows x, y, z) per wheel, columns in our ordering, and each wheel's
        world axis."""
        qp = self.to_pin(q)
        pin.computeJointJacobians(self.model, self.data, qp)
        out = []
        for w in self.wheels:
            jid = self.model.getJointId(w)
            J = pin.getJointJacobian(self.model, self.data, jid,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            # v_contact = v_centre + omega x (-r e_z) = v_centre + r e_z x omega
            A = J[:3, :] + self.r * EZ_CROSS @ J[3:, :]
            axis = J[3:, self.model.joints[jid].idx_v].copy()
            out.append((A[:, self.perm], axis))
        return out

    def no_slip_directions(self, axis, gamma):
        """The world directions along which a wheel's contact point must not slide: both
        horizontal ones for a plain wheel ((2,0)); for a wheel with rollers, only the axis of the
        roller in contact, d = cos(gamma) n + sin(gamma) a with n = a x e_z."""
        if self.kind == "differential":
            return [np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])]
        n = np.cross(axis, np.array([0.0, 0.0, 1.0]))
        n /= np.linalg.norm(n)
        return [math.cos(gamma) * n + math.sin(gamma) * axis]

    def constraint_rows(self, q):
        """The no-slip rows A(q) (A qdot = 0), columns in our ordering."""
        rows = []
        for (A, axis), gamma in zip(self.contact_jacobians(q), self.rollers):
            assert np.max(np.abs(A[2, :])) < 1e-12, "vertical contact velocity not zero"
            rows.extend(d @ A for d in self.no_slip_directions(axis, gamma))
        return np.array(rows)

    def G_numeric(self, q):
        """The null space of A(q) over (pose, wheel angles), parametrized by the first m wheel
        rates: (3 + mw) x m, the pose and follower-wheel rows solved from A."""
        A = self.constraint_rows(q)
        m, mw = self.m, self.mw
        rank = 3 + mw - m  # the platform's coordinates less its degrees of freedom
        sv = np.linalg.svd(A, compute_uv=False)
        assert sv[rank - 1] > 1e-6 * sv[0] and np.all(sv[rank:] < 1e-12 * sv[0]), \
            ("rank of A is not %d" % rank, sv)
        assert np.max(np.abs(A[:, 3 + mw:])) < 1e-12, "manipulator joints enter the constraint"
        free = list(range(3)) + list(range(3 + m, 3 + mw))
        Au, Aw = A[:, free], A[:, 3:3 + m]
        X = -np.linalg.lstsq(Au, Aw, rcond=None)[0]
        assert rel_err(Au @ X, -Aw) < TOL_ROUNDOFF, "the first m wheel rates do not determine the rest"
        return np.vstack([X[:3], np.eye(m), X[3:]])

    def G(self, q):
        th = q[2]
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        return np.vstack([R @ self.K[:2, :], self.K[2:3, :], np.eye(self.m), self.F])

    def dG_dt(self, q, qdot):
        """dG/dt = sum_k dG/dq_k qdot_k = theta_dot * [Rz'(theta) K_xy; 0; 0]."""
        th = q[2]
        dR = np.array([[-math.sin(th), -math.cos(th)], [math.cos(th), -math.sin(th)]])
        return np.vstack([qdot[2] * dR @ self.K[:2, :], np.zeros((1 + self.mw, self.m))])

    def Gbar(self, q):
        m, mw = self.m, self.mw
        Gb = np.zeros((self.N, self.nz))
        Gb[:3 + mw, :m] = self.G(q)
        Gb[3 + mw:, m:] = np.eye(self.p)
        return Gb

    def dGbar_dt(self, q, qdot):
        m, mw = self.m, self.mw
        D = np.zeros((self.N, self.nz))
        D[:3 + mw, :m] = self.dG_dt(q, qdot)
        return D

    def Bmat(self):
        """B (N x nu): every coordinate after the pose is actuated (u = wheel torques, arm)."""
        B = np.zeros((self.N, self.nu))
        B[3:, :] = np.eye(self.nu)
        return B


# --------------------------------------------------------------------------------------------
def sample_states(robot):
    rng = np.random.default_rng(SEED)
    states = []
    for _ in range(N_RANDOM_STATES):
        q = np.zeros(robot.N)
        if robot.kind != "fixed":  # a fixed base stays at the origin
            q[0:2] = rng.uniform(-2.0, 2.0, 2)
            q[2] = rng.uniform(-math.pi, math.pi)
        mw = robot.mw
        q[3:3 + mw] = rng.uniform(-math.pi, math.pi, mw)
        for i, (lo, hi) in enumerate(robot.ranges):
            q[3 + mw + i] = rng.uniform(lo, hi)
        z = rng.uniform(-1.0, 1.0, robot.nz)
        zd = rng.uniform(-1.0, 1.0, robot.nz)
        zd_dot = rng.uniform(-1.0, 1.0, robot.nz)
        states.append((q, z, zd, zd_dot))
    z = np.zeros(robot.nz)
    z[0] = 1.0
    states.append((np.zeros(robot.N), z, np.zeros(robot.nz), np.zeros(robot.nz)))
    return states


def evaluate(robot, q, z, zd, zd_dot, res):
    """All fixture quantities at one state; updates the residual summary res (max over states)."""
    def worst(key, val):
        res[key] = max(res.get(key, 0.0), val)

    N = robot.N
    Gbar = robot.Gbar(q)
    qdot = Gbar @ z
    dGbar = robot.dGbar_dt(q, qdot)

    # --- nonholonomic kinematics checks (none on a fixed base)
    m = robot.m
    if m == 0:
        return evaluate_reduced(robot, q, z, zd, zd_dot, res, Gbar, qdot, dGbar)
    worst("G analytic vs from Jacobians", rel_err(robot.G(q), robot.G_numeric(q)))
    mw = robot.mw
    worst("A(q) G(q)", float(np.max(np.abs(robot.constraint_rows(q)[:, :3 + mw] @ robot.G(q)))))
    # contact point velocity from Pinocchio's forward kinematics (independent of the Jacobian),
    # along the directions it must not slide in
    pin.forwardKinematics(robot.model, robot.data, robot.to_pin(q), robot.to_pin_v(qdot))
    vc = 0.0
    axes = [ax for _, ax in robot.contact_jacobians(q)]
    for w, gamma, ax in zip(robot.wheels, robot.rollers, axes):
        jid = robot.model.getJointId(w)
        vel = pin.getVelocity(robot.model, robot.data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        vcont = vel.linear + np.cross(vel.angular, np.array([0.0, 0.0, -robot.r]))
        vc = max(vc, abs(float(vcont[2])))
        for d in robot.no_slip_directions(ax, gamma):
            vc = max(vc, abs(float(d @ vcont)))
    worst("contact velocity |v_c|", vc)
    dG_fd = richardson(lambda t: robot.Gbar(q + t * qdot), 0.05, 4)
    worst("dGbar/dt analytic vs FD", rel_err(dGbar, dG_fd))
    dGn_fd = richardson(lambda t: robot.G_numeric(q + t * qdot), 0.05, 4)
    worst("dG/dt analytic vs FD of Jacobian G", rel_err(dGbar[:3 + mw, :m], dGn_fd))
    return evaluate_reduced(robot, q, z, zd, zd_dot, res, Gbar, qdot, dGbar)


def evaluate_reduced(robot, q, z, zd, zd_dot, res, Gbar, qdot, dGbar):
    """The full and reduced dynamics at one state (after the kinematic checks)."""
    def worst(key, val):
        res[key] = max(res.get(key, 0.0), val)

    N = robot.N

    # --- full dynamics
    M = robot.M(q)
    g = robot.g(q)
    C = robot.C_exact(q, qdot)
    cq = robot.c(q, qdot)
    worst("C_exact qdot vs RNEA", rel_err(C @ qdot, cq))
    dM = robot.dM_fd(q)
    Cfd = robot.C_christoffel(dM, qdot)
    worst("C_FD-Christoffel vs C_exact", rel_err(Cfd, C))
    worst("C_FD qdot vs RNEA", rel_err(Cfd @ qdot, cq))
    Mdot = np.einsum("kij,k->ij", dM, qdot)
    worst("Mdot - C - C^T (full)", rel_err(C + C.T, Mdot))
    # Pinocchio's regressor reproduces RNEA
    a_test = np.linspace(-1.0, 1.0, N)
    # (Pinocchio's RNEA adds armature * a, its regressor has the inertial columns only.)
    arm_v = robot.model.armature[robot.perm]
    worst("Y pi vs RNEA", rel_err(
        robot.regressor(q, qdot, a_test) @ robot.param_values[:robot.P_inertial]
        + arm_v * a_test, robot.rnea(q, qdot, a_test)))

    # --- reduced dynamics
    Q = Gbar.T @ M @ Gbar
    Cs = Gbar.T @ (C @ Gbar + M @ dGbar)
    Ds = Gbar.T @ g
    Bs = Gbar.T @ robot.Bmat()
    dQ = richardson(lambda t: (lambda Gb: Gb.T @ robot.M(q + t * qdot) @ Gb)(
        robot.Gbar(q + t * qdot)), 0.05, 4)
    Ck = 0.5 * (dQ - Cs - Cs.T)
    worst("|C_k| (max abs)", float(np.max(np.abs(Ck))))
    # B* is the identity when every wheel has its rate in z; with follower wheels it is
    # [I F^T] on the platform (each follower's torque acts on eta through its rate's coefficients).
    expect = np.eye(robot.nz, robot.nu)
    if robot.mw > robot.m:
        expect = np.zeros((robot.nz, robot.nu))
        expect[:robot.m, :robot.m] = np.eye(robot.m)
        expect[:robot.m, robot.m:robot.mw] = robot.F.T
        expect[robot.m:, robot.mw:] = np.eye(robot.p)
    worst("B* vs identity", rel_err(Bs, expect))
    assert rel_err(M, M.T) == 0.0 and np.linalg.eigvalsh(M)[0] > 0.0, "M not SPD"
    assert np.linalg.eigvalsh(0.5 * (Q + Q.T))[0] > 0.0, "Q* not positive definite"
    worst("Q* - Q*^T", rel_err(Q, Q.T))

    # --- regressor of the reduced model (inertial columns from Pinocchio's regressor, then the
    # actuator columns)
    w = Gbar @ zd
    Yk = Gbar.T @ (robot.regressor(q, np.zeros(N), Gbar @ zd_dot + dGbar @ zd)
                   + (robot.regressor(q, qdot + w, np.zeros(N))
                      - robot.regressor(q, qdot - w, np.zeros(N))) / 4.0)
    Yk = np.hstack([Yk, robot.actuator_columns(zd, zd_dot, Gbar, dGbar)])
    Fs = robot.friction_forces(z, Gbar)
    direct = Q @ zd_dot + Cs @ zd + Ds + robot.friction_forces(zd, Gbar)
    worst("Y_k a vs direct", rel_err(Yk @ robot.param_values, direct))
    # Pinocchio's CRBA adds the armature: M - M(armature = 0) = diag(armature).
    arm = robot.model.armature.copy()
    robot.model.armature[:] = 0.0
    M0 = robot.M(q)
    robot.model.armature[:] = arm
    worst("CRBA armature", rel_err(M - M0, np.diag(arm[robot.perm])))

    # A fixed base's q is the arm's: the root joint's rows go (its velocity is zero).
    rows = slice(3, None) if robot.kind == "fixed" else slice(None)
    ev = {
        "G": Gbar[rows, :].tolist(),  # Gbar = blockdiag(G, I_p), N x (m+p)
        "Q_star": Q.tolist(),
        "C_star": Cs.tolist(),
        "D_star": Ds.tolist(),
        "F_star": Fs.tolist(),
        "B_star": Bs.tolist(),
        "C_k": Ck.tolist(),
        "Y_k": Yk.tolist(),
        "M": M.tolist(),
        "C": C.tolist(),
        "g": g.tolist(),
    }
    return ev


ASSERTED = {
    "G analytic vs from Jacobians": TOL_ROUNDOFF,
    "A(q) G(q)": TOL_ROUNDOFF,
    "contact velocity |v_c|": TOL_ROUNDOFF,
    "dGbar/dt analytic vs FD": TOL_FD,
    "dG/dt analytic vs FD of Jacobian G": TOL_FD,
    "C_exact qdot vs RNEA": TOL_ROUNDOFF,
    "C_FD-Christoffel vs C_exact": TOL_FD,
    "C_FD qdot vs RNEA": TOL_FD,
    "Mdot - C - C^T (full)": TOL_FD,
    "Y pi vs RNEA": TOL_ROUNDOFF,
    "|C_k| (max abs)": TOL_FD,
    "B* vs identity": 0.0,
    "Q* - Q*^T": TOL_ROUNDOFF,
    "Y_k a vs direct": 1e-12,
    "CRBA armature": TOL_ROUNDOFF,
}


# The checks of the rolling constraints, which a fixed base does not have.
ASSERTED_KINEMATIC = ("G analytic vs from Jacobians", "A(q) G(q)", "contact velocity |v_c|",
                      "dGbar/dt analytic vs FD",
                      "dG/dt analytic vs FD of Jacobian G")


def write_fixture(path, obj):
    """JSON with one top-level key per line and one state / evaluation per line."""
    with open(path, "w") as f:
        f.write("{\n")
        keys = list(obj.keys())
        for i, k in enumerate(keys):
            v = obj[k]
            f.write("  %s: " % json.dumps(k))
            if k in ("states", "evaluations"):
                f.write("[\n")
                for j, item in enumerate(v):
                    f.write("    " + json.dumps(item, separators=(",", ":"), allow_nan=False))
                    f.write(",\n" if j + 1 < len(v) else "\n")
                f.write("  ]")
            else:
                f.write(json.dumps(v, separators=(",", ":"), allow_nan=False))
            f.write(",\n" if i + 1 < len(keys) else "\n")
        f.write("}\n")
    with open(path) as f:  # round trip
        json.load(f)


def run_robot(spec, out_dir):
    robot = Robot(*spec)
    states = sample_states(robot)
    res = {}
    evals = [evaluate(robot, *s, res) for s in states]
    # A fixed base has no rolling constraints: the kinematic checks do not apply to it.
    kinematic = ASSERTED_KINEMATIC if robot.kind == "fixed" else ()
    missing = [k for k in ASSERTED if k not in res and k not in kinematic]
    assert not missing, "checks not run for %s: %s" % (robot.name, missing)
    failed = [k for k, tol in ASSERTED.items() if k in res and not res[k] <= tol]

    print("== %s (%s)" % (robot.name, robot.urdf_rel))
    print("   %s: N = %d, m+p = %d (m = %d, p = %d), P = %d, r = %g, mass = %g kg, states = %d"
          % (robot.kind, robot.N, robot.nz, robot.m, robot.p, robot.P, robot.r, robot.total_mass,
             len(states)))
    print("   roller angles: %s" % robot.rollers)
    print("   q_names: %s" % ", ".join(robot.q_names))
    print("   locked:  %s" % (", ".join(robot.locked) or "-"))
    print("   bodies:  %s" % ", ".join(robot.param_names[i][:-2] for i in range(0, robot.P_inertial, 10)))
    print("   K (body-frame [u_x; u_y; theta_dot] per wheel rate): %s"
          % np.array2string(robot.K, precision=6).replace("\n", ""))
    for k, tol in ASSERTED.items():
        if k not in res:
            print("   %-38s n/a (no wheels)" % k)
            continue
        print("   %-38s %.3e  (tol %.0e)%s" % (k, res[k], tol, "  FAIL" if k in failed else ""))
    assert not failed, "self-checks failed for %s: %s" % (robot.name, failed)

    fixture = {
        "robot": robot.name,
        "source": robot.urdf_rel,
        "generator": "scripts/pinocchio_reference.py",
        "pinocchio_version": pin.__version__,
        "q_names": robot.q_names[3:] if robot.kind == "fixed" else robot.q_names,
        "z_names": robot.z_names,
        "u_names": robot.u_names,
        "param_names": robot.param_names,
        "param_values": robot.param_values.tolist(),
        "wheel_radius": robot.r,
        "platform": robot.kind,
        "roller_angles": robot.rollers,
        "locked_joints": robot.locked,
        "states": [{"q": (q[3:] if robot.kind == "fixed" else q).tolist(), "z": z.tolist(),
                    "zd": zd.tolist(), "zd_dot": zdd.tolist()}
                   for (q, z, zd, zdd) in states],
        "evaluations": evals,
    }
    path = os.path.join(out_dir, robot.name + ".json")
    write_fixture(path, fixture)
    print("   wrote %s (%.0f kB)" % (os.path.relpath(path, REPO), os.path.getsize(path) / 1e3))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(REPO, "tests", "fixtures", "pinocchio"),
                    help="output directory (default: tests/fixtures/pinocchio)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    print("pinocchio %s, numpy %s, seed %d" % (pin.__version__, np.__version__, SEED))
    for spec in ROBOTS:
        run_robot(spec, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
