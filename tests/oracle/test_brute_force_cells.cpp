// Longer than most files: one suite of oracle comparisons, 2D and 3D.
// Self-tests of the brute-force oracle against closed forms.
#include "oracle/brute_force_cells.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

using opd::oracle::box_halfplanes_2d;
using opd::oracle::box_halfspaces_3d;
using opd::oracle::brute_force_cells_2d;
using opd::oracle::brute_force_cells_3d;
using opd::oracle::OracleCell;

namespace {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

const V2 kLo2(0, 0), kHi2(1, 1);
const V3 kLo3(0, 0, 0), kHi3(1, 1, 1);

std::vector<OracleCell> unit_square(const std::vector<V2>& sites, const std::vector<double>& weights) {
  return brute_force_cells_2d(sites, weights, box_halfplanes_2d(kLo2, kHi2), kLo2, kHi2);
}

std::vector<OracleCell> unit_cube(const std::vector<V3>& sites, const std::vector<double>& weights) {
  return brute_force_cells_3d(sites, weights, box_halfspaces_3d(kLo3, kHi3), kLo3, kHi3);
}

double facet(const OracleCell& c, int id) {
  const auto it = c.facets.find(id);
  return it == c.facets.end() ? 0.0 : it->second;
}

void check_centroid(const OracleCell& c, const V3& expected, double eps = 1e-14) {
  for (int k = 0; k < 3; ++k) CHECK(c.centroid[k] == doctest::Approx(expected[k]).epsilon(eps));
}

void check_empty(const OracleCell& c) {
  CHECK(c.empty);
  CHECK(c.measure == 0);
  CHECK(c.facets.empty());
}

// i lists j with size a  <=>  j lists i with the same size; every neighbour is a real, non-empty cell.
void check_facet_symmetry(const std::vector<OracleCell>& cells) {
  const int n = static_cast<int>(cells.size());
  for (int i = 0; i < n; ++i) {
    CHECK(cells[i].empty == cells[i].facets.empty());
    for (const auto& facet : cells[i].facets) {
      // Named copies, not a structured binding: clang 14 cannot capture one
      // in REQUIRE_MESSAGE's lambda.
      const int j = facet.first;
      const double size = facet.second;
      CHECK(size > 0);
      if (j == -1) continue;
      REQUIRE(j >= 0);
      REQUIRE(j < n);
      CHECK(j != i);
      CHECK_FALSE(cells[j].empty);
      const auto it = cells[j].facets.find(i);
      REQUIRE_MESSAGE(it != cells[j].facets.end(), "cell ", i, " lists ", j, " but not the reverse");
      CHECK(size == doctest::Approx(it->second).epsilon(1e-10));
    }
  }
}

// The cells tile the domain: measures, first moments and boundary facets add up.
void check_tiling(const std::vector<OracleCell>& cells, double measure, const V3& centroid, double boundary) {
  double sum = 0, sum_boundary = 0;
  V3 moment = V3::Zero();
  for (const OracleCell& c : cells) {
    sum += c.measure;
    moment += c.measure * c.centroid;
    sum_boundary += facet(c, -1);
  }
  CHECK(sum == doctest::Approx(measure).epsilon(1e-12));
  for (int k = 0; k < 3; ++k) CHECK(moment[k] / sum == doctest::Approx(centroid[k]).epsilon(1e-12));
  CHECK(sum_boundary == doctest::Approx(boundary).epsilon(1e-12));
}

// A convex cell contains its centroid, so no site has a smaller power there than the
// cell's own: checks each cell's geometry against the definition, independently of clipping.
template <class Vec>
void check_centroids_in_own_cells(const std::vector<OracleCell>& cells, const std::vector<Vec>& sites,
                                  const std::vector<double>& weights) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].empty) continue;
    const Vec c = cells[i].centroid.head(sites[i].size());
    const double own = (c - sites[i]).squaredNorm() - weights[i];
    for (std::size_t j = 0; j < sites.size(); ++j)
      CHECK(own <= (c - sites[j]).squaredNorm() - weights[j] + 1e-12);
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// 2D

TEST_CASE("oracle 2d: a single site's cell is the whole domain") {
  for (const V2& site : {V2(0.3, 0.7), V2(3.0, -2.0)}) {  // inside and outside the domain
    const auto cells = unit_square({site}, {0.25});
    REQUIRE(cells.size() == 1);
    CHECK_FALSE(cells[0].empty);
    CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-15));
    check_centroid(cells[0], V3(0.5, 0.5, 0));
    CHECK(cells[0].facets.size() == 1);
    CHECK(facet(cells[0], -1) == doctest::Approx(4.0).epsilon(1e-15));
  }
  // Without domain rows the box itself is the domain; a box clipped by its own
  // sides (all corners exactly on the lines) must stay the same box.
  const auto bare = brute_force_cells_2d({V2(0.3, 0.7)}, {0}, {}, V2(-1, 2), V2(3, 3));
  CHECK(bare[0].measure == doctest::Approx(4.0).epsilon(1e-15));
  check_centroid(bare[0], V3(1, 2.5, 0));
  CHECK(facet(bare[0], -1) == doctest::Approx(10.0).epsilon(1e-15));
}

TEST_CASE("oracle 2d: two equal sites split the square at the bisector") {
  const auto cells = unit_square({V2(0.25, 0.5), V2(0.75, 0.5)}, {0, 0});
  for (int i = 0; i < 2; ++i) {
    CHECK(cells[i].measure == doctest::Approx(0.5).epsilon(1e-14));
    CHECK(cells[i].facets.size() == 2);
    CHECK(facet(cells[i], 1 - i) == doctest::Approx(1.0).epsilon(1e-14));  // the section x = 0.5
    CHECK(facet(cells[i], -1) == doctest::Approx(2.0).epsilon(1e-14));     // 0.5 + 0.5 + 1
  }
  check_centroid(cells[0], V3(0.25, 0.5, 0));
  check_centroid(cells[1], V3(0.75, 0.5, 0));

  // Diagonal split: the bisector x + y = 1 cuts the square into two triangles.
  const auto diag = unit_square({V2(0.25, 0.25), V2(0.75, 0.75)}, {0, 0});
  CHECK(diag[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(diag[1].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(facet(diag[0], 1) == doctest::Approx(std::sqrt(2.0)).epsilon(1e-14));
  check_centroid(diag[0], V3(1.0 / 3, 1.0 / 3, 0));
  check_centroid(diag[1], V3(2.0 / 3, 2.0 / 3, 0));
}

TEST_CASE("oracle 2d: weights move the bisector to its closed-form position") {
  // Sites x_0 = (a, y), x_1 = (b, y). The bisector 2 (x_1 - x_0).x = |x_1|^2 - |x_0|^2 + w_0 - w_1
  // reads 2 (b - a) x = b^2 - a^2 + w_0 - w_1, i.e. x* = (a + b)/2 + (w_0 - w_1) / (2 (b - a)).
  // With a = 0.25, b = 0.75: x* = 0.5 + (w_0 - w_1).
  const auto cells = unit_square({V2(0.25, 0.5), V2(0.75, 0.5)}, {0.1, 0.0});  // x* = 0.6
  CHECK(cells[0].measure == doctest::Approx(0.6).epsilon(1e-14));
  CHECK(cells[1].measure == doctest::Approx(0.4).epsilon(1e-14));
  check_centroid(cells[0], V3(0.3, 0.5, 0));
  check_centroid(cells[1], V3(0.8, 0.5, 0));
  CHECK(facet(cells[0], 1) == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(facet(cells[0], -1) == doctest::Approx(2.2).epsilon(1e-14));
  CHECK(facet(cells[1], -1) == doctest::Approx(1.8).epsilon(1e-14));

  // x* = 0.9: site 1 (at x = 0.75) lies outside its own cell [0.9, 1] x [0, 1].
  const auto outside = unit_square({V2(0.25, 0.5), V2(0.75, 0.5)}, {0.4, 0.0});
  CHECK(outside[1].measure == doctest::Approx(0.1).epsilon(1e-13));
  check_centroid(outside[1], V3(0.95, 0.5, 0), 1e-13);

  // Diagonal sites (0.25, 0.25), (0.75, 0.75): 2 (0.5, 0.5).x = 1.125 - 0.125 + w_0 - w_1,
  // i.e. x + y = 1 + (w_0 - w_1). With w_0 - w_1 = 0.5, cell 1 is the corner triangle
  // x + y >= 1.5, legs 0.5, area 0.125, centroid (1 - 0.5/3, 1 - 0.5/3), hypotenuse 0.5 sqrt(2).
  const auto diag = unit_square({V2(0.25, 0.25), V2(0.75, 0.75)}, {0.5, 0.0});
  CHECK(diag[1].measure == doctest::Approx(0.125).epsilon(1e-14));
  CHECK(diag[0].measure == doctest::Approx(0.875).epsilon(1e-14));
  check_centroid(diag[1], V3(5.0 / 6, 5.0 / 6, 0));
  CHECK(facet(diag[1], 0) == doctest::Approx(0.5 * std::sqrt(2.0)).epsilon(1e-14));
  CHECK(facet(diag[1], -1) == doctest::Approx(1.0).epsilon(1e-14));
}

TEST_CASE("oracle 2d: a heavy weight hides the other cell") {
  const auto cells = unit_square({V2(0.25, 0.5), V2(0.75, 0.5)}, {10.0, 0.0});  // x* = 10.5
  check_empty(cells[1]);
  CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(cells[0].facets.size() == 1);  // no facet with the hidden site
  CHECK(facet(cells[0], -1) == doctest::Approx(4.0).epsilon(1e-14));

  // A hidden site in the middle of the domain, between two visible ones.
  const auto three = unit_square({V2(0.2, 0.5), V2(0.5, 0.5), V2(0.8, 0.5)}, {0.0, -1.0, 0.0});
  check_empty(three[1]);
  CHECK(three[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(three[2].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(facet(three[0], 2) == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(three[0].facets.count(1) == 0);
  check_facet_symmetry(three);
}

TEST_CASE("oracle 2d: a bisector along the domain boundary") {
  // Sites (0.5, 0.5) and (1.5, 0.5): the bisector x = 1 is the square's right side.
  // Cell 0 is the whole square and that side stays boundary; cell 1 is the segment
  // x = 1, which has no interior: empty.
  const auto cells = unit_square({V2(0.5, 0.5), V2(1.5, 0.5)}, {0, 0});
  CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(cells[0].facets.size() == 1);
  CHECK(facet(cells[0], -1) == doctest::Approx(4.0).epsilon(1e-15));
  check_empty(cells[1]);
  // Same through a corner only: sites symmetric about the line x + y = 2, touching (1, 1).
  const auto corner = unit_square({V2(0.5, 0.5), V2(1.5, 1.5)}, {0, 0});
  CHECK(corner[0].facets.size() == 1);
  check_empty(corner[1]);
}

TEST_CASE("oracle 2d: exact duplicates") {
  const V2 p(0.4, 0.6);
  SUBCASE("equal weights: the lower index wins") {
    const auto cells = unit_square({p, p}, {0.3, 0.3});
    CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-14));
    CHECK(cells[0].facets.size() == 1);
    check_empty(cells[1]);
  }
  SUBCASE("the heavier duplicate wins") {
    const auto cells = unit_square({p, p}, {0.3, 0.5});
    check_empty(cells[0]);
    CHECK(cells[1].measure == doctest::Approx(1.0).epsilon(1e-14));
  }
  SUBCASE("a dominated duplicate is nobody's neighbour") {
    const auto cells = unit_square({V2(0.25, 0.5), V2(0.75, 0.5), V2(0.75, 0.5)}, {0, 0, 0});
    CHECK(cells[0].measure == doctest::Approx(0.5).epsilon(1e-14));
    CHECK(cells[1].measure == doctest::Approx(0.5).epsilon(1e-14));
    check_empty(cells[2]);
    CHECK(cells[0].facets.count(2) == 0);
    CHECK(facet(cells[0], 1) == doctest::Approx(1.0).epsilon(1e-14));
    check_facet_symmetry(cells);
  }
}

TEST_CASE("oracle 2d: convex domains given by half-planes") {
  // Triangle x >= 0, y >= 0, x + y <= 1, in a bounding box larger than it.
  const std::vector<Eigen::Vector3d> triangle = {{-1, 0, 0}, {0, -1, 0}, {1, 1, 1}};
  const auto one = brute_force_cells_2d({V2(5, 5)}, {0}, triangle, V2(-1, -1), V2(2, 2));
  CHECK(one[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  check_centroid(one[0], V3(1.0 / 3, 1.0 / 3, 0));
  CHECK(facet(one[0], -1) == doctest::Approx(2 + std::sqrt(2.0)).epsilon(1e-14));

  // Two sites symmetric about y = x split it along the diagonal from (0,0) to (0.5,0.5).
  const auto two = brute_force_cells_2d({V2(0.25, 0.5), V2(0.5, 0.25)}, {0, 0}, triangle, kLo2, kHi2);
  CHECK(two[0].measure == doctest::Approx(0.25).epsilon(1e-14));
  CHECK(facet(two[0], 1) == doctest::Approx(std::sqrt(0.5)).epsilon(1e-14));
  check_centroid(two[0], V3(0.5 / 3, 1.5 / 3, 0));  // vertices (0,0), (0.5,0.5), (0,1)

  // Regular hexagon of circumradius 1 (apothem sqrt(3)/2), area 3 sqrt(3)/2, perimeter 6.
  std::vector<Eigen::Vector3d> hexagon;
  const double pi = std::acos(-1.0);
  for (int k = 0; k < 6; ++k) {
    const double t = pi / 6 + k * pi / 3;
    hexagon.emplace_back(std::cos(t), std::sin(t), std::sqrt(3.0) / 2);
  }
  const auto hex = brute_force_cells_2d({V2(0.1, 0.2)}, {0}, hexagon, V2(-2, -2), V2(2, 2));
  CHECK(hex[0].measure == doctest::Approx(1.5 * std::sqrt(3.0)).epsilon(1e-14));
  CHECK(facet(hex[0], -1) == doctest::Approx(6.0).epsilon(1e-14));
  CHECK(std::abs(hex[0].centroid.x()) < 1e-14);
  CHECK(std::abs(hex[0].centroid.y()) < 1e-14);
}

TEST_CASE("oracle 2d: a dyadic lattice gives exact squares, with no facet across a corner") {
  std::vector<V2> sites;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) sites.emplace_back((a + 0.5) / 4, (b + 0.5) / 4);
  const auto cells = unit_square(sites, std::vector<double>(sites.size(), 0.0));
  for (int i = 0; i < 16; ++i) {
    const int a = i / 4, b = i % 4;
    CHECK(cells[i].measure == doctest::Approx(1.0 / 16).epsilon(1e-14));
    check_centroid(cells[i], V3(sites[i].x(), sites[i].y(), 0));
    std::size_t neighbours = 0;
    for (const auto& [j, length] : cells[i].facets) {
      if (j == -1) continue;
      const int da = std::abs(j / 4 - a), db = std::abs(j % 4 - b);
      CHECK(da + db == 1);
      CHECK(length == doctest::Approx(0.25).epsilon(1e-14));
      ++neighbours;
    }
    CHECK(neighbours == static_cast<std::size_t>((a > 0) + (a < 3) + (b > 0) + (b < 3)));
  }
  check_facet_symmetry(cells);
}

TEST_CASE("oracle 2d: 100 random weighted sites tile the domain") {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(0, 1), w(0, 0.01);
  std::vector<V2> sites;
  std::vector<double> weights;
  for (int i = 0; i < 100; ++i) {
    sites.emplace_back(u(rng), u(rng));
    weights.push_back(w(rng));
  }
  SUBCASE("unit square") {
    const auto cells = unit_square(sites, weights);
    check_tiling(cells, 1.0, V3(0.5, 0.5, 0), 4.0);
    check_facet_symmetry(cells);
    check_centroids_in_own_cells(cells, sites, weights);
  }
  SUBCASE("triangle, some sites outside it") {
    const std::vector<Eigen::Vector3d> triangle = {{-1, 0, 0}, {0, -1, 0}, {1, 1, 1}};
    const auto cells = brute_force_cells_2d(sites, weights, triangle, kLo2, kHi2);
    check_tiling(cells, 0.5, V3(1.0 / 3, 1.0 / 3, 0), 2 + std::sqrt(2.0));
    check_facet_symmetry(cells);
    check_centroids_in_own_cells(cells, sites, weights);
  }
}

TEST_CASE("oracle 2d: hard random input (hidden cells, sites outside, duplicates, near-duplicates)") {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-0.2, 1.2), w(0, 0.05), tiny(-1e-9, 1e-9);
  std::vector<V2> sites;
  std::vector<double> weights;
  for (int i = 0; i < 150; ++i) {
    sites.emplace_back(u(rng), u(rng));
    weights.push_back(w(rng));
  }
  for (int i = 0; i < 20; ++i) {  // exact duplicates, half with equal weights
    sites.push_back(sites[i]);
    weights.push_back(i % 2 ? weights[i] : w(rng));
  }
  for (int i = 20; i < 40; ++i) {  // near-duplicates with equal weights
    sites.push_back(sites[i] + V2(tiny(rng), tiny(rng)));
    weights.push_back(weights[i]);
  }
  const auto cells = unit_square(sites, weights);
  std::size_t empty = 0;
  for (const OracleCell& c : cells) empty += c.empty;
  CHECK(empty >= 20);  // the dominated duplicates at least
  check_tiling(cells, 1.0, V3(0.5, 0.5, 0), 4.0);
  check_facet_symmetry(cells);
  check_centroids_in_own_cells(cells, sites, weights);
}

TEST_CASE("oracle 2d: a non-dyadic lattice: exact up to rounding, tiny facets at most 1e-15") {
  // Co-circular sites: the diagonal bisectors pass through cell corners; rounding may
  // leave facets of size ~1e-20 with diagonal neighbours. Above a threshold the
  // facets are exactly the axis neighbours.
  std::vector<V2> sites;
  for (int a = 0; a < 10; ++a)
    for (int b = 0; b < 10; ++b) sites.emplace_back((a + 0.5) * 0.1, (b + 0.5) * 0.1);
  const auto cells = unit_square(sites, std::vector<double>(sites.size(), 0.0));
  for (int i = 0; i < 100; ++i) {
    const int a = i / 10, b = i % 10;
    CHECK(cells[i].measure == doctest::Approx(0.01).epsilon(1e-13));
    check_centroid(cells[i], V3(sites[i].x(), sites[i].y(), 0), 1e-13);
    for (const auto& [j, length] : cells[i].facets) {
      if (j == -1) continue;
      if (std::abs(j / 10 - a) + std::abs(j % 10 - b) == 1)
        CHECK(length == doctest::Approx(0.1).epsilon(1e-13));
      else
        CHECK(length < 1e-15);
    }
  }
}

TEST_CASE("oracle 2d: bad input throws") {
  CHECK_THROWS_AS(unit_square({V2(0.5, 0.5)}, {}), std::invalid_argument);
  CHECK_THROWS_AS(brute_force_cells_2d({V2(0.5, 0.5)}, {0}, {}, V2(0, 0), V2(1, 0)), std::invalid_argument);
  CHECK_THROWS_AS(unit_square({V2(0.5, std::nan(""))}, {0}), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// 3D

TEST_CASE("oracle 3d: a single site's cell is the whole domain") {
  for (const V3& site : {V3(0.3, 0.7, 0.2), V3(3.0, -2.0, 0.5)}) {
    const auto cells = unit_cube({site}, {0.25});
    REQUIRE(cells.size() == 1);
    CHECK_FALSE(cells[0].empty);
    CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-15));
    check_centroid(cells[0], V3(0.5, 0.5, 0.5));
    CHECK(cells[0].facets.size() == 1);
    CHECK(facet(cells[0], -1) == doctest::Approx(6.0).epsilon(1e-15));
  }
  const auto bare = brute_force_cells_3d({V3(0.3, 0.7, 0.2)}, {0}, {}, V3(-1, 0, 0), V3(1, 2, 3));
  CHECK(bare[0].measure == doctest::Approx(12.0).epsilon(1e-15));
  check_centroid(bare[0], V3(0, 1, 1.5));
  CHECK(facet(bare[0], -1) == doctest::Approx(2 * (4.0 + 6.0 + 6.0)).epsilon(1e-15));
}

TEST_CASE("oracle 3d: two equal sites split the box at the bisector") {
  // Box [0,1] x [0,2] x [0,3]; section x = 0.5 has area 6; each half [0,0.5] x [0,2] x [0,3]
  // has surface 2 (1 + 1.5 + 6) = 17, of which 6 is the shared facet.
  const V3 lo(0, 0, 0), hi(1, 2, 3);
  const auto cells = brute_force_cells_3d({V3(0.25, 0.5, 2.0), V3(0.75, 0.5, 2.0)}, {0, 0},
                                          box_halfspaces_3d(lo, hi), lo, hi);
  for (int i = 0; i < 2; ++i) {
    CHECK(cells[i].measure == doctest::Approx(3.0).epsilon(1e-14));
    CHECK(cells[i].facets.size() == 2);
    CHECK(facet(cells[i], 1 - i) == doctest::Approx(6.0).epsilon(1e-14));
    CHECK(facet(cells[i], -1) == doctest::Approx(11.0).epsilon(1e-14));
  }
  check_centroid(cells[0], V3(0.25, 1, 1.5));
  check_centroid(cells[1], V3(0.75, 1, 1.5));

  // Sites on the main diagonal of the unit cube: the bisector x + y + z = 1.5 cuts it
  // into two congruent halves through a regular hexagon of side sqrt(2)/2, area 3 sqrt(3)/4.
  const auto diag = unit_cube({V3(0.25, 0.25, 0.25), V3(0.75, 0.75, 0.75)}, {0, 0});
  CHECK(diag[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(diag[1].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(facet(diag[0], 1) == doctest::Approx(0.75 * std::sqrt(3.0)).epsilon(1e-14));
  CHECK(facet(diag[1], 0) == doctest::Approx(0.75 * std::sqrt(3.0)).epsilon(1e-14));
  CHECK(diag[0].centroid.sum() + diag[1].centroid.sum() == doctest::Approx(3.0).epsilon(1e-14));
}

TEST_CASE("oracle 3d: weights move the bisector to its closed-form position") {
  // As in 2D: sites (0.25, y, z) and (0.75, y, z) give the plane x* = 0.5 + (w_0 - w_1).
  const auto cells = unit_cube({V3(0.25, 0.5, 0.5), V3(0.75, 0.5, 0.5)}, {0.1, 0.0});  // x* = 0.6
  CHECK(cells[0].measure == doctest::Approx(0.6).epsilon(1e-14));
  CHECK(cells[1].measure == doctest::Approx(0.4).epsilon(1e-14));
  check_centroid(cells[0], V3(0.3, 0.5, 0.5));
  check_centroid(cells[1], V3(0.8, 0.5, 0.5));
  CHECK(facet(cells[0], 1) == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(facet(cells[0], -1) == doctest::Approx(1 + 4 * 0.6).epsilon(1e-14));

  // Diagonal sites (0.25,0.25,0.25), (0.75,0.75,0.75): 2 (0.5,0.5,0.5).x = 3 (0.5625 - 0.0625)
  // + w_0 - w_1, i.e. x + y + z = 1.5 + (w_0 - w_1). With w_0 - w_1 = 1.25, cell 1 is the corner
  // tetrahedron x + y + z >= 2.75: legs 0.25, volume 0.25^3 / 6, centroid 1 - 0.25/4,
  // cap an equilateral triangle of side 0.25 sqrt(2), area sqrt(3)/4 (0.25 sqrt(2))^2.
  const auto diag = unit_cube({V3(0.25, 0.25, 0.25), V3(0.75, 0.75, 0.75)}, {1.25, 0.0});
  CHECK(diag[1].measure == doctest::Approx(0.25 * 0.25 * 0.25 / 6).epsilon(1e-13));
  CHECK(diag[0].measure == doctest::Approx(1 - 0.25 * 0.25 * 0.25 / 6).epsilon(1e-14));
  check_centroid(diag[1], V3(1 - 0.0625, 1 - 0.0625, 1 - 0.0625), 1e-13);
  CHECK(facet(diag[1], 0) == doctest::Approx(std::sqrt(3.0) / 4 * 0.125).epsilon(1e-13));
  CHECK(facet(diag[1], -1) == doctest::Approx(3 * 0.25 * 0.25 / 2).epsilon(1e-13));
}

TEST_CASE("oracle 3d: a heavy weight hides the other cell") {
  const auto cells = unit_cube({V3(0.25, 0.5, 0.5), V3(0.75, 0.5, 0.5)}, {10.0, 0.0});
  check_empty(cells[1]);
  CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(cells[0].facets.size() == 1);

  const auto three =
      unit_cube({V3(0.2, 0.5, 0.5), V3(0.5, 0.5, 0.5), V3(0.8, 0.5, 0.5)}, {0.0, -1.0, 0.0});
  check_empty(three[1]);
  CHECK(three[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(facet(three[0], 2) == doctest::Approx(1.0).epsilon(1e-14));
  check_facet_symmetry(three);
}

TEST_CASE("oracle 3d: a bisector along the domain boundary") {
  // The bisector x = 1 is the cube's face; then a plane through an edge only, then a corner only.
  for (const V3& other : {V3(1.5, 0.5, 0.5), V3(1.5, 1.5, 0.5), V3(1.5, 1.5, 1.5)}) {
    const auto cells = unit_cube({V3(0.5, 0.5, 0.5), other}, {0, 0});
    CHECK(cells[0].measure == doctest::Approx(1.0).epsilon(1e-15));
    CHECK(cells[0].facets.size() == 1);
    CHECK(facet(cells[0], -1) == doctest::Approx(6.0).epsilon(1e-15));
    check_empty(cells[1]);
  }
}

TEST_CASE("oracle 3d: exact duplicates") {
  const V3 p(0.4, 0.6, 0.1);
  const auto equal = unit_cube({p, p}, {0.3, 0.3});
  CHECK(equal[0].measure == doctest::Approx(1.0).epsilon(1e-14));
  check_empty(equal[1]);
  const auto heavier = unit_cube({p, p}, {0.3, 0.5});
  check_empty(heavier[0]);
  CHECK(heavier[1].measure == doctest::Approx(1.0).epsilon(1e-14));
  const auto three = unit_cube({V3(0.25, 0.5, 0.5), V3(0.75, 0.5, 0.5), V3(0.75, 0.5, 0.5)}, {0, 0, 0});
  CHECK(three[0].measure == doctest::Approx(0.5).epsilon(1e-14));
  CHECK(three[1].measure == doctest::Approx(0.5).epsilon(1e-14));
  check_empty(three[2]);
  CHECK(three[0].facets.count(2) == 0);
  check_facet_symmetry(three);
}

TEST_CASE("oracle 3d: convex domains given by half-spaces") {
  // Tetrahedron x, y, z >= 0, x + y + z <= 1: volume 1/6, centroid 1/4,
  // surface three right triangles (1/2 each) and an equilateral one of side sqrt(2).
  const std::vector<Eigen::Vector4d> tetra = {{-1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, -1, 0}, {1, 1, 1, 1}};
  const auto one = brute_force_cells_3d({V3(-3, 4, 5)}, {0}, tetra, V3(-1, -1, -1), V3(2, 2, 2));
  CHECK(one[0].measure == doctest::Approx(1.0 / 6).epsilon(1e-14));
  check_centroid(one[0], V3(0.25, 0.25, 0.25));
  CHECK(facet(one[0], -1) == doctest::Approx(1.5 + std::sqrt(3.0) / 2).epsilon(1e-14));

  // Two sites symmetric about the plane x = y split it in two congruent halves; the
  // shared facet is the triangle (0,0,0), (0.5,0.5,0), (0,0,1): base sqrt(0.5), height 1.
  const auto two = brute_force_cells_3d({V3(0.1, 0.3, 0.2), V3(0.3, 0.1, 0.2)}, {0, 0}, tetra, kLo3, kHi3);
  CHECK(two[0].measure == doctest::Approx(1.0 / 12).epsilon(1e-14));
  CHECK(facet(two[0], 1) == doctest::Approx(std::sqrt(0.5) / 2).epsilon(1e-14));
  check_centroid(two[0], V3(0.125, 0.375, 0.25));  // mean of (0,0,0), (0,1,0), (0,0,1), (.5,.5,0)

  // Regular octahedron |x| + |y| + |z| <= 1: volume 4/3, surface 8 sqrt(3)/2 (faces of side sqrt(2)).
  std::vector<Eigen::Vector4d> octa;
  for (int s = 0; s < 8; ++s) octa.emplace_back((s & 1) ? 1 : -1, (s & 2) ? 1 : -1, (s & 4) ? 1 : -1, 1);
  const auto oct = brute_force_cells_3d({V3(0.1, 0.2, 0.3)}, {0}, octa, V3(-1, -1, -1), V3(1, 1, 1));
  CHECK(oct[0].measure == doctest::Approx(4.0 / 3).epsilon(1e-14));
  CHECK(facet(oct[0], -1) == doctest::Approx(4 * std::sqrt(3.0)).epsilon(1e-14));
  CHECK(oct[0].centroid.norm() < 1e-14);
}

TEST_CASE("oracle 3d: a dyadic lattice gives exact cubes, with no facet across an edge or corner") {
  std::vector<V3> sites;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c) sites.emplace_back((a + 0.5) / 4, (b + 0.5) / 4, (c + 0.5) / 4);
  const auto cells = unit_cube(sites, std::vector<double>(sites.size(), 0.0));
  for (int i = 0; i < 64; ++i) {
    const int a = i / 16, b = (i / 4) % 4, c = i % 4;
    CHECK(cells[i].measure == doctest::Approx(1.0 / 64).epsilon(1e-14));
    check_centroid(cells[i], sites[i]);
    std::size_t neighbours = 0;
    for (const auto& [j, area] : cells[i].facets) {
      if (j == -1) continue;
      CHECK(std::abs(j / 16 - a) + std::abs((j / 4) % 4 - b) + std::abs(j % 4 - c) == 1);
      CHECK(area == doctest::Approx(1.0 / 16).epsilon(1e-14));
      ++neighbours;
    }
    CHECK(neighbours ==
          static_cast<std::size_t>((a > 0) + (a < 3) + (b > 0) + (b < 3) + (c > 0) + (c < 3)));
  }
  check_facet_symmetry(cells);
}

TEST_CASE("oracle 3d: 100 random weighted sites tile the domain") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1), w(0, 0.01);
  std::vector<V3> sites;
  std::vector<double> weights;
  for (int i = 0; i < 100; ++i) {
    sites.emplace_back(u(rng), u(rng), u(rng));
    weights.push_back(w(rng));
  }
  SUBCASE("unit cube") {
    const auto cells = unit_cube(sites, weights);
    check_tiling(cells, 1.0, V3(0.5, 0.5, 0.5), 6.0);
    check_facet_symmetry(cells);
    check_centroids_in_own_cells(cells, sites, weights);
  }
  SUBCASE("tetrahedron, most sites outside it") {
    const std::vector<Eigen::Vector4d> tetra = {{-1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, -1, 0}, {1, 1, 1, 1}};
    const auto cells = brute_force_cells_3d(sites, weights, tetra, kLo3, kHi3);
    check_tiling(cells, 1.0 / 6, V3(0.25, 0.25, 0.25), 1.5 + std::sqrt(3.0) / 2);
    check_facet_symmetry(cells);
    check_centroids_in_own_cells(cells, sites, weights);
  }
}

TEST_CASE("oracle 3d: hard random input (hidden cells, sites outside, duplicates, near-duplicates)") {
  std::mt19937_64 rng(123);
  std::uniform_real_distribution<double> u(-0.2, 1.2), w(0, 0.05), tiny(-1e-9, 1e-9);
  std::vector<V3> sites;
  std::vector<double> weights;
  for (int i = 0; i < 150; ++i) {
    sites.emplace_back(u(rng), u(rng), u(rng));
    weights.push_back(w(rng));
  }
  for (int i = 0; i < 20; ++i) {
    sites.push_back(sites[i]);
    weights.push_back(i % 2 ? weights[i] : w(rng));
  }
  for (int i = 20; i < 40; ++i) {
    sites.push_back(sites[i] + V3(tiny(rng), tiny(rng), tiny(rng)));
    weights.push_back(weights[i]);
  }
  const auto cells = unit_cube(sites, weights);
  std::size_t empty = 0;
  for (const OracleCell& c : cells) empty += c.empty;
  CHECK(empty >= 20);
  check_tiling(cells, 1.0, V3(0.5, 0.5, 0.5), 6.0);
  check_facet_symmetry(cells);
  check_centroids_in_own_cells(cells, sites, weights);
}

TEST_CASE("oracle 3d: a non-dyadic lattice: exact up to rounding, tiny facets at most 1e-15") {
  std::vector<V3> sites;
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      for (int c = 0; c < 6; ++c) sites.emplace_back((a + 0.5) * 0.1, (b + 0.5) * 0.1, (c + 0.5) * 0.1);
  const V3 hi(0.6, 0.6, 0.6);
  const auto cells = brute_force_cells_3d(sites, std::vector<double>(sites.size(), 0.0),
                                          box_halfspaces_3d(kLo3, hi), kLo3, hi);
  for (int i = 0; i < 216; ++i) {
    const int a = i / 36, b = (i / 6) % 6, c = i % 6;
    CHECK(cells[i].measure == doctest::Approx(0.001).epsilon(1e-13));
    check_centroid(cells[i], sites[i], 1e-13);
    for (const auto& [j, area] : cells[i].facets) {
      if (j == -1) continue;
      if (std::abs(j / 36 - a) + std::abs((j / 6) % 6 - b) + std::abs(j % 6 - c) == 1)
        CHECK(area == doctest::Approx(0.01).epsilon(1e-13));
      else
        CHECK(area < 1e-15);
    }
  }
}

TEST_CASE("oracle 2d and 3d agree on prisms") {
  // Sites with a common z in a box of height 2: the 3D cells are the 2D cells times [0, 2].
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1), w(0, 0.02);
  std::vector<V2> sites2;
  std::vector<V3> sites3;
  std::vector<double> weights;
  for (int i = 0; i < 40; ++i) {
    sites2.emplace_back(u(rng), u(rng));
    sites3.emplace_back(sites2.back().x(), sites2.back().y(), 0.7);
    weights.push_back(w(rng));
  }
  const V3 hi(1, 1, 2);
  const auto c2 = unit_square(sites2, weights);
  const auto c3 = brute_force_cells_3d(sites3, weights, box_halfspaces_3d(kLo3, hi), kLo3, hi);
  for (std::size_t i = 0; i < c2.size(); ++i) {
    CHECK(c2[i].empty == c3[i].empty);
    CHECK(c3[i].measure == doctest::Approx(2 * c2[i].measure).epsilon(1e-12));
    if (c2[i].empty) continue;
    check_centroid(c3[i], V3(c2[i].centroid.x(), c2[i].centroid.y(), 1.0), 1e-12);
    // Same neighbours; the 3D cell also has its bottom and top on the boundary.
    for (const auto& [j, area] : c3[i].facets) CHECK((j == -1 || c2[i].facets.count(j) == 1));
    for (const auto& [j, length] : c2[i].facets)
      if (j != -1) CHECK(facet(c3[i], j) == doctest::Approx(2 * length).epsilon(1e-12));
    CHECK(facet(c3[i], -1) == doctest::Approx(2 * facet(c2[i], -1) + 2 * c2[i].measure).epsilon(1e-12));
  }
}

TEST_CASE("oracle 3d: bad input throws") {
  CHECK_THROWS_AS(unit_cube({V3(0.5, 0.5, 0.5)}, {0, 1}), std::invalid_argument);
  CHECK_THROWS_AS(brute_force_cells_3d({V3(0.5, 0.5, 0.5)}, {0}, {}, V3(0, 0, 0), V3(1, -1, 1)),
                  std::invalid_argument);
}

TEST_CASE("oracle: restricted cells over pieces that tile a box are the box's cells") {
  // [0,1]^2 as [0,0.4]x[0,1] + [0.4,1]x[0,1]; [0,1]^3 as two slabs.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<V2> s2;
  std::vector<V3> s3;
  std::vector<double> w;
  for (int i = 0; i < 25; ++i) {
    s2.emplace_back(u(rng), u(rng));
    s3.emplace_back(u(rng), u(rng), u(rng));
    w.push_back(0.01 * u(rng));
  }
  const auto whole2 = brute_force_cells_2d(s2, w, {}, V2(0, 0), V2(1, 1));
  const auto split2 = opd::oracle::brute_force_restricted_cells_2d(
      s2, w, {{box_halfplanes_2d(V2(0, 0), V2(0.4, 1)), V2(0, 0), V2(0.4, 1)},
              {box_halfplanes_2d(V2(0.4, 0), V2(1, 1)), V2(0.4, 0), V2(1, 1)}});
  const auto whole3 = brute_force_cells_3d(s3, w, {}, V3(0, 0, 0), V3(1, 1, 1));
  const auto split3 = opd::oracle::brute_force_restricted_cells_3d(
      s3, w, {{box_halfspaces_3d(V3(0, 0, 0), V3(1, 1, 0.3)), V3(0, 0, 0), V3(1, 1, 0.3)},
              {box_halfspaces_3d(V3(0, 0, 0.3), V3(1, 1, 1)), V3(0, 0, 0.3), V3(1, 1, 1)}});
  for (int i = 0; i < 25; ++i) {
    CHECK(split2[i].measure == doctest::Approx(whole2[i].measure).epsilon(1e-13));
    CHECK(split3[i].measure == doctest::Approx(whole3[i].measure).epsilon(1e-13));
    CHECK((split2[i].centroid - whole2[i].centroid).norm() < 1e-13);
    CHECK((split3[i].centroid - whole3[i].centroid).norm() < 1e-13);
    for (const auto& [j, m] : whole2[i].facets)
      if (j >= 0) CHECK(split2[i].facets.at(j) == doctest::Approx(m).epsilon(1e-12));
    for (const auto& [j, m] : whole3[i].facets)
      if (j >= 0) CHECK(split3[i].facets.at(j) == doctest::Approx(m).epsilon(1e-12));
  }
}
