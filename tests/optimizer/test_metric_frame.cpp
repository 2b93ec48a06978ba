// The mean metric frame: closed forms for constant Hessians, and the change of
// coordinates checked against independent recomputations (finite differences,
// a second diagram, domain measures).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/field_factory.h"
#include "opd/mesh_reader.h"
#include "opd/mesher.h"
#include "opd/metric_frame.h"
#include "opd/polygon_reader.h"
#include "opd/site_operations.h"

using namespace opd;

TEST_CASE("metric frame of constant Hessians: closed forms") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  // H = diag(200, 2): cells round in |H| / sqrt(det) = diag(10, 0.1), so
  // x = B y with B = diag(10^-1/2, 10^1/2) and aspect ratio 10.
  const MetricFrame<2> aniso = mean_metric_frame<2>(square, *make_builtin_field("aniso100"), nullptr);
  CHECK(aniso.stretch == doctest::Approx(10).epsilon(1e-9));
  CHECK(aniso.B(0, 0) == doctest::Approx(1 / std::sqrt(10.0)).epsilon(1e-9));
  CHECK(aniso.B(1, 1) == doctest::Approx(std::sqrt(10.0)).epsilon(1e-9));
  CHECK(std::abs(aniso.B(0, 1)) < 1e-12);
  // Round Hessians, or round on average by symmetry: identity (up to the
  // quadrature error of the sampling cells).
  for (const char* name : {"x2y2", "x4y4", "xy"}) {
    const MetricFrame<2> round = mean_metric_frame<2>(square, *make_builtin_field(name), nullptr);
    CHECK(round.stretch < 1 + 1e-5);
    CHECK((round.B - Eigen::Matrix2d::Identity()).norm() < 1e-5);
  }
  // A rotated quadratic: 50 (x+y)^2 + 0.5 (x-y)^2 has eigenvalues 200 and 2 along
  // the diagonals, so B stretches along (1,-1) and shrinks along (1,1).
  const MetricFrame<2> rotated = mean_metric_frame<2>(square, *make_field("50*(x+y)^2+0.5*(x-y)^2"), nullptr);
  CHECK(rotated.stretch == doctest::Approx(10).epsilon(1e-6));
  const Vec2 d1 = Vec2(1, 1).normalized(), d2 = Vec2(1, -1).normalized();
  CHECK((rotated.B * d1).norm() == doctest::Approx(1 / std::sqrt(10.0)).epsilon(1e-6));
  CHECK((rotated.B * d2).norm() == doctest::Approx(std::sqrt(10.0)).epsilon(1e-6));
  // The cap.
  CHECK(mean_metric_frame<2>(square, *make_builtin_field("aniso100"), nullptr, 4).stretch ==
        doctest::Approx(4).epsilon(1e-9));
  // No curvature at all: identity.
  CHECK(mean_metric_frame<2>(square, *make_field("3*x-y"), nullptr).stretch == 1);
  // 3D: H = diag(2, 2, 0.02) (fig15): cells 10 times longer along z.
  const Domain3 cube = Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  const MetricFrame<3> f15 = mean_metric_frame<3>(cube, *make_builtin_field("fig15"), nullptr);
  CHECK(f15.stretch == doctest::Approx(10).epsilon(1e-9));
  CHECK(f15.B.determinant() == doctest::Approx(1).epsilon(1e-12));
  CHECK(f15.B(2, 2) == doctest::Approx(std::pow(10.0, 2.0 / 3)).epsilon(1e-9));
}

TEST_CASE("a field in a frame: values at B y, derivatives against finite differences") {
  MetricFrame<2> frame;
  frame.B << 0.8, 0.3, -0.2, 1.5;
  const auto f = make_builtin_field("sincos");
  const FieldInFrame<2> g(*f, frame);
  const double y[2] = {0.3, -0.4};
  const Vec2 x = frame.B * Vec2(y[0], y[1]);
  CHECK(g.value(y[0], y[1]) == doctest::Approx(f->value(x[0], x[1])).epsilon(1e-15));
  const double xs[1] = {y[0]}, ys[1] = {y[1]};
  double grad[3], hess[6];
  g.gradients(PointBatch{xs, ys, nullptr, 1}, grad);
  g.hessians(PointBatch{xs, ys, nullptr, 1}, hess);
  const double h = 1e-4;
  for (int a = 0; a < 2; ++a) {
    double p[2] = {y[0], y[1]}, m[2] = {y[0], y[1]};
    p[a] += h;
    m[a] -= h;
    CHECK(grad[a] == doctest::Approx((g.value(p[0], p[1]) - g.value(m[0], m[1])) / (2 * h)).epsilon(1e-7));
  }
  const auto v = [&](double dx, double dy) { return g.value(y[0] + dx, y[1] + dy); };
  CHECK(hess[0] == doctest::Approx((v(h, 0) - 2 * v(0, 0) + v(-h, 0)) / (h * h)).epsilon(1e-5));
  CHECK(hess[1] == doctest::Approx((v(0, h) - 2 * v(0, 0) + v(0, -h)) / (h * h)).epsilon(1e-5));
  CHECK(hess[3] == doctest::Approx((v(h, h) - v(h, -h) - v(-h, h) + v(-h, -h)) / (4 * h * h)).epsilon(1e-5));
  CHECK(grad[2] == 0);
  CHECK(hess[2] == 0);
}

namespace {

// A frame with det B = 1 that is neither diagonal nor symmetric.
template <int D>
MetricFrame<D> skew_frame() {
  MetricFrame<D> frame;
  if constexpr (D == 2) {
    frame.B << 0.5, 0.4, -0.1, 1.9;
  } else {
    frame.B << 0.5, 0.4, 0.1, -0.1, 1.9, 0.2, 0.3, -0.2, 1.2;
  }
  frame.B /= std::pow(frame.B.determinant(), 1.0 / D);
  return frame;
}

// The cell's neighbours (sorted), then -1 if it has a boundary facet of
// positive measure. Facets between pieces (kInteriorFace) are neither.
template <int D>
std::vector<int> neighbours_and_boundary(const CellView<D>& cell) {
  std::vector<int> ids;
  bool boundary = false;
  for (int k = 0; k < cell.facet_count; ++k) {
    if (cell.facet[k].neighbor >= 0) ids.push_back(cell.facet[k].neighbor);
    boundary = boundary || (cell.facet[k].neighbor == kDomainBoundary && cell.facet[k].measure > 1e-9);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (boundary) ids.push_back(-1);
  return ids;
}

// The diagram of random sites computed in the frame (on domain_in_frame) and
// the same diagram mapped back and computed on the domain itself must agree:
// measures, centroids (mapped by B), emptiness, energy. The x-space diagram is
// the kernel's, checked against the brute-force oracle elsewhere.
template <int D>
void check_same_diagram(const Domain<D>& domain, const MetricFrame<D>& frame, const char* field, int n) {
  CAPTURE(domain.description());
  const Domain<D> framed = domain_in_frame<D>(domain, frame);
  CHECK(framed.pieces().size() == domain.pieces().size());
  CHECK(framed.boundary_faces().size() == domain.boundary_faces().size());
  CHECK(framed.measure() == doctest::Approx(domain.measure()).epsilon(1e-12));
  Random random(7);
  // Membership is mapped too (points within rounding of the boundary aside).
  const Box<D>& box = framed.bounding_box();
  int inside = 0;
  for (int k = 0; k < 2000; ++k) {
    Vec<D> y;
    for (int a = 0; a < D; ++a) y[a] = box.lo[a] + random.uniform() * (box.hi[a] - box.lo[a]);
    CHECK(framed.contains(y) == domain.contains(frame.B * y));
    inside += framed.contains(y);
  }
  CHECK(inside > 100);
  Points<D> q(D, n);
  for (int i = 0; i < n; ++i) q.col(i) = random_point<D>(framed, random);
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = 0.01 * random.uniform();
  PowerDiagram<D> in_frame, in_x;
  in_frame.compute(q, w, framed);
  Points<D> p = q;
  Eigen::VectorXd wx = w;
  diagram_from_frame<D>(frame, p, wx);
  in_x.compute(p, wx, domain);
  CHECK(in_frame.total_measure() == doctest::Approx(domain.measure()).epsilon(1e-12));
  for (int i = 0; i < n; ++i) {
    CHECK(in_x.cell(i).empty == in_frame.cell(i).empty);
    CHECK(in_x.cell(i).measure == doctest::Approx(in_frame.cell(i).measure).epsilon(1e-9));
    if (!in_x.cell(i).empty) CHECK((in_x.cell(i).centroid - frame.B * in_frame.cell(i).centroid).norm() < 1e-9);
    // Facet tags: same neighbours, and on the boundary in one frame iff in the other.
    CHECK(neighbours_and_boundary<D>(in_x.cell(i)) == neighbours_and_boundary<D>(in_frame.cell(i)));
  }
  // Degree 6 integrates (cubic - plane)^2 exactly, whichever vertex each
  // cell's fan starts from in either frame.
  const auto f = make_builtin_field(field);
  const FieldInFrame<D> g(*f, frame);
  EnergyOptions exact;
  exact.quadrature_degree = 6;
  const EnergyResult<D> ex = opd_energy<D>(WeightedSites<D>(p, wx), domain, *f, nullptr, exact);
  const EnergyResult<D> ey = opd_energy<D>(WeightedSites<D>(q, w), framed, g, nullptr, exact);
  CHECK(ex.energy == doctest::Approx(ey.energy).epsilon(1e-9));
}

}  // namespace

TEST_CASE("a diagram in a frame is the same diagram: convex and non-convex domains") {
  const MetricFrame<2> frame2 = skew_frame<2>();
  CHECK(frame2.B.determinant() == doctest::Approx(1).epsilon(1e-14));
  check_same_diagram<2>(Domain2::box(Vec2(-1, -2), Vec2(3, 1)), frame2, "cubic2", 300);
  check_same_diagram<2>(polygon_file_domain(std::string(OPD_TEST_DATA) + "/l_shape.polygon"), frame2, "cubic2", 300);
  check_same_diagram<2>(polygon_file_domain(std::string(OPD_TEST_DATA) + "/square_two_holes.polygon"), frame2,
                        "cubic2", 300);
  check_same_diagram<2>(mesh_file_domain<2>(std::string(OPD_TEST_DATA) + "/square_two_holes.msh"), frame2, "cubic2",
                        200);
  // A diagonal frame keeps axis-aligned faces axis-aligned: they must stay
  // box faces with their tags (interior faces between pieces of the L).
  MetricFrame<2> diagonal;
  diagonal.B = Eigen::Vector2d(1 / std::sqrt(10.0), std::sqrt(10.0)).asDiagonal();
  check_same_diagram<2>(polygon_file_domain(std::string(OPD_TEST_DATA) + "/l_shape.polygon"), diagonal, "cubic2",
                        300);
  const MetricFrame<3> frame3 = skew_frame<3>();
  CHECK(frame3.B.determinant() == doctest::Approx(1).epsilon(1e-14));
  check_same_diagram<3>(Domain3::box(Vec3(-1, -2, 0), Vec3(3, 1, 1)), frame3, "cubic3", 150);
  check_same_diagram<3>(mesh_file_domain<3>(std::string(OPD_TEST_DATA) + "/lblock.msh"), frame3, "cubic3", 150);
}

TEST_CASE("a bad value of f met in the frame is reported where it is in the user's coordinates") {
  const Domain2 square = Domain2::box(Vec2(-1, -1), Vec2(1, 1));
  // A 10:1 frame, and NaN below y = -0.5 (for points of the frame, y and x are
  // stretched: the frame's coordinates of bad points lie outside the square).
  const auto f = make_field("100*x^2+y^2+sqrt(y+0.5)");
  MesherOptions o;
  o.n_sites = 40;
  bool thrown = false;
  try {
    optimal_power_diagram<2>(square, *f, nullptr, o);
  } catch (const FieldError& e) {
    thrown = true;
    CAPTURE(e.what());
    CHECK(e.point.x() >= -1);
    CHECK(e.point.x() <= 1);
    CHECK(e.point.y() >= -1);
    CHECK(e.point.y() < -0.5);
    CHECK(std::isnan(f->value(e.point.x(), e.point.y())));
    std::ostringstream coordinates;
    coordinates.precision(17);
    coordinates << "(" << e.point.x() << ", " << e.point.y() << ")";
    CHECK(std::string(e.what()).find(coordinates.str()) != std::string::npos);
  }
  CHECK(thrown);
}
