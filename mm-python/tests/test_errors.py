"""Bad input at every entry point raises ValueError with the command line's one-line message;
no Rust panic reaches Python (a panic would raise pyo3's PanicException, a BaseException that
these checks do not catch)."""

import math
import os
import subprocess

import numpy as np
import pytest

import mobile_manipulators as mm
from conftest import REPO, robot

ERRORS = os.path.join(REPO, "tests", "fixtures", "errors")
FIXTURES = sorted(os.listdir(ERRORS))


def cli_error(mm_bin, path):
    """`mm inspect`'s error line for a description (None when it loads)."""
    out = subprocess.run([mm_bin, "inspect", path], capture_output=True, text=True)
    if out.returncode == 0:
        return None
    assert out.returncode == 2, out.stderr
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: "):]


@pytest.mark.parametrize("name", FIXTURES)
def test_descriptions_fail_as_on_the_command_line(mm_bin, name):
    path = os.path.join(ERRORS, name)
    expected = cli_error(mm_bin, path)
    if expected is None:
        mm.load(path)
        return
    with pytest.raises(ValueError) as e:
        mm.load(path)
    assert str(e.value) == expected
    assert "\n" not in str(e.value)


def test_load_arguments():
    with pytest.raises(ValueError, match=r"^no_such\.urdf: cannot read file"):
        mm.load("no_such.urdf")
    with pytest.raises(ValueError, match=r"^params: unknown parameter set 'minimal' \(standard, base\)$"):
        mm.load(robot("rtr_2_0.urdf"), params="minimal")
    for wheels in (["wheel_right_joint"], "wheel_right_joint", [1, 2], 5):
        with pytest.raises(ValueError, match=r"^drive_wheels: give the platform's wheel joint names"):
            mm.load(robot("rtr_2_0.urdf"), drive_wheels=wheels)
    with pytest.raises(ValueError, match=r"drive wheel 'nope'"):
        mm.load(robot("rtr_2_0.urdf"), drive_wheels=["nope", "wheel_left_joint"])


@pytest.fixture(scope="module")
def model():
    return mm.load(robot("rtr_2_0.urdf"))


def good(model, k=None):
    n, nz = len(model.q_names), len(model.z_names)
    shape = (lambda w: (w,)) if k is None else (lambda w: (k, w))
    return np.zeros(shape(n)), np.ones(shape(nz)), np.ones(shape(nz)), np.zeros(shape(nz))


def test_eval_shapes_and_values(model):
    q, z, zd, zdd = good(model, 3)
    with pytest.raises(ValueError, match=r"^'q' has 7 entries per state, the model needs 8 \(shape \(3, 7\)\)$"):
        model.eval(q[:, :7], z, zd, zdd)
    with pytest.raises(ValueError, match=r"^'zd_dot': shape \(2, 3, 5\), give one state \(5,\) or k states \(k, 5\)$"):
        model.eval(q, z, zd, np.zeros((2, 3, 5)))
    with pytest.raises(ValueError, match=r"^'z' has 2 states \(2-D\), 'q' has 3 states \(2-D\)"):
        model.eval(q, z[:2], zd, zdd)
    with pytest.raises(ValueError, match=r"^'zd' has one state \(1-D\), 'q' has 3 states \(2-D\)"):
        model.eval(q, z, zd[0], zdd)
    bad = q.copy()
    bad[1, 4] = math.nan
    with pytest.raises(ValueError, match=r"^state 1: 'q'\[4\] = NaN: must be finite$"):
        model.eval(bad, z, zd, zdd)
    bad = z.copy()
    bad[2, 0] = math.inf
    with pytest.raises(ValueError, match=r"^state 2: 'z'\[0\] = inf: must be finite$"):
        model.eval(q, bad, zd, zdd)
    with pytest.raises(ValueError, match=r"^'q': not an array of real numbers"):
        model.eval([["a"] * 8], z, zd, zdd)
    with pytest.raises(ValueError, match=r"^params: unknown parameter set 'x'"):
        model.eval(q, z, zd, zdd, params="x")


def test_product_forms_shapes_and_values(model):
    q, z, zd, zdd = good(model, 3)
    with pytest.raises(ValueError, match=r"^'e_z' has 4 entries per state, the model needs 5"):
        model.control_terms(q, z, zd, zdd, e_z=np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"^state 0: 'a' has 3 entries, the model needs 60$"):
        model.control_terms(q, z, zd, zdd, a=np.zeros(3))
    with pytest.raises(ValueError, match=r"^'a' has 2 states \(2-D\), the other inputs have 3"):
        model.control_terms(q, z, zd, zdd, a=np.zeros((2, len(model.param_values))))
    a = np.array(model.param_values)
    a[0] = math.nan
    with pytest.raises(ValueError, match=r"^state 0: 'a'\[0\] = NaN: must be finite$"):
        model.control_terms(q, z, zd, zdd, a=a)
    with pytest.raises(ValueError, match=r"^'u' has 2 entries per state, the model needs 5"):
        model.plant_terms(q, z, np.zeros((3, 2)))
    u = np.zeros((3, len(model.z_names)))
    u[0, 1] = -math.inf
    with pytest.raises(ValueError, match=r"^state 0: 'u'\[1\] = -inf: must be finite$"):
        model.plant_terms(q, z, u)
    with pytest.raises(ValueError, match=r"^state 0: 'a' has 4 entries"):
        model.plant_terms(q, z, np.zeros((3, len(model.z_names))), a=np.zeros(4))
    with pytest.raises(ValueError, match=r"^'a' has 2 states \(2-D\), the other inputs have 3"):
        model.plant_terms(q, z, np.zeros((3, len(model.z_names))),
                          a=np.zeros((2, len(model.param_values))))
    with pytest.raises(ValueError, match=r"^params: unknown parameter set 'minimal'"):
        model.control_terms(q, z, zd, zdd, params="minimal")
    # Empty batches are empty, not errors.
    assert model.control_terms(q[:0], z[:0], zd[:0], zdd[:0])["B_star"].shape == (0, 5, 5)
    assert model.plant_terms(q[:0], z[:0], np.zeros((0, 5))).shape == (0, 5)


def scenario(**changes):
    s = {
        "robot": robot("rtr_2_0.urdf"),
        "algorithms": ["adaptive"],
        "trajectory": {"kind": "circle", "radius": 10.0, "rate": 1.0},
        "arm": {"kind": "constant", "position": [1.5707963267948966, 1.0, 1.5707963267948966]},
        "initial": {"root_pose": [-0.8, -10.4, -0.3],
                    "arm": [1.0707963267948966, 0.7, 2.0707963267948966], "eta": [5.5, 4.5]},
        "dynamic": {"lambda": 2.0, "k0_wheels": 300.0, "k0_arm": 20.0, "gamma": 1.0,
                    "params": "base", "guess_factor": 0.6},
        "simulation": {"t_end": 0.5, "log_interval": 0.1, "integrator": "dormand_prince"},
    }
    for key, value in changes.items():
        table, _, field = key.partition("__")
        if field:
            s[table] = dict(s[table], **{field: value})
        else:
            s[table] = value
    return s


def test_simulate_bad_scenarios(tmp_path):
    with pytest.raises(ValueError, match=r"^no_such\.toml: cannot read file"):
        mm.simulate("no_such.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("robot = 3\n")
    with pytest.raises(ValueError, match=r"bad\.toml: TOML parse error at line 1, column 9 .*invalid type"):
        mm.simulate(str(bad))
    cases = [
        (dict(simulation__rtol=2.0), r"^scenario: simulation\.rtol = 2: must be a number in \(0, 1\)$"),
        (dict(simulation={"t_end": 0.5}), r"^scenario: missing field `integrator`$"),
        (dict(simulation__t_end=math.nan), r"^scenario: simulation\.t_end = NaN: must be a finite number > 0$"),
        (dict(dynamic__gamma=-1.0), r"^scenario: dynamic\.gamma = -1: must be a finite number > 0$"),
        (dict(algorithms=["pid"]), r"^scenario: algorithms: unknown algorithm 'pid'"),
        (dict(trajectory={"kind": "spiral"}), r"^scenario: unknown variant `spiral`"),
        (dict(dynamic__speed=1.0), r"^scenario: unknown field `speed`"),
        (dict(robot="no_such.urdf"), r"no_such\.urdf: cannot read file"),
        (dict(initial__eta=[1.0]), r"^scenario: "),
    ]
    for changes, message in cases:
        with pytest.raises(ValueError, match=message):
            mm.simulate(scenario(**changes), output=tmp_path / "out")
    with pytest.raises(ValueError, match=r"^scenario: simulation\.t_end: object is not a scenario value$"):
        mm.simulate(scenario(simulation__t_end=object()), output=tmp_path / "out")
    with pytest.raises(ValueError, match=r"^scenario: a TOML file's path or a dict, not int$"):
        mm.simulate(3)
    with pytest.raises(ValueError, match=r"^scenario: two runs are named 'adaptive'"):
        mm.simulate(scenario(algorithms=["adaptive", "adaptive"]), output=tmp_path / "out")


@pytest.mark.parametrize("changes", [
    dict(simulation__rtol=2.0), dict(simulation__t_end=math.nan), dict(dynamic__k0_arm=-math.inf),
    dict(algorithms=["pid"]), dict(dynamic__speed=1.0), dict(kinematic={"k0": 0.0}),
    dict(algorithms=["kinematic", "kinematic"]),
])
def test_scenario_messages_are_mm_simulates(mm_bin, tmp_path, changes):
    """The same scenario as a dict and as a TOML file: the same message after the origin."""
    from mobile_manipulators import _toml

    s = scenario(**changes)
    path = tmp_path / "s.toml"
    path.write_text(_toml.dumps(dict(s, output=str(tmp_path / "out"))))
    out = subprocess.run([mm_bin, "simulate", str(path), "--quiet"], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    cli = out.stderr.strip().splitlines()[-1]
    assert cli.startswith(f"error: {path}: ")
    with pytest.raises(ValueError) as e:
        mm.simulate(s, output=tmp_path / "out")
    ours = str(e.value)
    assert ours.startswith("scenario: ")
    # A file's syntax and type errors also give their place in the file (line, column, the
    # line itself); a dict's give the message alone.
    assert cli[len(f"error: {path}: "):].endswith(ours[len("scenario: "):])


def test_eval_messages_are_mm_evals(mm_bin, model, tmp_path):
    """A state of the wrong length: `mm eval`'s message (after its file name)."""
    path = tmp_path / "states.json"
    path.write_text('{"states": [{"q": [0, 0, 0, 0, 0, 0, 0], "z": [0, 0, 0, 0, 0], '
                    '"zd": [0, 0, 0, 0, 0], "zd_dot": [0, 0, 0, 0, 0]}]}')
    out = subprocess.run([mm_bin, "eval", robot("rtr_2_0.urdf"), "--states", str(path)],
                         capture_output=True, text=True)
    assert out.returncode == 2
    with pytest.raises(ValueError) as e:
        model.eval(np.zeros(7), np.zeros(5), np.zeros(5), np.zeros(5))
    assert out.stderr.strip() == f"error: {path}: {e.value}"


def test_non_finite_values_are_found_state_by_state(model):
    """As `mm eval` checks them: state 0's inputs before state 1's."""
    q, z, zd, zdd = good(model, 3)
    q[1, 0] = math.nan
    z[0, 2] = math.inf
    with pytest.raises(ValueError, match=r"^state 0: 'z'\[2\] = inf: must be finite$"):
        model.eval(q, z, zd, zdd)


def test_non_numeric_inputs(model):
    q, z, zd, zdd = good(model)
    for bad, kind in ((q.astype(complex), "complex128"), (q > 0, "bool"), (q.astype(str), "<U")):
        with pytest.raises(ValueError, match=rf"^'q': not an array of real numbers \(dtype {kind}"):
            model.eval(bad, z, zd, zdd)
