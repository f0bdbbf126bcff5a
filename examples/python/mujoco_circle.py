#!/usr/bin/env python3
"""A scenario's controllers against MuJoCo: the robot exported by `Model.to_mjcf()` (the
platform a free body on wheels in contact with a ground plane), MuJoCo stepping it, and the
project's controllers (`mm.Controller`) sampled at the scenario's control rate on what MuJoCo
measures. The same scenario also runs in `mm simulate` (the project's own plant), and the two
are compared.

    pip install ./mm-python mujoco
    python examples/python/mujoco_circle.py scenarios/tiago_circle.toml [--t-end 20] [-o DIR]
    python examples/python/mujoco_circle.py robots/omni_3_0.json     # via `mm scenario init`

What is measured, at each control sample:
- q: the platform's root frame (x, y from MuJoCo's free joint, theta the yaw of its
  quaternion, unwrapped), the wheel angles and the joint positions (MuJoCo's hinges and slides);
- z: the drive wheels' joint rates (as encoders measure them, whether or not the wheel slips)
  and the joint rates.

The command is held over the sample period (several MuJoCo steps). A torque command drives
MuJoCo's motors; the kinematic law's rate command drives velocity actuators (kv = 1000/s times
each joint's entry of Q* at the start). Where the scenario turns the description's limits off,
the motors' control ranges are off too. A scenario under continuous timing is run sampled, at
1 kHz unless `--rate` says otherwise, in both plants.

Written to DIR (default target/mujoco/<scenario>): `mujoco/` (each run's CSV log with the
columns of `mm simulate`, the figures, summary.json), `model/` (the same scenario in
`mm simulate`), and `comparison.json`: per run the largest errors over the last 10 % in both
plants, the peak |u| in both, and the slip (the largest speed, along the ground, of a wheel's
or roller's material point at its contact with the ground, over the run; casters slide by
design and are not counted).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

import mobile_manipulators as mm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# A platform tilted further than this (rad) has tipped over: the run stops.
TIP_OVER = 0.5

# The velocity actuators' gain per unit of each joint's Q* entry, 1/s.
KV_RATE = 1000.0

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


def scenario_of(path, rate, t_end):
    """The scenario as a dict, paths absolute, sampled at its control rate (or `rate`)."""
    if not path.endswith(".toml"):
        mm_bin = os.environ.get("MM_BIN") or shutil.which("mm")
        if mm_bin is None:
            sys.exit("a robot description needs `mm scenario init`: put `mm` on PATH or set "
                     "MM_BIN, or give a scenario file")
        out = os.path.join(tempfile.mkdtemp(prefix="mm-mujoco-"), "scenario.toml")
        subprocess.run([mm_bin, "scenario", "init", path, "-o", out], check=True)
        path = out
    with open(path, "rb") as f:
        s = tomllib.load(f)
    here = os.path.dirname(os.path.abspath(path))
    s["robot"] = os.path.normpath(os.path.join(here, s["robot"]))
    sim = s["simulation"]
    if sim.get("timing") == "continuous":
        sim.pop("timing")
        for k in ("rtol", "atol", "max_step"):
            sim.pop(k, None)
    sim["control_rate"] = rate or sim.get("control_rate", 1000.0)
    sim["integrator"] = "rk4"
    sim["dt"] = 1.0 / sim["control_rate"]
    if t_end is not None:
        sim["t_end"] = t_end
        for r in s.get("runs", []):
            r.pop("t_end", None)
    return s, os.path.splitext(os.path.basename(path))[0]


def run_names(s):
    if "runs" in s:
        return [r["name"] for r in s["runs"]]
    return list(s["algorithms"])


def run_t_end(s, name):
    for r in s.get("runs", []):
        if r["name"] == name and "t_end" in r:
            return r["t_end"]
    return s["simulation"]["t_end"]


class Plant:
    """The exported model in MuJoCo, with the maps between MuJoCo's state and the model's q, z."""

    def __init__(self, model, s, velocity, timestep):
        xml = model.to_mjcf(timestep=timestep)
        if velocity:
            xml = self.velocity_actuators(model, s, xml)
        self.mj = mujoco.MjModel.from_xml_string(xml)
        if not s["simulation"].get("limits", True):
            self.mj.actuator_ctrllimited[:] = 0
            self.mj.actuator_forcelimited[:] = 0
        self.d = mujoco.MjData(self.mj)
        def joint(n):
            i = mujoco.mj_name2id(self.mj, mujoco.mjtObj.mjOBJ_JOINT, n)
            if i < 0:
                raise ValueError(f"joint '{n}' is not in the exported MuJoCo model")
            return i

        self.mobile = model.q_names[:3] == ["x", "y", "theta"]
        rest = model.q_names[3:] if self.mobile else model.q_names
        self.q_adr = [self.mj.jnt_qposadr[joint(n)] for n in rest]
        self.z_adr = [self.mj.jnt_dofadr[joint(n)] for n in model.z_names]
        self.qd_adr = [self.mj.jnt_dofadr[joint(n)] for n in rest]
        self.ground = mujoco.mj_name2id(self.mj, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        self.theta = 0.0
        self.jacp = np.zeros((3, self.mj.nv))

    @staticmethod
    def velocity_actuators(model, s, xml):
        """Motors replaced by velocity actuators, kv = KV_RATE times the joint's Q* entry (for
        a wheel whose rate is not in z, the largest wheel entry), within the motor's effort
        limit as a force range."""
        q0, z0 = initial_state(model, s)
        e = model.eval(q0, z0, z0, z0)
        diag = dict(zip(model.z_names, np.diag(e["Q_star"])))
        wheels = model.inspect()["drive_wheels"] or []
        wheel = max((diag[n] for n in wheels if n in diag), default=1.0)
        for n in model.u_names:
            kv = float(KV_RATE * diag.get(n, wheel))
            start = xml.index(f'<motor name="{n}" ')
            end = xml.index("/>", start) + 2
            motor = xml[start:end]
            limit = ""
            if 'ctrlrange="' in motor:
                lo_hi = motor.split('ctrlrange="')[1].split('"')[0]
                limit = f' forcerange="{lo_hi}"'
            xml = (xml[:start] + f'<velocity name="{n}" joint="{n}" kv="{kv!r}"{limit}/>'
                   + xml[end:])
        return xml

    def start(self, model, s):
        q0, z0 = initial_state(model, s)
        d = self.d
        d.qpos[:] = self.mj.qpos0
        d.qvel[:] = 0.0
        qdot = model.eval(q0, z0, z0, z0)["G"] @ z0
        if self.mobile:
            x, y, th = q0[:3]
            d.qpos[0:2] = (x, y)
            d.qpos[3:7] = (math.cos(th / 2), 0.0, 0.0, math.sin(th / 2))
            d.qvel[0:2] = qdot[0:2]
            d.qvel[5] = qdot[2]
            self.theta = th
        off = 3 if self.mobile else 0
        d.qpos[self.q_adr] = q0[off:]
        d.qvel[self.qd_adr] = qdot[off:]
        mujoco.mj_forward(self.mj, d)

    def measure(self):
        d = self.d
        parts = []
        if self.mobile:
            w, x, y, z = d.qpos[3:7]
            yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            self.theta += (yaw - self.theta + math.pi) % (2 * math.pi) - math.pi
            parts.append([d.qpos[0], d.qpos[1], self.theta])
        parts.append(d.qpos[self.q_adr])
        return np.concatenate(parts), d.qvel[self.z_adr].copy()

    def tilt(self):
        """The angle between the platform's z axis and the vertical, rad."""
        if not self.mobile:
            return 0.0
        w, x, y, z = self.d.qpos[3:7]
        return math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))

    def contact_slips(self):
        """(geom id, ground-plane speed of the material point at the contact) for each
        contact of a wheel or roller with the ground (casters, condim 1, excepted)."""
        m, d, out = self.mj, self.d, []
        for c in d.contact[: d.ncon]:
            other = c.geom2 if c.geom1 == self.ground else c.geom1
            if m.geom_condim[other] == 1:
                continue
            mujoco.mj_jac(m, d, self.jacp, None, c.pos, m.geom_bodyid[other])
            v = self.jacp @ d.qvel
            out.append((int(other), math.hypot(v[0], v[1])))
        return out


def initial_state(model, s):
    ini = s["initial"]
    q = np.zeros(len(model.q_names))
    z = np.zeros(len(model.z_names))
    mobile = model.q_names[:3] == ["x", "y", "theta"]
    if mobile:
        q[:3] = ini["root_pose"]
    # q is (pose, wheel angles, arm joints): the arm's entries come last.
    if ini["arm"]:
        q[-len(ini["arm"]):] = ini["arm"]
    eta = ini.get("eta", [])
    z[: len(eta)] = eta
    return q, z


def substeps_of(rate, timestep):
    """MuJoCo steps per control period: the period must be a whole number of time steps, so
    that the plant's clock and the controller's agree."""
    n = round(1.0 / (rate * timestep))
    if n < 1 or abs(n * rate * timestep - 1.0) > 1e-9:
        raise ValueError(f"the control period 1/{rate:g} s is not a whole number of MuJoCo "
                         f"time steps of {timestep:g} s")
    return n


BAD = [mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
       mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADCTRL]


def step(plant, u, substeps):
    """Holds `u` over one control period; False when MuJoCo went unstable (it then resets
    the state or zeroes the controls and carries on, which must not pass as a run)."""
    if not np.all(np.isfinite(u)):
        return False
    plant.d.ctrl[:] = u
    for _ in range(substeps):
        mujoco.mj_step(plant.mj, plant.d)
    return all(plant.d.warning[w].number == 0 for w in BAD)


def run_one(model, s, name, timestep, on_sample=None, on_contacts=None):
    """Run `name` of scenario `s` against MuJoCo: the controller, its slip figures (over the
    run, over its last 10 %) and how the run ended. `on_sample(t, q, z, u)` sees every
    sample's measurement and command, `on_contacts(k, slips)` every sample's rolling contacts
    (`Plant.contact_slips`)."""
    ctl = mm.Controller(model, s, run=name)
    plant = Plant(model, s, ctl.command_kind == "velocity", timestep)
    rate = s["simulation"]["control_rate"]
    substeps = substeps_of(rate, timestep)
    steps = int(round(run_t_end(s, name) * rate))
    every = max(1, int(round(s["simulation"]["log_interval"] * rate)))
    plant.start(model, s)
    u = np.zeros(len(model.u_names))
    slip, slip_tail = 0.0, 0.0
    status = "ran"
    for k in range(steps + 1):
        t = k / rate
        q, z = plant.measure()
        if plant.tilt() > TIP_OVER:
            status = f"tipped over at t = {t:.3f} s"
            break
        try:
            ctl.update(t, q, z, out=u)
        except mm.ControllerFault as e:
            status = f"fault at t = {t:.3f} s: {e}"
            break
        if on_sample is not None:
            on_sample(t, q, z, u)
        if k % every == 0 or k == steps:
            try:
                ctl.record()
            except mm.ControllerFault as e:
                status = f"fault at t = {t:.3f} s: {e}"
                break
        slips = plant.contact_slips()
        if on_contacts is not None:
            on_contacts(k, slips)
        v = max((sp for _, sp in slips), default=0.0)
        slip = max(slip, v)
        if k >= 0.9 * steps:
            slip_tail = max(slip_tail, v)
        if k == steps:
            break
        if not step(plant, u, substeps):
            status = f"MuJoCo diverged at t = {t:.3f} s"
            break
    return ctl, (slip, slip_tail), status


def table(results):
    """The comparison of several scenarios' results (comparison.json), as a Markdown table."""
    lines = ["| scenario | run | platform, MuJoCo | platform, model | arm, MuJoCo | arm, model "
             "| peak \\|u\\|, MuJoCo | peak \\|u\\|, model | slip, run [m/s] "
             "| slip, last 10 % [m/s] | MuJoCo run |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for res in results:
        for name, r in res["runs"].items():
            ran = r["status"] == "ran"
            mj = (lambda v: f"{v:.1e}") if ran else (lambda v: "-")
            cells = [res["scenario"], name, mj(r["platform_mujoco"]),
                     f"{r['platform_model']:.1e}", mj(r["arm_mujoco"]), f"{r['arm_model']:.1e}",
                     f"{r['peak_u_mujoco']:.1f}", f"{r['peak_u_model']:.1f}", f"{r['slip']:.2g}",
                     f"{r['slip_last_10pct']:.2g}" if ran else "-", r["status"]]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def compare(scenario, out, t_end=None, rate=None, timestep=1e-3, runs=None):
    """Runs a scenario's runs (or those named) against MuJoCo and in `mm simulate`, writes both
    into `out` with comparison.json, and returns the comparison."""
    s, stem = scenario_of(scenario, rate, t_end)
    names = runs or run_names(s)
    if "runs" in s:
        s["runs"] = [r for r in s["runs"] if r["name"] in names]
    else:
        s["algorithms"] = [a for a in s["algorithms"] if a in names]
    model = mm.load(s["robot"])
    start = time.perf_counter()
    done = [run_one(model, s, n, timestep) for n in names]
    wall = time.perf_counter() - start
    ours = mm.write_logs([c for c, _, _ in done], os.path.join(out, "mujoco"), wall)
    theirs = mm.simulate({**s, "output": os.path.join(out, "model")})["summary"]
    mobile = model.q_names[:3] == ["x", "y", "theta"]
    rows = {}
    for (ctl, (slip, slip_tail), status), name in zip(done, names):
        a, b = ours["algorithms"][name], theirs["algorithms"][name]
        ea, eb = a["max_abs_error_last_10pct"], b["max_abs_error_last_10pct"]
        rows[name] = {
            "algorithm": ctl.algorithm,
            "platform_mujoco": max(ea["x"], ea["y"], ea["theta"]) if mobile else 0.0,
            "platform_model": max(eb["x"], eb["y"], eb["theta"]) if mobile else 0.0,
            "arm_mujoco": max(ea["arm"], default=0.0),
            "arm_model": max(eb["arm"], default=0.0),
            "peak_u_mujoco": max(a["max_abs_torque"]),
            "peak_u_model": max(b["max_abs_torque"]),
            "slip": slip,
            "slip_last_10pct": slip_tail,
            "t_end": a["t_end"],
            "status": status,
        }
    result = {"scenario": stem, "robot": model.name, "timestep": timestep,
              "control_rate": s["simulation"]["control_rate"], "runs": rows}
    with open(os.path.join(out, "comparison.json"), "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="a scenario (.toml) or a robot description")
    ap.add_argument("-o", "--output", help="output directory")
    ap.add_argument("--t-end", type=float, help="simulated time of every run, s")
    ap.add_argument("--rate", type=float, help="control rate, Hz (default: the scenario's)")
    ap.add_argument("--timestep", type=float, default=1e-3, help="MuJoCo's time step, s")
    ap.add_argument("--runs", nargs="*", help="the runs to do (default: all)")
    ap.add_argument("--table", nargs="*", metavar="JSON",
                    help="print the Markdown table of these comparison.json files and stop")
    args = ap.parse_args()
    if args.table is not None:
        results = []
        for f in [args.scenario] + args.table:
            with open(f) as fh:
                results.append(json.load(fh))
        print(table(results), end="")
        return
    stem = os.path.splitext(os.path.basename(args.scenario))[0]
    out = args.output or os.path.join(REPO, "target", "mujoco", stem)
    result = compare(args.scenario, out, args.t_end, args.rate, args.timestep, args.runs)
    print(f"{result['scenario']}: MuJoCo time step {args.timestep} s, control at "
          f"{result['control_rate']:g} Hz; largest |error| over the last 10 %")
    print(f"{'run':<22} {'platform MuJoCo':>15} {'model':>9} {'arm MuJoCo':>11} {'model':>9} "
          f"{'max|u| MuJoCo':>13} {'model':>9} {'slip m/s':>9} {'(last 10 %)':>11}")
    for n, r in result["runs"].items():
        print(f"{n:<22} {r['platform_mujoco']:>15.2e} {r['platform_model']:>9.2e} "
              f"{r['arm_mujoco']:>11.2e} {r['arm_model']:>9.2e} {r['peak_u_mujoco']:>13.3f} "
              f"{r['peak_u_model']:>9.3f} {r['slip']:>9.2e} {r['slip_last_10pct']:>11.2e}"
              + ("" if r["status"] == "ran" else f"  {r['status']}"))
    print(f"outputs in {out}")


if __name__ == "__main__":
    main()
