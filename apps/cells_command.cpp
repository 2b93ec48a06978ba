// `opd cells`: the power diagram of given weighted sites, one CSV row per site.
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <set>
#include <string>
#include <stdexcept>

#include "atomic_file.h"
#include "commands.h"
#include "opd/mesher.h"
#include "opd/power_diagram.h"
#include "sites_csv.h"

namespace opd::app {
namespace {

struct CellsOptions {
  SitesInput input;
  std::string output;
  int threads = 0;
};

template <int D>
void write_cells(std::ostream& out, const PowerDiagram<D>& diagram) {
  out.precision(17);
  out << "site,empty,measure,cx,cy" << (D == 3 ? ",cz" : "") << ",neighbors\n";
  std::set<int> neighbors;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    out << i << ',' << (c.empty ? 1 : 0) << ',' << c.measure;
    for (int a = 0; a < D; ++a) out << ',' << (c.empty ? 0.0 : c.centroid[a]);
    // Facets below 1e-12 of the cell's size are rounding slivers of degenerate
    // (co-circular) configurations: a corner touch, not an adjacency.
    const double negligible = 1e-12 * std::pow(c.measure, (D - 1.0) / D);
    neighbors.clear();
    for (int f = 0; f < c.facet_count; ++f)
      if (c.facet[f].neighbor >= 0 && c.facet[f].measure > negligible)
        neighbors.insert(c.facet[f].neighbor);
    out << ',';
    bool first = true;
    for (int j : neighbors) {
      out << (first ? "" : ";") << j;
      first = false;
    }
    out << '\n';
  }
}

template <int D>
void run_cells(const CellsOptions& o, const SitesFile& sites, const Domain<D>& domain) {
  PowerDiagram<D> diagram;
  const Points<D> positions = sites.positions;
  // As opd mesh --sites: a site outside the domain is an error, not an empty cell.
  try {
    check_start<D>(domain, WeightedSites<D>(positions, sites.weights));
  } catch (const std::invalid_argument& e) {
    std::string what = e.what();
    if (what.rfind("start ", 0) == 0) what = what.substr(6);  // "start site 3 of 9 ..." -> "site 3 of 9 ..."
    throw std::runtime_error(o.input.sites + ": " + what);
  }
  const auto start = std::chrono::steady_clock::now();
  diagram.compute(positions, sites.weights, domain, DiagramOptions{o.threads});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.output.empty()) {
    write_cells<D>(std::cout, diagram);
  } else {
    AtomicFile file(o.output);
    write_cells<D>(file.stream(), diagram);
    file.commit();
  }
  std::cerr.precision(15);
  std::cerr << "cells: " << diagram.size() << ", empty: " << diagram.n_empty()
            << ", total measure: " << diagram.total_measure() << " (domain " << domain.measure()
            << "), seconds: " << seconds << '\n';
}

}  // namespace

Action add_cells_command(CLI::App& app) {
  auto o = std::make_shared<CellsOptions>();
  CLI::App* cmd = app.add_subcommand("cells", "Power diagram of given weighted sites");
  add_sites_input_options(cmd, o->input, false);
  cmd->add_option("-o,--output", o->output,
                  "output CSV (site,empty,measure,cx,cy[,cz],neighbors); default standard output")->option_text("FILE.csv");
  cmd->add_option("--threads", o->threads, "threads; default: all cores")->option_text("T")->check(at_least(0));
  return [cmd, o] {
    if (!*cmd) return 0;
    // The output is CSV: a name that says otherwise (cells.vtu) would mislead.
    const std::size_t dot = o->output.rfind('.'), slash = o->output.rfind('/');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash) && o->output.substr(dot) != ".csv")
      throw std::runtime_error("-o " + o->output + ": opd cells writes CSV; name the file .csv (the cells as VTU, OBJ "
                               "or OFF files: opd mesh --sites FILE --f EXPR, which writes cells.vtu)");
    with_sites_on_domain(o->input, [&](const SitesFile& sites, const auto& domain) {
      run_cells<std::decay_t<decltype(domain)>::dimension>(*o, sites, domain);
    });
    return 0;
  };
}

}  // namespace opd::app
