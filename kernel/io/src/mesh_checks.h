// The checks a simplex mesh passes before it becomes a domain (see
// mesh_reader.h): one orientation, no degenerate element, no coincident
// nodes, duplicate or overlapping elements. Each throws std::invalid_argument
// naming FILE:LINE.
#pragma once

#include <string>

#include "opd/mesh_reader.h"

namespace opd {

// Flips a negatively oriented mesh as a whole; an element against the
// majority is inverted, a flat one degenerate.
void orient(SimplexMesh& m, const std::string& name);
template <int D>
void check_overlaps(const SimplexMesh& m);

}  // namespace opd
