#include "opd/data_field.h"

#include <sstream>
#include <stdexcept>
#include <vector>

#include "opd/field_factory.h"
#include "opd/image_field.h"
#include "opd/image_reader.h"
#include "opd/mesh_field.h"
#include "opd/nodal_data_reader.h"

namespace opd {

namespace {

bool spec_starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

struct ImageSpec {
  std::string file, channel = "luma";
};

ImageSpec parse_image_spec(const std::string& spec) {
  ImageSpec out;
  std::string rest = spec.substr(6);
  while (true) {
    const std::size_t comma = rest.rfind(',');
    if (comma == std::string::npos) break;
    const std::string option = rest.substr(comma + 1);
    const std::size_t eq = option.find('=');
    if (eq == std::string::npos) break;
    const std::string key = option.substr(0, eq), value = option.substr(eq + 1);
    if (key == "channel") {
      if (value != "luma" && value != "r" && value != "g" && value != "b" && value != "a")
        throw std::invalid_argument("field \"" + spec + "\": unknown channel \"" + value + "\" (luma, r, g, b or a)");
      out.channel = value;
    } else {
      throw std::invalid_argument("field \"" + spec + "\": unknown image option \"" + key + "\" (known: channel)");
    }
    rest.resize(comma);
  }
  if (rest.empty()) throw std::invalid_argument("field \"" + spec + "\": no file after image:");
  out.file = rest;
  return out;
}

struct DataSpec {
  std::string file, name;
};

DataSpec parse_data_spec(const std::string& spec) {
  DataSpec out;
  const std::string rest = spec.substr(6);
  for (const char* ext : {".msh:", ".vtu:"}) {
    const std::size_t at = rest.rfind(ext);
    if (at != std::string::npos) {
      out.file = rest.substr(0, at + 4);
      out.name = rest.substr(at + 5);
      if (out.name.empty()) throw std::invalid_argument("field \"" + spec + "\": empty NAME after ':'");
      return out;
    }
  }
  out.file = rest;
  if (out.file.empty()) throw std::invalid_argument("field \"" + spec + "\": no file after field:");
  return out;
}

std::string spec_number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

bool is_image_spec(const std::string& spec) { return spec_starts_with(spec, "image:"); }
bool is_data_field_spec(const std::string& spec) { return is_image_spec(spec) || spec_starts_with(spec, "field:"); }

std::string image_domain_spec(const std::string& spec) {
  const ImageSpec s = parse_image_spec(spec);
  const auto [w, h] = image_size(s.file);
  return "box:0," + spec_number(double(w) / h) + ",0,1";
}

std::unique_ptr<ScalarField> make_field(const std::string& spec, const FieldContext& context) {
  if (is_image_spec(spec)) {
    if (context.dimension != 2)
      throw std::invalid_argument("field \"" + spec + "\": an image is a 2D field, the domain is " +
                                  std::to_string(context.dimension) + "D");
    const ImageSpec s = parse_image_spec(spec);
    GrayImage image = read_image(s.file, s.channel);
    const Box<2> box = context.image_box ? *context.image_box
                                         : Box<2>{Vec2(0, 0), Vec2(double(image.width) / image.height, 1)};
    return std::make_unique<ImageField>(std::move(image), box, spec);
  }
  if (spec_starts_with(spec, "field:")) {
    const DataSpec s = parse_data_spec(spec);
    NodalData data = read_nodal_data(s.file, s.name);
    if (data.mesh.dimension != context.dimension)
      throw std::invalid_argument(s.file + ": the data mesh is " + std::to_string(data.mesh.dimension) + "D (" +
                                  (data.mesh.dimension == 2 ? "triangles" : "tetrahedra") + "), the domain " +
                                  std::to_string(context.dimension) + "D");
    const int n = int(data.mesh.points.size());
    if (data.mesh.dimension == 2) {
      Points<2> nodes(2, n);
      for (int k = 0; k < n; ++k) nodes.col(k) = data.mesh.points[k].head<2>();
      std::vector<MeshField2::Element> el;
      for (const auto& c : data.mesh.cells) el.push_back({c[0], c[1], c[2]});
      return std::make_unique<MeshField2>(std::move(nodes), std::move(el), std::move(data.values), spec);
    }
    Points<3> nodes(3, n);
    for (int k = 0; k < n; ++k) nodes.col(k) = data.mesh.points[k];
    return std::make_unique<MeshField3>(std::move(nodes), data.mesh.cells, std::move(data.values), spec);
  }
  return opd::make_field(spec);
}

}  // namespace opd
