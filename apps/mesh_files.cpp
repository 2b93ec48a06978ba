#include "mesh_files.h"

#include "obj_off_writer.h"
#include "svg_cutaway.h"
#include "svg_histograms.h"
#include "svg_mesh.h"
#include "vtu_writer.h"

namespace opd::app {

template <int D>
std::vector<std::string> write_mesh_files(const std::string& dir, const MeshAnalysis<D>& mesh, const Points<D>& sites,
                                          const Domain<D>& domain, const MeshFilesOptions& options) {
  std::vector<std::string> written;
  auto path = [&](const std::string& name) {
    written.push_back(name);
    return dir + "/" + name;
  };
  write_vtu<D>(path("cells.vtu"), mesh.diagram, mesh.cell_fields());
  write_obj<D>(path("cells.obj"), mesh.diagram);
  write_off<D>(path("cells.off"), mesh.diagram);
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

template std::vector<std::string> write_mesh_files<2>(const std::string&, const MeshAnalysis<2>&, const Points<2>&,
                                                      const Domain<2>&, const MeshFilesOptions&);
template std::vector<std::string> write_mesh_files<3>(const std::string&, const MeshAnalysis<3>&, const Points<3>&,
                                                      const Domain<3>&, const MeshFilesOptions&);

}  // namespace opd::app
