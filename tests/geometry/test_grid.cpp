// The neighbour grid's ring scan (grid.h) against brute force: for_each_run
// visits every point of the requested rings that lies within the reach of the
// query point, and no slot twice, on uniform, squashed and clustered points,
// for reaches from 0 to unbounded; for_each_run_beyond the same for the part
// of one ring beyond chosen sides of the box inside it, and nothing else.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "opd/grid.h"

using namespace opd;

namespace {

// A point uniform in the ball inscribed in the unit box (rejection).
template <int D>
Vec<D> in_ball(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  for (;;) {
    Vec<D> p;
    for (int a = 0; a < D; ++a) p[a] = u(rng);
    if ((p - Vec<D>::Constant(0.5)).norm() <= 0.5) return p;
  }
}

// Points per non-empty bucket.
template <int D>
double occupancy(const Grid<D>& grid, int n) {
  long long buckets = 1, occupied = 0;
  for (int a = 0; a < D; ++a) buckets *= grid.resolution()[a];
  for (long long b = 0; b < buckets; ++b) occupied += grid.bucket_begin(b + 1) > grid.bucket_begin(b);
  return double(n) / double(occupied);
}

template <int D>
void check_runs(int kind) {
  std::mt19937_64 rng(77 + kind);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 3000;
  Points<D> points(D, n);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < D; ++a) points(a, i) = u(rng);
    if (kind == 1) points(D - 1, i) *= 1e-3;                           // squashed along the last axis
    if (kind == 2 && i % 3 == 0) points.col(i) = points.col(i / 3);    // duplicates
    if (kind == 2 && i % 5 == 0) points.col(i) *= 0.01;                // a dense cluster at the origin
    if (kind == 3) points.col(i) = in_ball<D>(rng);  // half the box empty: a refined grid in 3D
  }
  const Grid<D> grid(points, 2.0);
  const double h = grid.bucket_size();
  const double infinity = std::numeric_limits<double>::infinity();
  const double reaches[] = {0.0, 0.3 * h, h, 2.5 * h, 10 * h, infinity};
  const int rings[][2] = {{0, 0}, {0, 1}, {2, 2}, {1, 3}, {0, 1 << 28}};
  std::vector<int> seen(n, -1);
  int visits = 0, stamp = 0, pruned = 0;
  for (int query = 0; query < 60; ++query) {
    const int slot_p = int(u(rng) * n);
    Vec<D> p = grid.point(slot_p);
    if (query % 2) p += Vec<D>::Constant(0.3 * h * (u(rng) - 0.5));  // not a grid point
    const auto center = grid.bucket_of(p);
    for (const double reach : reaches)
      for (const auto& ring : rings) {
        ++stamp;
        int scanned = 0;
        grid.for_each_run(p, center, ring[0], ring[1], reach, [&](int begin, int end) {
          CHECK(0 <= begin);
          CHECK(begin <= end);
          CHECK(end <= n);
          for (int s = begin; s < end; ++s) {
            CHECK(seen[s] != stamp);  // no slot twice
            seen[s] = stamp;
            ++scanned;
          }
        });
        int wanted = 0;
        for (int s = 0; s < n; ++s) {
          const auto b = grid.bucket_of(grid.point(s));
          int chebyshev = 0;
          for (int a = 0; a < D; ++a) chebyshev = std::max(chebyshev, std::abs(b[a] - center[a]));
          if (chebyshev < ring[0] || chebyshev > ring[1]) continue;
          if (!((grid.point(s) - p).norm() <= reach)) continue;
          ++wanted;
          CHECK(seen[s] == stamp);
        }
        visits += wanted;
        pruned += scanned < n && reach < infinity;
      }
  }
  CHECK(visits > 1000);  // the checks saw points within reach
  CHECK(pruned > 0);
}

template <int D>
void check_runs_beyond(int kind) {
  std::mt19937_64 rng(91 + kind);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 3000;
  Points<D> points(D, n);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < D; ++a) points(a, i) = u(rng);
    if (kind == 1) points(D - 1, i) *= 1e-3;
    if (kind == 2 && i % 5 == 0) points.col(i) *= 0.01;
    if (kind == 3) points.col(i) = in_ball<D>(rng);  // half the box empty: a refined grid in 3D
  }
  const Grid<D> grid(points, 2.0);
  const double h = grid.bucket_size();
  const double reaches[] = {0.5 * h, 2.5 * h, std::numeric_limits<double>::infinity()};
  const unsigned all = (1u << (2 * D)) - 1;
  std::vector<int> seen(n, -1);
  int visits = 0, stamp = 0, skipped = 0;
  for (int query = 0; query < 60; ++query) {
    const Vec<D> p = grid.point(int(u(rng) * n));
    const auto center = grid.bucket_of(p);
    for (const double reach : reaches)
      for (int ring = 1; ring <= 3; ++ring) {
        const unsigned sides = query % 7 == 0 ? all : 1 + unsigned(u(rng) * all) % all;
        CAPTURE(sides);
        // Whether bucket b is in the ring, and beyond a chosen side of the box inside it.
        const auto wanted_bucket = [&](const typename Grid<D>::Index& b) {
          int chebyshev = 0;
          bool beyond = false;
          for (int a = 0; a < D; ++a) {
            chebyshev = std::max(chebyshev, std::abs(b[a] - center[a]));
            beyond = beyond || (b[a] == center[a] - ring && ((sides >> (2 * a)) & 1)) ||
                     (b[a] == center[a] + ring && ((sides >> (2 * a + 1)) & 1));
          }
          return chebyshev == ring && beyond;
        };
        ++stamp;
        grid.for_each_run_beyond(p, center, ring, sides, reach, [&](int begin, int end) {
          CHECK(0 <= begin);
          CHECK(begin <= end);
          CHECK(end <= n);
          for (int s = begin; s < end; ++s) {
            CHECK(seen[s] != stamp);  // no slot twice
            CHECK(wanted_bucket(grid.bucket_of(grid.point(s))));  // nothing else
            seen[s] = stamp;
          }
        });
        for (int s = 0; s < n; ++s) {
          const bool in_ring = wanted_bucket(grid.bucket_of(grid.point(s)));
          if (!in_ring || !((grid.point(s) - p).norm() <= reach)) {
            skipped += in_ring;
            continue;
          }
          ++visits;
          CHECK(seen[s] == stamp);
        }
      }
  }
  CHECK(visits > 500);  // the checks saw points in the chosen parts
  CHECK(skipped > 0);   // and the reach pruned some
}

}  // namespace

TEST_CASE("grid: runs beyond chosen sides of a ring hold every point there within reach, and nothing else") {
  for (int kind = 0; kind < 4; ++kind) {
    CAPTURE(kind);
    check_runs_beyond<2>(kind);
    check_runs_beyond<3>(kind);
  }
}

TEST_CASE("grid: ring runs hold every point within reach, no slot twice") {
  for (int kind = 0; kind < 4; ++kind) {
    CAPTURE(kind);
    check_runs<2>(kind);
    check_runs<3>(kind);
  }
}

TEST_CASE("grid: 3D points that leave most of their box empty get buckets holding about the asked number") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 20000;
  Points<3> cube(3, n), ball(3, n), corner(3, n);
  for (int i = 0; i < n; ++i) {
    cube.col(i) = Vec3(u(rng), u(rng), u(rng));
    ball.col(i) = in_ball<3>(rng);
    // An L of three bars along the box's edges from the origin: a sixth of the box.
    Vec3 p(u(rng), 0.25 * u(rng), 0.25 * u(rng));
    const int axis = i % 3;
    std::swap(p[0], p[axis]);
    corner.col(i) = i < 3 ? Vec3(1, 1, 1) : p;  // the box's far corner held by a point
  }
  // Uniform points: the plain grid (a Poisson bucket of mean 4 is empty 2% of the time).
  CHECK(occupancy(Grid<3>(cube, 4.0), n) == doctest::Approx(4.0 / (1 - std::exp(-4.0))).epsilon(0.05));
  // Without refinement the ball's buckets would hold 4 / 0.52 = 7.6, the L's 24.
  for (const Points<3>* points : {&ball, &corner}) {
    const double held = occupancy(Grid<3>(*points, 4.0), n);
    CHECK(held >= 3.0);
    CHECK(held <= 6.0);
  }
}
