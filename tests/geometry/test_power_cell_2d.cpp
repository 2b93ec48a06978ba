// PowerCell2::set_from_lines (a polygon straight from its edge lines, what a
// reused diagram's cells start from) against Sutherland–Hodgman clipping of
// the rectangle by the same half-planes: the same polygon when the lines make
// one inside the rectangle, and a refusal (the cell untouched) when they do
// not: lines out of order, a line that cuts nothing, an open fan, a polygon
// past the rectangle, lines wound twice around.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "opd/power_cell_2d.h"

using namespace opd;

namespace {


struct Lines {
  std::vector<Vec2> direction;
  std::vector<double> level;
  std::vector<int> tag;
};

// Random lines around the origin: m normals at increasing angles (one turn),
// not unit. `spread`: the angles anywhere and the distances in [0.3, 1]
// (many lines cut nothing, or leave a gap); otherwise evenly spaced with a
// jitter and the distances in [0.85, 1] (nearly always a polygon).
Lines random_polygon_lines(std::mt19937_64& rng, int m, bool spread) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> angle(m);
  for (int k = 0; k < m; ++k) angle[k] = spread ? 2 * kPi * u(rng) : 2 * kPi * (k + 0.8 * u(rng)) / m;
  std::sort(angle.begin(), angle.end());
  Lines lines;
  for (int k = 0; k < m; ++k) {
    const double scale = 0.2 + 3 * u(rng), distance = spread ? 0.3 + 0.7 * u(rng) : 0.85 + 0.15 * u(rng);
    const Vec2 d = scale * Vec2(std::cos(angle[k]), std::sin(angle[k]));
    lines.direction.push_back(d);
    lines.level.push_back(distance * d.norm());
    lines.tag.push_back(100 + k);
  }
  return lines;
}

// The rectangle clipped by every line in turn (the reference).
PowerCell2 clipped(const Lines& lines, const Vec2& lo, const Vec2& hi) {
  PowerCell2 cell;
  cell.reset(lo, hi);
  for (std::size_t k = 0; k < lines.direction.size(); ++k)
    cell.clip(lines.direction[k], lines.level[k], lines.tag[k]);
  return cell;
}

bool from_lines(PowerCell2& cell, const Lines& lines, const Vec2& lo, const Vec2& hi) {
  return cell.set_from_lines(lines.direction.data(), lines.level.data(), lines.tag.data(),
                             int(lines.direction.size()), lo, hi);
}

// Every line of the reference carries an edge (no line cuts nothing) and no
// edge is the rectangle's: then set_from_lines must give that polygon.
bool every_line_an_edge(const PowerCell2& reference, int m) {
  if (reference.size() != m) return false;
  for (int k = 0; k < m; ++k)
    if (reference.edge_tag(k) < 100) return false;
  return true;
}

void check_same_polygon(const PowerCell2& got, const PowerCell2& want) {
  REQUIRE(got.size() == want.size());
  // The same cyclic vertex list: find want's vertex 0 in got.
  int shift = -1;
  for (int k = 0; k < got.size(); ++k)
    if (got.edge_tag(k) == want.edge_tag(0)) shift = k;
  REQUIRE(shift >= 0);
  for (int k = 0; k < want.size(); ++k) {
    const int g = (k + shift) % got.size();
    CHECK(got.edge_tag(g) == want.edge_tag(k));
    CHECK((got.vertex(g) - want.vertex(k)).norm() <= 1e-12);
  }
  CHECK(std::abs(got.max_squared_radius() - want.max_squared_radius()) <= 1e-12);
}

}  // namespace

TEST_CASE("set_from_lines gives the rectangle clipped by the lines, when they make a polygon in it") {
  std::mt19937_64 rng(2024);
  const Vec2 lo(-2, -2), hi(2, 2);
  int made = 0, refused_redundant = 0, refused_valid = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 3 + int(trial % 10);
    const Lines lines = random_polygon_lines(rng, m, trial % 2 == 1);
    const PowerCell2 reference = clipped(lines, lo, hi);
    PowerCell2 cell;
    cell.reset(lo, hi);
    const bool ok = from_lines(cell, lines, lo, hi);
    if (every_line_an_edge(reference, m)) {
      // A polygon whose edges are all long enough and whose turns are not tiny
      // must be accepted; the random ones here all are, but for slivers.
      if (ok) {
        check_same_polygon(cell, reference);
        ++made;
      } else {
        ++refused_valid;
      }
    } else {
      // Some line cuts nothing (or the rectangle bounds the cell): refused, untouched.
      CHECK_FALSE(ok);
      CHECK(cell.size() == 4);
      CHECK(cell.vertex(0) == lo);
      CHECK(cell.vertex(2) == hi);
      ++refused_redundant;
    }
  }
  // Refusing a polygon of the lines is allowed only for slivers (a tiny edge
  // or turn), which these hardly make.
  CHECK(made > 800);
  CHECK(refused_valid <= made / 100);
  CHECK(refused_redundant > 500);
}

TEST_CASE("set_from_lines refuses lines that make no polygon, and leaves the cell as it was") {
  const Vec2 lo(-2, -2), hi(2, 2);
  // The lines refused from the rectangle [a, b], the cell still that rectangle.
  const auto check_refused = [](const Lines& lines, const Vec2& a, const Vec2& b) {
    PowerCell2 cell;
    cell.reset(a, b);
    CHECK_FALSE(from_lines(cell, lines, a, b));
    CHECK(cell.size() == 4);
    CHECK(cell.vertex(0) == a);
    CHECK(cell.vertex(2) == b);
  };
  // A regular hexagon of edge lines at distance 1 (a valid start).
  Lines hexagon;
  for (int k = 0; k < 6; ++k) {
    const Vec2 d(std::cos(k * kPi / 3), std::sin(k * kPi / 3));
    hexagon.direction.push_back(2 * d);
    hexagon.level.push_back(2.0);
    hexagon.tag.push_back(k);
  }
  {
    PowerCell2 cell;
    cell.reset(lo, hi);
    CHECK(from_lines(cell, hexagon, lo, hi));
    CHECK(cell.size() == 6);
    check_same_polygon(cell, clipped(hexagon, lo, hi));
  }
  SUBCASE("two lines swapped") {
    Lines lines = hexagon;
    std::swap(lines.direction[1], lines.direction[2]);
    std::swap(lines.level[1], lines.level[2]);
    check_refused(lines, lo, hi);
  }
  SUBCASE("an open fan (a line missing leaves a half-turn gap)") {
    Lines lines;
    for (int k : {0, 1, 2}) {  // normals at 0, 60, 120 degrees: the polygon would be unbounded
      lines.direction.push_back(hexagon.direction[k]);
      lines.level.push_back(hexagon.level[k]);
      lines.tag.push_back(k);
    }
    check_refused(lines, lo, hi);
  }
  SUBCASE("a polygon reaching past the rectangle") {
    Lines lines = hexagon;
    for (double& l : lines.level) l *= 3;  // the hexagon at distance 3 > 2
    check_refused(lines, lo, hi);
  }
  SUBCASE("a line that cuts nothing") {
    Lines lines = hexagon;
    lines.level[3] = 5;  // beyond the polygon of the others: its edge would have negative length
    check_refused(lines, Vec2(-10, -10), Vec2(10, 10));  // a rectangle that does not refuse it first
  }
  SUBCASE("lines wound twice around") {
    Lines lines;
    for (int k = 0; k < 5; ++k) {  // normals 144 degrees apart: a pentagram
      lines.direction.push_back(Vec2(std::cos(k * 0.8 * kPi), std::sin(k * 0.8 * kPi)));
      lines.level.push_back(1.0);
      lines.tag.push_back(k);
    }
    check_refused(lines, lo, hi);
  }
  SUBCASE("nearly parallel neighbours (an ill-conditioned vertex)") {
    Lines lines = hexagon;
    const double a = 1e-5;  // a seventh line at 1e-5 rad from the first
    lines.direction.insert(lines.direction.begin() + 1, 2 * Vec2(std::cos(a), std::sin(a)));
    lines.level.insert(lines.level.begin() + 1, 2.0);
    lines.tag.insert(lines.tag.begin() + 1, 9);
    check_refused(lines, lo, hi);
  }
}
