// Mesh files (Gmsh 4 ASCII, Medit, TetGen): the same mesh in every format, and
// malformed files named by file and line.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "opd/domain_spec.h"
#include "opd/mesh_reader.h"
#include "opd/power_diagram.h"
#include "test_support.h"

using namespace opd;

namespace {

using opd::test::data;
using opd::test::write_temp;

void check_error(const std::string& name, const std::string& text, int line, const std::string& what) {
  opd::test::check_file_error(name, text, line, what, [](const std::string& path) {
    const SimplexMesh m = read_mesh_file(path);
    if (m.dimension == 3) mesh_domain<3>(m, path);
    else mesh_domain<2>(m, path);
  });
}

// One unit cube as 5 tetrahedra; `flip` swaps two vertices of tetrahedron `flip`.
const char* kCubeNodes = "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n";
const int kCubeTets[5][4] = {{1, 2, 3, 5}, {2, 4, 3, 8}, {2, 3, 5, 8}, {3, 5, 8, 7}, {2, 5, 6, 8}};

std::string gmsh_cube(int flip = -1, int drop_last_lines = 0, int bad_node = 0) {
  std::string s = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 8 1 8\n3 1 0 8\n";
  for (int k = 1; k <= 8; ++k) s += std::to_string(k) + "\n";
  s += kCubeNodes;
  s += "$EndNodes\n$Elements\n1 5 1 5\n3 1 4 5\n";
  for (int t = 0; t < 5; ++t) {
    int v[4] = {kCubeTets[t][0], kCubeTets[t][1], kCubeTets[t][2], kCubeTets[t][3]};
    if (t == flip) std::swap(v[0], v[1]);
    if (t == 3 && bad_node) v[2] = bad_node;
    s += std::to_string(t + 1);
    for (int x : v) s += " " + std::to_string(x);
    s += "\n";
  }
  s += "$EndElements\n";
  for (int k = 0; k < drop_last_lines; ++k) s.erase(s.rfind('\n', s.size() - 2) + 1);
  return s;
}

double signed_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6;
}

}  // namespace

TEST_CASE("the shipped meshes read in every format, with the same volume") {
  const Domain3 msh = mesh_file_domain<3>(data("lblock.msh"));
  const Domain3 medit = mesh_file_domain<3>(data("lblock.mesh"));
  const Domain3 tetgen = mesh_file_domain<3>(data("lblock_tetgen.ele"));
  CHECK(std::abs(msh.measure() - 3) < 1e-12);
  CHECK(std::abs(medit.measure() - 3) < 1e-12);
  CHECK(std::abs(tetgen.measure() - 3) < 1e-12);
  CHECK(mesh_file_dimension(data("lblock.msh")) == 3);
  CHECK(mesh_file_dimension(data("lblock_tetgen.node")) == 3);
  CHECK(domain_spec_dimension("mesh:" + data("lblock.mesh")) == 3);
  CHECK(domain_spec_dimension("mesh:" + data("square_two_holes.msh")) == 2);
  const Domain2 holes = parse_domain<2>("mesh:" + data("square_two_holes.msh"));
  CHECK(holes.measure() < 1);
  CHECK(holes.measure() > 0.85);
  CHECK(!holes.contains(Vec2(0.3, 0.3)));  // the disk hole
  CHECK(holes.contains(Vec2(0.1, 0.9)));
  CHECK(parse_domain<3>("mesh:" + data("lblock.msh")).contains(Vec3(0.5, 0.5, 0.5)));
  CHECK(!msh.contains(Vec3(0.5, 1.5, 0.5)));  // the missing quarter
  CHECK(msh.contains(Vec3(1.5, 1.5, 0.5)));
  CHECK_THROWS_WITH_AS(parse_domain<2>("mesh:" + data("lblock.msh")), doctest::Contains("3D"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(parse_domain<3>("mesh:" + data("square_two_holes.msh")), doctest::Contains("2D"),
                       std::invalid_argument);
}

TEST_CASE("a Gmsh cube: orientation is the mesh's, a negatively oriented mesh is flipped whole") {
  const std::string path = write_temp("cube.msh", gmsh_cube());
  const SimplexMesh m = read_mesh_file(path);
  REQUIRE(m.cells.size() == 5);
  const Domain3 d = mesh_domain<3>(m, path);
  CHECK(std::abs(d.measure() - 1) < 1e-14);
  // All five inverted: accepted, flipped.
  std::string all = gmsh_cube();
  SimplexMesh flipped = m;
  for (auto& c : flipped.cells) std::swap(c[0], c[1]);
  CHECK(signed_volume(flipped.points[flipped.cells[0][0]], flipped.points[flipped.cells[0][1]],
                      flipped.points[flipped.cells[0][2]], flipped.points[flipped.cells[0][3]]) < 0);
  CHECK(std::abs(mesh_domain<3>(flipped, path).measure() - 1) < 1e-14);
  std::remove(path.c_str());
}

TEST_CASE("malformed meshes: a clear error naming the file and the line") {
  // Gmsh (elements on lines 27-31): tetrahedron 3 inverted; a missing node in
  // tetrahedron 4; truncated after line 29; version 2.
  check_error("a.msh", gmsh_cube(2), 29, "inverted");
  check_error("b.msh", gmsh_cube(-1, 0, 42), 30, "node 42 is not defined");
  check_error("c.msh", gmsh_cube(-1, 3), 29, "unexpected end of file");
  check_error("d.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", 2, "not supported");
  check_error("e.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n3 1 0 2\n1\n2\n0 0 0\n1 x 0\n", 10,
              "finite number");
  // Medit: a flat tetrahedron; a missing vertex; truncated.
  const std::string head = "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n1 1 0 0\n";
  check_error("f.mesh", head + "Tetrahedra\n2\n1 2 3 4 0\n1 2 3 5 0\nEnd\n", 13, "degenerate");
  check_error("g.mesh", head + "Tetrahedra\n1\n1 2 3 9 0\nEnd\n", 12, "vertex 9 is not defined");
  check_error("h.mesh", head + "Tetrahedra\n2\n1 2 3 4 0\n", 12, "unexpected end of file");
  // TetGen: a missing node in the .ele names the .ele file and line.
  const std::string node = write_temp("t.node", "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n");
  const std::string ele_path = write_temp("t.ele", "# tets\n1 4 0\n1 1 2 3 7\n");
  std::string message;
  try {
    read_mesh_file(node);
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  CHECK(message.rfind(ele_path + ":3:", 0) == 0);
  CHECK(message.find("node 7") != std::string::npos);
  std::remove(node.c_str());
  std::remove(ele_path.c_str());
  CHECK_THROWS_WITH_AS(read_mesh_file("x.stl"), doctest::Contains("unknown mesh format"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(read_mesh_file("/nonexistent.msh"), doctest::Contains("cannot open"), std::invalid_argument);
}

// Overlapping elements (tracker issue 7; fuzz_mesh_reader, seed 1, execution
// 21,316: a TetGen pair with nodes 3 and 4 at one position and triangles (1,2,3),
// (1,2,4) had measure 1, the sum of its pieces, but covered 0.5). The same small
// mesh is written in each format and the error must name the right FILE:LINE.
namespace {

struct TestMesh {
  int dimension;
  std::vector<std::array<double, 3>> node;  // 1-based ids in the files
  std::vector<std::vector<int>> element;
};

enum class Format { gmsh, medit, tetgen };
const Format kFormats[] = {Format::gmsh, Format::medit, Format::tetgen};

// The files of `m` in `format`, and where node k / element k (0-based) are.
struct Written {
  std::string path;  // what the reader is given
  std::string node_file, element_file;
  std::vector<int> node_line, element_line;
  void remove() const {
    std::remove(node_file.c_str());
    std::remove(element_file.c_str());
  }
};

std::string coordinates(const TestMesh& m, int k) {
  std::string s;
  for (int a = 0; a < m.dimension; ++a) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%s%.17g", a ? " " : "", m.node[k][a]);
    s += buffer;
  }
  return s;
}

Written write_mesh(const std::string& name, const TestMesh& m, Format format) {
  const int n = int(m.node.size()), e = int(m.element.size());
  Written w;
  std::string text;
  int line = 0;
  auto add = [&](const std::string& l) {
    text += l + "\n";
    return ++line;
  };
  if (format == Format::gmsh) {
    add("$MeshFormat");
    add("4.1 0 8");
    add("$EndMeshFormat");
    add("$Nodes");
    add("1 " + std::to_string(n) + " 1 " + std::to_string(n));
    add(std::to_string(m.dimension) + " 1 0 " + std::to_string(n));
    for (int k = 0; k < n; ++k) add(std::to_string(k + 1));
    for (int k = 0; k < n; ++k) w.node_line.push_back(add(coordinates(m, k) + (m.dimension == 2 ? " 0" : "")));
    add("$EndNodes");
    add("$Elements");
    add("1 " + std::to_string(e) + " 1 " + std::to_string(e));
    add(std::to_string(m.dimension) + " 1 " + (m.dimension == 2 ? "2 " : "4 ") + std::to_string(e));
    for (int k = 0; k < e; ++k) {
      std::string l = std::to_string(k + 1);
      for (int v : m.element[k]) l += " " + std::to_string(v);
      w.element_line.push_back(add(l));
    }
    add("$EndElements");
    w.path = w.node_file = w.element_file = write_temp(name + ".msh", text);
  } else if (format == Format::medit) {
    add("MeshVersionFormatted 2");
    add("Dimension " + std::to_string(m.dimension));
    add("Vertices");
    add(std::to_string(n));
    for (int k = 0; k < n; ++k) w.node_line.push_back(add(coordinates(m, k) + " 0"));
    add(m.dimension == 2 ? "Triangles" : "Tetrahedra");
    add(std::to_string(e));
    for (int k = 0; k < e; ++k) {
      std::string l;
      for (int v : m.element[k]) l += std::to_string(v) + " ";
      w.element_line.push_back(add(l + "0"));
    }
    add("End");
    w.path = w.node_file = w.element_file = write_temp(name + ".mesh", text);
  } else {
    add(std::to_string(n) + " " + std::to_string(m.dimension) + " 0 0");
    for (int k = 0; k < n; ++k) w.node_line.push_back(add(std::to_string(k + 1) + " " + coordinates(m, k)));
    w.path = w.node_file = write_temp(name + ".node", text);
    text.clear();
    line = 0;
    add(std::to_string(e) + " " + std::to_string(m.dimension + 1) + " 0");
    for (int k = 0; k < e; ++k) {
      std::string l = std::to_string(k + 1);
      for (int v : m.element[k]) l += " " + std::to_string(v);
      w.element_line.push_back(add(l));
    }
    w.element_file = write_temp(name + ".ele", text);
  }
  return w;
}

// The domain's measure, or the error message ("" and the measure if none).
std::string read_domain(const std::string& path, double& measure) {
  measure = 0;
  try {
    if (mesh_file_dimension(path) == 2) measure = mesh_file_domain<2>(path).measure();
    else measure = mesh_file_domain<3>(path).measure();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The unit square as two triangles, and the unit cube as the five tetrahedra above.
TestMesh unit_square() { return {2, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{1, 2, 3}, {1, 3, 4}}}; }
TestMesh unit_cube() {
  TestMesh m{3, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}, {}};
  for (const auto& t : kCubeTets) m.element.push_back({t[0], t[1], t[2], t[3]});
  return m;
}

// `m` in every format must fail at node / element `index` (0-based) of its file,
// with `what` in the message (and, for an overlap, the other element's FILE:LINE).
void check_mesh_error(const std::string& name, const TestMesh& m, bool at_node, int index, const std::string& what,
                      int other_element = -1) {
  for (Format format : kFormats) {
    const Written w = write_mesh(name, m, format);
    double measure;
    const std::string message = read_domain(w.path, measure);
    const std::string at = (at_node ? w.node_file : w.element_file) + ":" +
                           std::to_string((at_node ? w.node_line : w.element_line)[index]) + ":";
    CAPTURE(w.path);
    CAPTURE(message);
    CHECK(message.rfind(at, 0) == 0);
    CHECK(message.find(what) != std::string::npos);
    if (other_element >= 0)
      CHECK(message.find(w.element_file + ":" + std::to_string(w.element_line[other_element]) + " ") !=
            std::string::npos);
    w.remove();
  }
}

// `m` in every format is accepted with the given measure (closed form).
void check_mesh_measure(const std::string& name, const TestMesh& m, double expected) {
  for (Format format : kFormats) {
    const Written w = write_mesh(name, m, format);
    double measure;
    const std::string message = read_domain(w.path, measure);
    CAPTURE(w.path);
    CHECK(message == "");
    CHECK(measure == doctest::Approx(expected).epsilon(1e-14));
    w.remove();
  }
}

}  // namespace

TEST_CASE("mesh readers: coincident nodes used by elements are an error naming the second node") {
  // The fuzz finding: nodes 3 and 4 at one position, triangles (1,2,3) and (1,2,4).
  check_mesh_error("coincident2", {2, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0}}, {{1, 2, 3}, {1, 2, 4}}}, true, 3,
                   "coincides with the node at");
  // Within 1e-12 of the extent counts as one position: the square's diagonal split
  // at a second copy of its corner (1, 1).
  TestMesh square = unit_square();
  square.node.push_back({1, 1 + 1e-14, 0});
  square.element[1] = {1, 5, 4};
  check_mesh_error("near2", square, true, 4, "coincides with the node at");
  // A tetrahedron of the cube on a copy of corner (1, 1, 1).
  TestMesh cube = unit_cube();
  cube.node.push_back({1, 1, 1});
  cube.element[4] = {2, 5, 6, 9};
  check_mesh_error("coincident3", cube, true, 8, "coincides with the node at");
  // A node at another's position that no element uses is harmless.
  TestMesh unused = unit_square();
  unused.node.push_back({1, 1, 0});
  check_mesh_measure("unused2", unused, 1);
}

TEST_CASE("mesh readers: an element on the same nodes as another is a duplicate") {
  TestMesh square = unit_square();
  square.element.push_back({3, 1, 2});  // element 1 rotated: same orientation
  check_mesh_error("duplicate2", square, false, 2, "duplicate element");
  TestMesh cube = unit_cube();
  cube.element.push_back({4, 2, 8, 3});  // element 2 (2, 4, 3, 8), evenly permuted
  check_mesh_error("duplicate3", cube, false, 5, "duplicate element");
}

TEST_CASE("mesh readers: elements whose interiors intersect are an error naming both") {
  // A triangle on three new nodes across the square's diagonal: it overlaps both
  // triangles; the first pair found is (element 1, element 3).
  TestMesh square = unit_square();
  square.node.insert(square.node.end(), {{0.2, 0.2, 0}, {0.6, 0.2, 0}, {0.2, 0.6, 0}});
  square.element.push_back({5, 6, 7});
  check_mesh_error("overlap2", square, false, 2, "overlap", 0);
  // Two triangles crossing like a star of David, no node shared, no vertex inside
  // the other: only the edge normals tell.
  check_mesh_error("star2",
                   {2, {{0, 0, 0}, {2, 0, 0}, {1, 1.8, 0}, {0, 1.2, 0}, {1, -0.6, 0}, {2, 1.2, 0}}, {{1, 2, 3}, {4, 5, 6}}},
                   false, 1, "overlap", 0);
  // A small tetrahedron inside the cube, on four new nodes.
  TestMesh cube = unit_cube();
  cube.node.insert(cube.node.end(), {{0.3, 0.3, 0.3}, {0.5, 0.3, 0.3}, {0.3, 0.5, 0.3}, {0.3, 0.3, 0.5}});
  cube.element.push_back({9, 10, 11, 12});
  check_mesh_error("overlap3", cube, false, 5, "overlap");
  // Two tetrahedra whose edges cross through each other's interior, no vertex of
  // either inside the other (the edge-edge axes decide).
  check_mesh_error("cross3",
                   {3,
                    {{-1, 0, -0.1}, {1, 0, -0.1}, {0, 0.2, 1}, {0, -0.2, 1}, {0, -1, 0.1}, {0, 1, 0.1}, {-0.2, 0, -1}, {0.2, 0, -1}},
                    {{1, 2, 3, 4}, {5, 6, 8, 7}}},
                   false, 1, "overlap", 0);
}

TEST_CASE("mesh readers: elements that only touch are accepted, with the measure of their union") {
  check_mesh_measure("square2", unit_square(), 1);
  check_mesh_measure("cube3", unit_cube(), 1);
  // Two triangles touching at one vertex, their boxes overlapping (area 1 + 1).
  check_mesh_measure("bowtie2", {2, {{0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {2, 2, 0}, {0, 2, 0}}, {{1, 2, 3}, {3, 4, 5}}}, 2);
  // A hanging node: the square [0,2]^2 as one triangle against two, whose common
  // vertex (1, 1) lies on the first one's hypotenuse (non-conforming, not overlapping).
  check_mesh_measure("hanging2",
                     {2, {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {2, 2, 0}, {1, 1, 0}}, {{1, 2, 3}, {2, 4, 5}, {5, 4, 3}}}, 4);
  // Far from the origin: shared faces must still not count as overlaps.
  TestMesh far = unit_cube();
  for (auto& p : far.node) p = {p[0] + 1e6, p[1] - 3e5, p[2] + 7e5};
  check_mesh_measure("far3", far, 1);
}

TEST_CASE("mesh readers: the shipped meshes pass the overlap checks") {
  // The L bracket (data/bracket.geo): two boxes, 1.2 + 1.2 - 0.3 = 2.1 in volume, less two
  // bolt holes of radius 0.3 and depth 0.5; the mesh's holes are polygons inside
  // the circles, so its volume lies between 2.1 - 0.09 pi and 2.1 - 0.9 * 0.09 pi.
  const Domain3 bracket = mesh_file_domain<3>(std::string(OPD_TEST_DATA) + "/../../data/bracket.msh");
  const double pi = std::acos(-1.0);
  CHECK(bracket.measure() > 2.1 - 0.09 * pi);
  CHECK(bracket.measure() < 2.1 - 0.9 * 0.09 * pi);
  // The L block (3 unit cubes) in all three formats, and the square with two holes.
  for (const char* name : {"lblock.msh", "lblock.mesh", "lblock_tetgen.node"})
    CHECK(mesh_file_domain<3>(data(name)).measure() == doctest::Approx(3).epsilon(1e-12));
  const Domain2 holes = mesh_file_domain<2>(data("square_two_holes.msh"));
  CHECK(holes.measure() > 0.85);
}

TEST_CASE("2D meshes thinner than 1e-6 of their extent are refused, and at the limit their cells keep the area to 1e-9") {
  // A triangle L long along the diagonal, of twice its area `twice`: refused
  // below 1e-6 L^2 (each side's extent is L / sqrt 2, so the limit is at
  // twice = 0.5e-6 L^2), with the file's name; just above, partitioned by a
  // few sites to 1e-9 of its area (the rounding of its turned coordinates).
  const double L = 1e8, side = L / std::sqrt(2.0);
  for (double ratio : {0.4e-6, 0.6e-6}) {
    const double twice = ratio * L * L;
    // Vertices (0, 0), (side, side) and the apex at distance twice / L off the diagonal.
    const double off = twice / L / std::sqrt(2.0);
    char text[256];
    std::snprintf(text, sizeof text, "3 2 0 0\n1 0 0\n2 %.17g %.17g\n3 %.17g %.17g\n", side, side, 0.3 * side - off,
                  0.3 * side + off);
    const std::string node = write_temp("thin.node", text);
    const std::string ele = write_temp("thin.ele", "1 3 0\n1 1 2 3\n");
    if (ratio < 0.5e-6) {
      std::string message;
      try {
        mesh_file_domain<2>(node);
      } catch (const std::invalid_argument& e) {
        message = e.what();
      }
      CHECK(message.rfind(node + ": ", 0) == 0);
      CHECK(message.find("zero area") != std::string::npos);
    } else {
      const Domain2 domain = mesh_file_domain<2>(node);
      CHECK(std::abs(domain.measure() - twice / 2) <= 1e-12 * twice);
      const Box<2>& box = domain.bounding_box();
      Points<2> sites(2, 3);
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 2; ++a) sites(a, k) = box.lo[a] + (box.hi[a] - box.lo[a]) * (0.2 + 0.3 * ((k + a) % 3));
      PowerDiagram2 diagram;
      diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1});
      CHECK(std::abs(diagram.total_measure() - domain.measure()) <= 1e-9 * domain.measure());
    }
    std::remove(node.c_str());
    std::remove(ele.c_str());
  }
}
