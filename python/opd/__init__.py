"""opd: optimal power diagrams (Budninskiy et al., "Optimal Voronoi
tessellations with Hessian-based anisotropy", SIGGRAPH Asia 2016) from
Python, over numpy arrays.

    import opd
    r = opd.mesh("100*x^2+y^2", n=1000)          # 1000 sites on [-1, 1]^2
    r.reference_energy, r.sites, r.weights, r.diagram.cell(0)
    r.save("out")                                 # the files of `opd mesh -o out`

Fields f and rho are a formula string, a built-in name (opd.builtins()) or
a Python callable taking an (m, d) array of points and returning (m,)
values; opd.Field adds exact derivatives. Everything runs without the GIL;
a callable is called once per energy pass with the points of every cell.
See docs/python.md.
"""
import sys as _sys

from ._opd import (  # noqa: F401
    Domain,
    Energy,
    MeshResult,
    PowerDiagram,
    __version__,
    builtin_formula,
    builtins,
    cached_memory,
    energy,
    power_diagram,
    release_cached_memory,
    set_cached_memory_limit,
    spatial_order,
)
from . import _opd
from ._types import Neighbors  # noqa: F401

__all__ = ["Domain", "Energy", "Field", "MeshResult", "Neighbors", "PowerDiagram", "builtin_formula",
           "builtins", "cached_memory", "energy", "mesh", "plot", "power_diagram", "release_cached_memory",
           "set_cached_memory_limit", "spatial_order"]


class Field:
    """A Python field with optional exact derivatives.

    value(points (m, d)) -> (m,); gradient(points) -> (m, d);
    hessian(points) -> (m, d, d). Without gradient / hessian, opd uses
    central differences of value (about 10 and 7 significant digits); give
    both for the metric initialization and the Hessian-based measures to be
    exact.
    """

    def __init__(self, value, gradient=None, hessian=None):
        if not callable(value):
            raise TypeError("Field: value must be callable")
        self.value = value
        self.gradient = gradient
        self.hessian = hessian

    def __call__(self, points):
        return self.value(points)


class _Progress:
    """The progress callback of mesh(progress=True): a tqdm bar when tqdm is
    installed and stderr is a terminal (or a notebook's), else one line per
    stage on stderr."""

    def __init__(self):
        tqdm = None
        if _sys.stderr is not None and (_sys.stderr.isatty() or "ipykernel" in _sys.modules):
            try:
                from tqdm.auto import tqdm
            except ImportError:  # pragma: no cover - depends on the machine
                tqdm = None
        self.bar = tqdm(unit=" searches", leave=True) if tqdm else None
        self.stage = None

    def __call__(self, p):
        if self.bar is not None:
            self.bar.set_description(p["stage"])
            self.bar.set_postfix(E="%.6g" % p["energy"], sites=p["n_sites"])
            self.bar.update(1)
        elif p["stage"] != self.stage:
            print("opd.mesh: %s, %d sites, E = %.6g, %.1f s" % (p["stage"], p["n_sites"], p["energy"], p["elapsed"]),
                  file=_sys.stderr)
        self.stage = p["stage"]

    def close(self):
        if self.bar is not None:
            self.bar.close()


def mesh(f="aniso100", rho=None, domain=None, n=1000, seed=1, method="opd", init="paper", threads=None,
         progress=True, start=None, start_weights=None, quadrature=4, **schedule):
    """An optimal power diagram of n sites for the target function f.

    f, rho: a formula string in x, y, z ("100*x^2+y^2"), a built-in name
        ("sincos", opd.builtins()), or a Python callable taking an (m, d)
        float64 array of points and returning (m,) values (opd.Field for
        exact derivatives); rho None is 1. A callable is called with the
        points of a whole energy pass at once (thousands of points).
    domain: an opd.Domain, a spec string ("disk:0,0,1"), or None ([-1, 1]^2).
    n: number of sites; seed: random seed; init: "paper", "metric" or "random".
    method: "opd" (the OVT / CVT baselines are in the command line only).
    threads: None (all cores) or a count; the result does not depend on it.
    progress: True (a tqdm bar if tqdm is installed, else a line per stage on
        stderr), False (nothing), or a callable taking a dict (stage,
        iteration, energy, elapsed, n_sites) after every local search; it
        may return False to stop (the best result so far is returned, with
        cancelled=True).
    start (n, d), start_weights (n,) or None: start from these sites instead
        of an initialization (n and init are then ignored).
    quadrature: the working rule's degree.
    **schedule: the other `opd mesh` options, dashes as underscores:
        batches, lambda_, beta, position_iterations, weight_iterations,
        mcm_trials, cut_losers, mcm_rejection_shrink, max_rejections,
        lbfgs_iterations, solver, lbfgs_max_move, lbfgs_history,
        batch_lbfgs_iterations, mcm_lbfgs_iterations, mcm_relative_decrease,
        mcm_remaining_decrease, mcm_decrease_window, polish, frame, split,
        lloyd_iterations, global_fraction, max_frame_stretch.

    Returns an opd.MeshResult (sites (n, d), weights (n,), energy,
    reference_energy, stages, diagram, save(dir)). Ctrl-C stops the run and
    raises KeyboardInterrupt whose .result is the best result so far; an
    exception raised by a callable f or rho propagates as itself; bad input
    raises ValueError with the C++ message. The GIL is released while it runs.
    """
    display = None
    if progress is True:
        display = _Progress()
        callback = display
    elif progress is False or progress is None:
        callback = None
    elif callable(progress):
        callback = progress
    else:
        raise TypeError("mesh(): progress must be True, False or a callable")
    try:
        return _opd._mesh(f, rho, domain, n, seed, method, init, threads, callback, start, start_weights,
                          quadrature, schedule)
    finally:
        if display is not None:
            display.close()


def plot(result, ax=None, color="error", edgecolor="k", linewidth=0.3, cmap="viridis", f=None, rho=None,
         colorbar=True):
    """Draws a 2D power diagram with matplotlib (an optional dependency).

    result: an opd.MeshResult or opd.PowerDiagram. color: "error" (each
    cell's error E_i on a log scale, as in mesh.svg; a MeshResult's f and
    rho, or those given here, are integrated), "area", None (outlines only),
    or an (n,) array. Returns the matplotlib PolyCollection.
    """
    import numpy as np
    try:
        import matplotlib.pyplot as plt
        from matplotlib.collections import PolyCollection
        from matplotlib.colors import LogNorm
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("opd.plot needs matplotlib (Debian: apt-get install python3-matplotlib)") from e
    diagram = result.diagram if isinstance(result, MeshResult) else result
    if diagram.dim != 2:
        raise ValueError("opd.plot draws 2D diagrams; this one is %dD" % diagram.dim)
    polygons, owner = [], []
    for i in range(len(diagram)):
        cell = diagram.cell(i)
        for part in cell if isinstance(cell, list) else [cell]:
            if len(part):
                polygons.append(part)
                owner.append(i)
    owner = np.asarray(owner, dtype=int)
    values, norm = None, None
    if isinstance(color, str) and color == "error":
        field = f if f is not None else (result.f if isinstance(result, MeshResult) else None)
        if field is None:
            raise ValueError('opd.plot: color="error" needs f (a MeshResult has it)')
        density = rho if rho is not None else (result.rho if isinstance(result, MeshResult) else None)
        e = energy(diagram.sites, diagram.weights, diagram.domain, field, density)
        values = e.errors[owner]
        # As mesh.svg: a log scale spanning at most 8 decades below the largest error.
        top = values.max() if len(values) else 1.0
        if top > 0:
            floor = max(values[values > 0].min(), top * 1e-8)
            norm = LogNorm(vmin=floor, vmax=top, clip=True)
    elif isinstance(color, str) and color == "area":
        values = diagram.measures[owner]
    elif color is not None and not isinstance(color, str):
        values = np.asarray(color, dtype=float)[owner]
    if ax is None:
        ax = plt.gca()
    collection = PolyCollection(polygons, edgecolors=edgecolor, linewidths=linewidth,
                                facecolors="none" if values is None else None, cmap=cmap, norm=norm)
    if values is not None:
        collection.set_array(values)
    ax.add_collection(collection)
    lo, hi = diagram.domain.bounds
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    if values is not None and colorbar:
        ax.figure.colorbar(collection, ax=ax, label=color if isinstance(color, str) else None)
    return collection
