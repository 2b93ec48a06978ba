// Wavefront OBJ and OFF polygon files of a power diagram.
//
// Both are polygon soups: 2D cells are one face each (z = 0, counter-clockwise);
// 3D cells are closed surfaces of their facets (outward, counter-clockwise seen
// from outside), so a facet shared by two cells is written once per cell; a
// cell of several convex parts (non-convex domains) has the faces of each. As in
// the VTU file, each cell has its own vertices and empty cells are left out. In
// OBJ every cell is a group `g site_<id>`, so the site of a face is known; OFF has
// no names, its faces come in site order (the same order as in the VTU file).
#pragma once

#include <string>

#include "opd/power_diagram.h"

namespace opd::app {

template <int D>
void write_obj(const std::string& path, const PowerDiagram<D>& diagram);
template <int D>
void write_off(const std::string& path, const PowerDiagram<D>& diagram);

}  // namespace opd::app
