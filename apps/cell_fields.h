// Per-cell values written with a mesh: VTU cell data, SVG colours, histograms.
#pragma once

#include <string>
#include <vector>

namespace opd::app {

// One value per site, indexed like the sites (empty cells included: writers skip
// the cells that have no geometry and keep the site index as `site_id`).
struct CellField {
  std::string name;
  std::vector<double> values;
};

}  // namespace opd::app
