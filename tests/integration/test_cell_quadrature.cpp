#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "opd/cell_quadrature.h"
#include "opd/polygon_reader.h"
#include "test_support.h"

using namespace opd;

namespace {

// Integral of x^a y^b (z^c) over the box [lo, hi]^D, in closed form.
double box_moment(const int* power, int d, double lo, double hi) {
  double value = 1;
  for (int k = 0; k < d; ++k) value *= (std::pow(hi, power[k] + 1) - std::pow(lo, power[k] + 1)) / (power[k] + 1);
  return value;
}

// Sums of w * x^a y^b (z^c) over every cell's points, for all a + b (+ c) <= degree.
template <int D>
void check_moments(const PowerDiagram<D>& diagram, int degree, const std::function<double(const int*)>& exact) {
  const SimplexRule& rule = D == 2 ? triangle_rule(degree) : tetrahedron_rule(degree);
  QuadraturePoints points;
  for (int i = 0; i < diagram.size(); ++i) append_cell_points<D>(diagram.cell(i), rule, points);
  int power[3] = {0, 0, 0};
  const int top = D == 2 ? 0 : degree;
  for (power[2] = 0; power[2] <= top; ++power[2])
    for (power[1] = 0; power[1] + power[2] <= degree; ++power[1])
      for (power[0] = 0; power[0] + power[1] + power[2] <= degree; ++power[0]) {
        double sum = 0;
        for (int q = 0; q < points.size(); ++q)
          sum += points.weight[q] * std::pow(points.x[q], power[0]) * std::pow(points.y[q], power[1]) *
                 (D == 3 ? std::pow(points.z[q], power[2]) : 1.0);
        CAPTURE(power[0]);
        CAPTURE(power[1]);
        CAPTURE(power[2]);
        CHECK(sum == doctest::Approx(exact(power)).epsilon(1e-12).scale(1));
      }
}

}  // namespace

TEST_CASE("cell quadrature: 2D cells' points integrate the L-shape's moments to degree 4, inside their parts") {
  // [-1, 1]^2 without [0, 1]^2: cells crossing the notch have two parts.
  const Domain2 l_shape = polygon_file_domain(test::data("l_shape.polygon"));
  const auto sites = test::jittered<2>(7, -1, 1, 3);
  PowerDiagram<2> diagram;
  diagram.compute(sites, l_shape);
  int parts = 0;
  for (int i = 0; i < diagram.size(); ++i) parts = std::max(parts, diagram.cell(i).part_count);
  CHECK(parts >= 2);  // the notch splits some cell
  check_moments<2>(diagram, 4, [](const int* p) {
    const int q[2] = {p[0], p[1]};
    return box_moment(q, 2, -1, 1) - box_moment(q, 2, 0, 1);
  });
  // Every point lies in (or on) the convex part it was placed for.
  const SimplexRule& rule = triangle_rule(4);
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<2> cell = diagram.cell(i);
    for (int k = 0; k < cell.part_count; ++k) {
      const CellView<2> part = cell.part(k);
      QuadraturePoints points;
      append_cell_points<2>(part, rule, points);
      double weight = 0;
      for (int q = 0; q < points.size(); ++q) {
        weight += points.weight[q];
        for (int e = 0; e < part.vertex_count; ++e) {
          const Vec2 a = part.vertex[e], b = part.vertex[(e + 1) % part.vertex_count];
          const Vec2 r = Vec2(points.x[q], points.y[q]) - a, t = b - a;
          CHECK(t.x() * r.y() - t.y() * r.x() >= -1e-14);
        }
      }
      CHECK(weight == doctest::Approx(part.measure).epsilon(1e-13));
    }
  }
}

TEST_CASE("cell quadrature: 3D cells' points integrate the cube's moments to degree 4") {
  const auto sites = test::jittered<3>(4, -1, 1, 5);
  PowerDiagram<3> diagram;
  diagram.compute(sites, Domain3::box(Vec3::Constant(-1), Vec3::Constant(1)));
  check_moments<3>(diagram, 4, [](const int* p) { return box_moment(p, 3, -1, 1); });
}
