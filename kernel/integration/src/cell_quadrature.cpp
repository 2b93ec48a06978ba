#include "opd/cell_quadrature.h"

#include <algorithm>

#include "opd/simd.h"

namespace opd {
namespace {

using Matrix2 = Eigen::Matrix2d;
using Matrix3 = Eigen::Matrix3d;

// A vertex or edge vector of a simplex where its points go: B v under a map.
template <int D>
Vec<D> placed(const Eigen::Matrix<double, D, D>* map, const Vec<D>& v) {
  return map ? Vec<D>(*map * v) : v;
}

// The points of one convex part (a one-part view): a fan of triangles from
// its centroid over every edge, not from a vertex. Optimized sites find the
// blind spots of the rule they are optimized with: on Fig. 8's final sites
// (sin*cos, 500 cells) a vertex fan's degree-4 energy read 11% below the
// reference (degree 10), Figs 9b and 1b 5% and 4%, and the sites were worse
// for it; from the centroid the triangles are half as wide, and sites
// optimized with this fan read 0.4-1.1% off. Costs m triangles for m-2:
// 4-11% more instructions per 2D evaluation (diagram included).
void append_convex_points(const CellView<2>& cell, const SimplexRule& rule, QuadraturePoints& out,
                          const Matrix2* map) {
  const int n = cell.vertex_count, m = rule.size();
  const Vec2& centre = cell.centroid;
  const Vec2 origin = placed<2>(map, centre);
  int at = out.extend(m * n);
  double* __restrict x = out.x.data();
  double* __restrict y = out.y.data();
  double* __restrict z = out.z.data();
  double* __restrict w = out.weight.data();
  const double *ra = rule.a.data(), *rb = rule.b.data(), *rw = rule.weight.data();
  for (int k = 0; k < n; ++k) {
    Vec2 e1 = cell.vertex[k] - centre, e2 = cell.vertex[k + 1 == n ? 0 : k + 1] - centre;
    const double area = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    if (!(area > 0)) continue;  // a degenerate edge, or no area at all
    e1 = placed<2>(map, e1);
    e2 = placed<2>(map, e2);
    const double ox = origin.x(), oy = origin.y(), ax = e1.x(), ay = e1.y(), bx = e2.x(), by = e2.y();
    OPD_SIMD()
    for (int q = 0; q < m; ++q) {
      x[at + q] = ox + ra[q] * ax + rb[q] * bx;
      y[at + q] = oy + ra[q] * ay + rb[q] * by;
      z[at + q] = 0.0;
      w[at + q] = area * rw[q];
    }
    at += m;
  }
  out.shrink(at);
}

// A facet holding the apex would give flat tetrahedra.
bool has_apex(const CellView<3>& cell, const Facet& facet) {
  const int* loop = cell.loop + facet.first;
  for (int k = 0; k < facet.size; ++k)
    if (loop[k] == 0) return true;
  return false;
}

void append_convex_points(const CellView<3>& cell, const SimplexRule& rule, QuadraturePoints& out,
                          const Matrix3* map) {
  const Vec3& apex = cell.vertex[0];
  const Vec3 origin = placed<3>(map, apex);
  const int m = rule.size();
  // Each vertex's edge vector from the apex, and where it goes under the map,
  // once per vertex instead of once per tetrahedron holding it (a vertex is
  // in about three of them; the values are the same).
  const int nv = cell.vertex_count;
  out.edges.resize(std::size_t(6) * nv);
  double* __restrict edge = out.edges.data();
  for (int v = 0; v < nv; ++v) {
    const Vec3 e = cell.vertex[v] - apex, b = placed<3>(map, e);
    double* slot = edge + 6 * v;
    slot[0] = e.x(), slot[1] = e.y(), slot[2] = e.z(), slot[3] = b.x(), slot[4] = b.y(), slot[5] = b.z();
  }
  // Facets holding the apex would give flat tetrahedra: counted once, skipped.
  out.skip.resize(cell.facet_count);
  int tetrahedra = 0;
  for (int f = 0; f < cell.facet_count; ++f) {
    const bool skip = has_apex(cell, cell.facet[f]);
    out.skip[f] = skip;
    if (!skip) tetrahedra += cell.facet[f].size - 2;
  }
  int at = out.extend(m * tetrahedra);
  double* __restrict x = out.x.data();
  double* __restrict y = out.y.data();
  double* __restrict z = out.z.data();
  double* __restrict w = out.weight.data();
  const double *ra = rule.a.data(), *rb = rule.b.data(), *rc = rule.c.data(), *rw = rule.weight.data();
  const double ox = origin.x(), oy = origin.y(), oz = origin.z();
  for (int f = 0; f < cell.facet_count; ++f) {
    if (out.skip[f]) continue;
    const Facet& facet = cell.facet[f];
    const int* loop = cell.loop + facet.first;
    const double* p1 = edge + 6 * loop[0];
    const Vec3 e1(p1[0], p1[1], p1[2]);
    const double ax = p1[3], ay = p1[4], az = p1[5];
    for (int k = 1; k + 1 < facet.size; ++k) {
      const double* p2 = edge + 6 * loop[k];
      const double* p3 = edge + 6 * loop[k + 1];
      const Vec3 e2(p2[0], p2[1], p2[2]), e3(p3[0], p3[1], p3[2]);
      const double triple = e1.dot(e2.cross(e3));  // positive: loops are outward
      if (!(triple > 0)) continue;  // tested before the division, which it then need not wait for
      const double volume = triple / 6;
      // Scalars, not Vec3 members: the compiler could not prove the stores
      // leave the vertices alone, reloaded them per point and kept the loop
      // scalar (13% of a Fig. 15 run).
      const double bx = p2[3], by = p2[4], bz = p2[5], cx = p3[3], cy = p3[4], cz = p3[5];
      OPD_SIMD()
      for (int q = 0; q < m; ++q) {
        x[at + q] = ox + ra[q] * ax + rb[q] * bx + rc[q] * cx;
        y[at + q] = oy + ra[q] * ay + rb[q] * by + rc[q] * cy;
        z[at + q] = oz + ra[q] * az + rb[q] * bz + rc[q] * cz;
        w[at + q] = volume * rw[q];
      }
      at += m;
    }
  }
  out.shrink(at);
}

void append_convex_facet_points(const CellView<2>& cell, int f, const SegmentRule& segment,
                                const SimplexRule&, QuadraturePoints& out, const Matrix2* map) {
  const Facet& facet = cell.facet[f];
  const Vec2& from = cell.vertex[facet.first];
  const Vec2& to = cell.vertex[facet.first + 1 == cell.vertex_count ? 0 : facet.first + 1];
  if (!(facet.measure > 0)) return;
  const Vec2 a = placed<2>(map, from), e = placed<2>(map, Vec2(to - from));
  const int m = segment.size(), at = out.extend(m);
  for (int q = 0; q < m; ++q) {
    out.x[at + q] = a.x() + segment.t[q] * e.x();
    out.y[at + q] = a.y() + segment.t[q] * e.y();
    out.z[at + q] = 0.0;
    out.weight[at + q] = facet.measure * segment.weight[q];
  }
}

void append_convex_facet_points(const CellView<3>& cell, int f, const SegmentRule&,
                                const SimplexRule& triangle, QuadraturePoints& out, const Matrix3* map) {
  const Facet& facet = cell.facet[f];
  const int* loop = cell.loop + facet.first;
  const Vec3& p0 = cell.vertex[loop[0]];
  const Vec3 origin = placed<3>(map, p0);
  const int m = triangle.size();
  int at = out.extend(m * std::max(facet.size - 2, 0));  // one resize per facet, not per triangle
  double* __restrict x = out.x.data();
  double* __restrict y = out.y.data();
  double* __restrict z = out.z.data();
  double* __restrict w = out.weight.data();
  const double *ra = triangle.a.data(), *rb = triangle.b.data(), *rw = triangle.weight.data();
  for (int k = 1; k + 1 < facet.size; ++k) {
    const Vec3 e1 = cell.vertex[loop[k]] - p0, e2 = cell.vertex[loop[k + 1]] - p0;
    const double area = 0.5 * e1.cross(e2).norm();
    if (!(area > 0)) continue;
    const Vec3 b1 = placed<3>(map, e1), b2 = placed<3>(map, e2);
    const double ox = origin.x(), oy = origin.y(), oz = origin.z(), ax = b1.x(), ay = b1.y(), az = b1.z(),
                 bx = b2.x(), by = b2.y(), bz = b2.z();
    OPD_SIMD()
    for (int q = 0; q < m; ++q) {
      x[at + q] = ox + ra[q] * ax + rb[q] * bx;
      y[at + q] = oy + ra[q] * ay + rb[q] * by;
      z[at + q] = oz + ra[q] * az + rb[q] * bz;
      w[at + q] = area * rw[q];
    }
    at += m;
  }
  out.shrink(at);
}

}  // namespace

template <int D>
void append_cell_points(const CellView<D>& cell, const SimplexRule& rule, QuadraturePoints& out,
                        const Eigen::Matrix<double, D, D>* map) {
  if (cell.empty) return;
  for (int p = 0; p < cell.part_count; ++p) append_convex_points(cell.part(p), rule, out, map);
}

template <int D>
void append_facet_points(const CellView<D>& cell, int f, const SegmentRule& segment, const SimplexRule& triangle,
                         QuadraturePoints& out, const Eigen::Matrix<double, D, D>* map) {
  int p = 0;
  if (cell.part_count > 1)
    while (p + 1 < cell.part_count && f >= cell.parts[p + 1].first_facet) ++p;
  const int first = cell.part_count > 1 ? cell.parts[p].first_facet : 0;
  append_convex_facet_points(cell.part(p), f - first, segment, triangle, out, map);
}

template void append_cell_points<2>(const CellView<2>&, const SimplexRule&, QuadraturePoints&, const Matrix2*);
template void append_cell_points<3>(const CellView<3>&, const SimplexRule&, QuadraturePoints&, const Matrix3*);
template void append_facet_points<2>(const CellView<2>&, int, const SegmentRule&, const SimplexRule&,
                                     QuadraturePoints&, const Matrix2*);
template void append_facet_points<3>(const CellView<3>&, int, const SegmentRule&, const SimplexRule&,
                                     QuadraturePoints&, const Matrix3*);

}  // namespace opd
