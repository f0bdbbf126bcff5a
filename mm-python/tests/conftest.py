"""Shared fixtures: the repository's robots and the `mm` command line, for comparisons."""

import os
import shutil
import subprocess

import numpy as np
import pytest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def robot(name):
    """A description of the repository (`robots/<name>`)."""
    return os.path.join(REPO, "robots", name)


@pytest.fixture(scope="session")
def mm_bin():
    """The `mm` binary: $MM_BIN, else the workspace's debug build (built if missing)."""
    path = os.environ.get("MM_BIN") or os.path.join(REPO, "target", "debug", "mm")
    if not os.path.exists(path):
        cargo = shutil.which("cargo")
        if cargo is None:
            pytest.fail("no `mm` binary: set MM_BIN or install cargo")
        subprocess.run([cargo, "build", "-q", "--bin", "mm"], cwd=REPO, check=True)
    return path


def random_states(model, k, seed):
    """k random states (q, z, zd, zd_dot) of a model, as 2-D arrays."""
    rng = np.random.default_rng(seed)
    n, nz = len(model.q_names), len(model.z_names)
    q = rng.uniform(-1.5, 1.5, (k, n))
    z, zd, zdd = (rng.uniform(-1.0, 1.0, (k, nz)) for _ in range(3))
    return q, z, zd, zdd


def rel(a, b):
    """max |a - b| / max(1, max |b|)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))) if b.size else 0.0
