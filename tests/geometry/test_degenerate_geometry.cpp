// Degenerate geometry, the kernel against the brute-force oracle (tests/oracle):
// regular lattices (co-circular / co-spherical sites: Voronoi vertices shared by 4, 6
// or more cells), sites on one line / one plane, clusters of near-duplicate sites
// 1e-12 apart, sites on the domain's boundary and corners, weights spread over 1e6,
// one site, two sites; and 1e6 sites in a thin slab (conservation, no empty cell, and
// spot checks of single cells against the oracle run on their neighbourhood only).
//
// The bar: no wrong cell. Where rounding decides (a facet of 1e-12 of a typical
// facet, a sliver cell of 1e-13 of the mean measure) either answer is right, but the
// cells must still partition the domain. A 3D cell whose clipping stayed ambiguous
// even with a tolerance band is flagged (CellView::degenerate); this suite expects none.
//
// Under AddressSanitizer the slab has 1e5 sites instead of 1e6 (kSanitized below): the
// instrumented build is about 20x slower and runs the same tests in CI.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "opd/power_diagram.h"
#include "oracle/brute_force_cells.h"
#include "test_support.h"

using namespace opd;
using opd::test::kSanitized;

namespace {

template <int D>
struct Sites {
  std::vector<Vec<D>> x;
  std::vector<double> w;
  void add(const Vec<D>& p, double weight = 0) {
    x.push_back(p);
    w.push_back(weight);
  }
  int size() const { return int(x.size()); }
  Points<D> points() const {
    Points<D> p(D, size());
    for (int i = 0; i < size(); ++i) p.col(i) = x[i];
    return p;
  }
  Eigen::VectorXd weights() const { return Eigen::Map<const Eigen::VectorXd>(w.data(), size()); }
};

template <int D>
std::vector<oracle::OracleCell> oracle_cells(const std::vector<Vec<D>>& x, const std::vector<double>& w,
                                             const Domain<D>& domain) {
  const ConvexPiece<D>& piece = domain.pieces().front();
  if constexpr (D == 2) {
    std::vector<Eigen::Vector2d> s(x.begin(), x.end());
    auto hp = oracle::box_halfplanes_2d(piece.box.lo, piece.box.hi);
    for (const auto& h : piece.halfspaces) hp.emplace_back(h.normal.x(), h.normal.y(), h.offset);
    return oracle::brute_force_cells_2d(s, w, hp, piece.box.lo, piece.box.hi);
  } else {
    std::vector<Eigen::Vector3d> s(x.begin(), x.end());
    auto hs = oracle::box_halfspaces_3d(piece.box.lo, piece.box.hi);
    for (const auto& h : piece.halfspaces) hs.emplace_back(h.normal.x(), h.normal.y(), h.normal.z(), h.offset);
    return oracle::brute_force_cells_3d(s, w, hs, piece.box.lo, piece.box.hi);
  }
}

// Cells are compared as oracle::OracleCell (the kernel's converted), facets keyed by
// neighbour after one renaming: a facet towards a site whose cell is empty lies on
// the domain's boundary (a bisector that coincides with a domain face may carry
// either label; the energy treats both alike), so it counts as boundary.
template <int D>
oracle::OracleCell as_oracle_cell(const CellView<D>& c) {
  oracle::OracleCell o;
  o.empty = c.empty;
  o.measure = c.measure;
  for (int a = 0; a < D; ++a) o.centroid[a] = c.centroid[a];
  for (int f = 0; f < c.facet_count; ++f) o.facets[c.facet[f].neighbor] += c.facet[f].measure;
  return o;
}

oracle::OracleCell renamed(const oracle::OracleCell& o, const std::vector<bool>& empty) {
  oracle::OracleCell r = o;
  r.facets.clear();
  for (const auto& [j, m] : o.facets)
    r.facets[j >= 0 && !empty.empty() && empty[std::size_t(j)] ? kDomainBoundary : j] += m;
  return r;
}

// Near-duplicate clusters (sites 1e-12 apart, equal weights): how the members split
// their cluster's cell is ill-conditioned. Their bisectors meet a far site's at angles
// ~1e-11, so double precision places those vertices only to ~1e-6 (the kernel is
// backward stable: one ulp on a site moves them that far), and cells and facets of
// single members are accurate only to that. The union of a cluster's cells, and its
// facets towards other clusters, are well conditioned: they are compared instead.
std::vector<oracle::OracleCell> by_group(const std::vector<oracle::OracleCell>& cells, const std::vector<int>& group) {
  int groups = 0;
  for (int g : group) groups = std::max(groups, g + 1);
  std::vector<oracle::OracleCell> out(static_cast<std::size_t>(groups));
  std::vector<Eigen::Vector3d> moment(static_cast<std::size_t>(groups), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::size_t g = std::size_t(group[i]);
    if (cells[i].empty) continue;
    out[g].empty = false;
    out[g].measure += cells[i].measure;
    moment[g] += cells[i].measure * cells[i].centroid;
    for (const auto& [j, m] : cells[i].facets) {
      const int key = j < 0 ? j : group[std::size_t(j)];
      if (key != int(g)) out[g].facets[key] += m;
    }
  }
  for (std::size_t g = 0; g < out.size(); ++g)
    if (!out[g].empty) out[g].centroid = moment[g] / out[g].measure;
  return out;
}

// Facets below this fraction of a typical facet are rounding's to decide.
constexpr double kRoundingFacet = 1e-9;

// A kernel cell (or cluster) against the oracle's; `mean_measure` sets the scale of "tiny".
// `loose` multiplies the tolerances (see the 3D clusters).
template <int D>
void compare_cell(const oracle::OracleCell& got, const oracle::OracleCell& o, double mean_measure,
                  double loose = 1) {
  const double typical_facet = std::pow(mean_measure, (D - 1.0) / D);
  if (got.empty != o.empty) {
    // A sliver whose emptiness rounding decides.
    CHECK(std::max(got.measure, o.measure) < 1e-12 * mean_measure);
    return;
  }
  CHECK(std::abs(got.measure - o.measure) <= loose * 1e-12 * std::max(o.measure, 1e-3 * mean_measure));
  if (o.empty) return;
  for (int a = 0; a < D; ++a)
    CHECK(std::abs(got.centroid[a] - o.centroid[a]) <=
          1e-9 * std::pow(mean_measure, 1.0 / D) * std::max(1.0, mean_measure / o.measure));
  for (const auto& [j, m] : o.facets) {
    if (m < kRoundingFacet * typical_facet) continue;
    const int neighbour = j;  // CAPTURE takes no structured binding (clang 14)
    CAPTURE(neighbour);
    REQUIRE(got.facets.count(j));
    CHECK(std::abs(got.facets.at(j) - m) <= loose * 1e-9 * std::max(m, typical_facet * 1e-3));
  }
  for (const auto& [j, m] : got.facets) {
    if (m < kRoundingFacet * typical_facet) continue;
    const int neighbour = j;  // CAPTURE takes no structured binding (clang 14)
    CAPTURE(neighbour);
    CHECK(o.facets.count(j));
  }
}

// Every cell against the oracle, and the partition's total measure against the domain's.
template <int D>
void check_against_oracle(const Sites<D>& s, const Domain<D>& domain, const std::string& what,
                          const std::vector<int>* group = nullptr, double loose = 1) {
  CAPTURE(what);
  CAPTURE(s.size());
  CAPTURE(domain.description());
  std::string listed;  // the sites themselves, when there are few
  for (int i = 0; i < s.size() && s.size() <= 4; ++i) {
    char text[160];
    std::snprintf(text, sizeof text, "(%.17g, %.17g, %.17g; w %.17g) ", s.x[i][0], s.x[i][1],
                  D == 3 ? s.x[i][D - 1] : 0.0, s.w[i]);
    listed += text;
  }
  CAPTURE(listed);
  PowerDiagram<D> diagram;
  diagram.compute(s.points(), s.weights(), domain);
  const auto expected = oracle_cells<D>(s.x, s.w, domain);
  const double mean_measure = domain.measure() / s.size();
  std::vector<bool> kernel_empty, oracle_empty;
  for (int i = 0; i < s.size(); ++i) {  // slivers whose emptiness rounding decides count as empty
    kernel_empty.push_back(diagram.cell(i).empty || diagram.cell(i).measure < 1e-12 * mean_measure);
    oracle_empty.push_back(expected[std::size_t(i)].empty || expected[std::size_t(i)].measure < 1e-12 * mean_measure);
  }
  std::vector<oracle::OracleCell> got, want;
  for (int i = 0; i < s.size(); ++i) {
    got.push_back(renamed(as_oracle_cell<D>(diagram.cell(i)), kernel_empty));
    want.push_back(renamed(expected[std::size_t(i)], oracle_empty));
  }
  if (group) {
    got = by_group(got, *group);
    want = by_group(want, *group);
  }
  for (std::size_t i = 0; i < got.size(); ++i) {
    CAPTURE(i);
    compare_cell<D>(got[i], want[i], mean_measure, loose);
  }
  CHECK(diagram.n_degenerate() == 0);
  CHECK(std::abs(diagram.total_measure() - domain.measure()) <= 1e-12 * domain.measure());
}

// Both with zero weights and with small random weights (which break the co-circularity).
template <int D>
void check_with_and_without_weights(Sites<D> s, const Domain<D>& domain, const std::string& what,
                                    unsigned seed, const std::vector<int>* group = nullptr,
                                    double loose = 1) {
  check_against_oracle<D>(s, domain, what + ", zero weights", group, loose);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double h2 = std::pow(domain.measure() / s.size(), 2.0 / D);
  for (double& w : s.w) w = 0.2 * h2 * u(rng);
  check_against_oracle<D>(s, domain, what + ", random weights");  // one member dominates: per cell
}

std::string scientific(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0e", v);
  return text;
}

const Domain2 kSquare = Domain2::box(Vec2(0, 0), Vec2(1, 1));
const Domain3 kCube = Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1));

std::vector<Domain2> domains2() {
  return {kSquare, disk_domain(Vec2(0.5, 0.5), 0.5, 24),
          convex_polygon_domain({Vec2(0, 0), Vec2(1, 0.1), Vec2(0.9, 1), Vec2(0.05, 0.8)})};
}
std::vector<Domain3> domains3() {
  return {kCube, ball_domain(Vec3(0.5, 0.5, 0.5), 0.5, 1),
          Domain3::convex({{Vec3(-1, 0, 0), 0}, {Vec3(0, -1, 0), 0}, {Vec3(0, 0, -1), 0}, {Vec3(1, 1, 1), 1.5}})};
}

}  // namespace

TEST_CASE("degenerate: square, rotated square and hexagonal lattices (2D)") {
  int seed = 0;
  for (const Domain2& domain : domains2()) {
    Sites<2> centred, through_boundary, decimal, rotated, hex;
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j) {
        centred.add(Vec2((i + 0.5) / 10, (j + 0.5) / 10));
        through_boundary.add(Vec2(i / 9.0, j / 9.0));  // corners and edges of the square
        decimal.add(Vec2(0.05 + 0.1 * i, 0.05 + 0.1 * j));  // 0.1 is inexact: near-co-circular
        const double c = std::cos(0.5235987755982988), sn = std::sin(0.5235987755982988);
        const Vec2 q((i - 4.5) * 0.11, (j - 4.5) * 0.11);
        rotated.add(Vec2(0.5 + c * q.x() - sn * q.y(), 0.5 + sn * q.x() + c * q.y()));
      }
    for (int r = 0; r < 12; ++r)
      for (int k = 0; k < 11; ++k) hex.add(Vec2(0.1 * k + 0.05 * (r % 2), 0.1 * std::sqrt(0.75) * r));
    check_with_and_without_weights<2>(centred, domain, "square lattice " + domain.description(), ++seed);
    check_with_and_without_weights<2>(through_boundary, domain, "square lattice through the boundary", ++seed);
    check_with_and_without_weights<2>(decimal, domain, "decimal square lattice", ++seed);
    check_with_and_without_weights<2>(rotated, domain, "rotated square lattice", ++seed);
    check_with_and_without_weights<2>(hex, domain, "hexagonal lattice", ++seed);
  }
}

TEST_CASE("degenerate: cubic, face-centred and body-centred cubic lattices (3D)") {
  int seed = 100;
  for (const Domain3& domain : domains3()) {
    Sites<3> cubic, through_boundary, fcc, bcc;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j)
        for (int k = 0; k < 5; ++k) {
          cubic.add(Vec3((i + 0.5) / 5, (j + 0.5) / 5, (k + 0.5) / 5));
          through_boundary.add(Vec3(i / 4.0, j / 4.0, k / 4.0));
        }
    // FCC: Voronoi cells are rhombic dodecahedra with vertices shared by 6 cells (and
    // 4); BCC: truncated octahedra.
    const std::array<Vec3, 4> fcc_basis{Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k) {
          for (const Vec3& b : fcc_basis) fcc.add(0.25 * (Vec3(i, j, k) + b) + Vec3::Constant(0.1));
          bcc.add(0.25 * Vec3(i, j, k) + Vec3::Constant(0.125));
          bcc.add(0.25 * (Vec3(i, j, k) + Vec3::Constant(0.5)) + Vec3::Constant(0.125));
        }
    check_with_and_without_weights<3>(cubic, domain, "cubic lattice " + domain.description(), ++seed);
    check_with_and_without_weights<3>(through_boundary, domain, "cubic lattice through the boundary", ++seed);
    check_with_and_without_weights<3>(fcc, domain, "face-centred cubic lattice", ++seed);
    check_with_and_without_weights<3>(bcc, domain, "body-centred cubic lattice", ++seed);
  }
}

TEST_CASE("degenerate: all sites on one line (2D), on one plane or one line (3D)") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  int seed = 200;
  for (const Domain2& domain : domains2()) {
    Sites<2> horizontal, diagonal, random_on_line, vertical_edge;
    for (int i = 0; i < 40; ++i) {
      horizontal.add(Vec2((i + 0.5) / 40, 0.5));
      diagonal.add(Vec2((i + 0.5) / 40, (i + 0.5) / 40));
      const double t = u(rng);
      random_on_line.add(Vec2(0.1 + 0.8 * t, 0.3 + 0.4 * t));
      vertical_edge.add(Vec2(0.0, (i + 0.5) / 40));  // on the square's left edge
    }
    check_with_and_without_weights<2>(horizontal, domain, "sites on a horizontal line", ++seed);
    check_with_and_without_weights<2>(diagonal, domain, "sites on the diagonal", ++seed);
    check_with_and_without_weights<2>(random_on_line, domain, "random sites on a sloped line", ++seed);
    check_with_and_without_weights<2>(vertical_edge, domain, "sites on the line x = 0", ++seed);
  }
  for (const Domain3& domain : domains3()) {
    Sites<3> plane, lattice_plane, sloped_plane, line;
    for (int i = 0; i < 60; ++i) {
      plane.add(Vec3(u(rng), u(rng), 0.5));
      lattice_plane.add(Vec3(((i % 8) + 0.5) / 8, ((i / 8) + 0.5) / 8, 0.5));
      const double a = u(rng), b = u(rng);
      sloped_plane.add(Vec3(0.1 + 0.8 * a, 0.1 + 0.8 * b, 0.2 + 0.3 * a + 0.3 * b));
      if (i < 30) line.add(Vec3((i + 0.5) / 30, 0.5, 0.5));
    }
    check_with_and_without_weights<3>(plane, domain, "random sites on the plane z = 0.5", ++seed);
    check_with_and_without_weights<3>(lattice_plane, domain, "a square lattice on a plane", ++seed);
    check_with_and_without_weights<3>(sloped_plane, domain, "random sites on a sloped plane", ++seed);
    check_with_and_without_weights<3>(line, domain, "sites on one line", ++seed);
  }
}

TEST_CASE("degenerate: clusters of near-duplicate sites 1e-12 apart") {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  int seed = 300;
  for (double spacing : {1e-12, 1e-9}) {
    for (const Domain2& domain : domains2()) {
      Sites<2> s;
      std::vector<int> cluster;
      for (int c = 0; c < 25; ++c) {
        const Vec2 centre(0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng));
        for (int k = 0; k < 4; ++k) s.add(centre + spacing * Vec2(g(rng), g(rng)));
        s.add(centre + Vec2(spacing, 0));  // axis-aligned offsets too
        s.add(centre);
        cluster.resize(s.x.size(), c);
      }
      check_with_and_without_weights<2>(s, domain, "2D clusters, spacing " + scientific(spacing), ++seed,
                                        &cluster);
    }
    for (const Domain3& domain : domains3()) {
      Sites<3> s;
      std::vector<int> cluster;
      for (int c = 0; c < 12; ++c) {
        const Vec3 centre(0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng), 0.2 + 0.4 * u(rng));
        for (int k = 0; k < 4; ++k) s.add(centre + spacing * Vec3(g(rng), g(rng), g(rng)));
        s.add(centre + Vec3(0, 0, spacing));
        s.add(centre);
        cluster.resize(s.x.size(), c);
      }
      // In 3D the members' nearly parallel bisectors can make a conflict zone
      // inconsistent; the clipper then widens its on-plane band up to 1e-9 of the
      // cell's radius (power_cell_3d.cpp), which bounds the error of the cluster's
      // cell: ~1e-10 of its volume, measured. Hence 1e3 times the usual tolerances.
      check_with_and_without_weights<3>(s, domain, "3D clusters, spacing " + scientific(spacing), ++seed,
                                        &cluster, 1e3);
    }
  }
  // Closer than the clippers' on-line band (1e-14 of the cell's radius), sites are
  // as good as coincident: no oracle comparison, only a valid partition.
  for (double spacing : {1e-15, 1e-16}) {
    Points<2> p2(2, 150);
    Points<3> p3(3, 72);
    for (int c = 0; c < 25; ++c) {
      const Vec2 centre(0.1 + 0.8 * u(rng), 0.1 + 0.8 * u(rng));
      for (int k = 0; k < 6; ++k) p2.col(6 * c + k) = centre + spacing * Vec2(g(rng), g(rng));
    }
    for (int c = 0; c < 12; ++c) {
      const Vec3 centre(0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng));
      for (int k = 0; k < 6; ++k) p3.col(6 * c + k) = centre + spacing * Vec3(g(rng), g(rng), g(rng));
    }
    for (const Domain2& domain : domains2()) {
      PowerDiagram2 d;
      d.compute(p2, Eigen::VectorXd(), domain);
      CHECK(std::abs(d.total_measure() - domain.measure()) <= 1e-12 * domain.measure());
    }
    for (const Domain3& domain : domains3()) {
      PowerDiagram3 d;
      d.compute(p3, Eigen::VectorXd(), domain);
      CHECK(d.n_degenerate() == 0);
      CHECK(std::abs(d.total_measure() - domain.measure()) <= 1e-12 * domain.measure());
    }
  }
  // A cluster on a lattice point: near-duplicates and co-circularity together.
  Sites<2> lattice2;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) lattice2.add(Vec2((i + 0.5) / 6, (j + 0.5) / 6));
  for (int k = 0; k < 5; ++k) lattice2.add(Vec2(0.5 / 6 + 1e-12 * k, 0.5 / 6 + 1e-12 * (k % 2)));
  std::vector<int> group2(lattice2.x.size());
  for (std::size_t i = 0; i < group2.size(); ++i) group2[i] = i < 36 ? int(i) : 0;  // the cluster joins site 0
  check_with_and_without_weights<2>(lattice2, kSquare, "cluster on a lattice", 350, &group2);
  Sites<3> lattice3;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) lattice3.add(Vec3((i + 0.5) / 4, (j + 0.5) / 4, (k + 0.5) / 4));
  for (int k = 0; k < 5; ++k) lattice3.add(Vec3(0.375 + 1e-12 * k, 0.375, 0.375 + 1e-12 * (k % 2)));
  std::vector<int> group3(lattice3.x.size());
  for (std::size_t i = 0; i < group3.size(); ++i) group3[i] = i < 64 ? int(i) : 21;  // (0.375)^3 is site 21
  check_with_and_without_weights<3>(lattice3, kCube, "cluster on a lattice", 351, &group3);
}

TEST_CASE("degenerate: sites on the domain's boundary and corners") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  {
    Sites<2> s;
    for (const Vec2& c : {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)}) s.add(c);
    for (int k = 0; k < 40; ++k) {
      const double t = u(rng);
      s.add(k % 4 == 0 ? Vec2(t, 0) : k % 4 == 1 ? Vec2(1, t) : k % 4 == 2 ? Vec2(t, 1) : Vec2(0, t));
    }
    for (int k = 0; k < 20; ++k) s.add(Vec2(u(rng), u(rng)));
    check_with_and_without_weights<2>(s, kSquare, "square: corners, edges, interior", 400);
    // Only the corners; then corners and the centre (co-circular).
    Sites<2> corners;
    for (int k = 0; k < 4; ++k) corners.add(s.x[std::size_t(k)]);
    check_with_and_without_weights<2>(corners, kSquare, "the four corners", 401);
    corners.add(Vec2(0.5, 0.5));
    check_with_and_without_weights<2>(corners, kSquare, "the four corners and the centre", 402);
  }
  {
    // The disk's polygon vertices (the same formula as disk_domain) and edge midpoints.
    const int segments = 24;
    const Domain2 disk = disk_domain(Vec2(0.5, 0.5), 0.5, segments);
    const double pi = std::acos(-1.0);
    Sites<2> s;
    for (int k = 0; k < segments; ++k) {
      const Vec2 a = Vec2(0.5, 0.5) + 0.5 * Vec2(std::cos(2 * pi * k / segments), std::sin(2 * pi * k / segments));
      const Vec2 b = Vec2(0.5, 0.5) +
                     0.5 * Vec2(std::cos(2 * pi * (k + 1) / segments), std::sin(2 * pi * (k + 1) / segments));
      s.add(a);
      s.add(0.5 * (a + b));
    }
    check_with_and_without_weights<2>(s, disk, "disk: polygon vertices and edge midpoints", 403);
    s.add(Vec2(0.5, 0.5));
    check_with_and_without_weights<2>(s, disk, "disk: boundary and centre", 404);
  }
  {
    Sites<3> s;
    for (int c = 0; c < 8; ++c) s.add(Vec3(c & 1, (c >> 1) & 1, (c >> 2) & 1));
    for (int k = 0; k < 36; ++k) {
      const double a = u(rng), b = u(rng);
      const int face = k % 6;
      Vec3 p = face < 2 ? Vec3(face % 2, a, b) : face < 4 ? Vec3(a, face % 2, b) : Vec3(a, b, face % 2);
      s.add(p);
    }
    for (int k = 0; k < 12; ++k) s.add(Vec3(u(rng), k % 2, (k / 2) % 2));  // on edges
    for (int k = 0; k < 20; ++k) s.add(Vec3(u(rng), u(rng), u(rng)));
    check_with_and_without_weights<3>(s, kCube, "cube: corners, edges, faces, interior", 405);
    Sites<3> corners;
    for (int k = 0; k < 8; ++k) corners.add(s.x[std::size_t(k)]);
    check_with_and_without_weights<3>(corners, kCube, "the eight corners", 406);
    corners.add(Vec3(0.5, 0.5, 0.5));
    check_with_and_without_weights<3>(corners, kCube, "the eight corners and the centre", 407);
  }
  {
    // The ball's polyhedron: sites at its vertices (where the faces meet).
    const Domain3 ball = ball_domain(Vec3(0.5, 0.5, 0.5), 0.5, 1);
    PowerDiagram3 one;
    Points<3> centre(3, 1);
    centre << 0.5, 0.5, 0.5;
    one.compute(centre, Eigen::VectorXd(), ball);
    Sites<3> s;
    const CellView<3> cell = one.cell(0);
    // One site per geometric vertex: the cell lists a vertex once per dual triangle,
    // copies that differ by rounding (1e-16), which would be a cluster below both
    // implementations' tolerance bands.
    for (int v = 0; v < cell.vertex_count; ++v) {
      bool seen = false;
      for (const Vec3& q : s.x) seen = seen || (q - cell.vertex[v]).norm() < 1e-9;
      if (!seen) s.add(cell.vertex[v]);
    }
    s.add(Vec3(0.5, 0.5, 0.5));
    check_with_and_without_weights<3>(s, ball, "ball: polyhedron vertices and centre", 408);
  }
}

TEST_CASE("degenerate: weights spread over 1e6") {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 6; ++trial) {
    const bool log_spread = trial % 2 == 0;
    const bool large_offset = trial >= 4;  // all weights near 1e6: w_i - w_j cancels
    Sites<2> s2;
    const double h2 = 1.0 / 150;
    for (int i = 0; i < 150; ++i) {
      const double scale = log_spread ? std::pow(10.0, -6 + 6 * u(rng)) : 1e-6 + u(rng);
      s2.add(Vec2(u(rng), u(rng)), (large_offset ? 1e6 : 0.0) + h2 * (large_offset ? 0.3 * u(rng) : scale));
    }
    for (const Domain2& domain : domains2()) check_against_oracle<2>(s2, domain, "2D spread weights " + std::to_string(trial));
    Sites<3> s3;
    const double h2_3 = std::pow(1.0 / 100, 2.0 / 3);
    for (int i = 0; i < 100; ++i) {
      const double scale = log_spread ? std::pow(10.0, -6 + 6 * u(rng)) : 1e-6 + u(rng);
      s3.add(Vec3(u(rng), u(rng), u(rng)), (large_offset ? 1e6 : 0.0) + h2_3 * (large_offset ? 0.3 * u(rng) : scale));
    }
    for (const Domain3& domain : domains3()) check_against_oracle<3>(s3, domain, "3D spread weights " + std::to_string(trial));
  }
  // Weights from -1e3 to 1e3 times h^2: almost every cell is hidden; some sites outside the domain.
  Sites<2> wild2;
  for (int i = 0; i < 100; ++i)
    wild2.add(Vec2(1.4 * u(rng) - 0.2, 1.4 * u(rng) - 0.2), (2 * u(rng) - 1) * std::pow(10.0, 3 * u(rng)) / 100);
  check_against_oracle<2>(wild2, kSquare, "2D weights of both signs over 1e6");
  Sites<3> wild3;
  for (int i = 0; i < 80; ++i)
    wild3.add(Vec3(1.4 * u(rng) - 0.2, 1.4 * u(rng) - 0.2, 1.4 * u(rng) - 0.2),
              (2 * u(rng) - 1) * std::pow(10.0, 3 * u(rng)) / 20);
  check_against_oracle<3>(wild3, kCube, "3D weights of both signs over 1e6");
}

TEST_CASE("degenerate: one site, two sites") {
  for (const Domain2& domain : domains2()) {
    for (const Vec2& p : {Vec2(0.5, 0.5), Vec2(0, 0), Vec2(1, 1), Vec2(3, -2), Vec2(0.999, 0.001)}) {
      Sites<2> one;
      one.add(p, 0.7);
      check_against_oracle<2>(one, domain, "one site");
    }
    const std::vector<std::array<double, 6>> pairs{
        {0.25, 0.5, 0, 0.75, 0.5, 0},    // bisector x = 0.5
        {0, 0, 0, 1, 1, 0},              // opposite corners: the bisector through two corners
        {0.3, 0.3, 0, 0.3, 0.3, 0.1},    // coincident, the heavier wins
        {0.3, 0.3, 0.1, 0.3, 0.3, 0.1},  // coincident, equal: the lower index wins
        {0.2, 0.5, 0, 0.8, 0.5, 10},     // the second hides the first
        {0.2, 0.5, 0, 0.8, 0.5, 0.36},   // bisector through the first site
        {-1, 0.5, 0, 2, 0.5, 0},         // both outside
        {0.5, 0.5, 0, 0.5 + 1e-12, 0.5, 0},
        {0.5, 0.5, 0, 0.5, 0.5, 1e-300}};
    for (const auto& q : pairs) {
      Sites<2> two;
      two.add(Vec2(q[0], q[1]), q[2]);
      two.add(Vec2(q[3], q[4]), q[5]);
      check_against_oracle<2>(two, domain, "two sites");
    }
  }
  for (const Domain3& domain : domains3()) {
    for (const Vec3& p : {Vec3(0.5, 0.5, 0.5), Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(3, -2, 0.5)}) {
      Sites<3> one;
      one.add(p, -0.3);
      check_against_oracle<3>(one, domain, "one site");
    }
    const std::vector<std::array<double, 8>> pairs{
        {0.25, 0.5, 0.5, 0, 0.75, 0.5, 0.5, 0},
        {0, 0, 0, 0, 1, 1, 1, 0},
        {0.3, 0.3, 0.3, 0, 0.3, 0.3, 0.3, 0.1},
        {0.3, 0.3, 0.3, 0.1, 0.3, 0.3, 0.3, 0.1},
        {0.2, 0.5, 0.5, 0, 0.8, 0.5, 0.5, 10},
        {-1, 0.5, 0.5, 0, 2, 0.5, 0.5, 0},
        {0.5, 0.5, 0.5, 0, 0.5, 0.5, 0.5 + 1e-12, 0}};
    for (const auto& q : pairs) {
      Sites<3> two;
      two.add(Vec3(q[0], q[1], q[2]), q[3]);
      two.add(Vec3(q[4], q[5], q[6]), q[7]);
      check_against_oracle<3>(two, domain, "two sites");
    }
  }
}

namespace {

// Conservation, no empty cell (distinct sites inside the domain, zero weights: each
// cell contains its site), and `spots` cells against the oracle run on the sites near
// that cell only: within max(3 R, 6 h) of the site, R the cell's radius as built.
template <int D>
void check_slab(int n, const Box<D>& slab, int spots, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points<D> sites(D, n);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) sites(a, i) = slab.lo[a] + (slab.hi[a] - slab.lo[a]) * u(rng);
  const Domain<D> domain = Domain<D>::box(slab.lo, slab.hi);
  PowerDiagram<D> diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain);
  CHECK(diagram.n_empty() == 0);
  CHECK(diagram.n_degenerate() == 0);
  CHECK(std::abs(diagram.total_measure() - domain.measure()) <= 1e-10 * domain.measure());
  const double mean_measure = domain.measure() / n;
  const double h = std::pow(mean_measure, 1.0 / D);
  for (int spot = 0; spot < spots; ++spot) {
    const int i = int(rng() % std::uint64_t(n));
    CAPTURE(i);
    const CellView<D> cell = diagram.cell(i);
    double radius = 0;
    for (int v = 0; v < cell.vertex_count; ++v) radius = std::max(radius, (cell.vertex[v] - sites.col(i)).norm());
    const double reach = std::max(3 * radius, 6 * h);
    std::vector<Vec<D>> near{sites.col(i)};
    std::vector<int> id{i};
    for (int j = 0; j < n; ++j)
      if (j != i && (sites.col(j) - sites.col(i)).norm() <= reach) {
        near.push_back(sites.col(j));
        id.push_back(j);
      }
    const auto local = oracle_cells<D>(near, std::vector<double>(near.size(), 0.0), domain);
    oracle::OracleCell expected = local.front();
    std::map<int, double> by_site;  // local indices -> site ids
    for (const auto& [j, m] : expected.facets) by_site[j < 0 ? j : id[std::size_t(j)]] = m;
    expected.facets = by_site;
    CHECK_FALSE(cell.degenerate);
    compare_cell<D>(as_oracle_cell<D>(cell), expected, mean_measure);
  }
}

}  // namespace

TEST_CASE("degenerate: 1e6 sites in a thin slab (1e5 under sanitizers)") {
  const int n = kSanitized ? 100000 : 1000000;
  // 3D: [0,1] x [0,1] x [0, 0.004], about two cells thick; 2D: n / 4 sites in a strip 250 x 1.
  check_slab<3>(n, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 0.004)}, 25, 61);
  check_slab<2>(n / 4, Box<2>{Vec2(0, 0), Vec2(250, 1)}, 25, 62);
}
