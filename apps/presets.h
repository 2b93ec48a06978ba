// The paper's figures as `opd mesh --preset NAME`: target function, density,
// domain and site count from the captions and Table 1 (Chen et al.).
#pragma once

#include <string>
#include <vector>

namespace opd::app {

struct Preset {
  std::string name;    // "fig8"
  std::string f, rho;  // built-in names or formulas; rho empty: 1
  std::string domain;
  int n;
  std::string about;   // the caption, short, and where a number is our choice
};

const std::vector<Preset>& presets();
// Throws std::invalid_argument naming the unknown preset and listing the known ones.
const Preset& find_preset(const std::string& name);
// Path of a file shipped in data/ (the Fig. 11 model): the first of
// $OPD_DATA_DIR, the install's share/opd and the source tree that has it.
std::string data_file(const std::string& name);

}  // namespace opd::app
