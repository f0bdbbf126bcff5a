"""The MuJoCo export: with the platform held by the model's own coordinates (slides x, y and a
hinge theta), MuJoCo's mass matrix and bias forces, reduced by the model's Gbar, are the
model's Q* and C* z + D* at random states, on every platform kind. This checks the exported
bodies, masses, mass centres, inertia tensors, joint frames and axes against the generated
model, through an engine that derived none of them."""

import subprocess
import warnings

import mujoco
import numpy as np
import pytest

import mobile_manipulators as mm
from conftest import robot

# (rtr_2_0_friction.json enables every friction and actuator term: its armature is in both
# mass matrices.)
ROBOTS = ["rtr_2_0.urdf", "tiago_no_hand.urdf", "omni_3_0.json", "mecanum_4_0.json",
          "rtr_parked.json", "rtr_2_0_friction.json"]


def mujoco_model(model, held):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        xml = model.to_mjcf(held=held)
    return mujoco.MjModel.from_xml_string(xml)


def addresses(mj, names):
    """Each named joint's qpos and dof address in MuJoCo's model."""
    ids = [mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    assert min(ids) >= 0, f"joints missing in the export: {names}"
    return [mj.jnt_qposadr[i] for i in ids], [mj.jnt_dofadr[i] for i in ids]


def max_rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_and_bias_forces_equal_the_models(name):
    model = mm.load(robot(name))
    mj = mujoco_model(model, held=True)
    data = mujoco.MjData(mj)
    qadr, vadr = addresses(mj, model.q_names)
    platform = model.q_names[:3] == ["x", "y", "theta"]
    rng = np.random.default_rng(11)
    worst_m, worst_b = 0.0, 0.0
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, len(model.q_names))
        z = rng.uniform(-1.0, 1.0, len(model.z_names))
        e = model.eval(q, z, z, z)
        g = e["G"]
        qdot = g @ z
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        data.qpos[qadr] = q
        data.qvel[vadr] = qdot
        mujoco.mj_forward(mj, data)
        full = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, full)
        m = full[np.ix_(vadr, vadr)]
        # Gbar's pose rows turn with theta: d/dt (x_dot, y_dot) = theta_dot (-y_dot, x_dot).
        gdot_z = np.zeros(len(q))
        if platform:
            gdot_z[:2] = qdot[2] * np.array([-qdot[1], qdot[0]])
        q_star = g.T @ m @ g
        bias = g.T @ (data.qfrc_bias[vadr] + m @ gdot_z)
        worst_m = max(worst_m, max_rel(q_star, e["Q_star"]))
        worst_b = max(worst_b, max_rel(bias, e["C_star"] @ z + e["D_star"]))
    print(f"{name}: Q* {worst_m:.1e}, C* z + D* {worst_b:.1e}")
    assert worst_m < 1e-9, f"{name}: Gbar' M Gbar against Q*: {worst_m:.2e}"
    assert worst_b < 1e-9, f"{name}: Gbar' (C qdot + g) against C* z + D*: {worst_b:.2e}"


@pytest.mark.parametrize("name", ["rtr_2_0.urdf", "tiago_no_hand.urdf", "omni_3_0.json",
                                  "mecanum_4_0.json"])
def test_the_free_platform_stands_on_its_wheels(name):
    """On the free joint the platform's frame is the description's root frame, placed so
    that the wheels touch the ground: with the arm held against gravity for 0.5 s, the base
    neither sinks nor moves by more than a millimetre."""
    model = mm.load(robot(name))
    mj = mujoco_model(model, held=False)
    data = mujoco.MjData(mj)
    _, arm = addresses(mj, arm_joints(model))
    mujoco.mj_forward(mj, data)
    start = data.qpos[:3].copy()
    for _ in range(500):
        data.qfrc_applied[arm] = data.qfrc_bias[arm]
        mujoco.mj_step(mj, data)
    moved = np.max(np.abs(data.qpos[:3] - start))
    assert moved < 1e-3, f"{name}: the base moved by {moved:.2e} m at rest"
    assert data.ncon >= 3, f"{name}: {data.ncon} contacts at rest"


@pytest.mark.parametrize("name", ["rtr_2_0.urdf", "tiago_no_hand.urdf"])
def test_the_rolling_contacts_lie_under_the_wheels_centres(name):
    """Each drive wheel's and caster wheel's collision geometry is a cylinder of its radius
    about its axis, so narrow (mjcf::CONTACT_HALF_WIDTH, 0.2 % of the radius each side) that
    MuJoCo's contact points with the plane (two, at the cylinder's edges) lie under the wheel's
    centre within 0.3 % of its radius: one point of contact as the model has it, without the
    scrub between the edges of a full-width tyre that resists turning in place."""
    model = mm.load(robot(name))
    mj = mujoco_model(model, held=False)
    data = mujoco.MjData(mj)
    mujoco.mj_forward(mj, data)
    rolling = {}
    for i in range(data.ncon):
        c = data.contact[i]
        g = c.geom[1] if mj.geom_bodyid[c.geom[0]] == 0 else c.geom[0]
        if mj.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            rolling.setdefault(g, []).append(c.pos.copy())
    expected = 2 + (1 if name == "rtr_2_0.urdf" else 0)
    assert len(rolling) == expected, [mj.geom(g).name for g in rolling]
    for g, points in rolling.items():
        r = mj.geom_size[g][0]
        assert mj.geom_size[g][1] <= 0.002 * r * (1 + 1e-12), mj.geom(g).name
        under = data.geom_xpos[g] - np.array([0.0, 0.0, r])
        for p in points:
            off = np.hypot(*(p - under)[:2])
            assert off <= 3e-3 * r, (mj.geom(g).name, off / r)


def arm_joints(model):
    """The manipulator's joints: q after the pose and the wheels."""
    wheels = set(model.inspect()["drive_wheels"] or [])
    return [n for n in model.q_names[3:] if n not in wheels]


def test_every_joint_and_actuator_is_named_as_in_the_description():
    model = mm.load(robot("tiago_no_hand.urdf"))
    mj = mujoco_model(model, held=False)
    joints = {mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(mj.njnt)}
    assert set(model.q_names[3:]) <= joints and "root" in joints
    motors = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(mj.nu)]
    assert motors == model.u_names
    # The description's effort limits are the motors' control ranges.
    wheel = motors.index("wheel_right_joint")
    assert mj.actuator_ctrllimited[wheel] and mj.actuator_ctrlrange[wheel][1] == 6.0


def test_the_command_line_writes_the_same_model(mm_bin, tmp_path):
    out = tmp_path / "tiago.xml"
    r = subprocess.run([mm_bin, "export", robot("tiago_no_hand.urdf"), "--mjcf", "-o",
                        str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    model = mm.load(robot("tiago_no_hand.urdf"))
    assert out.read_text() == model.to_mjcf()
    bad = subprocess.run([mm_bin, "export", robot("tiago_no_hand.urdf"), "--mjcf",
                          "--timestep=-1", "-o", str(out)], capture_output=True, text=True)
    assert bad.returncode == 2 and "timestep" in bad.stderr and "-1" in bad.stderr


def test_friction_and_actuator_terms_map_to_mujocos_joint_attributes():
    """The enabled terms of rtr_2_0_friction.json: f_v is MuJoCo's damping, f_c its
    frictionloss, I_a its armature, joint by joint; the offset f_o, which MuJoCo has no
    attribute for, is left out with a warning naming the joint."""
    model = mm.load(robot("rtr_2_0_friction.json"))
    with pytest.warns(UserWarning, match="the constant offset f_o = .* has no MuJoCo counterpart"):
        xml = model.to_mjcf()
    mj = mujoco.MjModel.from_xml_string(xml)
    values = dict(zip(model.standard_param_names, model.standard_param_values))
    fields = {"fv": mj.dof_damping, "fc": mj.dof_frictionloss, "Ia": mj.dof_armature}
    checked = 0
    for name, value in values.items():
        joint, _, term = name.rpartition(".")
        if term in fields:
            dof = mj.jnt_dofadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, joint)]
            assert fields[term][dof] == value, (name, fields[term][dof], value)
            checked += 1
    assert checked >= 3 * len(model.u_names), checked
