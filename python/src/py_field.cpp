#include "py_field.h"

#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <pybind11/numpy.h>

#include "opd/field_factory.h"

namespace opd::python {

namespace {

std::atomic<bool> g_whole_passes{true};

std::string point_text(const PointBatch& batch, int k, int dim) {
  std::ostringstream s;
  s.precision(17);
  s << '(' << batch.x[k] << ", " << batch.y[k];
  if (dim == 3) s << ", " << (batch.z ? batch.z[k] : 0.0);
  s << ')';
  return s.str();
}

std::string callable_name(const py::handle& fn) {
  if (py::hasattr(fn, "__qualname__")) return py::str(fn.attr("__qualname__"));
  if (py::hasattr(fn, "__name__")) return py::str(fn.attr("__name__"));
  return py::str(py::type::handle_of(fn).attr("__name__"));
}

}  // namespace

PyField::PyField(py::object value, py::object gradient, py::object hessian, std::string name, int dim)
    : value_(std::move(value)), gradient_(std::move(gradient)), hessian_(std::move(hessian)),
      has_gradient_(!gradient_.is_none()), has_hessian_(!hessian_.is_none()), name_(std::move(name)), dim_(dim) {}

PyField::~PyField() {
  py::gil_scoped_acquire gil;
  error_.reset();
  value_ = py::object();
  gradient_ = py::object();
  hessian_ = py::object();
}

bool PyField::prefers_whole_passes() const { return g_whole_passes; }

void set_whole_passes(bool on) { g_whole_passes = on; }

bool PyField::failed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failed_;
}

void PyField::rethrow_error() const {
  std::optional<py::error_already_set> error;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    error = error_;
  }
  if (error) throw *error;
}

void PyField::keep(const std::string& type, const std::string& message) const {
  if (!type.empty()) PyErr_SetString(PyExc_ValueError, message.c_str());
  py::error_already_set error;  // fetches (and clears) the current Python error
  std::lock_guard<std::mutex> lock(mutex_);
  if (!error_) error_ = std::move(error);
  failed_ = true;
}

bool PyField::call(const py::object& fn, const char* what, const PointBatch& batch, int per_point,
                   double* out) const {
  const py::ssize_t m = batch.size, d = dim_;
  try {
    py::array_t<double> points({m, d});
    double* p = points.mutable_data();
    for (py::ssize_t k = 0; k < m; ++k) {
      p[k * d] = batch.x[k];
      p[k * d + 1] = batch.y[k];
      if (d == 3) p[k * d + 2] = batch.z ? batch.z[k] : 0.0;
    }
    ++calls_;
    const py::object result = fn(points);
    const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(result);
    std::vector<py::ssize_t> expected = {m};
    if (per_point >= d) expected.push_back(d);
    if (per_point == d * d) expected.push_back(d);
    bool shape_ok = array && array.ndim() == py::ssize_t(expected.size());
    for (std::size_t a = 0; shape_ok && a < expected.size(); ++a) shape_ok = array.shape(a) == expected[a];
    if (!shape_ok) {
      std::ostringstream s;
      s << name_ << ": " << what << " returned ";
      if (!array) {
        s << "an object of type " << std::string(py::str(py::type::handle_of(result).attr("__name__")));
      } else {
        s << "an array of shape (";
        for (py::ssize_t a = 0; a < array.ndim(); ++a) s << (a ? ", " : "") << array.shape(a);
        s << (array.ndim() == 1 ? ",)" : ")");
      }
      s << " for " << m << " points (an array of shape (" << m << ", " << d << ")); expected shape (";
      for (std::size_t a = 0; a < expected.size(); ++a) s << (a ? ", " : "") << expected[a];
      s << (expected.size() == 1 ? ",)" : ")");
      keep("ValueError", s.str());
      return false;
    }
    const double* v = array.data();
    const py::ssize_t count = m * per_point;
    for (py::ssize_t k = 0; k < count; ++k)
      if (!std::isfinite(v[k])) {
        std::ostringstream s;
        s.precision(17);
        s << name_ << ": " << what << " = " << v[k] << " at " << point_text(batch, int(k / per_point), dim_)
          << " (not finite)";
        keep("ValueError", s.str());
        return false;
      }
    std::copy_n(v, count, out);
    return true;
  } catch (py::error_already_set& e) {
    e.restore();
    keep("", "");
    return false;
  } catch (const std::exception& e) {
    keep("ValueError", name_ + ": " + e.what());
    return false;
  }
}

void PyField::values(const PointBatch& batch, double* out) const {
  if (batch.size <= 0) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!failed()) {
    py::gil_scoped_acquire gil;
    if (call(value_, "value", batch, 1, out)) return;
  }
  std::fill_n(out, batch.size, nan);
}

void PyField::gradients(const PointBatch& batch, double* out) const {
  if (!has_gradient_) return ScalarField::gradients(batch, out);
  if (batch.size <= 0) return;
  const int d = dim_;
  std::vector<double> g(std::size_t(batch.size) * d, std::numeric_limits<double>::quiet_NaN());
  if (!failed()) {
    py::gil_scoped_acquire gil;
    call(gradient_, "gradient", batch, d, g.data());
  }
  for (int k = 0; k < batch.size; ++k)
    for (int a = 0; a < 3; ++a) out[3 * k + a] = a < d ? g[std::size_t(k) * d + a] : 0.0;
}

void PyField::hessians(const PointBatch& batch, double* out) const {
  if (!has_hessian_) return ScalarField::hessians(batch, out);
  if (batch.size <= 0) return;
  const int d = dim_;
  std::vector<double> h(std::size_t(batch.size) * d * d, std::numeric_limits<double>::quiet_NaN());
  if (!failed()) {
    py::gil_scoped_acquire gil;
    call(hessian_, "hessian", batch, d * d, h.data());
  }
  for (int k = 0; k < batch.size; ++k) {
    const double* H = h.data() + std::size_t(k) * d * d;  // row-major d x d
    double* o = out + 6 * k;
    o[0] = H[0];
    o[1] = H[d + 1];
    o[3] = 0.5 * (H[1] + H[d]);
    if (d == 3) {
      o[2] = H[8];
      o[4] = 0.5 * (H[2] + H[6]);
      o[5] = 0.5 * (H[5] + H[7]);
    } else {
      o[2] = o[4] = o[5] = 0.0;
    }
  }
}

std::unique_ptr<ScalarField> field_from_python(const py::handle& spec, int dim, const char* what) {
  if (py::isinstance<py::str>(spec)) {
    const std::string text = py::str(spec);
    try {
      return make_field(text);
    } catch (const std::exception& e) {
      throw py::value_error(std::string(what) + " = \"" + text + "\": " + e.what());
    }
  }
  if (py::hasattr(spec, "value") && PyCallable_Check(spec.attr("value").ptr())) {
    const py::object gradient = py::getattr(spec, "gradient", py::none());
    const py::object hessian = py::getattr(spec, "hessian", py::none());
    for (const py::object* o : {&gradient, &hessian})
      if (!o->is_none() && !PyCallable_Check(o->ptr()))
        throw py::type_error(std::string(what) + ": gradient and hessian must be callables or None");
    return std::make_unique<PyField>(spec.attr("value"), gradient, hessian,
                                     std::string(what) + " = " + callable_name(spec.attr("value")), dim);
  }
  if (PyCallable_Check(spec.ptr()))
    return std::make_unique<PyField>(py::reinterpret_borrow<py::object>(spec), py::none(), py::none(),
                                     std::string(what) + " = " + callable_name(spec), dim);
  throw py::type_error(std::string(what) + " must be a formula string, a built-in name or a callable taking an (m, " +
                       std::to_string(dim) + ") array, got " +
                       std::string(py::str(py::type::handle_of(spec).attr("__name__"))));
}

void rethrow_field_error(const ScalarField* field) {
  if (const auto* p = dynamic_cast<const PyField*>(field)) p->rethrow_error();
}

bool field_failed(const ScalarField* field) {
  const auto* p = dynamic_cast<const PyField*>(field);
  return p && p->failed();
}

std::string field_text(const py::handle& spec) {
  if (py::isinstance<py::str>(spec)) return py::str(spec);
  const py::object fn = py::hasattr(spec, "value") ? py::object(spec.attr("value"))
                                                   : py::reinterpret_borrow<py::object>(spec);
  return "python:" + callable_name(fn);
}

}  // namespace opd::python
