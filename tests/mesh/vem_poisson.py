#!/usr/bin/env python3
"""A client of the 2D node/element file (mesh.txt, docs/mesh.md): the lowest
order virtual element method (Beirao da Veiga et al., "The hitchhiker's guide
to the virtual element method", 2014, k = 1) for -laplace(u) = f on the unit
square, u = 0 on the boundary nodes the file lists, with the manufactured
solution u = sin(pi x) sin(pi y). On three meshes of `opd mesh --method cvt`
(100, 400, 1600 sites: h halves) the errors must fall at the method's rates:
H1 seminorm (|grad u(x_E) - grad Pi u_h| over the elements) like h, L2 (the
vertex values) like h^2. Needs numpy (Debian's python3-numpy, a dependency of
python3-meshio): run with /usr/bin/python3.

Usage: vem_poisson.py OPD_BINARY
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np


def read_mesh_txt(path):
    with open(path) as f:
        lines = [l.split() for l in f if l.strip() and not l.startswith("#")]
    sections, k = {}, 0
    while k < len(lines):
        name, count = lines[k][0], int(lines[k][1])
        sections[name] = lines[k + 1:k + 1 + count]
        k += 1 + count
    nodes = np.array([[float(v) for v in r] for r in sections["nodes"]])
    elements = [[int(v) - 1 for v in r[1:]] for r in sections["elements"]]
    boundary = sorted({int(r[0]) - 1 for r in sections["boundary"]} | {int(r[1]) - 1 for r in sections["boundary"]})
    return nodes, elements, boundary


def u_exact(p):
    return np.sin(math.pi * p[..., 0]) * np.sin(math.pi * p[..., 1])


def grad_exact(p):
    x, y = p[..., 0], p[..., 1]
    return np.stack([math.pi * np.cos(math.pi * x) * np.sin(math.pi * y),
                     math.pi * np.sin(math.pi * x) * np.cos(math.pi * y)], axis=-1)


def f_rhs(p):
    return 2 * math.pi ** 2 * u_exact(p)


def element(v):
    """Local VEM matrices of the polygon v (n x 2, counter-clockwise)."""
    n = len(v)
    nxt = np.roll(v, -1, axis=0)
    cross = v[:, 0] * nxt[:, 1] - nxt[:, 0] * v[:, 1]
    area = cross.sum() / 2
    centroid = ((v + nxt) * cross[:, None]).sum(axis=0) / (6 * area)
    diameter = max(np.linalg.norm(v[i] - v[j]) for i in range(n) for j in range(i + 1, n))
    D = np.column_stack([np.ones(n), (v - centroid) / diameter])
    B = np.zeros((3, n))
    B[0, :] = 1.0 / n
    e = nxt - v  # edge i: vertex i to i + 1
    perp = np.column_stack([e[:, 1], -e[:, 0]])  # outward normal times length
    B[1:, :] = 0.5 / diameter * (perp + np.roll(perp, 1, axis=0)).T
    G = B @ D
    pi_star = np.linalg.solve(G, B)
    pi = D @ pi_star
    Gt = G.copy()
    Gt[0, :] = 0
    I = np.eye(n)
    K = pi_star.T @ Gt @ pi_star + (I - pi).T @ (I - pi)
    return K, area, centroid, diameter, pi_star


def solve(path):
    nodes, elements, boundary = read_mesh_txt(path)
    N = len(nodes)
    A = np.zeros((N, N))
    b = np.zeros(N)
    cache = []
    for el in elements:
        v = nodes[el]
        K, area, c, h, pi_star = element(v)
        A[np.ix_(el, el)] += K
        b[el] += f_rhs(c) * area / len(el)
        cache.append((el, area, c, h, pi_star))
    free = np.setdiff1d(np.arange(N), boundary)
    u = np.zeros(N)
    u[free] = np.linalg.solve(A[np.ix_(free, free)], b[free])
    err_l2 = err_h1 = 0.0
    for el, area, c, h, pi_star in cache:
        diff = u[el] - u_exact(nodes[el])
        err_l2 += area * np.mean(diff ** 2)
        grad_h = pi_star[1:, :] @ u[el] / h
        err_h1 += area * np.sum((grad_exact(c) - grad_h) ** 2)
    return math.sqrt(err_l2), math.sqrt(err_h1), len(elements), N


def main():
    opd = sys.argv[1]
    results = []
    with tempfile.TemporaryDirectory() as work:
        for n in (100, 400, 1600):
            out = os.path.join(work, "m%d" % n)
            subprocess.run([opd, "mesh", "-n", str(n), "--method", "cvt", "--domain", "box:0,1,0,1", "--quiet",
                            "--threads", "1", "-o", out], check=True)
            l2, h1, cells, nodes = solve(os.path.join(out, "mesh.txt"))
            results.append((n, l2, h1))
            print("n = %5d sites: %5d elements, %5d nodes, L2 error %.4e, H1 error %.4e" % (n, cells, nodes, l2, h1))
    failures = []
    for (n0, l20, h10), (n1, l21, h11) in zip(results, results[1:]):
        ratio = math.log(math.sqrt(n1 / n0))  # h ~ n^(-1/2)
        rate_l2, rate_h1 = math.log(l20 / l21) / ratio, math.log(h10 / h11) / ratio
        print("n %d -> %d: L2 rate %.2f (expected 2), H1 rate %.2f (expected 1)" % (n0, n1, rate_l2, rate_h1))
        if not rate_l2 > 1.7:
            failures.append("L2 rate %.2f from %d to %d sites" % (rate_l2, n0, n1))
        if not rate_h1 > 0.8:
            failures.append("H1 rate %.2f from %d to %d sites" % (rate_h1, n0, n1))
    for f in failures:
        print("FAIL:", f)
    sys.exit(1 if failures else 0)


main()
