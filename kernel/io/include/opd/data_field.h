// Field specs that read files: the io layer's make_field, which also accepts
// every spec of fields' make_field (field_factory.h).
//
//   image:FILE[,channel=C]   an ImageField (image_field.h) of the PNG / PGM /
//                            PPM file (image_reader.h); C is luma (default),
//                            r, g, b or a. 2D only.
//   field:FILE[:NAME]        a MeshField (mesh_field.h) of the nodal data NAME
//                            of a .msh or .vtu file (nodal_data_reader.h);
//                            NAME may be left out when the file has one.
// FILE is everything up to the options: for image, trailing ",key=value"
// parts are options; for field, ":NAME" follows ".msh" / ".vtu".
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "opd/geometry.h"
#include "opd/scalar_field.h"

namespace opd {

struct FieldContext {
  int dimension = 2;  // of the domain the field is used on: a field: file must match it
  // The box an image is mapped onto (the domain's bounding box); none: the
  // image's own aspect, [0, W/H] x [0, 1].
  std::optional<Box<2>> image_box;
};

// The field of `spec`: image: and field: as above, anything else through
// fields' make_field(spec). Throws std::invalid_argument naming the spec or
// file and the reason (unreadable file, unknown option, an image on a 3D
// domain, a data mesh of the wrong dimension...).
std::unique_ptr<ScalarField> make_field(const std::string& spec, const FieldContext& context);

// True if `spec` reads a file (starts with "image:" or "field:").
bool is_image_spec(const std::string& spec);
bool is_data_field_spec(const std::string& spec);

// The default domain of an image spec: "box:0,A,0,1" with A = W / H.
std::string image_domain_spec(const std::string& spec);

}  // namespace opd
