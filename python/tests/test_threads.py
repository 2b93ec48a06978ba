"""Results do not depend on the thread count; long calls release the GIL."""
import threading
import time

import numpy as np

import opd


def test_diagram_and_energy_independent_of_threads(rng):
    sites = rng.uniform(-1, 1, size=(3000, 2))
    weights = rng.uniform(-1e-4, 1e-4, size=3000)
    one = opd.energy(sites, weights, None, "sincos", gradient=True, threads=1)
    two = opd.energy(sites, weights, None, "sincos", gradient=True, threads=2)
    assert one.energy == two.energy
    assert np.array_equal(one.grad_x, two.grad_x) and np.array_equal(one.grad_w, two.grad_w)
    assert np.array_equal(one.diagram.measures, two.diagram.measures)
    py = [opd.energy(sites, weights, None, lambda p: np.sin(3 * p[:, 0]) * p[:, 1], threads=t).energy
          for t in (1, 2)]
    assert py[0] == py[1]


def test_mesh_independent_of_threads():
    a = opd.mesh("100*x^2+y^2", n=80, threads=1, progress=False)
    b = opd.mesh("100*x^2+y^2", n=80, threads=2, progress=False)
    assert a.reference_energy == b.reference_energy
    assert np.array_equal(a.sites, b.sites) and np.array_equal(a.weights, b.weights)


def test_gil_released_during_mesh():
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.monotonic()
    opd.mesh("x4y4", n=300, threads=1, progress=False)
    elapsed = time.monotonic() - start
    stop.set()
    t.join()
    # A thread starved of the GIL would tick a few times at most; a free one
    # ticks about once per 1-2 ms of the run.
    assert elapsed > 0.2
    assert ticks[0] > 0.1 * elapsed / 0.002
