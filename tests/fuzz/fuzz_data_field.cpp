// libFuzzer harness: the files that become fields (data_field.h): images
// (image_reader.h: PNG through libpng, PGM / PPM) and nodal data on a mesh
// (nodal_data_reader.h: Gmsh $NodeData, VTU point data).
//
// The first byte picks the reader (0: image, 1: .msh data, 2: .vtu data), the
// rest is the file. Any bytes either give a field or throw
// std::invalid_argument whose message begins with the file's name. An image
// must have values in [0, 1] and be finite wherever it is evaluated; a mesh
// field finite at its own nodes.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "opd/data_field.h"
#include "opd/image_field.h"
#include "opd/mesh_field.h"
#include "scratch_dir.h"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_data_field: %s\n", what);
  std::abort();
}

opd_fuzz::ScratchDir scratch;
const std::string image_path = scratch.path("image"), msh_path = scratch.path("data.msh"),
                  vtu_path = scratch.path("data.vtu");
const std::string spec_of[3] = {"image:" + image_path, "field:" + msh_path, "field:" + vtu_path};

template <int D>
void check_mesh(const opd::MeshField<D>& f) {
  for (int k = 0; k < f.node_count() && k < 50; ++k) {
    const opd::Vec<D> x = f.nodes().col(k);
    // A node no element uses is outside the mesh (NaN); one an element uses is not.
    const double v = D == 2 ? f.value(x[0], x[1]) : f.value(x[0], x[1], x[D - 1]);
    if (std::isinf(v)) fail("infinite value at a node");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 << 16) return 0;
  const int kind = data[0] % 3;
  const std::string& path = kind == 0 ? image_path : kind == 1 ? msh_path : vtu_path;
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) fail("cannot write the scratch file");
  if (size > 1 && std::fwrite(data + 1, 1, size - 1, file) != size - 1) fail("short write");
  std::fclose(file);
  std::unique_ptr<opd::ScalarField> f;
  try {
    f = opd::make_field(spec_of[kind], opd::FieldContext{});
  } catch (const std::invalid_argument& e) {
    // The readers name the file; MeshField names its spec ("field:FILE: element 3 has no area").
    if (!opd_fuzz::starts_with_untraced(e.what(), path) && !opd_fuzz::starts_with_untraced(e.what(), spec_of[kind]))
      fail("message without the file name");
    return 0;
  }
  if (const auto* image = dynamic_cast<const opd::ImageField*>(f.get())) {
    for (double v : image->image().value)
      if (!(v >= 0 && v <= 1)) fail("an image value outside [0, 1]");
    const opd::Box<2>& b = image->box();
    for (int k = 0; k < 5; ++k) {
      const double x = b.lo[0] + (b.hi[0] - b.lo[0]) * 0.23 * k, y = b.lo[1] + (b.hi[1] - b.lo[1]) * 0.19 * k;
      if (!std::isfinite(f->value(x, y))) fail("an image field not finite on its box");
    }
  } else if (const auto* m2 = dynamic_cast<const opd::MeshField<2>*>(f.get())) {
    check_mesh(*m2);
  } else if (const auto* m3 = dynamic_cast<const opd::MeshField<3>*>(f.get())) {
    check_mesh(*m3);
  } else {
    fail("neither an image nor a mesh field");
  }
  return 0;
}
