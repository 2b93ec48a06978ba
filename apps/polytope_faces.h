// One convex part of a cell as the writers hand it out: the vertices its faces
// use and the faces (2D: the polygon itself; 3D: the facets).
//
// Where more than D planes meet (a mesh vertex shared by many pieces, a lattice
// of sites), clipping leaves several copies of one vertex and facets of zero
// area between them. They are valid for our own integrals but clutter the files
// and trip some readers, so coincident corners (within 1e-12 of the part's
// size) become one, and faces left with fewer than three corners are dropped.
#pragma once

#include <vector>

#include "opd/power_diagram.h"

namespace opd::app {

struct PolytopeFaces {
  std::vector<int> vertex;  // the part's vertices that faces use (indices into its array), ascending
  std::vector<int> corner;  // face corners, indices into `vertex`
  std::vector<int> first;   // face f is corner[first[f] .. first[f + 1])
  int face_count() const { return int(first.size()) - 1; }
  int face_size(int f) const { return first[f + 1] - first[f]; }
};

template <int D>
PolytopeFaces polytope_faces(const CellView<D>& part);

}  // namespace opd::app
