#!/usr/bin/python3
"""VTK 9.1 polyhedron volumes (issue 32, docs/cli.md): vtkCellSizeFilter on an
opd cells.vtu against its exact `volume` array, for the cells as written and
rebuilt with equivalent face encodings; then vtkIntegrateAttributes, the
tetrahedra of vtkPolyhedron::Triangulate and the faces through vtkMassProperties.
Usage: /usr/bin/python3 bench/vtk_polyhedron_volumes.py DIR/cells.vtu"""
import sys
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy
r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()
grid = g = r.GetOutput()
ref = vtk_to_numpy(grid.GetCellData().GetArray("volume"))
def sizes(g):
    f = vtk.vtkCellSizeFilter(); f.SetInputData(g); f.Update()
    return vtk_to_numpy(f.GetOutput().GetCellData().GetArray("Volume"))
def report(name, g):
    v = sizes(g); bad = np.abs(v - ref) > 1e-9 * np.abs(ref)
    print(f"{name}: sum {v.sum():.6f} (exact {ref.sum():.6f}), {bad.sum()} of {len(v)} cells off, worst rel {np.max(np.abs(v-ref)/ref):.3g}")
    return bad
bad = report("as written", grid)
def rebuild(transform):
    g = vtk.vtkUnstructuredGrid(); g.SetPoints(grid.GetPoints())
    for c in range(grid.GetNumberOfCells()):
        cell = grid.GetCell(c)
        faces = []
        for k in range(cell.GetNumberOfFaces()):
            fc = cell.GetFace(k); faces.append([fc.GetPointId(j) for j in range(fc.GetNumberOfPoints())])
        pts = [cell.GetPointId(j) for j in range(cell.GetNumberOfPoints())]
        pts, faces = transform(pts, faces)
        stream = []
        for f in faces: stream += [len(f)] + f
        ids = vtk.vtkIdList()
        for p in pts: ids.InsertNextId(p)
        fs = vtk.vtkIdList()
        for p in stream: fs.InsertNextId(p)
        full = vtk.vtkIdList(); full.InsertNextId(len(faces))
        for p in stream: full.InsertNextId(p)
        g.InsertNextCell(vtk.VTK_POLYHEDRON, full)
    return g
report("rebuilt as is", rebuild(lambda p, f: (p, f)))
report("faces fan-triangulated", rebuild(lambda p, f: (p, [[x[0], x[i], x[i+1]] for x in f for i in range(1, len(x)-1)])))
report("faces rotated (each starts at its 2nd corner)", rebuild(lambda p, f: (p, [x[1:] + x[:1] for x in f])))
report("face order reversed", rebuild(lambda p, f: (p, f[::-1])))
report("faces reversed orientation", rebuild(lambda p, f: (p, [x[::-1] for x in f])))
idx = np.nonzero(bad)[0][:3]
for c in idx:
    cell = grid.GetCell(int(c))
    print("cell", c, "points", cell.GetNumberOfPoints(), "faces", cell.GetNumberOfFaces(), "vtk", sizes(grid)[c], "exact", ref[c])
ia = vtk.vtkIntegrateAttributes(); ia.SetInputData(g); ia.Update()
print("IntegrateAttributes volume", vtk_to_numpy(ia.GetOutput().GetCellData().GetArray("Volume")), "exact", ref.sum())
tot = 0; worst = 0
for c in range(g.GetNumberOfCells()):
    cell = g.GetCell(c)
    ids = vtk.vtkIdList(); pts = vtk.vtkPoints()
    cell.Triangulate(0, ids, pts)
    v = 0
    P = vtk_to_numpy(pts.GetData())
    for k in range(0, P.shape[0], 4):
        a, b, cc, d = P[k:k+4]
        v += abs(np.dot(b - a, np.cross(cc - a, d - a))) / 6
    tot += v; worst = max(worst, abs(v - ref[c]) / ref[c])
print("Triangulate() tets: sum", tot, "worst rel", worst)
# Is the cell's own volume method exact? (vtkPolyhedron has no public volume; use vtkMassProperties on its faces)
tot = 0
for c in range(g.GetNumberOfCells()):
    cell = g.GetCell(c)
    poly = vtk.vtkPolyData(); poly.SetPoints(cell.GetPoints()); polys = vtk.vtkCellArray()
    for k in range(cell.GetNumberOfFaces()):
        f = cell.GetFace(k); polys.InsertNextCell(f.GetNumberOfPoints())
        for j in range(f.GetNumberOfPoints()):
            polys.InsertCellPoint(cell.GetPointIds().IsId(f.GetPointId(j)))
    poly.SetPolys(polys)
    t = vtk.vtkTriangleFilter(); t.SetInputData(poly); m = vtk.vtkMassProperties(); m.SetInputConnection(t.GetOutputPort()); m.Update()
    tot += m.GetVolume()
print("faces -> vtkMassProperties: sum", tot)
# The workaround a writer could use: each cell as tetrahedra (its centroid
# joined to a fan of each face), cell data `site` repeated.
tets = vtk.vtkUnstructuredGrid()
points = vtk.vtkPoints(); points.DeepCopy(g.GetPoints()); tets.SetPoints(points)
site = []
for c in range(g.GetNumberOfCells()):
    cell = g.GetCell(c)
    P = vtk_to_numpy(cell.GetPoints().GetData())
    centre = points.InsertNextPoint(*P.mean(axis=0))
    for k in range(cell.GetNumberOfFaces()):
        f = cell.GetFace(k); ids = [f.GetPointId(j) for j in range(f.GetNumberOfPoints())]
        for i in range(1, len(ids) - 1):
            tets.InsertNextCell(vtk.VTK_TETRA, 4, [centre, ids[0], ids[i], ids[i + 1]])
            site.append(c)
f = vtk.vtkCellSizeFilter(); f.SetInputData(tets); f.Update()
v = vtk_to_numpy(f.GetOutput().GetCellData().GetArray("Volume"))
per_cell = np.bincount(np.array(site), weights=np.abs(v), minlength=len(ref))
print(f"as tetrahedra (centroid + face fans): vtkCellSizeFilter sum {per_cell.sum():.6f}, worst cell rel {np.max(np.abs(per_cell - ref) / ref):.3g}")
