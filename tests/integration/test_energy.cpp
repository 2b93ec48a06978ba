// The OPD energy and gradient against closed forms, an independent refined
// quadrature, central finite differences, invariances, and error paths.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include <Eigen/LU>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/formula_field.h"
#include "opd/mesh_reader.h"
#include "opd/polygon_reader.h"
#include "opd/quadrature.h"
#include "test_support.h"

using namespace opd;
using opd::test::jittered;

namespace {

// A field given by a lambda (closed forms in tests).
template <class F>
class LambdaField : public ScalarField {
 public:
  explicit LambdaField(F f) : f_(f) {}
  void values(const PointBatch& b, double* out) const override {
    for (int k = 0; k < b.size; ++k) out[k] = f_(b.x[k], b.y[k], b.z ? b.z[k] : 0.0);
  }
  std::string description() const override { return "lambda"; }

 private:
  F f_;
};
template <class F>
LambdaField<F> field(F f) {
  return LambdaField<F>(f);
}


template <int D>
Domain<D> cube(double lo, double hi) {
  return Domain<D>::box(Vec<D>::Constant(lo), Vec<D>::Constant(hi));
}

// Independent reference: each cell fanned from its centroid (not from a
// vertex), every simplex integrated by a collapsed (Duffy) tensor Gauss–
// Legendre product of `points` nodes per direction, the normal equations
// solved by full-pivot LU in coordinates centred at the centroid.
template <int D, class Field>
double reference_energy(const PowerDiagram<D>& diagram, const Field& f, int points) {
  const SegmentRule& g = gauss_legendre(points);
  double total = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty) continue;
    std::vector<Vec<D>> x;
    std::vector<double> w;
    const Vec<D> c = cell.centroid;
    auto simplex = [&](const std::array<Vec<D>, D + 1>& v) {
      // Duffy: (s, t[, r]) in the unit cube -> simplex, Jacobian included.
      if constexpr (D == 2) {
        const double area = 0.5 * std::abs((v[1] - v[0]).x() * (v[2] - v[0]).y() - (v[1] - v[0]).y() * (v[2] - v[0]).x());
        for (int a = 0; a < g.size(); ++a)
          for (int b = 0; b < g.size(); ++b) {
            const double s = g.t[a], t = g.t[b];
            x.push_back(v[0] + s * (v[1] - v[0]) + s * t * (v[2] - v[1]));
            w.push_back(2 * area * g.weight[a] * g.weight[b] * s);
          }
      } else {
        const double volume = std::abs((v[1] - v[0]).dot((v[2] - v[0]).cross(v[3] - v[0]))) / 6;
        for (int a = 0; a < g.size(); ++a)
          for (int b = 0; b < g.size(); ++b)
            for (int e = 0; e < g.size(); ++e) {
              const double s = g.t[a], t = g.t[b], r = g.t[e];
              x.push_back(v[0] + s * (v[1] - v[0]) + s * t * (v[2] - v[1]) + s * t * r * (v[3] - v[2]));
              w.push_back(6 * volume * g.weight[a] * g.weight[b] * g.weight[e] * s * s * t);
            }
      }
    };
    if constexpr (D == 2) {
      for (int k = 0; k < cell.vertex_count; ++k)
        simplex({c, cell.vertex[k], cell.vertex[(k + 1) % cell.vertex_count]});
    } else {
      for (int fct = 0; fct < cell.facet_count; ++fct) {
        const Facet& facet = cell.facet[fct];
        Vec3 m = Vec3::Zero();
        for (int k = 0; k < facet.size; ++k) m += cell.vertex[cell.loop[facet.first + k]];
        m /= facet.size;
        for (int k = 0; k < facet.size; ++k)
          simplex({c, m, cell.vertex[cell.loop[facet.first + k]],
                   cell.vertex[cell.loop[facet.first + (k + 1) % facet.size]]});
      }
    }
    Eigen::Matrix<double, D + 1, D + 1> M = Eigen::Matrix<double, D + 1, D + 1>::Zero();
    Eigen::Matrix<double, D + 1, 1> b = Eigen::Matrix<double, D + 1, 1>::Zero();
    std::vector<double> fv(x.size());
    for (std::size_t q = 0; q < x.size(); ++q) {
      Eigen::Matrix<double, D + 1, 1> phi;
      phi << 1, x[q] - c;
      fv[q] = D == 2 ? f(x[q][0], x[q][1], 0.0) : f(x[q][0], x[q][1], x[q][D - 1]);
      M += w[q] * phi * phi.transpose();
      b += w[q] * fv[q] * phi;
    }
    const Eigen::Matrix<double, D + 1, 1> p = M.fullPivLu().solve(b);
    for (std::size_t q = 0; q < x.size(); ++q) {
      Eigen::Matrix<double, D + 1, 1> phi;
      phi << 1, x[q] - c;
      const double r = fv[q] - p.dot(phi);
      total += w[q] * r * r;
    }
  }
  return total;
}

template <int D>
EnergyResult<D> energy_of(const WeightedSites<D>& c, const Domain<D>& domain, const ScalarField& f,
                          const ScalarField* rho, int degree, int threads = 0) {
  EnergyOptions o;
  o.quadrature_degree = degree;
  o.threads = threads;
  return opd_energy<D>(WeightedSites<D>(c.positions, c.weights), domain, f, rho, o);
}

}  // namespace

TEST_CASE("E = 0 for linear f, and E(f + linear) = E(f)") {
  const auto linear = field([](double x, double y, double z) { return 3 - 2 * x + 0.5 * y + 7 * z; });
  const auto f = field([](double x, double y, double z) { return std::sin(3 * x) * std::cos(2 * y) + z * z; });
  const auto g = field([](double x, double y, double z) {
    return std::sin(3 * x) * std::cos(2 * y) + z * z + 3 - 2 * x + 0.5 * y + 7 * z;
  });
  const WeightedSites<2> c2 = jittered<2>(7, -1, 1, 1, 0.3);
  const WeightedSites<3> c3 = jittered<3>(4, -1, 1, 2, 0.3);
  const auto l2 = energy_of<2>(c2, cube<2>(-1, 1), linear, nullptr, 4);
  const auto l3 = energy_of<3>(c3, cube<3>(-1, 1), linear, nullptr, 4);
  CHECK(l2.energy < 1e-26);
  CHECK(l3.energy < 1e-26);
  CHECK(l2.gradient_norm() < 1e-12);
  const double e2 = energy_of<2>(c2, cube<2>(-1, 1), f, nullptr, 6).energy;
  const double e3 = energy_of<3>(c3, cube<3>(-1, 1), f, nullptr, 6).energy;
  CHECK(e2 > 1e-4);
  CHECK(energy_of<2>(c2, cube<2>(-1, 1), g, nullptr, 6).energy == doctest::Approx(e2).epsilon(1e-10));
  CHECK(energy_of<3>(c3, cube<3>(-1, 1), g, nullptr, 6).energy == doctest::Approx(e3).epsilon(1e-10));
}

TEST_CASE("closed forms on a single unit square / cube cell") {
  // On [0,1]: x^2 = 1/3 + u + r(x) with u = x - 1/2 and r = x^2 - x + 1/6, where r
  // is orthogonal to 1 and u, and integral r^2 = 1/180. So the best linear fit of
  // x^2 is 1/3 + u and E(x^2) = 1/180. For xy: xy = 1/4 + u/2 + v/2 + uv, and uv is
  // orthogonal to 1, u, v on the square, so E(xy) = (integral u^2)^2 = 1/144.
  // For x^2 y^2 = (1/3 + u + r(x)) (1/3 + v + r(y)): the fit is 1/9 + u/3 + v/3 and
  // the residual r(x)/3 + r(y)/3 + uv + u r(y) + v r(x) + r(x) r(y) has mutually
  // orthogonal terms (each pair has a factor integrating to 0), so
  // E = 2/(9*180) + 1/144 + 2/(12*180) + 1/180^2. A cube cell gives the same
  // numbers: none of these depends on z.
  const double e_x2 = 1.0 / 180, e_xy = 1.0 / 144;
  const double e_x2y2 = 2.0 / (9 * 180) + 1.0 / 144 + 2.0 / (12 * 180) + 1.0 / (180.0 * 180.0);
  const auto x2 = field([](double x, double, double) { return x * x; });
  const auto xy = field([](double x, double y, double) { return x * y; });
  const auto x2y2 = field([](double x, double y, double) { return x * x * y * y; });
  WeightedSites<2> one2{Points<2>(2, 1), Eigen::VectorXd::Zero(1)};
  one2.positions << 0.3, 0.6;
  WeightedSites<3> one3{Points<3>(3, 1), Eigen::VectorXd::Zero(1)};
  one3.positions << 0.3, 0.6, 0.2;
  CHECK(energy_of<2>(one2, cube<2>(0, 1), x2, nullptr, 4).energy == doctest::Approx(e_x2).epsilon(1e-13));
  CHECK(energy_of<2>(one2, cube<2>(0, 1), xy, nullptr, 4).energy == doctest::Approx(e_xy).epsilon(1e-13));
  CHECK(energy_of<2>(one2, cube<2>(0, 1), x2y2, nullptr, 8).energy == doctest::Approx(e_x2y2).epsilon(1e-13));
  CHECK(energy_of<3>(one3, cube<3>(0, 1), x2, nullptr, 4).energy == doctest::Approx(e_x2).epsilon(1e-13));
  CHECK(energy_of<3>(one3, cube<3>(0, 1), xy, nullptr, 4).energy == doctest::Approx(e_xy).epsilon(1e-13));
  CHECK(energy_of<3>(one3, cube<3>(0, 1), x2y2, nullptr, 8).energy == doctest::Approx(e_x2y2).epsilon(1e-13));
  // The default degree is exact for quadratic f but not for quartic f.
  CHECK(std::abs(energy_of<2>(one2, cube<2>(0, 1), x2y2, nullptr, 4).energy - e_x2y2) > 1e-8);
}

TEST_CASE("agrees with an independent refined quadrature for non-polynomial f") {
  const auto sincos = field([](double x, double y, double) {
    const double pi = std::acos(-1.0);
    return std::sin(pi * (x + 0.5)) * std::cos(pi * y);
  });
  const auto radial = field([](double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); });
  const WeightedSites<2> c2 = jittered<2>(6, -1, 1, 3);
  PowerDiagram2 d2;
  d2.compute(c2.positions, c2.weights, cube<2>(-1, 1));
  const double ref2 = reference_energy<2>(d2, [&](double x, double y, double z) { return sincos.value(x, y, z); }, 24);
  CHECK(energy_of<2>(c2, cube<2>(-1, 1), sincos, nullptr, 20).energy == doctest::Approx(ref2).epsilon(1e-9));
  // The default degree is only approximate here, so the comparison can fail.
  CHECK(std::abs(energy_of<2>(c2, cube<2>(-1, 1), sincos, nullptr, 2).energy - ref2) > 1e-9 * ref2);

  // sqrt(x^2+y^2+z^2) on [0.2, 1.2]^3 (smooth there), and sin*cos in 3D.
  const WeightedSites<3> c3 = jittered<3>(3, 0.2, 1.2, 4);
  PowerDiagram3 d3;
  d3.compute(c3.positions, c3.weights, cube<3>(0.2, 1.2));
  const double ref3 = reference_energy<3>(d3, [&](double x, double y, double z) { return radial.value(x, y, z); }, 14);
  CHECK(energy_of<3>(c3, cube<3>(0.2, 1.2), radial, nullptr, 14).energy == doctest::Approx(ref3).epsilon(1e-9));
  const double ref3s = reference_energy<3>(d3, [&](double x, double y, double z) { return sincos.value(x, y, z); }, 14);
  CHECK(energy_of<3>(c3, cube<3>(0.2, 1.2), sincos, nullptr, 14).energy == doctest::Approx(ref3s).epsilon(1e-9));
}

namespace {

// Central differences of E in every position and weight, against the gradient.
template <int D>
void check_gradient(WeightedSites<D> c, const Domain<D>& domain, const ScalarField& f, const ScalarField* rho, int degree) {
  const EnergyResult<D> exact = energy_of<D>(c, domain, f, rho, degree);
  const int n = int(c.positions.cols());
  Eigen::VectorXd analytic(n * (D + 1)), numeric(n * (D + 1));
  const double h = 1e-6;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a <= D; ++a) {
      double& v = a < D ? c.positions(a, i) : c.weights[i];
      const double scale = a < D ? 1.0 : 0.1;
      const double saved = v;
      v = saved + h * scale;
      const double up = energy_of<D>(c, domain, f, rho, degree).energy;
      v = saved - h * scale;
      const double down = energy_of<D>(c, domain, f, rho, degree).energy;
      v = saved;
      numeric[i * (D + 1) + a] = (up - down) / (2 * h * scale);
      analytic[i * (D + 1) + a] = a < D ? exact.position_gradient(a, i) : exact.weight_gradient[i];
    }
  CAPTURE(f.description());
  CAPTURE(degree);
  CAPTURE(analytic.norm());
  CAPTURE((analytic - numeric).norm());
  CHECK((analytic - numeric).norm() <= 1e-5 * analytic.norm());
  if ((analytic - numeric).norm() > 1e-5 * analytic.norm())
    for (int k = 0; k < analytic.size(); ++k)
      if (std::abs(analytic[k] - numeric[k]) > 1e-6 * analytic.norm())
        MESSAGE("component " << k << ": analytic " << analytic[k] << " numeric " << numeric[k]);
}

}  // namespace

TEST_CASE("gradient matches central finite differences (positions and weights, with and without rho)") {
  const auto aniso = make_builtin_field("aniso100");
  const auto sincos = make_builtin_field("sincos");
  const auto density = make_builtin_field("paper_density");
  const auto fig15 = make_builtin_field("fig15");
  const auto cubic3 = make_builtin_field("cubic3");
  // A smooth polynomial density keeps the quadrature exact (f quadratic, rho
  // quadratic: degree 6 in cells, 7 on facets), so the comparison is sharp.
  const FormulaField smooth_rho("1 + 0.5*x^2 + y^2 + 0.3*z^2");
  check_gradient<2>(jittered<2>(5, -1, 1, 10), cube<2>(-1, 1), *aniso, nullptr, 4);
  check_gradient<2>(jittered<2>(5, -1, 1, 11), cube<2>(-1, 1), *sincos, nullptr, 10);
  check_gradient<2>(jittered<2>(5, -1, 1, 12), cube<2>(-1, 1), *aniso, &smooth_rho, 6);
  check_gradient<2>(jittered<2>(4, -1, 1, 13), disk_domain(Vec2(0, 0), 1.0, 32), *sincos, &smooth_rho, 10);
  // The paper's density peaks at 1000 over a width ~0.2: it needs a high degree.
  check_gradient<2>(jittered<2>(5, -1, 1, 16), cube<2>(-1, 1), *aniso, density.get(), 28);
  check_gradient<3>(jittered<3>(3, -1, 1, 14), cube<3>(-1, 1), *fig15, nullptr, 4);
  check_gradient<3>(jittered<3>(3, -1, 1, 15), cube<3>(-1, 1), *cubic3, &smooth_rho, 8);
  const FormulaField smooth_density3("exp(0.5*x + 0.2*y - 0.3*z)");
  check_gradient<3>(jittered<3>(3, -1, 1, 17), cube<3>(-1, 1), *fig15, &smooth_density3, 10);
}

TEST_CASE("gradient matches central finite differences on non-convex domains") {
  // Interfaces between the pieces of a restricted cell move with nothing: only
  // facets between two sites carry the gradient.
  const auto aniso = make_builtin_field("aniso100");
  const auto sincos = make_builtin_field("sincos");
  const auto fig15 = make_builtin_field("fig15");
  const FormulaField smooth_rho("1 + 0.5*x^2 + y^2 + 0.3*z^2");
  const std::string data = OPD_TEST_DATA;
  const Domain2 l_shape = polygon_file_domain(data + "/l_shape.polygon");
  check_gradient<2>(jittered<2>(5, -1, 1, 20), l_shape, *aniso, nullptr, 4);
  check_gradient<2>(jittered<2>(5, -1, 1, 21), l_shape, *sincos, &smooth_rho, 10);
  const Domain2 holes = polygon_file_domain(data + "/square_two_holes.polygon");
  check_gradient<2>(jittered<2>(5, 0, 1, 22), holes, *sincos, nullptr, 10);
  // The tetrahedral L-block [0,2]x[0,1]x[0,1] + [1,2]x[1,2]x[0,1].
  const Domain3 block = mesh_file_domain<3>(data + "/lblock.msh");
  WeightedSites<3> c = jittered<3>(3, 0, 2, 23);
  for (int i = 0; i < c.positions.cols(); ++i) c.positions(2, i) *= 0.5;
  check_gradient<3>(c, block, *fig15, nullptr, 4);
}

TEST_CASE("formula and built-in give the same energy for the paper's functions") {
  const WeightedSites<2> c2 = jittered<2>(6, -1, 1, 20);
  const WeightedSites<3> c3 = jittered<3>(3, -1, 1, 21);
  for (const std::string name : {"x2y2", "x4y4", "xy", "aniso100", "quartic_shift", "sincos", "cubic2", "fig14"}) {
    CAPTURE(name);
    const auto builtin = make_builtin_field(name);
    const FormulaField formula(builtin_formula(name));
    const double b = energy_of<2>(c2, cube<2>(-1, 1), *builtin, nullptr, 6).energy;
    CHECK(energy_of<2>(c2, cube<2>(-1, 1), formula, nullptr, 6).energy == doctest::Approx(b).epsilon(1e-12));
  }
  for (const std::string name : {"radial3", "cubic3", "fig15"}) {
    CAPTURE(name);
    const auto builtin = make_builtin_field(name);
    const FormulaField formula(builtin_formula(name));
    const double b = energy_of<3>(c3, cube<3>(-1, 1), *builtin, nullptr, 4).energy;
    CHECK(energy_of<3>(c3, cube<3>(-1, 1), formula, nullptr, 4).energy == doctest::Approx(b).epsilon(1e-12));
  }
  const auto rho = make_builtin_field("paper_density");
  const FormulaField rho_formula(builtin_formula("paper_density"));
  const auto f = make_builtin_field("cubic2");
  CHECK(energy_of<2>(c2, cube<2>(-1, 1), *f, &rho_formula, 6).energy ==
        doctest::Approx(energy_of<2>(c2, cube<2>(-1, 1), *f, rho.get(), 6).energy).epsilon(1e-12));
}

TEST_CASE("a sliver cell gets the best fit in its own dimension") {
  // A strip [0,1] x [0, eps]: the y-moments are eps^2 smaller than the x-moments,
  // the normal equations are singular to working precision, and the fit of x^2
  // must still be the 1D one: E = eps / 180 (x^2 does not depend on y).
  const double eps = 1e-9;
  const Domain2 strip = Domain2::box(Vec2(0, 0), Vec2(1, eps));
  WeightedSites<2> one{Points<2>(2, 1), Eigen::VectorXd::Zero(1)};
  one.positions << 0.4, 0.5 * eps;
  const auto x2 = field([](double x, double, double) { return x * x; });
  const auto r = energy_of<2>(one, strip, x2, nullptr, 4);
  CHECK(std::isfinite(r.energy));
  CHECK(r.energy == doctest::Approx(eps / 180).epsilon(1e-6));
  CHECK(std::isfinite(r.fit[0].slope.y()));
  // A cell where rho vanishes entirely: no fit, zero energy, no NaN.
  const auto zero = field([](double, double, double) { return 0.0; });
  const auto z = energy_of<2>(one, strip, x2, &zero, 4);
  CHECK(z.energy == 0);
  CHECK(std::isfinite(z.fit[0].value));
}

TEST_CASE("energy and gradient are identical for 1 and 2 threads" * doctest::skip(!opd::test::kOpenMP)) {
  const WeightedSites<2> c2 = jittered<2>(40, -1, 1, 30);
  const auto f = make_builtin_field("sincos");
  const auto a = energy_of<2>(c2, cube<2>(-1, 1), *f, nullptr, 6, 1);
  const auto b = energy_of<2>(c2, cube<2>(-1, 1), *f, nullptr, 6, 2);
  CHECK(a.energy == b.energy);
  CHECK((a.position_gradient - b.position_gradient).cwiseAbs().maxCoeff() == 0);
  CHECK((a.weight_gradient - b.weight_gradient).cwiseAbs().maxCoeff() == 0);
  const FormulaField formula(builtin_formula("sincos"));
  CHECK(energy_of<2>(c2, cube<2>(-1, 1), formula, nullptr, 6, 1).energy ==
        energy_of<2>(c2, cube<2>(-1, 1), formula, nullptr, 6, 2).energy);
}

// A reused PowerDiagram starts 2D cells from their previous neighbours: the
// cells, and the quadrature fans over them, must come out the same (up to
// rounding) as from a fresh diagram, or a reported energy would not be
// reproducible from the sites alone. Coarse cells and a non-polynomial f make
// the quadrature error large enough (1e-3 in 2D here) to show another fan.
// 3D cells take no hints today; the 3D cases move sites enough to reorder
// most cells' clips, so hints without a clip-independent fan fail them
// (114 of 160 checks, when tried: see kUseHints in power_diagram.cpp).
template <int D>
void check_reuse(WeightedSites<D> c, const Domain<D>& domain, const ScalarField& f, double step_size) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> jitter(0, 1);
  const Box<D>& box = domain.bounding_box();
  PowerDiagram<D> reused;
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> result;
  EnergyOptions options;
  for (int step = 0; step < 20; ++step) {
    CAPTURE(step);
    for (int i = 0; i < c.positions.cols(); ++i)
      for (int a = 0; a < D; ++a)
        c.positions(a, i) = std::clamp(c.positions(a, i) + step_size * jitter(rng), box.lo[a], box.hi[a]);
    reused.compute(c.positions, c.weights, domain);
    evaluator.evaluate(reused, c.positions, f, nullptr, options, result);
    const EnergyResult<D> fresh = opd_energy<D>(WeightedSites<D>(c.positions, c.weights), domain, f, nullptr, options);
    CHECK(std::abs(result.energy - fresh.energy) <= 1e-12 * fresh.energy);
    CHECK((result.position_gradient - fresh.position_gradient).cwiseAbs().maxCoeff() <=
          1e-9 * fresh.position_gradient.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("the energy of given sites does not depend on what the diagram held before") {
  const auto sincos = make_builtin_field("sincos");
  check_reuse<2>(jittered<2>(7, -1, 1, 31, 0.3), cube<2>(-1, 1), *sincos, 0.03);
  const FormulaField wavy("sin(3*x)*cos(2*y) + exp(z)");
  check_reuse<3>(jittered<3>(4, -1, 1, 32, 0.3), cube<3>(-1, 1), wavy, 0.05);
  check_reuse<3>(jittered<3>(4, -1, 1, 33, 0.3), ball_domain(Vec3(0, 0, 0), 1, 1), wavy, 0.05);
  WeightedSites<3> c = jittered<3>(4, 0, 2, 34, 0.3);
  for (int i = 0; i < c.positions.cols(); ++i) c.positions(2, i) *= 0.5;
  check_reuse<3>(c, mesh_file_domain<3>(std::string(OPD_TEST_DATA) + "/lblock.msh"), wavy, 0.03);
}

TEST_CASE("bad fields and options give clear errors") {
  const WeightedSites<2> c2 = jittered<2>(4, -1, 1, 40);
  const auto f = make_builtin_field("x2y2");
  const FormulaField log_field("log(x)");  // NaN for x < 0
  try {
    energy_of<2>(c2, cube<2>(-1, 1), log_field, nullptr, 4);
    FAIL("no error for a NaN-producing formula");
  } catch (const FieldError& e) {
    const std::string what = e.what();
    CHECK(what.find("f = ") != std::string::npos);
    CHECK(what.find(" at (") != std::string::npos);
    CHECK(e.point.x() <= 0);
  }
  const FormulaField negative("x - 2");
  try {
    energy_of<2>(c2, cube<2>(-1, 1), *f, &negative, 4);
    FAIL("no error for a negative density");
  } catch (const FieldError& e) {
    CHECK(std::string(e.what()).find("negative") != std::string::npos);
  }
  const FormulaField inf("1/(x-x)");
  CHECK_THROWS_AS(energy_of<2>(c2, cube<2>(-1, 1), *f, &inf, 4), FieldError);
  CHECK_THROWS_AS(energy_of<2>(c2, cube<2>(-1, 1), inf, nullptr, 4), FieldError);  // f = +inf, not NaN
  // 3D: a NaN in only the cells that reach below z = -0.9.
  const FormulaField low_z("sqrt(z + 0.9)");
  try {
    energy_of<3>(jittered<3>(4, -1, 1, 41), cube<3>(-1, 1), low_z, nullptr, 4);
    FAIL("no error for a NaN-producing formula in 3D");
  } catch (const FieldError& e) {
    CHECK(std::string(e.what()).find("f = ") != std::string::npos);
    CHECK(e.point.z() < -0.9);
  }
  CHECK_THROWS_AS(energy_of<2>(c2, cube<2>(-1, 1), *f, nullptr, 0), std::invalid_argument);
  CHECK_THROWS_AS(energy_of<2>(c2, cube<2>(-1, 1), *f, nullptr, 200), std::invalid_argument);
  CHECK_THROWS_AS(FormulaField("x^2+*y"), std::invalid_argument);
}

TEST_CASE("a field bad only on an inner facet is reported there, with and without rho") {
  // Two cells split by the bisector x = 0: f is NaN (or +inf) within 1e-9 of
  // it, where only the facet's points lie (the cells' own points keep a
  // rule's distance from their edges), so the cells' energies are finite and
  // only the gradient's facet pass meets the bad values.
  for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    CAPTURE(bad);
    const auto f = field([bad](double x, double y, double z) { return std::abs(x) < 1e-9 ? bad : x * x + y * z; });
    const auto rho = field([](double x, double, double) { return 1 + x * x; });
    for (const bool with_rho : {false, true}) {
      CAPTURE(with_rho);
      Points<2> p2(2, 2);
      p2 << -0.5, 0.5, 0.1, 0.1;
      const WeightedSites<2> c2(p2, Eigen::VectorXd::Zero(2));
      Points<3> p3(3, 2);
      p3 << -0.5, 0.5, 0.1, 0.1, 0.2, 0.2;
      const WeightedSites<3> c3(p3, Eigen::VectorXd::Zero(2));
      EnergyOptions no_gradient;
      no_gradient.gradient = false;
      const ScalarField* density = with_rho ? &rho : nullptr;
      const double e2 = opd_energy<2>(c2, cube<2>(-1, 1), f, density, no_gradient).energy;
      const double e3 = opd_energy<3>(c3, cube<3>(-1, 1), f, density, no_gradient).energy;
      CHECK(std::isfinite(e2));
      CHECK(std::isfinite(e3));
      for (int d : {2, 3}) {
        CAPTURE(d);
        try {
          if (d == 2)
            energy_of<2>(c2, cube<2>(-1, 1), f, density, 4);
          else
            energy_of<3>(c3, cube<3>(-1, 1), f, density, 4);
          FAIL("no error for a field bad on a facet");
        } catch (const FieldError& e) {
          const std::string what = e.what();
          CHECK(what.find("f = ") != std::string::npos);
          CHECK(what.find("on a facet of cell") != std::string::npos);
          CHECK(std::abs(e.point.x()) < 1e-9);
        }
      }
    }
  }
}

namespace {

// g(B y): maps each point itself (the reference), and declares the map as a
// linear preimage only if `declared` (the integrator's mapped path).
class Preimage final : public ScalarField {
 public:
  Preimage(const ScalarField& g, const Eigen::Matrix3d& B, bool declared) : g_(g), B_(B), declared_(declared) {}
  void values(const PointBatch& b, double* out) const override {
    std::vector<double> x(b.size), y(b.size), z(b.size);
    for (int k = 0; k < b.size; ++k) {
      const Vec3 p = B_ * Vec3(b.x[k], b.y[k], b.z ? b.z[k] : 0.0);
      x[k] = p.x(), y[k] = p.y(), z[k] = p.z();
    }
    g_.values(PointBatch{x.data(), y.data(), b.z ? z.data() : nullptr, b.size}, out);
  }
  const ScalarField* linear_preimage(Eigen::Matrix3d& map) const override {
    if (!declared_) return nullptr;
    map = B_;
    return &g_;
  }
  std::string description() const override { return "preimage"; }

 private:
  const ScalarField& g_;
  Eigen::Matrix3d B_;
  bool declared_;
};

// A volume-preserving map (det 1), sheared and stretched; 2D uses its
// leading block, made det 1 too.
Eigen::Matrix3d frame_map(int dimension) {
  Eigen::Matrix3d B;
  B << 3.0, 0.4, -0.2, 0.3, 0.5, 0.1, 0.2, -0.1, 0.9;
  if (dimension == 2) {
    B.col(2).setZero(), B.row(2).setZero(), B(2, 2) = 1;
    B.topLeftCorner<2, 2>() /= std::sqrt(B.topLeftCorner<2, 2>().determinant());
  } else {
    B /= std::cbrt(B.determinant());
  }
  return B;
}

template <int D>
void check_mapped(const WeightedSites<D>& c, const Domain<D>& domain, const ScalarField& g, const ScalarField* rho_g) {
  const Eigen::Matrix3d B = frame_map(D);
  const Preimage reference(g, B, false), mapped(g, B, true);
  std::optional<Preimage> rho_reference, rho_mapped;
  if (rho_g) rho_reference.emplace(*rho_g, B, false), rho_mapped.emplace(*rho_g, B, true);
  const EnergyResult<D> a = energy_of<D>(c, domain, reference, rho_g ? &*rho_reference : nullptr, 4);
  const EnergyResult<D> b = energy_of<D>(c, domain, mapped, rho_g ? &*rho_mapped : nullptr, 4);
  CHECK(b.energy == doctest::Approx(a.energy).epsilon(1e-11));
  const double scale = std::max(a.position_gradient.cwiseAbs().maxCoeff(), a.weight_gradient.cwiseAbs().maxCoeff());
  CHECK((b.position_gradient - a.position_gradient).cwiseAbs().maxCoeff() <= 1e-10 * scale);
  CHECK((b.weight_gradient - a.weight_gradient).cwiseAbs().maxCoeff() <= 1e-10 * scale);
  for (int i = 0; i < int(c.positions.cols()); ++i) {
    CHECK(b.cell_energy[i] == doctest::Approx(a.cell_energy[i]).epsilon(1e-10).scale(1e-12 * a.energy));
    // The same affine function of y: compare at the cell's centre and one step along each axis.
    const LinearFit<D>& p = a.fit[i];
    for (int axis = -1; axis < D; ++axis) {
      Vec<D> y = p.center;
      if (axis >= 0) y[axis] += 0.1;
      CHECK(b.fit[i](y) == doctest::Approx(p(y)).epsilon(1e-10).scale(1e-10));
    }
  }
}

}  // namespace

TEST_CASE("a field declared as g(B y) integrates as g at mapped points: the energy, fits and gradient of g(B y)") {
  // Against the same field mapping its points one by one (no declaration),
  // with and without a density, on a convex and a non-convex domain.
  const auto sincos = make_builtin_field("sincos");
  const auto fig15 = make_builtin_field("fig15");
  const auto cubic3 = make_builtin_field("cubic3");
  const FormulaField smooth_rho("1 + 0.5*x^2 + y^2 + 0.3*z^2");
  check_mapped<2>(jittered<2>(6, -1, 1, 50), cube<2>(-1, 1), *sincos, nullptr);
  check_mapped<2>(jittered<2>(6, -1, 1, 51), cube<2>(-1, 1), *sincos, &smooth_rho);
  check_mapped<2>(jittered<2>(5, -1, 1, 52), polygon_file_domain(std::string(OPD_TEST_DATA) + "/l_shape.polygon"),
                  *sincos, &smooth_rho);
  check_mapped<3>(jittered<3>(4, -1, 1, 53), cube<3>(-1, 1), *fig15, nullptr);
  check_mapped<3>(jittered<3>(4, -1, 1, 54), cube<3>(-1, 1), *cubic3, &smooth_rho);
  check_mapped<3>(jittered<3>(3, 0, 1, 55), mesh_file_domain<3>(std::string(OPD_TEST_DATA) + "/lblock.msh"), *fig15,
                  nullptr);
  // A density that is not declared (or of another map) takes the pointwise path for both.
  const Preimage rho_pointwise(smooth_rho, frame_map(3), false);
  const Preimage f_declared(*cubic3, frame_map(3), true), f_pointwise(*cubic3, frame_map(3), false);
  const WeightedSites<3> c = jittered<3>(3, -1, 1, 56);
  CHECK(energy_of<3>(c, cube<3>(-1, 1), f_declared, &rho_pointwise, 4).energy ==
        energy_of<3>(c, cube<3>(-1, 1), f_pointwise, &rho_pointwise, 4).energy);
  // And the mapped path's gradient against finite differences (quadratic g:
  // g(B y) is quadratic too, and degree 4 exact).
  const auto aniso = make_builtin_field("aniso100");
  check_gradient<3>(jittered<3>(3, -1, 1, 57), cube<3>(-1, 1), Preimage(*fig15, frame_map(3), true), nullptr, 4);
  check_gradient<2>(jittered<2>(5, -1, 1, 58), cube<2>(-1, 1), Preimage(*aniso, frame_map(2), true), nullptr, 4);
}

TEST_CASE("a bad sample of a field declared as g(B y) is reported at its point y") {
  const FormulaField root("sqrt(x + 0.5)");  // NaN where x < -0.5
  const Eigen::Matrix3d B = frame_map(3);
  const Preimage declared(root, B, true);
  try {
    energy_of<3>(jittered<3>(4, -1, 1, 59), cube<3>(-1, 1), declared, nullptr, 4);
    FAIL("no error for a NaN of g");
  } catch (const FieldError& e) {
    CHECK(e.point.cwiseAbs().maxCoeff() <= 1);  // in the domain of y, not mapped
    CHECK((B * e.point).x() < -0.5);
    CHECK(std::isnan(declared.value(e.point.x(), e.point.y(), e.point.z())));
  }
}

TEST_CASE("the facet rule of degree 4 is exact for quadratic f: the gradient equals a degree-10 evaluation's") {
  // (f - P_i)^2 - (f - P_j)^2 is of degree 3 for quadratic f, 4 with x - x_i.
  const auto aniso = make_builtin_field("aniso100");
  const auto fig15 = make_builtin_field("fig15");
  const WeightedSites<2> c2 = jittered<2>(6, -1, 1, 60);
  const WeightedSites<3> c3 = jittered<3>(4, -1, 1, 61);
  const EnergyResult<2> a2 = energy_of<2>(c2, cube<2>(-1, 1), *aniso, nullptr, 4);
  const EnergyResult<2> b2 = energy_of<2>(c2, cube<2>(-1, 1), *aniso, nullptr, 10);
  const EnergyResult<3> a3 = energy_of<3>(c3, cube<3>(-1, 1), *fig15, nullptr, 4);
  const EnergyResult<3> b3 = energy_of<3>(c3, cube<3>(-1, 1), *fig15, nullptr, 10);
  const double s2 = b2.position_gradient.cwiseAbs().maxCoeff(), s3 = b3.position_gradient.cwiseAbs().maxCoeff();
  CHECK((a2.position_gradient - b2.position_gradient).cwiseAbs().maxCoeff() <= 1e-11 * s2);
  CHECK((a2.weight_gradient - b2.weight_gradient).cwiseAbs().maxCoeff() <= 1e-11 * s2);
  CHECK((a3.position_gradient - b3.position_gradient).cwiseAbs().maxCoeff() <= 1e-11 * s3);
  CHECK((a3.weight_gradient - b3.weight_gradient).cwiseAbs().maxCoeff() <= 1e-11 * s3);
  EnergyOptions o;
  o.quadrature_degree = 4;
  CHECK(o.facet_degree() == 4);
  o.quadrature_degree = 2;
  CHECK(o.facet_degree() == 3);  // linear f: (P_j - P_i)(2f - ...) (x - x_i) is of degree 3
}

namespace {

// Another field's values, asking for whole passes
// (ScalarField::prefers_whole_passes), counting its calls and the threads
// they come from.
class WholePassField final : public ScalarField {
 public:
  explicit WholePassField(const ScalarField& field) : field_(field) {}
  void values(const PointBatch& b, double* out) const override {
    ++calls_;
    if (std::this_thread::get_id() != caller_) ++foreign_calls_;
    field_.values(b, out);
  }
  bool prefers_whole_passes() const override { return true; }
  std::string description() const override { return "whole passes of " + field_.description(); }
  mutable std::atomic<int> calls_{0}, foreign_calls_{0};
  std::thread::id caller_ = std::this_thread::get_id();

 private:
  const ScalarField& field_;
};

template <int D>
void check_whole_passes(const WeightedSites<D>& c, const Domain<D>& domain, const ScalarField& f,
                        const ScalarField* rho) {
  const WholePassField whole_f(f);
  const std::optional<WholePassField> whole_rho = rho ? std::optional<WholePassField>(std::in_place, *rho) : std::nullopt;
  const auto per_cell = energy_of<D>(c, domain, f, rho, 4, 2);
  const auto whole = energy_of<D>(c, domain, whole_f, whole_rho ? &*whole_rho : nullptr, 4, 2);
  // Cells then facets: one call each, from the calling thread.
  CHECK(whole_f.calls_ == 2);
  CHECK(whole_f.foreign_calls_ == 0);
  if (whole_rho) CHECK(whole_rho->calls_ == 2);
  // The same samples in the same order per cell: the same numbers, bit for bit.
  CHECK(whole.energy == per_cell.energy);
  CHECK((whole.cell_energy - per_cell.cell_energy).cwiseAbs().maxCoeff() == 0);
  CHECK((whole.position_gradient - per_cell.position_gradient).cwiseAbs().maxCoeff() == 0);
  CHECK((whole.weight_gradient - per_cell.weight_gradient).cwiseAbs().maxCoeff() == 0);
}

}  // namespace

TEST_CASE("a field that prefers whole passes is evaluated once per pass, to the same energy and gradient") {
  const auto sincos = make_builtin_field("sincos");
  const FormulaField density("1 + x^2");
  check_whole_passes<2>(jittered<2>(15, -1, 1, 50), cube<2>(-1, 1), *sincos, nullptr);
  check_whole_passes<2>(jittered<2>(15, -1, 1, 51), cube<2>(-1, 1), *sincos, &density);
  const auto cubic = make_builtin_field("cubic3");
  check_whole_passes<3>(jittered<3>(4, -1, 1, 52), cube<3>(-1, 1), *cubic, &density);
  // Its bad samples are reported as a per-cell field's: the lowest cell's first point.
  const FormulaField log_field("log(x + 0.5)");
  const WholePassField whole_log(log_field);
  const WeightedSites<2> c = jittered<2>(7, -1, 1, 53);
  std::string per_cell, whole;
  try {
    energy_of<2>(c, cube<2>(-1, 1), log_field, nullptr, 4, 2);
  } catch (const FieldError& e) {
    per_cell = e.what();
  }
  try {
    energy_of<2>(c, cube<2>(-1, 1), whole_log, nullptr, 4, 2);
  } catch (const FieldError& e) {
    whole = e.what();
  }
  CHECK(!per_cell.empty());
  CHECK(whole == per_cell);
}
