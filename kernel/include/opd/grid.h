// Uniform grid over a point set, for nearest-neighbour search by rings.
//
// Buckets are stored as one flat array of point indices sorted by bucket
// (counting sort), with the points' coordinates copied in the same order so a
// ring scan reads contiguous memory.
#pragma once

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

  // Visits every point of the buckets at Chebyshev distance exactly `ring`
  // from bucket `center`, as visit(point_index, coordinates).
  template <class Visit>
  void for_each_in_ring(const Index& center, int ring, Visit&& visit) const;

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
    visit(sorted_index_[k], sorted_point_[k]);
}

template <int D>
template <class Visit>
void Grid<D>::for_each_in_ring(const Index& center, int ring, Visit&& visit) const {
  Index lo, hi;
  for (int a = 0; a < D; ++a) {
    lo[a] = std::max(center[a] - ring, 0);
    hi[a] = std::min(center[a] + ring, resolution_[a] - 1);
  }
  if (ring == 0) {
    visit_bucket(linear(center), visit);
    return;
  }
  // On the ring's shell at least one coordinate is at distance exactly `ring`;
  // rows along axis 0 are either wholly on the shell or touch it at their ends.
  const int left = center[0] - ring, right = center[0] + ring;
  auto row = [&](const Index& b, bool whole) {
    Index c = b;
    if (whole) {
      for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0]) visit_bucket(linear(c), visit);
    } else {
      if (left >= 0) {
        c[0] = left;
        visit_bucket(linear(c), visit);
      }
      if (right < resolution_[0]) {
        c[0] = right;
        visit_bucket(linear(c), visit);
      }
    }
  };
  Index b = center;
  if constexpr (D == 2) {
    for (b[1] = lo[1]; b[1] <= hi[1]; ++b[1]) row(b, std::abs(b[1] - center[1]) == ring);
  } else {
    for (b[2] = lo[2]; b[2] <= hi[2]; ++b[2]) {
      const bool z_shell = std::abs(b[2] - center[2]) == ring;
      for (b[1] = lo[1]; b[1] <= hi[1]; ++b[1])
        row(b, z_shell || std::abs(b[1] - center[1]) == ring);
    }
  }
}

}  // namespace opd
