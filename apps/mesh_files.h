// The mesh files of `opd mesh -o DIR` besides sites.csv and report.json: from
// the conforming mesh (opd/mesh_writers.h) cells.vtu, fit.vtu, boundary.vtu,
// mesh.off, mesh.obj, mesh.txt; histograms.svg and the pictures (2D: mesh.svg,
// fitted.svg; 3D: cutaway.svg, exterior.svg); with --cell-soup the former
// per-cell files (cells_soup.vtu, cells.obj, cells.off: every cell its own
// vertices, one VTK cell per convex part).
#pragma once

#include <functional>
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

// Writes each file whole (AtomicFile); returns the file names written, in order:
// mesh_file_jobs' files, then picture_jobs'.
template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh,
                                          const PolytopalMesh<D>& polytopes, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options);

// One output file: its name in DIR, and what writes it whole (AtomicFile).
// A job only reads what it was made from (which must outlive it), so jobs run
// concurrently (run_file_jobs).
struct FileJob {
  std::string name;
  std::function<void()> write;
};

// The files of the conforming mesh: cells.vtu, fit.vtu, boundary.vtu,
// mesh.off, mesh.obj, mesh.txt (and with cell_soup cells_soup.vtu, cells.obj,
// cells.off), in that order.
template <int D>
std::vector<FileJob> mesh_file_jobs(const std::string& dir, const MeshAnalysis<D>& mesh,
                                    const PolytopalMesh<D>& polytopes, const MeshFilesOptions& options);

// The pictures, from the diagram and the analysis alone: 2D mesh.svg,
// fitted.svg; 3D cutaway.svg, exterior.svg; then histograms.svg.
template <int D>
std::vector<FileJob> picture_jobs(const std::string& dir, const MeshAnalysis<D>& mesh, const Points<D>& sites,
                                  const Domain<D>& domain, const MeshFilesOptions& options);

// Runs the jobs on up to `threads` threads (std::thread; 1: in order on the
// caller), each at most once, and rethrows the first failure in job order
// after all have ended (the others' files are then whole or absent).
void run_file_jobs(const std::vector<FileJob>& jobs, int threads);

// report.json "mesh": the conforming mesh's construction and validity checks.
nlohmann::ordered_json mesh_json(const MeshBuildReport& b, const MeshChecks& c);

}  // namespace opd::app
