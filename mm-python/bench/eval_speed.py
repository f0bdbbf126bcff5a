#!/usr/bin/env python3
"""States per second of the Python package's batched `eval` and `control_terms`, against the
`mm eval` command line and against Pinocchio's Python bindings doing the equivalent work, on the
same random states of rtr_2_0 and TIAGo.

    python mm-python/bench/eval_speed.py [--mm target/release/mm] [--json OUT.json]

Pinocchio's step per state (what `eval` returns, and less): crba (M), computeCoriolisMatrix on
a PX-PY-RZ chain root (C), computeGeneralizedGravity (g), one computeJointTorqueRegressor call
(a lower bound on Y_k, which needs three), Gbar and dGbar/dt from the platform's velocity map,
and the reduction products Gbar^T M Gbar, Gbar^T (C Gbar + M dGbar), Gbar^T g, Gbar^T B,
Gbar^T Y with numpy. It is skipped when `import pinocchio` fails.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import mobile_manipulators as mm

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
ROBOTS = [("rtr_2_0", "robots/rtr_2_0.urdf", 20000), ("tiago_no_hand", "robots/tiago_no_hand.urdf", 4000)]


def states(model, k, seed=1):
    rng = np.random.default_rng(seed)
    n, nz = len(model.q_names), len(model.z_names)
    return (rng.uniform(-1.5, 1.5, (k, n)),) + tuple(rng.uniform(-1, 1, (k, nz)) for _ in range(3))


def best_rate(f, k, repeats=5):
    """States per second: the best of `repeats` timed calls over k states."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return k / best


def mm_eval_rate(mm_bin, path, q, z, zd, zdd):
    with tempfile.TemporaryDirectory() as d:
        f = os.path.join(d, "states.json")
        with open(f, "w") as out:
            json.dump({"states": [dict(q=a.tolist(), z=b.tolist(), zd=c.tolist(), zd_dot=e.tolist())
                                  for a, b, c, e in zip(q, z, zd, zdd)]}, out)
        run = lambda: subprocess.run([mm_bin, "eval", path, "--states", f], check=True,
                                     stdout=subprocess.DEVNULL)
        return best_rate(run, len(q), repeats=3)


class PinocchioStep:
    """The equivalent work with Pinocchio's Python bindings (see the module docstring)."""

    def __init__(self, pin, model, urdf):
        info = model.inspect()
        self.pin = pin
        arm = pin.buildModelFromUrdf(urdf, pin.JointModelRZ())
        locks = {l["joint"]: l["value"] for l in info["locked_joints"]}
        if locks:
            ref = pin.neutral(arm)
            ids = []
            for name, value in locks.items():
                jid = arm.getJointId(name)
                if jid < arm.njoints:
                    j = arm.joints[jid]
                    if j.nq == 2:
                        ref[j.idx_q:j.idx_q + 2] = [np.cos(value), np.sin(value)]
                    else:
                        ref[j.idx_q] = value
                    ids.append(jid)
            arm = pin.buildReducedModel(arm, ids, ref)
        base = pin.Model()
        jx = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "root_x")
        fjx = base.addJointFrame(jx)
        base.appendBodyToJoint(jx, pin.Inertia.Zero(), pin.SE3.Identity())
        base.addBodyFrame("root_x_body", jx, pin.SE3.Identity(), fjx)
        jy = base.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "root_y")
        fjy = base.addJointFrame(jy)
        base.appendBodyToJoint(jy, pin.Inertia.Zero(), pin.SE3.Identity())
        fy = base.addBodyFrame("root_y_body", jy, pin.SE3.Identity(), fjy)
        self.m = pin.appendModel(base, arm, fy, pin.SE3.Identity())
        self.m.gravity.linear = np.array([0.0, 0.0, -9.81])
        self.d = self.m.createData()
        names = ["root_x", "root_y", "root_joint"] + model.q_names[3:]
        self.joints = [self.m.joints[self.m.getJointId(n)] for n in names]
        self.vidx = [j.idx_v for j in self.joints]
        self.vm = np.array(info["platform_velocity_map"])
        self.nz = len(model.z_names)
        nv = self.m.nv
        self.B = np.zeros((nv, self.nz))
        for i in range(self.nz):
            self.B[self.vidx[3 + i], i] = 1.0

    def config(self, q):
        qp = self.pin.neutral(self.m)
        for j, v in zip(self.joints, q):
            if j.nq == 2:
                qp[j.idx_q:j.idx_q + 2] = [np.cos(v), np.sin(v)]
            else:
                qp[j.idx_q] = v
        return qp

    def step(self, qp, theta, z):
        pin, m, d, vm, nz = self.pin, self.m, self.d, self.vm, self.nz
        c, s = np.cos(theta), np.sin(theta)
        G = np.zeros((m.nv, nz))
        dG = np.zeros((m.nv, nz))
        thdot = vm[2] @ z[:2]
        G[self.vidx[0], :2] = c * vm[0] - s * vm[1]
        G[self.vidx[1], :2] = s * vm[0] + c * vm[1]
        G[self.vidx[2], :2] = vm[2]
        dG[self.vidx[0], :2] = thdot * (-s * vm[0] - c * vm[1])
        dG[self.vidx[1], :2] = thdot * (c * vm[0] - s * vm[1])
        for i in range(nz):
            G[self.vidx[3 + i], i] = 1.0
        v = G @ z
        M = pin.crba(m, d, qp)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(m, d, qp, v)
        g = pin.computeGeneralizedGravity(m, d, qp)
        Y = pin.computeJointTorqueRegressor(m, d, qp, v, np.zeros(m.nv))
        Gt = G.T
        return Gt @ M @ G, Gt @ (C @ G + M @ dG), Gt @ g, Gt @ self.B, Gt @ Y


def table(rows):
    """The guide's table (docs/guide/python.md) (markdown) of benchmark rows."""
    out = ["| robot | N | `eval` | `control_terms` | `mm eval` | Pinocchio (Python) | `eval` / Pinocchio |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        p = r.get("pinocchio")
        ratio = f"{r['eval'] / p:.1f}x" if p else "-"
        out.append(f"| {r['robot']} | {r['N']} | {r['eval']:,.0f} | {r['control_terms']:,.0f} | "
                   f"{r['mm_eval']:,.0f} | {f'{p:,.0f}' if p else '-'} | {ratio} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser()
    default_mm = os.path.join(REPO, "target", "release", "mm")
    ap.add_argument("--mm", default=default_mm if os.path.exists(default_mm)
                    else os.path.join(REPO, "target", "debug", "mm"))
    ap.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args()
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    rows = []
    for name, rel, k in ROBOTS:
        path = os.path.join(REPO, rel)
        model = mm.load(path)
        q, z, zd, zdd = states(model, k)
        row = {"robot": name, "N": len(model.q_names), "states": k, "compiled": model.compiled,
               "eval": best_rate(lambda: model.eval(q, z, zd, zdd), k),
               "control_terms": best_rate(lambda: model.control_terms(q, z, zd, zdd), k)}
        sub = slice(0, min(k, 2000))
        row["mm_eval"] = mm_eval_rate(args.mm, path, q[sub], z[sub], zd[sub], zdd[sub])
        if pin is not None:
            p = PinocchioStep(pin, model, path)
            kk = min(k, 2000)
            cfgs = [p.config(qi) for qi in q[:kk]]
            row["pinocchio"] = best_rate(
                lambda: [p.step(cfgs[i], q[i, 2], z[i]) for i in range(kk)], kk, repeats=3)
        rows.append(row)
    print(f"states per second ({os.cpu_count()} cores; `mm eval`: {args.mm})")
    print(table(rows), end="")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
