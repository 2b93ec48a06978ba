// Brute-force power cells by Sutherland-Hodgman clipping; see brute_force_cells.h.
#include "oracle/brute_force_cells.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace opd::oracle {
namespace {

using Real = long double;
using P2 = Eigen::Matrix<Real, 2, 1>;
using P3 = Eigen::Matrix<Real, 3, 1>;

constexpr int kBoundaryTag = -1;

// ---------------------------------------------------------------------------
// Input checks shared by 2D and 3D.

void check_input(std::size_t n_sites, std::size_t n_weights, const double* lo, const double* hi, int dim) {
  if (n_sites != n_weights)
    throw std::invalid_argument("brute_force_cells: " + std::to_string(n_sites) + " sites but " +
                                std::to_string(n_weights) + " weights");
  for (int k = 0; k < dim; ++k) {
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k]) || !(lo[k] < hi[k]))
      throw std::invalid_argument("brute_force_cells: bounding box is empty or not finite along axis " +
                                  std::to_string(k) + ": [" + std::to_string(lo[k]) + ", " +
                                  std::to_string(hi[k]) + "]");
  }
}

template <class Vec>
void check_finite(const std::vector<Vec>& v, const char* what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!v[i].allFinite())
      throw std::invalid_argument(std::string("brute_force_cells: ") + what + " " + std::to_string(i) +
                                  " is not finite");
}

void check_finite_weights(const std::vector<double>& w) {
  for (std::size_t i = 0; i < w.size(); ++i)
    if (!std::isfinite(w[i]))
      throw std::invalid_argument("brute_force_cells: weight " + std::to_string(i) + " is not finite (" +
                                  std::to_string(w[i]) + ")");
}

// dominated[j]: j has an exact duplicate m with w_m > w_j, or w_m == w_j and m < j.
// Its cell is empty and it clips nobody (its constraint is implied by m's).
template <class Vec>
std::vector<bool> dominated_sites(const std::vector<Vec>& sites, const std::vector<double>& weights) {
  const std::size_t n = sites.size();
  std::vector<bool> dominated(n, false);
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t m = 0; m < n; ++m)
      if (m != j && sites[m] == sites[j] &&
          (weights[m] > weights[j] || (weights[m] == weights[j] && m < j)))
        dominated[j] = true;
  return dominated;
}

// The sites that may clip cell i, nearest first (ties by index): neither i, nor a
// duplicate of i, nor a dominated site. The order does not change the cell in exact
// arithmetic; nearest first makes the cell shrink fast, so that far planes which only
// touch it (co-circular / co-spherical lattices) meet final, exactly computed vertices
// instead of leaving slivers cut from rounded intermediate ones.
template <class Vec>
std::vector<std::size_t> clipping_order(const std::vector<Vec>& sites, const std::vector<bool>& dominated,
                                        std::size_t i) {
  std::vector<std::pair<Real, std::size_t>> by_distance;
  for (std::size_t j = 0; j < sites.size(); ++j) {
    if (j == i || dominated[j] || sites[j] == sites[i]) continue;
    by_distance.emplace_back((sites[j].template cast<Real>() - sites[i].template cast<Real>()).squaredNorm(), j);
  }
  std::sort(by_distance.begin(), by_distance.end());
  std::vector<std::size_t> order;
  for (const auto& dj : by_distance) order.push_back(dj.second);
  return order;
}

// Point where the segment from `in` (signed distance d_in <= 0) to `out` (d_out > 0)
// crosses the plane. Always parametrized from the inside end, so the two faces or
// edges sharing a segment compute bit-identical points.
template <class P>
P crossing(const P& in, Real d_in, const P& out, Real d_out) {
  const Real t = d_in / (d_in - d_out);  // in [0, 1): d_in <= 0 < d_out
  return in + t * (out - in);
}

// ---------------------------------------------------------------------------
// 2D: a convex polygon as a counter-clockwise vertex loop; edge k runs from v[k]
// to v[(k+1) % m] and carries tag[k] (neighbour id, or -1 for the domain boundary).

struct Polygon {
  std::vector<P2> v;
  std::vector<int> tag;
};

// Keep the part of `poly` where n.y <= c; the new edge gets `new_tag`.
// A vertex exactly on the line is inside.
void clip(Polygon& poly, const P2& n, Real c, int new_tag) {
  const std::size_t m = poly.v.size();
  if (m == 0) return;
  std::vector<Real> d(m);
  bool any_in = false, any_out = false;
  for (std::size_t k = 0; k < m; ++k) {
    d[k] = n.dot(poly.v[k]) - c;
    any_in = any_in || d[k] < 0;
    any_out = any_out || d[k] > 0;
  }
  if (!any_out) return;  // nothing strictly outside: unchanged
  if (!any_in) {         // nothing strictly inside: at most a segment or a point is left
    poly.v.clear();
    poly.tag.clear();
    return;
  }
  Polygon out;
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t k1 = (k + 1) % m;
    const P2& p = poly.v[k];
    const P2& q = poly.v[k1];
    const Real dp = d[k], dq = d[k1];
    if (dp <= 0 && dq <= 0) {  // edge kept whole
      out.v.push_back(p);
      out.tag.push_back(poly.tag[k]);
    } else if (dp <= 0) {  // leaving: p, then the exit point, from which the new edge starts
      if (dp == 0) {       // p itself is the exit point
        out.v.push_back(p);
        out.tag.push_back(new_tag);
      } else {
        out.v.push_back(p);
        out.tag.push_back(poly.tag[k]);
        out.v.push_back(crossing(p, dp, q, dq));
        out.tag.push_back(new_tag);
      }
    } else if (dq < 0) {  // entering: the entry point starts the rest of edge k
      out.v.push_back(crossing(q, dq, p, dp));
      out.tag.push_back(poly.tag[k]);
    }
    // dp > 0 and dq >= 0: nothing (if dq == 0, q is emitted as the start of the next edge).
  }
  if (out.v.size() < 3) {
    out.v.clear();
    out.tag.clear();
  }
  poly = std::move(out);
}

Polygon box_polygon(const P2& lo, const P2& hi) {
  Polygon poly;
  poly.v = {P2(lo.x(), lo.y()), P2(hi.x(), lo.y()), P2(hi.x(), hi.y()), P2(lo.x(), hi.y())};
  poly.tag.assign(4, kBoundaryTag);
  return poly;
}

OracleCell measure_polygon(const Polygon& poly, const P2& origin) {
  OracleCell cell;
  const std::size_t m = poly.v.size();
  if (m < 3) return cell;
  // Shoelace: A = 1/2 sum cross(v_k, v_k+1), C = 1/(6A) sum (v_k + v_k+1) cross(v_k, v_k+1).
  Real twice_area = 0;
  P2 moment = P2::Zero();
  std::map<int, Real> facets;
  for (std::size_t k = 0; k < m; ++k) {
    const P2& a = poly.v[k];
    const P2& b = poly.v[(k + 1) % m];
    const Real cr = a.x() * b.y() - b.x() * a.y();
    twice_area += cr;
    moment += cr * (a + b);
    const Real length = (b - a).norm();
    if (length > 0) facets[poly.tag[k]] += length;
  }
  if (!(twice_area > 0)) return cell;  // degenerate to a segment: no interior
  const P2 c = moment / (3 * twice_area) + origin;
  cell.empty = false;
  cell.measure = static_cast<double>(twice_area / 2);
  cell.centroid = Eigen::Vector3d(static_cast<double>(c.x()), static_cast<double>(c.y()), 0.0);
  for (const auto& [tag, length] : facets) cell.facets[tag] = static_cast<double>(length);
  return cell;
}

// ---------------------------------------------------------------------------
// 3D: a convex polyhedron as a list of faces, each a convex vertex loop (either
// orientation) with a tag. Neighbouring faces hold bit-identical copies of their
// shared vertices.

struct Face {
  std::vector<P3> v;
  int tag;
};

struct Polyhedron {
  std::vector<Face> faces;
};

// Keep the part of `poly` where n.y <= c, closing it with a cap face tagged `new_tag`.
// A vertex exactly on the plane is inside. Cap points closer than sqrt(merge_dist2)
// are merged.
void clip(Polyhedron& poly, const P3& n, Real c, int new_tag, Real merge_dist2) {
  if (poly.faces.empty()) return;
  bool any_in = false, any_out = false;
  for (const Face& f : poly.faces)
    for (const P3& p : f.v) {
      const Real d = n.dot(p) - c;
      any_in = any_in || d < 0;
      any_out = any_out || d > 0;
    }
  if (!any_out) return;  // nothing strictly outside: unchanged
  if (!any_in) {         // nothing strictly inside: at most a flat polygon is left
    poly.faces.clear();
    return;
  }
  Polyhedron out;
  std::vector<P3> cap;  // points of the result lying on the plane
  for (const Face& f : poly.faces) {
    const std::size_t m = f.v.size();
    std::vector<Real> d(m);
    for (std::size_t k = 0; k < m; ++k) d[k] = n.dot(f.v[k]) - c;
    Face g{{}, f.tag};
    bool face_in = false;
    for (std::size_t k = 0; k < m; ++k) {
      face_in = face_in || d[k] < 0;
      const std::size_t k1 = (k + 1) % m;
      const P3& p = f.v[k];
      const P3& q = f.v[k1];
      const Real dp = d[k], dq = d[k1];
      if (dp <= 0) {
        g.v.push_back(p);
        if (dp == 0) cap.push_back(p);
        if (dp < 0 && dq > 0) {
          g.v.push_back(crossing(p, dp, q, dq));
          cap.push_back(g.v.back());
        }
      } else if (dq < 0) {
        g.v.push_back(crossing(q, dq, p, dp));
        cap.push_back(g.v.back());
      }
    }
    // A face with no vertex strictly inside at most touches the plane, or lies in
    // it (then the cap replaces it): drop it.
    if (face_in && g.v.size() >= 3) out.faces.push_back(std::move(g));
  }

  // Cap: the distinct points on the plane, ordered by angle around their mean.
  std::vector<P3> pts;
  for (const P3& p : cap) {
    bool seen = false;
    for (const P3& q : pts) seen = seen || (p - q).squaredNorm() <= merge_dist2;
    if (!seen) pts.push_back(p);
  }
  if (pts.size() >= 3) {
    P3 mean = P3::Zero();
    for (const P3& p : pts) mean += p;
    mean /= static_cast<Real>(pts.size());
    const P3 nn = n.normalized();
    // u: unit vector orthogonal to nn, from the coordinate axis least aligned with nn.
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(nn[k]) < std::abs(nn[axis])) axis = k;
    const P3 u = nn.cross(P3::Unit(axis)).normalized();
    const P3 w = nn.cross(u);
    std::vector<std::pair<Real, P3>> by_angle;
    for (const P3& p : pts) by_angle.emplace_back(std::atan2((p - mean).dot(w), (p - mean).dot(u)), p);
    std::sort(by_angle.begin(), by_angle.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    Face capf{{}, new_tag};
    for (const auto& ap : by_angle) capf.v.push_back(ap.second);
    out.faces.push_back(std::move(capf));
  }
  if (out.faces.size() < 4) out.faces.clear();  // no polyhedron has fewer faces
  poly = std::move(out);
}

Polyhedron box_polyhedron(const P3& lo, const P3& hi) {
  // Corner k has coordinate axis a at hi if bit a of k is set.
  auto corner = [&](int k) {
    return P3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  };
  const int loops[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5},   // x = lo, x = hi
                           {0, 1, 5, 4}, {2, 3, 7, 6},   // y = lo, y = hi
                           {0, 1, 3, 2}, {4, 5, 7, 6}};  // z = lo, z = hi
  Polyhedron poly;
  for (const auto& loop : loops) {
    Face f{{}, kBoundaryTag};
    for (int k : loop) f.v.push_back(corner(k));
    poly.faces.push_back(std::move(f));
  }
  return poly;
}

Real face_area(const Face& f) {
  // Fan from the first vertex; the face is convex.
  Real area = 0;
  for (std::size_t k = 1; k + 1 < f.v.size(); ++k)
    area += (f.v[k] - f.v[0]).cross(f.v[k + 1] - f.v[0]).norm() / 2;
  return area;
}

OracleCell measure_polyhedron(const Polyhedron& poly, const P3& origin) {
  OracleCell cell;
  if (poly.faces.empty()) return cell;
  // Tetrahedra from p0 (a convex combination of vertices, so inside the convex
  // polyhedron) to the fan triangles of every face. Each has non-negative volume
  // |det| / 6 whatever the face orientation, and together they tile the polyhedron.
  P3 p0 = P3::Zero();
  std::size_t count = 0;
  for (const Face& f : poly.faces)
    for (const P3& p : f.v) {
      p0 += p;
      ++count;
    }
  p0 /= static_cast<Real>(count);
  Real six_volume = 0;
  P3 moment = P3::Zero();
  std::map<int, Real> facets;
  for (const Face& f : poly.faces) {
    const P3& a = f.v[0];
    for (std::size_t k = 1; k + 1 < f.v.size(); ++k) {
      const P3& b = f.v[k];
      const P3& c = f.v[k + 1];
      const Real v6 = std::abs((a - p0).dot((b - p0).cross(c - p0)));
      six_volume += v6;
      moment += v6 * (p0 + a + b + c) / 4;
    }
    const Real area = face_area(f);
    if (area > 0) facets[f.tag] += area;
  }
  if (!(six_volume > 0)) return cell;  // flat: no interior
  const P3 centroid = moment / six_volume + origin;
  cell.empty = false;
  cell.measure = static_cast<double>(six_volume / 6);
  cell.centroid = centroid.cast<double>();
  for (const auto& [tag, area] : facets) cell.facets[tag] = static_cast<double>(area);
  return cell;
}

}  // namespace

// ---------------------------------------------------------------------------

std::vector<OracleCell> brute_force_cells_2d(const std::vector<Eigen::Vector2d>& sites,
                                             const std::vector<double>& weights,
                                             const std::vector<Eigen::Vector3d>& domain_halfplanes,
                                             Eigen::Vector2d bbox_lo, Eigen::Vector2d bbox_hi) {
  check_input(sites.size(), weights.size(), bbox_lo.data(), bbox_hi.data(), 2);
  check_finite(sites, "site");
  check_finite_weights(weights);
  check_finite(domain_halfplanes, "domain half-plane");

  // The domain polygon, once, in absolute coordinates.
  Polygon domain = box_polygon(bbox_lo.cast<Real>(), bbox_hi.cast<Real>());
  for (const Eigen::Vector3d& h : domain_halfplanes)
    clip(domain, P2(static_cast<Real>(h[0]), static_cast<Real>(h[1])), static_cast<Real>(h[2]), kBoundaryTag);

  const std::size_t n = sites.size();
  const std::vector<bool> dominated = dominated_sites(sites, weights);
  std::vector<OracleCell> cells(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (dominated[i] || domain.v.empty()) continue;
    const P2 xi = sites[i].cast<Real>();
    Polygon poly = domain;  // relative to x_i from here on
    for (P2& p : poly.v) p -= xi;
    for (std::size_t j : clipping_order(sites, dominated, i)) {
      if (poly.v.empty()) break;
      const P2 e = sites[j].cast<Real>() - xi;
      const Real c = (e.squaredNorm() + (static_cast<Real>(weights[i]) - static_cast<Real>(weights[j]))) / 2;
      clip(poly, e, c, static_cast<int>(j));
    }
    cells[i] = measure_polygon(poly, xi);
  }
  return cells;
}

std::vector<OracleCell> brute_force_cells_3d(const std::vector<Eigen::Vector3d>& sites,
                                             const std::vector<double>& weights,
                                             const std::vector<Eigen::Vector4d>& domain_halfspaces,
                                             Eigen::Vector3d bbox_lo, Eigen::Vector3d bbox_hi) {
  check_input(sites.size(), weights.size(), bbox_lo.data(), bbox_hi.data(), 3);
  check_finite(sites, "site");
  check_finite_weights(weights);
  check_finite(domain_halfspaces, "domain half-space");

  const Real scale = (bbox_hi - bbox_lo).cast<Real>().norm();
  const Real merge_dist = 1e-14L * scale;
  const Real merge_dist2 = merge_dist * merge_dist;

  Polyhedron domain = box_polyhedron(bbox_lo.cast<Real>(), bbox_hi.cast<Real>());
  for (const Eigen::Vector4d& h : domain_halfspaces)
    clip(domain, P3(static_cast<Real>(h[0]), static_cast<Real>(h[1]), static_cast<Real>(h[2])),
         static_cast<Real>(h[3]), kBoundaryTag, merge_dist2);

  const std::size_t n = sites.size();
  const std::vector<bool> dominated = dominated_sites(sites, weights);
  std::vector<OracleCell> cells(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (dominated[i] || domain.faces.empty()) continue;
    const P3 xi = sites[i].cast<Real>();
    Polyhedron poly = domain;  // relative to x_i from here on
    for (Face& f : poly.faces)
      for (P3& p : f.v) p -= xi;
    for (std::size_t j : clipping_order(sites, dominated, i)) {
      if (poly.faces.empty()) break;
      const P3 e = sites[j].cast<Real>() - xi;
      const Real c = (e.squaredNorm() + (static_cast<Real>(weights[i]) - static_cast<Real>(weights[j]))) / 2;
      clip(poly, e, c, static_cast<int>(j), merge_dist2);
    }
    cells[i] = measure_polyhedron(poly, xi);
  }
  return cells;
}

namespace {

void accumulate(std::vector<OracleCell>& total, const std::vector<OracleCell>& part) {
  for (std::size_t i = 0; i < part.size(); ++i) {
    const OracleCell& p = part[i];
    if (p.empty) continue;
    OracleCell& t = total[i];
    const double measure = t.measure + p.measure;
    if (measure > 0) t.centroid = (t.measure * t.centroid + p.measure * p.centroid) / measure;
    t.measure = measure;
    t.empty = false;
    for (const auto& [j, m] : p.facets) t.facets[j] += m;
  }
}

}  // namespace

std::vector<OracleCell> brute_force_restricted_cells_2d(const std::vector<Eigen::Vector2d>& sites,
                                                        const std::vector<double>& weights,
                                                        const std::vector<OraclePiece2>& pieces) {
  std::vector<OracleCell> cells(sites.size());
  for (const OraclePiece2& piece : pieces)
    accumulate(cells, brute_force_cells_2d(sites, weights, piece.halfplanes, piece.lo, piece.hi));
  return cells;
}

std::vector<OracleCell> brute_force_restricted_cells_3d(const std::vector<Eigen::Vector3d>& sites,
                                                        const std::vector<double>& weights,
                                                        const std::vector<OraclePiece3>& pieces) {
  std::vector<OracleCell> cells(sites.size());
  for (const OraclePiece3& piece : pieces)
    accumulate(cells, brute_force_cells_3d(sites, weights, piece.halfspaces, piece.lo, piece.hi));
  return cells;
}

std::vector<Eigen::Vector3d> box_halfplanes_2d(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return {Eigen::Vector3d(-1, 0, -lo.x()), Eigen::Vector3d(1, 0, hi.x()),
          Eigen::Vector3d(0, -1, -lo.y()), Eigen::Vector3d(0, 1, hi.y())};
}

std::vector<Eigen::Vector4d> box_halfspaces_3d(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return {Eigen::Vector4d(-1, 0, 0, -lo.x()), Eigen::Vector4d(1, 0, 0, hi.x()),
          Eigen::Vector4d(0, -1, 0, -lo.y()), Eigen::Vector4d(0, 1, 0, hi.y()),
          Eigen::Vector4d(0, 0, -1, -lo.z()), Eigen::Vector4d(0, 0, 1, hi.z())};
}

}  // namespace opd::oracle
