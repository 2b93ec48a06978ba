// The mesh files of `opd mesh -o DIR` besides sites.csv and report.json:
// cells.vtu, cells.obj, cells.off, histograms.svg, and the pictures
// (2D: mesh.svg, fitted.svg; 3D: cutaway.svg, exterior.svg).
#pragma once

#include <string>
#include <vector>

#include "mesh_analysis.h"

namespace opd::app {

struct MeshFilesOptions {
  std::string caption;  // under each picture
  bool svg_sites = false;
};

// Writes each file whole (AtomicFile); returns the file names written, in order.
template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options);

}  // namespace opd::app
