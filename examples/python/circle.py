#!/usr/bin/env python3
"""The paper's circle study from Python: runs scenarios/circle.toml (the adaptive law, exact
linearization, the kinematic law alone, and the adaptive law from small gains), prints the
largest errors over the last 10 % of each run, and plots Figure 3 (e_y against time) with
matplotlib if it is installed.

    pip install ./mm-python matplotlib
    python examples/python/circle.py            # writes target/circle-scenario/fig3_py.png
"""

import os
import sys

import numpy as np

import mobile_manipulators as mm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    result = mm.simulate(os.path.join(REPO, "scenarios", "circle.toml"))
    print(f"{'run':<22} {'t_end':>7} {'|e_x|':>9} {'|e_y|':>9} {'|e_theta|':>9}  (last 10 %)")
    for name, s in result["summary"]["algorithms"].items():
        f = s["max_abs_error_last_10pct"]
        print(f"{name:<22} {s['t_end']:>7} {f['x']:>9.2e} {f['y']:>9.2e} {f['theta']:>9.2e}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure", file=sys.stderr)
        return
    fig, (lin, log) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    labels = {"adaptive": "a) adaptive", "exact_linearization": "b) exact linearization",
              "kinematic": "c) kinematic only"}
    for name, label in labels.items():
        run = result["algorithms"][name]
        keep = run["t"] <= 20.0
        lin.plot(run["t"][keep], run["e_y"][keep], label=label)
        log.semilogy(run["t"][keep], np.abs(run["e_y"][keep]) + 1e-16, label=label)
    lin.set_ylabel("e_y (m)")
    log.set_ylabel("|e_y| (m)")
    log.set_xlabel("t (s)")
    lin.legend()
    lin.set_title("Figure 3: lateral tracking error")
    out = os.path.join(result["output"], "fig3_py.png")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
