#!/usr/bin/env python3
"""opd.mesh on Fig. 8 (f = sin(pi(x+0.5)) cos(pi y) on the unit disk, 500
sites) with f as a numpy callable, as the same formula string and as the
built-in "sincos": seconds (median of --repeats runs), energy evaluations,
seconds per evaluation, and ratios to the formula.

The callable comes in three forms: values only (derivatives by central
differences), opd.Field with exact gradient and Hessian, and the values-only
callable called once per cell instead of once per pass (the batching the
module avoids: ScalarField::prefers_whole_passes).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--repeats 3] [--threads N]
"""
import argparse
import statistics
import time

import numpy as np

import opd
from opd import _opd


def sincos(p):
    return np.sin(np.pi * (p[:, 0] + 0.5)) * np.cos(np.pi * p[:, 1])


def sincos_gradient(p):
    a, b = np.pi * (p[:, 0] + 0.5), np.pi * p[:, 1]
    return np.column_stack([np.pi * np.cos(a) * np.cos(b), -np.pi * np.sin(a) * np.sin(b)])


def sincos_hessian(p):
    a, b = np.pi * (p[:, 0] + 0.5), np.pi * p[:, 1]
    pp = np.pi * np.pi
    h = np.empty((len(p), 2, 2))
    h[:, 0, 0] = -pp * np.sin(a) * np.cos(b)
    h[:, 1, 1] = -pp * np.sin(a) * np.cos(b)
    h[:, 0, 1] = h[:, 1, 0] = -pp * np.cos(a) * np.sin(b)
    return h


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("-n", type=int, default=500)
    args = parser.parse_args()
    formula = opd.builtin_formula("sincos")
    variants = [
        ("formula", formula, True),
        ("built-in", "sincos", True),
        ("callable", sincos, True),
        ("callable+derivatives", opd.Field(sincos, sincos_gradient, sincos_hessian), True),
        ("callable, per cell", sincos, False),
    ]
    print("Fig. 8: f = %s on disk:0,0,1, n = %d, threads = %s, median of %d" %
          (formula, args.n, args.threads or "all", args.repeats))
    rows = {}
    for name, f, whole in variants:
        _opd._set_whole_passes(whole)
        seconds, result = [], None
        for _ in range(args.repeats):
            start = time.perf_counter()
            result = opd.mesh(f, domain="disk:0,0,1", n=args.n, threads=args.threads, progress=False)
            seconds.append(time.perf_counter() - start)
        _opd._set_whole_passes(True)
        evaluations = sum(s["evaluations"] for s in result.stages)
        rows[name] = (statistics.median(seconds), evaluations, result.reference_energy)
    base_seconds, base_evaluations, _ = rows["formula"]
    print("%-22s %9s %11s %12s %10s %12s %14s" %
          ("f", "seconds", "evaluations", "ms/eval", "x formula", "x per eval", "energy"))
    for name, (s, e, energy) in rows.items():
        print("%-22s %9.3f %11d %12.3f %10.2f %12.2f %14.8g" %
              (name, s, e, 1000 * s / e, s / base_seconds, (s / e) / (base_seconds / base_evaluations), energy))


if __name__ == "__main__":
    main()
