#!/usr/bin/env python3
"""Checks that the Pinocchio peer and the generated model compute the same step (stdlib only).

    compare_with_mm.py states  PEER_JSON              > states.json   (input for `mm eval`)
    compare_with_mm.py compare PEER_JSON MM_EVAL_JSON                 (exit 1 on a mismatch)

PEER_JSON is written by `pinocchio_step --json FILE`; MM_EVAL_JSON by
`mm eval robots/rtr_2_0.urdf --states states.json`. Compared: Gbar, Q*, C*, D*, B* and
Y_k a = Q* zd_dot + C* zd + D* (a: each side's own standard parameters of the same robot).
"""
import json
import sys

TOL = 1e-10  # relative: max|a - b| / max(1, max|b|)


def flat(m):
    return [x for row in m for x in row] if m and isinstance(m[0], list) else list(m)


def rel(a, b):
    a, b = flat(a), flat(b)
    assert len(a) == len(b), (len(a), len(b))
    return max(abs(x - y) for x, y in zip(a, b)) / max(1.0, max(abs(y) for y in b))


def main(argv):
    if len(argv) == 3 and argv[1] == "states":
        p = json.load(open(argv[2]))
        st = {k: p[k][0] for k in ("q", "z", "zd", "zd_dot")}
        json.dump({"states": [st]}, sys.stdout)
        print()
        return 0
    if len(argv) == 4 and argv[1] == "compare":
        p = json.load(open(argv[2]))
        e = json.load(open(argv[3]))
        ev = e["evaluations"][0]
        a = e["param_values"]
        yk_a = [sum(y * x for y, x in zip(row, a)) for row in ev["Y_k"]]
        pairs = [
            ("Gbar", p["G"], ev["G"]),
            ("Q*", p["Q_star"], ev["Q_star"]),
            ("C*", p["C_star"], ev["C_star"]),
            ("D*", p["D_star"][0], ev["D_star"]),
            ("B*", p["B_star"], ev["B_star"]),
            ("Y_k a", p["Yk_pi"][0], yk_a),
        ]
        bad = False
        for name, x, y in pairs:
            r = rel(x, y)
            bad |= not r <= TOL
            print("%-6s relative difference %.2e  %s" % (name, r, "ok" if r <= TOL else "MISMATCH"))
        return 1 if bad else 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
