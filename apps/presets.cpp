#include "presets.h"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace opd::app {

std::string data_file(const std::string& name) {
  // $OPD_DATA_DIR, then the installed copy, then the source tree's (a build
  // that was never installed).
  std::vector<std::string> directories;
  if (const char* env = std::getenv("OPD_DATA_DIR")) directories.push_back(env);
  directories.push_back(OPD_INSTALL_DATA_DIR);
  directories.push_back(OPD_SOURCE_DATA_DIR);
  for (const std::string& directory : directories)
    if (std::ifstream(directory + "/" + name)) return directory + "/" + name;
  return directories.back() + "/" + name;  // the reader then says it is missing
}

// Where the paper gives no domain, it is [-1, 1]^d (the domain of its Figs. 3, 5,
// 9, 12-15). Site counts are Table 1's; where the table and a caption disagree
// the caption wins (Fig. 14: 2000), where both are silent the count is ours.
const std::vector<Preset>& presets() {
  static const std::vector<Preset> all = {
      {"fig1a", "x2y2", "", "box:-1,1,-1,1", 50, "f = x^2+y^2, 50 sites (domain ours: the caption has none)"},
      {"fig1b", "x4y4", "", "box:-1,1,-1,1", 200, "f = x^4+y^4, 200 sites (domain ours)"},
      {"fig1c", "xy", "", "box:-1,1,-1,1", 800, "f = xy, 800 sites (domain ours)"},
      {"fig3", "aniso100", "", "box:-1,1,-1,1", 1000, "f = 100x^2+y^2, 1000 sites (the paper starts it from random sites: --init random)"},
      {"fig7", "quartic_shift", "", "box:-10,10,-10,10", 2000,
       "f = x^4+y^4+(x-3)^2+(y-3)^2 on [-10,10]^2, 2000 sites"},
      {"fig8", "sincos", "", "disk:0,0,1", 500, "f = sin(pi(x+0.5))cos(pi y) on the unit disk, 500 sites"},
      {"fig9a", "cubic2", "", "box:-1,1,-1,1", 800, "f = x^3+y^3, constant density, 800 sites"},
      {"fig9b", "cubic2", "paper_density", "box:-1,1,-1,1", 800,
       "f = x^3+y^3, rho = 1/((x^2+y^2)^2+0.001), 800 sites"},
      {"fig13", "aniso100", "", "box:-1,1,-1,1", 1000, "f = 100x^2+y^2 (OPD vs OVT), 1000 sites"},
      {"fig14", "fig14", "", "box:-1,1,-1,1", 2000, "f = x^2+1e-5y^2+y^4 (OPD vs OVT), 2000 sites"},
      {"fig10", "radial3", "", "ball:0,0,0,1", 500, "f = sqrt(x^2+y^2+z^2) on the unit ball, 500 sites (Table 1; the caption says 800)"},
      // The paper's model is unnamed: ours is an L bracket with two bolt holes
      // (data/bracket.geo, 1534 tetrahedra).
      {"fig11a", "aniso:1,1,1", "", "mesh:" + data_file("bracket.msh"), 2000,
       "f = x^2+y^2+z^2, isotropic, 2000 sites (our bracket for the paper's model)"},
      {"fig11b", "aniso:4,1,1", "", "mesh:" + data_file("bracket.msh"), 2000,
       "f = 4x^2+y^2+z^2, cells 2:1:1, 2000 sites (our bracket)"},
      {"fig11c", "aniso:64,1,1", "", "mesh:" + data_file("bracket.msh"), 2000,
       "f = 64x^2+y^2+z^2, cells 8:1:1, 2000 sites (our bracket)"},
      {"fig12a", "cubic3", "", "box:-1,1,-1,1,-1,1", 1000, "f = x^3+y^3+z^3, constant density, 1000 sites (Table 1 is garbled here)"},
      {"fig12b", "cubic3", "paper_density3", "box:-1,1,-1,1,-1,1", 1000,
       "f = x^3+y^3+z^3, rho = 1/((x^2+y^2+z^2)^2+0.001), 1000 sites"},
      {"fig15", "fig15", "", "box:-1,1,-1,1,-1,1", 1000,
       "f = x^2+y^2+0.01z^2 (OPD vs OVT), 1000 sites (count ours: Table 1 has none)"},
  };
  return all;
}

const Preset& find_preset(const std::string& name) {
  for (const Preset& p : presets())
    if (p.name == name) return p;
  std::string known;
  for (const Preset& p : presets()) known += (known.empty() ? "" : ", ") + p.name;
  throw std::invalid_argument("unknown preset \"" + name + "\" (known: " + known + ")");
}

}  // namespace opd::app
