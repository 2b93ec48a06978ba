// Triangle and tetrahedral meshes as domains.
//
// Formats, chosen by the file name's extension:
// - `.msh`: Gmsh MSH 4 ASCII ($MeshFormat 4.x 0 8, $Nodes, $Elements); uses its
//   tetrahedra (type 4) if any, else its triangles (type 2); other elements
//   (points, lines, quads...) are skipped.
// - `.mesh`: Medit ASCII (Dimension, Vertices, Triangles, Tetrahedra; other
//   sections skipped).
// - `.node` / `.ele`: TetGen (or Triangle, for 2D) — the pair FILE.node and
//   FILE.ele is read whichever of the two is named.
// A mesh with tetrahedra is 3D; one with only triangles is 2D (its nodes must
// share one z). Orientation: every element must have the same orientation as
// the others; a mesh of only negatively oriented elements is flipped as a
// whole (tools differ in convention), but an element whose orientation
// disagrees with the mesh's (an inverted element) or that has no volume / area
// is an error. So are elements that overlap: two nodes used by elements at the
// same position (within 1e-12 of the mesh's extent), two elements on the same
// nodes, and any two elements whose interiors intersect (elements sharing a
// facet, an edge or a vertex do not). The domain is the union of the elements
// and its measure their sum, which is only right when they do not overlap.
// Errors name FILE:LINE (missing node ids, truncated files, unknown versions,
// bad numbers, the second of two coincident nodes, both overlapping elements...).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "opd/domain.h"

namespace opd {

struct SimplexMesh {
  int dimension = 0;                        // 2: triangles, 3: tetrahedra
  std::vector<Vec3> points;                 // z = 0 (or constant) in 2D
  std::vector<std::array<int, 4>> cells;    // 0-based point indices; [3] unused in 2D
  std::vector<int> cell_line;               // source line of each cell
  std::vector<std::string> cell_file;       // source file of each cell (.ele for TetGen)
  std::vector<int> point_line;              // source line of each point (may be empty: no lines known)
  std::string point_file;                   // source file of the points (.node for TetGen)
  std::vector<long> point_id;               // Gmsh: the node tag of each point (empty for other formats)
};

// Reads a mesh; elements are returned as in the file (orientation unchecked).
SimplexMesh read_mesh_file(const std::string& path);
int mesh_file_dimension(const std::string& path);
// Checks orientation and overlaps (see above) and builds the domain.
Domain2 mesh_file_domain2(const std::string& path);
Domain3 mesh_file_domain3(const std::string& path);
Domain2 mesh_domain2(SimplexMesh mesh, const std::string& name);
Domain3 mesh_domain3(SimplexMesh mesh, const std::string& name);

}  // namespace opd
