// libFuzzer harness: the mesh readers (mesh_reader.h): Gmsh .msh, Medit .mesh and
// TetGen .node/.ele, through mesh_file_dimension and mesh_file_domain2/3.
//
// The first byte picks the format (0: .msh, 1: .mesh, 2: .node + .ele, the rest of the
// input split at the first "@@" into the two files). Any bytes either give a domain
// or throw std::invalid_argument naming the file. A domain must have a positive
// finite measure and be partitioned by the power diagram of a few sites.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "opd/mesh_reader.h"
#include "opd/power_diagram.h"
#include "scratch_dir.h"

namespace {

[[noreturn]] void fail(const char* what) { opd_fuzz::fail_finding("fuzz_mesh_reader", what); }

opd_fuzz::ScratchDir scratch;
const std::string msh_path = scratch.path("mesh.msh"), medit_path = scratch.path("mesh.mesh"),
                  node_path = scratch.path("mesh.node"), ele_path = scratch.path("mesh.ele");
const std::string mesh_prefix = scratch.dir() + "/mesh.";  // what every message begins with

void write(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail("cannot write a scratch file");
  if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f) != text.size()) fail("short write");
  std::fclose(f);
}

template <int D>
void check_domain(const opd::Domain<D>& domain) {
  const double measure = domain.measure();
  if (!(measure > 0) || !std::isfinite(measure)) fail("non-finite or non-positive measure");
  const opd::Box<D>& box = domain.bounding_box();
  opd::Points<D> sites(D, 3);
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < D; ++a) sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * (0.2 + 0.3 * ((k + a) % 3));
  opd::PowerDiagram<D> diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, opd::DiagramOptions{1});
  // 1e-9 of the measure; in 3D also what the kernel states (power_diagram.h,
  // accuracy): 1e-14 of the cells' radius, at most the box's diagonal, times
  // their facets' area (a tetrahedron 9e14 long and 4e8 thick, one vertex 2
  // off an axis plane: 5.7e-9 of its volume, 1/40 of that bound).
  double allowed = 1e-9 * measure;
  if constexpr (D == 3) {
    double facet_area = 0;
    for (int i = 0; i < diagram.size(); ++i) {
      const opd::CellView<D> cell = diagram.cell(i);
      for (int f = 0; f < cell.facet_count; ++f) facet_area += cell.facet[f].measure;
    }
    allowed += 1e-14 * (box.hi - box.lo).norm() * facet_area;
  }
  if (!(std::abs(diagram.total_measure() - measure) <= allowed)) fail("cell measures do not sum to the domain's");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 8192) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string path;
  switch (data[0] % 3) {
    case 0:
      path = msh_path;
      write(path, text);
      break;
    case 1:
      path = medit_path;
      write(path, text);
      break;
    default: {
      const std::size_t split = text.find("@@");
      write(node_path, text.substr(0, split));
      write(ele_path, split == std::string::npos ? "" : text.substr(split + 2));
      path = node_path;
    }
  }
  try {
    if (opd::mesh_file_dimension(path) == 2) {
      check_domain<2>(opd::mesh_file_domain<2>(path));
    } else {
      check_domain<3>(opd::mesh_file_domain<3>(path));
    }
  } catch (const std::invalid_argument& e) {
    if (!opd_fuzz::starts_with_untraced(e.what(), mesh_prefix)) fail("message without the file name");
  }
  return 0;
}
