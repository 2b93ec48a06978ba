// A scalar field given as formula text, evaluated by muparser (as deal.II's
// FunctionParser does). Available when opd is built with OPD_WITH_MUPARSER (see
// below); make_field() from field_factory.h gives a clear error otherwise.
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
// Evaluation: formulas within muparser's arithmetic subset (numbers, variables,
// constants, + - * / ^, the functions above but sign rint sum avg atan2) run as a
// batch program (kernel/fields/internal/opd/batch_formula.h), checked against muparser at sample
// points when the field is made; the rest, and Evaluation::kMuparser, run muparser
// point by point (about 10 ns per point for a short formula; formula_field.cpp says
// why not its bulk mode). Fig. 8's formula: see batch_formula.h.
//
// Derivatives: exact (forward differentiation of the batch program) where the batch
// program evaluates, else the finite-difference defaults of ScalarField.
#pragma once

#include <memory>
#include <string>

#include "opd/scalar_field.h"

// Declared only when opd was built with muparser (OPD_WITH_MUPARSER, set on
// the opd::fields target): without it, naming FormulaField is a compile error.
#ifdef OPD_WITH_MUPARSER

namespace opd {

class BatchFormula;

class FormulaField final : public ScalarField {
 public:
  // Parses the formula and evaluates it once at a sample point. Throws
  // std::invalid_argument for a malformed formula, with the formula, muparser's message,
  // the position (0-based character index) and the offending token, e.g.
  //   formula "x^2+*y": unexpected operator "*" found at position 4
  //
  // kBatches evaluates through the batch program where it knows the formula and
  // agrees with muparser at the sample points; kMuparser always through muparser
  // (the reference the tests compare with).
  enum class Evaluation { kBatches, kMuparser };
  explicit FormulaField(const std::string& formula, Evaluation evaluation = Evaluation::kBatches);
  ~FormulaField() override;

  // Whether values() runs the batch program.
  bool evaluates_batches() const { return batch_ != nullptr; }

  FormulaField(const FormulaField&) = delete;
  FormulaField& operator=(const FormulaField&) = delete;

  // Never throws; safe to call concurrently from any threads (see formula_field.cpp).
  void values(const PointBatch& batch, double* out) const override;
  void gradients(const PointBatch& batch, double* out) const override;
  void hessians(const PointBatch& batch, double* out) const override;
  bool has_analytic_derivatives() const override { return batch_ != nullptr; }
  std::string description() const override { return formula_; }

 private:
  class EvaluatorPool;  // one muparser parser per concurrently evaluating thread
  void muparser_values(const PointBatch& batch, double* out) const;
  // Whether the batch program's values match muparser's at sample points.
  bool batch_agrees() const;

  std::string formula_;
  std::unique_ptr<EvaluatorPool> pool_;
  std::unique_ptr<BatchFormula> batch_;  // null: muparser evaluates
};

}  // namespace opd

#endif  // OPD_WITH_MUPARSER
