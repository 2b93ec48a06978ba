// VTK XML UnstructuredGrid (.vtu, ASCII) of a power diagram, readable by ParaView,
// VTK and meshio.
//
// 2D cells are VTK_POLYGON (7) in the plane z = 0, counter-clockwise. 3D cells are
// VTK_POLYHEDRON (42) with the `faces` / `faceoffsets` arrays; every face is
// counter-clockwise seen from outside its cell (outward normal), as CellView gives
// it. Each cell has its own points (cells are computed independently, so the
// shared vertices of two cells agree only to rounding; merging them would need a
// tolerance and could change a cell's shape). Empty cells are left out; the
// `site_id` cell array maps every written cell back to its site.
//
// On a non-convex domain a cell may have several convex parts, possibly
// disconnected; each part is a VTK cell of its own (a VTK polygon has one
// loop), with the site's `site_id` and values, its `part` index and its own
// measure `part_area` / `part_volume` (`area` / `volume` is the whole cell's).
#pragma once

#include <string>
#include <vector>

#include "cell_fields.h"
#include "opd/power_diagram.h"

namespace opd::app {

// Writes through AtomicFile; throws std::runtime_error if the file cannot be written.
template <int D>
void write_vtu(const std::string& path, const PowerDiagram<D>& diagram, const std::vector<CellField>& fields);

}  // namespace opd::app
