// Ear clipping with holes and the Hertel–Mehlhorn merge, on nasty inputs:
// area conserved, every triangle counter-clockwise and inside the polygon,
// n - 2 + 2h triangles; merged pieces convex and covering the same area.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "opd/triangulation.h"

using namespace opd;

namespace {

double cross(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

double loop_area(const std::vector<Vec2>& loop) {
  double s = 0;
  for (std::size_t k = 0; k < loop.size(); ++k) s += cross(Vec2(0, 0), loop[k], loop[(k + 1) % loop.size()]);
  return 0.5 * std::abs(s);
}

bool inside_loop(const std::vector<Vec2>& loop, const Vec2& p) {
  bool inside = false;
  for (std::size_t k = 0, j = loop.size() - 1; k < loop.size(); j = k++) {
    const Vec2 &a = loop[k], &b = loop[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

// Checks a triangulation of `loops` and of its merge; returns the piece count.
int check(const std::vector<std::vector<Vec2>>& loops) {
  std::vector<Vec2> points;
  int n = 0;
  for (const auto& l : loops) {
    points.insert(points.end(), l.begin(), l.end());
    n += int(l.size());
  }
  const int h = int(loops.size()) - 1;
  double area = loop_area(loops[0]);
  for (int l = 1; l <= h; ++l) area -= loop_area(loops[l]);
  const auto triangles = triangulate_polygon(loops);
  CHECK(int(triangles.size()) == n - 2 + 2 * h);
  double sum = 0;
  for (const auto& t : triangles) {
    const double twice = cross(points[t[0]], points[t[1]], points[t[2]]);
    CHECK(twice >= -1e-15 * area);
    sum += 0.5 * twice;
    if (twice <= 1e-12 * area) continue;  // a zero-area triangle has no interior point to test
    // Its centroid lies in the polygon: inside the outer loop, outside every hole.
    const Vec2 c = (points[t[0]] + points[t[1]] + points[t[2]]) / 3;
    CHECK(inside_loop(loops[0], c));
    for (int l = 1; l <= h; ++l) CHECK(!inside_loop(loops[l], c));
  }
  CHECK(std::abs(sum - area) <= 1e-12 * area);
  const auto pieces = merge_convex(points, triangles);
  double merged = 0;
  for (const auto& p : pieces) {
    const int m = int(p.size());
    for (int k = 0; k < m; ++k) CHECK(cross(points[p[k]], points[p[(k + 1) % m]], points[p[(k + 2) % m]]) >= 0);
    for (int k = 1; k + 1 < m; ++k) merged += 0.5 * cross(points[p[0]], points[p[k]], points[p[k + 1]]);
  }
  CHECK(std::abs(merged - area) <= 1e-12 * area);
  CHECK(pieces.size() <= triangles.size());
  return int(pieces.size());
}

std::vector<Vec2> circle(Vec2 c, double r, int n, bool clockwise = false) {
  std::vector<Vec2> v;
  const double pi = std::acos(-1.0);
  for (int k = 0; k < n; ++k) {
    const double a = 2 * pi * k / n * (clockwise ? -1 : 1);
    v.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
  }
  return v;
}

}  // namespace

TEST_CASE("convex and simple polygons") {
  CHECK(check({{Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)}}) == 1);
  CHECK(check({{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}}) == 1);
  CHECK(check({circle(Vec2(0, 0), 1, 50)}) == 1);                 // merged back into one convex piece
  CHECK(check({circle(Vec2(0, 0), 1, 50, true)}) == 1);           // clockwise input
  // L-shape, comb.
  CHECK(check({{Vec2(-1, -1), Vec2(1, -1), Vec2(1, 0), Vec2(0, 0), Vec2(0, 1), Vec2(-1, 1)}}) == 2);
  std::vector<Vec2> comb = {Vec2(0, 0), Vec2(10, 0), Vec2(10, 1)};
  for (int k = 9; k >= 0; --k) {
    comb.emplace_back(k + 0.75, 1);
    comb.emplace_back(k + 0.5, 3);
    comb.emplace_back(k + 0.25, 1);
  }
  check({comb});
}

TEST_CASE("collinear vertices") {
  // Every edge of a square split into many collinear pieces.
  std::vector<Vec2> square;
  for (int k = 0; k < 10; ++k) square.emplace_back(k / 10.0, 0);
  for (int k = 0; k < 10; ++k) square.emplace_back(1, k / 10.0);
  for (int k = 0; k < 10; ++k) square.emplace_back(1 - k / 10.0, 1);
  for (int k = 0; k < 10; ++k) square.emplace_back(0, 1 - k / 10.0);
  check({square});
  // An L with collinear runs along its reflex corner's edges.
  check({{Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), Vec2(2, 1), Vec2(1, 1), Vec2(1, 2), Vec2(1, 3), Vec2(0, 3), Vec2(0, 2),
          Vec2(0, 1)}});
}

TEST_CASE("holes touching nothing, many holes, holes aligned with the bridge ray") {
  const std::vector<Vec2> outer = {Vec2(0, 0), Vec2(4, 0), Vec2(4, 4), Vec2(0, 4)};
  check({outer, circle(Vec2(2, 2), 1, 12, true)});
  check({outer, circle(Vec2(2, 2), 1, 12)});  // counter-clockwise hole: reoriented
  // Holes whose rightmost vertices share the same y (the bridge rays overlap).
  check({outer, {Vec2(0.5, 1), Vec2(1, 0.5), Vec2(1.5, 1), Vec2(1, 1.5)}, {Vec2(2, 1), Vec2(2.5, 0.5), Vec2(3, 1), Vec2(2.5, 1.5)}});
  // A grid of square holes (their vertices aligned with the outer loop's).
  std::vector<std::vector<Vec2>> loops = {outer};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double x = 0.5 + 1.2 * i, y = 0.5 + 1.2 * j;
      loops.push_back({Vec2(x, y), Vec2(x + 0.6, y), Vec2(x + 0.6, y + 0.6), Vec2(x, y + 0.6)});
    }
  check(loops);
  // Random small holes in a disk.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<std::vector<Vec2>> disk = {circle(Vec2(0, 0), 1, 40)};
  std::vector<Vec2> centres;
  while (disk.size() < 12) {
    const Vec2 c(u(rng), u(rng));
    bool apart = c.norm() < 0.75;
    for (const Vec2& o : centres) apart = apart && (o - c).norm() > 0.25;
    if (!apart) continue;
    centres.push_back(c);
    disk.push_back(circle(c, 0.1, 7));
  }
  check(disk);
}

TEST_CASE("very thin parts") {
  // A long sliver of width 1e-6, and a square with a thin slot cut nearly through.
  check({{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1e-6), Vec2(0, 1e-6)}});
  check({{Vec2(0, 0), Vec2(1000, 0), Vec2(1000, 1e-3), Vec2(500, 2e-3), Vec2(0, 1e-3)}});
  check({{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0.5 + 1e-7, 1), Vec2(0.5 + 1e-7, 0.01), Vec2(0.5, 0.01),
          Vec2(0.5, 1), Vec2(0, 1)}});
  // A thin hole.
  check({{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}, {Vec2(0.1, 0.5), Vec2(0.9, 0.5), Vec2(0.9, 0.5 + 1e-8), Vec2(0.1, 0.5 + 1e-8)}});
}
