"""The model from Python: names and parameters, `mm eval` agreement, batching, the product
forms and the model's identities, for the compiled rtr_2_0 and evaluated robots."""

import json
import subprocess

import numpy as np
import pytest

import mobile_manipulators as mm
from conftest import random_states, rel, robot

ROBOTS = ["rtr_2_0.urdf", "rtr_2_0.json", "tiago_no_hand.urdf", "rtr_2_0_friction.json",
          "omni_3_0.json", "rtr_parked.json", "mecanum_4_0.json"]
KEYS = ["G", "Q_star", "C_star", "D_star", "F_star", "B_star", "C_k", "Y_k"]


@pytest.fixture(scope="module", params=ROBOTS)
def model(request):
    return mm.load(robot(request.param))


def test_names_and_parameters():
    m = mm.load(robot("rtr_2_0.urdf"))
    assert m.compiled, "the paper's robot runs the compiled-in code"
    assert m.q_names[:3] == ["x", "y", "theta"]
    assert m.z_names[:2] == ["wheel_right_joint", "wheel_left_joint"]
    assert len(m.q_names) == 8 and len(m.z_names) == 5
    assert m.wheel_radius == 2.0 and m.track == 2.0
    assert len(m.param_names) == len(m.param_values) == 10 * (len(m.param_names) // 10)
    k = m.base_map
    assert k.shape == (len(m.base_param_names), len(m.standard_param_names))
    # a_base = K a for the description's values.
    assert rel(k @ m.standard_param_values, m.base_param_values) < 1e-12
    base = mm.load(robot("rtr_2_0.urdf"), params="base")
    assert base.params == "base" and base.param_names == m.base_param_names


def test_platform_kinds():
    """A (3,0) platform's three wheels span its planar motion; a parked base has the arm only."""
    omni = mm.load(robot("omni_3_0.json"))
    assert omni.q_names[:6] == ["x", "y", "theta", "wheel_a_joint", "wheel_b_joint",
                                "wheel_c_joint"]
    assert omni.inspect()["platform"] == "omnidirectional"
    q, z, zd, zdd = random_states(omni, 3, 7)
    g = omni.eval(q[0], z[0], zd[0], zdd[0])["G"]
    assert np.linalg.matrix_rank(g[:3, :3]) == 3
    # Four mecanum wheels: four angles in q and torques in u, three rates in z; B* is 6 x 7 and
    # its fourth wheel column is the fourth wheel's row of G (rate per unit eta).
    mec = mm.load(robot("mecanum_4_0.json"))
    assert len(mec.q_names) == 10 and len(mec.z_names) == 6 and len(mec.u_names) == 7
    assert mec.u_names[3] == "wheel_rr_joint" and "wheel_rr_joint" not in mec.z_names
    q, z, zd, zdd = random_states(mec, 2, 7)
    e = mec.eval(q, z, zd, zdd)
    assert e["B_star"].shape == (2, 6, 7)
    assert rel(e["B_star"][:, :, 3], e["G"][:, 6, :]) == 0.0
    assert rel(e["G"][0, 6, :3], np.array([1.0, 1.0, -1.0])) < 1e-12
    parked = mm.load(robot("rtr_parked.json"))
    assert parked.q_names == parked.z_names == parked.u_names == ["theta1", "theta2", "theta3"]
    q, z, zd, zdd = random_states(parked, 1, 7)
    assert rel(parked.eval(q[0], z[0], zd[0], zdd[0])["G"], np.eye(3)) == 0.0


def test_inspect_is_mm_inspect_json(mm_bin):
    m = mm.load(robot("tiago_no_hand.urdf"))
    ours = m.inspect()
    cli = json.loads(
        subprocess.run(
            [mm_bin, "inspect", robot("tiago_no_hand.urdf"), "--json"],
            check=True, capture_output=True, text=True,
        ).stdout
    )
    assert set(ours) == set(cli)
    for key in ours:
        if key != "generation_ms":  # generation times differ from run to run
            assert ours[key] == cli[key], key
    assert ours["coordinates"] == m.q_names


@pytest.mark.parametrize("name,params", [
    ("rtr_2_0.urdf", "standard"), ("rtr_2_0.urdf", "base"),
    ("rtr_2_0.json", "standard"), ("tiago_no_hand.urdf", "base"),
    ("rtr_2_0_friction.json", "base"),
])
def test_eval_equals_mm_eval(mm_bin, tmp_path, name, params):
    m = mm.load(robot(name))
    q, z, zd, zdd = random_states(m, 6, seed=7)
    states = [dict(q=a.tolist(), z=b.tolist(), zd=c.tolist(), zd_dot=d.tolist())
              for a, b, c, d in zip(q, z, zd, zdd)]
    path = tmp_path / "states.json"
    path.write_text(json.dumps({"states": states}))
    cli = json.loads(subprocess.run(
        [mm_bin, "eval", robot(name), "--states", str(path), "--params", params],
        check=True, capture_output=True, text=True).stdout)
    ours = m.eval(q, z, zd, zdd, params=params)
    assert cli["param_names"] == m._m.param_names_of(params)
    assert rel(m._m.param_values_of(params), cli["param_values"]) == 0.0
    for key in KEYS:
        theirs = np.array([e[key] for e in cli["evaluations"]])
        assert ours[key].shape == theirs.shape, key
        assert rel(ours[key], theirs) < 1e-12, (key, rel(ours[key], theirs))


def test_batch_equals_single_states(model):
    q, z, zd, zdd = random_states(model, 5, seed=3)
    batch = model.eval(q, z, zd, zdd)
    for i in range(5):
        one = model.eval(q[i], z[i], zd[i], zdd[i])
        for key in KEYS:
            assert one[key].shape == batch[key].shape[1:]
            assert np.array_equal(one[key], batch[key][i]), key
    # Lists are arrays too; an empty batch is empty.
    assert np.array_equal(model.eval(q[0].tolist(), z[0], zd[0], zdd[0])["Y_k"],
                          batch["Y_k"][0])
    empty = model.eval(q[:0], z[:0], zd[:0], zdd[:0])
    assert empty["Q_star"].shape == (0,) + batch["Q_star"].shape[1:]


def test_regressor_reproduces_the_model(model):
    """Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k (z - zd), in both parameter sets."""
    q, z, zd, zdd = random_states(model, 8, seed=11)
    e = model.eval(q, z, zd, zdd, params="standard")
    f_ref = model.eval(q, zd, zd, zdd)["F_star"]  # the friction forces at the reference rates
    rhs = (np.einsum("kij,kj->ki", e["Q_star"], zdd) + np.einsum("kij,kj->ki", e["C_star"], zd)
           + e["D_star"] + f_ref - np.einsum("kij,kj->ki", e["C_k"], z - zd))
    assert rel(e["Y_k"] @ model.standard_param_values, rhs) < 1e-12
    yb = model.eval(q, z, zd, zdd, params="base")["Y_k"]
    assert rel(yb @ model.base_param_values, rhs) < 1e-12
    # Q* is symmetric positive definite.
    assert rel(e["Q_star"], np.transpose(e["Q_star"], (0, 2, 1))) < 1e-12
    assert np.all(np.linalg.eigvalsh(e["Q_star"]) > 0)


@pytest.mark.parametrize("params", ["standard", "base"])
def test_control_terms_are_the_products(model, params):
    q, z, zd, zdd = random_states(model, 6, seed=5)
    rng = np.random.default_rng(1)
    e_z = rng.uniform(-1, 1, z.shape)
    values = model._m.param_values_of(params)
    a = values * rng.uniform(0.5, 1.5, (6, len(values)))
    y = model.eval(q, z, z - e_z, zdd, params=params)["Y_k"]  # Y_k with e_z = z - zd
    ct = model.control_terms(q, z, z - e_z, zdd, e_z=e_z, a=a, params=params)
    assert rel(ct["Y_a"], np.einsum("kij,kj->ki", y, a)) < 1e-12
    assert rel(ct["Y_t_e"], np.einsum("kij,ki->kj", y, e_z)) < 1e-12
    assert rel(ct["B_star"], model.eval(q, z, zd, zdd)["B_star"]) == 0.0
    # Defaults: e_z = z - zd, a = the description's values, one a for every state.
    d = model.control_terms(q, z, zd, zdd, params=params)
    y = model.eval(q, z, zd, zdd, params=params)["Y_k"]
    assert rel(d["Y_a"], y @ values) < 1e-12
    shared = model.control_terms(q, z, zd, zdd, a=values, params=params)
    assert np.array_equal(shared["Y_a"], d["Y_a"])


def test_plant_terms_solve_the_model(model):
    """Q* zdot + C* z + D* + F* = B* u."""
    q, z, _, _ = random_states(model, 6, seed=9)
    u = np.random.default_rng(2).uniform(-5, 5, (z.shape[0], len(model.u_names)))
    zdot = model.plant_terms(q, z, u)
    e = model.eval(q, z, z, np.zeros_like(z))
    lhs = np.einsum("kij,kj->ki", e["Q_star"], zdot) + np.einsum("kij,kj->ki", e["C_star"], z) \
        + e["D_star"] + e["F_star"]
    assert rel(lhs, np.einsum("kij,kj->ki", e["B_star"], u)) < 1e-10


def test_drive_wheels_override():
    m = mm.load(robot("rtr_2_0.urdf"), drive_wheels=["wheel_right_joint", "wheel_left_joint"])
    assert not m.compiled, "an override is not the compiled-in description"
    ref = mm.load(robot("rtr_2_0.urdf"))
    q, z, zd, zdd = random_states(m, 3, seed=4)
    for key, v in m.eval(q, z, zd, zdd).items():
        assert rel(v, ref.eval(q, z, zd, zdd)[key]) < 1e-12, key


def test_drive_wheels_override_on_an_omnidirectional_platform():
    """Naming a (3,0) platform's wheels in another order reorders eta (and nothing else)."""
    ref = mm.load(robot("omni_3_0.json"))
    m = mm.load(robot("omni_3_0.json"),
                drive_wheels=["wheel_c_joint", "wheel_a_joint", "wheel_b_joint"])
    assert m.z_names[:3] == ["wheel_c_joint", "wheel_a_joint", "wheel_b_joint"]
    perm = [ref.z_names.index(n) for n in m.z_names]
    qperm = [ref.q_names.index(n) for n in m.q_names]
    q, z, zd, zdd = random_states(ref, 3, seed=5)
    a, b = ref.eval(q, z, zd, zdd), m.eval(q[:, qperm], z[:, perm], zd[:, perm], zdd[:, perm])
    assert rel(b["Q_star"], a["Q_star"][:, perm][:, :, perm]) < 1e-12
    assert rel(b["D_star"], a["D_star"][:, perm]) < 1e-12
    with pytest.raises(ValueError, match=r"names 5 joint\(s\); an omnidirectional platform has 3 or 4"):
        mm.load(robot("omni_3_0.json"), drive_wheels=["wheel_a_joint"] * 5)


def test_parallel_batches_match_serial():
    """A large batch (split over threads) equals its states one by one."""
    m = mm.load(robot("rtr_2_0.urdf"))
    q, z, zd, zdd = random_states(m, 2000, seed=12)
    big = m.control_terms(q, z, zd, zdd)
    for i in (0, 999, 1999):
        one = m.control_terms(q[i], z[i], zd[i], zdd[i])
        assert np.array_equal(one["Y_a"], big["Y_a"][i])


def test_readme_speed_table_is_the_benchmark_file():
    """The guide's Python speed table (docs/guide/python.md) is what mm-python/bench/eval_speed.py wrote to
    mm-python/bench/eval_speed.json (rerun it with --json to refresh both)."""
    import importlib.util
    import os
    from conftest import REPO

    spec = importlib.util.spec_from_file_location(
        "eval_speed", os.path.join(REPO, "mm-python", "bench", "eval_speed.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    with open(os.path.join(REPO, "mm-python", "bench", "eval_speed.json")) as f:
        rows = json.load(f)
    with open(os.path.join(REPO, "docs", "guide", "python.md")) as f:
        readme = f.read()
    start = readme.index("<!-- results:python-speed -->\n") + len("<!-- results:python-speed -->\n")
    end = readme.index("<!-- /results:python-speed -->")
    assert readme[start:end] == bench.table(rows)


ONE_JOINT_ARM = """{"name": "arm_%(i)d", "platform": {"kind": "fixed"},
 "links": [{"name": "base_%(i)d", "inertial": {"mass": 1, "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.1}}},
           {"name": "link_%(i)d", "inertial": {"mass": 1, "origin": {"xyz": [0.1, 0, 0]},
                                     "inertia": {"ixx": 0.01, "iyy": 0.01, "izz": 0.01}}}],
 "joints": [{"name": "joint_%(i)d", "type": "revolute", "parent": "base_%(i)d", "child": "link_%(i)d",
             "axis": [0, 0, 1], "limits": [-1, 1], "effort": 5}]}"""


def test_loading_in_a_loop_keeps_memory_flat(tmp_path):
    """A loaded model owns its names and frees them with itself: 10,000 loads of descriptions
    that are all different (each robot, link and joint named anew, so that nothing could be
    shared between them) leave the resident set where 200 left it, within 1 MiB (keeping the
    names alone would take about 3 MB). Each load is about 1 ms; 10,000 take some 15 s."""
    import os

    def resident():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    path = tmp_path / "arm.json"

    def load(i):
        path.write_text(ONE_JOINT_ARM % {"i": i})
        m = mm.load(str(path))
        assert m.q_names == [f"joint_{i}"]

    for i in range(200):
        load(i)
    before = resident()
    for i in range(200, 10_200):
        load(i)
    grown = resident() - before
    assert grown < 1 << 20, f"{grown} bytes more after 10,000 loads"
