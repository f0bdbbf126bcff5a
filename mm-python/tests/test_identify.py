"""Identification from Python: `Model.identify` on a dict of arrays (or a DataFrame) with the
CSV's column names gives the numbers `mm identify --json` gives on the same data written as a
file; `Model.validate` checks a written description; errors are ValueError with the command
line's message."""

import csv
import json
import os
import subprocess

import numpy as np
import pytest

import mobile_manipulators as mm
from conftest import robot
from test_controller import scenario


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """2 s of the adaptive law on rtr_2_0, written as measured data with torque noise."""
    out = tmp_path_factory.mktemp("identify")
    s = scenario("rtr_2_0.urdf", 2.0, out, ["adaptive"], {"measured": {"tau_std": 0.01}})
    mm.simulate(s)
    path = out / "adaptive.measured.csv"
    with open(path) as f:
        rows = list(csv.reader(f))
    data = {name: np.array([float(r[j]) for r in rows[1:]]) for j, name in enumerate(rows[0])}
    return path, data


@pytest.mark.parametrize("method", ["ols", "wls", "consistent"])
def test_identify_gives_the_command_lines_numbers(measured, method, mm_bin):
    path, data = measured
    model = mm.load(robot("rtr_2_0.urdf"))
    ours = model.identify(data, method=method)
    r = subprocess.run([mm_bin, "identify", robot("rtr_2_0.urdf"), "--data", str(path),
                        "--method", method, "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert ours == json.loads(r.stdout)
    assert ours["base_names"] == model.base_param_names


def test_a_data_frame_and_validate(measured, tmp_path):
    path, data = measured

    class Frame:
        """The two things identify reads of a DataFrame: its columns, and a column by name."""

        def __init__(self, d):
            self.d = d
            self.columns = list(d)

        def __getitem__(self, k):
            return self.d[k]

    model = mm.load(robot("rtr_2_0.urdf"))
    fit = model.identify(Frame(data), method="consistent", output=tmp_path / "identified.json")
    assert fit == model.identify(data, method="consistent")
    check = model.validate(data, tmp_path / "identified.json")
    assert np.allclose(check["rmse_identified"], fit["rmse_identified"], rtol=1e-9)


def test_errors_are_the_command_lines(measured, mm_bin, tmp_path):
    path, data = measured
    model = mm.load(robot("rtr_2_0.urdf"))
    cut = {k: v for k, v in data.items() if not k.startswith("tau:")}
    with open(tmp_path / "cut.csv", "w") as f:
        f.write(",".join(cut) + "\n")
        for row in zip(*cut.values()):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    r = subprocess.run([mm_bin, "identify", robot("rtr_2_0.urdf"), "--data",
                        str(tmp_path / "cut.csv")], capture_output=True, text=True)
    assert r.returncode == 2
    cli = r.stderr.strip().removeprefix("error: ").replace(str(tmp_path / "cut.csv"), "data")
    with pytest.raises(ValueError) as e:
        model.identify(cut)
    assert str(e.value) == cli
    with pytest.raises(ValueError, match="method: unknown method 'lsq' \\(ols, wls, consistent\\)"):
        model.identify(data, method="lsq")
    with pytest.raises(ValueError, match="every column a 1-D array of the same length"):
        model.identify({"t": np.zeros(3), "q:x": np.zeros(4)})
    with pytest.raises(ValueError, match="a pandas DataFrame or a dict of arrays"):
        model.identify([1, 2, 3])
