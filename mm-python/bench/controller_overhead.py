#!/usr/bin/env python3
"""The cost of calling a controller from Python: `mm.Controller.update(t, q, z, out=...)` in a
Python loop against the same controller's `update` looped in Rust, on rtr_2_0 (compiled in)
and TIAGo (evaluated from the generator's tapes), both with the adaptive law sampled at 1 kHz
on their circle scenarios. The difference is the Python call's overhead: argument conversion,
the measurement checks, and the crossing into Rust.

    python mm-python/bench/controller_overhead.py [--json OUT.json]

Each figure is the best of five timings of 20,000 updates, in microseconds per update.
"""

import argparse
import json
import os
import time

import numpy as np

import mobile_manipulators as mm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
ROBOTS = [("rtr_2_0", "robots/rtr_2_0.urdf", "scenarios/circle.toml", "adaptive"),
          ("tiago_no_hand", "robots/tiago_no_hand.urdf", "scenarios/tiago_circle.toml",
           "adaptive")]
N = 20000
H = 1e-3


def measure(name, robot, scenario, run):
    model = mm.load(os.path.join(REPO, robot))
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.1, 0.1, len(model.q_names))
    z = rng.uniform(-0.1, 0.1, len(model.z_names))
    best_py, best_rust = float("inf"), float("inf")
    for _ in range(5):
        ctl = mm.Controller(model, os.path.join(REPO, scenario), run=run)
        out = np.empty(len(model.u_names))
        t0 = time.perf_counter()
        for i in range(N):
            ctl.update(i * H, q, z, out=out)
        best_py = min(best_py, time.perf_counter() - t0)
        ctl = mm.Controller(model, os.path.join(REPO, scenario), run=run)
        best_rust = min(best_rust, ctl._c._time_updates(0.0, H, q, z, N))
    py, rust = 1e6 * best_py / N, 1e6 * best_rust / N
    return {"robot": name, "n": len(model.q_names), "python_us": py, "rust_us": rust,
            "overhead_us": py - rust}


def table(rows):
    lines = ["| robot | N | `update` from Python [µs] | `update` in Rust [µs] | overhead [µs] |",
             "| --- | ---: | ---: | ---: | ---: |"]
    for r in rows:
        lines.append(f"| {r['robot']} | {r['n']} | {r['python_us']:.2f} | {r['rust_us']:.2f} | "
                     f"{r['overhead_us']:.2f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the measurements here")
    args = ap.parse_args()
    rows = [measure(*r) for r in ROBOTS]
    print(table(rows), end="")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
