#include "opd/triangulation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace opd {
namespace {

double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

double signed_area2(const std::vector<Vec2>& p, const std::vector<int>& loop) {
  double s = 0;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec2 &a = p[loop[k]], &b = p[loop[(k + 1) % loop.size()]];
    s += a.x() * b.y() - a.y() * b.x();
  }
  return s;
}

// Closed triangle test (on an edge counts as inside), for a counter-clockwise triangle.
bool in_triangle(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& p) {
  return orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0;
}

// Whether direction d from vertex v lies inside the (interior) angle of the
// counter-clockwise loop at v, between the edges to `prev` and to `next`.
bool in_wedge(const Vec2& prev, const Vec2& v, const Vec2& next, const Vec2& target) {
  const bool convex = orient(prev, v, next) >= 0;
  const double a = orient(v, next, target), b = orient(prev, v, target);
  return convex ? (a >= 0 && b >= 0) : (a >= 0 || b >= 0);
}

// Splices hole `hole` (clockwise) into `loop` (counter-clockwise) by a bridge
// from the hole's rightmost vertex to a visible vertex of the loop.
void bridge_hole(const std::vector<Vec2>& p, std::vector<int>& loop, const std::vector<int>& hole) {
  int mi = 0;
  for (int k = 1; k < int(hole.size()); ++k)
    if (p[hole[k]].x() > p[hole[mi]].x() || (p[hole[k]].x() == p[hole[mi]].x() && p[hole[k]].y() < p[hole[mi]].y()))
      mi = k;
  const Vec2 m = p[hole[mi]];
  const int n = int(loop.size());
  // Nearest crossing of the ray m + t (1, 0), t >= 0, with an edge of the loop.
  double best_x = INFINITY;
  int best = -1;  // position in loop of the chosen visible vertex
  for (int k = 0; k < n; ++k) {
    const Vec2 &a = p[loop[k]], &b = p[loop[(k + 1) % n]];
    if ((a.y() > m.y()) == (b.y() > m.y()) && a.y() != m.y() && b.y() != m.y()) continue;
    double x;
    int candidate;
    if (a.y() == b.y()) {  // horizontal edge on the ray's line: its nearer end
      if (a.y() != m.y()) continue;
      const bool a_first = a.x() <= b.x();
      x = a_first ? a.x() : b.x();
      candidate = a_first ? k : (k + 1) % n;
      if (x < m.x()) {
        x = a_first ? b.x() : a.x();
        candidate = a_first ? (k + 1) % n : k;
      }
    } else {
      x = a.x() + (m.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      candidate = a.x() > b.x() ? k : (k + 1) % n;
      if (x == a.x() && m.y() == a.y()) candidate = k;
      else if (x == b.x() && m.y() == b.y()) candidate = (k + 1) % n;
    }
    if (x < m.x() || x > best_x) continue;
    if (x == best_x && best >= 0 && p[loop[best]].x() <= p[loop[candidate]].x()) continue;
    best_x = x;
    best = candidate;
  }
  if (best < 0) best = 0;  // cannot happen for a hole inside the loop
  // Reflex vertices inside the triangle (m, i, p) hide p: take the one seen at
  // the smallest angle from the ray (then the nearest).
  const Vec2 hit(best_x, m.y()), pv = p[loop[best]];
  if (pv != hit) {
    const Vec2 a = m, b = pv.y() < m.y() ? pv : hit, c = pv.y() < m.y() ? hit : pv;  // counter-clockwise
    double best_angle = INFINITY, best_distance = INFINITY;
    for (int k = 0; k < n; ++k) {
      const Vec2& q = p[loop[k]];
      if (k == best || q == m) continue;
      if (orient(p[loop[(k + n - 1) % n]], q, p[loop[(k + 1) % n]]) > 0) continue;  // convex
      if (!in_triangle(a, b, c, q) && !in_triangle(a, c, b, q)) continue;
      const Vec2 d = q - m;
      const double angle = std::abs(std::atan2(d.y(), d.x())), distance = d.squaredNorm();
      if (angle < best_angle || (angle == best_angle && distance < best_distance)) {
        best_angle = angle;
        best_distance = distance;
        best = k;
      }
    }
  }
  // A vertex repeated by an earlier bridge: use the occurrence whose corner
  // opens towards m.
  for (int k = 0; k < n; ++k)
    if (loop[k] == loop[best] &&
        in_wedge(p[loop[(k + n - 1) % n]], p[loop[k]], p[loop[(k + 1) % n]], m)) {
      best = k;
      break;
    }
  std::vector<int> spliced;
  spliced.reserve(n + hole.size() + 2);
  spliced.insert(spliced.end(), loop.begin(), loop.begin() + best + 1);
  for (std::size_t k = 0; k <= hole.size(); ++k) spliced.push_back(hole[(mi + k) % hole.size()]);
  spliced.push_back(loop[best]);
  spliced.insert(spliced.end(), loop.begin() + best + 1, loop.end());
  loop.swap(spliced);
}

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<std::vector<Vec2>>& loops) {
  std::vector<Vec2> p;
  std::vector<std::vector<int>> index(loops.size());
  for (std::size_t l = 0; l < loops.size(); ++l)
    for (const Vec2& v : loops[l]) {
      index[l].push_back(int(p.size()));
      p.push_back(v);
    }
  std::vector<std::array<int, 3>> triangles;
  if (loops.empty() || loops[0].size() < 3) return triangles;
  if (signed_area2(p, index[0]) < 0) std::reverse(index[0].begin(), index[0].end());
  std::vector<int> loop = index[0];
  // Holes clockwise, bridged rightmost first (so later bridges never cross earlier ones).
  std::vector<int> holes;
  for (std::size_t l = 1; l < loops.size(); ++l) {
    if (index[l].size() < 3) continue;
    if (signed_area2(p, index[l]) > 0) std::reverse(index[l].begin(), index[l].end());
    holes.push_back(int(l));
  }
  auto max_x = [&](int l) {
    double x = -INFINITY;
    for (int v : index[l]) x = std::max(x, p[v].x());
    return x;
  };
  std::stable_sort(holes.begin(), holes.end(), [&](int a, int b) { return max_x(a) > max_x(b); });
  for (int l : holes) bridge_hole(p, loop, index[l]);

  // Ear clipping over a circular doubly linked list of loop positions.
  const int n = int(loop.size());
  std::vector<int> prev(n), next(n);
  for (int k = 0; k < n; ++k) {
    prev[k] = (k + n - 1) % n;
    next[k] = (k + 1) % n;
  }
  auto point = [&](int k) -> const Vec2& { return p[loop[k]]; };
  auto reflex = [&](int k) { return orient(point(prev[k]), point(k), point(next[k])) <= 0; };
  auto is_ear = [&](int k) {
    const Vec2 &a = point(prev[k]), &b = point(k), &c = point(next[k]);
    if (!(orient(a, b, c) > 0)) return false;
    for (int q = next[next[k]]; q != prev[k]; q = next[q]) {
      const Vec2& v = point(q);
      if (v == a || v == b || v == c || !reflex(q)) continue;
      if (in_triangle(a, b, c, v)) return false;
    }
    return true;
  };
  int remaining = n, at = 0;
  triangles.reserve(n - 2);
  auto cut = [&](int k) {
    triangles.push_back({loop[prev[k]], loop[k], loop[next[k]]});
    next[prev[k]] = next[k];
    prev[next[k]] = prev[k];
    --remaining;
    return prev[k];  // re-examine the corner before the cut first
  };
  while (remaining > 3) {
    int k = at, steps = 0;
    while (steps < remaining && !is_ear(k)) {
      k = next[k];
      ++steps;
    }
    if (steps < remaining) {
      at = cut(k);
      continue;
    }
    // No true ear: a straight (collinear, pass-through) vertex costs nothing.
    int chosen = -1;
    k = at;
    for (int s = 0; s < remaining; ++s, k = next[k])
      if (orient(point(prev[k]), point(k), point(next[k])) == 0) {
        chosen = k;
        break;
      }
    if (chosen < 0) {  // rounding: the most convex corner
      double best = -INFINITY;
      k = at;
      for (int s = 0; s < remaining; ++s, k = next[k]) {
        const double o = orient(point(prev[k]), point(k), point(next[k]));
        if (o > best) best = o, chosen = k;
      }
    }
    at = cut(chosen);
  }
  triangles.push_back({loop[prev[at]], loop[at], loop[next[at]]});
  return triangles;
}

namespace {
// Whether the edges of `loop` into and out of its vertex loop[k] have every
// vertex of the loop on their inner side, within 1e-12 of the longer of the
// two (unit normals). A sign test alone passes a reflex vertex a hair off the
// segment joining its neighbours (the orientation rounds to 0), and the short
// edge there may have the rest of the polygon far outside its line: (0, 0),
// (40000, 2), (1.3e-14, 1), (0, 1) merged into one piece was refused by
// convex_polygons_domain; with (4e14, 0) in the piece, its 1e-12 of the extent
// (400) let a vertex 209 outside pass, and the piece's half-planes cut that
// away. The two edges' own lengths set the tolerance, not the polygon's.
bool convex_at(const std::vector<Vec2>& points, const std::vector<int>& loop, int k) {
  const int m = int(loop.size());
  const Vec2 &prev = points[loop[(k + m - 1) % m]], &at = points[loop[k]], &next = points[loop[(k + 1) % m]];
  const double tolerance = 1e-12 * std::max((at - prev).norm(), (next - at).norm());
  for (const auto& [a, b] : {std::pair<const Vec2*, const Vec2*>{&prev, &at}, {&at, &next}}) {
    const Vec2 edge = *b - *a;
    if (!(edge.norm() > 0)) continue;  // a repeated vertex: no line
    const Vec2 normal = Vec2(edge.y(), -edge.x()) / edge.norm();
    for (const int v : loop)
      if (normal.dot(points[v] - *a) > tolerance) return false;
  }
  return true;
}
}  // namespace

std::vector<std::vector<int>> merge_convex(const std::vector<Vec2>& points,
                                           const std::vector<std::array<int, 3>>& triangles) {
  std::vector<std::vector<int>> polygon;
  std::map<std::pair<int, int>, int> owner;  // directed edge -> polygon
  for (const auto& t : triangles) {
    if (!(orient(points[t[0]], points[t[1]], points[t[2]]) > 0)) continue;
    const int id = int(polygon.size());
    polygon.push_back({t[0], t[1], t[2]});
    for (int k = 0; k < 3; ++k) owner[{t[k], t[(k + 1) % 3]}] = id;
  }
  // Diagonals in a fixed order (the triangles' order), each tried once.
  std::vector<std::pair<int, int>> diagonals;
  for (const auto& [edge, id] : owner)
    if (edge.first < edge.second && owner.count({edge.second, edge.first})) diagonals.push_back(edge);
  std::vector<char> alive(polygon.size(), 1);
  for (const auto& [u, v] : diagonals) {
    const int a = owner.at({u, v}), b = owner.at({v, u});
    if (a == b) continue;
    const std::vector<int>&A = polygon[a], &B = polygon[b];
    // A as [v, ..., u] and B as [u, ..., v]; merged = A + B's inner vertices.
    const int ia = int(std::find(A.begin(), A.end(), u) - A.begin());
    const int ib = int(std::find(B.begin(), B.end(), v) - B.begin());
    std::vector<int> merged;
    for (std::size_t k = 1; k <= A.size(); ++k) merged.push_back(A[(ia + k) % A.size()]);  // v ... u
    for (std::size_t k = 2; k < B.size(); ++k) merged.push_back(B[(ib + k) % B.size()]);
    const int m = int(merged.size());
    bool convex = true;
    for (int k = 0; k < m && convex; ++k)
      if (merged[k] == u || merged[k] == v)
        convex = orient(points[merged[(k + m - 1) % m]], points[merged[k]], points[merged[(k + 1) % m]]) >= 0 &&
                 convex_at(points, merged, k);
    if (!convex) continue;
    owner.erase({u, v});
    owner.erase({v, u});
    for (int k = 0; k < m; ++k) owner[{merged[k], merged[(k + 1) % m]}] = a;
    polygon[a] = std::move(merged);
    polygon[b].clear();
    alive[b] = 0;
  }
  std::vector<std::vector<int>> out;
  for (std::size_t k = 0; k < polygon.size(); ++k)
    if (alive[k]) out.push_back(std::move(polygon[k]));
  return out;
}

}  // namespace opd
