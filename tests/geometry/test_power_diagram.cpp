// Longer than most files: the diagram's suite (oracle, lattices, threads, restricted cells).
// The kernel against the brute-force oracle (tests/oracle), conservation laws,
// facet symmetry, thread independence and input validation.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "opd/domain_spec.h"
#include "opd/mesh_reader.h"
#include "opd/polygon_reader.h"
#include "opd/power_diagram.h"
#include "oracle/brute_force_cells.h"
#include "test_support.h"

using namespace opd;

namespace {

template <int D>
using Config = WeightedSites<D>;

// Facets smaller than this fraction of a typical facet are rounding artefacts of
// degenerate (co-circular / co-spherical) configurations: they may or may not
// appear, in either implementation.
constexpr double kTinyFacet = 1e-9;

template <int D>
std::vector<oracle::OracleCell> run_oracle(const Config<D>& c, const Domain<D>& domain) {
  const ConvexPiece<D>& piece = domain.pieces().front();
  std::vector<double> w(c.positions.cols(), 0.0);
  for (int i = 0; i < int(w.size()); ++i) w[i] = c.weights.size() ? c.weights[i] : 0.0;
  if (domain.pieces().size() > 1) {  // restricted: every site in every piece, no index
    if constexpr (D == 2) {
      std::vector<Eigen::Vector2d> s;
      for (int i = 0; i < c.positions.cols(); ++i) s.push_back(c.positions.col(i));
      std::vector<oracle::OraclePiece2> pieces;
      for (const ConvexPiece<2>& p : domain.pieces()) {
        oracle::OraclePiece2 o{oracle::box_halfplanes_2d(p.box.lo, p.box.hi), p.box.lo, p.box.hi};
        for (const auto& h : p.halfspaces) o.halfplanes.emplace_back(h.normal.x(), h.normal.y(), h.offset);
        pieces.push_back(o);
      }
      return oracle::brute_force_restricted_cells_2d(s, w, pieces);
    } else {
      std::vector<Eigen::Vector3d> s;
      for (int i = 0; i < c.positions.cols(); ++i) s.push_back(c.positions.col(i));
      std::vector<oracle::OraclePiece3> pieces;
      for (const ConvexPiece<3>& p : domain.pieces()) {
        oracle::OraclePiece3 o{oracle::box_halfspaces_3d(p.box.lo, p.box.hi), p.box.lo, p.box.hi};
        for (const auto& h : p.halfspaces) o.halfspaces.emplace_back(h.normal.x(), h.normal.y(), h.normal.z(), h.offset);
        pieces.push_back(o);
      }
      return oracle::brute_force_restricted_cells_3d(s, w, pieces);
    }
  }
  if constexpr (D == 2) {
    std::vector<Eigen::Vector2d> s;
    for (int i = 0; i < c.positions.cols(); ++i) s.push_back(c.positions.col(i));
    auto hp = oracle::box_halfplanes_2d(piece.box.lo, piece.box.hi);
    for (const auto& h : piece.halfspaces) hp.emplace_back(h.normal.x(), h.normal.y(), h.offset);
    return oracle::brute_force_cells_2d(s, w, hp, piece.box.lo, piece.box.hi);
  } else {
    std::vector<Eigen::Vector3d> s;
    for (int i = 0; i < c.positions.cols(); ++i) s.push_back(c.positions.col(i));
    auto hs = oracle::box_halfspaces_3d(piece.box.lo, piece.box.hi);
    for (const auto& h : piece.halfspaces)
      hs.emplace_back(h.normal.x(), h.normal.y(), h.normal.z(), h.offset);
    return oracle::brute_force_cells_3d(s, w, hs, piece.box.lo, piece.box.hi);
  }
}

// Neighbour id -> facet measure, facets of one neighbour summed.
template <int D>
std::map<int, double> facets_of(const CellView<D>& c) {
  std::map<int, double> m;
  for (int f = 0; f < c.facet_count; ++f) m[c.facet[f].neighbor] += c.facet[f].measure;
  return m;
}

// `reused`: a diagram that already holds other cells (compute() then starts
// each cell from its old neighbours); a fresh one if null. `slack` scales the
// rounding tolerances, for inputs whose conditioning is known to be worse.
template <int D>
void compare_with_oracle(const Config<D>& c, const Domain<D>& domain, const std::string& what,
                         PowerDiagram<D>* reused = nullptr, double slack = 1) {
  CAPTURE(what);
  PowerDiagram<D> fresh;
  PowerDiagram<D>& diagram = reused ? *reused : fresh;
  diagram.compute(c.positions, c.weights, domain);
  const auto expected = run_oracle<D>(c, domain);
  const int n = int(c.positions.cols());
  const double mean_measure = domain.measure() / n;
  const double typical_facet = std::pow(mean_measure, (D - 1.0) / D);
  double total = 0;
  for (int i = 0; i < n; ++i) {
    CAPTURE(i);
    const CellView<D> cell = diagram.cell(i);
    const auto& o = expected[i];
    total += cell.measure;
    // A cell of measure ~1e-13 of the mean is a sliver whose emptiness rounding decides.
    if (cell.empty != o.empty) {
      CHECK(std::max(cell.measure, o.measure) < slack * 1e-12 * mean_measure);
      continue;
    }
    CHECK(std::abs(cell.measure - o.measure) <= slack * 1e-12 * std::max(o.measure, 1e-3 * mean_measure));
    if (o.empty) continue;
    for (int a = 0; a < D; ++a)
      CHECK(std::abs(cell.centroid[a] - o.centroid[a]) <=
            slack * 1e-9 * std::pow(mean_measure, 1.0 / D) * std::max(1.0, mean_measure / o.measure));
    const auto got = facets_of<D>(cell);
    // On a non-convex domain the oracle's key -1 also holds the interfaces
    // between pieces; only neighbour facets are comparable.
    const bool neighbours_only = !domain.is_convex();
    for (const auto& [j, m] : o.facets) {
      if (m < kTinyFacet * typical_facet || (neighbours_only && j < 0)) continue;
      const int neighbour = j;  // CAPTURE takes no structured binding (clang 14)
      CAPTURE(neighbour);
      REQUIRE(got.count(j));
      CHECK(std::abs(got.at(j) - m) <= slack * 1e-9 * std::max(m, typical_facet * 1e-3));
    }
    for (const auto& [j, m] : got) {
      if (m < kTinyFacet * typical_facet || (neighbours_only && j < 0)) continue;
      const int neighbour = j;  // CAPTURE takes no structured binding (clang 14)
      CAPTURE(neighbour);
      CHECK(o.facets.count(j));
    }
  }
  CHECK(std::abs(total - domain.measure()) <= slack * 1e-12 * domain.measure());
}

template <int D>
Config<D> random_config(std::mt19937_64& rng, int n, const Box<D>& box, double weight_spread,
                        double outside = 0) {
  std::uniform_real_distribution<double> u(0, 1);
  Config<D> c{Points<D>(D, n), Eigen::VectorXd(n)};
  const Vec<D> extent = box.hi - box.lo;
  const double h = std::pow(box.measure() / n, 1.0 / D);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < D; ++a)
      c.positions(a, i) = box.lo[a] + extent[a] * ((1 + 2 * outside) * u(rng) - outside);
    c.weights[i] = weight_spread * h * h * u(rng);
  }
  return c;
}

template <int D>
std::vector<Domain<D>> test_domains();
template <>
std::vector<Domain2> test_domains<2>() {
  return {Domain2::box(Vec2(0, 0), Vec2(1, 1)), Domain2::box(Vec2(-1, -2), Vec2(3, 0.5)),
          convex_polygon_domain({Vec2(0, 0), Vec2(2, 0.2), Vec2(1.6, 1.4), Vec2(0.3, 1.1)}),
          disk_domain(Vec2(0.5, 0.5), 0.5, 24)};
}
template <>
std::vector<Domain3> test_domains<3>() {
  return {Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), Domain3::box(Vec3(-1, 0, 0), Vec3(1, 0.5, 2)),
          ball_domain(Vec3(0.5, 0.5, 0.5), 0.5, 1),
          Domain3::convex({{Vec3(-1, 0, 0), 0}, {Vec3(0, -1, 0), 0}, {Vec3(0, 0, -1), 0},
                           {Vec3(1, 1, 1), 1}})};
}

template <int D>
void random_suite(int configurations, int max_sites) {
  std::mt19937_64 rng(42 + D);
  const auto domains = test_domains<D>();
  for (int k = 0; k < configurations; ++k) {
    const Domain<D>& domain = domains[k % domains.size()];
    const int n = 1 + int(rng() % max_sites);
    const double spread = std::array<double, 4>{0.0, 0.3, 3.0, 30.0}[(k / domains.size()) % 4];
    const double outside = k % 7 == 0 ? 0.2 : 0.0;
    const Config<D> c = random_config<D>(rng, n, domain.bounding_box(), spread, outside);
    compare_with_oracle<D>(c, domain,
                           "config " + std::to_string(k) + " n=" + std::to_string(n) +
                               " spread=" + std::to_string(spread));
  }
}

template <int D>
Config<D> lattice(int per_axis, double spacing, const Vec<D>& origin) {
  int n = 1;
  for (int a = 0; a < D; ++a) n *= per_axis;
  Config<D> c{Points<D>(D, n), Eigen::VectorXd::Zero(n)};
  for (int i = 0; i < n; ++i) {
    int r = i;
    for (int a = 0; a < D; ++a) {
      c.positions(a, i) = origin[a] + spacing * (r % per_axis);
      r /= per_axis;
    }
  }
  return c;
}

}  // namespace

TEST_CASE("2D cells match the brute-force oracle on random configurations") { random_suite<2>(240, 60); }
TEST_CASE("3D cells match the brute-force oracle on random configurations") { random_suite<3>(160, 40); }

// compute() clips each cell first by its neighbours in the diagram's previous
// cells. Those may belong to nearby sites (an optimizer's step), to unrelated
// ones, or to more sites than there are now: the cells must not depend on it.
template <int D>
void reused_suite(const Domain<D>& domain, int rounds) {
  std::mt19937_64 rng(7 + D);
  std::normal_distribution<double> jitter(0, 1);
  PowerDiagram<D> diagram;
  for (int round = 0; round < rounds; ++round) {
    CAPTURE(round);
    const int n = 10 + int(rng() % 60);
    const double spread = std::array<double, 3>{0.0, 0.5, 3.0}[round % 3];
    Config<D> c = random_config<D>(rng, n, domain.bounding_box(), spread, 0.05);
    compare_with_oracle<D>(c, domain, "unrelated hints", &diagram);
    compare_with_oracle<D>(c, domain, "the same sites again", &diagram);
    const double h = std::pow(domain.measure() / n, 1.0 / D);
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < D; ++a) c.positions(a, i) += 0.2 * h * jitter(rng);
      c.weights[i] += 0.1 * spread * h * h * jitter(rng);
    }
    compare_with_oracle<D>(c, domain, "sites moved a little", &diagram);
  }
}

TEST_CASE("a reused diagram (cells started from the previous neighbours) matches the oracle") {
  for (const Domain2& domain : test_domains<2>()) reused_suite<2>(domain, 12);
  for (const Domain3& domain : test_domains<3>()) reused_suite<3>(domain, 6);
  reused_suite<2>(polygon_file_domain(std::string(OPD_TEST_DATA) + "/l_shape.polygon"), 8);
}

TEST_CASE("regular lattices (co-circular / co-spherical sites) match the oracle") {
  compare_with_oracle<2>(lattice<2>(8, 0.125, Vec2(0.0625, 0.0625)), Domain2::box(Vec2(0, 0), Vec2(1, 1)),
                         "square lattice");
  compare_with_oracle<2>(lattice<2>(7, 0.15, Vec2(0.05, 0.05)), Domain2::box(Vec2(0, 0), Vec2(1, 1)),
                         "lattice on a shifted box");
  compare_with_oracle<3>(lattice<3>(5, 0.2, Vec3(0.1, 0.1, 0.1)), Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)),
                         "cubic lattice");
  // Hexagonal lattice: every Voronoi vertex is shared by three cells, and the box cuts through rows.
  Config<2> hex{Points<2>(2, 64), Eigen::VectorXd::Zero(64)};
  for (int i = 0; i < 64; ++i)
    hex.positions.col(i) = Vec2(0.1 + 0.12 * (i % 8) + 0.06 * ((i / 8) % 2), 0.05 + 0.12 * std::sqrt(0.75) * (i / 8));
  compare_with_oracle<2>(hex, Domain2::box(Vec2(0, 0), Vec2(1, 1)), "hexagonal lattice");
}

TEST_CASE("duplicate sites: the heavier, then the lower index, keeps the cell") {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 20; ++k) {
    Config<2> c2 = random_config<2>(rng, 30, Box<2>{Vec2(0, 0), Vec2(1, 1)}, k % 2 ? 0.5 : 0.0);
    Config<3> c3 = random_config<3>(rng, 30, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, k % 2 ? 0.5 : 0.0);
    for (int d = 0; d < 8; ++d) {
      c2.positions.col(29 - d) = c2.positions.col(d);
      c3.positions.col(29 - d) = c3.positions.col(d);
      if (d % 2) c2.weights[29 - d] = c2.weights[d], c3.weights[29 - d] = c3.weights[d];
    }
    compare_with_oracle<2>(c2, Domain2::box(Vec2(0, 0), Vec2(1, 1)), "2D duplicates");
    compare_with_oracle<3>(c3, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D duplicates");
  }
  Config<2> pair{Points<2>(2, 2), Eigen::VectorXd::Zero(2)};
  pair.positions << 0.3, 0.3, 0.4, 0.4;
  PowerDiagram2 d;
  d.compute(pair.positions, pair.weights, Domain2::box(Vec2(0, 0), Vec2(1, 1)));
  CHECK(!d.cell(0).empty);
  CHECK(d.cell(1).empty);
  CHECK(d.cell(0).measure == doctest::Approx(1.0));
}

TEST_CASE("strongly spread weights empty cells, and the result still partitions the domain") {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 10; ++k) {
    Config<2> c2 = random_config<2>(rng, 200, Box<2>{Vec2(0, 0), Vec2(1, 1)}, 100.0);
    Config<3> c3 = random_config<3>(rng, 120, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, 100.0);
    PowerDiagram2 d2;
    d2.compute(c2.positions, c2.weights, Domain2::box(Vec2(0, 0), Vec2(1, 1)));
    PowerDiagram3 d3;
    d3.compute(c3.positions, c3.weights, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
    CHECK(d2.n_empty() > 0);
    CHECK(d3.n_empty() > 0);
    compare_with_oracle<2>(c2, Domain2::box(Vec2(0, 0), Vec2(1, 1)), "2D spread weights");
    compare_with_oracle<3>(c3, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D spread weights");
  }
}

template <int D>
void check_conservation_and_symmetry(const Points<D>& sites, const Eigen::VectorXd& weights,
                                     const Domain<D>& domain, double expected_measure) {
  PowerDiagram<D> d;
  d.compute(sites, weights, domain);
  CHECK(std::abs(d.total_measure() - expected_measure) <= 1e-12 * expected_measure);
  const double typical_facet = std::pow(expected_measure / sites.cols(), (D - 1.0) / D);
  for (int i = 0; i < d.size(); ++i) {
    const auto fi = facets_of<D>(d.cell(i));
    for (const auto& [j, m] : fi) {
      if (j == kDomainBoundary) continue;
      const auto fj = facets_of<D>(d.cell(j));
      const double back = fj.count(i) ? fj.at(i) : 0.0;
      CHECK(std::abs(back - m) <= 1e-9 * typical_facet);
    }
  }
}

TEST_CASE("measures sum to the domain's closed-form measure, shared facets are symmetric") {
  std::mt19937_64 rng(5);
  const double pi = std::acos(-1.0);
  for (int n : {1, 2, 17, 500, 3000}) {
    const Config<2> c = random_config<2>(rng, n, Box<2>{Vec2(-1, -1), Vec2(1, 1)}, 0.2);
    check_conservation_and_symmetry<2>(c.positions, c.weights, Domain2::box(Vec2(-1, -1), Vec2(1, 1)), 4.0);
    const int segments = 40;
    check_conservation_and_symmetry<2>(c.positions, c.weights, disk_domain(Vec2(0, 0), 1.0, segments),
                                       0.5 * segments * std::sin(2 * pi / segments));
    // A triangle given by its vertices, clockwise.
    check_conservation_and_symmetry<2>(c.positions, c.weights,
                                       convex_polygon_domain({Vec2(-1, -1), Vec2(0, 1), Vec2(1, -1)}), 2.0);
    const Config<3> c3 = random_config<3>(rng, n, Box<3>{Vec3(-1, -1, -1), Vec3(1, 1, 1)}, 0.2);
    check_conservation_and_symmetry<3>(c3.positions, c3.weights,
                                       Domain3::box(Vec3(-1, -1, -1), Vec3(1, 1, 1)), 8.0);
    // Icosahedron of circumradius 1: edge a = 4 / sqrt(10 + 2 sqrt 5), volume 5/12 (3 + sqrt 5) a^3.
    const double a = 4 / std::sqrt(10 + 2 * std::sqrt(5.0));
    check_conservation_and_symmetry<3>(c3.positions, c3.weights, ball_domain(Vec3(0, 0, 0), 1.0, 0),
                                       5.0 / 12.0 * (3 + std::sqrt(5.0)) * a * a * a);
    // Tetrahedron x, y, z >= 0, x + y + z <= 1 (volume 1/6), as half-spaces.
    check_conservation_and_symmetry<3>(
        c3.positions, c3.weights,
        Domain3::convex({{Vec3(-1, 0, 0), 0}, {Vec3(0, -1, 0), 0}, {Vec3(0, 0, -1), 0}, {Vec3(1, 1, 1), 1}}),
        1.0 / 6.0);
  }
}

TEST_CASE("3D facet loops are outward oriented and close the cell") {
  std::mt19937_64 rng(3);
  const Config<3> c = random_config<3>(rng, 300, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, 0.3);
  PowerDiagram3 d;
  d.compute(c.positions, c.weights, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)));
  for (int i = 0; i < d.size(); ++i) {
    const CellView<3> cell = d.cell(i);
    if (cell.empty) continue;
    Vec3 closure = Vec3::Zero();
    for (int f = 0; f < cell.facet_count; ++f) {
      const Facet& facet = cell.facet[f];
      Vec3 area_vector = Vec3::Zero();
      for (int k = 0; k < facet.size; ++k)
        area_vector += cell.vertex[cell.loop[facet.first + k]].cross(
            cell.vertex[cell.loop[facet.first + (k + 1) % facet.size]]);
      area_vector *= 0.5;
      closure += area_vector;
      CHECK(area_vector.norm() == doctest::Approx(facet.measure).epsilon(1e-9));
      // Outward: the facet's centre minus the cell centroid points along its normal.
      Vec3 centre = Vec3::Zero();
      for (int k = 0; k < facet.size; ++k) centre += cell.vertex[cell.loop[facet.first + k]];
      centre /= facet.size;
      if (facet.measure > 1e-12) CHECK(area_vector.dot(centre - cell.centroid) > 0);
    }
    CHECK(closure.norm() <= 1e-12);  // a closed surface has zero total area vector
    // Vertex 0, the quadrature's apex, lies on the facets holding the most
    // triangles: they need no tetrahedra.
    std::vector<int> triangles(cell.vertex_count, 0);
    for (int f = 0; f < cell.facet_count; ++f)
      for (int k = 0; k < cell.facet[f].size; ++k) triangles[cell.loop[cell.facet[f].first + k]] += cell.facet[f].size - 2;
    CHECK(triangles[0] == *std::max_element(triangles.begin(), triangles.end()));
  }
}

template <int D>
void check_threads_identical(int n) {
  std::mt19937_64 rng(9);
  Box<D> box{Vec<D>::Zero(), Vec<D>::Ones()};
  const Config<D> c = random_config<D>(rng, n, box, 0.3);
  PowerDiagram<D> one, two;
  one.compute(c.positions, c.weights, Domain<D>::box(box.lo, box.hi), DiagramOptions{1});
  two.compute(c.positions, c.weights, Domain<D>::box(box.lo, box.hi), DiagramOptions{2});
  for (int i = 0; i < n; ++i) {
    const CellView<D> a = one.cell(i), b = two.cell(i);
    REQUIRE(a.vertex_count == b.vertex_count);
    REQUIRE(a.facet_count == b.facet_count);
    CHECK(a.measure == b.measure);  // bit for bit
    for (int v = 0; v < a.vertex_count; ++v) CHECK((a.vertex[v] - b.vertex[v]).cwiseAbs().maxCoeff() == 0);
    for (int f = 0; f < a.facet_count; ++f) {
      CHECK(a.facet[f].neighbor == b.facet[f].neighbor);
      CHECK(a.facet[f].measure == b.facet[f].measure);
    }
  }
  CHECK(one.total_measure() == two.total_measure());
}

// The grid only says where to look for candidates: any resolution gives the
// same cells (neighbours, measures up to rounding), and the default (0) is
// one of them. Against an independent build, not against a stored answer.
template <int D>
void check_resolution_changes_rounding_only(int n) {
  std::mt19937_64 rng(21);
  Box<D> box{Vec<D>::Zero(), Vec<D>::Ones()};
  const Config<D> c = random_config<D>(rng, n, box, 0.3);
  const Domain<D> domain = Domain<D>::box(box.lo, box.hi);
  PowerDiagram<D> reference;
  reference.compute(c.positions, c.weights, domain, DiagramOptions{1, 1.0});
  for (const double per_bucket : {0.0, 2.0, 4.0, 9.0}) {
    PowerDiagram<D> other;
    other.compute(c.positions, c.weights, domain, DiagramOptions{1, per_bucket});
    for (int i = 0; i < n; ++i) {
      const CellView<D> a = reference.cell(i), b = other.cell(i);
      REQUIRE(a.empty == b.empty);
      CHECK(std::abs(a.measure - b.measure) <= 1e-12 * std::max(a.measure, 1e-300));
      std::vector<int> na, nb;
      for (int f = 0; f < a.facet_count; ++f) na.push_back(a.facet[f].neighbor);
      for (int f = 0; f < b.facet_count; ++f) nb.push_back(b.facet[f].neighbor);
      std::sort(na.begin(), na.end());
      std::sort(nb.begin(), nb.end());
      CHECK(na == nb);
    }
  }
}

TEST_CASE("the grid's resolution changes the cells' rounding only") {
  check_resolution_changes_rounding_only<2>(3000);
  check_resolution_changes_rounding_only<3>(2000);
}

TEST_CASE("1 and 2 threads give identical diagrams" * doctest::skip(!opd::test::kOpenMP)) {
  check_threads_identical<2>(20000);
  check_threads_identical<3>(5000);
}

// Sites far from their cells: the affine image v = A q + b of a power diagram
// of sites p_i, weights omega_i, is the power diagram of the sites
// x_i = b + A^-T p_i with weights w_i = |A^-T p_i|^2 - |p_i|^2 + omega_i (the
// quadratic form common to all cells is replaced by |v - b|^2). A stretching A
// squashes the sites: with A = diag(1, 20) they span 1/20 of the height, the
// cells 20 times it (an anisotropic optimizer's result, whose sites are exact
// generators of cells they lie nowhere near). The oracle decides the cells.
template <int D>
Config<D> affine_image(const Config<D>& original, const Eigen::Matrix<double, D, D>& a, const Vec<D>& b) {
  const Eigen::Matrix<double, D, D> a_inv_t = a.inverse().transpose();
  Config<D> c{Points<D>(D, original.positions.cols()), Eigen::VectorXd(original.positions.cols())};
  for (int i = 0; i < int(c.positions.cols()); ++i) {
    const Vec<D> p = original.positions.col(i), y = a_inv_t * p;
    c.positions.col(i) = b + y;
    c.weights[i] = y.squaredNorm() - p.squaredNorm() + (original.weights.size() ? original.weights[i] : 0.0);
  }
  return c;
}

template <int D>
Eigen::Matrix<double, D, D> stretch(double factor, double angle) {
  Eigen::Matrix<double, D, D> a = Eigen::Matrix<double, D, D>::Identity();
  a(D - 1, D - 1) = factor;
  Eigen::Matrix<double, D, D> r = Eigen::Matrix<double, D, D>::Identity();
  r(0, 0) = r(D - 1, D - 1) = std::cos(angle);
  r(0, D - 1) = -std::sin(angle);
  r(D - 1, 0) = std::sin(angle);
  return r * a;
}

TEST_CASE("sites far outside their cells (squashed generators of stretched diagrams) match the oracle") {
  std::mt19937_64 rng(31);
  for (double factor : {20.0, 200.0}) {
    for (double angle : {0.0, 0.3}) {
      const std::string what = "stretch " + std::to_string(factor) + " angle " + std::to_string(angle);
      // A lattice (co-circular sites) and random weighted sites in the unit square / cube.
      const Config<2> lattice2 = lattice<2>(14, 1.0 / 14, Vec2(0.5 / 14, 0.5 / 14));
      const Config<2> random2 = random_config<2>(rng, 300, Box<2>{Vec2(0, 0), Vec2(1, 1)}, 0.3);
      const Config<3> lattice3 = lattice<3>(5, 0.2, Vec3(0.1, 0.1, 0.1));
      const Config<3> random3 = random_config<3>(rng, 150, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, 0.3);
      const auto a2 = stretch<2>(factor, angle);
      const auto a3 = stretch<3>(factor, angle);
      const Vec2 b2(0.3, -0.2);
      const Vec3 b3(0.3, -0.2, 0.1);
      // The image of the unit square: a parallelogram (a box when angle = 0).
      std::vector<Vec2> corners;
      for (const Vec2& q : {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}) corners.push_back(a2 * q + b2);
      const Domain2 image2 = convex_polygon_domain(corners);
      std::vector<HalfSpace<3>> faces;
      const Eigen::Matrix3d a3_inv_t = a3.inverse().transpose();
      for (int axis = 0; axis < 3; ++axis) {
        // q_axis >= 0 and q_axis <= 1 for q = A^-1 (v - b): rows of A^-1.
        const Vec3 row = a3_inv_t.col(axis);
        faces.push_back({-row / row.norm(), -row.dot(b3) / row.norm()});
        faces.push_back({row / row.norm(), (1 + row.dot(b3)) / row.norm()});
      }
      const Domain3 image3 = Domain3::convex(faces);
      // Both the kernel and the oracle round the sites' coordinates, which
      // the stretch amplifies in the cells: rounding tolerances 10x wider
      // for the largest (errors up to 1.6x the default were seen).
      const double slack = factor > 100 ? 10 : 1;
      compare_with_oracle<2>(affine_image<2>(lattice2, a2, b2), image2, what + ", 2D lattice", nullptr, slack);
      compare_with_oracle<2>(affine_image<2>(random2, a2, b2), image2, what + ", 2D random", nullptr, slack);
      compare_with_oracle<3>(affine_image<3>(lattice3, a3, b3), image3, what + ", 3D lattice", nullptr, slack);
      compare_with_oracle<3>(affine_image<3>(random3, a3, b3), image3, what + ", 3D random", nullptr, slack);
      // The same sites in a box around the image: cells that the image's own
      // boundary does not bound.
      compare_with_oracle<2>(affine_image<2>(random2, a2, b2), Domain2::box(image2.bounding_box().lo, image2.bounding_box().hi),
                             what + ", 2D random in a box", nullptr, slack);
      compare_with_oracle<3>(affine_image<3>(random3, a3, b3), Domain3::box(image3.bounding_box().lo, image3.bounding_box().hi),
                             what + ", 3D random in a box", nullptr, slack);
    }
  }
  // The closed form on an axis-aligned lattice: every cell is the lattice
  // square stretched, area factor / 14^2, though its site lies far away.
  const Config<2> squashed = affine_image<2>(lattice<2>(14, 1.0 / 14, Vec2(0.5 / 14, 0.5 / 14)), stretch<2>(200, 0), Vec2(0, 0));
  PowerDiagram2 d;
  d.compute(squashed.positions, squashed.weights, Domain2::box(Vec2(0, 0), Vec2(1, 200)));
  int far = 0;
  for (int i = 0; i < d.size(); ++i) {
    CHECK(d.cell(i).measure == doctest::Approx(200.0 / 196).epsilon(1e-12));
    far += std::abs(d.cell(i).centroid.y() - squashed.positions(1, i)) > 1;
  }
  CHECK(far > 150);  // most sites lie far outside their cells
}

TEST_CASE("weights spread over 1e6 h^2 match the oracle") {
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 4; ++trial) {
    const bool log_spread = trial % 2 == 0;
    Config<2> c2 = random_config<2>(rng, 400, Box<2>{Vec2(0, 0), Vec2(1, 1)}, 0.0);
    Config<3> c3 = random_config<3>(rng, 200, Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, 0.0);
    const double h2_2 = 1.0 / 400, h2_3 = std::pow(1.0 / 200, 2.0 / 3);
    for (int i = 0; i < 400; ++i) c2.weights[i] = h2_2 * (log_spread ? std::pow(10.0, 6 * u(rng)) : 1e6 * u(rng));
    for (int i = 0; i < 200; ++i) c3.weights[i] = h2_3 * (log_spread ? std::pow(10.0, 6 * u(rng)) : 1e6 * u(rng));
    const std::string what = (log_spread ? "log" : "uniform") + std::string(" spread, trial ") + std::to_string(trial);
    compare_with_oracle<2>(c2, Domain2::box(Vec2(0, 0), Vec2(1, 1)), "2D " + what);
    compare_with_oracle<2>(c2, disk_domain(Vec2(0.5, 0.5), 0.5, 24), "2D disk " + what);
    compare_with_oracle<3>(c3, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D " + what);
  }
}

// Clustered sites: most in a small ball, so that grid buckets hold far more
// than their share (their cells go through the lifted tree's leaves).
template <int D>
Config<D> clustered_config(std::mt19937_64& rng, int n, double in_cluster, double radius, double weight_scale) {
  std::uniform_real_distribution<double> u(0, 1);
  Config<D> c = random_config<D>(rng, n, Box<D>{Vec<D>::Zero(), Vec<D>::Ones()}, 0.0);
  const double h = radius * std::pow(1.0 / (in_cluster * n), 1.0 / D);  // the spacing in the cluster
  for (int i = 0; i < int(in_cluster * n); ++i) {
    Vec<D> q;
    do {
      for (int a = 0; a < D; ++a) q[a] = 2 * u(rng) - 1;
    } while (q.norm() > 1);
    c.positions.col(i) = Vec<D>::Constant(0.3) + radius * q;
    c.weights[i] = weight_scale * h * h * u(rng);
  }
  return c;
}

TEST_CASE("clustered sites (most in a small ball: crowded grid buckets) match the oracle") {
  std::mt19937_64 rng(41);
  // The tolerances scale with the mean cell, the background's: a facet
  // between a background cell and a cluster cell, 50 times smaller, carries
  // the larger cell's rounding (2e-12 of a typical facet was seen, with the
  // rings or the tree alike): 10x wider, as for the stretched cells above.
  const double slack = 10;
  for (const double weight_scale : {0.0, 0.2}) {
    const std::string what = weight_scale > 0 ? "weighted" : "unweighted";
    compare_with_oracle<2>(clustered_config<2>(rng, 1500, 0.9, 0.01, weight_scale), Domain2::box(Vec2(0, 0), Vec2(1, 1)),
                           "2D clustered " + what, nullptr, slack);
    compare_with_oracle<3>(clustered_config<3>(rng, 1200, 0.9, 0.02, weight_scale),
                           Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D clustered " + what, nullptr, slack);
  }
}

// Sites on a small ellipse (ellipsoid) in a box of scattered ones: the grid's
// buckets on the curve are crowded, and its cells reach from their sites to
// the curve's other side, far beyond the local spacing (their hinted scans
// then leave the pruning to the tree walk).
template <int D>
Config<D> curve_config(std::mt19937_64& rng, int n, int scattered, double weight_scale) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  Config<D> c = random_config<D>(rng, n, Box<D>{Vec<D>::Zero(), Vec<D>::Ones()}, 0.0);
  const double spacing = 0.2 / (n - scattered);
  for (int i = scattered; i < n; ++i) {
    Vec<D> q;
    for (int a = 0; a < D; ++a) q[a] = g(rng);
    q.normalize();
    for (int a = 0; a < D; ++a) q[a] *= 0.04 - 0.01 * a;
    c.positions.col(i) = Vec<D>::Constant(0.5) + q;
    c.weights[i] = weight_scale * spacing * spacing * u(rng);
  }
  return c;
}

TEST_CASE("sites on a curve or a surface (crowded buckets, cells far beyond the spacing) match the oracle") {
  std::mt19937_64 rng(53);
  // A cell's far vertices are where the bisectors of consecutive sites, at
  // angles of about spacing x curvature (1e-2) to each other, meet: 100x the
  // usual slack (the kernel and the oracle differ by up to 1.3e-12 on facets
  // of 2.6e-5 there; the kernel without the crowded-scan guard, the same).
  const double slack = 100;
  for (const double weight_scale : {0.0, 0.5}) {
    const std::string what = weight_scale > 0 ? "weighted" : "unweighted";
    compare_with_oracle<2>(curve_config<2>(rng, 1500, 800, weight_scale), Domain2::box(Vec2(0, 0), Vec2(1, 1)),
                           "2D ellipse " + what, nullptr, slack);
    compare_with_oracle<3>(curve_config<3>(rng, 1200, 200, weight_scale), Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)),
                           "3D ellipsoid " + what, nullptr, slack);
  }
}

TEST_CASE("duplicate sites in crowded buckets: the heavier, then the lower index, keeps the cell") {
  // Crowded buckets find their duplicates by sorting, not by the pairwise scan.
  std::mt19937_64 rng(47);
  const auto add_duplicates = [](auto& c) {
    for (int d = 0; d < 150; ++d) {
      const int copy = 600 - 1 - d;  // both in the cluster (its first 90%)
      c.positions.col(copy) = c.positions.col(d);
      c.weights[copy] = d % 3 == 0 ? c.weights[d] : c.weights[d] * (d % 3 == 1 ? 2.0 : 0.5);
    }
    for (int d = 0; d < 20; ++d) c.positions.col(300 + d) = c.positions.col(d);  // triples
  };
  Config<2> c2 = clustered_config<2>(rng, 700, 0.9, 0.01, 0.2);
  Config<3> c3 = clustered_config<3>(rng, 700, 0.9, 0.02, 0.2);
  add_duplicates(c2);
  add_duplicates(c3);
  compare_with_oracle<2>(c2, Domain2::box(Vec2(0, 0), Vec2(1, 1)), "2D crowded duplicates", nullptr, 10);
  compare_with_oracle<3>(c3, Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D crowded duplicates", nullptr, 10);
}

// The diagram of `c` on `domain` with 1 and with 2 threads: the same cells
// bit for bit (vertices, facets, measures), tiling the domain.
template <int D>
void check_threads_identical(const Config<D>& c, const Domain<D>& domain) {
  PowerDiagram<D> one, two;
  one.compute(c.positions, c.weights, domain, DiagramOptions{1});
  two.compute(c.positions, c.weights, domain, DiagramOptions{2});
  for (int i = 0; i < int(c.positions.cols()); ++i) {
    const CellView<D> a = one.cell(i), b = two.cell(i);
    REQUIRE(a.vertex_count == b.vertex_count);
    REQUIRE(a.facet_count == b.facet_count);
    CHECK(a.measure == b.measure);
    for (int v = 0; v < a.vertex_count; ++v) CHECK((a.vertex[v] - b.vertex[v]).cwiseAbs().maxCoeff() == 0);
    for (int f = 0; f < a.facet_count; ++f) CHECK(a.facet[f].neighbor == b.facet[f].neighbor);
  }
  CHECK(one.total_measure() == two.total_measure());
  CHECK(std::abs(one.total_measure() - domain.measure()) <= 1e-11 * domain.measure());
}

template <int D>
void check_threads_identical_clustered(int n, double radius) {
  std::mt19937_64 rng(43);
  check_threads_identical<D>(clustered_config<D>(rng, n, 0.9, radius, 0.2),
                             Domain<D>::box(Vec<D>::Zero(), Vec<D>::Ones()));
}

TEST_CASE("1 and 2 threads give identical diagrams on clustered sites" * doctest::skip(!opd::test::kOpenMP)) {
  check_threads_identical_clustered<2>(40000, 0.01);
  check_threads_identical_clustered<3>(6000, 0.02);
}

template <int D>
void check_threads_identical_far(int n) {
  std::mt19937_64 rng(13);
  Box<D> unit{Vec<D>::Zero(), Vec<D>::Ones()};
  const Config<D> c = affine_image<D>(random_config<D>(rng, n, unit, 0.3), stretch<D>(100, 0.2), Vec<D>::Zero());
  Vec<D> lo = c.positions.rowwise().minCoeff(), hi = c.positions.rowwise().maxCoeff();
  check_threads_identical<D>(c, Domain<D>::box(lo - Vec<D>::Constant(1.0), hi + Vec<D>::Constant(1.0)));
}

TEST_CASE("1 and 2 threads give identical diagrams on sites far from their cells") {
  check_threads_identical_far<2>(20000);
  check_threads_identical_far<3>(3000);
}

TEST_CASE("bad input is rejected with a message naming the problem") {
  const Domain2 box = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  PowerDiagram2 d;
  Points<2> sites(2, 3);
  sites << 0.1, 0.5, 0.9, 0.2, 0.5, 0.8;
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  CHECK(message([&] { d.compute(Points<2>(2, 0), Eigen::VectorXd(), box); }).find("no sites") != std::string::npos);
  CHECK(message([&] { d.compute(sites, Eigen::VectorXd::Zero(2), box); }).find("2 weights for 3 sites") != std::string::npos);
  Points<2> nan_sites = sites;
  nan_sites(1, 2) = std::nan("");
  CHECK(message([&] { d.compute(nan_sites, Eigen::VectorXd(), box); }).find("site 2") != std::string::npos);
  Eigen::VectorXd inf_w = Eigen::VectorXd::Zero(3);
  inf_w[1] = INFINITY;
  CHECK(message([&] { d.compute(sites, inf_w, box); }).find("site 1 has a non-finite weight") != std::string::npos);
  CHECK(message([&] { Domain2::box(Vec2(0, 0), Vec2(0, 1)); }).find("axis 0") != std::string::npos);
  CHECK(message([&] { Domain3::box(Vec3(0, 0, 1), Vec3(1, 1, 0)); }).find("axis 2") != std::string::npos);
  CHECK(message([&] { convex_polygon_domain({Vec2(0, 0), Vec2(1, 0), Vec2(0.2, 0.2), Vec2(0, 1)}); })
            .find("not convex") != std::string::npos);
  CHECK(message([&] {
          convex_polygon_domain({Vec2(1, 0), Vec2(-0.81, 0.59), Vec2(0.31, -0.95), Vec2(0.31, 0.95), Vec2(-0.81, -0.59)});
        }).find("not convex") != std::string::npos);  // a pentagram winds twice
  CHECK(message([&] { convex_polygon_domain({Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)}); }).find("zero area") != std::string::npos);
  CHECK(message([&] { disk_domain(Vec2(0, 0), 0.0); }).find("radius") != std::string::npos);
  CHECK(message([&] { ball_domain(Vec3(0, 0, 0), -1.0); }).find("radius") != std::string::npos);
  CHECK(message([&] { Domain2::convex({{Vec2(1, 0), 1}, {Vec2(-1, 0), 0}, {Vec2(0, 1), 1}}); })
            .find("do not bound") != std::string::npos);
  CHECK(message([&] { DiagramOptions{-1}.check(); }).find("threads") != std::string::npos);
  CHECK(message([&] { DiagramOptions{1, -2.0}.check(); }).find("points_per_bucket") != std::string::npos);
  CHECK(message([&] { DiagramOptions{1, std::nan("")}.check(); }).find("points_per_bucket") != std::string::npos);
  CHECK_NOTHROW(DiagramOptions{1, 0.0}.check());  // 0: the dimension's default
}

TEST_CASE("domain specs parse strictly") {
  CHECK(domain_spec_dimension("box:0,1,0,1") == 2);
  CHECK(domain_spec_dimension("box:0,1,0,1,0,1") == 3);
  CHECK(domain_spec_dimension("ball:0,0,0,1") == 3);
  CHECK(parse_domain<2>("box:-1,1,-1,1").measure() == doctest::Approx(4.0));
  CHECK(parse_domain<3>("box:0,1,0,2,0,3").measure() == doctest::Approx(6.0));
  const double pi = std::acos(-1.0);
  CHECK(parse_domain<2>("disk:0,0,2,100").measure() == doctest::Approx(0.5 * 100 * 4 * std::sin(2 * pi / 100)));
  CHECK_THROWS_AS(parse_domain<2>("sphere:0,0,1"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("box:0,1,a,1"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("box:0,1,0"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("box:0,1,0,1,"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("disk:0,0,1,2.5"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("box0,1,0,1"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<3>("ball:0,0,0,1,9"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<3>("disk:0,0,1"), std::invalid_argument);
  CHECK_THROWS_AS(parse_domain<2>("box:0,1,nan,1"), std::invalid_argument);
  try {
    parse_domain<2>("box:0,1,x,1");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("\"x\" is not a finite number") != std::string::npos);
  }
}

// ---------------------------------------------------------------------------
// Non-convex domains: restricted cells.

namespace {

using opd::test::data;

// Sum over all cells of the facets on the domain boundary (each counted once).
template <int D>
double boundary_measure(const PowerDiagram<D>& diagram) {
  double total = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    for (int f = 0; f < c.facet_count; ++f)
      if (c.facet[f].neighbor == kDomainBoundary) total += c.facet[f].measure;
  }
  return total;
}

}  // namespace

TEST_CASE("restricted cells on an L-shape and a square with two holes match the brute-force oracle") {
  const Domain2 l_shape = polygon_file_domain(data("l_shape.polygon"));
  const Domain2 holes = polygon_file_domain(data("square_two_holes.polygon"));
  CHECK(l_shape.pieces().size() >= 2);
  CHECK(std::abs(l_shape.measure() - 3) < 1e-14);
  CHECK(std::abs(holes.measure() - 0.92) < 1e-14);
  std::mt19937_64 rng(42);
  for (int round = 0; round < 6; ++round) {
    CAPTURE(round);
    const bool weighted = round % 2 == 1;
    const int n = 20 + 30 * (round / 2);
    const Config<2> a = random_config<2>(rng, n, l_shape.bounding_box(), weighted ? 0.8 : 0.0, 0.05);
    compare_with_oracle<2>(a, l_shape, "L-shape");
    const Config<2> b = random_config<2>(rng, n, holes.bounding_box(), weighted ? 0.8 : 0.0, 0.05);
    compare_with_oracle<2>(b, holes, "square with two holes");
    PowerDiagram2 diagram;
    diagram.compute(a.positions, a.weights, l_shape);
    CHECK(std::abs(boundary_measure<2>(diagram) - 8) < 1e-12);
    diagram.compute(b.positions, b.weights, holes);
    const double perimeter = 4 + (0.2 + 2 * std::sqrt(0.1 * 0.1 + 0.2 * 0.2)) + 2 * (0.3 + 0.2);
    CHECK(std::abs(boundary_measure<2>(diagram) - perimeter) < 1e-12);
  }
}

TEST_CASE("clustered sites at a reflex corner and across a domain's boundary match the brute-force oracle") {
  // Crowded buckets where the cells are restricted: a cluster at the L-shape's
  // reflex corner (0, 0), and a 3D cluster around a corner of the box, half
  // of its sites outside the domain; weights spread over the cluster's spacing.
  std::mt19937_64 rng(53);
  std::uniform_real_distribution<double> u(0, 1);
  const auto cluster = [&](auto dimension, const Box<decltype(dimension)::value>& box,
                           const Vec<decltype(dimension)::value>& centre, int n) {
    constexpr int D = decltype(dimension)::value;
    Config<D> c = random_config<D>(rng, n, box, 0.0);
    const double radius = 0.02, h = radius * std::pow(1.0 / (0.9 * n), 1.0 / D);
    for (int i = 0; i < 9 * n / 10; ++i) {
      Vec<D> q;
      do {
        for (int a = 0; a < D; ++a) q[a] = 2 * u(rng) - 1;
      } while (q.norm() > 1);
      c.positions.col(i) = centre + radius * q;
      c.weights[i] = 0.8 * h * h * u(rng);
    }
    return c;
  };
  const Domain2 l_shape = polygon_file_domain(data("l_shape.polygon"));
  compare_with_oracle<2>(cluster(std::integral_constant<int, 2>(), l_shape.bounding_box(), Vec2(0, 0), 1200), l_shape,
                         "2D cluster at the reflex corner", nullptr, 10);
  compare_with_oracle<3>(cluster(std::integral_constant<int, 3>(), Box<3>{Vec3(0, 0, 0), Vec3(1, 1, 1)}, Vec3(1, 1, 0.5), 1000),
                         Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1)), "3D cluster across the box's edge", nullptr, 10);
}

TEST_CASE("restricted cells on lattices whose bisectors run along the pieces' interfaces") {
  // Sites on a regular lattice: bisectors pass through the reflex corner and
  // along the interfaces of the pieces (degenerate on purpose).
  const Domain2 l_shape = polygon_file_domain(data("l_shape.polygon"));
  Config<2> a{Points<2>(2, 64), Eigen::VectorXd::Zero(64)};
  for (int i = 0; i < 64; ++i) a.positions.col(i) = Vec2(-0.875 + 0.25 * (i % 8), -0.875 + 0.25 * (i / 8));
  compare_with_oracle<2>(a, l_shape, "lattice on the L-shape");
  Config<2> b{Points<2>(2, 25), Eigen::VectorXd::Zero(25)};
  for (int i = 0; i < 25; ++i) b.positions.col(i) = Vec2(-1 + 0.5 * (i % 5), -1 + 0.5 * (i / 5));  // on the corner
  compare_with_oracle<2>(b, l_shape, "lattice through the reflex corner");
  const Domain3 block = mesh_file_domain<3>(data("lblock.msh"));
  Config<3> c{Points<3>(3, 32), Eigen::VectorXd::Zero(32)};
  for (int i = 0; i < 32; ++i) c.positions.col(i) = Vec3(0.25 + 0.5 * (i % 4), 0.25 + 0.5 * ((i / 4) % 4), 0.25 + 0.5 * (i / 16));
  compare_with_oracle<3>(c, block, "lattice in the tetrahedral L-block");
}

TEST_CASE("restricted cells on triangle and non-convex tetrahedral meshes match the brute-force oracle") {
  std::mt19937_64 rng(7);
  const Domain2 triangles = mesh_file_domain<2>(data("square_two_holes.msh"));
  CHECK(triangles.pieces().size() > 50);
  for (int round = 0; round < 2; ++round) {
    const Config<2> c = random_config<2>(rng, 40, triangles.bounding_box(), round ? 0.8 : 0.0);
    compare_with_oracle<2>(c, triangles, "triangle mesh");
  }
  const Domain3 block = mesh_file_domain<3>(data("lblock.msh"));
  CHECK(std::abs(block.measure() - 3) < 1e-12);  // [0,2]x[0,1]x[0,1] and [1,2]x[1,2]x[0,1]
  for (int round = 0; round < 2; ++round) {
    const Config<3> c = random_config<3>(rng, 30, block.bounding_box(), round ? 0.8 : 0.0);
    compare_with_oracle<3>(c, block, "tetrahedral L-block");
  }
  // Cells wholly inside the domain keep one part; straddling ones may have more.
  const Config<3> c = random_config<3>(rng, 200, block.bounding_box(), 0.0);
  PowerDiagram3 diagram;
  diagram.compute(c.positions, c.weights, block);
  int multi = 0;
  for (int i = 0; i < diagram.size(); ++i) multi += diagram.cell(i).part_count > 1;
  CHECK(multi > 0);
  CHECK(std::abs(diagram.total_measure() - 3) < 1e-12 * 3);
}

TEST_CASE("a convex region as many pieces gives the cells of the single piece") {
  // The unit square as 2 triangles and as 8: the same measures and neighbours.
  const Domain2 square = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  const std::vector<Vec2> p = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1), Vec2(0.5, 0.5)};
  const Domain2 two = convex_polygons_domain(p, {{0, 1, 2}, {0, 2, 3}}, "two triangles");
  const Domain2 four = convex_polygons_domain(p, {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}}, "four triangles");
  std::mt19937_64 rng(3);
  const Config<2> c = random_config<2>(rng, 50, square.pieces()[0].box, 0.5);
  PowerDiagram2 a, b, d;
  a.compute(c.positions, c.weights, square);
  b.compute(c.positions, c.weights, two);
  d.compute(c.positions, c.weights, four);
  for (int i = 0; i < 50; ++i) {
    CHECK(std::abs(a.cell(i).measure - b.cell(i).measure) < 1e-14);
    CHECK(std::abs(a.cell(i).measure - d.cell(i).measure) < 1e-14);
    auto fa = facets_of<2>(a.cell(i)), fd = facets_of<2>(d.cell(i));
    fa.erase(kDomainBoundary);
    fd.erase(kDomainBoundary);
    fd.erase(kInteriorFace);
    CHECK(fa.size() == fd.size());
  }
  CHECK(std::abs(boundary_measure<2>(d) - 4) < 1e-13);
  // Interfaces between pieces are never boundary nor neighbours.
  for (int i = 0; i < 50; ++i) {
    const CellView<2> cell = d.cell(i);
    double parts = 0;
    for (int k = 0; k < cell.part_count; ++k) parts += cell.part(k).measure;
    CHECK(std::abs(parts - cell.measure) < 1e-15);
  }
}

TEST_CASE("1 and 2 threads give identical restricted diagrams" * doctest::skip(!opd::test::kOpenMP)) {
  const Domain3 block = mesh_file_domain<3>(data("lblock.msh"));
  std::mt19937_64 rng(9);
  const Config<3> c = random_config<3>(rng, 300, block.bounding_box(), 0.5);
  PowerDiagram3 one, two;
  one.compute(c.positions, c.weights, block, DiagramOptions{1});
  two.compute(c.positions, c.weights, block, DiagramOptions{2});
  for (int i = 0; i < 300; ++i) {
    const CellView<3> a = one.cell(i), b = two.cell(i);
    REQUIRE(a.facet_count == b.facet_count);
    CHECK(a.measure == b.measure);
    CHECK(a.part_count == b.part_count);
    for (int f = 0; f < a.facet_count; ++f) CHECK(a.facet[f].neighbor == b.facet[f].neighbor);
  }
}

TEST_CASE("tetrahedra merged into convex pieces: the same domain and the same cells") {
  for (const std::string& file : {data("lblock.msh"), data("../../data/bracket.msh")}) {
    CAPTURE(file);
    const SimplexMesh mesh = read_mesh_file(file);
    std::vector<Vec3> points = mesh.points;
    const Domain3 tets = tetrahedra_domain(points, mesh.cells, "tetrahedra", TetrahedraMerge::none);
    const Domain3 merged = tetrahedra_domain(points, mesh.cells, "merged");
    CHECK(tets.pieces().size() == mesh.cells.size());
    MESSAGE(tets.pieces().size() << " tetrahedra, " << merged.pieces().size() << " convex pieces");
    CHECK(merged.pieces().size() < tets.pieces().size());
    CHECK(merged.measure() == doctest::Approx(tets.measure()).epsilon(1e-12));
    // Each piece's planes cut out exactly its tetrahedra: a non-convex union
    // would be cut out larger than their summed volume.
    PowerDiagram3 one;
    for (const ConvexPiece<3>& piece : merged.pieces()) {
      const Domain3 alone = Domain3::from_pieces({piece}, {}, "piece");
      one.compute(Points<3>(0.5 * (piece.box.lo + piece.box.hi)), Eigen::VectorXd(), alone);
      CHECK(one.cell(0).measure == doctest::Approx(piece.measure).epsilon(1e-10));
    }
    std::mt19937_64 rng(5);
    const Box<3>& box = tets.bounding_box();
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 3000; ++k) {
      const Vec3 x(box.lo[0] + u(rng) * (box.hi[0] - box.lo[0]), box.lo[1] + u(rng) * (box.hi[1] - box.lo[1]),
                   box.lo[2] + u(rng) * (box.hi[2] - box.lo[2]));
      CHECK(merged.contains(x) == tets.contains(x));
    }
    // Same cells: measures, centroids, neighbours, and the boundary facets
    // (tags) adding up to the mesh's surface area.
    const Config<3> c = random_config<3>(rng, 200, box, 0.5);
    PowerDiagram3 a, b;
    a.compute(c.positions, c.weights, tets);
    b.compute(c.positions, c.weights, merged);
    for (int i = 0; i < 200; ++i) {
      CHECK(a.cell(i).measure == doctest::Approx(b.cell(i).measure).epsilon(1e-10));
      if (!a.cell(i).empty) CHECK((a.cell(i).centroid - b.cell(i).centroid).norm() < 1e-10 * box.hi.maxCoeff());
      auto fa = facets_of<3>(a.cell(i)), fb = facets_of<3>(b.cell(i));
      fa.erase(kInteriorFace);
      fb.erase(kInteriorFace);
      REQUIRE(fa.size() == fb.size());
      for (const auto& [id, measure] : fa) CHECK(fb[id] == doctest::Approx(measure).epsilon(1e-9));
    }
    double surface = 0;
    for (const BoundaryFace<3>& f : tets.boundary_faces())
      surface += 0.5 * (f.vertex[1] - f.vertex[0]).cross(f.vertex[2] - f.vertex[0]).norm();
    CHECK(boundary_measure<3>(b) == doctest::Approx(surface).epsilon(1e-10));
  }
}

// A power diagram commutes with scaling (positions and domain by s, weights by
// s^2, measures by s^d): checked at scales whose squared distances leave the
// float range both ways (the kernel orders candidates by a float key).
template <int D>
void check_scaled(double s, int n) {
  std::mt19937_64 rng(11);
  const Box<D> unit{Vec<D>::Zero(), Vec<D>::Ones()};
  const Config<D> c = random_config<D>(rng, n, unit, 0.3);
  PowerDiagram<D> reference, scaled;
  reference.compute(c.positions, c.weights, Domain<D>::box(unit.lo, unit.hi));
  const Points<D> positions = s * c.positions;
  const Eigen::VectorXd weights = (s * s) * c.weights;
  scaled.compute(positions, weights, Domain<D>::box(s * unit.lo, s * unit.hi));
  const double volume = std::pow(s, D);
  int compared = 0;
  for (int i = 0; i < n; ++i) {
    const CellView<D> a = reference.cell(i), b = scaled.cell(i);
    REQUIRE(a.empty == b.empty);
    if (a.empty) continue;
    CHECK(std::abs(b.measure / volume - a.measure) <= 1e-9 * a.measure);
    std::set<int> na, nb;
    for (int k = 0; k < a.facet_count; ++k) na.insert(a.facet[k].neighbor);
    for (int k = 0; k < b.facet_count; ++k) nb.insert(b.facet[k].neighbor);
    CHECK(na == nb);
    ++compared;
  }
  CHECK(compared > n / 2);
}

// 1e100 and 1e-100: a clip's squared tolerance (the cell's radius squared
// times the bisector's squared length) leaves the double range; compared
// squared, every clip looked within rounding of its line and cut nothing (the
// domain-spec fuzzer's box:0,1e100,0,1e102).
TEST_CASE("a diagram scaled by 1e25, 1e-25, 1e100 or 1e-100 (squares beyond the float and double ranges) is the unit one scaled") {
  for (double s : {1e25, 1e-25, 1e100, 1e-100}) {
    CAPTURE(s);
    check_scaled<2>(s, 300);
    check_scaled<3>(s, 120);
  }
}
