#include "opd/grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace opd {

template <int D>
Grid<D>::Grid(const Points<D>& points, double points_per_bucket) {
  const int n = int(points.cols());
  Vec<D> lo = points.rowwise().minCoeff(), hi = points.rowwise().maxCoeff();
  Vec<D> extent = (hi - lo).cwiseMax(1e-300);
  // Flat point sets (all on a line or plane) get a grid of the right lower
  // dimension: measure the volume over the axes that have extent.
  const double largest = extent.maxCoeff();
  double volume = 1;
  int dims = 0;
  for (int a = 0; a < D; ++a)
    if (extent[a] > 1e-9 * largest) {
      volume *= extent[a];
      ++dims;
    }
  bucket_size_ = dims == 0 ? 1.0 : std::pow(volume * points_per_bucket / std::max(n, 1), 1.0 / dims);
  if (!(bucket_size_ > 0) || !std::isfinite(bucket_size_)) bucket_size_ = largest > 0 ? largest : 1;
  origin_ = lo;
  long long buckets = 1;
  const auto set_resolution = [&] {
    buckets = 1;
    for (int a = 0; a < D; ++a) {
      const double cells = std::floor(extent[a] / bucket_size_) + 1;
      resolution_[a] = int(std::clamp(cells, 1.0, double(1 << 20)));
      buckets *= resolution_[a];
    }
    // Never more buckets than a few per point, whatever the point spread.
    while (buckets > 4LL * n + 64) {
      bucket_size_ *= 1.25;
      buckets = 1;
      for (int a = 0; a < D; ++a) {
        resolution_[a] = int(std::floor(extent[a] / bucket_size_) + 1);
        buckets *= resolution_[a];
      }
    }
  };
  std::vector<int> bucket(n);
  const auto place = [&] {
    bucket_start_.assign(buckets + 1, 0);
    for (int i = 0; i < n; ++i) {
      bucket[i] = linear(bucket_of(points.col(i)));
      ++bucket_start_[bucket[i] + 1];
    }
  };
  set_resolution();
  place();
  if constexpr (D == 3) {
    // Points that fill only part of their box (a non-convex domain, a ball)
    // leave buckets empty and crowd the others: the grid is made finer once,
    // so that the buckets holding points hold about points_per_bucket.
    long long occupied = 0;
    for (long long b = 0; b < buckets; ++b) occupied += bucket_start_[b + 1] > 0;
    if (n >= 64 && dims > 0 && 1.5 * points_per_bucket * double(occupied) < double(n)) {
      bucket_size_ *= std::pow(points_per_bucket * double(occupied) / n, 1.0 / dims);
      set_resolution();
      place();
    }
  }
  for (long long b = 0; b < buckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  sorted_index_.resize(n);
  sorted_point_.resize(n);
  std::vector<int> fill(bucket_start_.begin(), bucket_start_.end() - 1);
  for (int i = 0; i < n; ++i) {
    const int k = fill[bucket[i]]++;
    sorted_index_[k] = i;
    sorted_point_[k] = points.col(i);
  }
}

template <int D>
typename Grid<D>::Index Grid<D>::bucket_of(const Vec<D>& p) const {
  Index b;
  for (int a = 0; a < D; ++a) {
    const double c = (p[a] - origin_[a]) / bucket_size_;
    b[a] = int(std::clamp(c, 0.0, double(resolution_[a] - 1)));
  }
  return b;
}

template <int D>
double Grid<D>::ring_clearance(const Vec<D>& p, const Index& center, int ring) const {
  double clearance = std::numeric_limits<double>::infinity();
  for (int a = 0; a < D; ++a) {
    if (center[a] - ring > 0)
      clearance = std::min(clearance, p[a] - (origin_[a] + (center[a] - ring) * bucket_size_));
    if (center[a] + ring < resolution_[a] - 1)
      clearance =
          std::min(clearance, origin_[a] + (center[a] + ring + 1) * bucket_size_ - p[a]);
  }
  return std::max(clearance, 0.0);
}

template <int D>
void Grid<D>::side_clearances(const Vec<D>& p, const Index& center, int ring, Vec<D>& below,
                              Vec<D>& above) const {
  const double infinity = std::numeric_limits<double>::infinity();
  for (int a = 0; a < D; ++a) {
    below[a] = center[a] - ring > 0 ? std::max(0.0, p[a] - (origin_[a] + (center[a] - ring) * bucket_size_))
                                    : infinity;
    above[a] = center[a] + ring < resolution_[a] - 1
                   ? std::max(0.0, origin_[a] + (center[a] + ring + 1) * bucket_size_ - p[a])
                   : infinity;
  }
}

template class Grid<2>;
template class Grid<3>;

}  // namespace opd
