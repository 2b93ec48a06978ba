// Geometry helpers of the mesh library (internal).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "opd/polytopal_mesh.h"

namespace opd {

// Pairs (a < b) of points closer than `tolerance` (max-norm), ascending: a
// hash grid of cell `tolerance`, so O(n).
template <int D>
std::vector<std::pair<int, int>> close_pairs(const std::vector<Vec<D>>& p, double tolerance) {
  std::vector<std::pair<int, int>> out;
  if (!(tolerance > 0) || p.empty()) return out;
  auto cell_of = [&](const Vec<D>& x, int a) { return std::int64_t(std::floor(x[a] / tolerance)); };
  auto hash = [](const std::int64_t* c) {
    std::uint64_t h = 1469598103934665603ull;
    for (int a = 0; a < D; ++a) h = (h ^ std::uint64_t(c[a])) * 1099511628211ull;
    return h;
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  grid.reserve(p.size());
  for (int k = 0; k < int(p.size()); ++k) {
    std::int64_t c[D];
    for (int a = 0; a < D; ++a) c[a] = cell_of(p[k], a);
    grid[hash(c)].push_back(k);
  }
  for (int k = 0; k < int(p.size()); ++k) {
    std::int64_t c[D];
    for (int a = 0; a < D; ++a) c[a] = cell_of(p[k], a);
    const int neighbours = D == 2 ? 9 : 27;
    for (int m = 0; m < neighbours; ++m) {
      std::int64_t d[D];
      int r = m;
      for (int a = 0; a < D; ++a) {
        d[a] = c[a] + (r % 3) - 1;
        r /= 3;
      }
      const auto it = grid.find(hash(d));
      if (it == grid.end()) continue;
      for (int j : it->second)
        if (j > k && (p[j] - p[k]).cwiseAbs().maxCoeff() < tolerance) out.push_back({k, j});
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Nodes lying on the interior of a segment: within 1e-9 of its length from it,
// strictly between its ends (parameter in (1e-9, 1 - 1e-9)); a hash grid of
// buckets `h` over the points.
template <int D>
class SegmentNodes {
 public:
  SegmentNodes(const std::vector<Vec<D>>& p, const std::vector<char>& use, double h) : p_(p), h_(h) {
    for (int k = 0; k < int(p.size()); ++k)
      if (use.empty() || use[k]) {
        std::int64_t c[D];
        for (int a = 0; a < D; ++a) c[a] = bucket(p[k], a);
        grid_[hash(c)].push_back(k);
      }
  }
  // Appends (parameter, node) pairs for the nodes inside segment (a, b), ascending.
  void find(int ia, int ib, std::vector<std::pair<double, int>>& out) const {
    out.clear();
    const Vec<D> &a = p_[ia], &b = p_[ib];
    const double length = (b - a).norm();
    if (!(length > 0)) return;
    const double tol = 1e-9 * length;
    std::int64_t lo[D], hi[D], c[D];
    for (int k = 0; k < D; ++k) {
      lo[k] = bucket(Vec<D>(a.cwiseMin(b).array() - tol), k);
      hi[k] = bucket(Vec<D>(a.cwiseMax(b).array() + tol), k);
      c[k] = lo[k];
    }
    while (true) {
      const auto it = grid_.find(hash(c));
      if (it != grid_.end())
        for (int w : it->second) {
          if (w == ia || w == ib) continue;
          const Vec<D>& x = p_[w];
          const double t = (x - a).dot(b - a) / (length * length);
          if (t <= 1e-9 || t >= 1 - 1e-9) continue;
          if ((a + t * (b - a) - x).norm() < tol) out.push_back({t, w});
        }
      int k = 0;
      while (k < D && c[k] == hi[k]) c[k] = lo[k], ++k;
      if (k == D) break;
      ++c[k];
    }
    std::sort(out.begin(), out.end());
  }

 private:
  std::int64_t bucket(const Vec<D>& x, int a) const { return std::int64_t(std::floor(x[a] / h_)); }
  static std::uint64_t hash(const std::int64_t* c) {
    std::uint64_t k = 1469598103934665603ull;
    for (int a = 0; a < D; ++a) k = (k ^ std::uint64_t(c[a])) * 1099511628211ull;
    return k;
  }
  const std::vector<Vec<D>>& p_;
  double h_;
  std::unordered_map<std::uint64_t, std::vector<int>> grid_;
};

// Length (2D) / area (3D, from the fan's vector area) of face f.
template <int D>
double face_measure_of(const PolytopalMesh<D>& m, int f) {
  const int* v = &m.face_node[m.face_start[f]];
  const int size = m.face_start[f + 1] - m.face_start[f];
  if constexpr (D == 2) {
    (void)size;
    return (m.node[v[1]] - m.node[v[0]]).norm();
  } else {
    Vec3 area = Vec3::Zero();
    for (int k = 1; k + 1 < size; ++k) area += (m.node[v[k]] - m.node[v[0]]).cross(m.node[v[k + 1]] - m.node[v[0]]);
    return 0.5 * area.norm();
  }
}

template <int D>
Vec<D> face_centroid_of(const PolytopalMesh<D>& m, int f) {
  const int* v = &m.face_node[m.face_start[f]];
  const int size = m.face_start[f + 1] - m.face_start[f];
  if constexpr (D == 2) {
    (void)size;
    return 0.5 * (m.node[v[0]] + m.node[v[1]]);
  } else {
    Vec3 sum = Vec3::Zero();
    double total = 0;
    for (int k = 1; k + 1 < size; ++k) {
      const double a = (m.node[v[k]] - m.node[v[0]]).cross(m.node[v[k + 1]] - m.node[v[0]]).norm();
      sum += a * (m.node[v[0]] + m.node[v[k]] + m.node[v[k + 1]]) / 3;
      total += a;
    }
    if (!(total > 0)) {
      Vec3 mean = Vec3::Zero();
      for (int k = 0; k < size; ++k) mean += m.node[v[k]];
      return mean / size;
    }
    return sum / total;
  }
}

// Distance from x to a domain boundary face (segment / triangle).
template <int D>
double distance_to_face(const BoundaryFace<D>& face, const Vec<D>& x) {
  if constexpr (D == 2) {
    const Vec2 &a = face.vertex[0], &b = face.vertex[1];
    const Vec2 e = b - a;
    const double t = std::clamp((x - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (a + t * e - x).norm();
  } else {
    // Closest point on a triangle (Ericson, Real-Time Collision Detection 5.1.5).
    const Vec3 &a = face.vertex[0], &b = face.vertex[1], &c = face.vertex[2];
    const Vec3 ab = b - a, ac = c - a, ap = x - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return (x - a).norm();
    const Vec3 bp = x - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return (x - b).norm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return (x - (a + d1 / (d1 - d3) * ab)).norm();
    const Vec3 cp = x - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return (x - c).norm();
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return (x - (a + d2 / (d2 - d6) * ac)).norm();
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return (x - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
    const double denom = 1 / (va + vb + vc);
    return (x - (a + ab * vb * denom + ac * vc * denom)).norm();
  }
}

// The nodes of cell c's face k as the cell sees it (outward / counter-clockwise).
template <int D>
void oriented_face(const PolytopalMesh<D>& m, int signed_face, std::vector<int>& out) {
  const int f = signed_face >= 0 ? signed_face : ~signed_face;
  out.assign(m.face_node.begin() + m.face_start[f], m.face_node.begin() + m.face_start[f + 1]);
  if (signed_face < 0) std::reverse(out.begin(), out.end());
}

// Area / volume and centroid of cell c from its oriented faces (2D: the
// shoelace formula over its edges; 3D: the divergence theorem over fans).
template <int D>
void cell_measure_of(const PolytopalMesh<D>& m, int c, double& measure, Vec<D>& centroid) {
  measure = 0;
  centroid = Vec<D>::Zero();
  const Vec<D> origin = m.node[m.cell_node[m.cell_node_start[c]]];
  std::vector<int> v;
  for (int k = m.cell_face_start[c]; k < m.cell_face_start[c + 1]; ++k) {
    oriented_face<D>(m, m.cell_face[k], v);
    if constexpr (D == 2) {
      const Vec2 a = m.node[v[0]] - origin, b = m.node[v[1]] - origin;
      const double twice = a.x() * b.y() - a.y() * b.x();
      measure += twice / 2;
      centroid += twice / 6 * (a + b);
    } else {
      const Vec3 p0 = m.node[v[0]] - origin;
      for (std::size_t j = 1; j + 1 < v.size(); ++j) {
        const Vec3 p1 = m.node[v[j]] - origin, p2 = m.node[v[j + 1]] - origin;
        const double six = p0.dot(p1.cross(p2));
        measure += six / 6;
        centroid += six / 24 * (p0 + p1 + p2);
      }
    }
  }
  centroid = measure != 0 ? Vec<D>(centroid / measure + origin) : origin;
}

}  // namespace opd
