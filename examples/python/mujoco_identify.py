#!/usr/bin/env python3
"""Identification through a physics engine: TIAGo's arm moved by an `mm excite` excitation
in MuJoCo (the exported model, the platform free on its wheels), the adaptive law tracking it
at 1 kHz, and `Model.identify` fitting the base parameters to what MuJoCo measured. The
exported model has the description's parameters, so the identified base parameters should come
back to the description's; MuJoCo's contacts, its integrator and the base's motion are what
stand between them.

    pip install ./mm-python mujoco
    python examples/python/mujoco_identify.py [-o DIR] [--t-end 30] [--json OUT.json]

Needs `mm` (on PATH, or MM_BIN) for `mm excite` and `mm scenario init`. The measured data: at
every control sample t, q (as MuJoCo measures it), qd (z: the wheel and joint rates) and tau
(the command held over the next period); the accelerations are left to `identify`, which
differentiates the rates through its low-pass filter.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys

import numpy as np

import mobile_manipulators as mm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_circle as mc  # noqa: E402


REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
ROBOT = os.path.join(REPO, "robots", "tiago_no_hand.urdf")
JOINTS = [f"arm_{i}_joint" for i in range(1, 8)]
TIMESTEP = 1e-3


def mm_bin():
    b = os.environ.get("MM_BIN") or shutil.which("mm")
    if b is None:
        sys.exit("needs `mm`: put it on PATH or set MM_BIN")
    return b


def scenario(out, t_end):
    """`mm scenario init` for TIAGo, its arm on the excitation, the adaptive law alone."""
    exe = mm_bin()
    table = os.path.join(out, "excite.csv")
    subprocess.run([exe, "excite", ROBOT, "--joints", ",".join(JOINTS), "--period", "10",
                    "-o", table], check=True, capture_output=True)
    path = os.path.join(out, "scenario.toml")
    subprocess.run([exe, "scenario", "init", ROBOT, "-o", path, "--t-end", str(t_end)],
                   check=True, capture_output=True)
    s, _ = mc.scenario_of(path, None, t_end)
    s.pop("runs", None)
    s["algorithms"] = ["adaptive"]
    s["arm"] = {"kind": "table", "file": table, "position": s["arm"]["position"]}
    s["simulation"]["limits"] = False
    # The arm starts where the excitation does (at rest), not at init's posture.
    with open(table) as f:
        head = f.readline().strip().split(",")
        first = [float(v) for v in f.readline().split(",")]
    arm = list(s["initial"]["arm"])
    names = [n for n in mm.load(ROBOT).q_names if n not in ("x", "y", "theta")][-len(arm):]
    for i, n in enumerate(names):
        if f"q:{n}" in head:
            arm[i] = first[head.index(f"q:{n}")]
    s["initial"]["arm"] = arm
    return s


def measure(model, s):
    """The MuJoCo run's samples as identification data (column name -> array)."""
    t, qs, zs, us = [], [], [], []

    def keep(tk, q, z, u):
        t.append(tk)
        qs.append(q)
        zs.append(z)
        us.append(u.copy())

    _, _, status = mc.run_one(model, s, "adaptive", TIMESTEP, on_sample=keep)
    if status != "ran":
        sys.exit(f"the MuJoCo run failed: {status}")
    qs, zs, us = np.array(qs), np.array(zs), np.array(us)
    data = {"t": np.array(t)}
    data.update({f"q:{n}": qs[:, i] for i, n in enumerate(model.q_names)})
    data.update({f"qd:{n}": zs[:, i] for i, n in enumerate(model.z_names)})
    data.update({f"tau:{n}": us[:, i] for i, n in enumerate(model.u_names)})
    return data


def table(result):
    """The summary as a Markdown table."""
    lines = ["| method | arm base parameters | largest error / largest parameter "
             "| median relative error | arm torque RMSE, description's parameters [N m] "
             "| arm torque RMSE, identified [N m] |",
             "| --- | ---: | ---: | ---: | --- | --- |"]
    for method, r in result["fits"].items():
        fmt = lambda v: ", ".join(f"{x:.1e}" for x in v)
        lines.append(f"| {method} | {r['arm_base_parameters']} | "
                     f"{100 * r['largest_error_relative_to_largest']:.1f} % | "
                     f"{100 * r['median_relative_error']:.1f} % | {fmt(r['arm_rmse_nominal'])} | "
                     f"{fmt(r['arm_rmse_identified'])} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default=os.path.join(REPO, "target", "mujoco-identify"))
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--json", help="write the summary here")
    args = ap.parse_args()
    os.makedirs(args.output, exist_ok=True)
    model = mm.load(ROBOT)
    s = scenario(args.output, args.t_end)
    data = measure(model, s)
    rows = {}
    for method in ("ols", "consistent"):
        r = model.identify(data, method=method)
        joints = r["joints"]
        arm = [i for i, j in enumerate(joints) if j in JOINTS]
        # The base parameters the arm's joints see: those with a regressor column in the arm's
        # rows are not singled out by identify; take the ones named after an arm link.
        names = r["base_names"]
        on_arm = [k for k, n in enumerate(names) if "arm_" in n]
        nominal = np.array(r["base_nominal"])[on_arm]
        ident = np.array(r["base_identified"])[on_arm]
        scale = np.max(np.abs(nominal))
        rows[method] = {
            "arm_base_parameters": len(on_arm),
            "largest_error_relative_to_largest": float(np.max(np.abs(ident - nominal)) / scale),
            "median_relative_error": float(np.median(np.abs(ident - nominal)
                                                     / np.maximum(np.abs(nominal), 1e-3 * scale))),
            "arm_rmse_nominal": [r["rmse_nominal"][i] for i in arm],
            "arm_rmse_identified": [r["rmse_identified"][i] for i in arm],
            "samples": r["samples"],
        }
    result = {"robot": "tiago_no_hand", "t_end": args.t_end, "joints": JOINTS, "fits": rows}
    print(table(result), end="")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
