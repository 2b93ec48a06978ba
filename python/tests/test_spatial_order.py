"""opd.spatial_order: a permutation along a Morton curve, and the energy of
permuted sites is the same energy (a permutation changes no cell)."""
import numpy as np
import pytest

import opd


def test_is_a_local_permutation(rng):
    sites = rng.uniform(-1, 1, size=(5000, 2))
    order = opd.spatial_order(sites)
    assert order.shape == (5000,)
    assert np.array_equal(np.sort(order), np.arange(5000))
    steps = np.linalg.norm(np.diff(sites[order], axis=0), axis=1).mean()
    given = np.linalg.norm(np.diff(sites, axis=0), axis=1).mean()
    assert steps < 4 / np.sqrt(5000) and given > 0.8, (steps, given)
    assert np.array_equal(order, opd.spatial_order(sites.copy()))  # deterministic
    assert opd.spatial_order(rng.uniform(size=(7, 3))).shape == (7,)


def test_renumbered_sites_have_the_same_energy(rng):
    sites = rng.uniform(-1, 1, size=(3000, 2))
    weights = rng.uniform(0, 1e-4, size=3000)
    order = opd.spatial_order(sites)
    a = opd.energy(sites, weights, None, "100*x^2+y^2", gradient=True)
    b = opd.energy(sites[order], weights[order], None, "100*x^2+y^2", gradient=True)
    assert b.energy == pytest.approx(a.energy, rel=1e-12)
    np.testing.assert_allclose(b.errors, a.errors[order], rtol=1e-9, atol=1e-30)
    np.testing.assert_allclose(b.grad_x, a.grad_x[order], rtol=1e-7, atol=1e-14)


def test_bad_sites_are_a_value_error():
    with pytest.raises(ValueError):
        opd.spatial_order(np.zeros((4, 5)))
