#include "opd/polygon_reader.h"

#include <optional>

#include "opd/parse_number.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "opd/triangulation.h"

namespace opd {
namespace {

double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

bool on_segment(const Vec2& a, const Vec2& b, const Vec2& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) &&
         std::min(a.y(), b.y()) <= p.y() && p.y() <= std::max(a.y(), b.y());
}

// Closed segments ab and cd share a point.
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) ||
         (o3 == 0 && on_segment(c, d, a)) || (o4 == 0 && on_segment(c, d, b));
}

// Point strictly inside a loop (crossing number; points on it are not inside).
bool inside_loop(const std::vector<Vec2>& loop, const Vec2& p) {
  bool inside = false;
  const int n = int(loop.size());
  for (int k = 0, j = n - 1; k < n; j = k++) {
    const Vec2 &a = loop[k], &b = loop[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

std::string where(const std::string& name, int line) { return name + ":" + std::to_string(line) + ": "; }

}  // namespace

PolygonWithHoles read_polygon_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the polygon file");
  PolygonWithHoles polygon;
  std::string text;
  int line = 0;
  bool open_loop = false;  // the current loop has started
  auto start_loop = [&] {
    polygon.loops.emplace_back();
    polygon.lines.emplace_back();
    open_loop = true;
  };
  while (std::getline(in, text)) {
    ++line;
    const auto hash = text.find('#');
    if (hash != std::string::npos) text.resize(hash);
    for (char& c : text)
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    std::istringstream tokens(text);
    std::string first;
    if (!(tokens >> first)) {  // blank: ends the current loop
      open_loop = false;
      continue;
    }
    if (first == "outer" || first == "hole") {
      if (first == "outer" && !polygon.loops.empty())
        throw std::invalid_argument(where(path, line) + "\"outer\" must come first (one outer loop per file)");
      if (first == "hole" && polygon.loops.empty())
        throw std::invalid_argument(where(path, line) + "a hole before the outer loop");
      std::string extra;
      if (tokens >> extra) throw std::invalid_argument(where(path, line) + "unexpected \"" + extra + "\" after \"" + first + "\"");
      start_loop();
      continue;
    }
    std::string second, extra;
    if (!(tokens >> second) || (tokens >> extra))
      throw std::invalid_argument(where(path, line) + "expected a vertex \"x y\" or a keyword (outer, hole), got \"" +
                                  text + "\"");
    double xy[2];
    const std::string* token[2] = {&first, &second};
    for (int a = 0; a < 2; ++a) {
      const std::optional<double> value = parse_finite_double(*token[a]);
      if (!value)
        throw std::invalid_argument(where(path, line) + "\"" + *token[a] + "\" is not a finite number");
      xy[a] = *value;
    }
    if (!open_loop) start_loop();
    polygon.loops.back().emplace_back(xy[0], xy[1]);
    polygon.lines.back().push_back(line);
  }
  if (polygon.loops.empty()) throw std::invalid_argument(where(path, line) + "no vertex in the polygon file");
  for (std::size_t l = 0; l < polygon.loops.size(); ++l) {  // closed loops: drop the repeated first vertex
    auto& loop = polygon.loops[l];
    if (loop.size() > 3 && loop.front() == loop.back()) {
      loop.pop_back();
      polygon.lines[l].pop_back();
    }
  }
  check_polygon(polygon, path);
  return polygon;
}

void check_polygon(const PolygonWithHoles& polygon, const std::string& name) {
  const auto& loops = polygon.loops;
  auto line_of = [&](std::size_t l, std::size_t k) {
    return l < polygon.lines.size() && k < polygon.lines[l].size() ? polygon.lines[l][k] : 0;
  };
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const auto& loop = loops[l];
    const std::string what = l == 0 ? "the outer loop" : "hole " + std::to_string(l);
    if (loop.size() < 3)
      throw std::invalid_argument(where(name, line_of(l, 0)) + what + " has " + std::to_string(loop.size()) +
                                  " vertices (needs at least 3)");
    double twice = 0, extent = 0;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const Vec2 &a = loop[k], &b = loop[(k + 1) % loop.size()];
      if (a == b)
        throw std::invalid_argument(where(name, line_of(l, (k + 1) % loop.size())) + "vertex repeats the previous one (" +
                                    what + ")");
      twice += orient(loop[0], a, b);
      extent = std::max(extent, (b - a).norm());
    }
    // Cells are cut out with rounding relative to the coordinates, so their
    // measures err by about eps * extent^2 / area of the loop: a loop thinner
    // than 1e-6 of its extent cannot be partitioned to 1e-9 (fuzz_polygon_reader:
    // a triangle 3e-13 wide and 10 long got cells summing to twice its area; a
    // quadrilateral 1 wide and 1.1e8 long, to 3e-9 less than its area; a notched
    // triangle 2 wide and 1.1e7 long, 1.7e-7 of its extent, to 3e-9 less).
    if (!(std::abs(twice) > 1e-6 * extent * extent))
      throw std::invalid_argument(where(name, line_of(l, 0)) + what + " has (almost) zero area: " +
                                  std::to_string(std::abs(twice) / 2) + " for edges up to " + std::to_string(extent) +
                                  " long");
  }
  // Every pair of edges that may meet (sweep over x): none may, except
  // consecutive edges of one loop at their shared vertex.
  struct Edge {
    double x0, x1;
    int loop, k;
  };
  std::vector<Edge> edges;
  for (std::size_t l = 0; l < loops.size(); ++l)
    for (std::size_t k = 0; k < loops[l].size(); ++k) {
      const Vec2 &a = loops[l][k], &b = loops[l][(k + 1) % loops[l].size()];
      edges.push_back({std::min(a.x(), b.x()), std::max(a.x(), b.x()), int(l), int(k)});
    }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.x0 < b.x0; });
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const Edge& E = edges[e];
    const auto& LE = loops[E.loop];
    const int nE = int(LE.size());
    const Vec2 &a = LE[E.k], &b = LE[(E.k + 1) % nE];
    for (std::size_t f = e + 1; f < edges.size() && edges[f].x0 <= E.x1; ++f) {
      const Edge& F = edges[f];
      const auto& LF = loops[F.loop];
      const int nF = int(LF.size());
      const Vec2 &c = LF[F.k], &d = LF[(F.k + 1) % nF];
      if (std::max(c.y(), d.y()) < std::min(a.y(), b.y()) || std::min(c.y(), d.y()) > std::max(a.y(), b.y())) continue;
      if (E.loop == F.loop) {
        const bool next = (E.k + 1) % nE == F.k, previous = (F.k + 1) % nE == E.k;
        if (next || previous) {
          // Consecutive: they share one vertex; they must not fold back over each other.
          const Vec2 &shared = next ? b : a, &p = next ? a : b, &q = next ? d : c;
          if (orient(p, shared, q) == 0 && (p - shared).dot(q - shared) > 0)
            throw std::invalid_argument(where(name, line_of(E.loop, next ? F.k : E.k)) +
                                        "the loop folds back on itself at this vertex (self-intersecting loop)");
          continue;
        }
      }
      if (!segments_meet(a, b, c, d)) continue;
      const int l1 = line_of(E.loop, E.k), l2 = line_of(F.loop, F.k);
      if (E.loop == F.loop)
        throw std::invalid_argument(where(name, std::max(l1, l2)) + "self-intersecting loop: the edge from line " +
                                    std::to_string(std::max(l1, l2)) + " meets the edge from line " +
                                    std::to_string(std::min(l1, l2)));
      throw std::invalid_argument(where(name, std::max(l1, l2)) + "loops cross or touch: the edge from line " +
                                  std::to_string(std::max(l1, l2)) + " meets the edge from line " +
                                  std::to_string(std::min(l1, l2)));
    }
  }
  // No crossings: each hole is wholly inside or outside the outer loop and the other holes.
  for (std::size_t l = 1; l < loops.size(); ++l) {
    if (!inside_loop(loops[0], loops[l][0]))
      throw std::invalid_argument(where(name, line_of(l, 0)) + "hole " + std::to_string(l) +
                                  " lies outside the outer loop");
    for (std::size_t m = 1; m < loops.size(); ++m)
      if (m != l && inside_loop(loops[m], loops[l][0]))
        throw std::invalid_argument(where(name, line_of(l, 0)) + "hole " + std::to_string(l) + " lies inside hole " +
                                    std::to_string(m) + " (nested holes are not supported)");
  }
}

Domain2 polygon_domain(const PolygonWithHoles& polygon, const std::string& name) {
  const auto& loops = polygon.loops;
  if (loops.size() == 1) {
    try {
      Domain2 d = convex_polygon_domain(loops[0]);
      return d;
    } catch (const std::invalid_argument&) {
      // not convex: triangulate below
    }
  }
  std::vector<Vec2> points;
  std::vector<int> loop_of, loop_first;  // per point its loop; per loop its first point
  for (std::size_t l = 0; l < loops.size(); ++l) {
    loop_first.push_back(int(points.size()));
    points.insert(points.end(), loops[l].begin(), loops[l].end());
    loop_of.insert(loop_of.end(), loops[l].size(), int(l));
  }
  const std::vector<std::array<int, 3>> triangles = triangulate_polygon(loops);
  const std::vector<std::vector<int>> pieces = merge_convex(points, triangles);
  // Boundary edge (a, b): edge k of its loop runs from the loop's vertex k to
  // k + 1 in file order, whichever way the pieces run it.
  const BoundaryTagger<2> tagger = [&](const std::array<int, 2>& e) {
    const int l = loop_of[e[0]], first = loop_first[l], n = int(loops[l].size());
    const bool forward = (e[0] - first + 1) % n == e[1] - first;
    return BoundaryTag{forward ? e[0] : e[1], l};
  };
  return convex_polygons_domain(points, pieces, "polygon " + name, tagger);
}

Domain2 polygon_file_domain(const std::string& path) { return polygon_domain(read_polygon_file(path), path); }

}  // namespace opd
