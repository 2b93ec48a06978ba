"""Domains and diagrams against closed forms: areas, volumes, orientation,
adjacency."""
import os

import numpy as np
import pytest

import opd
from conftest import ROOT


def shoelace(v):
    x, y = v[:, 0], v[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def test_domain_measures():
    assert opd.Domain.box([0, 0], [2, 3]).measure == pytest.approx(6, rel=1e-15)
    assert opd.Domain.box([0, 0, 0], [1, 2, 3]).dim == 3
    assert opd.Domain.box([0, 0, 0], [1, 2, 3]).measure == pytest.approx(6, rel=1e-15)
    k = 64
    assert opd.Domain.disk(radius=2).measure == pytest.approx(0.5 * k * 4 * np.sin(2 * np.pi / k), rel=1e-14)
    assert opd.Domain.parse("disk:0,0,1").spec == "disk:0,0,1"
    assert opd.Domain.ball(radius=1).measure < 4 / 3 * np.pi
    outer = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    hole = np.array([[1, 1], [2, 1], [2, 2], [1, 2]], float)
    square_with_hole = opd.Domain.polygon([outer, hole])
    assert square_with_hole.measure == pytest.approx(15, rel=1e-14)
    lo, hi = square_with_hole.bounds
    assert list(lo) == [0, 0] and list(hi) == [4, 4]


def test_from_file_equals_parse():
    path = os.path.join(ROOT, "data", "bracket.msh")
    if not os.path.exists(path):
        pytest.skip("no data/bracket.msh")
    a = opd.Domain.from_file(path)
    b = opd.Domain.parse("mesh:" + path)
    assert a.dim == b.dim == 3 and a.measure == b.measure


def test_cells_2d_counter_clockwise_and_tile_the_domain(rng):
    sites = rng.uniform(-1, 1, size=(500, 2))
    d = opd.power_diagram(sites, rng.uniform(-0.01, 0.01, 500), domain=opd.Domain.disk())
    total = 0.0
    for i in range(len(d)):
        v = d.cell(i)
        area = shoelace(v) if len(v) else 0.0
        assert area == pytest.approx(d.measures[i], rel=1e-12, abs=1e-15)  # positive: counter-clockwise
        total += area
    assert total == pytest.approx(d.domain.measure, rel=1e-12)
    nb = d.neighbors
    assert nb.offsets[0] == 0 and nb.offsets[-1] == len(nb.indices)
    for i in range(len(d)):
        for j in nb.of(i):
            assert i in nb.of(j)  # adjacency is symmetric


def test_cells_3d_faces_enclose_the_volume(rng):
    sites = rng.uniform(-1, 1, size=(100, 3))
    d = opd.power_diagram(sites)
    for i in range(len(d)):
        # Divergence theorem: V = 1/3 sum over faces of (x . n) A, fanned from
        # each face's first vertex; counter-clockwise from outside => positive.
        volume = 0.0
        for face in d.cell(i):
            for k in range(1, len(face) - 1):
                volume += np.dot(face[0], np.cross(face[k], face[k + 1])) / 6
        assert volume == pytest.approx(d.measures[i], rel=1e-10)


def test_non_convex_domain_cells_have_parts(rng):
    outer = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]], float)  # an L
    d = opd.power_diagram(np.array([[2.5, 2.5], [0.5, 0.5]]), domain=opd.Domain.polygon([outer]))
    assert d.measures.sum() == pytest.approx(5, rel=1e-12)
    for i in range(2):
        cell = d.cell(i)
        parts = cell if isinstance(cell, list) else [cell]
        assert sum(shoelace(p) for p in parts) == pytest.approx(d.measures[i], rel=1e-12)
