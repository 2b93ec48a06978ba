#include "opd/cell_quadrature.h"

namespace opd {
namespace {

void push(QuadraturePoints& out, double x, double y, double z, double w) {
  out.x.push_back(x);
  out.y.push_back(y);
  out.z.push_back(z);
  out.weight.push_back(w);
}

void append_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2, const SimplexRule& rule,
                     QuadraturePoints& out) {
  const Vec3 e1 = p1 - p0, e2 = p2 - p0;
  const double area = 0.5 * e1.cross(e2).norm();
  if (!(area > 0)) return;
  for (int q = 0; q < rule.size(); ++q) {
    const Vec3 p = p0 + rule.a[q] * e1 + rule.b[q] * e2;
    push(out, p.x(), p.y(), p.z(), area * rule.weight[q]);
  }
}

// The points of one convex part (a one-part view).
void append_convex_points(const CellView<2>& cell, const SimplexRule& rule, QuadraturePoints& out) {
  const Vec2& p0 = cell.vertex[0];
  for (int k = 1; k + 1 < cell.vertex_count; ++k) {
    const Vec2 e1 = cell.vertex[k] - p0, e2 = cell.vertex[k + 1] - p0;
    const double area = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    if (!(area > 0)) continue;  // collinear vertices of a degenerate edge
    for (int q = 0; q < rule.size(); ++q) {
      const Vec2 p = p0 + rule.a[q] * e1 + rule.b[q] * e2;
      push(out, p.x(), p.y(), 0.0, area * rule.weight[q]);
    }
  }
}

void append_convex_points(const CellView<3>& cell, const SimplexRule& rule, QuadraturePoints& out) {
  const Vec3& apex = cell.vertex[0];
  for (int f = 0; f < cell.facet_count; ++f) {
    const Facet& facet = cell.facet[f];
    const int* loop = cell.loop + facet.first;
    bool has_apex = false;
    for (int k = 0; k < facet.size; ++k) has_apex |= loop[k] == 0;
    if (has_apex) continue;  // its tetrahedra would be flat
    const Vec3& p0 = cell.vertex[loop[0]];
    for (int k = 1; k + 1 < facet.size; ++k) {
      const Vec3 e1 = p0 - apex, e2 = cell.vertex[loop[k]] - apex, e3 = cell.vertex[loop[k + 1]] - apex;
      const double volume = e1.dot(e2.cross(e3)) / 6;  // positive: loops are outward
      if (!(volume > 0)) continue;
      for (int q = 0; q < rule.size(); ++q) {
        const Vec3 p = apex + rule.a[q] * e1 + rule.b[q] * e2 + rule.c[q] * e3;
        push(out, p.x(), p.y(), p.z(), volume * rule.weight[q]);
      }
    }
  }
}

void append_convex_facet_points(const CellView<2>& cell, int f, const SegmentRule& segment,
                                const SimplexRule&, QuadraturePoints& out) {
  const Facet& facet = cell.facet[f];
  const Vec2& a = cell.vertex[facet.first];
  const Vec2& b = cell.vertex[facet.first + 1 == cell.vertex_count ? 0 : facet.first + 1];
  if (!(facet.measure > 0)) return;
  for (int q = 0; q < segment.size(); ++q) {
    const Vec2 p = a + segment.t[q] * (b - a);
    push(out, p.x(), p.y(), 0.0, facet.measure * segment.weight[q]);
  }
}

void append_convex_facet_points(const CellView<3>& cell, int f, const SegmentRule&,
                                const SimplexRule& triangle, QuadraturePoints& out) {
  const Facet& facet = cell.facet[f];
  const int* loop = cell.loop + facet.first;
  const Vec3& p0 = cell.vertex[loop[0]];
  for (int k = 1; k + 1 < facet.size; ++k)
    append_triangle(p0, cell.vertex[loop[k]], cell.vertex[loop[k + 1]], triangle, out);
}

}  // namespace

template <int D>
void append_cell_points(const CellView<D>& cell, const SimplexRule& rule, QuadraturePoints& out) {
  if (cell.empty) return;
  for (int p = 0; p < cell.part_count; ++p) append_convex_points(cell.part(p), rule, out);
}

template <int D>
void append_facet_points(const CellView<D>& cell, int f, const SegmentRule& segment, const SimplexRule& triangle,
                         QuadraturePoints& out) {
  int p = 0;
  if (cell.part_count > 1)
    while (p + 1 < cell.part_count && f >= cell.parts[p + 1].first_facet) ++p;
  const int first = cell.part_count > 1 ? cell.parts[p].first_facet : 0;
  append_convex_facet_points(cell.part(p), f - first, segment, triangle, out);
}

template void append_cell_points<2>(const CellView<2>&, const SimplexRule&, QuadraturePoints&);
template void append_cell_points<3>(const CellView<3>&, const SimplexRule&, QuadraturePoints&);
template void append_facet_points<2>(const CellView<2>&, int, const SegmentRule&, const SimplexRule&,
                                     QuadraturePoints&);
template void append_facet_points<3>(const CellView<3>&, int, const SegmentRule&, const SimplexRule&,
                                     QuadraturePoints&);

}  // namespace opd
