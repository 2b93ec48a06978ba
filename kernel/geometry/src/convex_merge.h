// Greedy merging of adjacent convex cells of a mesh into larger convex pieces
// (the 3D analogue of Hertel–Mehlhorn): a tetrahedral mesh of a bracket is a
// few thousand tetrahedra but a few dozen convex parts, and a restricted power
// cell costs one clip per piece it overlaps, and its quadrature one fan per part.
#pragma once

#include <vector>

#include "opd/geometry.h"

namespace opd {

// A convex polytope of the mesh: its facet planes (outward, unit normals) with
// their tags (kDomainBoundary or kInteriorFace), its vertices (indices into the
// mesh's points, sorted) and its measure.
template <int D>
struct MeshCell {
  std::vector<HalfSpace<D>> plane;
  std::vector<int> tag;
  std::vector<int> vertex;
  double measure = 0;
};

// Merges cells across their shared facets while the union stays convex, in a
// fixed order (the result depends only on the input). `adjacent` lists pairs
// of cells that share a facet. Two cells are merged when exactly one plane of
// one is the other's reversed (their interface), every vertex of each lies on
// the inner side of every other plane of the other (within `tolerance`): then
// the union is the intersection of the remaining planes. Coplanar planes of
// the two become one and must have the same tag.
template <int D>
std::vector<MeshCell<D>> merge_convex_cells(std::vector<MeshCell<D>> cells,
                                            const std::vector<std::pair<int, int>>& adjacent,
                                            const std::vector<Vec<D>>& points, double tolerance);

}  // namespace opd
