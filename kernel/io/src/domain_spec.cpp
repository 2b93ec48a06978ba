#include "opd/domain_spec.h"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "opd/mesh_reader.h"
#include "opd/parse_number.h"
#include "opd/polygon_reader.h"

namespace opd {

namespace {

struct Spec {
  std::string kind;
  std::vector<double> numbers;
  std::string file;  // polygon:FILE, mesh:FILE
};

Spec split_spec(const std::string& spec) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos)
    throw std::invalid_argument("domain \"" + spec +
                                "\": expected KIND:NUMBERS or KIND:FILE, e.g. box:-1,1,-1,1 "
                                "(kinds: box, disk, ball, polygon, mesh)");
  Spec s{spec.substr(0, colon), {}, {}};
  if (s.kind != "box" && s.kind != "disk" && s.kind != "ball" && s.kind != "polygon" && s.kind != "mesh")
    throw std::invalid_argument("domain \"" + spec + "\": unknown kind \"" + s.kind +
                                "\" (known: box, disk, ball, polygon, mesh)");
  std::string rest = spec.substr(colon + 1);
  if (s.kind == "polygon" || s.kind == "mesh") {
    if (rest.empty()) throw std::invalid_argument("domain \"" + spec + "\": no file name after \"" + s.kind + ":\"");
    s.file = rest;
    return s;
  }
  std::size_t start = 0;
  while (true) {
    const auto comma = rest.find(',', start);
    const std::string token = rest.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::optional<double> value = parse_finite_double(token);
    if (!value)
      throw std::invalid_argument("domain \"" + spec + "\": \"" + token + "\" is not a finite number");
    s.numbers.push_back(*value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return s;
}

int integer_parameter(const std::string& spec, double value, const char* name) {
  if (value != std::floor(value) || std::abs(value) > 1e9)
    throw std::invalid_argument("domain \"" + spec + "\": " + name + " must be an integer");
  return int(value);
}

void expect_count(const std::string& spec, const Spec& s, std::size_t lo, std::size_t hi,
                  const char* form) {
  if (s.numbers.size() < lo || s.numbers.size() > hi)
    throw std::invalid_argument("domain \"" + spec + "\": expected " + form + ", got " +
                                std::to_string(s.numbers.size()) + " numbers");
}

// Prefixes a reader's or constructor's message with the spec it came from.
[[noreturn]] void rethrow_in_context(const std::string& spec, const std::invalid_argument& e) {
  const std::string what = e.what();
  if (what.rfind("domain \"", 0) == 0) throw e;
  throw std::invalid_argument("domain \"" + spec + "\": " + what);
}

}  // namespace

int domain_spec_dimension(const std::string& spec) {
  const Spec s = split_spec(spec);
  if (s.kind == "polygon") return 2;
  if (s.kind == "mesh") {
    try {
      return mesh_file_dimension(s.file);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("domain \"" + spec + "\": " + e.what());
    }
  }
  if (s.kind == "disk") return 2;
  if (s.kind == "ball") return 3;
  if (s.numbers.size() == 4) return 2;
  if (s.numbers.size() == 6) return 3;
  throw std::invalid_argument("domain \"" + spec +
                              "\": a box needs 4 numbers (x0,x1,y0,y1) or 6 (x0,x1,y0,y1,z0,z1), got " +
                              std::to_string(s.numbers.size()));
}

namespace {

// The domain of a split spec (errors as thrown by the constructors and readers).
Domain2 build_domain2(const std::string& spec, const Spec& s) {
  if (s.kind == "box") {
    expect_count(spec, s, 4, 4, "box:x0,x1,y0,y1");
    return Domain2::box(Vec2(s.numbers[0], s.numbers[2]), Vec2(s.numbers[1], s.numbers[3]));
  }
  if (s.kind == "disk") {
    expect_count(spec, s, 3, 4, "disk:cx,cy,r[,segments]");
    const int segments = s.numbers.size() > 3 ? integer_parameter(spec, s.numbers[3], "segments") : 64;
    return disk_domain(Vec2(s.numbers[0], s.numbers[1]), s.numbers[2], segments);
  }
  if (s.kind == "polygon") return polygon_file_domain(s.file);
  if (s.kind == "mesh") return mesh_file_domain<2>(s.file);
  throw std::invalid_argument("domain \"" + spec + "\": a " + s.kind + " is not a 2D domain");
}

Domain3 build_domain3(const std::string& spec, const Spec& s) {
  if (s.kind == "box") {
    expect_count(spec, s, 6, 6, "box:x0,x1,y0,y1,z0,z1");
    return Domain3::box(Vec3(s.numbers[0], s.numbers[2], s.numbers[4]), Vec3(s.numbers[1], s.numbers[3], s.numbers[5]));
  }
  if (s.kind == "ball") {
    expect_count(spec, s, 4, 5, "ball:cx,cy,cz,r[,level]");
    const int level = s.numbers.size() > 4 ? integer_parameter(spec, s.numbers[4], "level") : 2;
    return ball_domain(Vec3(s.numbers[0], s.numbers[1], s.numbers[2]), s.numbers[3], level);
  }
  if (s.kind == "mesh") return mesh_file_domain<3>(s.file);
  throw std::invalid_argument("domain \"" + spec + "\": a " + s.kind + " is not a 3D domain");
}

}  // namespace

template <int D>
Domain<D> parse_domain(const std::string& spec) {
  const Spec s = split_spec(spec);
  try {
    if constexpr (D == 2) {
      return build_domain2(spec, s);
    } else {
      return build_domain3(spec, s);
    }
  } catch (const std::invalid_argument& e) {
    rethrow_in_context(spec, e);
  }
}

template Domain2 parse_domain<2>(const std::string&);
template Domain3 parse_domain<3>(const std::string&);

}  // namespace opd
