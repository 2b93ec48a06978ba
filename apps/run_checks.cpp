#include "run_checks.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/power_diagram.h"
#include "opd/site_operations.h"

namespace opd::app {

void require_formula_in_dimension(const std::string& option, const std::string& spec, int dimension) {
  if (dimension != 2) return;
  const std::vector<std::string> names = builtin_field_names();
  if (std::find(names.begin(), names.end(), spec) != names.end() || spec.rfind("aniso:", 0) == 0 ||
      spec.rfind("builtin:", 0) == 0)
    return;
  auto word = [&](std::size_t k) { return k < spec.size() && (std::isalnum((unsigned char)spec[k]) || spec[k] == '_'); };
  for (std::size_t k = 0; k < spec.size(); ++k)
    if (spec[k] == 'z' && !(k > 0 && word(k - 1)) && !word(k + 1))
      throw std::runtime_error(option + " \"" + spec + "\" names z, but the domain is 2D (z = 0 there): " +
                               "write it in x and y, or use a 3D domain (box:x0,x1,y0,y1,z0,z1, ball:..., mesh:...)");
}

template <int D>
void require_nonzero_density(const ScalarField& rho, const std::string& spec, const Domain<D>& domain) {
  constexpr int kSamples = 1000;
  Random random(12345);
  std::vector<double> x(kSamples), y(kSamples), z(kSamples), v(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    const Vec<D> p = random_point<D>(domain, random);
    x[k] = p[0];
    y[k] = p[1];
    z[k] = D == 3 ? p[D - 1] : 0.0;
  }
  rho.values(PointBatch{x.data(), y.data(), D == 3 ? z.data() : nullptr, kSamples}, v.data());
  if (std::all_of(v.begin(), v.end(), [](double r) { return r == 0; }))
    throw std::runtime_error("--rho \"" + spec + "\" is 0 at all of " + std::to_string(kSamples) +
                             " sample points of the domain: the energy would be 0 whatever the sites");
}

std::string quadrature_warning(double energy, double error, int degree) {
  if (!(error > 0.01 * std::abs(energy))) return "";
  char text[512];
  std::snprintf(text, sizeof text,
                "the energy %.4g has a quadrature error estimate of %.3g (%.0f%% of it): f or rho is probably not "
                "smooth on some cells (a singularity such as 1/x, a kink, a jump), so its values are unreliable; "
                "keep the singularity outside the domain, or raise --quadrature (now %d)",
                energy, error, 100 * error / std::abs(energy), degree);
  return text;
}

template <int D>
void resize_sites(WeightedSites<D>& sites, int n, const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                  int quadrature) {
  Points<D> x = sites.positions;
  Eigen::VectorXd w = sites.weighted() ? sites.weights : Eigen::VectorXd::Zero(x.cols());
  PowerDiagram<D> diagram;
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> energy;
  EnergyOptions options;
  options.quadrature_degree = quadrature;
  options.gradient = false;
  auto analyze = [&] {
    diagram.compute(x, w, domain, DiagramOptions{0});
    evaluator.evaluate(diagram, x, f, rho, options, energy);
  };
  auto by_error = [&] {  // largest first, empty cells last; ties by index
    std::vector<int> order(x.cols());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      const bool ea = diagram.cell(a).empty, eb = diagram.cell(b).empty;
      if (ea != eb) return eb;
      return energy.cell_energy[a] > energy.cell_energy[b];
    });
    return order;
  };
  while (x.cols() < n) {
    analyze();
    const std::vector<int> order = by_error();
    const int old = int(x.cols()), add = std::min(old, n - old);
    x.conservativeResize(D, old + add);
    w.conservativeResize(old + add);
    for (int k = 0; k < add; ++k) {
      const int host = order[k];
      if (diagram.cell(host).empty) {  // fewer non-empty cells than sites to add: a random point
        Random random(std::uint64_t(old + k));
        x.col(old + k) = random_point<D>(domain, random);
        w[old + k] = 0;
        continue;
      }
      Vec<D> a, b;
      split_cell<D>(cell_shape<D>(diagram.cell(host)), SplitAxis::long_axis, a, b);
      x.col(host) = a;
      x.col(old + k) = b;
      w[old + k] = w[host];
    }
  }
  if (x.cols() > n) {
    analyze();
    std::vector<int> order = by_error();
    std::vector<char> keep(x.cols(), 0);
    for (int k = 0; k < n; ++k) keep[order[k]] = 1;
    Points<D> kept(D, n);
    Eigen::VectorXd kept_w(n);
    for (int i = 0, j = 0; i < int(x.cols()); ++i)
      if (keep[i]) {
        kept.col(j) = x.col(i);
        kept_w[j++] = w[i];
      }
    x = kept;
    w = kept_w;
  }
  sites = WeightedSites<D>(x, w);
}

template void require_nonzero_density<2>(const ScalarField&, const std::string&, const Domain<2>&);
template void require_nonzero_density<3>(const ScalarField&, const std::string&, const Domain<3>&);
template void resize_sites<2>(WeightedSites<2>&, int, const Domain<2>&, const ScalarField&, const ScalarField*, int);
template void resize_sites<3>(WeightedSites<3>&, int, const Domain<3>&, const ScalarField&, const ScalarField*, int);

}  // namespace opd::app
