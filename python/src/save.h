// MeshResult.save(dir): the files of `opd mesh -o DIR`, written by the same
// writers (apps/, library opd_app_outputs): sites.csv, the mesh files and
// pictures (mesh_files.h), report.json.
#pragma once

#include <string>
#include <vector>

#include "opd/mesher.h"

namespace opd::python {

struct SaveInfo {
  std::string f, rho, domain;  // as report.json names them ("" rho: 1)
  std::string f_caption, rho_caption;
  std::string f_evaluation, rho_evaluation;
  unsigned long long seed = 1;
  std::string method = "opd", init = "paper";
  int quadrature = 4, threads = 0;
  bool svg_sites = false;
};

template <int D>
std::vector<std::string> save_mesh(const std::string& dir, const MeshResult<D>& result, const Domain<D>& domain,
                                   const ScalarField& f, const ScalarField* rho, const SaveInfo& info);

}  // namespace opd::python
