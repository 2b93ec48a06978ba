// An order of points in which points near each other in space are near each
// other in the order: the Morton (Z-order) curve of a 2^k grid over their
// bounding box (k = 31 in 2D, 21 in 3D).
//
// Per-site arrays (a diagram's cell records, an energy's fits, gradients)
// indexed in such an order are read and written in runs; in insertion order
// a cell's neighbours are random indices, each read a cache miss, and two
// threads share cache lines they both write. A caller that evaluates the
// diagram or energy of the same sites many times (an optimizer) numbers them
// in this order once, as the mesher does (docs/optimizer.md "Site numbering"
// has the measurements).
//
// Deterministic: a function of the coordinates alone (ties by index). Points
// with a non-finite coordinate sort as if at the box's low corner on that axis.
// O(n log n) time, O(n) memory. A pure function: safe to call concurrently;
// throws only std::bad_alloc.
#pragma once

#include <vector>

#include "opd/geometry.h"

namespace opd {

// order[k] is the index of the k-th point along the curve (a permutation of 0..n-1).
template <int D>
std::vector<int> spatial_order(const Points<D>& points);

}  // namespace opd
