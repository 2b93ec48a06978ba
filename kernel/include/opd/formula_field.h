// A scalar field given as formula text, evaluated by muparser (as deal.II's
// FunctionParser does). Available when opd is built with OPD_WITH_MUPARSER; the class is
// declared unconditionally but only defined in that case (use make_field() from
// field_factory.h to get a clear error otherwise).
//
// Syntax (muparser's, with these definitions):
//   variables   x, y, z (any other name is an error; z is 0 on 2D batches)
//   constants   pi, e (also muparser's _pi, _e, redefined here to full precision)
//   functions   sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh
//               exp log ln (both natural) log10 log2 sqrt abs sign rint
//               pow(a,b) min(...) max(...) sum(...) avg(...)
//   operators   + - * / ^ (right-associative; -x^2 is -(x^2)), comparisons, && ||,
//               the ternary c ? a : b
//   numbers     1, 0.5, 1e-5 (decimal point, always '.')
// Assignments ("x=1") and comma-separated lists of expressions are rejected.
//
// Cost: about 10 ns per point for a short formula, an order of magnitude slower than a
// compiled built-in (builtin_fields.h); see formula_field.cpp for why evaluation is per
// point rather than through muparser's bulk mode.
//
// Derivatives are the finite-difference defaults of ScalarField.
#pragma once

#include <memory>
#include <string>

#include "opd/scalar_field.h"

namespace opd {

class FormulaField final : public ScalarField {
 public:
  // Parses the formula and evaluates it once at a sample point. Throws
  // std::invalid_argument for a malformed formula, with the formula, muparser's message,
  // the position (0-based character index) and the offending token, e.g.
  //   formula "x^2+*y": unexpected operator "*" found at position 4
  explicit FormulaField(const std::string& formula);
  ~FormulaField() override;

  FormulaField(const FormulaField&) = delete;
  FormulaField& operator=(const FormulaField&) = delete;

  // Never throws; safe to call concurrently from any threads (see formula_field.cpp).
  void values(const PointBatch& batch, double* out) const override;
  std::string description() const override { return formula_; }

 private:
  class EvaluatorPool;  // one muparser parser per concurrently evaluating thread
  std::string formula_;
  std::unique_ptr<EvaluatorPool> pool_;
};

}  // namespace opd
