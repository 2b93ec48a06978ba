#!/usr/bin/env python3
"""Reads back the files of `opd mesh -o DIR` with readers of its own (Python
standard library only) and checks them against the geometry, not against opd:

- cells.vtu: counts, site ids (every non-empty site has a cell), every cell's
  measure from its own polygon (shoelace) or polyhedron (divergence theorem
  over its faces, which must be positive: the faces point outward), equal to
  the `area` / `volume` array, total = the domain's measure (given on the
  command line, computed by the test); 3D cells closed (every edge used once in
  each direction); a conforming mesh: no two points within 1e-12 of the
  extent, every face (2D edge) used by one cell (boundary) or two with opposite
  orientations, no point on the interior of an edge;
- boundary.vtu: exactly the faces used by one cell, their total measure the
  domain's boundary measure (optional third argument), per `tag` the measures
  given in the optional fourth argument (JSON {"tag": measure});
- fit.vtu: each cell's points carry an affine function, equal to fit_value +
  fit_gradient . (x - centroid) of cells.vtu;
- mesh.off, mesh.obj (2D: the cells; 3D: every face once, the boundary group
  enclosing the domain's volume), mesh.txt (the same cells, nodes, boundary);
- sites.csv, report.json, the SVG pictures: well formed.

Usage: check_mesh_files.py DIR DOMAIN_MEASURE [BOUNDARY_MEASURE [TAG_MEASURES_JSON]]
"""
import json
import math
import sys
import xml.etree.ElementTree as ET

failures = []


def check(condition, what):
    if not condition:
        failures.append(what)


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def polygon_area(points):
    """Shoelace formula, counter-clockwise positive (points in the plane z = 0)."""
    s = 0.0
    for k in range(len(points)):
        x0, y0 = points[k][0], points[k][1]
        x1, y1 = points[(k + 1) % len(points)][0], points[(k + 1) % len(points)][1]
        s += x0 * y1 - x1 * y0
    return s / 2


def polyhedron_volume(faces):
    """Divergence theorem: V = sum over faces of (1/6) p0 . (pk x pk+1), fanned.
    Positive iff the faces are counter-clockwise seen from outside."""
    v = 0.0
    for face in faces:
        p0 = face[0]
        for k in range(1, len(face) - 1):
            a, b = face[k], face[k + 1]
            v += (p0[0] * (a[1] * b[2] - a[2] * b[1]) - p0[1] * (a[0] * b[2] - a[2] * b[0])
                  + p0[2] * (a[0] * b[1] - a[1] * b[0])) / 6
    return v


def closed(faces_as_ids):
    """Every directed edge (a, b) of the faces appears exactly once, and (b, a) too."""
    edges = {}
    for face in faces_as_ids:
        for k in range(len(face)):
            e = (face[k], face[(k + 1) % len(face)])
            edges[e] = edges.get(e, 0) + 1
    return all(n == 1 and edges.get((b, a)) == 1 for (a, b), n in edges.items())


def read_vtu(path, point_data=False):
    root = ET.parse(path).getroot()
    check(root.tag == "VTKFile" and root.get("type") == "UnstructuredGrid", "vtu: not an UnstructuredGrid")
    piece = root.find("UnstructuredGrid/Piece")
    arrays = {}
    for section in ("Points", "Cells", "CellData") + (("PointData",) if point_data else ()):
        for a in piece.find(section).findall("DataArray"):
            values = a.text.split() if a.text else []
            convert = float if a.get("type").startswith("Float") else int
            arrays[a.get("Name")] = [convert(v) for v in values]
    n_points, n_cells = int(piece.get("NumberOfPoints")), int(piece.get("NumberOfCells"))
    xyz = arrays["Points"]
    check(len(xyz) == 3 * n_points, "vtu: point count")
    points = [tuple(xyz[3 * i:3 * i + 3]) for i in range(n_points)]
    return points, n_cells, arrays


def vtu_cells(points, n_cells, arrays, dim):
    """[(site_id, measure, closed)] from the cells' own geometry, and the number of faces."""
    check(len(arrays["offsets"]) == n_cells and len(arrays["types"]) == n_cells, "vtu: cell array sizes")
    check(len(arrays["site_id"]) == n_cells, "vtu: site_id size")
    out = []
    face_count = 0
    start = 0
    face_start = 0
    for c in range(n_cells):
        ids = arrays["connectivity"][start:arrays["offsets"][c]]
        start = arrays["offsets"][c]
        if dim == 2:
            check(arrays["types"][c] == 7, "vtu: 2D cell type is not VTK_POLYGON (7)")
            out.append((arrays["site_id"][c], polygon_area([points[i] for i in ids]), True))
        else:
            check(arrays["types"][c] == 42, "vtu: 3D cell type is not VTK_POLYHEDRON (42)")
            stream = arrays["faces"][face_start:arrays["faceoffsets"][c]]
            face_start = arrays["faceoffsets"][c]
            faces, k = [], 1
            for _ in range(stream[0]):
                faces.append(stream[k + 1:k + 1 + stream[k]])
                k += 1 + stream[k]
            face_count += len(faces)
            check(k == len(stream), "vtu: face stream of cell %d has trailing entries" % c)
            check(set(i for f in faces for i in f) == set(ids), "vtu: faces of cell %d use other points" % c)
            out.append((arrays["site_id"][c], polyhedron_volume([[points[i] for i in f] for f in faces]),
                        closed(faces)))
    return out, face_count


def cell_faces(arrays, n_cells, dim):
    """Per cell its oriented faces as point-id lists (2D: the polygon's edges)."""
    out = []
    start = face_start = 0
    for c in range(n_cells):
        ids = arrays["connectivity"][start:arrays["offsets"][c]]
        start = arrays["offsets"][c]
        if dim == 2:
            out.append([[ids[k], ids[(k + 1) % len(ids)]] for k in range(len(ids))])
        else:
            stream = arrays["faces"][face_start:arrays["faceoffsets"][c]]
            face_start = arrays["faceoffsets"][c]
            fs, k = [], 1
            for _ in range(stream[0]):
                fs.append(stream[k + 1:k + 1 + stream[k]])
                k += 1 + stream[k]
            out.append(fs)
    return out


def opposite(f0, f1):
    """f1 is f0 reversed (cyclically)."""
    if len(f0) != len(f1):
        return False
    r = list(reversed(f1))
    k = r.index(f0[0]) if f0[0] in r else -1
    return k >= 0 and r[k:] + r[:k] == list(f0)


def face_measure(p, dim):
    if dim == 2:
        return math.dist(p[0], p[1])
    n = [0.0, 0.0, 0.0]
    for k in range(1, len(p) - 1):
        a = [p[k][i] - p[0][i] for i in range(3)]
        b = [p[k + 1][i] - p[0][i] for i in range(3)]
        n[0] += a[1] * b[2] - a[2] * b[1]
        n[1] += a[2] * b[0] - a[0] * b[2]
        n[2] += a[0] * b[1] - a[1] * b[0]
    return 0.5 * math.sqrt(sum(v * v for v in n))


def count_hanging(points, edges):
    """Points within 1e-9 of an edge's length from its interior, by a bucket grid."""
    if not edges:
        return 0
    mean = sum(math.dist(points[a], points[b]) for a, b in edges) / len(edges)
    h = mean
    grid = {}
    for i, p in enumerate(points):
        grid.setdefault(tuple(int(math.floor(p[a] / h)) for a in range(3)), []).append(i)
    count = 0
    for a, b in edges:
        pa, pb = points[a], points[b]
        length2 = sum((pb[i] - pa[i]) ** 2 for i in range(3))
        if length2 == 0:
            continue
        lo = [int(math.floor(min(pa[i], pb[i]) / h)) for i in range(3)]
        hi = [int(math.floor(max(pa[i], pb[i]) / h)) for i in range(3)]
        for x in range(lo[0], hi[0] + 1):
            for y in range(lo[1], hi[1] + 1):
                for z in range(lo[2], hi[2] + 1):
                    for w in grid.get((x, y, z), []):
                        if w in (a, b):
                            continue
                        q = points[w]
                        t = sum((q[i] - pa[i]) * (pb[i] - pa[i]) for i in range(3)) / length2
                        if t <= 1e-9 or t >= 1 - 1e-9:
                            continue
                        d2 = sum((pa[i] + t * (pb[i] - pa[i]) - q[i]) ** 2 for i in range(3))
                        if d2 < 1e-18 * length2:
                            count += 1
    return count


def cell_centroids(points, faces, dim):
    out = []
    for fs in faces:
        if dim == 2:
            poly = [points[f[0]] for f in fs]
            a = polygon_area(poly)
            cx = sum((poly[k][0] + poly[(k + 1) % len(poly)][0]) * (poly[k][0] * poly[(k + 1) % len(poly)][1] - poly[(k + 1) % len(poly)][0] * poly[k][1]) for k in range(len(poly))) / (6 * a)
            cy = sum((poly[k][1] + poly[(k + 1) % len(poly)][1]) * (poly[k][0] * poly[(k + 1) % len(poly)][1] - poly[(k + 1) % len(poly)][0] * poly[k][1]) for k in range(len(poly))) / (6 * a)
            out.append((cx, cy, 0.0))
        else:
            v, m = 0.0, [0.0, 0.0, 0.0]
            for f in fs:
                p0 = points[f[0]]
                for k in range(1, len(f) - 1):
                    a, b = points[f[k]], points[f[k + 1]]
                    six = (p0[0] * (a[1] * b[2] - a[2] * b[1]) - p0[1] * (a[0] * b[2] - a[2] * b[0])
                           + p0[2] * (a[0] * b[1] - a[1] * b[0]))
                    v += six / 6
                    for i in range(3):
                        m[i] += six / 24 * (p0[i] + a[i] + b[i])
            out.append(tuple(m[i] / v for i in range(3)))
    return out


def check_text(path, dim, points, faces, ids, domain_measure, boundary):
    """mesh.txt (docs/mesh.md): 1-based sections; the cells of cells.vtu."""
    with open(path) as f:
        lines = [l.split() for l in f if l.strip() and not l.startswith("#")]
    k = 0
    sections = {}
    while k < len(lines):
        name, count = lines[k][0], int(lines[k][1])
        sections[name] = lines[k + 1:k + 1 + count]
        k += 1 + count
    nodes = [tuple(float(v) for v in r) + ((0.0,) if dim == 2 else ()) for r in sections["nodes"]]
    check(len(nodes) == len(points) and all(math.dist(a, b) == 0 for a, b in zip(nodes, points)),
          "mesh.txt: its nodes are the vtu's points")
    if dim == 2:
        elements = [[int(v) - 1 for v in r[1:]] for r in sections["elements"]]
        check(all(int(r[0]) == len(r) - 1 for r in sections["elements"]), "mesh.txt: element sizes")
        check(sorted(tuple(sorted(e)) for e in elements) == sorted(tuple(sorted(f[0] for f in fs)) for fs in faces),
              "mesh.txt: elements are the vtu's cells")
        check(close(sum(polygon_area([nodes[i] for i in e]) for e in elements), domain_measure), "mesh.txt: area")
        check(all(polygon_area([nodes[i] for i in e]) > 0 for e in elements), "mesh.txt: counter-clockwise elements")
        edges = {(int(r[0]) - 1, int(r[1]) - 1) for r in sections["boundary"]}
        check(edges == {tuple(f) for f in boundary.values()}, "mesh.txt: boundary edges as the cells run them")
    else:
        tfaces = [[int(v) - 1 for v in r[1:]] for r in sections["faces"]]
        total = 0.0
        for r in sections["cells"]:
            fs = []
            for v in r[1:]:
                f = tfaces[abs(int(v)) - 1]
                fs.append(f if int(v) > 0 else list(reversed(f)))
            check(closed(fs), "mesh.txt: a cell's signed faces do not close")
            vol = polyhedron_volume([[nodes[i] for i in f] for f in fs])
            check(vol > 0, "mesh.txt: a cell's signed faces are not outward")
            total += vol
        check(close(total, domain_measure), "mesh.txt: volume %r" % total)
        bfaces = {tuple(sorted(tfaces[int(r[0]) - 1])) for r in sections["boundary"]}
        check(bfaces == set(boundary), "mesh.txt: boundary faces")
    check(len(sections.get("element_sites" if dim == 2 else "cell_sites", [])) == len(ids), "mesh.txt: sites")


def read_obj(path):
    vertices, groups, current = [], [], None
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0] == "#":
                continue
            if t[0] == "v":
                vertices.append(tuple(float(v) for v in t[1:4]))
            elif t[0] == "g":
                name = t[1]
                current = (int(name.split("_")[1]) if name.startswith("site_") else name, [])
                groups.append(current)
            elif t[0] == "f":
                current[1].append([int(v) - 1 for v in t[1:]])
    return vertices, groups


def read_off(path):
    with open(path) as f:
        tokens = f.read().split()
    check(tokens[0] == "OFF", "off: header")
    nv, nf = int(tokens[1]), int(tokens[2])
    k = 4
    vertices = []
    for _ in range(nv):
        vertices.append(tuple(float(v) for v in tokens[k:k + 3]))
        k += 3
    faces = []
    for _ in range(nf):
        size = int(tokens[k])
        faces.append([int(v) for v in tokens[k + 1:k + 1 + size]])
        k += 1 + size
    check(k == len(tokens), "off: trailing data")
    return vertices, faces


def main():
    directory, domain_measure = sys.argv[1], float(sys.argv[2])
    expected_boundary = float(sys.argv[3]) if len(sys.argv) > 3 else None
    expected_tags = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    report = json.load(open(directory + "/report.json"))
    dim = report["dim"]
    for key in ("dim", "n_sites", "n_empty", "energy", "f", "rho", "domain", "seed", "method", "stages",
                "total_seconds", "threads", "version", "cancelled", "metrics", "files"):
        check(key in report, "report.json lacks " + key)
    for key in ("hessian_variation", "shape_ratio", "modified_area"):
        h = report["metrics"].get(key, {})
        check(sum(h.get("histogram", [])) == h.get("count", -1), "report.json: %s histogram sums to count" % key)
    for stage in report["stages"]:
        check(set(stage) >= {"name", "seconds", "energy"}, "report.json: stage fields")
    for name in report["files"]:
        with open(directory + "/" + name):
            pass
    n_sites, n_cells_expected = report["n_sites"], report["n_sites"] - report["n_empty"]

    with open(directory + "/sites.csv") as f:
        rows = f.read().split("\n")
    check(rows[0] == ("x,y,w" if dim == 2 else "x,y,z,w"), "sites.csv header")
    check(len([r for r in rows[1:] if r]) == n_sites, "sites.csv rows")

    points, n_cells, arrays = read_vtu(directory + "/cells.vtu")
    cells, face_count = vtu_cells(points, n_cells, arrays, dim)
    ids = [c[0] for c in cells]
    sites = sorted(set(ids))
    check(len(sites) == n_cells_expected, "vtu: %d sites' cells, report says %d non-empty" % (len(sites), n_cells_expected))
    check(all(0 <= i < n_sites for i in ids), "vtu: site ids in range")
    cell_measures = arrays["area" if dim == 2 else "volume"]
    site_error = {}
    for k, ((site, measure, is_closed), stated) in enumerate(zip(cells, cell_measures)):
        check(measure > 0, "vtu: cell of site %d has measure %g (faces not outward?)" % (site, measure))
        check(close(measure, stated), "vtu: site %d measure %r, its cell data says %r" % (site, measure, stated))
        check(is_closed, "vtu: polyhedron of site %d is not closed" % site)
        site_error[site] = arrays["error"][k]
    total = sum(c[1] for c in cells)
    check(close(total, domain_measure), "vtu: total measure %r, domain %r" % (total, domain_measure))
    errors = sum(site_error.values())
    # After a cancel the reference energy is not computed (null, and said why):
    # the cells' errors are then the working rule's, as objective_energy.
    if report["energy"] is None:
        check(report.get("not_computed", "").startswith("interrupted"), "report: energy null without not_computed")
        check(report.get("cell_error_quadrature") == report.get("quadrature"), "report: cell errors not the working rule's")
        total_energy = report["objective_energy"]
    else:
        check(report.get("cell_error_quadrature") in (None, report.get("reference_quadrature")),
              "report: cell errors not the reference rule's")
        total_energy = report["energy"]
    check(close(errors, total_energy, 1e-9), "vtu: sum of error %r != energy %r" % (errors, total_energy))
    for name in ("hessian_variation", "shape_ratio", "modified_area", "fit_value"):
        check(len(arrays.get(name, [])) == n_cells, "vtu: cell data " + name)
    check(len(arrays.get("fit_gradient", [])) == 3 * n_cells, "vtu: fit_gradient is a 3-vector per cell")

    # Conformity, from the file alone.
    lo = [min(p[a] for p in points) for a in range(3)]
    hi = [max(p[a] for p in points) for a in range(3)]
    extent = max(hi[a] - lo[a] for a in range(3))
    keyed = sorted(range(len(points)), key=lambda i: points[i])
    duplicates = 0
    grid = {}
    h = 1e-12 * extent
    for i, p in enumerate(points):
        key = tuple(int(math.floor(p[a] / h)) if h > 0 else 0 for a in range(3))
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), []):
                        if max(abs(p[a] - points[j][a]) for a in range(3)) <= h:
                            duplicates += 1
        grid.setdefault(key, []).append(i)
    check(duplicates == 0, "vtu: %d pairs of points within 1e-12 of the extent" % duplicates)
    faces = cell_faces(arrays, n_cells, dim)  # per cell, its oriented faces (point ids)
    uses = {}
    for c, fs in enumerate(faces):
        for f in fs:
            key = tuple(sorted(f))
            uses.setdefault(key, []).append((c, f))
    bad = 0
    boundary = {}
    for key, u in uses.items():
        if len(u) == 1:
            boundary[key] = u[0][1]
        elif len(u) == 2:
            (c0, f0), (c1, f1) = u
            bad += c0 == c1 or not opposite(f0, f1)
        else:
            bad += 1
    check(bad == 0, "vtu: %d faces not shared by exactly two cells with opposite orientations" % bad)
    edges = set()
    for key in uses:
        f = uses[key][0][1]
        for k in range(len(f) if dim == 3 else 1):
            e = (f[k], f[(k + 1) % len(f)])
            edges.add((min(e), max(e)))
    hanging = count_hanging(points, edges)
    check(hanging == 0, "vtu: %d points on the interior of an edge (hanging nodes)" % hanging)
    boundary_measure = sum(face_measure([points[i] for i in f], dim) for f in boundary.values())
    if expected_boundary is not None:
        check(close(boundary_measure, expected_boundary), "vtu: boundary faces measure %r, the domain's boundary %r" %
              (boundary_measure, expected_boundary))

    # boundary.vtu: the boundary faces, tagged.
    bpoints, b_cells, barrays = read_vtu(directory + "/boundary.vtu")
    check(bpoints == points, "boundary.vtu: the points of cells.vtu")
    start, tags = 0, {}
    seen = set()
    for c in range(b_cells):
        f = barrays["connectivity"][start:barrays["offsets"][c]]
        start = barrays["offsets"][c]
        seen.add(tuple(sorted(f)))
        m = face_measure([points[i] for i in f], dim)
        tags[barrays["tag"][c]] = tags.get(barrays["tag"][c], 0.0) + m
        if dim == 2:
            check(tuple(f) == tuple(boundary.get(tuple(sorted(f)), ())), "boundary.vtu: edge %r not as its cell runs it" % (f,))
    check(seen == set(boundary), "boundary.vtu: %d faces, cells.vtu has %d used once" % (len(seen), len(boundary)))
    for tag, m in expected_tags.items():
        check(close(tags.get(int(tag), 0.0), m), "boundary.vtu: tag %s measures %r, expected %r" % (tag, tags.get(int(tag), 0.0), m))

    # fit.vtu: affine on each cell, matching cells.vtu's fit_value and fit_gradient.
    fpoints, f_cells, farrays = read_vtu(directory + "/fit.vtu", point_data=True)
    check(f_cells == n_cells and farrays["site_id"] == arrays["site_id"], "fit.vtu: the cells of cells.vtu")
    start, worst = 0, 0.0
    centroid = cell_centroids(points, faces, dim)
    site_cells = {}
    for c in range(n_cells):
        site_cells.setdefault(ids[c], []).append(c)
    for c in range(n_cells):
        pts = farrays["connectivity"][start:farrays["offsets"][c]]
        start = farrays["offsets"][c]
        # The site's centroid (its cells together).
        tot = sum(cells[k][1] for k in site_cells[ids[c]])
        x0 = [sum(cells[k][1] * centroid[k][a] for k in site_cells[ids[c]]) / tot for a in range(3)]
        g = arrays["fit_gradient"][3 * c:3 * c + 3]
        for i in pts:
            predicted = arrays["fit_value"][c] + sum(g[a] * (fpoints[i][a] - x0[a]) for a in range(3))
            worst = max(worst, abs(farrays["fit"][i] - predicted))
    scale = max(1.0, max(abs(v) for v in farrays["fit"]))
    check(worst <= 1e-8 * scale, "fit.vtu: the point field is off the cells' fits by %g" % worst)

    # mesh.off / mesh.obj: shared vertices.
    vertices, offfaces = read_off(directory + "/mesh.off")
    check(len(vertices) == len(points), "off: vertex count %d, vtu %d" % (len(vertices), len(points)))
    if dim == 2:
        check(len(offfaces) == n_cells, "off: one face per cell")
        off_total = sum(polygon_area([vertices[i] for i in f]) for f in offfaces)
        check(close(off_total, domain_measure), "off: total measure %r" % off_total)
    else:
        check(len(offfaces) == len(uses), "off: %d faces, the vtu cells have %d distinct" % (len(offfaces), len(uses)))
    vertices, groups = read_obj(directory + "/mesh.obj")
    if dim == 2:
        check(sorted(g[0] for g in groups) == sorted(ids), "obj: a group per cell, named by site")
        obj_total = sum(polygon_area([vertices[i] for i in f]) for g in groups for f in g[1])
    else:
        named = dict(groups)
        obj_total = polyhedron_volume([[vertices[i] for i in f] for f in named.get("boundary", [])])
    check(close(obj_total, domain_measure), "obj: measure %r" % obj_total)

    # mesh.txt: the same cells from the text format.
    check_text(directory + "/mesh.txt", dim, points, faces, ids, domain_measure, boundary)

    pictures = ["mesh.svg", "fitted.svg"] if dim == 2 else ["cutaway.svg", "exterior.svg"]
    for name in pictures + ["histograms.svg"]:
        root = ET.parse(directory + "/" + name).getroot()
        check(root.tag.endswith("svg"), name + ": not SVG")
        polygons = root.findall(".//{http://www.w3.org/2000/svg}polygon")
        if name == "mesh.svg":  # multi-part cells are paths
            shapes = len(polygons) + len(root.findall(".//{http://www.w3.org/2000/svg}path"))
            check(shapes == len(sites), "mesh.svg: %d shapes for %d cells" % (shapes, len(sites)))
        elif name != "histograms.svg":
            check(len(polygons) > 0, name + ": no polygons")
        if name != "histograms.svg":
            check(root.find(".//{http://www.w3.org/2000/svg}linearGradient") is not None, name + ": no colour bar")

    for f in failures:
        print("FAIL:", directory, f)
    print("%s: %d cells, total measure %.15g (domain %.15g), %d problems" %
          (directory, n_cells, total, domain_measure, len(failures)))
    print("%d sites with a cell, %d cells more (disconnected sites)" % (len(sites), n_cells - len(sites)))
    sys.exit(1 if failures else 0)


main()
