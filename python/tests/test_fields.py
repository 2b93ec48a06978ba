"""f and rho as formulas, built-ins and Python callables: the same function
gives the same energies whatever its form; errors in a callable surface as
Python exceptions."""
import numpy as np
import pytest

import opd


def sincos(p):
    return np.sin(np.pi * (p[:, 0] + 0.5)) * np.cos(np.pi * p[:, 1])


def sites_in_disk(rng, n):
    r = np.sqrt(rng.uniform(0, 0.8, n))
    t = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def relative(a, b):
    return abs(a - b) / abs(b)


def test_callable_equals_formula_and_builtin(rng):
    sites = sites_in_disk(rng, 300)
    formula = opd.builtin_formula("sincos")
    by_formula = opd.energy(sites, None, "disk:0,0,1", formula, gradient=True)
    by_builtin = opd.energy(sites, None, "disk:0,0,1", "sincos", gradient=True)
    by_callable = opd.energy(sites, None, "disk:0,0,1", sincos, gradient=True)
    for e in (by_builtin, by_callable):
        assert relative(e.energy, by_formula.energy) < 1e-12
        assert relative(e.reference_energy, by_formula.reference_energy) < 1e-12
        assert np.allclose(e.errors, by_formula.errors, rtol=1e-10, atol=1e-15)
        scale = np.abs(by_formula.grad_x).max()
        assert np.abs(e.grad_x - by_formula.grad_x).max() < 1e-10 * scale
        assert np.abs(e.grad_w - by_formula.grad_w).max() < 1e-10 * np.abs(by_formula.grad_w).max()


def test_callable_rho_equals_formula_rho(rng):
    sites = rng.uniform(-1, 1, size=(200, 2))
    a = opd.energy(sites, None, None, "x^3+y^3", rho="1/((x^2+y^2)^2+0.001)")
    b = opd.energy(sites, None, None, lambda p: p[:, 0] ** 3 + p[:, 1] ** 3,
                   rho=lambda p: 1 / ((p[:, 0] ** 2 + p[:, 1] ** 2) ** 2 + 0.001))
    assert relative(b.energy, a.energy) < 1e-12


def test_callable_3d_equals_formula(rng):
    sites = rng.uniform(-1, 1, size=(100, 3))
    a = opd.energy(sites, None, None, "x^2+y^2+0.01*z^2+x*y*z")
    b = opd.energy(sites, None, None, lambda p: p[:, 0] ** 2 + p[:, 1] ** 2 + 0.01 * p[:, 2] ** 2
                   + p[:, 0] * p[:, 1] * p[:, 2])
    assert relative(b.energy, a.energy) < 1e-12


def test_callable_is_called_once_per_pass_with_many_points(rng):
    sites = rng.uniform(-1, 1, size=(400, 2))
    sizes = []

    def f(p):
        sizes.append(len(p))
        return p[:, 0] ** 2

    opd.energy(sites, None, None, f, gradient=True)
    # The working rule: cells, then facets; the reference rule: two more rules
    # of cells (reference_energy.h) -- a handful of calls, each of thousands of points.
    assert len(sizes) <= 6
    assert min(sizes) > 400


def test_field_with_derivatives_drives_the_mesh_like_the_builtin():
    # x^2 + y^2 with exact derivatives, against the built-in x2y2.
    field = opd.Field(lambda p: p[:, 0] ** 2 + p[:, 1] ** 2,
                      gradient=lambda p: 2 * p,
                      hessian=lambda p: np.broadcast_to(2 * np.eye(2), (len(p), 2, 2)))
    a = opd.mesh("x2y2", n=40, threads=1, progress=False)
    b = opd.mesh(field, n=40, threads=1, progress=False)
    assert relative(b.reference_energy, a.reference_energy) < 1e-9


def test_mesh_with_callable_is_close_to_the_formula():
    a = opd.mesh("sincos", domain="disk:0,0,1", n=60, threads=1, progress=False)
    b = opd.mesh(sincos, domain="disk:0,0,1", n=60, threads=1, progress=False)
    # Finite-difference Hessians steer the initialization slightly differently:
    # not the same run, but an optimum of the same quality.
    assert relative(b.reference_energy, a.reference_energy) < 0.05


class Boom(Exception):
    pass


def test_exception_in_callable_propagates(rng):
    sites = rng.uniform(-1, 1, size=(50, 2))

    def f(p):
        raise Boom("from f")

    with pytest.raises(Boom, match="from f"):
        opd.energy(sites, None, None, f)
    with pytest.raises(Boom, match="from f"):
        opd.mesh(f, n=20, progress=False)
    calls = []

    def late(p):
        calls.append(1)
        if len(calls) > 30:
            raise Boom("late")
        return p[:, 0] ** 2 + p[:, 1] ** 2

    with pytest.raises(Boom, match="late"):
        opd.mesh(late, n=50, progress=False)


def test_nan_names_the_point(rng):
    sites = rng.uniform(-1, 1, size=(50, 2))

    def f(p):
        v = p[:, 0] ** 2
        v[7] = np.nan
        return v

    with pytest.raises(ValueError, match=r"nan at \(-?[0-9.e-]+, -?[0-9.e-]+\)"):
        opd.energy(sites, None, None, f)
    with pytest.raises(ValueError, match=r"inf at \("):
        opd.energy(sites, None, None, lambda p: np.where(p[:, 0] > 0.5, np.inf, 1.0))
    # A formula's NaN: the C++ FieldError, as ValueError naming the point.
    with pytest.raises(ValueError, match=r"f = -?nan at \("):
        opd.energy(sites, None, None, "sqrt(x)")


def test_bad_results_and_fields():
    sites = np.array([[0.1, 0.2], [0.5, -0.3], [-0.4, 0.4]])
    with pytest.raises(ValueError, match=r"shape \(.*\)"):
        opd.energy(sites, None, None, lambda p: p)  # (m, 2) instead of (m,)
    with pytest.raises(ValueError, match="expected shape"):
        opd.energy(sites, None, None, lambda p: 1.0)
    with pytest.raises(ValueError, match="object of type"):
        opd.energy(sites, None, None, lambda p: "abc")
    with pytest.raises(ValueError, match=r'f = "x\+\+"'):
        opd.energy(sites, None, None, "x++")
    with pytest.raises(TypeError, match="formula string"):
        opd.energy(sites, None, None, 3)
    with pytest.raises(ValueError, match="negative"):
        opd.energy(sites, None, None, "x^2", rho="-1")
