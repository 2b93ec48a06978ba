"""opd.plot with matplotlib (skipped where it is not installed)."""
import numpy as np
import pytest

import opd

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")


def test_plot_colours_cells_by_error(tmp_path):
    import matplotlib.pyplot as plt

    r = opd.mesh("x4y4", n=50, progress=False)
    fig, ax = plt.subplots()
    collection = opd.plot(r, ax=ax)
    values = collection.get_array()
    assert len(collection.get_paths()) == int(np.sum(~r.diagram.empty))
    # Each cell's error E_i (as mesh.svg), as opd.energy gives it, on a log scale.
    e = opd.energy(r.sites, r.weights, r.domain, "x4y4")
    keep = ~r.diagram.empty
    assert np.allclose(np.sort(values), np.sort(e.errors[keep]), rtol=1e-12)
    assert collection.norm.vmax == values.max()
    fig.savefig(str(tmp_path / "plot.png"))
    assert (tmp_path / "plot.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="2D"):
        opd.plot(opd.power_diagram(np.array([[0.1, 0.2, 0.3]])))
