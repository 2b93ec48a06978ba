// A uniform grid over a set of axis-aligned boxes, to find the boxes that
// overlap a query box (or contain a point) without scanning them all.
//
// Every box is registered in each bucket it overlaps; buckets are one flat
// array of box ids sorted by bucket (counting sort), not a vector of vectors.
// The resolution gives about one bucket per box, scaled to the bounds' aspect
// ratio. Meant for the convex pieces and boundary faces of a domain: boxes of
// similar sizes, built once, queried by every cell.
#pragma once

#include <algorithm>
#include <vector>

#include "opd/geometry.h"

namespace opd {

template <int D>
class BoxIndex {
 public:
  BoxIndex() = default;
  explicit BoxIndex(const std::vector<Box<D>>& boxes);

  int size() const { return int(box_.size()); }
  const Box<D>& box(int k) const { return box_[k]; }

  // Appends to `out` the ids of the boxes that overlap `query` (closed boxes),
  // ascending and without repeats. `out` is cleared first; its storage is reused.
  void overlapping(const Box<D>& query, std::vector<int>& out) const;

  // Calls visit(id) for every box that contains x, possibly including boxes
  // whose bucket contains x but that do not contain it (the caller tests);
  // each id at most once. Stops early when visit returns true; returns that.
  template <class Visit>
  bool any_at(const Vec<D>& x, Visit&& visit) const {
    if (box_.empty()) return false;
    int bucket = 0;
    for (int a = D - 1; a >= 0; --a) {
      const double t = (x[a] - bounds_.lo[a]) * inverse_size_[a];
      if (!(t >= 0) || t > resolution_[a]) return false;
      bucket = bucket * resolution_[a] + std::min(int(t), resolution_[a] - 1);
    }
    for (int k = start_[bucket]; k < start_[bucket + 1]; ++k) {
      const Box<D>& b = box_[id_[k]];
      if ((x.array() < b.lo.array()).any() || (x.array() > b.hi.array()).any()) continue;
      if (visit(id_[k])) return true;
    }
    return false;
  }

 private:
  // Bucket range [lo, hi] (inclusive, per axis) covered by a box, clamped.
  void bucket_range(const Box<D>& b, int* lo, int* hi) const;

  std::vector<Box<D>> box_;
  Box<D> bounds_{Vec<D>::Zero(), Vec<D>::Zero()};
  Vec<D> inverse_size_ = Vec<D>::Zero();  // buckets per unit length, per axis
  int resolution_[D] = {};
  std::vector<int> start_;  // bucket b holds id_[start_[b] .. start_[b+1])
  std::vector<int> id_;
};

}  // namespace opd
