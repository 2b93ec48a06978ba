// libFuzzer harness: the formula front end (make_field, hence FormulaField and muparser).
//
// Any text either becomes a field or throws std::invalid_argument; nothing else may
// escape, and a field must evaluate (NaN or Inf allowed: values() never throws) on 2D
// and 3D batches, through the finite-difference derivatives too, without any
// sanitizer report.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "opd/field_factory.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // user formulas are short; longer ones only slow the search
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::unique_ptr<opd::ScalarField> field;
  try {
    field = opd::make_field(text);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const double x[4] = {0.0, -1.0, 0.5, 1e3};
  const double y[4] = {0.0, 2.0, -0.25, -1e-3};
  const double z[4] = {0.0, 0.125, 3.0, -7.0};
  double out[6 * 4];
  field->values(opd::PointBatch{x, y, nullptr, 4}, out);
  field->values(opd::PointBatch{x, y, z, 4}, out);
  field->gradients(opd::PointBatch{x, y, z, 4}, out);
  field->hessians(opd::PointBatch{x, y, nullptr, 4}, out);
  (void)field->description();
  return 0;
}
