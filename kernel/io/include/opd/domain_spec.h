// Domains from a one-line spec, as the command line takes them.
//
// 2D: `box:x0,x1,y0,y1`, `disk:cx,cy,r[,segments]`, `polygon:FILE`
// (polygon_reader.h), `mesh:FILE` (triangles, mesh_reader.h).
// 3D: `box:x0,x1,y0,y1,z0,z1`, `ball:cx,cy,cz,r[,level]`, `mesh:FILE`
// (tetrahedra). Numbers are read in the C locale's syntax whatever the
// program's locale.
//
// Errors: std::invalid_argument whose message names the spec and what is wrong
// (or, for a file, the file, line and reason).
#pragma once

#include <string>

#include "opd/domain.h"

namespace opd {

// 2 or 3; reads a mesh file's header to tell 2D from 3D.
int domain_spec_dimension(const std::string& spec);
// D = 2 or 3.
template <int D>
Domain<D> parse_domain(const std::string& spec);

}  // namespace opd
