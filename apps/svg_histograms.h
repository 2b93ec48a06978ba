// histograms.svg: the distributions of the paper's quality measures (Hessian
// variation, shape ratio, modified area), one panel each, like its Figs. 13-15.
#pragma once

#include <string>
#include <vector>

#include "opd/metrics.h"

namespace opd::app {

struct NamedSummary {
  std::string name;
  Summary summary;
};

void write_histograms_svg(const std::string& path, const std::vector<NamedSummary>& panels,
                          const std::string& caption);

}  // namespace opd::app
