// Copying a clipped convex cell (PowerCell2 / PowerCell3) out into flat
// vertex / facet / loop arrays, with its measure and centroid: shared by the
// power diagram and by the half-space intersection of domains, so that both
// give the same polytope to the last bit.
#pragma once

#include <algorithm>
#include <type_traits>
#include <vector>

#include "opd/power_cell_2d.h"
#include "opd/power_cell_3d.h"
#include "opd/power_diagram.h"

namespace opd {

template <int D>
using CellOf = std::conditional_t<D == 2, PowerCell2, PowerCell3>;

// Working vectors of append_convex, kept between cells to avoid allocation.
struct FacetScratch {
  std::vector<int> facet_plane, facet_size, loop_vertex;
  std::vector<int> plane_facet;  // 3D, see fan_apex
};

// The quadrature fans tetrahedra from a 3D cell's vertex 0 to every facet not
// on it (cell_quadrature): the apex should be the vertex whose facets hold the
// most triangles, which need no tetrahedra (random cells: 7% fewer than from
// the first vertex). Returns it, the lowest index among equals.
inline int fan_apex(const PowerCell3& c, FacetScratch& s) {
  // Per plane, its facet's triangles (the table only grows).
  const int np = int(c.planes().size());
  if (int(s.plane_facet.size()) < np) s.plane_facet.resize(2 * np);
  std::fill_n(s.plane_facet.data(), np, 0);
  for (std::size_t f = 0; f < s.facet_plane.size(); ++f) s.plane_facet[s.facet_plane[f]] = s.facet_size[f] - 2;
  int apex = 0, most = -1;
  for (int v = 0; v < c.vertex_count(); ++v) {
    const int* p = c.vertex_planes(v);
    const int triangles = s.plane_facet[p[0]] + s.plane_facet[p[1]] + s.plane_facet[p[2]];
    if (triangles > most) apex = v, most = triangles;
  }
  return apex;
}

// Writes the facet's fields in place: a Facet built on the stack and copied
// was read back as one 16-byte load of two smaller stores, which the CPU
// cannot forward (a stall per facet).
template <class Block>
void append_facet(Block& block, int neighbor, int first, int size, double measure) {
  Facet& f = block.facet.emplace_back();
  f.neighbor = neighbor;
  f.first = first;
  f.size = size;
  f.measure = measure;
}

// Appends the convex cell `c` (local coordinates around x) to `block`: its
// vertices, facets and loops, indices relative to its own first vertex / loop.
// Facet neighbours are the tags, or with `site_of` (a power diagram's cell,
// whose tags are slots) site_of[tag] for the tags >= 0; 2D cells then start
// from the edge of the lowest such neighbour (PowerCell2::lowest_neighbor_edge),
// else from vertex 0.
// Returns false if the cell's facets could not be recovered (3D: a facet loop
// did not close, PowerCell3::facets); the caller flags the cell degenerate.
template <int D, class Block>
bool append_convex(const CellOf<D>& c, const Vec<D>& x, Block& block, FacetScratch& s, CellPart<D>& part,
                   const int* site_of = nullptr) {
  const auto neighbor = [site_of](int tag) { return site_of && tag >= 0 ? site_of[tag] : tag; };
  part.first_vertex = int(block.vertex.size());
  part.first_facet = int(block.facet.size());
  part.first_loop = int(block.loop.size());
  if constexpr (D == 2) {
    // A diagram's cells are written from the edge of the lowest neighbour: the
    // quadrature's fan (and its sums) starts at vertex 0, which is then a
    // function of the cell, not of the order of its clips (which hints change).
    const int m = c.size(), start = site_of ? c.lowest_neighbor_edge(site_of) : 0;
    const Vec2& base = c.vertex(start);
    double twice = 0;  // area and moment of the fan from the first vertex
    Vec2 moment = Vec2::Zero();
    int k = start;
    for (int e = 0; e < m; ++e) {
      const int k1 = k + 1 == m ? 0 : k + 1;
      const Vec2& a = c.vertex(k);
      const Vec2& b = c.vertex(k1);
      block.vertex.push_back(a + x);
      append_facet(block, neighbor(c.edge_tag(k)), e, 2, (b - a).norm());
      if (e >= 1 && e + 1 < m) {
        const Vec2 p = a - base, q = b - base;
        const double t = p.x() * q.y() - p.y() * q.x();
        twice += t;
        moment += t * (p + q);
      }
      k = k1;
    }
    part.vertex_count = part.facet_count = m;
    part.measure = 0.5 * twice;
    part.centroid = (twice > 0 ? Vec2(base + moment / (3 * twice)) : base) + x;
    return true;
  } else {
    const bool closed = c.facets(s.facet_plane, s.facet_size, s.loop_vertex);
    // Vertex 0 and the apex swap places (the loops are renamed to match).
    const int apex_vertex = fan_apex(c, s), nv = c.vertex_count();
    const auto renamed = [apex_vertex](int v) { return v == 0 ? apex_vertex : v == apex_vertex ? 0 : v; };
    const auto vertex = [&](int v) -> const Vec3& { return c.vertex(renamed(v)); };
    for (int v = 0; v < nv; ++v) block.vertex.push_back(vertex(v) + x);
    for (int& v : s.loop_vertex) v = renamed(v);
    block.loop.insert(block.loop.end(), s.loop_vertex.begin(), s.loop_vertex.end());
    // Volume and centroid from tetrahedra (apex, facet fan), in local
    // coordinates. Each one's volume is its height below the facet's plane
    // (unit normal n, offset: offset - n . apex) times n . (twice its base's
    // area vector), not the triple product of its edges: on a needle those are
    // long and nearly parallel, and the triple product lost 1e-16 times the
    // aspect ratio squared (6e-6 of a tetrahedron 7e5 times longer than thick).
    const Vec3 apex = vertex(0);
    double volume = 0;
    Vec3 moment = Vec3::Zero();
    int at = 0;
    for (std::size_t f = 0; f < s.facet_plane.size(); ++f) {
      const int size = s.facet_size[f];
      const int* loop = &s.loop_vertex[at];
      const PowerCell3::Plane& plane = c.planes()[s.facet_plane[f]];
      const double height = plane.offset - plane.normal.dot(apex);
      const Vec3& p0 = vertex(loop[0]);
      Vec3 area_vector = Vec3::Zero();
      for (int k = 1; k + 1 < size; ++k) {
        const Vec3& p1 = vertex(loop[k]);
        const Vec3& p2 = vertex(loop[k + 1]);
        const Vec3 twice_area = (p1 - p0).cross(p2 - p0);
        area_vector += twice_area;
        const double v6 = height * plane.normal.dot(twice_area);
        volume += v6;
        moment += v6 * (apex + p0 + p1 + p2);
      }
      append_facet(block, neighbor(plane.tag), at, size, 0.5 * area_vector.norm());
      at += size;
    }
    part.vertex_count = nv;
    part.facet_count = int(s.facet_plane.size());
    part.measure = volume / 6;
    part.centroid = (volume > 0 ? Vec3(moment / (4 * volume)) : apex) + x;
    return closed;
  }
}

}  // namespace opd
