// Triangulation of a simple polygon with holes by ear clipping, and the
// Hertel–Mehlhorn merge of a triangulation into fewer convex polygons.
//
// Holes are joined to the outer loop by bridges (Eberly's construction: from
// each hole's rightmost vertex to a vertex of the outer loop visible along +x),
// which turns the polygon into one weakly simple loop of n + 2h vertices; ear
// clipping then yields n - 2 + 2h triangles, all counter-clockwise. Collinear
// vertices are allowed: a true ear (strictly convex corner, no reflex vertex
// inside or on it) is always preferred; when none is left (rounding, zero-width
// parts) a collinear vertex is cut off as a zero-area triangle, and as a last
// resort the most convex corner, so the loop always terminates with the right
// count. The input must be valid (see polygon_reader.h, which checks it).
#pragma once

#include <array>
#include <vector>

#include "opd/geometry.h"

namespace opd {

// loops[0] is the outer boundary, the others are holes; either orientation.
// Returns triangles as indices into the loops' vertices concatenated in order.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<std::vector<Vec2>>& loops);

// Hertel–Mehlhorn: removes diagonals of a triangulation (counter-clockwise
// triangles over `points`) while the two polygons they separate stay convex;
// at most 4x the minimal number of convex pieces. Zero-area triangles are
// dropped. Returns counter-clockwise convex polygons (vertex indices).
std::vector<std::vector<int>> merge_convex(const std::vector<Vec2>& points,
                                           const std::vector<std::array<int, 3>>& triangles);

}  // namespace opd
