// Uniform grid over a point set, for nearest-neighbour search by rings.
//
// Buckets are stored as one flat array of point indices sorted by bucket
// (counting sort), with the points' coordinates copied in the same order so a
// ring scan reads contiguous memory.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "opd/geometry.h"

namespace opd {

template <int D>
class Grid {
 public:
  // `points_per_bucket` sets the resolution (about that many points per bucket
  // for uniformly spread points).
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

  // Visits every point of the buckets at Chebyshev distance exactly `ring`
  // from bucket `center` (the bucket of p) whose box is within squared
  // distance `max_distance2` of p, as visit(slot) (see point_index, point).
  template <class Visit>
  void for_each_in_ring(const Vec<D>& p, const Index& center, int ring, double max_distance2,
                        Visit&& visit) const;

  // Lower bound on the distance from p (in bucket `center`) to any point not
  // in rings 0..ring; +infinity when those rings cover the whole grid.
  double ring_clearance(const Vec<D>& p, const Index& center, int ring) const;

 private:
  int linear(const Index& b) const;
  template <class Visit>
  void visit_bucket(int bucket, Visit& visit) const;

  Vec<D> origin_;
  double bucket_size_ = 1;
  Index resolution_;
  std::vector<int> bucket_start_;   // size buckets+1
  std::vector<int> sorted_index_;   // point indices, bucket by bucket
  std::vector<Vec<D>> sorted_point_;
};

template <int D>
template <class Visit>
void Grid<D>::visit_bucket(int bucket, Visit& visit) const {
  for (int k = bucket_start_[bucket], end = bucket_start_[bucket + 1]; k < end; ++k)
    visit(k);
}

template <int D>
template <class Visit>
void Grid<D>::for_each_in_ring(const Vec<D>& p, const Index& center, int ring,
                               double max_distance2, Visit&& visit) const {
  if (ring == 0) {
    visit_bucket(linear(center), visit);
    return;
  }
  Index lo, hi;
  for (int a = 0; a < D; ++a) {
    lo[a] = std::max(center[a] - ring, 0);
    hi[a] = std::min(center[a] + ring, resolution_[a] - 1);
  }
  // Squared distance from p to the slab of bucket index b along axis a.
  auto gap2 = [&](int a, int b) {
    const double low = origin_[a] + b * bucket_size_;
    const double g = std::max({0.0, low - p[a], p[a] - (low + bucket_size_)});
    return g * g;
  };
  // On the ring's shell at least one coordinate is at distance exactly `ring`;
  // rows along axis 0 are either wholly on the shell or touch it at their ends.
  auto row = [&](Index b, bool whole, double rest2) {
    if (rest2 > max_distance2) return;
    auto visit_at = [&](int x) {
      b[0] = x;
      if (rest2 + gap2(0, x) <= max_distance2) visit_bucket(linear(b), visit);
    };
    if (whole) {
      for (int x = lo[0]; x <= hi[0]; ++x) visit_at(x);
    } else {
      if (center[0] - ring >= 0) visit_at(center[0] - ring);
      if (center[0] + ring < resolution_[0]) visit_at(center[0] + ring);
    }
  };
  Index b = center;
  if constexpr (D == 2) {
    for (b[1] = lo[1]; b[1] <= hi[1]; ++b[1])
      row(b, std::abs(b[1] - center[1]) == ring, gap2(1, b[1]));
  } else {
    for (b[2] = lo[2]; b[2] <= hi[2]; ++b[2]) {
      const bool z_shell = std::abs(b[2] - center[2]) == ring;
      const double z2 = gap2(2, b[2]);
      if (z2 > max_distance2) continue;
      for (b[1] = lo[1]; b[1] <= hi[1]; ++b[1])
        row(b, z_shell || std::abs(b[1] - center[1]) == ring, z2 + gap2(1, b[1]));
    }
  }
}

}  // namespace opd
