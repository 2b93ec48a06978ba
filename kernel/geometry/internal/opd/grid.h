// Uniform grid over a point set, for nearest-neighbour search by rings.
//
// Buckets are stored as one flat array of point indices sorted by bucket
// (counting sort), with the points' coordinates copied in the same order so a
// ring scan reads contiguous memory.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <vector>

#include "opd/geometry.h"
#include "opd/large_page_allocator.h"

namespace opd {

template <int D>
class Grid {
 public:
  // `points_per_bucket` sets the resolution: about that many points per bucket
  // for uniformly spread points. In 3D, points that leave most of their box
  // empty (a non-convex domain, a ball) get a finer grid, so that the buckets
  // holding points hold about that many (the buckets are counted once, and
  // refined once if those hold more than 1.5 times as many).
  Grid(const Points<D>& points, double points_per_bucket);

  using Index = Eigen::Matrix<int, D, 1>;
  const Index& resolution() const { return resolution_; }
  double bucket_size() const { return bucket_size_; }
  Index bucket_of(const Vec<D>& p) const;
  // Points are stored bucket by bucket; a slot is a position in that order,
  // which is a traversal order with spatial locality.
  int point_index(int slot) const { return sorted_index_[slot]; }
  const Vec<D>& point(int slot) const { return sorted_point_[slot]; }
  const std::vector<int>& bucket_order() const { return sorted_index_; }
  // The first slot of the bucket of linear index `bucket` (axis 0 fastest;
  // bucket_begin(b + 1) ends it, and b may be the bucket count).
  int bucket_begin(long long bucket) const { return bucket_start_[bucket]; }
  int points_in(const Index& b) const {  // how many points bucket b holds
    const int k = linear(b);
    return bucket_start_[k + 1] - bucket_start_[k];
  }

  // Calls visit(begin, end) for runs of consecutive slots that together hold
  // the points of every bucket at Chebyshev distance first..last from bucket
  // `center` (the bucket of p), leaving out rows and columns of buckets
  // farther than `reach` from p along an axis. A run is a row of buckets along
  // axis 0: their points are consecutive slots, so the caller scans plain
  // memory instead of bucket after bucket.
  template <class Visit>
  void for_each_run(const Vec<D>& p, const Index& center, int first, int last, double reach,
                    Visit&& visit) const;

  // The same for the buckets at Chebyshev distance exactly `ring` (>= 1) that
  // lie beyond the sides of the box of rings 0..ring-1 selected by `sides`
  // (bit 2a: its lower side along axis a, bit 2a + 1: its upper side), e.g.
  // the row above the box alone.
  template <class Visit>
  void for_each_run_beyond(const Vec<D>& p, const Index& center, int ring, unsigned sides, double reach,
                           Visit&& visit) const;

  // Lower bound on the distance from p (in bucket `center`) to any point not
  // in rings 0..ring; +infinity when those rings cover the whole grid.
  double ring_clearance(const Vec<D>& p, const Index& center, int ring) const;
  // The same per side: every point not in rings 0..ring has, along some axis
  // a, coordinate < p[a] - below[a] or > p[a] + above[a] (+infinity where the
  // rings reach the grid's end on that side).
  void side_clearances(const Vec<D>& p, const Index& center, int ring, Vec<D>& below, Vec<D>& above) const;

 private:
  // Inline: the ring scans call them per row of buckets.
  int linear(const Index& b) const {
    int k = b[D - 1];
    for (int a = D - 2; a >= 0; --a) k = k * resolution_[a] + b[a];
    return k;
  }
  int index_along(int axis, double coordinate) const {  // bucket index, clamped like bucket_of
    // Truncating the clamped quotient is its floor: the clamp keeps it >= 0.
    const double c = (coordinate - origin_[axis]) / bucket_size_;
    return int(std::clamp(c, 0.0, double(resolution_[axis] - 1)));
  }

  Vec<D> origin_;
  double bucket_size_ = 1;
  Index resolution_;
  LargeVector<int> bucket_start_;   // size buckets+1
  std::vector<int> sorted_index_;   // point indices, bucket by bucket
  LargeVector<Vec<D>> sorted_point_;
};

template <int D>
template <class Visit>
void Grid<D>::for_each_run(const Vec<D>& p, const Index& center, int first, int last, double reach,
                           Visit&& visit) const {
  if (!(reach >= 0)) reach = std::numeric_limits<double>::infinity();
  Index lo, hi;
  for (int a = 0; a < D; ++a) {
    lo[a] = std::max(center[a] - last, index_along(a, p[a] - reach));
    hi[a] = std::min(center[a] + last, index_along(a, p[a] + reach));
  }
  // A row at Chebyshev distance `rest` over axes 1.. is wholly in the rings
  // if rest >= first, else only its two ends are. `base`: the linear index of
  // the row's bucket 0 (rows are passed as integers: an Index copied right
  // after one of its coordinates was stored is a load the CPU cannot forward).
  auto row = [&](int base, int rest) {
    auto run = [&](int x0, int x1) {
      x0 = std::max(x0, lo[0]);
      x1 = std::min(x1, hi[0]);
      if (x0 <= x1) visit(bucket_start_[base + x0], bucket_start_[base + x1 + 1]);
    };
    if (rest >= first) {
      run(center[0] - last, center[0] + last);
    } else {
      run(center[0] - last, center[0] - first);
      run(center[0] + first, center[0] + last);
    }
  };
  if constexpr (D == 2) {
    for (int y = lo[1]; y <= hi[1]; ++y) row(y * resolution_[0], std::abs(y - center[1]));
  } else {
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        row((z * resolution_[1] + y) * resolution_[0], std::max(std::abs(z - center[2]), std::abs(y - center[1])));
  }
}

template <int D>
template <class Visit>
void Grid<D>::for_each_run_beyond(const Vec<D>& p, const Index& center, int ring, unsigned sides, double reach,
                                  Visit&& visit) const {
  if (!(reach >= 0)) reach = std::numeric_limits<double>::infinity();
  Index lo, hi;
  for (int a = 0; a < D; ++a) {
    lo[a] = std::max(center[a] - ring, index_along(a, p[a] - reach));
    hi[a] = std::min(center[a] + ring, index_along(a, p[a] + reach));
  }
  const auto on_side = [&](int axis, int coordinate) {
    return (coordinate == center[axis] - ring && ((sides >> (2 * axis)) & 1)) ||
           (coordinate == center[axis] + ring && ((sides >> (2 * axis + 1)) & 1));
  };
  const auto run = [&](int base, int x0, int x1) {
    x0 = std::max(x0, lo[0]);
    x1 = std::min(x1, hi[0]);
    if (x0 <= x1) visit(bucket_start_[base + x0], bucket_start_[base + x1 + 1]);
  };
  // A row on a selected side is wholly beyond it; any other row has only its
  // end buckets in the ring, beyond the sides along axis 0.
  const auto row = [&](int base, bool whole) {
    if (whole) {
      run(base, center[0] - ring, center[0] + ring);
    } else {
      if (sides & 1) run(base, center[0] - ring, center[0] - ring);
      if (sides & 2) run(base, center[0] + ring, center[0] + ring);
    }
  };
  if constexpr (D == 2) {
    for (int y = lo[1]; y <= hi[1]; ++y) row(y * resolution_[0], on_side(1, y));
  } else {
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) row((z * resolution_[1] + y) * resolution_[0], on_side(2, z) || on_side(1, y));
  }
}

}  // namespace opd
