// Readers of the mesh formats (mesh_reader.h lists them). Each returns the
// elements as in the file, orientation and overlaps unchecked; errors name
// FILE:LINE.
#pragma once

#include <string>

#include "opd/mesh_reader.h"

namespace opd {

SimplexMesh read_gmsh(const std::string& path);
SimplexMesh read_medit(const std::string& path);
// `base` without its extension: reads base.node and base.ele.
SimplexMesh read_tetgen(const std::string& base);

}  // namespace opd
