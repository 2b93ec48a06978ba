#include "mesh_files.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>
#include <system_error>
#include <thread>

#include "obj_off_writer.h"
#include "opd/mesh_writers.h"
#include "svg_cutaway.h"
#include "svg_histograms.h"
#include "svg_mesh.h"
#include "vtu_writer.h"

namespace opd::app {

template <int D>
std::vector<FileJob> mesh_file_jobs(const std::string& dir, const MeshAnalysis<D>& mesh,
                                    const PolytopalMesh<D>& polytopes, const MeshFilesOptions& options) {
  std::vector<FileJob> jobs;
  auto add = [&](const std::string& name, std::function<void(const std::string&)> write) {
    const std::string path = dir + "/" + name;
    jobs.push_back(FileJob{name, [write = std::move(write), path] { write(path); }});
  };
  add("cells.vtu", [&mesh, &polytopes](const std::string& path) {
    // Cell data: the analysis' per-site values (the measure comes from the mesh's
    // nodes), the fit at the cell's centroid and its gradient (3 components).
    std::vector<SiteField> fields;
    for (const CellField& f : mesh.cell_fields())
      if (f.name != "area" && f.name != "volume") fields.push_back(SiteField{f.name, 1, f.values});
    const int n = mesh.diagram.size();
    SiteField value{"fit_value", 1, std::vector<double>(n, 0.0)}, gradient{"fit_gradient", 3, std::vector<double>(3 * n, 0.0)};
    // The centroid of each site's written cells together (the diagram cell's,
    // unless --min-edge moved nodes).
    std::vector<double> measure(n, 0.0);
    std::vector<Vec<D>> moment(n, Vec<D>::Zero());
    for (int c = 0; c < polytopes.cell_count(); ++c) {
      measure[polytopes.cell_site[c]] += polytopes.cell_measure[c];
      moment[polytopes.cell_site[c]] += polytopes.cell_measure[c] * polytopes.cell_centroid[c];
    }
    for (int i = 0; i < n; ++i) {
      if (!(measure[i] > 0)) continue;
      const LinearFit<D>& fit = mesh.energy.fit[i];
      value.values[i] = fit(Vec<D>(moment[i] / measure[i]));
      for (int a = 0; a < D; ++a) gradient.values[3 * i + a] = fit.slope[a];
    }
    fields.push_back(value);
    fields.push_back(gradient);
    write_cells_vtu<D>(path, polytopes, fields);
  });
  add("fit.vtu", [&mesh, &polytopes](const std::string& path) { write_fit_vtu<D>(path, polytopes, mesh.energy.fit); });
  add("boundary.vtu", [&polytopes](const std::string& path) { write_boundary_vtu<D>(path, polytopes); });
  add("mesh.off", [&polytopes](const std::string& path) { write_mesh_off<D>(path, polytopes); });
  add("mesh.obj", [&polytopes](const std::string& path) { write_mesh_obj<D>(path, polytopes); });
  add("mesh.txt", [&polytopes](const std::string& path) {
    if constexpr (D == 2)
      write_polygon_mesh_text(path, polytopes);
    else
      write_polyhedral_mesh_text(path, polytopes);
  });
  if (options.cell_soup) {
    add("cells_soup.vtu", [&mesh](const std::string& path) { write_vtu<D>(path, mesh.diagram, mesh.cell_fields()); });
    add("cells.obj", [&mesh](const std::string& path) { write_obj<D>(path, mesh.diagram); });
    add("cells.off", [&mesh](const std::string& path) { write_off<D>(path, mesh.diagram); });
  }
  return jobs;
}

template <int D>
std::vector<FileJob> picture_jobs(const std::string& dir, const MeshAnalysis<D>& mesh, const Points<D>& sites,
                                  const Domain<D>& domain, const MeshFilesOptions& options) {
  std::vector<FileJob> jobs;
  auto add = [&](const std::string& name, std::function<void(const std::string&)> write) {
    const std::string path = dir + "/" + name;
    jobs.push_back(FileJob{name, [write = std::move(write), path] { write(path); }});
  };
  const std::string caption = options.caption;
  if constexpr (D == 2) {
    const Box<2> box = domain.bounding_box();
    const bool svg_sites = options.svg_sites;
    add("mesh.svg", [&mesh, &sites, box, caption, svg_sites](const std::string& path) {
      write_error_svg(path, mesh.diagram, sites, mesh.energy.cell_energy, box, MeshPicture{caption, svg_sites});
    });
    add("fitted.svg", [&mesh, box, caption](const std::string& path) {
      write_fitted_svg(path, mesh.diagram, mesh.energy.fit, box, "piecewise-linear fit, " + caption);
    });
  } else {
    (void)sites;
    const Box<3> box = domain.bounding_box();
    add("cutaway.svg", [&mesh, box, caption](const std::string& path) {
      SolidPicture cut{caption, true, 0, 0.5 * (box.lo[0] + box.hi[0])};
      write_solid_svg(path, mesh.diagram, mesh.energy.cell_energy, box, cut);
    });
    add("exterior.svg", [&mesh, box, caption](const std::string& path) {
      SolidPicture outside{caption, false, 0, 0};
      write_solid_svg(path, mesh.diagram, mesh.energy.cell_energy, box, outside);
    });
  }
  add("histograms.svg", [&mesh, caption](const std::string& path) { write_histograms_svg(path, mesh.summaries, caption); });
  return jobs;
}

void run_file_jobs(const std::vector<FileJob>& jobs, int threads) {
  const int count = int(jobs.size());
  std::vector<std::exception_ptr> failure(count);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k = next++; k < count; k = next++) {
      try {
        jobs[k].write();
      } catch (...) {
        failure[k] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < std::min(threads, count); ++t) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no more threads: the ones there (and this one) do the rest
    }
  }
  work();
  for (std::thread& h : helpers) h.join();
  for (const std::exception_ptr& e : failure)
    if (e) std::rethrow_exception(e);
}

template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh,
                                          const PolytopalMesh<D>& polytopes, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options) {
  std::vector<FileJob> jobs = mesh_file_jobs<D>(dir, mesh, polytopes, options);
  for (FileJob& job : picture_jobs<D>(dir, mesh, sites, domain, options)) jobs.push_back(std::move(job));
  run_file_jobs(jobs, 1);
  std::vector<std::string> written;
  for (const FileJob& job : jobs) written.push_back(job.name);
  return written;
}

template std::vector<FileJob> mesh_file_jobs<2>(const std::string&, const MeshAnalysis<2>&, const PolytopalMesh<2>&,
                                                const MeshFilesOptions&);
template std::vector<FileJob> mesh_file_jobs<3>(const std::string&, const MeshAnalysis<3>&, const PolytopalMesh<3>&,
                                                const MeshFilesOptions&);
template std::vector<FileJob> picture_jobs<2>(const std::string&, const MeshAnalysis<2>&, const Points<2>&,
                                              const Domain<2>&, const MeshFilesOptions&);
template std::vector<FileJob> picture_jobs<3>(const std::string&, const MeshAnalysis<3>&, const Points<3>&,
                                              const Domain<3>&, const MeshFilesOptions&);
template std::vector<std::string> write_mesh_files<2>(const std::string&, const MeshAnalysis<2>&,
                                                      const PolytopalMesh<2>&, const Points<2>&, const Domain<2>&,
                                                      const MeshFilesOptions&);
template std::vector<std::string> write_mesh_files<3>(const std::string&, const MeshAnalysis<3>&,
                                                      const PolytopalMesh<3>&, const Points<3>&, const Domain<3>&,
                                                      const MeshFilesOptions&);

// report.json "mesh": the conforming mesh's construction and validity checks.
nlohmann::ordered_json mesh_json(const MeshBuildReport& b, const MeshChecks& c) {
  nlohmann::ordered_json j;
  j["ok"] = c.ok();
  j["cells"] = c.cells;
  j["nodes"] = c.nodes;
  j["faces"] = c.faces;
  j["boundary_faces"] = c.boundary_faces;
  j["bad_interior_faces"] = c.bad_interior_faces;
  j["bad_boundary_faces"] = c.bad_boundary_faces;
  j["open_cells"] = c.open_cells;
  j["hanging_nodes"] = c.hanging_nodes;
  j["duplicated_nodes"] = c.duplicated_nodes;
  j["euler_characteristic"] = c.euler_characteristic;
  j["measure"] = c.measure;
  j["domain_measure"] = c.domain_measure;
  j["boundary_measure"] = c.boundary_measure;
  j["domain_boundary_measure"] = c.domain_boundary_measure;
  j["min_edge_ratio"] = c.min_edge_ratio;
  j["merged_sites"] = b.merged_sites;
  j["disconnected_sites"] = b.disconnected;
  j["cells_with_holes"] = b.cells_with_holes;
  j["degenerate_vertices"] = b.degenerate_vertices;
  j["welded_nodes"] = b.welded_nodes;
  j["interface_junctions"] = b.interface_junctions;
  j["inserted_nodes"] = b.inserted_nodes;
  j["unmatched_names"] = b.unmatched_names;
  j["dropped_faces"] = b.dropped_faces;
  return j;
}

}  // namespace opd::app
