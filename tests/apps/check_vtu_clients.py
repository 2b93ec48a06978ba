#!/usr/bin/env python3
"""Reads cells.vtu with the real clients, meshio and VTK (Debian's python3-meshio
and python3-vtk9), and checks the total measure against the domain's, the cell
count, the site ids and that meshio 5 reads every cell data array (3D too);
VTK also reads boundary.vtu and fit.vtu of the same directory. A client that is missing or cannot read the file is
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
        # meshio 5.0 groups polyhedra by point count and assigns cell data as
        # if the file were in that order; cells.vtu is written so.
        failures.append("meshio %s cannot read the file with its cell data: %s" % (meshio.__version__, e))
        return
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
    # meshio regroups cells into blocks by type (polyhedra: by point count);
    # cells.vtu is in that order, so its cell data reads back cell for cell.
    if site_data and len(site_ids) != count:
        failures.append("meshio: not one site id per cell")
    for name, data in mesh.cell_data.items():
        if sum(len(d) for d in data) != count:
            failures.append("meshio: cell data %s has %d values for %d cells" % (name, sum(len(d) for d in data), count))
    if dim == 3 and "fit_gradient" in mesh.cell_data:
        if any(d.shape[1:] != (3,) for d in mesh.cell_data["fit_gradient"]):
            failures.append("meshio: fit_gradient is not a 3-vector")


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
            if data.GetValue(c) > volume * (1 + 1e-2) + 1e-12:
                gained += 1
    ids = grid.GetCellData().GetArray("site_id")
    site_ids = [int(ids.GetValue(c)) for c in range(ids.GetNumberOfTuples())]
    print("vtk %s: %d cells, total measure %.15g (vtkCellSizeFilter)%s" %
          (vtkVersion.GetVTKVersion(), grid.GetNumberOfCells(), total,
           ", %.15g over VTK's faces, %d cells with inward faces" % (faces_total, negative)
           if dim == 3 else ""))
    # vtkCellSizeFilter triangulates polygons and tetrahedralizes polyhedra on
    # their points, which is wrong for non-convex cells (a site's merged parts
    # on a non-convex domain: a cell wrapping round a hole's corner came out
    # 40% larger) and drops slivers under nearly coplanar faces. So the
    # measures are computed from the geometry VTK hands out (2D: its points in
    # order, shoelace; 3D: its faces, divergence theorem), held to 1e-9, and
    # the filter's total is only printed.
    own_total = faces_total
    if dim == 2:
        own_total = 0.0
        for c in range(grid.GetNumberOfCells()):
            cell = grid.GetCell(c)
            own_total += polygon_area([cell.GetPoints().GetPoint(j) for j in range(cell.GetNumberOfPoints())])
    if not close(own_total, domain_measure) or negative:
        failures.append("vtk: %d cells enclose %r, %d inward (expected %r)" %
                        (grid.GetNumberOfCells(), own_total, negative, domain_measure))
    if grid.GetNumberOfCells() != n_cells:
        failures.append("vtk: %d cells (expected %d)" % (grid.GetNumberOfCells(), n_cells))
    if not close(total, domain_measure, 1e-9):
        print("NOTE vtkCellSizeFilter's total %r differs from the domain's %r (non-convex cells; %d cells larger by it)"
              % (total, domain_measure, gained))
    if len(site_ids) != grid.GetNumberOfCells():
        failures.append("vtk: not one site id per cell")
    # The other files of the directory: VTK reads them, with their arrays.
    import os
    directory = os.path.dirname(path)
    for name, arrays in (("boundary.vtu", ["tag", "face_id", "group", "site_id"]), ("fit.vtu", ["site_id"])):
        r = vtkXMLUnstructuredGridReader()
        r.SetFileName(os.path.join(directory, name))
        r.Update()
        g = r.GetOutput()
        if g.GetNumberOfCells() == 0:
            failures.append("vtk: %s has no cells" % name)
        for a in arrays:
            if g.GetCellData().GetArray(a) is None:
                failures.append("vtk: %s lacks cell data %s" % (name, a))
        if name == "fit.vtu" and (g.GetPointData().GetArray("fit") is None or g.GetNumberOfCells() != n_cells):
            failures.append("vtk: fit.vtu lacks the point data fit or has %d cells" % g.GetNumberOfCells())
        print("vtk: %s: %d points, %d cells" % (name, g.GetNumberOfPoints(), g.GetNumberOfCells()))


with_meshio()
with_vtk()
for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
