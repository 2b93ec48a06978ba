// The reference energy against a closed form, against a much finer rule, and
// its error estimate against the error it estimates.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "opd/domain_spec.h"
#include "opd/domain.h"
#include "opd/field_factory.h"
#include "opd/reference_energy.h"

using namespace opd;

TEST_CASE("reference energy: x^4 on one square cell is the closed form, the working rule is not exact") {
  // Best linear fit of x^4 on [0,1]: -1/5 + 4x/5; E = 1/9 - 7/75 = 4/225.
  const Domain2 square = parse_domain<2>("box:0,1,0,1");
  Points<2> site(2, 1);
  site << 0.5, 0.5;
  PowerDiagram2 diagram;
  diagram.compute(site, Eigen::VectorXd::Zero(1), square);
  const auto f = make_field("x^4");
  const ReferenceEnergy<2> reference = reference_energy<2>(diagram, site, *f, nullptr, 1);
  CHECK(reference.degree == kReferenceQuadratureDegree);
  CHECK(std::abs(reference.cells.energy - 4.0 / 225) < 1e-15);
  CHECK(reference.error < 1e-15);  // degree 8 is exact too
  EnergyResult<2> working;
  EnergyEvaluator<2>().evaluate(diagram, site, *f, nullptr, EnergyOptions{}, working);
  CHECK(std::abs(working.energy - 4.0 / 225) > 1e-5);
  // A higher working degree raises the reference degree with it.
  CHECK(reference_energy<2>(diagram, site, *f, nullptr, 1, 14).degree == 14);
}

// The reference energy of random cells under a peaked density, its error
// against a degree-20 rule; returns whether the estimate bounds that error.
template <int D>
bool check_against_finer_rule(const char* domain_spec, const char* f_spec, const char* rho_spec, int n,
                              int seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Points<D> sites(D, n);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) sites(a, i) = u(rng);
  Domain<D> domain;
  if constexpr (D == 2)
    domain = parse_domain<2>(domain_spec);
  else
    domain = parse_domain<3>(domain_spec);
  PowerDiagram<D> diagram;
  diagram.compute(sites, Eigen::VectorXd::Zero(n), domain);
  const auto f = make_field(f_spec);
  const auto rho = make_field(rho_spec);
  const ReferenceEnergy<D> reference = reference_energy<D>(diagram, sites, *f, rho.get(), 2);
  EnergyOptions fine;
  fine.gradient = false;
  fine.quadrature_degree = 20;
  EnergyResult<D> truth;
  EnergyEvaluator<D>().evaluate(diagram, sites, *f, rho.get(), fine, truth);
  const double true_error = std::abs(reference.cells.energy - truth.energy);
  INFO("seed ", seed, ": reference ", reference.cells.energy, ", degree 20 ", truth.energy, ", estimate ",
       reference.error);
  CHECK(true_error < 1e-4 * truth.energy);
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += reference.cells.cell_energy[i];
  CHECK(std::abs(sum - reference.cells.energy) <= 1e-12 * reference.cells.energy);
  return true_error <= reference.error;
}

TEST_CASE("reference energy: within its error estimate of a degree-20 rule under a peaked density") {
  // Fig. 9b's and 12b's f and density: the working rule is 3-6% low on optimized sites.
  // In 2D the estimate bounds the error (by 9x or more on these seeds). In 3D
  // the degrees converge slowly under this density and the estimate is the
  // error's order, not a bound: it is exceeded on 3 of these 12 seeds (up to
  // 12x, depending on the cells' fans), so the test asks for most, not all.
  int bounded3 = 0;
  for (int seed = 1; seed <= 12; ++seed) {
    CHECK(check_against_finer_rule<2>("box:-1,1,-1,1", "x^3+y^3", "1/((x^2+y^2)^2+0.001)", 300, seed));
    bounded3 += check_against_finer_rule<3>("box:-1,1,-1,1,-1,1", "x^3+y^3+z^3", "1/((x^2+y^2+z^2)^2+0.001)", 200,
                                            seed);
  }
  CHECK(bounded3 >= 6);
}
