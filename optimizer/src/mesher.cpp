#include "opd/mesher.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "opd/metric_frame.h"
#include "opd/metric_lloyd.h"
#include "opd/ovt.h"
#include "opd/reference_energy.h"
#include "opd/site_operations.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace opd {

void MesherOptions::check() const {
  if (n_sites < 1) throw std::invalid_argument("mesher: n must be >= 1, got " + std::to_string(n_sites));
  if (batches < 1) throw std::invalid_argument("mesher: batches must be >= 1");
  if (!(lambda >= 0) || !(beta >= 0)) throw std::invalid_argument("mesher: lambda and beta must be >= 0");
  if (!(global_fraction >= 0 && global_fraction < 0.5))
    throw std::invalid_argument("mesher: global_fraction must be in [0, 0.5)");
  if (!(max_frame_stretch >= 1)) throw std::invalid_argument("mesher: max_frame_stretch must be >= 1");
  if (!(mcm_rejection_shrink > 0 && mcm_rejection_shrink <= 1))
    throw std::invalid_argument("mesher: mcm_rejection_shrink must be in (0, 1]");
  if (mcm_trials < 1) throw std::invalid_argument("mesher: mcm_trials must be >= 1");
  if (!(mcm_relative_decrease >= 0) || !(mcm_remaining_fraction >= 0 || mcm_remaining_fraction == kAutomatic) ||
      mcm_decrease_window < 1)
    throw std::invalid_argument(
        "mesher: mcm_relative_decrease and mcm_remaining_fraction must be >= 0, mcm_decrease_window >= 1");
  auto cap_ok = [](int v) { return v >= 0 || v == kAutomatic; };
  if (max_rejections < 1 || !cap_ok(position_iterations) || !cap_ok(weight_iterations) ||
      mcm_lbfgs_iterations < 0 || batch_lbfgs_iterations < 0)
    throw std::invalid_argument("mesher: bad MCM limits");
  local.check();
}

MesherOptions MesherOptions::resolved(int dimension) const {
  MesherOptions o = *this;
  const bool plane = dimension == 2;
  if (o.position_iterations == kAutomatic) o.position_iterations = plane ? 10 : 0;
  if (o.weight_iterations == kAutomatic) o.weight_iterations = plane ? 10 : 5;
  if (o.mcm_remaining_fraction == kAutomatic) o.mcm_remaining_fraction = plane ? 3e-4 : 1e-3;
  return o;
}

const char* init_name(Init init) {
  switch (init) {
    case Init::paper: return "paper";
    case Init::metric: return "metric";
    case Init::random: return "random";
  }
  return "?";
}

Init parse_init(const std::string& name) {
  if (name == "paper") return Init::paper;
  if (name == "metric") return Init::metric;
  if (name == "random") return Init::random;
  throw std::invalid_argument("unknown initialization \"" + name + "\" (known: paper, metric, random)");
}

namespace {

class Cancelled {};

// The optimizer's current point with everything derived from it: the diagram,
// per-cell errors and shapes. Each concurrent MCM trial works on its own.
template <int D>
struct State {
  Points<D> sites;
  Eigen::VectorXd weights;
  PowerDiagram<D> diagram;
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> energy;
  std::vector<CellShape<D>> shapes;
  long evaluations = 0;  // diagrams computed (Lloyd steps of the metric initialization not counted)
};

// Concurrent MCM trials in lockstep (see Mesher::search_trials): before its
// evaluation k + 1 a trial publishes that it goes past k, waits until every
// other trial has gone past k or stopped, and is stopped if one that stopped
// within k evaluations has a lower energy than its best.
class Race {
 public:
  explicit Race(int count) : past_(count), stopped_(count), energy_(count) {
    for (int t = 0; t < count; ++t) {
      past_[t].store(-1);
      stopped_[t].store(-1);
    }
  }
  bool proceed(int t, int k, double best) {
    past_[t].store(k, std::memory_order_release);
    double lowest = std::numeric_limits<double>::infinity();
    for (int u = 0; u < int(past_.size()); ++u) {
      if (u == t) continue;
      int stop;
      while ((stop = stopped_[u].load(std::memory_order_acquire)) < 0 && past_[u].load(std::memory_order_acquire) < k)
        std::this_thread::yield();
      if (stop >= 0 && stop <= k) lowest = std::min(lowest, energy_[u]);
    }
    return !(best > lowest);
  }
  void finish(int t, int evaluations, double energy) {
    energy_[t] = energy;
    stopped_[t].store(evaluations, std::memory_order_release);
  }

 private:
  std::vector<std::atomic<int>> past_, stopped_;
  std::vector<double> energy_;  // written before stopped_ is published
};

// Tells the race that trial t stopped, whatever ends its search (an exception
// too: the others would wait for it forever). At namespace scope because clang
// 14 rejects a local class's destructor inside an OpenMP loop of a template.
struct RaceFinish {
  Race& race;
  int t;
  bool publish;
  LocalSearchResult result;
  ~RaceFinish() {
    if (publish) race.finish(t, result.evaluations, result.energy);
  }
};

// False under OMP_WAIT_POLICY=active: a thread waiting at a barrier then
// spins instead of sleeping, and keeps its core.
bool waiting_threads_sleep() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  if (!policy) return true;
  std::string value(policy);
  for (char& c : value) c = char(std::tolower(static_cast<unsigned char>(c)));
  return value != "active";
}

// The threads of concurrent trials, shared among those still working: one
// that finished hands its threads to the others. Results do not depend on
// thread counts, so this changes only the time. Not while finished trials'
// threads spin (waiting_threads_sleep): a lent thread would share a core with
// one, and Fig. 8 took 1.6-1.7x the time.
class SharedThreads {
 public:
  SharedThreads(int total, int each, int working)
      : total_(waiting_threads_sleep() ? total : each), each_(each), working_(working) {}
  int share() const { return std::max(each_, total_ / std::max(1, working_.load(std::memory_order_relaxed))); }
  std::function<int()> budget() const {
    return [this] { return share(); };
  }
  void done() { working_.fetch_sub(1, std::memory_order_relaxed); }

 private:
  const int total_, each_;
  std::atomic<int> working_;
};

// Lets parallel regions inside a parallel region run on a team of their own
// while it lives (OpenMP's default runs them on the calling thread alone).
// The setting is process-wide: meshes run at once from several threads of a
// caller may restore it early, which costs time only.
struct NestedParallelism {
#ifdef _OPENMP
  const int levels = omp_get_max_active_levels();
  NestedParallelism() {
    if (levels < 2) omp_set_max_active_levels(2);
  }
  ~NestedParallelism() {
    if (levels < 2) omp_set_max_active_levels(levels);
  }
#endif
};

// The threads a run may use: `requested`, or all of OpenMP's (0).
int total_threads(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  return requested > 0 ? requested : 1;
#endif
}

// A metric start whose power sites lie further than this many mean spacings
// from their cells on average is replaced by its cells' Voronoi diagram
// (seed 2, after alignment: Figs 15, 10, 1c below 0.01, 8 0.85; 1b 2.2, 9a
// 2.7, 7 and 14 7.1-7.2).
constexpr double kFarSites = 1.0;

// Given sites and weights to start from (in the coordinates the mesher runs in).
template <int D>
struct Start {
  Points<D> sites;
  Eigen::VectorXd weights;
};

template <int D>
class Mesher {
 public:
  Mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho, const MesherOptions& o,
         const Start<D>* start = nullptr)
      : domain_(domain), f_(f), rho_(rho), o_(o.resolved(D)), random_(o.seed), start_(clock::now()),
        given_(start) {}

  MeshResult<D> run() {
    MeshResult<D> out;
    out.from_start = given_ != nullptr;
    try {
      if (given_) {
        stage("start", [&] { start_from_given(); }, out);
      } else {
        stage("init", [&] { initialize(out.init_used); }, out);
      }
      stage("positions", [&] { monte_carlo(false, o_.position_iterations, out.stages.back()); }, out);
      stage("positions+weights", [&] { monte_carlo(true, o_.weight_iterations, out.stages.back()); }, out);
      if (o_.polish) stage("polish", [&] { polish(); }, out);
    } catch (const Cancelled&) {
      out.cancelled = true;
    }
    State<D>& s = state_;
    if (s.sites.cols() == 0) {  // cancelled before the first batch existed
      s.sites = Points<D>(D, 0);
      s.weights.resize(0);
    }
    if (s.sites.cols() > 0) {
      // The user asked for n cells: a last local search may have hidden some
      // again, so revive them (a few rounds at most) before returning.
      analyze(s, o_.local.energy.threads);
      for (int round = 0; round < 3 && s.energy.n_empty > 0 && !out.cancelled; ++round)
        revive_empty(s, true, o_.local.energy.threads);
      out.energy = s.energy.energy;
      out.n_empty = s.energy.n_empty;
    }
    out.sites = s.sites;
    out.weights = s.weights;
    out.total_seconds = elapsed();
    return out;
  }

 private:
  using clock = std::chrono::steady_clock;
  double elapsed() const { return std::chrono::duration<double>(clock::now() - start_).count(); }

  template <class Body>
  void stage(const std::string& name, Body body, MeshResult<D>& out) {
    const double t0 = elapsed();
    out.stages.push_back(MeshStage{name, 0, 0, 0, 0});
    current_stage_ = name;
    const long evaluations_before = evaluations();
    auto finish = [&] {
      out.stages.back().seconds = elapsed() - t0;
      out.stages.back().energy = energy_value_;
      out.stages.back().evaluations = int(evaluations() - evaluations_before);
    };
    try {
      body();
    } catch (const Cancelled&) {
      finish();
      throw;
    }
    finish();
  }

  long evaluations() const { return state_.evaluations + trial_evaluations_; }

  void report(int iteration) {
    if (!o_.progress) return;
    MeshProgress p{current_stage_, iteration, energy_value_, elapsed(), int(state_.sites.cols())};
    if (!o_.progress(p)) throw Cancelled();
  }

  // Diagram, per-cell errors and shapes of the state's sites and weights.
  void analyze(State<D>& s, int threads) const {
    s.diagram.compute(s.sites, s.weights, domain_, DiagramOptions{threads, 2.0});
    ++s.evaluations;
    EnergyOptions e = o_.local.energy;
    e.gradient = false;
    e.threads = threads;
    s.evaluator.evaluate(s.diagram, s.sites, f_, rho_, e, s.energy);
    s.shapes.resize(s.sites.cols());
    for (int i = 0; i < s.sites.cols(); ++i) s.shapes[i] = cell_shape<D>(s.diagram.cell(i));
    if (o_.split_axis == SplitAxis::metric_axis) set_metric_axes(s);
  }

  // Every cell's metric_axis, from f's Hessians at the centroids (one batch).
  void set_metric_axes(State<D>& s) const {
    const int n = int(s.sites.cols());
    std::vector<double> x(n), y(n), z(n), h(6 * std::size_t(n));
    for (int i = 0; i < n; ++i) {
      x[i] = s.shapes[i].centroid[0];
      y[i] = s.shapes[i].centroid[1];
      z[i] = D == 3 ? s.shapes[i].centroid[D - 1] : 0.0;
    }
    f_.hessians(PointBatch{x.data(), y.data(), D == 3 ? z.data() : nullptr, n}, h.data());
    for (int i = 0; i < n; ++i)
      if (!s.diagram.cell(i).empty) s.shapes[i].metric_axis = metric_long_axis<D>(s.shapes[i], hessian_matrix<D>(&h[6 * i]));
  }

  // Indices sorted by cell error, largest first (ties by index: deterministic).
  static std::vector<int> by_error_descending(const State<D>& s) {
    std::vector<int> order(s.energy.cell_energy.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return s.energy.cell_energy[a] > s.energy.cell_energy[b]; });
    return order;
  }

  // A local search from the state; `base` replaces the options' `local`.
  LocalSearchResult search(State<D>& s, bool with_weights, int threads, int iterations = 0,
                           const LocalSearchOptions* base = nullptr) const {
    LocalSearchOptions local = base ? *base : o_.local;
    local.optimize_weights = with_weights;
    local.energy.threads = threads;
    if (iterations > 0) local.max_iterations = iterations;
    const LocalSearchResult r = local_search<D>(s.sites, s.weights, domain_, f_, rho_, local);
    s.evaluations += r.evaluations;
    return r;
  }

  // Sites whose cells are empty are dead weight the user paid for: give each
  // a part of the cell of largest error (split along its short axis), then
  // re-run the local search once. Requires analyze() of the state.
  //
  // Moving the host and the revived site to the two split points with the
  // host's weight (the paper's insertion) halves the host's cell only when
  // sites sit in their cells and weights are alike. In the OVT gauge of the
  // metric initialization (sites far from their cells, large weights) both
  // cells landed elsewhere and the revived one stayed empty (bench_soak seed
  // 250). With weights free, the host therefore stays and the revived site
  // gets the weight whose bisector with it is the split plane
  // (split_weighted): a non-empty cell in any gauge. The diagram is
  // recomputed after each such split, so the next one sees it (else a later
  // revived cell could swallow an earlier one). Positions-only stages keep
  // the paper's move (weights as they are) and use split_weighted for a cell
  // still empty after it, in a second round.
  //
  // In that gauge the local search itself is ill-conditioned and can hide
  // cells again (bench_soak seed 298: 4 revived, 45 of 71 empty after the
  // search, either move): if it leaves more empty cells than the revival did,
  // the revived state is kept instead.
  //
  // `base` and `iterations` as in search(): an MCM trial's revival searches by
  // the trial's rules (settle).
  void revive_empty(State<D>& s, bool with_weights, int threads, const LocalSearchOptions* base = nullptr,
                    int iterations = 0) const {
    if (s.energy.n_empty == 0) return;
    for (int round = 0; round < 3 && s.energy.n_empty > 0; ++round) {
      const bool weighted = with_weights || round > 0;
      const std::vector<int> order = by_error_descending(s);
      int next = 0;
      for (int i = 0; i < s.sites.cols(); ++i) {
        if (!s.diagram.cell(i).empty) continue;
        while (next < int(order.size()) && s.diagram.cell(order[next]).empty) ++next;
        if (next == int(order.size())) break;
        const int host = order[next++];
        if (weighted) {
          Vec<D> site;
          split_weighted<D>(s.diagram, s.sites, s.weights, host, o_.split_axis, site, s.weights[i]);
          s.sites.col(i) = site;
          s.diagram.compute(s.sites, s.weights, domain_, DiagramOptions{threads, 2.0});
          ++s.evaluations;
        } else {
          Vec<D> a, b;
          split_cell<D>(s.shapes[host], o_.split_axis, a, b);
          s.sites.col(host) = a;
          s.sites.col(i) = b;
          s.weights[i] = s.weights[host];
        }
      }
      analyze(s, threads);
    }
    const Points<D> revived = s.sites;
    const Eigen::VectorXd revived_weights = s.weights;
    const int revived_empty = s.energy.n_empty;
    search(s, with_weights, threads, iterations, base);
    analyze(s, threads);
    if (s.energy.n_empty > revived_empty) {
      s.sites = revived;
      s.weights = revived_weights;
      analyze(s, threads);
    }
  }

  // The given diagram as it is, its empty cells revived (with weights: the
  // start may be weighted).
  void start_from_given() {
    State<D>& s = state_;
    const int threads = o_.local.energy.threads;
    s.sites = given_->sites;
    s.weights = given_->weights;
    analyze(s, threads);
    revive_empty(s, true, threads);
    energy_value_ = s.energy.energy;
    report(0);
  }

  void initialize(Init& used) {
    State<D>& s = state_;
    const int threads = o_.local.energy.threads;
    used = o_.init;
    if (used == Init::metric) metric_initialization();
    if (used == Init::random) {
      s.sites.resize(D, o_.n_sites);
      for (int i = 0; i < o_.n_sites; ++i) s.sites.col(i) = random_point<D>(domain_, random_);
      s.weights = Eigen::VectorXd::Zero(o_.n_sites);
      energy_value_ = search(s, false, threads).energy;
      report(0);
    }
    if (used == Init::paper) paper_initialization();
    analyze(s, threads);
    revive_empty(s, used == Init::metric, threads);
    energy_value_ = s.energy.energy;
  }

  // Lloyd from random sites on cells that follow f's Hessian: OVT's (tangent
  // planes of f) for a convex f, else those of a convex surrogate with |H|
  // (metric_lloyd.h).
  void metric_initialization() {
    State<D>& s = state_;
    const int n = o_.n_sites;
    Points<D> x(D, n);
    for (int i = 0; i < n; ++i) x.col(i) = random_point<D>(domain_, random_);
    s.diagram.compute(x, Eigen::VectorXd(), domain_, DiagramOptions{o_.local.energy.threads, 2.0});
    ++s.evaluations;
    LloydOptions lloyd;
    lloyd.iterations = o_.lloyd_iterations;
    lloyd.threads = o_.local.energy.threads;
    // Where f is convex its own tangent planes: the surrogate's (integration
    // errors, capped anisotropy) started Figs 1b and 7 18% and 23% higher.
    if (is_convex_on<D>(s.diagram, f_)) {
      ovt_lloyd<D>(x, domain_, f_, lloyd);
      ovt_power_diagram<D>(x, f_, s.sites, s.weights);
    } else {
      metric_lloyd<D>(x, domain_, f_, lloyd, s.sites, s.weights);
    }
    align_power_diagram<D>(s.sites, s.weights, x);  // x: the centroids of its cells
    // Where the cells' sizes vary, power sites of cells that follow f's
    // Hessian lie far from their cells (OVT's are grad f / 2: x^4 + y^4 bunches
    // them near the axes) and no gauge brings them back; such a diagram is
    // slow to build (the neighbour search starts at the site) and perturbed far
    // more than its cells' sizes mean. Then start from the Voronoi diagram of
    // the Lloyd result: its cell sizes without its shapes. Not without the
    // metric frame: there a far diagram may be the only carrier of f's mean
    // anisotropy (100 x^2 + y^2: sites (100 x, y) / 2), which the frame takes
    // over otherwise.
    if (o_.metric_frame && mean_site_offset<D>(s.sites, x, domain_) > kFarSites) {
      s.sites = x;
      s.weights.setZero();
    } else {
      fit_power_diagram_in_box<D>(s.sites, s.weights, domain_.bounding_box());
    }
    energy_value_ = search(s, true, o_.local.energy.threads).energy;
    report(0);
  }

  void paper_initialization() {
    State<D>& s = state_;
    const int threads = o_.local.energy.threads;
    const int n = o_.n_sites;
    const int batch = (n + o_.batches - 1) / o_.batches;
    s.sites.resize(D, batch);
    for (int i = 0; i < batch; ++i) s.sites.col(i) = random_point<D>(domain_, random_);
    s.weights = Eigen::VectorXd::Zero(batch);
    energy_value_ = search(s, false, threads).energy;
    report(0);
    for (int round = 1; s.sites.cols() < n; ++round) {
      analyze(s, threads);
      revive_empty(s, false, threads);
      const int old = int(s.sites.cols()), add = std::min(batch, n - old);
      const std::vector<int> order = by_error_descending(s);
      s.sites.conservativeResize(D, old + add);
      s.weights.conservativeResize(old + add);
      s.shapes.resize(old + add);
      for (int k = 0; k < add; ++k) {
        const int host = order[k % old];
        Vec<D> a, b;
        split_cell<D>(s.shapes[host], o_.split_axis, a, b);
        s.sites.col(host) = a;
        s.sites.col(old + k) = b;
        s.weights[old + k] = 0;
        s.shapes[old + k] = s.shapes[host];
      }
      perturb_positions<D>(s.sites, s.shapes, o_.lambda, domain_.bounding_box(), random_);
      if (s.sites.cols() < n) {
        energy_value_ = search(s, false, threads, o_.batch_lbfgs_iterations).energy;
      } else if (o_.polish || o_.position_iterations > 0 || o_.weight_iterations > 0) {
        // The last batch, with a Monte-Carlo stage (which perturbs every site)
        // or the polish still to come: searched by the MCM trials' rules.
        const LocalSearchOptions trial = trial_options();
        energy_value_ = search(s, false, threads, o_.mcm_lbfgs_iterations, &trial).energy;
      } else {
        energy_value_ = search(s, false, threads).energy;  // the last batch is the result
      }
      report(round);
    }
  }

  // MCM trials stop short of convergence: converge the result. Unless the
  // search found a lower energy the state stays as it was, not re-analyzed: a
  // diagram reused for other sites can give the same sites' energy 1e-16
  // apart (2D cells start from their old neighbours, power_diagram.h).
  void polish() {
    const int threads = o_.local.energy.threads;
    State<D>& s = state_;
    const Points<D> sites = s.sites;
    const Eigen::VectorXd weights = s.weights;
    search(s, true, threads);
    if (s.sites != sites || s.weights != weights) {
      PowerDiagram<D> diagram = s.diagram;
      EnergyResult<D> energy = s.energy;
      std::vector<CellShape<D>> shapes = s.shapes;
      analyze(s, threads);
      if (!(s.energy.energy < energy_value_)) {
        s.sites = sites;
        s.weights = weights;
        std::swap(s.diagram, diagram);
        std::swap(s.energy, energy);
        std::swap(s.shapes, shapes);
      }
    }
    energy_value_ = s.energy.energy;
    report(0);
  }

  // One MCM perturbation of the current state into `trial`: perturb globally
  // (remove the lowest-error sites, split the highest-error cells), then
  // locally; `scale` multiplies the number of global moves, lambda and beta.
  void perturb(State<D>& trial, bool with_weights, double scale) {
    const State<D>& s = state_;
    trial.sites = s.sites;
    trial.weights = s.weights;
    const int n = int(s.sites.cols());
    const std::vector<int> order = by_error_descending(s);
    const int moves = n >= 4 ? std::max(1, int(std::lround(o_.global_fraction * scale * n))) : 0;
    for (int k = 0; k < moves; ++k) {
      const int host = order[k], removed = order[n - 1 - k];
      Vec<D> a, b;
      split_cell<D>(s.shapes[host], o_.split_axis, a, b);
      trial.sites.col(host) = a;
      trial.sites.col(removed) = b;
      trial.weights[removed] = s.weights[host];
    }
    perturb_positions<D>(trial.sites, s.shapes, scale * o_.lambda, domain_.bounding_box(), random_);
    if (with_weights)
      for (int i = 0; i < n; ++i)
        trial.weights[i] += scale * o_.beta * s.shapes[i].short_length * s.shapes[i].short_length * (2 * random_.uniform() - 1);
  }

  // The local search rules of an MCM trial (its iteration cap: mcm_lbfgs_iterations).
  LocalSearchOptions trial_options() const {
    LocalSearchOptions local = o_.local;
    if (o_.mcm_relative_decrease > 0) local.relative_decrease = o_.mcm_relative_decrease;
    local.remaining_fraction = o_.mcm_remaining_fraction;
    if (o_.mcm_relative_decrease > 0 || o_.mcm_remaining_fraction > 0) local.decrease_window = o_.mcm_decrease_window;
    return local;
  }

  // A trial's local search; `proceed`, `thread_budget` and `snapshots` as in
  // LocalSearchOptions.
  LocalSearchResult trial_search(State<D>& trial, bool with_weights, int threads,
                                 std::function<bool(int, double)> proceed, std::function<int()> thread_budget,
                                 std::vector<SearchSnapshot>* snapshots) const {
    LocalSearchOptions local = trial_options();
    local.proceed = std::move(proceed);
    local.thread_budget = std::move(thread_budget);
    local.snapshots = snapshots;
    return search(trial, with_weights, threads, o_.mcm_lbfgs_iterations, &local);
  }

  // After its search: the trial's cells, and the revival of those it emptied,
  // searched by the trial's rules: a converged search there (150 L-BFGS
  // iterations) was 37% of Fig. 12b's position+weight stage (seed 1, 2
  // threads: 305 of 823 evaluations, 45-70 per revival). The revival's
  // search asks `thread_budget` for its threads.
  void settle(State<D>& trial, bool with_weights, int threads, std::function<int()> thread_budget) const {
    analyze(trial, threads);
    LocalSearchOptions local = trial_options();
    local.thread_budget = std::move(thread_budget);
    revive_empty(trial, with_weights, threads, &local, o_.mcm_lbfgs_iterations);
  }

  // The trials of one iteration, searched side by side. A trial still running
  // when another has stopped (after N evaluations, at energy E) is stopped at
  // N too if its best is above E: it would lose (Fig. 9a: the iteration waited
  // for trials of up to 240 evaluations next to ones of 65). Decided on
  // evaluation counts, never on time: each trial, before each evaluation,
  // waits until the others are past the same count or have stopped (Race).
  // On fewer threads than trials they run to their own ends, and are then cut
  // back to the best point the lockstep would have kept: the same result.
  // Fig. 9a, 9b, 8, 1c (seeds 1-3): mean energies within -0.4%..+0.03% of
  // uncut trials, the evaluations the iterations wait for 10-18% fewer.
  // A trial that stopped, or settled, hands its threads to the others
  // (SharedThreads, through nested parallel regions): a lower trial goes on
  // alone for 8-12% of the search evaluations of Figs 8, 9a and 12b (seed 1),
  // a trial's revival of emptied cells for up to 60 evaluations on Fig. 10.
  void search_trials(bool with_weights, int requested, MeshStage& stage) {
    const int count = o_.mcm_trials;
    const int total = total_threads(requested);
    const int concurrent = std::min(count, total);
    const int threads = std::max(1, total / concurrent);  // each trial's
    const bool cut = o_.mcm_cut_losers && count > 1;
    // An exception may not leave a parallel region: the first trial's is
    // rethrown after it (a NaN of f, say, is the same error either way).
    std::vector<std::exception_ptr> failure(count);
    std::vector<std::vector<SearchSnapshot>> snapshots(count);
    std::vector<int> length(count);
    std::vector<std::uint8_t> stopped(count, 0);
    Race race(count);
    bool lockstep = false;
    [[maybe_unused]] NestedParallelism nested;
    SharedThreads searching(total, threads, count), settling(total, threads, count);
#ifdef _OPENMP
#pragma omp parallel num_threads(concurrent) if (concurrent > 1)
#endif
    {
      // In lockstep only with a thread per trial (else a trial would wait for
      // one queued behind it on its own thread); otherwise cut afterwards.
#ifdef _OPENMP
      const bool together = cut && omp_get_num_threads() == count;
#pragma omp single
      lockstep = together;
#pragma omp for schedule(static, 1)
#else
      const bool together = false;
#endif
      for (int t = 0; t < count; ++t) {
        try {
          RaceFinish finish{race, t, together, LocalSearchResult{std::numeric_limits<double>::infinity(), 0, 0, false}};
          std::function<bool(int, double)> proceed;
          if (together)
            proceed = [&race, &stopped, t](int k, double best) {
              if (race.proceed(t, k, best)) return true;
              stopped[t] = 1;
              return false;
            };
          finish.result = trial_search(trials_[t], with_weights, threads, std::move(proceed), searching.budget(),
                                       cut && !together ? &snapshots[t] : nullptr);
          length[t] = finish.result.evaluations;
        } catch (...) {
          failure[t] = std::current_exception();
        }
        searching.done();
      }
    }
    for (const std::exception_ptr& e : failure)
      if (e) std::rethrow_exception(e);
    if (cut && !lockstep) cut_back(snapshots, length, stopped);
    stage.cut += int(std::count(stopped.begin(), stopped.end(), 1));
#ifdef _OPENMP
#pragma omp parallel for schedule(static, 1) num_threads(concurrent) if (concurrent > 1)
#endif
    for (int t = 0; t < count; ++t) {
      try {
        settle(trials_[t], with_weights, threads, settling.budget());
      } catch (...) {
        failure[t] = std::current_exception();
      }
      settling.done();
    }
    for (const std::exception_ptr& e : failure)
      if (e) std::rethrow_exception(e);
  }

  // Without lockstep: the cuts it makes (see search_trials), from
  // the trials' complete searches. Events in order of evaluation count: at a
  // trial's own stop k, every trial still running whose best within k is above
  // the lowest stopped energy is cut at k and rolled back to that best.
  void cut_back(const std::vector<std::vector<SearchSnapshot>>& snapshots, const std::vector<int>& length,
                std::vector<std::uint8_t>& stopped) {
    const int count = int(length.size());
    const auto best_within = [&](int t, int k) -> const SearchSnapshot* {
      const SearchSnapshot* found = nullptr;
      for (const SearchSnapshot& s : snapshots[t])
        if (s.evaluations <= k) found = &s;
      return found;
    };
    std::vector<int> stop = length;
    std::vector<double> energy(count);
    for (int t = 0; t < count; ++t) energy[t] = snapshots[t].empty() ? std::numeric_limits<double>::infinity() : snapshots[t].back().energy;
    std::vector<int> events = length;
    std::sort(events.begin(), events.end());
    for (int k : events) {
      double lowest = std::numeric_limits<double>::infinity();
      for (int u = 0; u < count; ++u)
        if (stop[u] <= k) lowest = std::min(lowest, energy[u]);
      for (int t = 0; t < count; ++t) {
        if (stop[t] <= k) continue;
        const SearchSnapshot* s = best_within(t, k);
        const double best = s ? s->energy : std::numeric_limits<double>::infinity();
        if (!(best > lowest)) continue;
        stop[t] = k;
        energy[t] = best;
        stopped[t] = 1;
        if (s) {
          trials_[t].sites = Eigen::Map<const Points<D>>(s->positions.data(), D, trials_[t].sites.cols());
          trials_[t].weights = s->weights;
        }
        trials_[t].evaluations -= length[t] - k;  // as many as the concurrent run did
      }
    }
  }

  // Modified MCM: perturb, search, keep the result only if lower. Each
  // iteration tries `mcm_trials` perturbations of the same state, drawn one
  // after the other and searched side by side (one thread each where there
  // are enough: a small diagram parallelizes poorly, independent searches
  // perfectly), and keeps the lowest if it beats the current state. The cap
  // counts iterations, so the chain is as deep as the paper's (counting trials
  // halved the position+weight stage's five steps: Fig. 1b 6% higher over
  // seeds 4-9); rejections count perturbations, so a stage ends after as many
  // rejected ones as the paper's (two rejected iterations for three). The
  // schedule and the draws depend on mcm_trials only, never on the thread count.
  // After each rejected iteration the perturbations shrink by
  // mcm_rejection_shrink, back to full size after an accepted one.
  void monte_carlo(bool with_weights, int cap, MeshStage& stage) {
    const int requested = o_.local.energy.threads;
    // The state was analyzed by the stage before (initialize, or settle of an
    // accepted trial); analyzing it again could move its energy by rounding.
    energy_value_ = state_.energy.energy;
    trials_.resize(o_.mcm_trials);
    int rejections = 0;
    double scale = 1;
    const int count = o_.mcm_trials;
    for (int iteration = 1; iteration <= cap && rejections < o_.max_rejections; ++iteration) {
      for (int t = 0; t < count; ++t) perturb(trials_[t], with_weights, scale);
      search_trials(with_weights, requested, stage);
      int best = -1;
      for (int t = 0; t < count; ++t) {
        trial_evaluations_ += trials_[t].evaluations;
        trials_[t].evaluations = 0;
        const double e = trials_[t].energy.energy;
        if (e < (best < 0 ? energy_value_ : trials_[best].energy.energy)) best = t;
      }
      if (best >= 0) {
        std::swap(state_.sites, trials_[best].sites);
        std::swap(state_.weights, trials_[best].weights);
        std::swap(state_.diagram, trials_[best].diagram);
        std::swap(state_.energy, trials_[best].energy);
        std::swap(state_.shapes, trials_[best].shapes);
        energy_value_ = state_.energy.energy;
        rejections = 0;
        scale = 1;
        ++stage.accepted;
      } else {
        rejections += count;
        scale *= o_.mcm_rejection_shrink;
        ++stage.rejected;
      }
      report(iteration);
    }
  }

  const Domain<D>& domain_;
  const ScalarField& f_;
  const ScalarField* rho_;
  const MesherOptions o_;  // resolved for D
  Random random_;
  clock::time_point start_;
  std::string current_stage_;
  const Start<D>* given_;          // null: initialize
  State<D> state_;                 // the current point
  std::vector<State<D>> trials_;   // MCM trials of one round
  long trial_evaluations_ = 0;
  double energy_value_ = 0;
};

}  // namespace

// Below this aspect ratio the mean optimal cell counts as round: the frame
// would only add rounding.
constexpr double kRoundEnough = 1.05;

namespace {

// The reference energy of the returned sites in the user's domain.
template <int D>
void add_reference_energy(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                          const MesherOptions& options, MeshResult<D>& result) {
  if (result.sites.cols() == 0) {
    result.reference_energy = result.reference_error = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  const int threads = options.local.energy.threads;
  PowerDiagram<D> diagram;
  diagram.compute(result.sites, result.weights, domain, DiagramOptions{threads, 2.0});
  const ReferenceEnergy<D> reference =
      reference_energy<D>(diagram, result.sites, f, rho, threads, options.local.energy.quadrature_degree);
  result.reference_energy = reference.cells.energy;
  result.reference_error = reference.error;
}

// `start` (may be null) as the same diagram in the frame: q = B^T p, then in
// the gauge that brings its sites nearest to their cells' centroids (B^T p
// is far from B^-1 p where the frame stretches), inside the framed box.
template <int D>
Start<D> start_in_frame(const Start<D>& start, const MetricFrame<D>& frame, const Domain<D>& framed, int threads) {
  Start<D> s = start;
  diagram_to_frame<D>(frame, s.sites, s.weights);
  PowerDiagram<D> diagram;
  diagram.compute(s.sites, s.weights, framed, DiagramOptions{threads, 2.0});
  Points<D> centroids = s.sites;
  for (int i = 0; i < s.sites.cols(); ++i)
    if (!diagram.cell(i).empty) centroids.col(i) = diagram.cell(i).centroid;
  align_power_diagram<D>(s.sites, s.weights, centroids);
  fit_power_diagram_in_box<D>(s.sites, s.weights, framed.bounding_box());
  return s;
}

template <int D>
MeshResult<D> mesh_in_frame(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                            const MesherOptions& options, const Start<D>* given) {
  if (!options.metric_frame) return Mesher<D>(domain, f, rho, options, given).run();
  const auto start = std::chrono::steady_clock::now();
  const MetricFrame<D> frame = mean_metric_frame<D>(domain, f, rho, options.max_frame_stretch);
  if (!(frame.stretch > kRoundEnough)) return Mesher<D>(domain, f, rho, options, given).run();
  const Domain<D> framed = domain_in_frame<D>(domain, frame);
  const FieldInFrame<D> f_framed(f, frame);
  const std::optional<FieldInFrame<D>> rho_framed = rho ? std::optional<FieldInFrame<D>>(std::in_place, *rho, frame) : std::nullopt;
  const std::optional<Start<D>> given_framed =
      given ? std::optional<Start<D>>(start_in_frame<D>(*given, frame, framed, options.local.energy.threads))
            : std::nullopt;
  MeshResult<D> result;
  try {
    result = Mesher<D>(framed, f_framed, rho ? &*rho_framed : nullptr, options, given ? &*given_framed : nullptr).run();
  } catch (const FieldError& e) {  // the bad point in the user's coordinates, not the frame's
    Vec3 x = e.point;
    x.template head<D>() = frame.B * e.point.template head<D>();
    throw e.at(x);
  }
  diagram_from_frame<D>(frame, result.sites, result.weights);
  fit_power_diagram_in_box<D>(result.sites, result.weights, domain.bounding_box());
  // The same diagram up to rounding: report what the returned sites give.
  EnergyOptions e = options.local.energy;
  e.gradient = false;
  const EnergyResult<D> fresh = opd_energy<D>(result.sites, result.weights, domain, f, rho, e);
  result.energy = fresh.energy;
  result.n_empty = fresh.n_empty;
  result.frame_stretch = frame.stretch;
  result.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

template <int D>
MeshResult<D> run_mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Start<D>* given) {
  options.check();
  const auto start = std::chrono::steady_clock::now();
  MeshResult<D> result = mesh_in_frame<D>(domain, f, rho, options, given);
  add_reference_energy<D>(domain, f, rho, options, result);
  result.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options) {
  return run_mesher<D>(domain, f, rho, options, nullptr);
}

template <int D>
void check_start(const Domain<D>& domain, const Points<D>& sites, const Eigen::VectorXd& weights) {
  const int n = int(sites.cols());
  if (n < 1) throw std::invalid_argument("no start sites");
  if (weights.size() != 0 && weights.size() != n)
    throw std::invalid_argument(std::to_string(weights.size()) + " start weights for " + std::to_string(n) +
                                " start sites");
  const Box<D>& box = domain.bounding_box();
  for (int i = 0; i < n; ++i) {
    const std::string site = "start site " + std::to_string(i + 1) + " of " + std::to_string(n);
    if (!sites.col(i).allFinite() || (weights.size() && !std::isfinite(weights[i])))
      throw std::invalid_argument(site + " is not finite");
    if ((sites.col(i).array() < box.lo.array()).any() || (sites.col(i).array() > box.hi.array()).any()) {
      std::ostringstream at;
      for (int a = 0; a < D; ++a) at << (a ? ", " : "") << sites(a, i);
      throw std::invalid_argument(site + " (" + at.str() + ") lies outside the domain's bounding box");
    }
  }
}

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options, const Points<D>& start_sites,
                                    const Eigen::VectorXd& start_weights) {
  check_start<D>(domain, start_sites, start_weights);
  const int n = int(start_sites.cols());
  const Start<D> given{start_sites, start_weights.size() ? start_weights : Eigen::VectorXd(Eigen::VectorXd::Zero(n))};
  return run_mesher<D>(domain, f, rho, options, &given);
}

template MeshResult<2> optimal_power_diagram<2>(const Domain<2>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&);
template MeshResult<3> optimal_power_diagram<3>(const Domain<3>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&);
template void check_start<2>(const Domain<2>&, const Points<2>&, const Eigen::VectorXd&);
template void check_start<3>(const Domain<3>&, const Points<3>&, const Eigen::VectorXd&);
template MeshResult<2> optimal_power_diagram<2>(const Domain<2>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const Points<2>&, const Eigen::VectorXd&);
template MeshResult<3> optimal_power_diagram<3>(const Domain<3>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&, const Points<3>&, const Eigen::VectorXd&);

}  // namespace opd
