// 2D cells far longer than wide: a vertex counts as on a clip line when it is
// within rounding of it, and rounding scales with the cell's extent along the
// line's normal, not with its radius. A tolerance relative to the radius
// (1e-14 R) moved the long edges of a cell 5e5 times longer than wide by
// 2.5e-9 of its width: the fuzzer's triangle (0, 0), (4e14, 2), (1, 8e8) lost
// 1.4e-9 of its area between its three cells.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "opd/domain.h"
#include "opd/power_cell_2d.h"
#include "opd/power_diagram.h"

using namespace opd;

namespace {

// Twice the signed area of a polygon, in long double (the reference).
long double shoelace2(const std::vector<Vec2>& p) {
  long double s = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2& a = p[k];
    const Vec2& b = p[(k + 1) % p.size()];
    s += (long double)a.x() * b.y() - (long double)b.x() * a.y();
  }
  return s;
}

// Sum of the cells' areas of `n` sites spread over the triangle's bounding box.
double diagram_area(const Domain2& domain, int n, std::mt19937_64& rng) {
  const Box<2>& box = domain.bounding_box();
  std::uniform_real_distribution<double> u(0.05, 0.95);
  Points<2> sites(2, n);
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < 2; ++a) sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * u(rng);
  PowerDiagram2 diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1, 2.0});
  return diagram.total_measure();
}

}  // namespace

TEST_CASE("a clip keeps a vertex 2.5e-9 of the width off a nearly parallel line") {
  // The rectangle [0, 4e14] x [0, 8e8] and the line through (4e14, 2) and
  // (0, 8e8 + 2): its lower right corner (4e14, 0) is 2 below the line, and
  // 2 is below 1e-14 of the rectangle's radius (4e14), far above the
  // rounding of the line's sides (1e-16 of 8e8).
  const double X = 4e14, Y = 8e8;
  const Vec2 a(X, 2), b(0, Y + 2);
  const Vec2 normal = Vec2(b.y() - a.y(), a.x() - b.x()).normalized();  // outward: away from the origin
  PowerCell2 cell;
  cell.reset(Vec2(0, 0), Vec2(X, Y));
  REQUIRE(cell.clip(normal, normal.dot(a), 7));
  // The rectangle below the line: a pentagon.
  std::vector<Vec2> p;
  for (int k = 0; k < cell.size(); ++k) p.push_back(cell.vertex(k));
  REQUIRE(p.size() == 5);  // (0, 0), (X, 0), (X, 2), the line's exit at y = Y, (0, Y)
  // Closed form: the part of the rectangle below the line is the trapezoid
  // with heights 2 (at x = X) and Y + 2 (at x = 0), minus nothing above y = Y
  // but the triangle between y = Y and the line, of legs X * 2 / Y and 2.
  const long double exact =
      0.5L * X * (2.0L + (Y + 2.0L)) - 0.5L * (2.0L * (long double)X / Y) * 2.0L;
  CHECK(std::abs(0.5L * shoelace2(p) - exact) <= 1e-14L * exact);
}

TEST_CASE("thin triangles: the cells' areas sum to the triangle's, to the rounding of its coordinates") {
  // Rounding moves a vertex by ~1e-16 of the coordinates' magnitude L, so a
  // triangle of width L / aspect loses ~1e-16 aspect of its area to it when
  // it is turned (an axis-aligned one keeps its thin coordinate to 1e-16 of
  // the width). The cells' tolerance adds nothing beyond that.
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  int cases = 0;
  // (Beyond ~1e5, convex_polygon_domain refuses most of these triangles.)
  for (double aspect : {1e2, 1e4, 1e5}) {
    double worst_turned = 0, worst_aligned = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const double L = std::pow(10.0, -3 + 18 * u(rng));
      std::vector<Vec2> tri;
      const bool aligned = trial % 2 == 0;
      if (aligned) {  // the fuzzer's shape: (0, 0), (L, ~0), (~0, L / aspect)
        tri = {Vec2::Zero(), Vec2(L, 2e-15 * L * u(rng)), Vec2(2.5e-15 * L * u(rng), L / aspect)};
      } else {  // length L, width L / aspect, turned by a random angle
        const double angle = 2 * 3.14159265358979 * u(rng);
        const Vec2 along(std::cos(angle), std::sin(angle)), across(-along.y(), along.x());
        tri = {Vec2::Zero(), L * along + (L / aspect) * u(rng) * across, 0.3 * L * along + (L / aspect) * across};
      }
      const long double area = 0.5L * std::abs(shoelace2(tri));
      const Domain2 domain = convex_polygon_domain(tri);
      for (int n : {3, 10, 40}) {
        const double error = double(std::abs(diagram_area(domain, n, rng) - area) / area);
        (aligned ? worst_aligned : worst_turned) = std::max(aligned ? worst_aligned : worst_turned, error);
        CHECK_MESSAGE(error <= (aligned ? 1e-13 : 2e-15 * aspect), "aspect " << aspect << " L " << L << " n " << n);
        ++cases;
      }
    }
    MESSAGE("aspect " << aspect << ": worst relative error aligned " << worst_aligned << ", turned " << worst_turned);
  }
  CHECK(cases == 180);
}

TEST_CASE("the fuzzer's triangle: its three cells' areas sum to 1.6e23") {
  // As polygon_file_domain makes it: Domain2::convex refuses its half-planes
  // (the fast path), the triangle as a mesh of one polygon does not.
  const Domain2 domain = convex_polygons_domain({Vec2(0, 0), Vec2(4e14, 2), Vec2(1, 8e8)}, {{0, 1, 2}}, "triangle");
  const double area = 0.5 * (4e14 * 8e8 - 2.0 * 1);  // exact in double
  Points<2> sites(2, 3);  // where the fuzz harness puts them: 0.2, 0.5, 0.8 of the box
  sites << 0.2 * 4e14, 0.5 * 4e14, 0.8 * 4e14, 0.5 * 8e8, 0.8 * 8e8, 0.2 * 8e8;
  PowerDiagram2 diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1, 2.0});
  CHECK(std::abs(diagram.total_measure() - area) <= 1e-13 * area);
}
