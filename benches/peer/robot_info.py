#!/usr/bin/env python3
"""Writes the peer's robot file for a description: what `mm inspect --json` derived (the URDF,
the coordinates, the locked joints with their values, the platform's velocity map), as plain
text for pinocchio_step.cpp:

    urdf <path>
    q <name> <name> ...               x y theta, the two drive wheels, the manipulator joints
    vm <vx1> <vx2> <vy1> <vy2> <w1> <w2>
    lock <name> <value>               one line per locked joint

    python3 benches/peer/robot_info.py robots/tiago_no_hand.urdf [--mm target/release/mm] > info.txt
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("robot")
    ap.add_argument("--mm", default="target/release/mm")
    args = ap.parse_args()
    out = subprocess.run([args.mm, "inspect", args.robot, "--json"], check=True,
                         capture_output=True, text=True).stdout
    d = json.loads(out)
    urdf = args.robot
    if urdf.endswith(".json"):
        with open(urdf) as f:
            urdf = os.path.join(os.path.dirname(urdf), json.load(f)["urdf"])
    vm = d["platform_velocity_map"]
    lines = [f"urdf {urdf}", "q " + " ".join(d["coordinates"]),
             "vm " + " ".join(repr(v) for row in vm for v in row)]
    lines += [f"lock {l['joint']} {l['value']!r}" for l in d["locked_joints"]]
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
