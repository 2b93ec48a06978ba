#include "opd/mesh_reader.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mesh_checks.h"
#include "mesh_formats.h"

namespace opd {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

SimplexMesh read_mesh_file(const std::string& path) {
  if (ends_with(path, ".msh")) return read_gmsh(path);
  if (ends_with(path, ".mesh")) return read_medit(path);
  if (ends_with(path, ".node") || ends_with(path, ".ele"))
    return read_tetgen(path.substr(0, path.rfind('.')));
  throw std::invalid_argument(path + ": unknown mesh format (extensions: .msh Gmsh 4 ASCII, .mesh Medit, "
                              ".node/.ele TetGen)");
}

int mesh_file_dimension(const std::string& path) { return read_mesh_file(path).dimension; }
template <>
Domain2 mesh_domain<2>(SimplexMesh mesh, const std::string& name) {
  if (mesh.dimension != 2)
    throw std::invalid_argument(name + ": a tetrahedral (3D) mesh where a 2D domain is needed");
  double z_lo = INFINITY, z_hi = -INFINITY, scale = 0;
  for (const auto& c : mesh.cells)
    for (int v = 0; v < 3; ++v) {
      z_lo = std::min(z_lo, mesh.points[c[v]].z());
      z_hi = std::max(z_hi, mesh.points[c[v]].z());
      scale = std::max(scale, mesh.points[c[v]].cwiseAbs().maxCoeff());
    }
  if (z_hi - z_lo > 1e-12 * scale)
    throw std::invalid_argument(name + ": the triangles do not lie in one plane z = constant (a surface mesh?)");
  orient(mesh, name);
  check_overlaps<2>(mesh);
  std::vector<Vec2> points;
  for (const Vec3& p : mesh.points) points.emplace_back(p.x(), p.y());
  std::vector<std::vector<int>> triangles;
  for (const auto& c : mesh.cells) triangles.push_back({c[0], c[1], c[2]});
  return convex_polygons_domain(points, triangles, "mesh " + name);
}

template <>
Domain3 mesh_domain<3>(SimplexMesh mesh, const std::string& name) {
  if (mesh.dimension != 3) throw std::invalid_argument(name + ": a triangle (2D) mesh where a 3D domain is needed");
  orient(mesh, name);
  check_overlaps<3>(mesh);
  return tetrahedra_domain(mesh.points, mesh.cells, "mesh " + name);
}

template <>
Domain2 mesh_file_domain<2>(const std::string& path) { return mesh_domain<2>(read_mesh_file(path), path); }
template <>
Domain3 mesh_file_domain<3>(const std::string& path) { return mesh_domain<3>(read_mesh_file(path), path); }

}  // namespace opd

