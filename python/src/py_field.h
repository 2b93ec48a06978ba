// Fields of the Python module: a formula string, a built-in name, or a Python
// callable (optionally with its gradient and Hessian) as an opd::ScalarField.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <pybind11/pybind11.h>

#include "opd/scalar_field.h"

namespace opd::python {

namespace py = pybind11;

// f(points) for a Python callable taking an (m, d) float64 array and
// returning (m,) values; gradient (m, d) and hessian (m, d, d) likewise when
// given. Prefers whole passes (ScalarField::prefers_whole_passes): the energy
// calls it once per pass over all cells' points, not once per cell.
//
// Threads: values() may be called from any thread with the GIL released; it
// takes the GIL only while Python runs. Errors: values() cannot throw (it runs
// inside OpenMP regions), so the first Python exception (or a bad result: wrong
// shape, a value that is not finite) is kept, every later call returns NaN at
// once without calling Python, and rethrow_error() raises it afterwards.
class PyField final : public ScalarField {
 public:
  PyField(py::object value, py::object gradient, py::object hessian, std::string name, int dim);
  ~PyField() override;

  void values(const PointBatch& batch, double* out) const override;
  void gradients(const PointBatch& batch, double* out) const override;
  void hessians(const PointBatch& batch, double* out) const override;
  bool has_analytic_derivatives() const override { return has_gradient_ && has_hessian_; }
  bool prefers_whole_passes() const override;  // true unless set_whole_passes(false)
  std::string description() const override { return name_; }

  bool failed() const;
  // Raises the kept exception (GIL held), if any.
  void rethrow_error() const;
  long calls() const { return calls_; }

 private:
  // Calls fn on the batch's points (as an (m, d) array) and checks the result
  // has `per_point` values per point (shape (m,) for 1, (m, d) or (m, d, d)).
  // Returns false after keeping an error. GIL held.
  bool call(const py::object& fn, const char* what, const PointBatch& batch, int per_point, double* out) const;
  void keep(const std::string& type, const std::string& message) const;  // a ValueError / the current error
  py::object value_, gradient_, hessian_;
  bool has_gradient_, has_hessian_;
  std::string name_;
  int dim_;
  mutable std::mutex mutex_;
  mutable std::optional<py::error_already_set> error_;
  mutable bool failed_ = false;
  mutable long calls_ = 0;
};

// For bench/bench_python.py: false makes every PyField be evaluated once per
// cell, as compiled fields are (the batching that whole passes avoid).
void set_whole_passes(bool on);

// A field from Python: a str (formula or built-in name, opd::make_field), a
// callable, or an object with a callable `value` and optional `gradient` /
// `hessian` attributes (opd.Field). `what` ("f", "rho") names it in errors.
// Throws py::value_error / py::type_error.
std::unique_ptr<ScalarField> field_from_python(const py::handle& spec, int dim, const char* what);

// The Python error kept by `field` if it is a PyField that failed.
void rethrow_field_error(const ScalarField* field);
bool field_failed(const ScalarField* field);

// Text for report.json and captions: the string itself, or "python:NAME".
std::string field_text(const py::handle& spec);

}  // namespace opd::python
