// Polygon files: the format, and every malformed input named by file and line.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "opd/domain_spec.h"
#include "opd/polygon_reader.h"
#include "opd/power_diagram.h"
#include "test_support.h"

using namespace opd;

namespace {

using opd::test::write_temp;

// read_polygon_file(text) throws, its message starting with "FILE:LINE:" and containing `what`.
void check_error(const std::string& text, int line, const std::string& what) {
  opd::test::check_file_error("bad.polygon", text, line, what, [](const std::string& path) { read_polygon_file(path); });
}

}  // namespace

TEST_CASE("polygon files: loops, keywords, comments, closed loops, a convex loop is one piece") {
  const std::string path = write_temp("ok.polygon",
                                      "# square with a hole, blank-line separated\n"
                                      "0,0\n4 0\n4 4\n0 4\n0 0\n"
                                      "\n"
                                      "1 1\n1 2\n2 2   # comment\n2 1\n");
  const PolygonWithHoles p = read_polygon_file(path);
  REQUIRE(p.loops.size() == 2);
  CHECK(p.loops[0].size() == 4);  // the closing repeat is dropped
  CHECK(p.lines[1][0] == 8);
  const Domain2 d = polygon_domain(p, path);
  CHECK(std::abs(d.measure() - 15) < 1e-13);
  CHECK(d.contains(Vec2(0.5, 0.5)));
  CHECK(!d.contains(Vec2(1.5, 1.5)));
  CHECK(!d.contains(Vec2(5, 1)));
  const std::string convex = write_temp("convex.polygon", "0 0\n1 0\n1 1\n0 1\n");
  CHECK(polygon_file_domain(convex).is_convex());
  CHECK(parse_domain<2>("polygon:" + convex).is_convex());
  CHECK(domain_spec_dimension("polygon:" + path) == 2);
  std::remove(path.c_str());
  std::remove(convex.c_str());
}

TEST_CASE("malformed polygons: a clear error naming the file and the line") {
  check_error("0 0\n1 0\nx 1\n", 3, "not a finite number");
  check_error("0 0\n1 0\n1 1 1\n", 3, "expected a vertex");
  check_error("0 0\n1 0\n\n0 1\n", 1, "needs at least 3");
  check_error("0 0\n1 0\n1 0\n0 1\n", 3, "repeats the previous");
  check_error("0 0\n1 0\n2 0\n", 1, "zero area");
  // fuzz_polygon_reader: 3e-13 wide, 10 long: below what the cell builder resolves
  // (cells summed to twice its area); 1 wide and 1.1e8 long, cells 3e-9 short.
  check_error("3e-13 0\n0 10\n0 1\n", 1, "zero area");
  check_error("0 0\n1 0\n1 1\n0 0110101001\n", 1, "zero area");
  // fuzz_polygon_reader: a notched triangle 2 wide and 1.1e7 long, cells 3e-9 short.
  check_error("0 0\n1 0\n2 0\n0 11010101\n.3 0.4\n", 1, "zero area");
  // A bow tie: the edge from line 3 crosses the edge from line 1.
  check_error("0 0\n2 2\n2 0\n0 1\n", 3, "self-intersecting");
  // A figure eight touching itself at a vertex.
  check_error("0 0\n2 0\n1 1\n2 2\n0 2\n1 1\n", 5, "self-intersecting");
  check_error("0 0\n2 0\n2 2\n0 2\nhole\n3 3\n4 3\n4 4\n", 6, "outside the outer loop");
  check_error("0 0\n2 0\n2 2\n0 2\nhole\n1 1\n3 1\n1 1.5\n", 6, "loops cross");
  check_error("0 0\n4 0\n4 4\n0 4\nhole\n1 1\n3 1\n3 3\n1 3\nhole\n1.5 1.5\n2 1.5\n2 2\n", 11, "inside hole");
  check_error("hole\n0 0\n", 1, "a hole before the outer loop");
  check_error("# nothing\n", 1, "no vertex");
  CHECK_THROWS_WITH_AS(read_polygon_file("/nonexistent/x.polygon"), doctest::Contains("cannot open"),
                       std::invalid_argument);
  CHECK_THROWS_WITH_AS(parse_domain<2>("polygon:"), doctest::Contains("no file name"), std::invalid_argument);
}

TEST_CASE("an edge of slope 1e-9 is not an axis-aligned face (fuzz_polygon_reader)") {
  // Its unit normal (-1, 1.25e-9) has a first component of exactly -1 in double
  // precision: the edge was taken for the box face x = 0, and the cells of three
  // sites covered the whole box, twice the triangle's area. (The reader now
  // refuses so thin a loop; the piece is built directly.)
  const std::vector<Vec2> points = {Vec2(0, 0), Vec2(1, 2), Vec2(1, 8e8)};
  CHECK_THROWS_WITH_AS(polygon_file_domain(write_temp("slope.polygon", "0 0\n1 2\n1 8E8\n")),
                       doctest::Contains("zero area"), std::invalid_argument);
  std::remove(write_temp("slope.polygon", "").c_str());
  const double area = 0.5 * (8e8 - 2);  // base 8e8 - 2 on x = 1, height 1
  Points<2> sites(2, 3);
  sites << 0.2, 0.5, 0.8, 2e8, 4e8, 6e8;
  PowerDiagram2 diagram;
  const Domain2 domain = convex_polygons_domain(points, {{0, 1, 2}}, "triangle");
  CHECK(domain.measure() == doctest::Approx(area).epsilon(1e-12));
  diagram.compute(sites, Eigen::VectorXd(), domain);
  CHECK(diagram.total_measure() == doctest::Approx(area).epsilon(1e-7));
}

TEST_CASE("a loop just thicker than the limit is partitioned to 1e-9 (fuzz_polygon_reader's notched triangle)") {
  // The fuzz finding scaled down to 1e6 long: twice its area is 1.7e-6 of its
  // longest edge squared, above the reader's 1e-6. Its area by hand: the triangle
  // (0,0), (2,0), (0,L) less the notch (0,0), (0,L), (0.3,0.4), less the hole.
  const double L = 1e6;
  const std::string path = write_temp("notch.polygon",
                                      "0 0\n1 0\n2 0\n0 1000000\n.3 0.4\nhole\n0.55 0.5\n0.55 0.7\n0.85 0.7\n0.85 0.5\n");
  const Domain2 domain = polygon_file_domain(path);
  std::remove(path.c_str());
  const double area = L - 0.5 * 0.3 * L - 0.3 * 0.2;
  CHECK(domain.measure() == doctest::Approx(area).epsilon(1e-12));
  for (int n : {3, 50}) {
    Points<2> sites(2, n);
    for (int k = 0; k < n; ++k) sites.col(k) = Vec2(0.2 + 1.5 * ((k * 7) % n) / n, L * (k + 0.5) / n * 0.9);
    PowerDiagram2 diagram;
    diagram.compute(sites, Eigen::VectorXd(), domain);
    CAPTURE(n);
    CHECK(std::abs(diagram.total_measure() - area) <= 1e-9 * area);
  }
}

TEST_CASE("a reflex vertex 1.3e-14 off its neighbours' segment is not merged into a convex piece (fuzz_polygon_reader)") {
  // (0, 0), (40000, 2), (1.3e-14, 1), (0, 1): the orientation at (1.3e-14, 1)
  // rounds to 0, so Hertel–Mehlhorn merged the two triangles into that
  // quadrilateral, whose edge of length 1.3e-14 has (40000, 2) a unit outside
  // its line; convex_polygons_domain then refused "polygon 0 is not convex"
  // (a message without the file's name:line). Its area by hand: twice it is
  // 40000 * 1 + 1.3e-14 * 1 (the fan from (0, 0)).
  const std::string path = write_temp("reflex.polygon", "0 0\n0040000 2\n13e-15 1\n0 1\n");
  const Domain2 domain = polygon_file_domain(path);
  std::remove(path.c_str());
  const double area = 0.5 * (40000.0 + 1.3e-14);
  CHECK(std::abs(domain.measure() - area) <= 1e-15 * area);
  Points<2> sites(2, 3);
  sites << 8000, 20000, 32000, 1, 1.6, 0.4;
  PowerDiagram2 diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1});
  CHECK(std::abs(diagram.total_measure() - area) <= 1e-12 * area);
}

TEST_CASE("a reflex vertex 2.7e-12 off its neighbours' segment in a piece 4e14 long (fuzz_polygon_reader)") {
  // The same reflex vertex (1.3e-14, 1) with (4e14, 0) in the merged piece:
  // 1e-12 of that piece's extent (400) let (4005001, 210), 209 outside the
  // line of the edge of length 1.3e-14, pass as convex, and the piece's
  // half-plane y <= 1 cut away 4e16 of area (2.6e-7 of the domain's).
  const std::vector<Vec2> loop = {Vec2(0, 0),           Vec2(100, 0),      Vec2(4e14, 0), Vec2(40000001, 8e8),
                                  Vec2(4005001, 210), Vec2(1.3e-14, 1), Vec2(0, 1)};
  long double twice = 0;  // the shoelace sum in long double (the reference)
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec2 &a = loop[k], &b = loop[(k + 1) % loop.size()];
    twice += (long double)a.x() * b.y() - (long double)b.x() * a.y();
  }
  const double area = double(twice / 2);
  const std::string path = write_temp("reflex_long.polygon",
                                      "0 0\n100 0\n400000000000000 0\n40000001 8E08\n4005001 210\n13e-15 1\n0 1\n");
  const Domain2 domain = polygon_file_domain(path);
  std::remove(path.c_str());
  CHECK(std::abs(domain.measure() - area) <= 1e-14 * area);
  Points<2> sites(2, 3);  // where fuzz_polygon_reader puts them
  sites << 8e13, 2e14, 3.2e14, 4e8, 6.4e8, 1.6e8;
  PowerDiagram2 diagram;
  diagram.compute(sites, Eigen::VectorXd(), domain, DiagramOptions{1});
  CHECK(std::abs(diagram.total_measure() - area) <= 1e-12 * area);
}
