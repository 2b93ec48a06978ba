#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "mesh_support.h"
#include "opd/polytopal_mesh.h"

namespace opd {

bool MeshChecks::measures_match() const {
  const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(b), 1e-300); };
  return close(measure, domain_measure) && close(boundary_measure, domain_boundary_measure);
}

bool MeshChecks::ok() const {
  return bad_interior_faces == 0 && bad_boundary_faces == 0 && open_cells == 0 && hanging_nodes == 0 &&
         duplicated_nodes == 0 && measures_match();
}

template <int D>
double domain_boundary_measure(const Domain<D>& domain) {
  double sum = 0;
  if (!domain.boundary_faces().empty()) {
    for (const BoundaryFace<D>& f : domain.boundary_faces()) {
      if constexpr (D == 2)
        sum += (f.vertex[1] - f.vertex[0]).norm();
      else
        sum += 0.5 * (f.vertex[1] - f.vertex[0]).cross(f.vertex[2] - f.vertex[0]).norm();
    }
    return sum;
  }
  // A convex domain: the cell of a single site is the domain.
  PowerDiagram<D> one;
  const Box<D>& b = domain.bounding_box();
  Points<D> site(D, 1);
  site.col(0) = 0.5 * (b.lo + b.hi);
  one.compute(site, Eigen::VectorXd(), domain);
  const CellView<D> cell = one.cell(0);
  for (int k = 0; k < cell.facet_count; ++k) sum += cell.facet[k].measure;
  return sum;
}

template <int D>
void cell_edges(const PolytopalMesh<D>& mesh, int c, double& shortest, double& diameter) {
  shortest = INFINITY;
  diameter = 0;
  std::vector<int> v;
  for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) {
    oriented_face<D>(mesh, mesh.cell_face[k], v);
    const int edges = D == 2 ? 1 : int(v.size());
    for (int j = 0; j < edges; ++j)
      shortest = std::min(shortest, (mesh.node[v[(j + 1) % v.size()]] - mesh.node[v[j]]).norm());
  }
  for (int a = mesh.cell_node_start[c]; a < mesh.cell_node_start[c + 1]; ++a)
    for (int b = a + 1; b < mesh.cell_node_start[c + 1]; ++b)
      diameter = std::max(diameter, (mesh.node[mesh.cell_node[a]] - mesh.node[mesh.cell_node[b]]).norm());
}

template <int D>
MeshChecks check_mesh(const PolytopalMesh<D>& mesh, const Domain<D>& domain) {
  MeshChecks r;
  r.cells = mesh.cell_count();
  r.nodes = mesh.node_count();
  r.faces = mesh.face_count();
  const Box<D>& box = domain.bounding_box();
  const double extent = (box.hi - box.lo).maxCoeff();

  // Face uses by the cells' face lists.
  std::vector<int> forward(r.faces, 0), backward(r.faces, 0);
  std::vector<int> forward_cell(r.faces, -1), backward_cell(r.faces, -1);
  for (int c = 0; c < r.cells; ++c)
    for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) {
      const int s = mesh.cell_face[k];
      if (s >= 0) {
        ++forward[s];
        forward_cell[s] = c;
      } else {
        ++backward[~s];
        backward_cell[~s] = c;
      }
    }
  for (int f = 0; f < r.faces; ++f) {
    if (mesh.is_boundary(f)) {
      ++r.boundary_faces;
      r.boundary_measure += mesh.face_measure[f];
      if (forward[f] != 1 || backward[f] != 0 || forward_cell[f] != mesh.face_cell[f][0]) ++r.bad_boundary_faces;
    } else if (forward[f] != 1 || backward[f] != 1 || forward_cell[f] != mesh.face_cell[f][0] ||
               backward_cell[f] != mesh.face_cell[f][1] || mesh.face_cell[f][0] == mesh.face_cell[f][1]) {
      ++r.bad_interior_faces;
    }
  }

  // Closed cells: every directed edge of the oriented faces has its reverse.
  std::vector<int> v;
  std::vector<std::pair<int, int>> directed, reversed;
  for (int c = 0; c < r.cells; ++c) {
    directed.clear();
    reversed.clear();
    for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) {
      oriented_face<D>(mesh, mesh.cell_face[k], v);
      if constexpr (D == 2) {
        // A closed loop: each node is entered as often as it is left.
        directed.push_back({v[0], 0});
        reversed.push_back({v[1], 0});
      } else {
        for (std::size_t j = 0; j < v.size(); ++j) {
          directed.push_back({v[j], v[(j + 1) % v.size()]});
          reversed.push_back({v[(j + 1) % v.size()], v[j]});
        }
      }
    }
    std::sort(directed.begin(), directed.end());
    std::sort(reversed.begin(), reversed.end());
    if (directed != reversed) ++r.open_cells;
  }

  // Unique edges (2D: the faces).
  std::vector<std::pair<int, int>> edges;
  for (int f = 0; f < r.faces; ++f) {
    const int size = mesh.face_start[f + 1] - mesh.face_start[f];
    const int* fv = &mesh.face_node[mesh.face_start[f]];
    for (int j = 0; j < (D == 2 ? 1 : size); ++j) {
      const int a = fv[j], b = fv[(j + 1) % size];
      edges.push_back({std::min(a, b), std::max(a, b)});
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  // Hanging nodes: nodes on an edge's interior, found through a grid of buckets
  // about the mean edge length.
  double mean_length = 0;
  for (const auto& e : edges) mean_length += (mesh.node[e.second] - mesh.node[e.first]).norm();
  mean_length = edges.empty() ? extent : mean_length / edges.size();
  const SegmentNodes<D> on_segment(mesh.node, {}, std::max(mean_length, 1e-9 * extent));
  std::vector<std::pair<double, int>> inside;
  for (const auto& e : edges) {
    on_segment.find(e.first, e.second, inside);
    r.hanging_nodes += int(inside.size());
  }

  r.duplicated_nodes = int(close_pairs<D>(mesh.node, 1e-12 * extent).size());
  r.euler_characteristic = r.nodes - int(edges.size()) + (D == 2 ? r.cells : r.faces - r.cells);
  for (double m : mesh.cell_measure) r.measure += m;
  r.domain_measure = domain.measure();
  r.domain_boundary_measure = domain_boundary_measure<D>(domain);
  r.min_edge_ratio = INFINITY;
  for (int c = 0; c < r.cells; ++c) {
    double shortest, diameter;
    cell_edges<D>(mesh, c, shortest, diameter);
    if (diameter > 0 && shortest / diameter < r.min_edge_ratio) r.min_edge_ratio = shortest / diameter, r.min_edge_ratio_cell = c;
  }
  if (r.cells == 0) r.min_edge_ratio = 0;
  return r;
}

template MeshChecks check_mesh<2>(const PolytopalMesh<2>&, const Domain<2>&);
template MeshChecks check_mesh<3>(const PolytopalMesh<3>&, const Domain<3>&);
template double domain_boundary_measure<2>(const Domain<2>&);
template double domain_boundary_measure<3>(const Domain<3>&);
template void cell_edges<2>(const PolytopalMesh<2>&, int, double&, double&);
template void cell_edges<3>(const PolytopalMesh<3>&, int, double&, double&);

}  // namespace opd
