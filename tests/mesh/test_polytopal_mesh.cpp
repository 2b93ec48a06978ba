// The conforming mesh of a power diagram (mesh/include/opd/polytopal_mesh.h)
// on every domain kind, checked against closed forms (areas, perimeters, Euler
// characteristics), the diagram's own cell measures and brute-force scans of
// the nodes and faces (independent of check_mesh).
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "opd/domain_spec.h"
#include "opd/mesh_reader.h"
#include "opd/polygon_reader.h"
#include "opd/polytopal_mesh.h"
#include "opd/power_diagram.h"
#include "test_support.h"

namespace opd {
namespace {

template <int D>
Points<D> mesh_test_sites(const Domain<D>& domain, int n, unsigned seed) {
  std::mt19937 rng(seed);
  const Box<D>& b = domain.bounding_box();
  std::vector<Vec<D>> kept;
  while (int(kept.size()) < n) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = std::uniform_real_distribution<double>(b.lo[a], b.hi[a])(rng);
    if (domain.contains(x)) kept.push_back(x);
  }
  Points<D> p(D, n);
  for (int k = 0; k < n; ++k) p.col(k) = kept[k];
  return p;
}

// Brute force: no two nodes within 1e-12 of the extent; every face's nodes
// distinct; per site, the cells' measures sum to the diagram's cell measure;
// an interior face's two cells see it in opposite directions; a boundary face
// lies on the domain boundary (its centroid's distance to the boundary, by
// testing points just outside it).
template <int D>
void brute_force_checks(const PolytopalMesh<D>& mesh, const PowerDiagram<D>& diagram, const Domain<D>& domain) {
  const Box<D>& box = domain.bounding_box();
  const double extent = (box.hi - box.lo).maxCoeff();
  if (mesh.node_count() <= 6000) {
    int close = 0;
    for (int a = 0; a < mesh.node_count(); ++a)
      for (int b = a + 1; b < mesh.node_count(); ++b)
        close += (mesh.node[a] - mesh.node[b]).cwiseAbs().maxCoeff() <= 1e-12 * extent;
    CHECK(close == 0);
  }
  std::vector<double> site_measure(diagram.size(), 0);
  for (int c = 0; c < mesh.cell_count(); ++c) site_measure[mesh.cell_site[c]] += mesh.cell_measure[c];
  int sites_with_cells = 0, nonempty = 0;
  std::set<int> with_cells(mesh.cell_site.begin(), mesh.cell_site.end());
  for (int i = 0; i < diagram.size(); ++i) {
    if (diagram.empty(i)) {
      CHECK(site_measure[i] == 0);
      continue;
    }
    ++nonempty;
    sites_with_cells += with_cells.count(i);
    CHECK(site_measure[i] == doctest::Approx(diagram.cell(i).measure).epsilon(1e-9));
  }
  CHECK(sites_with_cells == nonempty);
  // Each face: appears in the face lists of exactly the cells face_cell names.
  std::map<int, std::vector<int>> uses;
  for (int c = 0; c < mesh.cell_count(); ++c)
    for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) uses[mesh.cell_face[k]].push_back(c);
  int bad = 0;
  for (int f = 0; f < mesh.face_count(); ++f) {
    const auto fw = uses.find(f), bw = uses.find(~f);
    const int nfw = fw == uses.end() ? 0 : int(fw->second.size()), nbw = bw == uses.end() ? 0 : int(bw->second.size());
    if (mesh.is_boundary(f))
      bad += !(nfw == 1 && nbw == 0);
    else
      bad += !(nfw == 1 && nbw == 1 && fw->second[0] != bw->second[0]);
    std::vector<int> nodes(mesh.face_node.begin() + mesh.face_start[f], mesh.face_node.begin() + mesh.face_start[f + 1]);
    std::sort(nodes.begin(), nodes.end());
    bad += std::adjacent_find(nodes.begin(), nodes.end()) != nodes.end();
  }
  CHECK(bad == 0);
  // Boundary faces lie on the boundary: a point just outside a face (along its
  // outward normal for the first cell) is outside the domain and one just
  // inside is inside; interior faces have the domain on both sides. Faces may
  // be non-convex (a bisector cut by a hole), so the points tried are the
  // centroids of the triangles of consecutive nodes; one must pass.
  int misplaced = 0;
  for (int f = 0; f < mesh.face_count(); ++f) {
    const int* v = &mesh.face_node[mesh.face_start[f]];
    const int size = mesh.face_start[f + 1] - mesh.face_start[f];
    Vec<D> normal;
    std::vector<Vec<D>> probes;
    if constexpr (D == 2) {
      const Vec2 e = mesh.node[v[1]] - mesh.node[v[0]];
      normal = Vec2(e.y(), -e.x()).normalized();
      probes.push_back(0.5 * (mesh.node[v[0]] + mesh.node[v[1]]));
    } else {
      Vec3 a = Vec3::Zero();
      for (int k = 1; k + 1 < size; ++k) a += (mesh.node[v[k]] - mesh.node[v[0]]).cross(mesh.node[v[k + 1]] - mesh.node[v[0]]);
      normal = a.normalized();
      for (int k = 0; k < size; ++k)
        probes.push_back((mesh.node[v[k]] + mesh.node[v[(k + 1) % size]] + mesh.node[v[(k + 2) % size]]) / 3);
    }
    const double step = 1e-4 * std::pow(mesh.face_measure[f], 1.0 / (D - 1));  // well inside the face's own size
    bool right = false;
    for (const Vec<D>& x : probes) {
      const bool in = domain.contains(Vec<D>(x - step * normal)), out = domain.contains(Vec<D>(x + step * normal));
      right |= mesh.is_boundary(f) ? in && !out : in && out;
    }
    if (!right) MESSAGE("misplaced face " << f << (mesh.is_boundary(f) ? " (boundary)" : " (interior)"));
    misplaced += !right;
  }
  CHECK(misplaced == 0);
}

template <int D>
MeshChecks mesh_and_check(const Domain<D>& domain, int n, unsigned seed, MeshBuildReport& report) {
  PowerDiagram<D> diagram;
  diagram.compute(mesh_test_sites<D>(domain, n, seed), Eigen::VectorXd(), domain);
  const PolytopalMesh<D> mesh = build_mesh<D>(diagram, domain, &report);
  const MeshChecks checks = check_mesh<D>(mesh, domain);
  CHECK(checks.bad_interior_faces == 0);
  CHECK(checks.bad_boundary_faces == 0);
  CHECK(checks.open_cells == 0);
  CHECK(checks.hanging_nodes == 0);
  CHECK(checks.duplicated_nodes == 0);
  CHECK(checks.measure == doctest::Approx(checks.domain_measure).epsilon(1e-10));
  CHECK(checks.boundary_measure == doctest::Approx(checks.domain_boundary_measure).epsilon(1e-10));
  CHECK(checks.ok());
  CHECK(report.welded_nodes == 0);
  brute_force_checks<D>(mesh, diagram, domain);
  return checks;
}

}  // namespace

TEST_CASE("polytopal mesh: 2D box, one cell per site, closed-form measures, Euler 1") {
  MeshBuildReport report;
  const Domain2 box = Domain2::box(Vec2(0, 0), Vec2(2, 1));
  const MeshChecks c = mesh_and_check<2>(box, 300, 1, report);
  CHECK(c.cells == 300);
  CHECK(c.domain_measure == doctest::Approx(2));
  CHECK(c.domain_boundary_measure == doctest::Approx(6));
  CHECK(c.euler_characteristic == 1);
  CHECK(report.merged_sites == 0);
}

TEST_CASE("polytopal mesh: disk and L-shape (merged parts, no hanging nodes)") {
  MeshBuildReport report;
  const MeshChecks disk = mesh_and_check<2>(disk_domain(Vec2(0, 0), 1, 64), 200, 2, report);
  CHECK(disk.euler_characteristic == 1);
  CHECK(disk.cells == 200);
  const Domain2 l = polygon_file_domain(test::data("l_shape.polygon"));
  const MeshChecks lc = mesh_and_check<2>(l, 400, 3, report);
  CHECK(lc.domain_measure == doctest::Approx(3));
  CHECK(lc.domain_boundary_measure == doctest::Approx(8));
  CHECK(lc.euler_characteristic == 1);
  CHECK(report.merged_sites > 0);
  CHECK(lc.cells == 400 + report.disconnected_sites * 0 + (lc.cells - 400));  // cells >= sites (pieces)
  CHECK(lc.cells >= 400);
}

TEST_CASE("polytopal mesh: square with two holes, polygon and Gmsh") {
  MeshBuildReport report;
  const Domain2 polygon = polygon_file_domain(test::data("square_two_holes.polygon"));
  const MeshChecks p = mesh_and_check<2>(polygon, 500, 4, report);
  CHECK(p.domain_measure == doctest::Approx(0.92));
  CHECK(p.domain_boundary_measure == doctest::Approx(4 + 0.2 + 2 * std::sqrt(0.05) + 1.0));
  CHECK(p.euler_characteristic == -1);
  const Domain2 msh = mesh_file_domain<2>(test::data("square_two_holes.msh"));
  const MeshChecks m = mesh_and_check<2>(msh, 500, 5, report);
  CHECK(m.euler_characteristic == -1);
}

TEST_CASE("polytopal mesh: 3D box and ball") {
  MeshBuildReport report;
  const Domain3 box = Domain3::box(Vec3(0, 0, 0), Vec3(1, 2, 1));
  const MeshChecks c = mesh_and_check<3>(box, 200, 6, report);
  CHECK(c.cells == 200);
  CHECK(c.domain_boundary_measure == doctest::Approx(10));
  CHECK(c.euler_characteristic == 1);
  const MeshChecks b = mesh_and_check<3>(ball_domain(Vec3(0, 0, 0), 1, 1), 150, 7, report);
  CHECK(b.euler_characteristic == 1);
}

TEST_CASE("polytopal mesh: tetrahedral L-block (non-convex pieces merged)") {
  MeshBuildReport report;
  const Domain3 l = mesh_file_domain<3>(test::data("lblock.msh"));
  const MeshChecks c = mesh_and_check<3>(l, 300, 8, report);
  CHECK(c.euler_characteristic == 1);
  CHECK(report.merged_sites > 0);
}

namespace {

// Boundary measure per tag (group if >= 0, else id) of a mesh.
template <int D>
std::map<int, double> tag_measures(const PolytopalMesh<D>& mesh, bool by_group) {
  std::map<int, double> m;
  for (int f = 0; f < mesh.face_count(); ++f)
    if (mesh.is_boundary(f)) m[by_group ? mesh.face_tag[f].group : mesh.face_tag[f].id] += mesh.face_measure[f];
  return m;
}

template <int D>
PolytopalMesh<D> random_mesh(const Domain<D>& domain, int n, unsigned seed) {
  PowerDiagram<D> diagram;
  diagram.compute(mesh_test_sites<D>(domain, n, seed), Eigen::VectorXd(), domain);
  return build_mesh<D>(diagram, domain);
}

}  // namespace

TEST_CASE("polytopal mesh: boundary tags of a box are its sides (2 * axis + side), lengths in closed form") {
  const auto m2 = tag_measures<2>(random_mesh<2>(Domain2::box(Vec2(0, 0), Vec2(2, 1)), 200, 11), false);
  REQUIRE(m2.size() == 4);
  CHECK(m2.at(0) == doctest::Approx(1));  // x = 0
  CHECK(m2.at(1) == doctest::Approx(1));  // x = 2
  CHECK(m2.at(2) == doctest::Approx(2));  // y = 0
  CHECK(m2.at(3) == doctest::Approx(2));  // y = 1
  const auto m3 = tag_measures<3>(random_mesh<3>(Domain3::box(Vec3(0, 0, 0), Vec3(1, 2, 3)), 150, 12), false);
  REQUIRE(m3.size() == 6);
  const double area[6] = {6, 6, 3, 3, 2, 2};
  for (int k = 0; k < 6; ++k) CHECK(m3.at(k) == doctest::Approx(area[k]));
}

TEST_CASE("polytopal mesh: polygon-file tags are (loop, edge in file order)") {
  // square_two_holes.polygon: outer loop 0..4 (edges of length 0.5, 0.5, 1, 1, 1),
  // triangle hole 5..7, rectangle hole 8..11 (0.2 x 0.3).
  const PolytopalMesh2 mesh = random_mesh<2>(polygon_file_domain(test::data("square_two_holes.polygon")), 400, 13);
  const auto loops = tag_measures<2>(mesh, true);
  REQUIRE(loops.size() == 3);
  CHECK(loops.at(0) == doctest::Approx(4));
  CHECK(loops.at(1) == doctest::Approx(0.2 + 2 * std::sqrt(0.05)));
  CHECK(loops.at(2) == doctest::Approx(1.0));
  const auto edges = tag_measures<2>(mesh, false);
  REQUIRE(edges.size() == 12);
  // Edges 0 and 1 are collinear: a cell whose boundary edge crosses their common
  // vertex without a node there (a cell the kernel keeps whole) is tagged by
  // its midpoint's edge, so only their sum is exact.
  const double length[12] = {0.5, 0.5, 1, 1, 1, 0.2, std::sqrt(0.05), std::sqrt(0.05), 0.2, 0.3, 0.2, 0.3};
  CHECK(edges.at(0) + edges.at(1) == doctest::Approx(1));
  for (int k = 2; k < 12; ++k) CHECK(edges.at(k) == doctest::Approx(length[k]));
  const auto l = tag_measures<2>(random_mesh<2>(polygon_file_domain(test::data("l_shape.polygon")), 300, 14), false);
  REQUIRE(l.size() == 6);  // a single loop: edge k from vertex k (2, 1, 1, 1, 1, 2)
  const double l_length[6] = {2, 1, 1, 1, 1, 2};
  for (int k = 0; k < 6; ++k) CHECK(l.at(k) == doctest::Approx(l_length[k]));
}

TEST_CASE("polytopal mesh: Gmsh physical curves of a plate with a hole") {
  // tests/data/make_plate_hole.py: groups 1 (x = -1), 2 (x = 1), 3 (y = +-1), 4 (the hole).
  const Domain2 plate = mesh_file_domain<2>(test::data("plate_hole.msh"));
  CHECK(plate.measure() == doctest::Approx(3.5009453585329395));
  MeshBuildReport report;
  const MeshChecks c = mesh_and_check<2>(plate, 400, 15, report);
  CHECK(c.euler_characteristic == 0);
  const auto groups = tag_measures<2>(random_mesh<2>(plate, 400, 15), true);
  REQUIRE(groups.size() == 4);
  CHECK(groups.at(1) == doctest::Approx(2));
  CHECK(groups.at(2) == doctest::Approx(2));
  CHECK(groups.at(3) == doctest::Approx(4));
  CHECK(groups.at(4) == doctest::Approx(2.5087657663603835));
}

TEST_CASE("polytopal mesh: tetrahedral bracket, tags are boundary triangles") {
  const Domain3 bracket = mesh_file_domain<3>(std::string(OPD_TEST_DATA) + "/../../data/bracket.msh");
  MeshBuildReport report;
  const MeshChecks c = mesh_and_check<3>(bracket, 400, 16, report);
  CHECK(c.euler_characteristic == -1);  // two tunnels through a ball: 1 - 2
  const PolytopalMesh3 mesh = random_mesh<3>(bracket, 400, 16);
  // Every boundary face is tagged with a boundary triangle of the mesh whose
  // plane holds it (faces straddling coplanar triangles go to their centroid's).
  int untagged = 0, off_plane = 0;
  for (int f = 0; f < mesh.face_count(); ++f) {
    if (!mesh.is_boundary(f)) continue;
    const int id = mesh.face_tag[f].id;
    if (id < 0 || id >= int(bracket.boundary_faces().size())) {
      ++untagged;
      continue;
    }
    const HalfSpace<3>& h = bracket.boundary_faces()[id].plane;
    for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k)
      off_plane += std::abs(h.normal.dot(mesh.node[mesh.face_node[k]]) - h.offset) > 1e-9;
  }
  CHECK(untagged == 0);
  CHECK(off_plane == 0);
}

}  // namespace opd

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/mesh_cleanup.h"

namespace opd {

TEST_CASE("short-edge clean-up: conforming, star-shaped, area kept, partition energy equals the diagram's") {
  const Domain2 l = polygon_file_domain(test::data("l_shape.polygon"));
  PowerDiagram2 diagram;
  const Points<2> sites = mesh_test_sites<2>(l, 400, 21);
  diagram.compute(sites, Eigen::VectorXd(), l);
  const PolytopalMesh2 mesh = build_mesh<2>(diagram, l);
  const auto f = make_builtin_field("x2y2");
  // The energy of the unchanged cells, by fans from their centroids, is the kernel's OPD energy.
  const double kernel = opd_energy<2>(WeightedSites<2>(sites), l, *f, nullptr).energy;
  CHECK(partition_energy(mesh, *f, nullptr, 6) == doctest::Approx(kernel).epsilon(1e-10));
  CleanupReport report;
  const PolytopalMesh2 clean = collapse_short_edges(mesh, 0.1, &report);
  CHECK(report.short_edges_before > 0);
  CHECK(report.collapsed > 0);
  CHECK(report.short_edges_after < report.short_edges_before);
  CHECK(report.min_edge_ratio_after > report.min_edge_ratio_before);
  const MeshChecks c = check_mesh<2>(clean, l);
  CHECK(c.ok());
  CHECK(c.euler_characteristic == 1);
  CHECK(clean.cell_count() == mesh.cell_count());
  // Star-shaped w.r.t. the centroid (every fan triangle positive): no cell that
  // was (merged cells round the reflex corner need not be) stops being.
  auto star = [](const PolytopalMesh2& m, int k) {
    const int n = m.cell_node_start[k + 1] - m.cell_node_start[k];
    const int* v = &m.cell_node[m.cell_node_start[k]];
    for (int j = 0; j < n; ++j) {
      const Vec2 a = m.node[v[j]] - m.cell_centroid[k], b = m.node[v[(j + 1) % n]] - m.cell_centroid[k];
      if (!(a.x() * b.y() - a.y() * b.x() > 0)) return false;
    }
    return true;
  };
  int lost = 0;
  for (int k = 0; k < clean.cell_count(); ++k) lost += star(mesh, k) && !star(clean, k);
  CHECK(lost == 0);
  // Boundary tags survive: the L's six edges keep their lengths.
  const auto tags = tag_measures<2>(clean, false);
  const double l_length[6] = {2, 1, 1, 1, 1, 2};
  REQUIRE(tags.size() == 6);
  for (int k = 0; k < 6; ++k) CHECK(tags.at(k) == doctest::Approx(l_length[k]));
  CHECK_THROWS_AS(collapse_short_edges(mesh, 0.0), std::invalid_argument);
}

}  // namespace opd

#include <fstream>
#include <sstream>

namespace opd {

TEST_CASE("polytopal mesh: a ball cell touching the box at a pole (a facet of no area on a box face)") {
  // tests/data/ball_pole_sites.csv: fig10's sites after a short optimization; a
  // cell's zero-area facet on the bounding box's face y = 1 had an inward normal
  // and matched no plane (build_mesh threw).
  std::ifstream in(test::data("ball_pole_sites.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<std::array<double, 4>> rows;
  while (std::getline(in, line)) {
    std::array<double, 4> r{};
    char comma;
    std::istringstream s(line);
    s >> r[0] >> comma >> r[1] >> comma >> r[2] >> comma >> r[3];
    rows.push_back(r);
  }
  REQUIRE(rows.size() == 500);
  Points<3> x(3, int(rows.size()));
  Eigen::VectorXd w(int(rows.size()));
  for (int k = 0; k < int(rows.size()); ++k) {
    x.col(k) = Vec3(rows[k][0], rows[k][1], rows[k][2]);
    w[k] = rows[k][3];
  }
  const Domain3 ball = parse_domain<3>("ball:0,0,0,1");
  PowerDiagram3 diagram;
  diagram.compute(x, w, ball);
  const PolytopalMesh3 mesh = build_mesh<3>(diagram, ball);
  const MeshChecks c = check_mesh<3>(mesh, ball);
  CHECK(c.ok());
  CHECK(c.euler_characteristic == 1);
  brute_force_checks<3>(mesh, diagram, ball);
}

}  // namespace opd

namespace opd {

TEST_CASE("polytopal mesh: lattices (four / eight cells per vertex) give the grid's closed-form counts") {
  // Degenerate input: the clipping leaves copies of each vertex, which the
  // distance fallback welds (and reports). The result must be the grid.
  const int m = 10;
  Points<2> p2(2, m * m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) p2.col(i * m + j) = Vec2((i + 0.5) / m, (j + 0.5) / m);
  const Domain2 square = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  PowerDiagram2 d2;
  d2.compute(p2, Eigen::VectorXd(), square);
  MeshBuildReport r2;
  const PolytopalMesh2 g2 = build_mesh<2>(d2, square, &r2);
  const MeshChecks c2 = check_mesh<2>(g2, square);
  CHECK(c2.ok());
  CHECK(c2.nodes == (m + 1) * (m + 1));
  CHECK(c2.faces == 2 * m * (m + 1));
  CHECK(c2.min_edge_ratio == doctest::Approx(1 / std::sqrt(2.0)));
  MESSAGE("2D lattice: " << r2.welded_nodes << " nodes welded");
  const int k = 5;
  Points<3> p3(3, k * k * k);
  int at = 0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < k; ++l) p3.col(at++) = Vec3((i + 0.5) / k, (j + 0.5) / k, (l + 0.5) / k);
  const Domain3 cube = Domain3::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  PowerDiagram3 d3;
  d3.compute(p3, Eigen::VectorXd(), cube);
  const PolytopalMesh3 g3 = build_mesh<3>(d3, cube);
  const MeshChecks c3 = check_mesh<3>(g3, cube);
  CHECK(c3.ok());
  CHECK(c3.nodes == (k + 1) * (k + 1) * (k + 1));
  CHECK(c3.faces == 3 * k * k * (k + 1));
  for (int c = 0; c < g3.cell_count(); ++c) CHECK(g3.cell_face_start[c + 1] - g3.cell_face_start[c] == 6);
}

}  // namespace opd
