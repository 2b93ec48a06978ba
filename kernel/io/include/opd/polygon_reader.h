// Polygons with holes from a plain text file (format in the README):
//
//     # comment
//     0 0          one vertex "x y" per line (commas also separate)
//     2 0
//     2 2
//     0 2
//     hole         a keyword line (or a blank line) starts the next loop
//     0.5 0.5
//     ...
//
// The first loop is the outer boundary, every further loop a hole; either
// orientation; a last vertex equal to the first is dropped. Checked, each
// error naming FILE:LINE: numbers, loops of fewer than 3 vertices, repeated
// consecutive vertices, zero area, self-intersecting loops, loops crossing or
// touching each other, holes outside the outer loop or inside another hole.
#pragma once

#include <string>
#include <vector>

#include "opd/domain.h"

namespace opd {

struct PolygonWithHoles {
  std::vector<std::vector<Vec2>> loops;  // loops[0] outer, then holes, as read
  std::vector<std::vector<int>> lines;   // source line of every vertex
};

// Reads and checks; throws std::invalid_argument("FILE:LINE: what").
PolygonWithHoles read_polygon_file(const std::string& path);
// Checks `polygon` (lines used in messages, prefixed by `name`).
void check_polygon(const PolygonWithHoles& polygon, const std::string& name);

// The domain of a polygon file: a single convex piece if it is one convex loop
// (the fast path), else its ear-clipping triangulation merged into convex
// pieces (Hertel–Mehlhorn).
Domain2 polygon_file_domain(const std::string& path);
Domain2 polygon_domain(const PolygonWithHoles& polygon, const std::string& name);

}  // namespace opd
