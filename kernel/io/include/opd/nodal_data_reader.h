// Values at the nodes of a triangle / tetrahedral mesh, read from a file, for
// MeshField (mesh_field.h).
//
// Formats, chosen by the file name's extension:
// - `.msh`: Gmsh MSH 4 ASCII. The mesh as mesh_reader.h reads it (its
//   tetrahedra if any, else its triangles: P1 elements, types 2 and 4) and a
//   `$NodeData` section: string tag 1 is the name; integer tags time step,
//   component count (must be 1: a scalar), node count; then "tag value" lines.
//   Every node used by an element needs a value.
// - `.vtu`: VTK XML UnstructuredGrid with ASCII data arrays (format="ascii";
//   binary and appended data are refused): Points, Cells (connectivity,
//   offsets, types: 5 triangles, 10 tetrahedra; others skipped, tetrahedra win)
//   and a PointData array of one component with the name.
// `name` empty: the file must hold exactly one data set name (several time
// steps of one name are allowed: the first is read).
// Errors (std::invalid_argument) name the file (and line, for .msh) and the
// reason: no data of that name (listing the names there are), a node count
// that does not match the mesh's, a tag that is no node, a node without a
// value, several components, a non-finite value, truncated sections...
#pragma once

#include <string>
#include <vector>

#include "opd/mesh_reader.h"

namespace opd {

struct NodalData {
  SimplexMesh mesh;            // points and P1 elements as in the file
  std::vector<double> values;  // one per mesh point
  std::string name;            // the data set's name
};

NodalData read_nodal_data(const std::string& path, const std::string& name = "");

}  // namespace opd
