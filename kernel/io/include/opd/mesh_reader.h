// Triangle and tetrahedral meshes as domains.
//
// Formats, chosen by the file name's extension:
// - `.msh`: Gmsh MSH 4 ASCII ($MeshFormat 4.x 0 8, $Nodes, $Elements); uses its
//   tetrahedra (type 4) if any, else its triangles (type 2); its boundary
//   elements (2D: lines, type 1; 3D: triangles) and the physical tags of their
//   entities ($Entities) become SimplexMesh::facets / facet_group; other
//   elements (points, quads...) are skipped.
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
// A 2D mesh must cover at least 5e-7 of its extent squared (as polygon files:
// a thinner domain's cells cannot be cut out to 1e-9 of its area).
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
  // Boundary elements given in the file (Gmsh: 2D its lines, 3D its triangles),
  // 0-based points ([2] unused in 2D), and the first physical tag of each
  // element's entity ($Entities), -1 if none. Empty for the other formats.
  std::vector<std::array<int, 3>> facets;
  std::vector<int> facet_group;
  std::vector<long> point_id;               // Gmsh: the node tag of each point (empty for other formats)
};

// Reads a mesh; elements are returned as in the file (orientation unchecked).
SimplexMesh read_mesh_file(const std::string& path);
int mesh_file_dimension(const std::string& path);
// Checks orientation and overlaps (see above) and builds the domain. Its
// boundary faces are tagged (BoundaryTag) with their index in the boundary
// list and the physical group of the `facets` element on the same nodes.
// D = 2 (triangles) or 3 (tetrahedra); a mesh of the other dimension is an error.
template <int D>
Domain<D> mesh_file_domain(const std::string& path);
template <int D>
Domain<D> mesh_domain(SimplexMesh mesh, const std::string& name);
template <>
Domain<2> mesh_file_domain<2>(const std::string& path);
template <>
Domain<3> mesh_file_domain<3>(const std::string& path);
template <>
Domain<2> mesh_domain<2>(SimplexMesh mesh, const std::string& name);
template <>
Domain<3> mesh_domain<3>(SimplexMesh mesh, const std::string& name);

}  // namespace opd
