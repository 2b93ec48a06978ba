// intersect_halfspaces against the cell of one site in a one-piece domain
// (what domains were computed with before: the same polytope, to the last bit),
// and against closed forms.
#include "opd/halfspace_intersection.h"

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "opd/domain.h"
#include "opd/power_diagram.h"

using namespace opd;

namespace {

// The polytope as the cell of a single site at the box's centre.
template <int D>
void check_against_one_site(const Box<D>& box, const std::vector<HalfSpace<D>>& hs) {
  const ConvexPolytope<D> polytope = intersect_halfspaces<D>(box, hs);
  const Domain<D> domain = Domain<D>::from_pieces({ConvexPiece<D>(box, hs, box.measure())}, {}, "probe");
  PowerDiagram<D> diagram;
  const Points<D> site = 0.5 * (box.lo + box.hi);
  diagram.compute(site, Eigen::VectorXd(), domain, DiagramOptions{1});
  const CellView<D> cell = diagram.cell(0);
  REQUIRE(cell.vertex_count == int(polytope.vertex.size()));
  CHECK(cell.measure == polytope.part.measure);
  for (int v = 0; v < cell.vertex_count; ++v) CHECK((cell.vertex[v].array() == polytope.vertex[v].array()).all());
  REQUIRE(cell.facet_count == int(polytope.facet.size()));
  for (int f = 0; f < cell.facet_count; ++f) CHECK(cell.facet[f].measure == polytope.facet[f].measure);
}

std::vector<HalfSpace<2>> regular_polygon(int n, double r, const Vec2& c) {
  std::vector<HalfSpace<2>> hs;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * (k + 0.5) / n;
    const Vec2 normal(std::cos(a), std::sin(a));
    hs.push_back({normal, normal.dot(c) + r * std::cos(M_PI / n)});
  }
  return hs;
}

}  // namespace

TEST_CASE("intersect_halfspaces: a regular polygon, the closed-form area, the one-site cell bit for bit") {
  for (int n : {3, 5, 64, 128}) {
    const Vec2 c(0.3, -0.2);
    const double r = 1.5;
    const Box<2> box{c - Vec2::Constant(r), c + Vec2::Constant(r)};
    const ConvexPolytope<2> p = intersect_halfspaces<2>(box, regular_polygon(n, r, c));
    CHECK(p.part.measure == doctest::Approx(0.5 * n * r * r * std::sin(2 * M_PI / n)).epsilon(1e-13));
    CHECK(int(p.vertex.size()) == n);
    for (const Facet& f : p.facet) CHECK(f.neighbor >= 0);  // every edge on a half-space, none on the box
    check_against_one_site<2>(box, regular_polygon(n, r, c));
  }
}

TEST_CASE("intersect_halfspaces: a cut cube in 3D, its volume and facets, the one-site cell bit for bit") {
  const Box<3> box{Vec3(-1, -2, 0), Vec3(3, 1, 2)};
  // x + y + z <= 2 cuts a corner off the box.
  const std::vector<HalfSpace<3>> hs = {{Vec3(1, 1, 1) / std::sqrt(3.0), 2 / std::sqrt(3.0)}};
  const ConvexPolytope<3> p = intersect_halfspaces<3>(box, hs);
  CHECK_FALSE(p.degenerate);
  // The box (24) minus what lies above the plane: brute force on a fine grid of cells' centres.
  const int m = 200;
  double above = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        const Vec3 x = box.lo + (box.hi - box.lo).cwiseProduct(Vec3(i + 0.5, j + 0.5, k + 0.5) / m);
        above += x.sum() > 2;
      }
  CHECK(p.part.measure == doctest::Approx(24 * (1 - above / (double(m) * m * m))).epsilon(2e-3));
  int on_plane = 0;
  for (const Facet& f : p.facet) on_plane += f.neighbor == 0;
  CHECK(on_plane == 1);
  check_against_one_site<3>(box, hs);
  check_against_one_site<3>(Box<3>{Vec3::Constant(-1), Vec3::Constant(1)},
                            {{Vec3(1, 0.2, 0.1).normalized(), 0.5}, {Vec3(-0.3, 1, 0.4).normalized(), 0.7}});
}

TEST_CASE("intersect_halfspaces: an empty intersection gives an empty polytope") {
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  const ConvexPolytope<2> p = intersect_halfspaces<2>(box, {{Vec2(1, 0), -1.0}});
  CHECK(p.empty());
  CHECK(p.view().empty);
}
