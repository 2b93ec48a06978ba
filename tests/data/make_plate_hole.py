#!/usr/bin/env python3
"""Writes plate_hole.msh: the plate [-1,1]^2 less a polygonal hole as a Gmsh
MSH 4.1 ASCII triangle mesh with physical groups (no gmsh needed): curves left
(x = -1, group 1), right (x = 1, group 2), bottom and top (group 3), the hole
(group 4); the surface is group 10. Rays from the origin through 32 points
spaced evenly along the square's perimeter (corners included) carry 5 nodes
each, from the circle of radius 0.4 to the square; consecutive rays form
quadrilaterals cut into two triangles. The hole is the 32-gon of the rays'
points on the circle (not regular): perimeter 2.5087657663603835, area
0.49905464146706047 (computed from those points), so the plate's area is
3.5009453585329395 and the group lengths are 2, 2, 4 and 2.5087657663603835.
"""
import math
import sys

N, RINGS = 32, 5
square = []  # counter-clockwise from (-1, -1), 8 points per side
for side, (x0, y0, dx, dy) in enumerate([(-1, -1, 1, 0), (1, -1, 0, 1), (1, 1, -1, 0), (-1, 1, 0, -1)]):
    for k in range(8):
        t = 2 * k / 8
        square.append((x0 + dx * t, y0 + dy * t))
nodes = []
for (sx, sy) in square:
    a = math.atan2(sy, sx)
    hx, hy = 0.4 * math.cos(a), 0.4 * math.sin(a)
    for r in range(RINGS):
        t = r / (RINGS - 1)
        nodes.append((hx + t * (sx - hx), hy + t * (sy - hy)))
def node(ray, ring):
    return (ray % N) * RINGS + ring + 1  # 1-based tags

triangles = []
for ray in range(N):
    for ring in range(RINGS - 1):
        a, b = node(ray, ring), node(ray + 1, ring)
        c, d = node(ray + 1, ring + 1), node(ray, ring + 1)
        for tri in ((a, b, c), (a, c, d)):
            p = [nodes[v - 1] for v in tri]
            area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1])
            triangles.append(tri if area > 0 else (tri[0], tri[2], tri[1]))
# Boundary lines: outer square edges (ring RINGS - 1) by side; hole edges (ring 0).
curves = {1: [], 2: [], 3: [], 4: [], 5: []}  # entity: left, right, bottom, top, hole
for ray in range(N):
    p, q = square[ray], square[(ray + 1) % N]
    e = (node(ray, RINGS - 1), node(ray + 1, RINGS - 1))
    if p[0] == -1 and q[0] == -1:
        curves[1].append(e)
    elif p[0] == 1 and q[0] == 1:
        curves[2].append(e)
    elif p[1] == -1 and q[1] == -1:
        curves[3].append(e)
    else:
        curves[4].append(e)
    curves[5].append((node(ray, 0), node(ray + 1, 0)))
group = {1: 1, 2: 2, 3: 3, 4: 3, 5: 4}
out = sys.stdout if len(sys.argv) < 2 else open(sys.argv[1], "w")
w = out.write
w("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n")
w("$PhysicalNames\n5\n1 1 \"left\"\n1 2 \"right\"\n1 3 \"bottom_top\"\n1 4 \"hole\"\n2 10 \"plate\"\n$EndPhysicalNames\n")
w("$Entities\n0 5 1 0\n")
for c in range(1, 6):
    xs = [nodes[v - 1][0] for e in curves[c] for v in e]
    ys = [nodes[v - 1][1] for e in curves[c] for v in e]
    w("%d %.17g %.17g 0 %.17g %.17g 0 1 %d 0\n" % (c, min(xs), min(ys), max(xs), max(ys), group[c]))
w("1 -1 -1 0 1 1 0 1 10 5 1 2 3 4 5\n$EndEntities\n")
w("$Nodes\n1 %d 1 %d\n2 1 0 %d\n" % (len(nodes), len(nodes), len(nodes)))
for k in range(len(nodes)):
    w("%d\n" % (k + 1))
for (x, y) in nodes:
    w("%.17g %.17g 0\n" % (x, y))
w("$EndNodes\n")
n_lines = sum(len(v) for v in curves.values())
w("$Elements\n6 %d 1 %d\n" % (n_lines + len(triangles), n_lines + len(triangles)))
tag = 1
for c in range(1, 6):
    w("1 %d 1 %d\n" % (c, len(curves[c])))
    for (a, b) in curves[c]:
        w("%d %d %d\n" % (tag, a, b))
        tag += 1
w("2 1 2 %d\n" % len(triangles))
for t in triangles:
    w("%d %d %d %d\n" % (tag, t[0], t[1], t[2]))
    tag += 1
w("$EndElements\n")
