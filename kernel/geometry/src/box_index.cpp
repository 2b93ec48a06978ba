#include "opd/box_index.h"

#include <cmath>

namespace opd {

template <int D>
BoxIndex<D>::BoxIndex(const std::vector<Box<D>>& boxes) : box_(boxes) {
  if (box_.empty()) return;
  bounds_ = box_[0];
  for (const Box<D>& b : box_) {
    bounds_.lo = bounds_.lo.cwiseMin(b.lo);
    bounds_.hi = bounds_.hi.cwiseMax(b.hi);
  }
  // About one bucket per box: side s with prod(extent / s) = count.
  const Vec<D> extent = (bounds_.hi - bounds_.lo).cwiseMax(1e-300);
  const double side = std::pow(extent.prod() / double(box_.size()), 1.0 / D);
  long buckets = 1;
  for (int a = 0; a < D; ++a) {
    resolution_[a] = int(std::clamp(std::ceil(extent[a] / side), 1.0, 1024.0));
    buckets *= resolution_[a];
    inverse_size_[a] = resolution_[a] / extent[a];
  }
  // Counting sort of (bucket, id) pairs: count, prefix sums, fill.
  start_.assign(buckets + 1, 0);
  int lo[D], hi[D];
  auto for_each_bucket = [&](const Box<D>& b, auto&& f) {
    bucket_range(b, lo, hi);
    int at[D];
    for (int a = 0; a < D; ++a) at[a] = lo[a];
    while (true) {
      int bucket = 0;
      for (int a = D - 1; a >= 0; --a) bucket = bucket * resolution_[a] + at[a];
      f(bucket);
      int a = 0;
      while (a < D && ++at[a] > hi[a]) at[a] = lo[a], ++a;
      if (a == D) break;
    }
  };
  for (const Box<D>& b : box_) for_each_bucket(b, [&](int bucket) { ++start_[bucket + 1]; });
  for (long b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
  id_.resize(start_[buckets]);
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (int k = 0; k < int(box_.size()); ++k)
    for_each_bucket(box_[k], [&](int bucket) { id_[fill[bucket]++] = k; });
}

template <int D>
void BoxIndex<D>::bucket_range(const Box<D>& b, int* lo, int* hi) const {
  for (int a = 0; a < D; ++a) {
    const double t0 = (b.lo[a] - bounds_.lo[a]) * inverse_size_[a];
    const double t1 = (b.hi[a] - bounds_.lo[a]) * inverse_size_[a];
    lo[a] = int(std::clamp(std::floor(t0), 0.0, double(resolution_[a] - 1)));
    hi[a] = int(std::clamp(std::floor(t1), 0.0, double(resolution_[a] - 1)));
  }
}

template <int D>
void BoxIndex<D>::overlapping(const Box<D>& query, std::vector<int>& out) const {
  out.clear();
  if (box_.empty()) return;
  for (int a = 0; a < D; ++a)
    if (query.hi[a] < bounds_.lo[a] || query.lo[a] > bounds_.hi[a]) return;
  int lo[D], hi[D], at[D];
  bucket_range(query, lo, hi);
  for (int a = 0; a < D; ++a) at[a] = lo[a];
  while (true) {
    int bucket = 0;
    for (int a = D - 1; a >= 0; --a) bucket = bucket * resolution_[a] + at[a];
    for (int k = start_[bucket]; k < start_[bucket + 1]; ++k) {
      const Box<D>& b = box_[id_[k]];
      if ((query.hi.array() < b.lo.array()).any() || (query.lo.array() > b.hi.array()).any()) continue;
      out.push_back(id_[k]);
    }
    int a = 0;
    while (a < D && ++at[a] > hi[a]) at[a] = lo[a], ++a;
    if (a == D) break;
  }
  // A box spanning several buckets was seen once per bucket.
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

template class BoxIndex<2>;
template class BoxIndex<3>;

}  // namespace opd
