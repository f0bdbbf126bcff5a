"""The controllers against MuJoCo (examples/python/mujoco_circle.py): a short run of the
adaptive law on rtr_2_0 and on TIAGo, sampled at 1 kHz on what MuJoCo measures, tracks as in
`mm simulate` (the project's own plant) and writes the same log columns; the guide's and the
README's comparison tables are the comparison files in docs/mujoco/."""

import csv
import importlib.util
import os

import pytest

from conftest import REPO

SCENARIOS = ["circle", "rtr_slow_circle", "tiago_circle", "omni_circle", "mecanum_circle"]


def example(name="mujoco_circle"):
    """examples/python/<name>.py as a module."""
    spec = importlib.util.spec_from_file_location(
        name, os.path.join(REPO, "examples", "python", f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def block(page, name):
    """The text of the results block `name` on `page` (a path under the repository)."""
    with open(os.path.join(REPO, page)) as f:
        text = f.read()
    marker = f"<!-- results:{name} -->\n"
    start = text.index(marker) + len(marker)
    return text[start:text.index(f"<!-- /results:{name} -->")]


def header(path):
    with open(path) as f:
        return next(csv.reader(f))


@pytest.mark.parametrize("scenario", ["rtr_slow_circle", "tiago_circle"])
def test_a_short_run_in_mujoco_tracks_as_in_the_model(scenario, tmp_path):
    """5 s of the adaptive law (the transient: both plants still far from the path): MuJoCo's
    largest platform error over the last 10 % within 25 % of the model's, its arm error at most
    twice the model's (on rtr_2_0 it is lower)."""
    mc = example()
    r = mc.compare(os.path.join(REPO, "scenarios", f"{scenario}.toml"), str(tmp_path),
                   t_end=5.0, runs=["adaptive"])["runs"]["adaptive"]
    assert r["status"] == "ran", r
    assert abs(r["platform_mujoco"] - r["platform_model"]) <= 0.25 * r["platform_model"], r
    assert r["arm_mujoco"] <= 2.0 * r["arm_model"], r
    assert r["slip"] < 1.0, r
    ours = header(tmp_path / "mujoco" / "adaptive.csv")
    assert ours == header(tmp_path / "model" / "adaptive.csv")
    assert {"t", "x", "e_x", "e_z:wheel_right_joint", "V"} <= set(ours)
    assert (tmp_path / "mujoco" / "summary.json").exists()
    assert (tmp_path / "mujoco" / "fig3_e_y.png").exists()


def test_the_comparison_tables_are_the_comparison_files():
    """docs/guide/mujoco.md and the README show what the example wrote into docs/mujoco/
    (rerun it on each scenario and copy comparison.json there to refresh them)."""
    mc = example()
    results = []
    for s in SCENARIOS:
        with open(os.path.join(REPO, "docs", "mujoco", f"{s}.json")) as f:
            import json
            results.append(json.load(f))
    expected = mc.table(results)
    for page in ["docs/guide/mujoco.md", "README.md"]:
        assert block(page, "mujoco") == expected, page


def test_the_identification_table_is_its_file():
    """docs/guide/mujoco.md's identification table is what examples/python/mujoco_identify.py
    wrote into docs/mujoco/identify_tiago.json."""
    import json
    import sys

    sys.path.insert(0, os.path.join(REPO, "examples", "python"))
    import mujoco_identify

    with open(os.path.join(REPO, "docs", "mujoco", "identify_tiago.json")) as f:
        expected = mujoco_identify.table(json.load(f))
    assert block("docs/guide/mujoco.md", "mujoco-identify") == expected


def test_the_mecanum_slip_is_the_rollers_touchdown():
    """5 s of mecanum_circle's adaptive run: the largest slips are those of roller contacts
    under 3 ms old (the next roller touching down), and the contacts 30 ms old or more slip at
    most a fifth as fast, over the run and over its last 10 %."""
    ms = example("mujoco_slip")
    status, samples, rows = ms.contact_ages(
        os.path.join(REPO, "scenarios", "mecanum_circle.toml"), "adaptive", 5.0)
    assert status == "ran"
    for first in (0, int(0.9 * samples)):
        classes = {lo: top for lo, _, _, _, top in ms.by_age(rows, first)}
        young = max(classes[0], classes[1])
        assert classes[30] <= 0.2 * young, classes
        assert young == max(classes.values()), classes


def test_the_slip_table_is_its_file():
    """docs/guide/mujoco.md's slip table is what examples/python/mujoco_slip.py wrote into
    docs/mujoco/slip_mecanum.json."""
    import json

    ms = example("mujoco_slip")
    with open(os.path.join(REPO, "docs", "mujoco", "slip_mecanum.json")) as f:
        expected = ms.table(json.load(f))
    assert block("docs/guide/mujoco.md", "mujoco-slip") == expected
