// Domain::convex (kernel/geometry/src/domain.cpp) far from the origin: its first pass used to
// clip in a box 1e6 times the half-spaces' offsets (1e14 at 1e8 from the origin), in
// which a small polytope was below the 3D clipper's tolerances: "dual triangulation
// is not closed" fired (an assert: in Release, a wrong cell went on silently).
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "opd/domain.h"
#include "opd/power_diagram.h"
#include "test_support.h"

using namespace opd;

namespace {

using opd::test::kPi;

// `count` planes tangent to the sphere (centre, radius), normals on a Fibonacci
// spiral: a polytope of many faces, none axis-aligned, none nearly coincident.
std::vector<HalfSpace<3>> tangent_planes(const Vec3& centre, double radius, int count) {
  std::vector<HalfSpace<3>> hs;
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (int k = 0; k < count; ++k) {
    const double z = 1 - (2 * k + 1.0) / count, r = std::sqrt(1 - z * z);
    const Vec3 n(r * std::cos(golden * k), r * std::sin(golden * k), z);
    hs.push_back({n, n.dot(centre) + radius});
  }
  return hs;
}

// The octahedron |x - centre|_1 <= radius: volume 4/3 radius^3.
std::vector<HalfSpace<3>> octahedron(const Vec3& centre, double radius) {
  std::vector<HalfSpace<3>> hs;
  for (int s = 0; s < 8; ++s) {
    const Vec3 n((s & 1) ? 1 : -1, (s & 2) ? 1 : -1, (s & 4) ? 1 : -1);
    hs.push_back({n, n.dot(centre) + radius});
  }
  return hs;
}

// Cells of a few sites inside must sum to the domain's measure.
template <int D>
double cells_total(const Domain<D>& d) {
  Points<D> sites(D, 5);
  const Box<D>& b = d.bounding_box();
  for (int k = 0; k < 5; ++k)
    for (int a = 0; a < D; ++a) sites(a, k) = b.lo[a] + (b.hi[a] - b.lo[a]) * (0.4 + 0.05 * ((k + a) % 5));
  PowerDiagram<D> diagram;
  diagram.compute(sites, Eigen::VectorXd(), d);
  CHECK(diagram.n_degenerate() == 0);
  return diagram.total_measure();
}

std::string message_of(const std::vector<HalfSpace<3>>& hs) {
  try {
    Domain3::convex(hs);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Domain::convex far from the origin keeps the closed-form measure") {
  const Vec3 far(1e8, -7e7, 3e7);
  // Size 200 at 1e8: the smallest the precision rule (size >= 1e-6 * distance) allows, twice over.
  const Domain3 octa = Domain3::convex(octahedron(far, 100));
  CHECK(octa.measure() == doctest::Approx(4.0 / 3 * 1e6).epsilon(1e-9));
  CHECK(cells_total(octa) == doctest::Approx(octa.measure()).epsilon(1e-9));
  // An equilateral triangle with inscribed radius 100: area 3 sqrt(3) 100^2.
  std::vector<HalfSpace<2>> triangle;
  const Vec2 far2(-1e8, 4e7);
  for (int k = 0; k < 3; ++k) {
    const Vec2 n(std::cos(2 * kPi * k / 3), std::sin(2 * kPi * k / 3));
    triangle.push_back({n, n.dot(far2) + 100});
  }
  const Domain2 tri = Domain2::convex(triangle);
  CHECK(tri.measure() == doctest::Approx(3 * std::sqrt(3.0) * 1e4).epsilon(1e-9));
  CHECK(cells_total(tri) == doctest::Approx(tri.measure()).epsilon(1e-9));
  // 300 faces around a sphere of radius 100: the same volume as at the origin
  // (translation invariance; at the origin rounding is 1e-16).
  const double near = Domain3::convex(tangent_planes(Vec3::Zero(), 100, 300)).measure();
  const Domain3 many = Domain3::convex(tangent_planes(far, 100, 300));
  CHECK(many.measure() == doctest::Approx(near).epsilon(1e-9));
  CHECK(near > 4.0 / 3 * kPi * 1e6);  // circumscribed
  CHECK(cells_total(many) == doctest::Approx(many.measure()).epsilon(1e-9));
}

TEST_CASE("Domain::convex: a tiny polytope far away is refused by the precision rule, not by an assertion") {
  // Radius 1 at 1e8: the first pass failed "dual triangulation is not closed" (an
  // abort in Debug builds) before the precision rule could refuse it; now the
  // rule refuses it and reports the region's true size (the octahedron's is 2;
  // it was reported as 3.47 from the imprecise first pass).
  const Vec3 far(1e8, 1e3, 1);
  CHECK(message_of(tangent_planes(far, 1, 300)).find("too small for its distance from the origin") !=
        std::string::npos);
  const std::string octa = message_of(octahedron(far, 1));
  CHECK(octa.find("too small for its distance from the origin") != std::string::npos);
  CHECK(octa.find("size 2.000000") != std::string::npos);
  // Small near the origin is fine: the first pass's box follows the offsets'
  // spread, not a floor of 1.
  CHECK(Domain3::convex(octahedron(Vec3(1e-6, 0, 0), 1e-6)).measure() == doctest::Approx(4.0 / 3 * 1e-18).epsilon(1e-12));
}

TEST_CASE("Domain::convex: unbounded and empty intersections are still refused") {
  // The four octahedron planes with normals (1, +-1, +-1): a cone open towards -x.
  std::vector<HalfSpace<3>> cone;
  for (const HalfSpace<3>& h : octahedron(Vec3(5, 5, 5), 1))
    if (h.normal.x() > 0) cone.push_back(h);
  CHECK_THROWS_WITH_AS(Domain3::convex(cone), doctest::Contains("do not bound a region"), std::invalid_argument);
  // Normals in one plane only (a prism, unbounded along z).
  CHECK_THROWS_WITH_AS(Domain3::convex({{Vec3(1, 0, 0), 1}, {Vec3(-1, 0, 0), 1}, {Vec3(0, 1, 0), 1}, {Vec3(0, -1, 0), 1}}),
                       doctest::Contains("do not bound a region"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(Domain2::convex({{Vec2(1, 0), -1}, {Vec2(-1, 0), -1}, {Vec2(0, 1), 1}, {Vec2(0, -1), 1}}),
                       doctest::Contains("empty"), std::invalid_argument);
}
