"""Bad input: ValueError / TypeError with the C++ message, never a crash."""
import numpy as np
import pytest

import opd


def test_bad_domains():
    with pytest.raises(ValueError, match="box"):
        opd.Domain.parse("box:1,-1,-1,1")
    with pytest.raises(ValueError):
        opd.Domain.parse("circle:0,0,1")
    with pytest.raises(ValueError, match="nope.msh"):
        opd.Domain.from_file("/nonexistent/nope.msh")
    with pytest.raises(ValueError):
        opd.Domain.box([0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="finite"):
        opd.Domain.box([0, np.nan], [1, 1])
    with pytest.raises(ValueError):
        opd.Domain.disk(radius=-1)
    with pytest.raises(ValueError):
        opd.Domain.polygon([np.array([[0, 0], [1, 0], [1, 1], [0.5, -1]])])  # self-intersecting
    with pytest.raises(ValueError, match="no loops"):
        opd.Domain.polygon([])


def test_bad_sites():
    with pytest.raises(ValueError, match=r"shape \(n, 2\) or \(n, 3\)"):
        opd.power_diagram(np.zeros((4, 4)))
    with pytest.raises(ValueError, match=r"weights must have shape \(3,\)"):
        opd.power_diagram(np.zeros((3, 2)) + [[0.1, 0.2]], weights=np.zeros(4))
    with pytest.raises(ValueError):
        opd.power_diagram(np.array([[np.nan, 0.0], [0.5, 0.5]]))
    with pytest.raises(ValueError, match="3 coordinates but the domain is 2D"):
        opd.power_diagram(np.zeros((3, 3)), domain="box:-1,1,-1,1")
    with pytest.raises(TypeError):
        opd.power_diagram("abc")
    with pytest.raises(ValueError, match="threads"):
        opd.power_diagram(np.array([[0.1, 0.2]]), threads=0)
    d = opd.power_diagram(np.array([[0.1, 0.2], [0.5, 0.5]]))
    with pytest.raises(IndexError):
        d.cell(2)


def test_bad_mesh_options():
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        opd.mesh("x2y2", n=10, bogus=1, progress=False)
    with pytest.raises(ValueError):
        opd.mesh("x2y2", n=0, progress=False)
    with pytest.raises(ValueError, match="split"):
        opd.mesh("x2y2", n=10, split="diagonal", progress=False)
    with pytest.raises(TypeError, match="batches"):
        opd.mesh("x2y2", n=10, batches="many", progress=False)
    with pytest.raises(ValueError, match="init"):
        opd.mesh("x2y2", n=10, init="clever", progress=False)
    with pytest.raises(ValueError, match="start site 2 of 2"):
        opd.mesh("x2y2", start=np.array([[0.0, 0.0], [5.0, 0.0]]), progress=False)
    with pytest.raises(ValueError, match="quadrature"):
        opd.energy(np.array([[0.1, 0.2]]), quadrature=0)
