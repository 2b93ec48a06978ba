// The extension module opd._opd: domains, power diagrams, the energy and the
// mesher over numpy arrays. The package python/opd/__init__.py re-exports it
// and adds what is easier in Python (progress bars, plotting).
//
// Conventions: point sets are (n, d) float64 arrays (C order), converted to
// and from the libraries' d x n column-major Points<D> by one copy; every
// computation runs with the GIL released (Python fields take it back while
// Python runs, py_field.h); C++ errors become ValueError with their message.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <set>
#include <sstream>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "calls.h"
#include "opd/domain_spec.h"
#include "opd/builtin_fields.h"
#include "opd/domain_spec.h"
#include "opd/formula_field.h"
#include "opd/large_page_allocator.h"
#include "opd/polygon_reader.h"
#include "opd/spatial_order.h"
#include "py_field.h"
#include "save.h"

namespace py = pybind11;

namespace opd::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_text(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

Array as_array(const py::handle& h, const char* what) {
  Array a = Array::ensure(h);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  return a;
}

// (n, D) -> D x n.
template <int D>
Points<D> points_from(const py::handle& h, const char* what) {
  const Array a = as_array(h, what);
  if (a.ndim() != 2 || a.shape(1) != D)
    throw py::value_error(std::string(what) + " must have shape (n, " + std::to_string(D) + "), got " + shape_text(a));
  return Eigen::Map<const Points<D>>(a.data(), D, a.shape(0));
}

// (n,) or None (empty).
Eigen::VectorXd vector_from(const py::handle& h, py::ssize_t n, const char* what) {
  if (h.is_none()) return Eigen::VectorXd();
  const Array a = as_array(h, what);
  if (a.ndim() != 1 || a.shape(0) != n)
    throw py::value_error(std::string(what) + " must have shape (" + std::to_string(n) + ",), got " + shape_text(a));
  return Eigen::Map<const Eigen::VectorXd>(a.data(), n);
}

template <int D>
py::array_t<double> array_of(const Points<D>& p) {
  py::array_t<double> a({py::ssize_t(p.cols()), py::ssize_t(D)});
  std::copy_n(p.data(), p.size(), a.mutable_data());
  return a;
}

py::array_t<double> array_of(const Eigen::VectorXd& v) {
  py::array_t<double> a(py::ssize_t(v.size()));
  std::copy_n(v.data(), v.size(), a.mutable_data());
  return a;
}

int threads_of(const py::object& threads) {
  if (threads.is_none()) return 0;
  const int t = threads.cast<int>();
  if (t < 1) throw py::value_error("threads must be None (all cores) or at least 1, got " + std::to_string(t));
  return t;
}

int dim_of_points(const py::handle& sites) {
  const Array a = as_array(sites, "sites");
  if (a.ndim() != 2 || (a.shape(1) != 2 && a.shape(1) != 3))
    throw py::value_error("sites must have shape (n, 2) or (n, 3), got " + shape_text(a));
  return int(a.shape(1));
}

// ---------------------------------------------------------------- domains

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

DomainHandle domain_handle(const std::string& spec) {
  DomainHandle h;
  h.spec = spec;
  py::gil_scoped_release release;
  h.dim = domain_spec_dimension(spec);
  if (h.dim == 2)
    h.d2 = std::make_shared<const Domain2>(opd::parse_domain<2>(spec));
  else
    h.d3 = std::make_shared<const Domain3>(opd::parse_domain<3>(spec));
  return h;
}

std::vector<double> coordinates(const py::handle& h, const char* what) {
  const std::vector<double> v = h.cast<std::vector<double>>();
  for (double x : v)
    if (!std::isfinite(x)) throw py::value_error(std::string(what) + " must be finite");
  return v;
}

DomainHandle box_domain(const py::handle& lower, const py::handle& upper) {
  const std::vector<double> lo = coordinates(lower, "lower"), hi = coordinates(upper, "upper");
  if (lo.size() != hi.size() || (lo.size() != 2 && lo.size() != 3))
    throw py::value_error("box: lower and upper must both have 2 or 3 coordinates, got " + std::to_string(lo.size()) +
                          " and " + std::to_string(hi.size()));
  std::string spec = "box:";
  for (std::size_t a = 0; a < lo.size(); ++a) spec += (a ? "," : "") + number(lo[a]) + "," + number(hi[a]);
  return domain_handle(spec);
}

DomainHandle disk(const py::handle& center, double radius, int segments) {
  const std::vector<double> c = coordinates(center, "center");
  if (c.size() != 2) throw py::value_error("disk: center must have 2 coordinates, got " + std::to_string(c.size()));
  return domain_handle("disk:" + number(c[0]) + "," + number(c[1]) + "," + number(radius) + "," + std::to_string(segments));
}

DomainHandle ball(const py::handle& center, double radius, int level) {
  const std::vector<double> c = coordinates(center, "center");
  if (c.size() != 3) throw py::value_error("ball: center must have 3 coordinates, got " + std::to_string(c.size()));
  return domain_handle("ball:" + number(c[0]) + "," + number(c[1]) + "," + number(c[2]) + "," + number(radius) + "," +
                      std::to_string(level));
}

DomainHandle polygon(const py::list& loops) {
  PolygonWithHoles p;
  int vertex = 0;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const Array a = as_array(loops[l], "a polygon loop");
    if (a.ndim() != 2 || a.shape(1) != 2)
      throw py::value_error("polygon: loop " + std::to_string(l) + " must have shape (k, 2), got " + shape_text(a));
    std::vector<Vec2> loop;
    std::vector<int> lines;
    for (py::ssize_t k = 0; k < a.shape(0); ++k) {
      loop.emplace_back(a.at(k, 0), a.at(k, 1));
      lines.push_back(++vertex);  // "line" of a message: the vertex's number, from 1, over all loops
    }
    p.loops.push_back(std::move(loop));
    p.lines.push_back(std::move(lines));
  }
  if (p.loops.empty()) throw py::value_error("polygon: no loops (the first is the outer boundary, the others holes)");
  DomainHandle h;
  h.dim = 2;
  h.spec = "polygon (" + std::to_string(p.loops.size()) + " loops)";
  py::gil_scoped_release release;
  check_polygon(p, "polygon vertex");
  h.d2 = std::make_shared<const Domain2>(polygon_domain(p, "polygon"));
  return h;
}

DomainHandle from_file(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  const bool mesh = ext == ".msh" || ext == ".mesh" || ext == ".node" || ext == ".ele";
  return domain_handle((mesh ? "mesh:" : "polygon:") + path);
}

DomainHandle default_domain(const py::object& domain, int dim) {
  if (domain.is_none()) return domain_handle(dim == 2 ? "box:-1,1,-1,1" : "box:-1,1,-1,1,-1,1");
  if (py::isinstance<py::str>(domain)) return domain_handle(domain.cast<std::string>());
  return domain.cast<DomainHandle>();
}

// ---------------------------------------------------------------- diagrams

template <int D>
struct DiagramData {
  std::shared_ptr<PowerDiagram<D>> diagram;
  Points<D> sites;
  Eigen::VectorXd weights;  // n entries (zeros when none were given)
};

struct DiagramHandle {
  int dim = 2;
  std::shared_ptr<DiagramData<2>> d2;
  std::shared_ptr<DiagramData<3>> d3;
  DomainHandle domain;
  template <int D>
  const DiagramData<D>& get() const {
    if constexpr (D == 2)
      return *d2;
    else
      return *d3;
  }
  int size() const { return dim == 2 ? d2->diagram->size() : d3->diagram->size(); }
};

template <int D>
DiagramHandle make_diagram(Points<D> sites, Eigen::VectorXd weights, const DomainHandle& domain, int threads) {
  if (domain.dim != D)
    throw py::value_error("sites have " + std::to_string(D) + " coordinates but the domain is " +
                          std::to_string(domain.dim) + "D");
  auto data = std::make_shared<DiagramData<D>>();
  {
    py::gil_scoped_release release;
    data->diagram = compute_diagram<D>(sites, weights, domain.get<D>(), threads);
  }
  if (weights.size() == 0) weights = Eigen::VectorXd::Zero(sites.cols());
  data->sites = std::move(sites);
  data->weights = std::move(weights);
  DiagramHandle h;
  h.dim = D;
  h.domain = domain;
  if constexpr (D == 2)
    h.d2 = data;
  else
    h.d3 = data;
  return h;
}

DiagramHandle power_diagram(const py::object& sites, const py::object& weights, const py::object& domain,
                            const py::object& threads) {
  const int dim = dim_of_points(sites);
  const DomainHandle d = default_domain(domain, dim);
  return with_dim(dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    Points<D> x = points_from<D>(sites, "sites");
    return make_diagram<D>(x, vector_from(weights, x.cols(), "weights"), d, threads_of(threads));
  });
}

py::array_t<long> spatial_order_of(const py::object& sites) {
  const int dim = dim_of_points(sites);
  return with_dim(dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    const Points<D> x = points_from<D>(sites, "sites");
    std::vector<int> order;
    {
      py::gil_scoped_release release;
      order = spatial_order<D>(x);
    }
    py::array_t<long> out(py::ssize_t(order.size()));
    for (std::size_t k2 = 0; k2 < order.size(); ++k2) out.mutable_at(k2) = order[k2];
    return out;
  });
}

int checked_cell(const DiagramHandle& h, py::ssize_t i) {
  const int n = h.size();
  if (i < 0) i += n;
  if (i < 0 || i >= n) throw py::index_error("cell " + std::to_string(i) + " of " + std::to_string(n));
  return int(i);
}

py::object cell_of(const DiagramHandle& h, py::ssize_t index) {
  const int i = checked_cell(h, index);
  return with_dim(h.dim, [&](auto k) -> py::object {
    constexpr int D = decltype(k)::value;
    const CellView<D> cell = h.get<D>().diagram->cell(i);
    if constexpr (D == 2) {
      // Counter-clockwise vertices of each convex part.
      py::list parts;
      for (int p = 0; p < std::max(1, cell.part_count); ++p) {
        const CellView<2> part = cell.part(p);
        py::array_t<double> v({py::ssize_t(cell.empty ? 0 : part.vertex_count), py::ssize_t(2)});
        for (int q = 0; !cell.empty && q < part.vertex_count; ++q) {
          v.mutable_at(q, 0) = part.vertex[q][0];
          v.mutable_at(q, 1) = part.vertex[q][1];
        }
        parts.append(v);
      }
      return parts.size() == 1 ? py::object(parts[0]) : py::object(parts);
    } else {
      // Faces: (k, 3) vertex arrays, counter-clockwise seen from outside.
      py::list faces;
      for (int p = 0; !cell.empty && p < std::max(1, cell.part_count); ++p) {
        const CellView<3> part = cell.part(p);
        for (int f = 0; f < part.facet_count; ++f) {
          const Facet& facet = part.facet[f];
          py::array_t<double> v({py::ssize_t(facet.size), py::ssize_t(3)});
          for (int q = 0; q < facet.size; ++q)
            for (int a = 0; a < 3; ++a) v.mutable_at(q, a) = part.vertex[part.loop[facet.first + q]][a];
          faces.append(v);
        }
      }
      return py::object(faces);
    }
  });
}

py::array_t<double> measures_of(const DiagramHandle& h) {
  return with_dim(h.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    const PowerDiagram<D>& d = *h.get<D>().diagram;
    py::array_t<double> m(d.size());
    for (int i = 0; i < d.size(); ++i) m.mutable_at(i) = d.cell(i).measure;
    return m;
  });
}

py::array_t<double> centroids_of(const DiagramHandle& h) {
  return with_dim(h.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    const PowerDiagram<D>& d = *h.get<D>().diagram;
    py::array_t<double> c({py::ssize_t(d.size()), py::ssize_t(D)});
    for (int i = 0; i < d.size(); ++i) {
      const CellView<D> cell = d.cell(i);
      for (int a = 0; a < D; ++a) c.mutable_at(i, a) = cell.empty ? std::nan("") : cell.centroid[a];
    }
    return c;
  });
}

py::array_t<bool> empty_of(const DiagramHandle& h) {
  return with_dim(h.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    const PowerDiagram<D>& d = *h.get<D>().diagram;
    py::array_t<bool> e(d.size());
    for (int i = 0; i < d.size(); ++i) e.mutable_at(i) = d.empty(i);
    return e;
  });
}

// CSR adjacency: cells sharing a facet, sorted; facets below 1e-12 of the
// cell's size are rounding slivers, not adjacencies (as `opd cells`).
py::tuple neighbors_of(const DiagramHandle& h) {
  return with_dim(h.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    const PowerDiagram<D>& d = *h.get<D>().diagram;
    std::vector<std::int64_t> offsets = {0}, indices;
    std::set<int> around;
    for (int i = 0; i < d.size(); ++i) {
      const CellView<D> c = d.cell(i);
      const double negligible = 1e-12 * std::pow(c.measure, (D - 1.0) / D);
      around.clear();
      for (int f = 0; f < c.facet_count; ++f)
        if (c.facet[f].neighbor >= 0 && c.facet[f].neighbor != i && c.facet[f].measure > negligible)
          around.insert(c.facet[f].neighbor);
      indices.insert(indices.end(), around.begin(), around.end());
      offsets.push_back(std::int64_t(indices.size()));
    }
    py::object neighbors = py::module_::import("opd._types").attr("Neighbors");
    return py::tuple(neighbors(py::array_t<std::int64_t>(offsets.size(), offsets.data()),
                               py::array_t<std::int64_t>(indices.size(), indices.data())));
  });
}

// ---------------------------------------------------------------- fields

// A Python field's kept error, else the C++ one.
[[noreturn]] void rethrow(const ScalarField* f, const ScalarField* rho) {
  rethrow_field_error(f);
  rethrow_field_error(rho);
  throw;
}

struct Fields {
  std::unique_ptr<ScalarField> f, rho;
  Fields(const py::handle& f_spec, const py::handle& rho_spec, int dim)
      : f(field_from_python(f_spec, dim, "f")),
        rho(rho_spec.is_none() ? nullptr : field_from_python(rho_spec, dim, "rho")) {}
  void check() const {
    rethrow_field_error(f.get());
    rethrow_field_error(rho.get());
  }
  bool failed() const { return field_failed(f.get()) || field_failed(rho.get()); }
};

std::string evaluation_of(const ScalarField& field) {
  if (dynamic_cast<const PyField*>(&field)) return "python";
  if (const auto* formula = dynamic_cast<const FormulaField*>(&field))
    return formula->evaluates_batches() ? "program" : "muparser";
  return "built-in";
}

// ---------------------------------------------------------------- energy

struct EnergyOut {
  double energy = 0, reference_energy = 0, reference_error = 0;
  int reference_quadrature = 0, n_empty = 0;
  py::object errors, fit_values, fit_gradients, fit_centers, grad_x, grad_w, diagram;
};

EnergyOut energy(const py::object& sites, const py::object& weights, const py::object& domain, const py::object& f,
                 const py::object& rho, int quadrature, bool gradient, const py::object& threads) {
  const int dim = dim_of_points(sites);
  const DomainHandle d = default_domain(domain, dim);
  const Fields fields(f, rho, dim);
  EnergyRequest request{quadrature, threads_of(threads), gradient};
  return with_dim(dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    Points<D> x = points_from<D>(sites, "sites");
    const DiagramHandle h = make_diagram<D>(x, vector_from(weights, x.cols(), "weights"), d, request.threads);
    const DiagramData<D>& data = h.get<D>();
    EnergyResult<D> r;
    ReferenceEnergy<D> reference;
    try {
      py::gil_scoped_release release;
      r = compute_energy<D>(*data.diagram, data.sites, *fields.f, fields.rho.get(), request);
      reference = compute_reference<D>(*data.diagram, data.sites, *fields.f, fields.rho.get(), request);
    } catch (...) {
      rethrow(fields.f.get(), fields.rho.get());
    }
    fields.check();
    EnergyOut out;
    out.energy = r.energy;
    out.reference_energy = reference.cells.energy;
    out.reference_error = reference.error;
    out.reference_quadrature = reference.degree;
    out.n_empty = r.n_empty;
    out.errors = array_of(r.cell_energy);
    const int n = r.n_cells;
    Eigen::VectorXd values(n);
    Points<D> slopes(D, n), centers(D, n);
    for (int i = 0; i < n; ++i) {
      values[i] = r.fit[i].value;
      slopes.col(i) = r.fit[i].slope;
      centers.col(i) = r.fit[i].center;
    }
    out.fit_values = array_of(values);
    out.fit_gradients = array_of<D>(slopes);
    out.fit_centers = array_of<D>(centers);
    out.grad_x = gradient ? py::object(array_of<D>(r.position_gradient)) : py::none();
    out.grad_w = gradient ? py::object(array_of(r.weight_gradient)) : py::none();
    out.diagram = py::cast(h);
    return out;
  });
}

// ---------------------------------------------------------------- mesh

// SIGINT while a mesh runs (installed from the main thread only): a flag the
// progress callback reads, which cancels the run; the best result so far is
// returned with KeyboardInterrupt (opd.mesh). The previous handler (Python's)
// is restored after.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) { g_interrupted = 1; }

class SigintGuard {
 public:
  explicit SigintGuard(bool install) : installed_(install) {
    g_interrupted = 0;
    if (!installed_) return;
    struct sigaction action {};
    action.sa_handler = on_sigint;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &previous_);
  }
  ~SigintGuard() {
    if (installed_) sigaction(SIGINT, &previous_, nullptr);
  }
  SigintGuard(const SigintGuard&) = delete;
  SigintGuard& operator=(const SigintGuard&) = delete;

 private:
  bool installed_;
  struct sigaction previous_ {};
};

bool in_main_thread() {
  const py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

// The result of opd.mesh (bound as opd.MeshResult).
struct MeshRun {
  int dim = 2;
  std::shared_ptr<MeshResult<2>> r2;
  std::shared_ptr<MeshResult<3>> r3;
  DomainHandle domain;
  py::object f, rho;  // as given
  SaveInfo info;
  int threads = 0;
  mutable py::object diagram;  // computed on first use
  template <int D>
  const MeshResult<D>& get() const {
    if constexpr (D == 2)
      return *r2;
    else
      return *r3;
  }
};

// A value of the schedule dict, with its key in the error.
template <class T>
T option(const py::handle& value, const std::string& key) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error("mesh(): " + key + " must be of type " + py::type_id<T>() + ", got " +
                         std::string(py::str(py::type::handle_of(value).attr("__name__"))));
  }
}

// The keyword arguments of opd.mesh beyond the fixed ones: the `opd mesh`
// options of the same names (dashes as underscores).
void apply_schedule(MesherOptions& m, const py::dict& schedule) {
  for (const auto& item : schedule) {
    const std::string key = py::str(item.first);
    const py::handle v = item.second;
    if (key == "batches") m.batches = option<int>(v, key);
    else if (key == "lloyd_iterations") m.lloyd_iterations = option<int>(v, key);
    else if (key == "lambda_" || key == "lambda") m.lambda = option<double>(v, key);
    else if (key == "beta") m.beta = option<double>(v, key);
    else if (key == "global_fraction") m.global_fraction = option<double>(v, key);
    else if (key == "position_iterations") m.mcm.position_iterations = option<int>(v, key);
    else if (key == "weight_iterations") m.mcm.weight_iterations = option<int>(v, key);
    else if (key == "mcm_trials") m.mcm.trials = option<int>(v, key);
    else if (key == "cut_losers") m.mcm.cut_losers = option<bool>(v, key);
    else if (key == "mcm_rejection_shrink") m.mcm.rejection_shrink = option<double>(v, key);
    else if (key == "max_rejections") m.mcm.max_rejections = option<int>(v, key);
    else if (key == "lbfgs_iterations") m.local.max_iterations = option<int>(v, key);
    else if (key == "lbfgs_max_move") m.local.max_move = option<double>(v, key);
    else if (key == "lbfgs_history") m.local.history = option<int>(v, key);
    else if (key == "batch_lbfgs_iterations") m.batch_lbfgs_iterations = option<int>(v, key);
    else if (key == "mcm_lbfgs_iterations") m.mcm.lbfgs_iterations = option<int>(v, key);
    else if (key == "mcm_relative_decrease") m.mcm.relative_decrease = option<double>(v, key);
    else if (key == "mcm_remaining_decrease") m.mcm.remaining_fraction = option<double>(v, key);
    else if (key == "mcm_decrease_window") m.mcm.decrease_window = option<int>(v, key);
    else if (key == "polish") m.polish = option<bool>(v, key);
    else if (key == "frame") m.metric_frame = option<bool>(v, key);
    else if (key == "max_frame_stretch") m.max_frame_stretch = option<double>(v, key);
    else if (key == "split") {
      const std::string s = option<std::string>(v, key);
      if (s == "long") m.split_axis = SplitAxis::long_axis;
      else if (s == "short") m.split_axis = SplitAxis::short_axis;
      else if (s == "metric") m.split_axis = SplitAxis::metric_axis;
      else throw py::value_error("mesh(): split must be \"long\", \"short\" or \"metric\", got \"" + s + "\"");
    } else if (key == "solver") {
      const std::string s = option<std::string>(v, key);
      if (s == "auto") m.local.solver = Solver::automatic;
      else if (s == "projected") m.local.solver = Solver::projected;
      else if (s == "lbfgsb") m.local.solver = Solver::lbfgsb;
      else throw py::value_error("mesh(): solver must be \"auto\", \"projected\" or \"lbfgsb\", got \"" + s + "\"");
    } else {
      throw py::type_error("mesh() got an unexpected keyword argument '" + key + "'");
    }
  }
}

std::string readable(const py::handle& spec) {
  if (!py::isinstance<py::str>(spec)) return field_text(spec);
  const std::string s = py::str(spec);
  const std::vector<std::string> names = builtin_field_names();
  const bool builtin = std::find(names.begin(), names.end(), s) != names.end() || s.rfind("aniso:", 0) == 0;
  return builtin ? builtin_formula(s) : s;
}

py::object mesh(const py::object& f, const py::object& rho, const py::object& domain, int n, unsigned long long seed,
                const std::string& method, const std::string& init, const py::object& threads,
                const py::object& progress, const py::object& start, const py::object& start_weights,
                int quadrature, const py::dict& schedule) {
  if (method != "opd")
    throw py::value_error("mesh(): method \"" + method + "\" is not in the Python module (only \"opd\"); "
                          "the OVT / CVT baselines are `opd mesh --method ovt|cvt`");
  const int t = threads_of(threads);
  DomainHandle d = default_domain(domain, start.is_none() ? 2 : dim_of_points(start));
  const Fields fields(f, rho, d.dim);
  MesherOptions m;
  m.n_sites = n;
  m.seed = seed;
  m.init = parse_init(init);
  m.threads = t;
  m.local.energy.quadrature_degree = quadrature;
  apply_schedule(m, schedule);
  m.check();

  auto run = std::make_shared<MeshRun>();
  run->dim = d.dim;
  run->domain = d;
  run->f = f;
  run->rho = rho;
  run->threads = t;
  SaveInfo& info = run->info;
  info.f = py::isinstance<py::str>(f) ? f.cast<std::string>() : field_text(f);
  info.rho = rho.is_none() ? "" : (py::isinstance<py::str>(rho) ? rho.cast<std::string>() : field_text(rho));
  info.f_caption = readable(f);
  info.rho_caption = rho.is_none() ? "" : readable(rho);
  info.f_evaluation = evaluation_of(*fields.f);
  if (fields.rho) info.rho_evaluation = evaluation_of(*fields.rho);
  info.domain = d.spec;
  info.seed = seed;
  info.method = method;
  info.init = init;
  info.quadrature = quadrature;
  info.threads = t;

  // Progress: a Python callable given a dict; returning False stops the run.
  std::optional<py::error_already_set> progress_error;
  const MeshProgressCallback progress_callback = [&](const MeshProgress& p) {
    if (g_interrupted || fields.failed()) return false;
    if (progress.is_none()) return true;
    py::gil_scoped_acquire gil;
    if (progress_error) return false;
    try {
      py::dict event;
      event["stage"] = p.stage;
      event["iteration"] = p.iteration;
      event["energy"] = p.energy;
      event["elapsed"] = p.elapsed;
      event["n_sites"] = p.n_sites;
      const py::object answer = progress(event);
      return !(answer.is(py::bool_(false)));
    } catch (py::error_already_set& e) {
      progress_error = std::move(e);
      return false;
    }
  };

  const bool main_thread = in_main_thread();
  with_dim(d.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    std::optional<Points<D>> start_sites;
    Eigen::VectorXd weights;
    if (!start.is_none()) {
      start_sites = points_from<D>(start, "start");
      weights = vector_from(start_weights, start_sites->cols(), "start_weights");
    }
    auto result = std::make_shared<MeshResult<D>>();
    {
      SigintGuard guard(main_thread);
      try {
        py::gil_scoped_release release;
        if (start_sites) check_mesh_start<D>(d.get<D>(), *start_sites, weights);
        *result = run_mesher<D>(d.get<D>(), *fields.f, fields.rho.get(), m, start_sites ? &*start_sites : nullptr,
                                weights, progress_callback);
      } catch (...) {
        rethrow(fields.f.get(), fields.rho.get());
      }
    }
    fields.check();
    if constexpr (D == 2)
      run->r2 = result;
    else
      run->r3 = result;
  });
  py::object out = py::cast(run);
  const bool interrupted = g_interrupted != 0;
  g_interrupted = 0;
  if (progress_error) {
    if (progress_error->matches(PyExc_KeyboardInterrupt)) progress_error->value().attr("result") = out;
    throw *progress_error;
  }
  if (interrupted) {
    py::object error = py::module_::import("builtins").attr("KeyboardInterrupt")(
        "opd.mesh interrupted: the best result so far is the exception's .result");
    error.attr("result") = out;
    PyErr_SetObject(PyExc_KeyboardInterrupt, error.ptr());
    throw py::error_already_set();
  }
  return out;
}

template <int D>
py::list stages_of(const MeshResult<D>& r) {
  py::list stages;
  for (const MeshStage& s : r.stages) {
    py::dict d;
    d["name"] = s.name;
    d["seconds"] = s.seconds;
    d["energy"] = s.energy;
    d["accepted"] = s.accepted;
    d["rejected"] = s.rejected;
    d["cut"] = s.cut;
    d["evaluations"] = s.evaluations;
    stages.append(d);
  }
  return stages;
}

py::object run_diagram(const MeshRun& run) {
  if (run.diagram.is_none() || !run.diagram) {
    run.diagram = with_dim(run.dim, [&](auto k) {
      constexpr int D = decltype(k)::value;
      return py::cast(make_diagram<D>(run.get<D>().sites.positions, run.get<D>().sites.weights, run.domain, run.threads));
    });
  }
  return run.diagram;
}

py::list save(const MeshRun& run, const std::string& dir, bool svg_sites) {
  const Fields fields(run.f, run.rho, run.dim);
  SaveInfo info = run.info;
  info.svg_sites = svg_sites;
  std::vector<std::string> files;
  with_dim(run.dim, [&](auto k) {
    constexpr int D = decltype(k)::value;
    try {
      py::gil_scoped_release release;
      files = save_mesh<D>(dir, run.get<D>(), run.domain.get<D>(), *fields.f, fields.rho.get(), info);
    } catch (...) {
      rethrow(fields.f.get(), fields.rho.get());
    }
  });
  fields.check();
  return py::cast(files);
}

}  // namespace
}  // namespace opd::python

PYBIND11_MODULE(_opd, m) {
  using namespace opd;
  using namespace opd::python;
  m.doc() = "opd's C++ core (optimal power diagrams); use the package `opd`, which re-exports it.";

  // A bad field value (NaN, inf, negative rho) or any other C++ error of bad
  // input: ValueError with the C++ message (std::invalid_argument already is one).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::builtin_exception&) {
      throw;  // TypeError, IndexError, ...: pybind11's own translator
    } catch (const py::error_already_set&) {
      throw;
    } catch (const std::runtime_error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<DomainHandle>(m, "Domain", R"doc(
A domain in 2D or 3D: a box, a disk, a ball, a polygon with holes or a mesh.

Make one with Domain.box, .disk, .ball, .polygon, .from_file or .parse;
immutable. Attributes: dim (2 or 3), measure (area / volume), spec (the
`opd --domain` spec it was made from, when there is one), bounds
(lower (dim,), upper (dim,)).
)doc")
      .def_static("box", &box_domain, py::arg("lower") = std::vector<double>{-1, -1},
                  py::arg("upper") = std::vector<double>{1, 1},
                  "Axis-aligned box [lower, upper]: two sequences of 2 (a rectangle) or 3 (a box) numbers.")
      .def_static("disk", &disk, py::arg("center") = std::vector<double>{0, 0}, py::arg("radius") = 1.0,
                  py::arg("segments") = 64, "Disk as a regular polygon of `segments` vertices on its circle.")
      .def_static("ball", &ball, py::arg("center") = std::vector<double>{0, 0, 0}, py::arg("radius") = 1.0,
                  py::arg("level") = 2, "Ball as a geodesic polyhedron (an icosahedron subdivided `level` times).")
      .def_static("polygon", &polygon, py::arg("loops"),
                  "Polygon with holes: a list of (k, 2) vertex arrays, the first the outer boundary, the others "
                  "holes (either orientation). Checked: ValueError naming the vertex on a bad loop.")
      .def_static("from_file", &from_file, py::arg("path"),
                  "A polygon text file (docs) or a mesh: Gmsh .msh, Medit .mesh, TetGen .node/.ele.")
      .def_static("parse", &domain_handle, py::arg("spec"),
                  "A domain spec as `opd --domain` takes it: box:x0,x1,y0,y1[,z0,z1], disk:cx,cy,r[,segments], "
                  "ball:cx,cy,cz,r[,level], polygon:FILE, mesh:FILE.")
      .def_property_readonly("dim", [](const DomainHandle& d) { return d.dim; })
      .def_property_readonly("measure", [](const DomainHandle& d) {
        return d.dim == 2 ? d.d2->measure() : d.d3->measure();
      })
      .def_property_readonly("spec", [](const DomainHandle& d) { return d.spec; })
      .def_property_readonly("bounds", [](const DomainHandle& d) {
        return with_dim(d.dim, [&](auto k) {
          constexpr int D = decltype(k)::value;
          const Box<D>& b = d.get<D>().bounding_box();
          Eigen::VectorXd lo = b.lo, hi = b.hi;
          return py::make_tuple(array_of(lo), array_of(hi));
        });
      })
      .def("__repr__", [](const DomainHandle& d) { return "opd.Domain(\"" + d.spec + "\")"; });

  py::class_<DiagramHandle>(m, "PowerDiagram", R"doc(
The power diagram of n weighted sites restricted to a domain (opd.power_diagram).

measures (n,), centroids (n, d) (NaN for empty cells), empty (n,) bool,
neighbors (CSR: offsets (n+1,), indices: the cells sharing a facet with
cell i are indices[offsets[i]:offsets[i+1]], sorted), sites (n, d),
weights (n,), domain, cell(i), len(diagram) == n.
)doc")
      .def("__len__", &DiagramHandle::size)
      .def_property_readonly("dim", [](const DiagramHandle& h) { return h.dim; })
      .def_property_readonly("domain", [](const DiagramHandle& h) { return h.domain; })
      .def_property_readonly("measures", &measures_of, "(n,) cell areas / volumes (0 for empty cells)")
      .def_property_readonly("centroids", &centroids_of, "(n, d) cell centroids, NaN for empty cells")
      .def_property_readonly("empty", &empty_of, "(n,) bool: the cell is empty")
      .def_property_readonly("neighbors", &neighbors_of, "Neighbors(offsets (n+1,), indices) in CSR form")
      .def_property_readonly("sites", [](const DiagramHandle& h) {
        return with_dim(h.dim, [&](auto k) { return py::object(array_of<decltype(k)::value>(h.get<decltype(k)::value>().sites)); });
      })
      .def_property_readonly("weights", [](const DiagramHandle& h) {
        return with_dim(h.dim, [&](auto k) { return array_of(h.get<decltype(k)::value>().weights); });
      })
      .def("cell", &cell_of, py::arg("i"), R"doc(
Cell i. 2D: its vertices, a (k, 2) array counter-clockwise (k = 0 if empty);
a cell of several convex parts (non-convex domain) gives a list of such
arrays, one per part. 3D: its faces, a list of (k, 3) vertex arrays, each
counter-clockwise seen from outside (empty list if empty).
)doc")
      .def("__repr__", [](const DiagramHandle& h) {
        return "<opd.PowerDiagram of " + std::to_string(h.size()) + " cells in " + h.domain.spec + ">";
      });

  m.def("power_diagram", &power_diagram, py::arg("sites"), py::arg("weights") = py::none(),
        py::arg("domain") = py::none(), py::arg("threads") = py::none(), R"doc(
The power diagram of weighted sites restricted to a domain.

sites: (n, d) array, d = 2 or 3. weights: (n,) array or None (zeros: the
Voronoi diagram). domain: an opd.Domain, a spec string, or None ([-1, 1]^d).
threads: None (all cores) or a count; the cells do not depend on it.
Returns an opd.PowerDiagram. The GIL is released while it runs.
)doc");

  py::class_<EnergyOut>(m, "Energy", R"doc(
The OPD energy of weighted sites (opd.energy).

energy: with the working rule (`quadrature`), what the optimizer minimizes;
reference_energy, reference_error, reference_quadrature: with the reference
rule (what `opd mesh` reports) and an estimate of its quadrature error;
errors (n,): each cell's energy; fit_values (n,), fit_gradients (n, d),
fit_centers (n, d): each cell's best affine fit
P_i(x) = value + gradient . (x - center); grad_x (n, d), grad_w (n,): dE/dx
and dE/dw (None unless gradient=True); n_empty; diagram.
)doc")
      .def_readonly("energy", &EnergyOut::energy)
      .def_readonly("reference_energy", &EnergyOut::reference_energy)
      .def_readonly("reference_error", &EnergyOut::reference_error)
      .def_readonly("reference_quadrature", &EnergyOut::reference_quadrature)
      .def_readonly("n_empty", &EnergyOut::n_empty)
      .def_readonly("errors", &EnergyOut::errors)
      .def_readonly("fit_values", &EnergyOut::fit_values)
      .def_readonly("fit_gradients", &EnergyOut::fit_gradients)
      .def_readonly("fit_centers", &EnergyOut::fit_centers)
      .def_readonly("grad_x", &EnergyOut::grad_x)
      .def_readonly("grad_w", &EnergyOut::grad_w)
      .def_readonly("diagram", &EnergyOut::diagram)
      .def("__repr__", [](const EnergyOut& e) {
        std::ostringstream s;
        s.precision(10);
        s << "<opd.Energy " << e.energy << ">";
        return s.str();
      });

  m.def("energy", &energy, py::arg("sites"), py::arg("weights") = py::none(), py::arg("domain") = py::none(),
        py::arg("f") = "aniso100", py::arg("rho") = py::none(), py::arg("quadrature") = 4,
        py::arg("gradient") = false, py::arg("threads") = py::none(), R"doc(
The OPD energy E = sum_i integral over cell i of rho (f - P_i)^2, P_i the best
affine fit on cell i, and optionally its gradient.

sites (n, d), weights (n,) or None, domain (opd.Domain, spec or None:
[-1, 1]^d); f, rho: a formula string ("100*x^2+y^2"), a built-in name
("sincos", see opd.builtins()), or a Python callable taking an (m, d) array
of points and returning (m,) values (see opd.Field for derivatives); rho
None is 1. Returns an opd.Energy. ValueError for bad input or a field that
is not finite somewhere (the message names the point).
)doc");

  py::class_<MeshRun, std::shared_ptr<MeshRun>>(m, "MeshResult", R"doc(
The result of opd.mesh.

sites (n, d), weights (n,), energy (the working rule's, what was minimized),
reference_energy and reference_error (the reference rule's: what `opd mesh`
reports), n_empty, cancelled (stopped early: the best result so far),
stages (a list of dicts: name, seconds, energy, accepted, rejected, cut,
evaluations), total_seconds, init, frame_stretch, domain, diagram (an
opd.PowerDiagram), save(dir).
)doc")
      .def_property_readonly("dim", [](const MeshRun& r) { return r.dim; })
      .def_property_readonly("domain", [](const MeshRun& r) { return r.domain; })
      .def_property_readonly("f", [](const MeshRun& r) { return r.f; })
      .def_property_readonly("rho", [](const MeshRun& r) { return r.rho; })
      .def_property_readonly("sites", [](const MeshRun& r) {
        return with_dim(r.dim, [&](auto k) { return py::object(array_of<decltype(k)::value>(r.get<decltype(k)::value>().sites.positions)); });
      })
      .def_property_readonly("weights", [](const MeshRun& r) {
        return with_dim(r.dim, [&](auto k) { return array_of(r.get<decltype(k)::value>().sites.weights); });
      })
#define OPD_RESULT_FIELD(name)                                                                  \
  .def_property_readonly(#name, [](const MeshRun& r) {                                          \
    return with_dim(r.dim, [&](auto k) { return py::cast(r.get<decltype(k)::value>().name); }); \
  })
      OPD_RESULT_FIELD(energy) OPD_RESULT_FIELD(reference_energy) OPD_RESULT_FIELD(reference_error)
      OPD_RESULT_FIELD(n_empty) OPD_RESULT_FIELD(cancelled) OPD_RESULT_FIELD(total_seconds)
      OPD_RESULT_FIELD(frame_stretch) OPD_RESULT_FIELD(from_start)
#undef OPD_RESULT_FIELD
      .def_property_readonly("init", [](const MeshRun& r) {
        return with_dim(r.dim, [&](auto k) { return std::string(init_name(r.get<decltype(k)::value>().init_used)); });
      })
      .def_property_readonly("stages", [](const MeshRun& r) {
        return with_dim(r.dim, [&](auto k) { return stages_of<decltype(k)::value>(r.get<decltype(k)::value>()); });
      })
      .def_property_readonly("diagram", &run_diagram, "The power diagram of the result (an opd.PowerDiagram)")
      .def("save", &save, py::arg("dir"), py::arg("svg_sites") = false, R"doc(
Writes the files of `opd mesh -o dir` into dir (created if missing):
sites.csv, report.json, cells.vtu / cells.obj / cells.off, histograms.svg
and the pictures (2D: mesh.svg, fitted.svg; 3D: cutaway.svg, exterior.svg),
each whole or not at all. Returns the file names written.
)doc")
      .def("__repr__", [](const MeshRun& r) {
        return with_dim(r.dim, [&](auto k) {
          const auto& x = r.get<decltype(k)::value>();
          std::ostringstream s;
          s.precision(10);
          s << "<opd.MeshResult " << x.sites.size() << " sites, reference_energy " << x.reference_energy
            << (x.cancelled ? ", cancelled" : "") << ">";
          return s.str();
        });
      });

  m.def("_mesh", &mesh, py::arg("f"), py::arg("rho"), py::arg("domain"), py::arg("n"), py::arg("seed"),
        py::arg("method"), py::arg("init"), py::arg("threads"), py::arg("progress"), py::arg("start"),
        py::arg("start_weights"), py::arg("quadrature"), py::arg("schedule"));

  m.def("builtins", [] { return builtin_field_names(); },
        "The names of the built-in fields (f or rho by name: compiled, with exact derivatives).");
  m.def("builtin_formula", &builtin_formula, py::arg("name"), "A built-in field's formula, e.g. for \"sincos\".");
  m.def("spatial_order", &spatial_order_of, py::arg("sites"),
        R"doc(spatial_order(sites (n, d)) -> (n,) int: a permutation along a Morton curve.

sites[order] puts sites near each other in space near each other in index.
Number sites so once when their diagram or energy is evaluated many times
(your own optimizer): a 2D energy of 1e5 sites in random order is ~1.5x
slower on 1 thread, 2x on 2 (docs/optimizer.md). opd.mesh does it itself.
Deterministic (ties by index).)doc");
  m.def("cached_memory", [] { return opd::large_page_cache_bytes(); },
        R"doc(Bytes of freed diagram and energy arrays opd keeps mapped for reuse.

Large arrays (diagrams of many sites) are not handed back to the system when
freed: the next diagram reuses them instead of paying page faults again
(docs/kernel.md). At most set_cached_memory_limit() bytes are kept.)doc");
  m.def("release_cached_memory", [] {
          const std::size_t kept = opd::large_page_cache_bytes();
          opd::release_large_page_cache();
          return kept;
        },
        "Unmaps the freed arrays opd keeps for reuse; returns how many bytes that was.");
  m.def("set_cached_memory_limit", [](std::size_t bytes) { return opd::set_large_page_cache_limit(bytes); },
        py::arg("nbytes"),
        "The most bytes of freed arrays kept for reuse (0: none; default an eighth of the physical memory). "
        "Unmaps what is kept beyond it; returns the previous limit.");
  m.def("_set_whole_passes", &set_whole_passes, py::arg("on"),
        "Bench only: False evaluates Python fields once per cell instead of once per pass.");
  m.attr("__version__") = OPD_VERSION;
}
