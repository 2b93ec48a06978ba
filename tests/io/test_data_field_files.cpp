// Image and mesh-data files as fields: files written here (PNG through libpng
// directly, PGM / PPM / MSH / VTU by hand) of known functions, read back
// through io's make_field; energies against the closed forms on the same
// sites; malformed files are errors naming the file and the reason.
#include <doctest/doctest.h>

#include <png.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "opd/data_field.h"
#include "opd/energy.h"
#include "opd/formula_field.h"
#include "opd/image_field.h"
#include "opd/image_reader.h"
#include "opd/mesh_field.h"
#include "opd/nodal_data_reader.h"
#include "opd/reference_energy.h"
#include "test_support.h"

using namespace opd;

namespace {

std::string dff_temp_path(const std::string& name) {
  return "/tmp/opd_test_" + std::to_string(::getpid()) + "_" + name;
}

// Samples in [0, 1] of g at the pixel centres of [0, W/H] x [0, 1], row 0 the top.
std::vector<double> dff_samples(int w, int h, const std::function<double(double, double)>& g) {
  std::vector<double> v;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) v.push_back(g((i + 0.5) / h, 1 - (j + 0.5) / h));
  return v;
}

// A grey PNG of `depth` bits (8 or 16) through libpng's writer.
void dff_write_png(const std::string& path, int w, int h, const std::vector<double>& v, int depth, int colour = 0) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  REQUIRE(file);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  REQUIRE(!setjmp(png_jmpbuf(png)));
  png_init_io(png, file);
  const int channels = colour ? 3 : 1;
  png_set_IHDR(png, info, w, h, depth, colour ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int bytes = depth / 8, max = (1 << depth) - 1;
  std::vector<unsigned char> row(std::size_t(w) * channels * bytes);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i)
      for (int c = 0; c < channels; ++c) {
        // Colour: the grey in G, zero in R and B (so the g channel is the grey).
        const long s = (!colour || c == 1) ? std::lround(v[std::size_t(j) * w + i] * max) : 0;
        unsigned char* p = row.data() + (std::size_t(i) * channels + c) * bytes;
        if (bytes == 2) {
          p[0] = static_cast<unsigned char>(s >> 8);
          p[1] = static_cast<unsigned char>(s & 255);
        } else {
          p[0] = static_cast<unsigned char>(s);
        }
      }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(file);
}

void dff_write_pgm(const std::string& path, int w, int h, const std::vector<double>& v, int maxval, bool ascii) {
  std::ofstream out(path, std::ios::binary);
  out << (ascii ? "P2" : "P5") << "\n# written by the test\n" << w << ' ' << h << '\n' << maxval << '\n';
  for (double x : v) {
    const long s = std::lround(x * maxval);
    if (ascii) out << s << '\n';
    else if (maxval > 255) out << char(s >> 8) << char(s & 255);
    else out << char(s);
  }
}

std::string dff_error_of(const std::string& spec, const FieldContext& context = {}) {
  try {
    make_field(spec, context);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

void dff_write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Energies of the same sites under two fields, with the reference rule.
double dff_reference(const Points<2>& sites, const Domain2& domain, const ScalarField& f) {
  PowerDiagram<2> diagram;
  diagram.compute(sites, Eigen::VectorXd::Zero(sites.cols()), domain);
  return reference_energy<2>(diagram, sites, f, nullptr, 0).cells.energy;
}

}  // namespace

TEST_CASE("image files: 16-bit PNG and PGM of sin cos give the closed form's energies within 1%") {
  const int n = 512;
  const std::string formula = "0.5+0.3*sin(6.283185307179586*x)*cos(6.283185307179586*y)+0.1*y";
  const FormulaField analytic(formula);
  const std::vector<double> v = dff_samples(n, n, [&](double x, double y) { return analytic.value(x, y); });
  const std::string png = dff_temp_path("sincos16.png"), pgm = dff_temp_path("sincos16.pgm");
  dff_write_png(png, n, n, v, 16);
  dff_write_pgm(pgm, n, n, v, 65535, false);
  const Domain2 domain = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  const auto s = opd::test::jittered<2>(6, 0, 1, 3, 0.0);
  const double closed = dff_reference(s.positions, domain, analytic);
  for (const std::string& file : {png, pgm}) {
    CAPTURE(file);
    const auto f = make_field("image:" + file, FieldContext{});
    const auto* image = dynamic_cast<const ImageField*>(f.get());
    REQUIRE(image);
    CHECK(image->box().hi[0] == 1);
    CHECK(image->image().width == n);
    CHECK(dff_reference(s.positions, domain, *f) == doctest::Approx(closed).epsilon(0.01));
    // Values within the 16-bit rounding plus the interpolant's O(h^3); y up is up.
    for (const Vec2& p : {Vec2(0.1, 0.9), Vec2(0.77, 0.21), Vec2(0.5, 0.05)})
      CHECK(std::abs(f->value(p[0], p[1]) - analytic.value(p[0], p[1])) < 2e-5);
    // Gradient within the interpolant's O(h^2) plus the 16-bit rounding (1/65535 per pixel of 1/512).
    std::vector<double> x = {0.3, 0.61}, y = {0.4, 0.83}, g(6), ga(6);
    f->gradients(PointBatch{x.data(), y.data(), nullptr, 2}, g.data());
    analytic.gradients(PointBatch{x.data(), y.data(), nullptr, 2}, ga.data());
    for (int k = 0; k < 6; ++k) CHECK(std::abs(g[k] - ga[k]) < 0.02);
  }
  std::remove(png.c_str());
  std::remove(pgm.c_str());
}

TEST_CASE("image files: 8 and 16 bits, PNG and PGM, ASCII and binary, grey and colour give one f") {
  const int w = 40, h = 20;
  const std::vector<double> v = dff_samples(w, h, [](double x, double y) { return 0.2 + 0.3 * x + 0.1 * y * y; });
  const std::string p8 = dff_temp_path("g8.png"), p16 = dff_temp_path("g16.png"), rgb = dff_temp_path("rgb.png"),
                    a2 = dff_temp_path("g.pgm"), p5 = dff_temp_path("g5.pgm"), ppm = dff_temp_path("c.ppm");
  dff_write_png(p8, w, h, v, 8);
  dff_write_png(p16, w, h, v, 16);
  dff_write_png(rgb, w, h, v, 8, 1);
  dff_write_pgm(a2, w, h, v, 255, true);
  dff_write_pgm(p5, w, h, v, 1000, false);
  {
    std::ofstream out(ppm, std::ios::binary);
    out << "P3\n" << w << ' ' << h << "\n255\n";
    for (double x : v) out << "0 " << std::lround(x * 255) << " 0\n";
  }
  const GrayImage reference16 = read_image(p16);
  for (int k = 0; k < w * h; ++k) CHECK(std::abs(reference16.value[k] - v[k]) <= 0.5 / 65535 + 1e-12);
  CHECK(reference16.width == w);
  CHECK(reference16.height == h);
  for (const std::string& file : {p8, a2}) {
    const GrayImage g = read_image(file);
    for (int k = 0; k < w * h; ++k) CHECK(std::abs(g.value[k] - v[k]) <= 0.5 / 255 + 1e-12);
  }
  const GrayImage g1000 = read_image(p5);
  for (int k = 0; k < w * h; ++k) CHECK(std::abs(g1000.value[k] - v[k]) <= 0.5 / 1000 + 1e-12);
  for (const std::string& file : {rgb, ppm}) {
    const GrayImage green = read_image(file, "g"), luma = read_image(file), red = read_image(file, "r");
    for (int k = 0; k < w * h; ++k) {
      CHECK(std::abs(green.value[k] - v[k]) <= 0.5 / 255 + 1e-12);
      CHECK(luma.value[k] == doctest::Approx(0.7152 * green.value[k]));
      CHECK(red.value[k] == 0);
    }
  }
  // The default box is the image's aspect: [0, 2] x [0, 1].
  CHECK(image_domain_spec("image:" + p8) == "box:0,2,0,1");
  const auto f = make_field("image:" + p16, FieldContext{});
  CHECK(f->value(1.5, 0.25) == doctest::Approx(0.2 + 0.45 + 0.1 * 0.0625).epsilon(1e-4));
  // Mapped onto a given box instead.
  FieldContext on_box;
  on_box.image_box = Box<2>{Vec2(-1, -1), Vec2(1, 1)};
  const auto g = make_field("image:" + p16 + ",channel=luma", on_box);
  CHECK(g->value(0.5, 0) == doctest::Approx(f->value(1.5, 0.5)).epsilon(1e-9));
  for (const auto& file : {p8, p16, rgb, a2, p5, ppm}) std::remove(file.c_str());
}

TEST_CASE("image files: malformed files and specs are errors naming the file and the reason") {
  const std::vector<double> v(16 * 16, 0.5);
  const std::string png = dff_temp_path("ok.png");
  dff_write_png(png, 16, 16, v, 8);
  std::string bytes;
  {
    std::ifstream in(png, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  struct Case {
    std::string name, content, reason;
  };
  std::vector<Case> cases = {
      {"trunc.png", bytes.substr(0, bytes.size() / 2), "truncated"},
      {"header.png", bytes.substr(0, 20), "truncated"},
      {"magic.png", "GIF89a" + bytes.substr(6), "wrong magic"},
      {"empty.png", "", "empty file"},
      {"zero.pgm", "P5\n0 10\n255\n", "bad dimensions 0 x 10"},
      {"huge.pgm", "P5\n100000 100000\n255\n", "image too large"},
      {"maxval.pgm", "P2\n1 1\n70000\n5\n", "maximum value 70000 outside 1..65535"},
      {"short.pgm", "P5\n4 4\n255\n0123", "truncated file: 4 bytes of pixel data, 16 expected"},
      {"ascii.pgm", "P2\n2 2\n255\n1 2 3\n", "truncated file: 3 of 4 samples"},
      {"above.pgm", "P2\n1 1\n10\n11\n", "above the maximum 10"},
      {"letters.pgm", "P2\nab 2\n255\n", "expected the width"},
  };
  // A corrupted CRC in the IHDR chunk.
  std::string crc = bytes;
  crc[29] = char(crc[29] ^ 0x55);
  cases.push_back({"crc.png", crc, "bad PNG"});
  for (const Case& c : cases) {
    const std::string path = dff_temp_path(c.name);
    dff_write_text(path, c.content);
    const std::string message = dff_error_of("image:" + path);
    CAPTURE(c.name);
    CAPTURE(message);
    CHECK(message.rfind(path + ": ", 0) == 0);
    CHECK(message.find(c.reason) != std::string::npos);
    std::remove(path.c_str());
  }
  CHECK(dff_error_of("image:/nonexistent/x.png").find("/nonexistent/x.png: cannot open") == 0);
  CHECK(dff_error_of("image:" + png + ",channel=q").find("unknown channel \"q\"") != std::string::npos);
  CHECK(dff_error_of("image:" + png + ",gamma=2").find("unknown image option \"gamma\"") != std::string::npos);
  FieldContext three;
  three.dimension = 3;
  CHECK(dff_error_of("image:" + png, three).find("an image is a 2D field") != std::string::npos);
  std::remove(png.c_str());
}

namespace {

// An n x n grid of [0,1]^2 in two triangles per square, as Gmsh MSH 4 ASCII
// with node tags 1 + 2k (not 1..N) and `data` (name, values) sections.
std::string dff_gmsh_grid(int n, const std::vector<std::pair<std::string, std::function<double(double, double)>>>& data,
                      int drop_values = 0) {
  std::ostringstream s;
  s.precision(17);
  const int nodes = (n + 1) * (n + 1);
  s << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 " << nodes << " 1 " << 2 * nodes << "\n2 1 0 " << nodes << "\n";
  for (int k = 0; k < nodes; ++k) s << 1 + 2 * k << '\n';
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) s << double(i) / n << ' ' << double(j) / n << " 0\n";
  s << "$EndNodes\n$Elements\n1 " << 2 * n * n << " 1 " << 2 * n * n << "\n2 1 2 " << 2 * n * n << '\n';
  int e = 1;
  auto tag = [&](int i, int j) { return 1 + 2 * (j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s << e++ << ' ' << tag(i, j) << ' ' << tag(i + 1, j) << ' ' << tag(i + 1, j + 1) << '\n';
      s << e++ << ' ' << tag(i, j) << ' ' << tag(i + 1, j + 1) << ' ' << tag(i, j + 1) << '\n';
    }
  s << "$EndElements\n";
  for (const auto& [name, g] : data) {
    s << "$NodeData\n1\n\"" << name << "\"\n1\n0.0\n3\n0\n1\n" << nodes - drop_values << '\n';
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        if (j * (n + 1) + i < nodes - drop_values) s << tag(i, j) << ' ' << g(double(i) / n, double(j) / n) << '\n';
    s << "$EndNodeData\n";
  }
  return s.str();
}

}  // namespace

TEST_CASE("mesh data files: P1 data of a function on a fine mesh give its energies within 1%, derivatives recovered") {
  const std::string formula = "sin(3*x)*cos(2*y)+x*y";
  const FormulaField analytic(formula);
  auto g = [&](double x, double y) { return analytic.value(x, y); };
  const std::string msh = dff_temp_path("data.msh");
  dff_write_text(msh, dff_gmsh_grid(opd::test::kSanitized ? 100 : 150, {{"temperature", g}, {"other field", [](double x, double) { return x; }}}));
  const auto f = make_field("field:" + msh + ":temperature", FieldContext{});
  REQUIRE(dynamic_cast<const MeshField2*>(f.get()));
  const Domain2 domain = Domain2::box(Vec2(0, 0), Vec2(1, 1));
  const auto s = opd::test::jittered<2>(6, 0, 1, 3, 0.0);
  CHECK(dff_reference(s.positions, domain, *f) == doctest::Approx(dff_reference(s.positions, domain, analytic)).epsilon(0.01));
  std::vector<double> x = {0.3, 0.61, 0.9}, y = {0.4, 0.83, 0.1}, gr(9), ga(9), h(18), ha(18);
  f->gradients(PointBatch{x.data(), y.data(), nullptr, 3}, gr.data());
  analytic.gradients(PointBatch{x.data(), y.data(), nullptr, 3}, ga.data());
  f->hessians(PointBatch{x.data(), y.data(), nullptr, 3}, h.data());
  analytic.hessians(PointBatch{x.data(), y.data(), nullptr, 3}, ha.data());
  for (int k = 0; k < 9; ++k) CHECK(std::abs(gr[k] - ga[k]) < 1e-3 * 4);   // |grad| ~ 4, O(h^2)
  for (int k = 0; k < 18; ++k) CHECK(std::abs(h[k] - ha[k]) < 0.1);         // |H| ~ 10, O(h)
  // The second data set by name (with a space), and its value.
  CHECK(make_field("field:" + msh + ":other field", FieldContext{})->value(0.37, 0.5) == doctest::Approx(0.37));
  // VTU of the same data (ASCII), as meshio writes it.
  const NodalData d = read_nodal_data(msh, "temperature");
  const std::string vtu = dff_temp_path("data.vtu");
  {
    std::ofstream out(vtu);
    out.precision(17);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>\n"
        << "<Piece NumberOfPoints=\"" << d.mesh.points.size() << "\" NumberOfCells=\"" << d.mesh.cells.size() << "\">\n"
        << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Vec3& p : d.mesh.points) out << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
    out << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const auto& c : d.mesh.cells) out << c[0] << ' ' << c[1] << ' ' << c[2] << '\n';
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < d.mesh.cells.size(); ++c) out << 3 * (c + 1) << '\n';
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < d.mesh.cells.size(); ++c) out << "5\n";
    out << "</DataArray>\n</Cells>\n<PointData>\n<DataArray type=\"Float64\" Name=\"T\" format=\"ascii\">\n";
    for (double v : d.values) out << v << '\n';
    out << "</DataArray>\n</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  }
  const auto fv = make_field("field:" + vtu, FieldContext{});
  for (int k = 0; k < 3; ++k) CHECK(fv->value(x[k], y[k]) == doctest::Approx(f->value(x[k], y[k])).epsilon(1e-12));
  // Outside the data mesh: NaN, which the energy reports with the point.
  CHECK(std::isnan(f->value(1.5, 0.5)));
  const Domain2 larger = Domain2::box(Vec2(0, 0), Vec2(1.2, 1));
  std::string message;
  try {
    dff_reference(s.positions, larger, *f);
  } catch (const FieldError& e) {
    message = e.what();
  }
  CHECK(message.find("f = nan at (") != std::string::npos);
  std::remove(msh.c_str());
  std::remove(vtu.c_str());
}

TEST_CASE("mesh data files: missing names, count mismatches, bad tags and formats are errors naming the file") {
  auto one = [](double, double) { return 1.0; };
  const std::string msh = dff_temp_path("bad.msh");
  struct Case {
    std::string text, spec_suffix, reason;
  };
  std::string dup = dff_gmsh_grid(2, {{"u", one}});
  dup.replace(dup.rfind("\n1 1\n"), 5, "\n3 1\n");  // the value of node 1 given as node 3's, twice
  std::string stray = dff_gmsh_grid(2, {{"u", one}});
  stray.replace(stray.rfind("\n1 1\n"), 5, "\n4 1\n");  // tag 4 is no node (tags are odd)
  std::string vector_data = dff_gmsh_grid(2, {{"u", one}});
  vector_data.replace(vector_data.find("3\n0\n1\n9"), 7, "3\n0\n2\n9");
  const std::vector<Case> cases = {
      {dff_gmsh_grid(2, {{"u", one}}), ":v", "no $NodeData named \"v\" (the file has: \"u\")"},
      {dff_gmsh_grid(2, {}), "", "no $NodeData section (the file has: none)"},
      {dff_gmsh_grid(2, {{"u", one}, {"w", one}}), "", "several $NodeData names (\"u\", \"w\")"},
      {dff_gmsh_grid(2, {{"u", one}}, 2), ":u", "has values at 7 nodes, the mesh has 9 (node count mismatch)"},
      {dup, ":u", "node 3 has two values"},
      {stray, ":u", "node 4 is not in the mesh"},
      {vector_data, ":u", "has 2 components"},
      {dff_gmsh_grid(2, {{"u", one}}).substr(0, dff_gmsh_grid(2, {{"u", one}}).size() - 30), ":u", "unexpected end of file"},
  };
  for (const Case& c : cases) {
    dff_write_text(msh, c.text);
    const std::string message = dff_error_of("field:" + msh + c.spec_suffix);
    CAPTURE(message);
    CHECK(message.rfind(msh + ":", 0) == 0);
    CHECK(message.find(c.reason) != std::string::npos);
  }
  dff_write_text(msh, dff_gmsh_grid(2, {{"u", one}}));
  FieldContext three;
  three.dimension = 3;
  CHECK(dff_error_of("field:" + msh, three).find("the data mesh is 2D (triangles), the domain 3D") != std::string::npos);
  const std::string vtu = dff_temp_path("bad.vtu");
  dff_write_text(vtu, "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">"
                  "<PointData><DataArray Name=\"u\" format=\"binary\">AAAA</DataArray></PointData></Piece></UnstructuredGrid></VTKFile>");
  CHECK(dff_error_of("field:" + vtu + ":u").find("only ASCII VTU") != std::string::npos);
  dff_write_text(vtu, "<VTKFile type=\"PolyData\"></VTKFile>");
  CHECK(dff_error_of("field:" + vtu).find("not an UnstructuredGrid") != std::string::npos);
  CHECK(dff_error_of("field:" + dff_temp_path("x.txt")).find("unknown data file format") != std::string::npos);
  std::remove(msh.c_str());
  std::remove(vtu.c_str());
}
