// The mesh files of `opd mesh -o DIR` besides sites.csv and report.json: from
// the conforming mesh (opd/mesh_writers.h) cells.vtu, fit.vtu, boundary.vtu,
// mesh.off, mesh.obj, mesh.txt; histograms.svg and the pictures (2D: mesh.svg,
// fitted.svg; 3D: cutaway.svg, exterior.svg); with --cell-soup the former
// per-cell files (cells_soup.vtu, cells.obj, cells.off: every cell its own
// vertices, one VTK cell per convex part).
#pragma once

#include <string>
#include <vector>

#include "mesh_analysis.h"
#include "opd/polytopal_mesh.h"

namespace opd::app {

struct MeshFilesOptions {
  std::string caption;  // under each picture
  bool svg_sites = false;
  bool cell_soup = false;
};

// Writes each file whole (AtomicFile); returns the file names written, in order.
template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh,
                                          const PolytopalMesh<D>& polytopes, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options);

// report.json "mesh": the conforming mesh's construction and validity checks.
nlohmann::ordered_json mesh_json(const MeshBuildReport& b, const MeshChecks& c);

}  // namespace opd::app
