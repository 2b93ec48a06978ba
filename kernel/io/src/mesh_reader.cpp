#include "opd/mesh_reader.h"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <stdexcept>

#include "mesh_checks.h"
#include "mesh_formats.h"

namespace opd {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The physical groups of the mesh's boundary elements by their sorted nodes:
// tags the domain's boundary faces (BoundaryTag: id = index in the domain's
// boundary list, group = the element's physical tag or -1).
template <int D>
class FacetGroups {
 public:
  explicit FacetGroups(const SimplexMesh& mesh) {
    for (std::size_t k = 0; k < mesh.facets.size(); ++k) {
      std::array<int, D> key;
      for (int v = 0; v < D; ++v) key[v] = mesh.facets[k][v];
      std::sort(key.begin(), key.end());
      const int g = k < mesh.facet_group.size() ? mesh.facet_group[k] : -1;
      if (g >= 0) group_.emplace(key, g);  // the first element on these nodes
    }
  }
  BoundaryTagger<D> tagger() const {
    return [this, count = 0](const std::array<int, D>& face) mutable {
      std::array<int, D> key = face;
      std::sort(key.begin(), key.end());
      const auto it = group_.find(key);
      return BoundaryTag{count++, it == group_.end() ? -1 : it->second};
    };
  }

 private:
  std::map<std::array<int, D>, int> group_;
};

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
  if (mesh.cells.empty()) throw std::invalid_argument(name + ": no triangles");
  std::vector<std::vector<int>> triangles;
  Vec2 lo = points[mesh.cells[0][0]], hi = lo;
  double twice_area = 0;
  for (const auto& c : mesh.cells) {
    triangles.push_back({c[0], c[1], c[2]});
    const Vec2 &a = points[c[0]], &b = points[c[1]], &d = points[c[2]];
    twice_area += std::abs((b - a).x() * (d - a).y() - (b - a).y() * (d - a).x());
    for (const Vec2* p : {&a, &b, &d}) {
      lo = lo.cwiseMin(*p);
      hi = hi.cwiseMax(*p);
    }
  }
  // The polygon files' rule (polygon_reader.cpp): cells are cut out with
  // rounding relative to the coordinates, so their areas err by about
  // eps * extent^2 / area; a domain thinner than 1e-6 of its extent cannot be
  // partitioned to 1e-9 (a triangle 1e8 long and 1 wide, turned by 45
  // degrees: 8.9e-9 off).
  const double extent = (hi - lo).maxCoeff();
  if (!(twice_area > 1e-6 * extent * extent))
    throw std::invalid_argument(name + ": the triangles cover (almost) zero area: " + std::to_string(twice_area / 2) +
                                " for an extent of " + std::to_string(extent) +
                                " (a domain thinner than 1e-6 of its extent cannot be partitioned accurately)");
  const FacetGroups<2> groups(mesh);
  return convex_polygons_domain(points, triangles, "mesh " + name, groups.tagger());
}

template <>
Domain3 mesh_domain<3>(SimplexMesh mesh, const std::string& name) {
  if (mesh.dimension != 3) throw std::invalid_argument(name + ": a triangle (2D) mesh where a 3D domain is needed");
  orient(mesh, name);
  check_overlaps<3>(mesh);
  const FacetGroups<3> groups(mesh);
  return tetrahedra_domain(mesh.points, mesh.cells, "mesh " + name, TetrahedraMerge::convex_pieces, groups.tagger());
}

template <>
Domain2 mesh_file_domain<2>(const std::string& path) { return mesh_domain<2>(read_mesh_file(path), path); }
template <>
Domain3 mesh_file_domain<3>(const std::string& path) { return mesh_domain<3>(read_mesh_file(path), path); }

}  // namespace opd

