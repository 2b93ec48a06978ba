"""Shared helpers: the command line build/apps/opd (OPD_CLI, set by ctest),
which the tests compare the module against."""
import json
import os
import subprocess

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def cli_path():
    path = os.environ.get("OPD_CLI") or os.path.join(ROOT, "build", "apps", "opd")
    if not os.path.exists(path):
        pytest.skip("the opd command line is not built (%s)" % path)
    return path


def run_cli(*args):
    """Runs `opd ARGS`; returns its standard output (fails the test on a non-zero exit)."""
    done = subprocess.run([cli_path(), *args], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def write_sites(path, sites, weights=None):
    """A sites CSV with every double written exactly (repr)."""
    d = sites.shape[1]
    header = ["x", "y", "z"][:d] + (["w"] if weights is not None else [])
    with open(path, "w") as out:
        out.write(",".join(header) + "\n")
        for i in range(len(sites)):
            row = [repr(float(v)) for v in sites[i]]
            if weights is not None:
                row.append(repr(float(weights[i])))
            out.write(",".join(row) + "\n")


def read_json(path):
    with open(path) as f:
        return json.load(f)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
