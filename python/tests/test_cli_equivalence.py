"""The module against the command line on the same input: the same cells,
the same energies (bit for bit: both call the same C++ with the same
options), the same mesh and files."""
import csv
import io
import os

import numpy as np
import pytest

import opd
from conftest import read_json, run_cli, write_sites


def cli_cells(tmp_path, sites, weights, spec):
    path = str(tmp_path / "sites.csv")
    write_sites(path, sites, weights)
    rows = list(csv.DictReader(io.StringIO(run_cli("cells", "--sites", path, "--domain", spec, "--threads", "1"))))
    return rows


@pytest.mark.parametrize("spec,d", [("box:-1,1,-1,1", 2), ("disk:0,0,1", 2), ("box:-1,1,-1,1,-1,1", 3),
                                    ("ball:0,0,0,1", 3)])
def test_cells_equal_opd_cells(tmp_path, rng, spec, d):
    n = 200
    sites = rng.uniform(-0.7, 0.7, size=(n, d))
    weights = rng.uniform(-0.01, 0.01, size=n)
    rows = cli_cells(tmp_path, sites, weights, spec)
    diagram = opd.power_diagram(sites, weights, domain=spec, threads=1)
    assert len(rows) == n == len(diagram)
    measures, centroids, empty, nb = diagram.measures, diagram.centroids, diagram.empty, diagram.neighbors
    for i, row in enumerate(rows):
        assert int(row["site"]) == i
        assert bool(int(row["empty"])) == bool(empty[i])
        assert float(row["measure"]) == measures[i]  # printed with 17 digits: exact
        if not empty[i]:
            for a, key in enumerate(["cx", "cy", "cz"][:d]):
                assert float(row[key]) == centroids[i, a]
        expected = [int(j) for j in row["neighbors"].split(";")] if row["neighbors"] else []
        assert list(nb.of(i)) == expected


def test_energy_equals_opd_energy(tmp_path, rng):
    n = 150
    sites = rng.uniform(-0.9, 0.9, size=(n, 2))
    weights = rng.uniform(-0.005, 0.005, size=n)
    path = str(tmp_path / "sites.csv")
    write_sites(path, sites, weights)
    for f, rho in [("sincos", None), ("100*x^2+y^2", "1+x^2")]:
        args = ["energy", "--sites", path, "--domain", "disk:0,0,1", "--f", f, "--threads", "1"]
        if rho:
            args += ["--rho", rho]
        import json
        cli = json.loads(run_cli(*args))
        e = opd.energy(sites, weights, "disk:0,0,1", f, rho=rho, threads=1)
        assert e.energy == cli["energy"]
        assert e.reference_energy == cli["reference_energy"]
        assert e.reference_error == cli["reference_error"]
        assert e.n_empty == cli["n_empty"]
        # The per-cell errors sum to the energy (in index order, as the C++ does).
        assert abs(np.sum(e.errors) - e.energy) <= 1e-12 * e.energy


def test_gradient_equals_opd_energy_gradient(tmp_path, rng):
    n = 80
    sites = rng.uniform(-0.9, 0.9, size=(n, 2))
    path = str(tmp_path / "sites.csv")
    write_sites(path, sites)
    grad_csv = str(tmp_path / "grad.csv")
    run_cli("energy", "--sites", path, "--domain", "box:-1,1,-1,1", "--f", "x4y4", "--gradient", grad_csv,
            "--threads", "1")
    e = opd.energy(sites, None, None, "x4y4", gradient=True, threads=1)
    rows = list(csv.DictReader(open(grad_csv)))
    # The CLI prints 6 significant digits: agreement to that precision.
    g = np.array([[float(r["gx"]), float(r["gy"]), float(r["gw"])] for r in rows])
    ours = np.column_stack([e.grad_x, e.grad_w])
    assert np.allclose(g, ours, rtol=1e-5, atol=1e-5 * np.abs(ours).max())


def test_mesh_equals_opd_mesh(tmp_path):
    cli_dir = tmp_path / "cli"
    run_cli("mesh", "--f", "100*x^2+y^2", "-n", "60", "--seed", "3", "--threads", "1", "--quiet",
            "-o", str(cli_dir))
    r = opd.mesh("100*x^2+y^2", n=60, seed=3, threads=1, progress=False)
    py_dir = tmp_path / "py"
    files = r.save(str(py_dir))
    cli = read_json(cli_dir / "report.json")
    ours = read_json(py_dir / "report.json")
    assert files == cli["files"]
    for key in ["energy", "energy_quadrature_error", "objective_energy", "n_sites", "n_empty", "init",
                "frame_stretch", "reference_quadrature", "metrics"]:
        assert ours[key] == cli[key], key
    assert [s["energy"] for s in ours["stages"]] == [s["energy"] for s in cli["stages"]]
    assert [s["evaluations"] for s in ours["stages"]] == [s["evaluations"] for s in cli["stages"]]
    assert r.reference_energy == cli["energy"]
    # The same sites, and the same bytes in every geometry file.
    for name in ["sites.csv", "cells.vtu", "mesh.obj", "mesh.off", "boundary.vtu", "mesh.txt"]:
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    for name in cli["files"]:
        assert os.path.getsize(py_dir / name) > 0
