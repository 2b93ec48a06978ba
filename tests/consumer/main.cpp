// Uses the libraries (kernel, optimizer, mesh) through their installed contract
// headers only; checks answers known in closed form. Exit 0 when they agree.
#include <cmath>
#include <cstdio>

#include <opd/builtin_fields.h>
#include <opd/energy.h>
#include <opd/mesher.h>
#include <opd/metrics.h>
#include <opd/polytopal_mesh.h>

int main() {
  const opd::Domain2 square = opd::Domain2::box(opd::Vec2(0, 0), opd::Vec2(1, 1));
  // Two sites split the square at x = 0.5 + (w0 - w1) / (2 * 0.5) = 0.6.
  opd::Points<2> sites(2, 2);
  sites << 0.25, 0.75, 0.5, 0.5;
  Eigen::VectorXd weights(2);
  weights << 0.05, -0.05;
  opd::PowerDiagram2 diagram;
  diagram.compute(opd::WeightedSites<2>(sites, weights), square);
  const bool cells_ok = std::abs(diagram.cell(0).measure - 0.6) < 1e-12;
  // Its conforming mesh: two rectangles on 6 nodes, 7 edges (one interior).
  const opd::PolytopalMesh2 polygons = opd::build_mesh<2>(diagram, square);
  const bool mesh_ok = polygons.cell_count() == 2 && polygons.node_count() == 6 && polygons.face_count() == 7 &&
                       opd::check_mesh<2>(polygons, square).ok();

  // One cell, f = x^2 + y^2: E = 2/180 (the best fit of x^2 on [0, 1] leaves 1/180).
  const auto f = opd::make_builtin_field("x2y2");
  opd::Points<2> one(2, 1);
  one << 0.3, 0.6;
  const double energy = opd::opd_energy<2>(opd::WeightedSites<2>(one), square, *f, nullptr).energy;
  const bool energy_ok = std::abs(energy - 2.0 / 180) < 1e-15;

  // The optimizer links and runs: a few sites, a short schedule, a finite energy.
  opd::MesherOptions options;
  options.n_sites = 8;
  options.batches = 2;
  options.mcm.position_iterations = 1;
  options.mcm.weight_iterations = 0;
  options.threads = 1;
  const auto mesh = opd::optimal_power_diagram<2>(square, *f, nullptr, options);
  const bool mesher_ok = mesh.sites.size() == 8 && std::isfinite(mesh.energy) && mesh.energy > 0;

  std::printf("cells %s, mesh %s, energy %s (%.17g), mesher %s (E = %g)\n", cells_ok ? "ok" : "WRONG",
              mesh_ok ? "ok" : "WRONG", energy_ok ? "ok" : "WRONG", energy, mesher_ok ? "ok" : "WRONG", mesh.energy);
  return cells_ok && mesh_ok && energy_ok && mesher_ok ? 0 : 1;
}
