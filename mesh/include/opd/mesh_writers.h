// Files of a PolytopalMesh, each written whole or not at all (AtomicFile);
// every writer throws std::runtime_error if its file cannot be written.
// Formats are described in docs/mesh.md. Points and nodes are shared in every
// file except write_fit_vtu's, whose points are duplicated per cell (the fit
// is discontinuous). Node numbering is the mesh's in all files (0-based in
// VTU / OFF, 1-based in OBJ and in the text formats).
#pragma once

#include <string>
#include <vector>

#include "opd/linear_fit.h"
#include "opd/polytopal_mesh.h"

namespace opd {

// Per-site data written as cell data: values[site * components + k]. A site
// written as several cells (a disconnected cell) repeats its values.
struct SiteField {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

// cells.vtu: VTK XML UnstructuredGrid (ASCII). 2D cells VTK_POLYGON (z = 0,
// counter-clockwise); 3D cells VTK_POLYHEDRON with `faces` / `faceoffsets`,
// each face outward. Cell data: site_id, area / volume (from the nodes), then
// `fields`. Cells are written in ascending order of their node count (stable
// in cell order): meshio 5 groups polyhedra by node count and assigns cell
// data as if the file were so ordered (and reads 2D polygons as one block per
// size). site_id maps each written cell back.
template <int D>
void write_cells_vtu(const std::string& path, const PolytopalMesh<D>& mesh, const std::vector<SiteField>& fields);

// The fit P_i* as a discontinuous piecewise-linear point field `fit` (and the
// cell data site_id): every cell has its own copies of its nodes (the only
// file with duplicated points), in the cell order of write_cells_vtu.
template <int D>
void write_fit_vtu(const std::string& path, const PolytopalMesh<D>& mesh, const std::vector<LinearFit<D>>& fit);

// boundary.vtu: the boundary faces (2D VTK_LINE, 3D VTK_POLYGON, outward: the
// domain on the left of a 2D edge) on all the mesh's nodes, cell data `tag`
// (the group if >= 0, else the face id), `face_id`, `group`, `site_id`.
template <int D>
void write_boundary_vtu(const std::string& path, const PolytopalMesh<D>& mesh);

// OFF / OBJ with shared vertices: 2D one polygon per cell (z = 0, counter-
// clockwise); 3D every face once (oriented outward from face_cell[0]). OBJ
// groups faces: 2D `g site_<id>` per cell; 3D `g interior`, `g boundary`.
template <int D>
void write_mesh_off(const std::string& path, const PolytopalMesh<D>& mesh);
template <int D>
void write_mesh_obj(const std::string& path, const PolytopalMesh<D>& mesh);

// 2D: the PolyMesher-style text file (nodes, element node loops, boundary
// edges with tags; 1-based). 3D: nodes, faces (node loops), cells (signed
// 1-based face ids), boundary faces with tags. docs/mesh.md has both layouts.
void write_polygon_mesh_text(const std::string& path, const PolytopalMesh<2>& mesh);
void write_polyhedral_mesh_text(const std::string& path, const PolytopalMesh<3>& mesh);

}  // namespace opd
