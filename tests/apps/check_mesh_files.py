#!/usr/bin/env python3
"""Reads back the files of `opd mesh -o DIR` with readers of its own (Python
standard library only) and checks them against the geometry, not against opd:

- cells.vtu: counts, site ids, every cell's measure from its own polygon
  (shoelace) or polyhedron (divergence theorem over its faces, which must be
  positive: the faces point outward), equal to the `area` / `volume` array,
  total = the domain's measure (given on the command line, computed by the
  test); 3D cells closed (every edge used once in each direction);
- cells.obj and cells.off: same cells, same total measure;
- sites.csv, report.json, the SVG pictures: well formed, one polygon per cell.

Usage: check_mesh_files.py DIR DOMAIN_MEASURE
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


def read_vtu(path):
    root = ET.parse(path).getroot()
    check(root.tag == "VTKFile" and root.get("type") == "UnstructuredGrid", "vtu: not an UnstructuredGrid")
    piece = root.find("UnstructuredGrid/Piece")
    arrays = {}
    for section in ("Points", "Cells", "CellData"):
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
                current = (int(t[1].split("_")[1]), [])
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

    # A VTK cell per convex part of a cell (several on non-convex domains).
    points, n_cells, arrays = read_vtu(directory + "/cells.vtu")
    cells, face_count = vtu_cells(points, n_cells, arrays, dim)
    ids = [c[0] for c in cells]
    sites = sorted(set(ids))
    check(len(sites) == n_cells_expected, "vtu: %d sites' cells, report says %d non-empty" % (len(sites), n_cells_expected))
    check(ids == sorted(ids) and all(0 <= i < n_sites for i in ids), "vtu: site ids in order, in range")
    parts = arrays["part"]
    check(all(parts[k] == (parts[k - 1] + 1 if k and ids[k] == ids[k - 1] else 0) for k in range(n_cells)),
          "vtu: parts of a site numbered 0, 1, ...")
    part_measures = arrays["part_area" if dim == 2 else "part_volume"]
    cell_measures = arrays["area" if dim == 2 else "volume"]
    per_site, site_measure, site_error = {}, {}, {}
    for k, ((site, measure, is_closed), stated) in enumerate(zip(cells, part_measures)):
        check(measure > 0, "vtu: cell of site %d has measure %g (faces not outward?)" % (site, measure))
        check(close(measure, stated), "vtu: site %d measure %r, its cell data says %r" % (site, measure, stated))
        check(is_closed, "vtu: polyhedron of site %d is not closed" % site)
        per_site[site] = per_site.get(site, 0.0) + measure
        site_measure[site] = cell_measures[k]
        site_error[site] = arrays["error"][k]
    for site in sites:
        check(close(per_site[site], site_measure[site]), "vtu: parts of site %d add up to %r, not %r" %
              (site, per_site[site], site_measure[site]))
    total = sum(c[1] for c in cells)
    check(close(total, domain_measure), "vtu: total measure %r, domain %r" % (total, domain_measure))
    errors = sum(site_error.values())
    check(close(errors, report["energy"], 1e-9), "vtu: sum of error %r != energy %r" % (errors, report["energy"]))
    for name in ("hessian_variation", "shape_ratio", "modified_area"):
        check(len(arrays.get(name, [])) == n_cells, "vtu: cell data " + name)

    vertices, groups = read_obj(directory + "/cells.obj")
    check([g[0] for g in groups] == sites, "obj: groups are the VTU's site ids")
    if dim == 2:
        obj_total = sum(polygon_area([vertices[i] for i in f]) for g in groups for f in g[1])
    else:
        obj_total = sum(polyhedron_volume([[vertices[i] for i in f] for f in g[1]]) for g in groups)
    check(close(obj_total, domain_measure), "obj: total measure %r" % obj_total)

    vertices, faces = read_off(directory + "/cells.off")
    check(len(vertices) == len(points), "off: vertex count %d, vtu %d" % (len(vertices), len(points)))
    if dim == 2:
        check(len(faces) == n_cells, "off: one face per cell")
        off_total = sum(polygon_area([vertices[i] for i in f]) for f in faces)
    else:
        check(len(faces) == face_count, "off: %d faces, the vtu cells have %d" % (len(faces), face_count))
        off_total = polyhedron_volume([[vertices[i] for i in f] for f in faces])
    check(close(off_total, domain_measure), "off: total measure %r" % off_total)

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
    print("%d sites with a cell, %d with several parts" % (len(sites), n_cells - len(sites)))
    sys.exit(1 if failures else 0)


main()
