// The readers under a comma-decimal locale, as a host program may set one.
// Run by run.sh, which builds the de_DE.UTF-8 locale into a folder of its
// own (LOCPATH) first; exits non-zero on any failure, and when the locale
// cannot be set at all (that would make the test meaningless).
#include <clocale>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "opd/domain_spec.h"
#include "opd/field_factory.h"
#include "opd/mesh_reader.h"
#include "opd/polygon_reader.h"
#include "opd/scalar_field.h"

namespace {

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAIL", what.c_str());
  failures += !ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: locale_numbers SCRATCH_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  if (!std::setlocale(LC_ALL, "de_DE.UTF-8")) {
    std::printf("FAIL: cannot set the de_DE.UTF-8 locale (LOCPATH=%s)\n", std::getenv("LOCPATH") ? std::getenv("LOCPATH") : "");
    return 1;
  }
  // The locale is in force: the C library now reads "0.5" as 0.
  check(std::strtod("0.5", nullptr) == 0.0 && std::strtod("0,5", nullptr) == 0.5,
        "strtod follows the comma-decimal locale (the hazard is real)");
  try {
    const opd::Domain2 box = opd::parse_domain<2>("box:-0.5,0.5,-1.25,1.25");
    check(box.measure() == 2.5, "domain spec box:-0.5,0.5,-1.25,1.25 has measure 2.5");
  } catch (const std::exception& e) {
    check(false, std::string("domain spec: ") + e.what());
  }
  try {
    const std::string path = dir + "/triangle.polygon";
    std::ofstream(path) << "0 0\n1.5 0\n0 0.5\n";
    const opd::Domain2 d = opd::polygon_file_domain(path);
    check(std::abs(d.measure() - 0.375) < 1e-15, "polygon file with decimals has area 0.375");
  } catch (const std::exception& e) {
    check(false, std::string("polygon file: ") + e.what());
  }
  try {
    const std::string path = dir + "/square.mesh";
    std::ofstream(path) << "MeshVersionFormatted 1\nDimension 3\nVertices\n4\n0 0 0 0\n0.5 0 0 0\n0.5 0.5 0 0\n0 0.5 0 0\n"
                           "Triangles\n2\n1 2 3 0\n1 3 4 0\nEnd\n";
    const opd::Domain2 d = opd::mesh_file_domain<2>(path);
    check(std::abs(d.measure() - 0.25) < 1e-15, "Medit mesh with decimals has area 0.25");
  } catch (const std::exception& e) {
    check(false, std::string("mesh file: ") + e.what());
  }
  try {
    const auto f = opd::make_field("0.5*x+0.25");
    check(std::abs(f->value(1, 0) - 0.75) < 1e-15, "formula 0.5*x+0.25 at x = 1 is 0.75");
  } catch (const std::exception& e) {
    check(false, std::string("formula: ") + e.what());
  }
  return failures == 0 ? 0 : 1;
}
