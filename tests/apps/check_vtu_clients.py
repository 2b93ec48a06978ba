#!/usr/bin/env python3
"""Reads cells.vtu with the real clients, meshio and VTK (Debian's python3-meshio
and python3-vtk9), and checks the total measure against the domain's, the cell
count and the site ids. A client that is missing or cannot read the file is
reported, and skipped, with the reason printed; a wrong answer fails.

Usage: check_vtu_clients.py FILE.vtu DIM N_CELLS DOMAIN_MEASURE
"""
import sys

path, dim, n_cells, domain_measure = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
failures = []


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def polygon_area(p):
    return sum(p[k][0] * p[(k + 1) % len(p)][1] - p[(k + 1) % len(p)][0] * p[k][1] for k in range(len(p))) / 2


def polyhedron_volume(faces):
    v = 0.0
    for f in faces:
        for k in range(1, len(f) - 1):
            a, b, c = f[0], f[k], f[k + 1]
            v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                  + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6
    return v


def with_meshio():
    try:
        import meshio
    except ImportError as e:
        print("SKIP meshio: cannot import it (%s); install python3-meshio" % e)
        return
    site_data = True
    try:
        mesh = meshio.read(path)
    except ValueError as e:
        # meshio 5.0 (Debian 12) splits polyhedra into blocks by point count but
        # not their cell data, and refuses the file ("Incompatible cell data").
        # Its geometry is still checked, from a copy without the cell data.
        print("NOTE meshio %s cannot read these cells with their cell data (%s);"
              " checking the geometry of a copy without it" % (meshio.__version__, e))
        import os
        import re
        import tempfile
        text = re.sub(r"<CellData.*?</CellData>", "", open(path).read(), flags=re.S)
        with tempfile.NamedTemporaryFile("w", suffix=".vtu", delete=False) as copy:
            copy.write(text)
        try:
            mesh = meshio.read(copy.name)
        finally:
            os.unlink(copy.name)
        site_data = False
    points = mesh.points
    total, count = 0.0, 0
    for block in mesh.cells:
        for cell in block.data:
            count += 1
            if dim == 2:
                total += polygon_area([points[i] for i in cell])
            else:  # meshio gives a polyhedron as its list of faces (point ids)
                total += polyhedron_volume([[points[i] for i in face] for face in cell])
    site_ids = [int(v) for data in mesh.cell_data["site_id"] for v in data] if site_data else []
    print("meshio %s: %d cells, total measure %.15g" % (meshio.__version__, count, total))
    if count != n_cells or not close(total, domain_measure):
        failures.append("meshio: %d cells, total %r (expected %d, %r)" % (count, total, n_cells, domain_measure))
    # meshio regroups cells into blocks by type (polyhedra: by point count), so
    # the ids come block by block: one per cell (a site's parts share one).
    if site_data and len(site_ids) != count:
        failures.append("meshio: not one site id per cell")


def with_vtk():
    try:
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
        from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
        from vtkmodules.vtkCommonCore import vtkVersion
    except ImportError as e:
        print("SKIP vtk: cannot import it (%s); install python3-vtk9" % e)
        return
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    grid = reader.GetOutput()
    sizes = vtkCellSizeFilter()
    sizes.SetInputData(grid)
    sizes.Update()
    data = sizes.GetOutput().GetCellData().GetArray("Area" if dim == 2 else "Volume")
    total = sum(data.GetValue(c) for c in range(data.GetNumberOfTuples()))
    # VTK's own cells, faces as VTK hands them out: each cell's volume by the
    # divergence theorem over them (sign: orientation), against the filter's.
    negative, faces_total, gained = 0, 0.0, 0
    if dim == 3:
        for c in range(grid.GetNumberOfCells()):
            cell = grid.GetCell(c)
            faces = []
            for k in range(cell.GetNumberOfFaces()):
                face = cell.GetFace(k)
                faces.append([face.GetPoints().GetPoint(j) for j in range(face.GetNumberOfPoints())])
            volume = polyhedron_volume(faces)
            faces_total += volume
            if volume <= 0:
                negative += 1
            if data.GetValue(c) > volume + 1e-12 * max(1.0, volume):
                gained += 1
    ids = grid.GetCellData().GetArray("site_id")
    site_ids = [int(ids.GetValue(c)) for c in range(ids.GetNumberOfTuples())]
    print("vtk %s: %d cells, total measure %.15g (vtkCellSizeFilter)%s" %
          (vtkVersion.GetVTKVersion(), grid.GetNumberOfCells(), total,
           ", %.15g over VTK's faces, %d cells with inward faces" % (faces_total, negative)
           if dim == 3 else ""))
    # vtkCellSizeFilter integrates a polyhedron over a tetrahedralization of its
    # points (vtkOrderedTriangulator), which drops slivers under nearly coplanar
    # neighbouring faces: 2 of 115 cells of the tetrahedral L-block lost 5e-4 and
    # 9e-4 of their volume (7e-6 of the total); with other sites 4 of 122 lost up
    # to 2% (3.1e-4 of the total). Each VTK cell is one convex part, and tetrahedra
    # on its points lie inside it, so the filter can lose volume, never gain it.
    # So in 3D the faces VTK read must enclose the domain's volume to 1e-9, no
    # cell may come out larger by the filter, and its total is held to 1e-3;
    # 2D areas to 1e-9.
    if dim == 3 and (not close(faces_total, domain_measure) or negative or gained):
        failures.append("vtk: faces of %d cells enclose %r, %d inward, %d larger by the filter"
                        " (expected %r)" % (grid.GetNumberOfCells(), faces_total, negative,
                                            gained, domain_measure))
    tolerance = 1e-9 if dim == 2 else 1e-3
    if grid.GetNumberOfCells() != n_cells or not close(total, domain_measure, tolerance):
        failures.append("vtk: %d cells, total %r (expected %d, %r)" %
                        (grid.GetNumberOfCells(), total, n_cells, domain_measure))
    if site_ids != sorted(site_ids):
        failures.append("vtk: site ids not in order")


with_meshio()
with_vtk()
for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
