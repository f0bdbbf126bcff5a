#!/usr/bin/env python3
"""Summarizes the criterion results of `cargo bench --bench model_step` (stdlib only).

    criterion_summary.py [TARGET_DIR]        (default: $CARGO_TARGET_DIR, else ./target)

For each benchmark under TARGET_DIR/criterion/<group>/<function>/: criterion's point estimates
of the mean and the median (estimates.json), and the minimum over the samples of time per
iteration (sample.json), in ns. The minimum is the figure least disturbed by other load on the
machine, and the one pinocchio_step also prints (min over its batches).
"""
import json
import os
import sys


def main(argv):
    target = argv[1] if len(argv) > 1 else os.environ.get("CARGO_TARGET_DIR", "target")
    root = os.path.join(target, "criterion")
    print("%-36s %12s %12s %12s" % ("benchmark", "mean ns", "median ns", "min ns"))
    for group in sorted(os.listdir(root)):
        gdir = os.path.join(root, group)
        if not os.path.isdir(gdir) or group == "report":
            continue
        for name in sorted(os.listdir(gdir)):
            d = os.path.join(gdir, name, "new")
            try:
                est = json.load(open(os.path.join(d, "estimates.json")))
                smp = json.load(open(os.path.join(d, "sample.json")))
            except OSError:
                continue
            per_iter = [t / n for t, n in zip(smp["times"], smp["iters"])]
            print("%-36s %12.1f %12.1f %12.1f" % (
                group + "/" + name,
                est["mean"]["point_estimate"],
                est["median"]["point_estimate"],
                min(per_iter),
            ))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
