#!/usr/bin/env python3
"""Where the rollers slip: a scenario's run against MuJoCo (examples/python/mujoco_circle.py),
each rolling contact's slip (the ground-plane speed of the material point at the contact)
sorted by how long that roller or tyre has been touching the ground.

    python examples/python/mujoco_slip.py scenarios/mecanum_circle.toml [--run adaptive]
        [--t-end 60] [--json out.json]

Over the last 10 % of the run (and over the whole run), per age class of the contacts
(milliseconds since that geometry's contact began): the number of contact samples, the median
and the largest slip. A roller's contact begins when the rim's next roller touches down; if the
largest slips are those of contacts a few milliseconds old, the slip is the changeover's.
"""

import argparse
import importlib.util
import json
import os

import numpy as np

import mobile_manipulators as mm

HERE = os.path.dirname(os.path.abspath(__file__))
_spec = importlib.util.spec_from_file_location("mujoco_circle",
                                               os.path.join(HERE, "mujoco_circle.py"))
mc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mc)

# Age classes, ms since the contact began: [lo, hi).
AGES = [(0, 1), (1, 3), (3, 10), (10, 30), (30, None)]


def contact_ages(scenario, run="adaptive", t_end=None, timestep=1e-3):
    """Runs `run` of `scenario` in MuJoCo; returns its status, its number of control samples
    and, per rolling contact and sample, (sample index, ms since the contact began, slip in
    m/s). A geometry touching the ground at several points (a tyre's cylinder touches at its
    two edges) counts once per sample, with its fastest point."""
    s, _ = mc.scenario_of(scenario, None, t_end)
    model = mm.load(s["robot"])
    rate = s["simulation"]["control_rate"]
    began, rows = {}, []

    def on_contacts(k, slips):
        fastest = {}
        for g, v in slips:
            fastest[g] = max(v, fastest.get(g, 0.0))
        for g in list(began):
            if g not in fastest:
                del began[g]
        for g, v in fastest.items():
            began.setdefault(g, k)
            rows.append((k, (k - began[g]) * 1000.0 / rate, v))

    _, _, status = mc.run_one(model, s, run, timestep, on_contacts=on_contacts)
    samples = int(round(mc.run_t_end(s, run) * rate)) + 1
    return status, samples, np.array(rows).reshape(-1, 3)


def by_age(rows, first=0):
    """Per age class: (lo, hi, count, median slip, largest slip) over samples >= first."""
    rows = rows[rows[:, 0] >= first]
    ms = rows[:, 1]
    out = []
    for lo, hi in AGES:
        m = (ms >= lo) & (ms < (hi if hi is not None else np.inf))
        if m.any():
            out.append((lo, hi, int(m.sum()), float(np.median(rows[m, 2])),
                        float(rows[m, 2].max())))
    return out


def table(result):
    """The classes of the last 10 % and of the whole run as a Markdown table."""
    lines = ["| ms since the contact began | contact samples, last 10 % | median slip [m/s] "
             "| largest slip [m/s] | contact samples, run | median slip [m/s] "
             "| largest slip [m/s] |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    whole_by_lo = {c[0]: c for c in result["run_all"]}
    for tail in result["last_10pct"]:
        lo, hi = tail[0], tail[1]
        whole = whole_by_lo[lo]
        span = f"{lo} to {hi}" if hi is not None else f"{lo} and more"
        lines.append(f"| {span} | {tail[2]} | {tail[3]:.4f} | {tail[4]:.3f} | {whole[2]} "
                     f"| {whole[3]:.4f} | {whole[4]:.3f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--run", default="adaptive")
    ap.add_argument("--t-end", type=float)
    ap.add_argument("--json", help="write the classes to this file")
    args = ap.parse_args()
    status, samples, rows = contact_ages(args.scenario, args.run, args.t_end)
    result = {"scenario": args.scenario, "run": args.run, "status": status,
              "last_10pct": by_age(rows, int(0.9 * samples)), "run_all": by_age(rows)}
    print(f"{args.scenario} {args.run}: {status}")
    for what in ("last_10pct", "run_all"):
        print(f"{what}: ms since touchdown, contact samples, median slip, largest slip [m/s]")
        for lo, hi, n, med, top in result[what]:
            print(f"  [{lo}, {hi if hi is not None else 'end'}) {n:>7} {med:10.4f} {top:8.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
