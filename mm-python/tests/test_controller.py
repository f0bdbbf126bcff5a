"""The controllers from Python: the command `mm simulate`'s controller gave at each sample,
recomputed by `mm.Controller` from the sample's measurements, to the last bit; state() and
restore(); reset_clock; faults as ControllerFault with the Rust message; bad settings as
ValueError."""

import csv
import os

import numpy as np
import pytest

import mobile_manipulators as mm
from conftest import robot

RATE = 1000.0


def scenario(robot_file, t_end, output, algorithms, extra=None):
    """The paper's circle on rtr_2_0 (or TIAGo's), sampled at 1 kHz, every sample logged and
    written as noise-free measured data."""
    tiago = "tiago" in robot_file
    s = {
        "robot": robot(robot_file),
        "output": str(output),
        # Computed torque's K is a rate (de_z/dt = -K e_z), not the rule's torque per rate.
        "runs": [dict(name=a, algorithm=a, **({"k0_wheels": 20.0, "k0_arm": 20.0}
                                             if a == "exact_linearization" else {}))
                 for a in algorithms],
        "trajectory": {"kind": "circle", "radius": 2.0 if tiago else 6.0,
                       "rate": 0.25 if tiago else 0.1},
        "arm": ({"kind": "constant",
                 "position": [0.15, 0.0, 0.0, 0.5, -0.5, -1.0, 1.2, 0.0, 0.5, 0.0]}
                if tiago else {"kind": "constant", "position": [1.5708, 1.0, 1.5708]}),
        "initial": ({"root_pose": [-0.2, -2.2, -0.1],
                     "arm": [0.2, 0.2, -0.2, 0.7, -0.3, -0.8, 1.0, 0.2, 0.3, 0.2],
                     "eta": [5.589, 4.563]}
                    if tiago else {"root_pose": [1.0, -6.5, 0.2], "arm": [1.2, 0.8, 1.2]}),
        "dynamic": {"lambda": 2.0, "gains": "model", "projection": 1.0, "params": "base",
                    "guess_factor": 0.6},
        "simulation": {"t_end": t_end, "integrator": "rk4", "dt": 1.0 / RATE,
                       "log_interval": 1.0 / RATE, "control_rate": RATE, "limits": False},
        "measured": {},
    }
    s.update(extra or {})
    return s


def measured(path):
    """The rows of a measured.csv: t, q, qd (z's entries), tau."""
    with open(path) as f:
        rows = list(csv.reader(f))
    head, rows = rows[0], np.array(rows[1:], dtype=float)
    cols = lambda p: [i for i, h in enumerate(head) if h.startswith(p)]
    return rows[:, 0], rows[:, cols("q:")], rows[:, cols("qd:")], rows[:, cols("tau:")]


@pytest.mark.parametrize("robot_file,algorithms,t_end", [
    ("rtr_2_0.urdf", ["adaptive", "adaptive_explicit", "exact_linearization",
                      "slotine_li_known", "adaptive_natural"], 0.5),
    ("tiago_no_hand.urdf", ["adaptive"], 0.1),
])
def test_the_command_is_the_simulators_to_the_last_bit(robot_file, algorithms, t_end,
                                                         tmp_path):
    s = scenario(robot_file, t_end, tmp_path, algorithms,
                 {"dynamic": {**scenario(robot_file, 1, tmp_path, [])["dynamic"],
                              "natural_gamma": 5.0}}
                 if "adaptive_natural" in algorithms else None)
    if "adaptive_natural" in algorithms:
        s["dynamic"].pop("projection")
        s["dynamic"]["params"] = "standard"
    mm.simulate(s)
    model = mm.load(robot(robot_file))
    for name in algorithms:
        t, q, z, tau = measured(os.path.join(tmp_path, f"{name}.measured.csv"))
        ctl = mm.Controller(model, s, run=name)
        assert ctl.algorithm == name and ctl.command_kind == "torque"
        assert len(t) == int(round(t_end * RATE)) + 1
        out = np.empty(tau.shape[1])
        for k in range(len(t)):
            u = ctl.update(t[k], q[k], z[k], out=out)
            assert u is out
            assert np.array_equal(u, tau[k]), (name, t[k], u - tau[k])


def test_state_restore_and_reset_clock(tmp_path):
    model = mm.load(robot("rtr_2_0.urdf"))
    s = scenario("rtr_2_0.urdf", 0.2, tmp_path, ["adaptive"])
    mm.simulate(s)
    t, q, z, _ = measured(os.path.join(tmp_path, "adaptive.measured.csv"))
    a = mm.Controller(model, s)
    for k in range(100):
        a.update(t[k], q[k], z[k])
    saved = a.state()
    assert saved["t"] == t[99] and saved["a_hat"].shape == (len(model.base_param_names),)
    b = mm.Controller(model, s)
    b.restore(saved)
    for k in range(100, 150):
        assert np.array_equal(a.update(t[k], q[k], z[k]), b.update(t[k], q[k], z[k]))
    # After reset_clock the next update integrates nothing: K and a_hat stay as they were.
    before = a.state()
    a.reset_clock()
    assert a.state()["t"] is None
    a.update(t[150] + 10.0, q[150], z[150])
    after = a.state()
    assert np.array_equal(before["k"], after["k"])
    assert np.array_equal(before["a_hat"], after["a_hat"])


@pytest.mark.parametrize("robot_file,t_end", [
    ("rtr_2_0.urdf", 0.5), ("tiago_no_hand.urdf", 0.1), ("omni_3_0.json", 0.2),
    ("mecanum_4_0.json", 0.2),
])
def test_the_kinematic_laws_rates_are_the_simulators_to_the_last_bit(robot_file, t_end,
                                                                     tmp_path):
    """Under a rate command `mm simulate` moves the plant with the commanded z (its measured.csv
    logs them as the rates), so the replayed command's entry for each joint of z equals the
    logged rate of that joint, bit for bit. On mecanum_4_0 u has a wheel more than z (the
    fourth wheel's rate is B*'s row of the others)."""
    s = scenario("rtr_2_0.urdf" if robot_file.endswith(".json") else robot_file, t_end,
                 tmp_path, ["kinematic"])
    if robot_file.endswith(".json"):
        s["robot"] = robot(robot_file)
        s["initial"] = {"root_pose": [0.0, -6.0, 0.0], "arm": [1.2, 0.8, 1.2]}
    mm.simulate(s)
    model = mm.load(robot(robot_file))
    t, q, z, _ = measured(os.path.join(tmp_path, "kinematic.measured.csv"))
    ctl = mm.Controller(model, s)
    assert ctl.algorithm == "kinematic" and ctl.command_kind == "velocity"
    of_z = [model.u_names.index(n) for n in model.z_names]
    assert len(t) == int(round(t_end * RATE)) + 1
    for k in range(len(t)):
        u = ctl.update(t[k], q[k], z[k])
        assert u.shape == (len(model.u_names),)
        assert np.array_equal(u[of_z], z[k]), (robot_file, t[k], u[of_z] - z[k])
        assert np.all(np.isfinite(u))


def test_faults_and_bad_settings(tmp_path):
    model = mm.load(robot("rtr_2_0.urdf"))
    s = scenario("rtr_2_0.urdf", 0.2, tmp_path, ["adaptive", "exact_linearization"])
    q = np.array([1.0, -6.5, 0.2, 0.0, 0.0, 1.2, 0.8, 1.2])
    ctl = mm.Controller(model, s, run="adaptive")
    bad = q.copy()
    bad[5] = np.nan
    with pytest.raises(mm.ControllerFault, match="non-finite|NaN|finite"):
        ctl.update(0.0, bad, np.zeros(5))
    with pytest.raises(ValueError, match="q has 7 entries and z 5: the model has 8 and 5"):
        ctl.update(0.0, q[:7], np.zeros(5))
    with pytest.raises(ValueError, match=r"2 runs \(adaptive, exact_linearization\): name one"):
        mm.Controller(model, s)
    with pytest.raises(ValueError, match="run 'pid': the scenario has no such run"):
        mm.Controller(model, s, run="pid")
    tiago = mm.load(robot("tiago_no_hand.urdf"))
    with pytest.raises(ValueError, match="is not the model's description"):
        mm.Controller(tiago, s, run="adaptive")
    with pytest.raises(ValueError, match="restored K"):
        st = ctl.state()
        st["k"] = st["k"][:2]
        ctl.restore(st)
    with pytest.raises(ValueError, match="scenario: a TOML file's path or a dict"):
        mm.Controller(model, 3)


def test_the_overhead_tables_are_the_benchmark_file():
    """The guide's and the README's controller-overhead tables are what
    mm-python/bench/controller_overhead.py wrote (rerun it with --json to refresh them)."""
    import importlib.util
    import json
    from conftest import REPO

    spec = importlib.util.spec_from_file_location(
        "controller_overhead", os.path.join(REPO, "mm-python", "bench", "controller_overhead.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    with open(os.path.join(REPO, "mm-python", "bench", "controller_overhead.json")) as f:
        expected = bench.table(json.load(f))
    for page in ("docs/guide/python.md", "README.md"):
        with open(os.path.join(REPO, page)) as f:
            text = f.read()
        marker = "<!-- results:python-controller -->\n"
        start = text.index(marker) + len(marker)
        assert text[start:text.index("<!-- /results:python-controller -->")] == expected, page


def test_recording_and_writing_logs_refuse_what_cannot_be(tmp_path):
    model = mm.load(robot("rtr_2_0.urdf"))
    s = scenario("rtr_2_0.urdf", 0.2, tmp_path, ["adaptive"])
    ctl = mm.Controller(model, s)
    with pytest.raises(ValueError, match=r"record\(\) before any update\(\)"):
        ctl.record()
    q = np.array([1.0, -6.5, 0.2, 0.0, 0.0, 1.2, 0.8, 1.2])
    with pytest.raises(ValueError, match=r"out: a writeable C-contiguous float64 array of shape \(5,\)"):
        ctl.update(0.0, q, np.zeros(5), out=np.empty(4))
    assert ctl.state()["t"] is None, "a refused call leaves the controller as it was"
    ctl.update(0.0, q, np.zeros(5))
    ctl.record()
    twin = mm.Controller(model, s)
    twin.update(0.0, q, np.zeros(5))
    twin.record()
    with pytest.raises(ValueError, match="two runs are named 'adaptive'"):
        mm.write_logs([ctl, twin], tmp_path / "logs")
    summary = mm.write_logs([ctl], tmp_path / "logs")
    assert list(summary["algorithms"]) == ["adaptive"]
    with pytest.raises(ValueError, match="control_rate: the scenario's simulation table"):
        mm.Controller(model, s, control_rate=250.0)
    with pytest.raises(ValueError, match="give them in a dict scenario"):
        mm.Controller(model, os.path.join(os.path.dirname(robot("x")), "..", "scenarios",
                                          "circle.toml"), run="adaptive", control_rate=250.0)
