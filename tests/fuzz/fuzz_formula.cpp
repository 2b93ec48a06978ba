// libFuzzer harness: the formula front end (make_field, hence FormulaField and muparser).
//
// Any text either becomes a field or throws std::invalid_argument; nothing else may
// escape, and a field must evaluate (NaN or Inf allowed: values() never throws) on 2D
// and 3D batches, through the finite-difference derivatives too, without any
// sanitizer report. A formula run as a batch program (batch_formula.h) must agree
// with muparser point by point (to rounding: both NaN, equal infinities, or within
// 1e-9 of the larger value or of the batch's largest).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "opd/field_factory.h"
#include "opd/formula_field.h"

namespace {

void check_against_muparser(const std::string& text, const opd::FormulaField& batched,
                            const opd::PointBatch& batch) {
  const opd::FormulaField reference(text, opd::FormulaField::Evaluation::kMuparser);
  double a[8], b[8], largest = 0;
  batched.values(batch, a);
  reference.values(batch, b);
  for (int k = 0; k < batch.size; ++k)
    if (std::isfinite(b[k])) largest = std::max(largest, std::abs(b[k]));
  for (int k = 0; k < batch.size; ++k) {
    const bool agree = std::isnan(a[k]) || std::isnan(b[k]) ? std::isnan(a[k]) && std::isnan(b[k])
                       : std::isinf(a[k]) || std::isinf(b[k])
                           ? a[k] == b[k]
                           : std::abs(a[k] - b[k]) <= 1e-9 * std::max({std::abs(a[k]), std::abs(b[k]), largest});
    if (!agree) {
      std::fprintf(stderr, "fuzz_formula: batch program %.17g, muparser %.17g at point %d\n", a[k], b[k], k);
      std::abort();
    }
  }
}

}  // namespace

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
  if (const auto* formula = dynamic_cast<const opd::FormulaField*>(field.get()); formula && formula->evaluates_batches()) {
    check_against_muparser(text, *formula, opd::PointBatch{x, y, nullptr, 4});
    check_against_muparser(text, *formula, opd::PointBatch{x, y, z, 4});
  }
  field->gradients(opd::PointBatch{x, y, z, 4}, out);
  field->hessians(opd::PointBatch{x, y, nullptr, 4}, out);
  (void)field->description();
  return 0;
}
