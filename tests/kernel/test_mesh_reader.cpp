// Mesh files (Gmsh 4 ASCII, Medit, TetGen): the same mesh in every format, and
// malformed files named by file and line.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

#include "opd/mesh_reader.h"

using namespace opd;

namespace {

std::string data(const std::string& name) { return std::string(OPD_TEST_DATA) + "/" + name; }

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/opd_test_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

void check_error(const std::string& name, const std::string& text, int line, const std::string& what) {
  const std::string path = write_temp(name, text);
  std::string message;
  try {
    const SimplexMesh m = read_mesh_file(path);
    if (m.dimension == 3) mesh_domain3(m, path);
    else mesh_domain2(m, path);
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  CAPTURE(text);
  CAPTURE(message);
  CHECK(message.rfind(path + ":" + std::to_string(line) + ":", 0) == 0);
  CHECK(message.find(what) != std::string::npos);
  std::remove(path.c_str());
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
  const Domain3 msh = mesh_file_domain3(data("lblock.msh"));
  const Domain3 medit = mesh_file_domain3(data("lblock.mesh"));
  const Domain3 tetgen = mesh_file_domain3(data("lblock_tetgen.ele"));
  CHECK(std::abs(msh.measure() - 3) < 1e-12);
  CHECK(std::abs(medit.measure() - 3) < 1e-12);
  CHECK(std::abs(tetgen.measure() - 3) < 1e-12);
  CHECK(mesh_file_dimension(data("lblock.msh")) == 3);
  CHECK(mesh_file_dimension(data("lblock_tetgen.node")) == 3);
  CHECK(domain_spec_dimension("mesh:" + data("lblock.mesh")) == 3);
  CHECK(domain_spec_dimension("mesh:" + data("square_two_holes.msh")) == 2);
  const Domain2 holes = parse_domain2("mesh:" + data("square_two_holes.msh"));
  CHECK(holes.measure() < 1);
  CHECK(holes.measure() > 0.85);
  CHECK(!holes.contains(Vec2(0.3, 0.3)));  // the disk hole
  CHECK(holes.contains(Vec2(0.1, 0.9)));
  CHECK(parse_domain3("mesh:" + data("lblock.msh")).contains(Vec3(0.5, 0.5, 0.5)));
  CHECK(!msh.contains(Vec3(0.5, 1.5, 0.5)));  // the missing quarter
  CHECK(msh.contains(Vec3(1.5, 1.5, 0.5)));
  CHECK_THROWS_WITH_AS(parse_domain2("mesh:" + data("lblock.msh")), doctest::Contains("3D"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(parse_domain3("mesh:" + data("square_two_holes.msh")), doctest::Contains("2D"),
                       std::invalid_argument);
}

TEST_CASE("a Gmsh cube: orientation is the mesh's, a negatively oriented mesh is flipped whole") {
  const std::string path = write_temp("cube.msh", gmsh_cube());
  const SimplexMesh m = read_mesh_file(path);
  REQUIRE(m.cells.size() == 5);
  const Domain3 d = mesh_domain3(m, path);
  CHECK(std::abs(d.measure() - 1) < 1e-14);
  // All five inverted: accepted, flipped.
  std::string all = gmsh_cube();
  SimplexMesh flipped = m;
  for (auto& c : flipped.cells) std::swap(c[0], c[1]);
  CHECK(signed_volume(flipped.points[flipped.cells[0][0]], flipped.points[flipped.cells[0][1]],
                      flipped.points[flipped.cells[0][2]], flipped.points[flipped.cells[0][3]]) < 0);
  CHECK(std::abs(mesh_domain3(flipped, path).measure() - 1) < 1e-14);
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
