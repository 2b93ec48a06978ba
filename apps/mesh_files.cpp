#include "mesh_files.h"

#include "obj_off_writer.h"
#include "opd/mesh_writers.h"
#include "svg_cutaway.h"
#include "svg_histograms.h"
#include "svg_mesh.h"
#include "vtu_writer.h"

namespace opd::app {

template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh,
                                          const PolytopalMesh<D>& polytopes, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options) {
  std::vector<std::string> written;
  auto path = [&](const std::string& name) {
    written.push_back(name);
    return dir + "/" + name;
  };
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
  write_cells_vtu<D>(path("cells.vtu"), polytopes, fields);
  write_fit_vtu<D>(path("fit.vtu"), polytopes, mesh.energy.fit);
  write_boundary_vtu<D>(path("boundary.vtu"), polytopes);
  write_mesh_off<D>(path("mesh.off"), polytopes);
  write_mesh_obj<D>(path("mesh.obj"), polytopes);
  if constexpr (D == 2)
    write_polygon_mesh_text(path("mesh.txt"), polytopes);
  else
    write_polyhedral_mesh_text(path("mesh.txt"), polytopes);
  if (options.cell_soup) {
    write_vtu<D>(path("cells_soup.vtu"), mesh.diagram, mesh.cell_fields());
    write_obj<D>(path("cells.obj"), mesh.diagram);
    write_off<D>(path("cells.off"), mesh.diagram);
  }
  if constexpr (D == 2) {
    write_error_svg(path("mesh.svg"), mesh.diagram, sites, mesh.energy.cell_energy, domain.bounding_box(),
                    MeshPicture{options.caption, options.svg_sites});
    write_fitted_svg(path("fitted.svg"), mesh.diagram, mesh.energy.fit, domain.bounding_box(),
                     "piecewise-linear fit, " + options.caption);
  } else {
    const Box<3>& box = domain.bounding_box();
    SolidPicture cut{options.caption, true, 0, 0.5 * (box.lo[0] + box.hi[0])};
    write_solid_svg(path("cutaway.svg"), mesh.diagram, mesh.energy.cell_energy, box, cut);
    SolidPicture outside{options.caption, false, 0, 0};
    write_solid_svg(path("exterior.svg"), mesh.diagram, mesh.energy.cell_energy, box, outside);
  }
  write_histograms_svg(path("histograms.svg"), mesh.summaries, options.caption);
  return written;
}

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
