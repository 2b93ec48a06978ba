// Inputs the fuzzers (tests/fuzz) found, each kept in tests/fuzz/corpus/ too. A
// regression here is a bug a user could trigger from the command line.
#include <doctest/doctest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "opd/domain_spec.h"
#include "opd/domain.h"
#include "opd/mesh_reader.h"

using namespace opd;

namespace {

double seconds_to_parse(const std::string& spec) {
  const auto start = std::chrono::steady_clock::now();
  if (domain_spec_dimension(spec) == 2)
    (void)parse_domain<2>(spec);
  else
    (void)parse_domain<3>(spec);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string message_of(const std::string& spec) {
  try {
    (void)seconds_to_parse(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace

TEST_CASE("fuzz_domain_spec: fine disks and balls are refused instead of hanging") {
  // Building them is quadratic in the face count: 1e6 segments hung, level 6 took 70 s.
  CHECK(message_of("disk:0,0,1,1000000").find("segments must be in [3, 1024]") != std::string::npos);
  CHECK(message_of("disk:0,0,1,1025").find("segments must be in [3, 1024]") != std::string::npos);
  CHECK(message_of("ball:2,2,3,4,4").find("level must be in [0, 3]") != std::string::npos);
  CHECK(message_of("ball:0,0,0,1,6").find("level must be in [0, 3]") != std::string::npos);
  // The finest allowed ones stay quick (generous bounds: sanitizer builds run this too).
  CHECK(seconds_to_parse("disk:0,0,1,1024") < 5.0);
  CHECK(seconds_to_parse("ball:0,0,0,1,3") < 5.0);
  CHECK(parse_domain<3>("ball:0,0,0,1,3").measure() == doctest::Approx(4.1527408170930551).epsilon(1e-12));
}

TEST_CASE("fuzz_domain_spec: domains whose measure or precision is lost are refused") {
  // A box whose measure overflows or underflows.
  CHECK(message_of("box:0,1e300,0,1e300").find("not a positive finite number") != std::string::npos);
  CHECK(message_of("box:0,1e-300,0,1e-300").find("not a positive finite number") != std::string::npos);
  CHECK(message_of("box:0,1e200,0,1e200,0,1e200").find("not a positive finite number") != std::string::npos);
  // A box of measure 1 but extents 1e-300 and 1e300.
  CHECK(message_of("box:0,1e-300,00,1e300").find("too flat") != std::string::npos);
  CHECK(parse_domain<2>("box:0,1e-6,0,1e5").measure() == doctest::Approx(0.1));
  // A ball of radius 1 centred at 1e11: its cells summed to the domain's measure only
  // within 4e-6. Now refused with the remedy; 1e6 away still works to ~1e-11.
  CHECK(message_of("ball:099999999999,101,1,01,0").find("too small for its distance from the origin") !=
        std::string::npos);
  CHECK(message_of("disk:1e8,0,1").find("too small for its distance from the origin") != std::string::npos);
  CHECK_THROWS_AS(parse_domain<2>("disk:1e11,0,1"), std::invalid_argument);
  // 1e8 away at level 1: refused before any clipping (the clipper's assertion
  // "dual triangulation is not closed" fired on the way to the check above).
  CHECK(message_of("ball:99100000,9999101,1,01,1").find("too small for its distance from the origin") !=
        std::string::npos);
  CHECK(parse_domain<3>("ball:1e6,0,0,1,0").measure() > 2.5);
  CHECK(parse_domain<2>("disk:1e6,0,1").measure() > 3.1);
  // Boxes keep full precision anywhere (no absolute half-spaces).
  CHECK(parse_domain<2>("box:1e15,1000000000000001,0,1").measure() == 1.0);
}

TEST_CASE("fuzz_mesh_reader: a huge announced node count fails on the missing nodes, allocating nothing") {
  // A 100-byte .msh announcing 1444444444 nodes in a block sized a vector of that
  // many tags up front (33 GB: out of memory).
  const std::string path = "/tmp/opd_test_" + std::to_string(::getpid()) + "_huge_count.msh";
  std::ofstream(path) << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n"
                         "2 1 0 41444444444 0\n\n3\n4\n0 0 0\n1 0 0\n1\n$EndlElements\n";
  CHECK_THROWS_AS(read_mesh_file(path), std::invalid_argument);
  std::remove(path.c_str());
}
