"""No leaks over many calls; Ctrl-C and progress during mesh."""
import gc
import os
import signal
import threading

import numpy as np
import pytest

import opd


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    pytest.skip("no /proc/self/status")


def test_no_leak_over_1000_calls(rng):
    sites = rng.uniform(-1, 1, size=(200, 2))

    def f(p):
        return p[:, 0] ** 2 + np.sin(p[:, 1])

    def once():
        d = opd.power_diagram(sites)
        _ = d.measures, d.centroids, d.neighbors, d.cell(3)
        e = opd.energy(sites, None, None, f, gradient=True)
        _ = e.errors, e.grad_x
        try:
            opd.energy(sites, None, None, lambda p: 1 / 0)
        except ZeroDivisionError:
            pass

    for _ in range(100):  # warm up allocators and caches
        once()
    gc.collect()
    before = rss_kib()
    for _ in range(1000):
        once()
    gc.collect()
    grown = rss_kib() - before
    # A leak of the arrays of one call (200 cells: ~50 KiB) would add ~50 MB.
    assert grown < 8 * 1024, "RSS grew by %d KiB over 1000 calls" % grown


def test_progress_callback_and_cancel():
    events = []
    r = opd.mesh("x2y2", n=100, threads=1, progress=lambda p: events.append(dict(p)))
    assert events and {"stage", "iteration", "energy", "elapsed", "n_sites"} <= set(events[0])
    assert not r.cancelled
    stop_after = []

    def stop(p):
        stop_after.append(p)
        return len(stop_after) < 3

    r = opd.mesh("x2y2", n=100, threads=1, progress=stop)
    assert r.cancelled and len(stop_after) == 3
    assert len(r.sites) <= 100


def test_keyboard_interrupt_returns_best_so_far():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            opd.mesh("100*x^2+y^2", n=3000, threads=1, progress=False)
    finally:
        timer.cancel()
    r = caught.value.result
    assert r.cancelled
    assert len(r.sites) >= 1 and np.all(np.isfinite(r.sites))
    # Python's own handler is back: a second SIGINT is a KeyboardInterrupt again.
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            sum(range(100))


def test_cached_memory_is_released_to_the_system(rng):
    # A 2e5-site diagram's arrays are mapped blocks; freed, opd keeps them
    # (cached_memory) until release_cached_memory hands them back: the
    # process's resident memory, read from the kernel, drops by about that much.
    sites = rng.uniform(-1, 1, size=(200000, 2))
    d = opd.power_diagram(sites)
    del d
    gc.collect()
    kept = opd.cached_memory()
    assert kept > 8 * 2**20, "a freed 2e5-site diagram left %d bytes kept" % kept
    before = rss_kib()
    assert opd.release_cached_memory() == kept
    assert opd.cached_memory() == 0
    dropped = before - rss_kib()
    assert dropped * 1024 > kept / 2, "RSS fell by %d KiB, %d bytes were released" % (dropped, kept)
    # With no cache, nothing is kept after the next diagram either.
    previous = opd.set_cached_memory_limit(0)
    try:
        d = opd.power_diagram(sites)
        del d
        gc.collect()
        assert opd.cached_memory() == 0
    finally:
        opd.set_cached_memory_limit(previous)
    assert opd.set_cached_memory_limit(previous) == previous
