// Longer than most files: one class, the driver, whose stages (start,
// initialization, Monte-Carlo trials, polish) share its state and helpers.
#include "mesher_driver.h"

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
#include "opd/cell_quadrature.h"
#include "opd/metric_lloyd.h"
#include "opd/ovt.h"
#include "opd/reference_energy.h"
#include "opd/site_operations.h"
#include "opd/spatial_order.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include "trial_threads.h"

namespace opd {

namespace {

using namespace trial_threads;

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

// A metric start whose power sites lie further than this many mean spacings
// from their cells on average is replaced by its cells' Voronoi diagram
// (seed 2, after alignment: Figs 15, 10, 1c below 0.01, 8 0.85; 1b 2.2, 9a
// 2.7, 7 and 14 7.1-7.2).
constexpr double kFarSites = 1.0;

template <int D>
class Mesher {
 public:
  Mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho, const MesherOptions& o,
         const Start<D>* start, const MeshProgressCallback& progress)
      : domain_(domain), f_(f), rho_(rho), o_(o.resolved(D)), threads_(o.threads), random_(o.seed),
        start_(clock::now()), given_(start), progress_(progress), caller_(std::this_thread::get_id()),
        last_poll_(start_) {}

  MeshResult<D> run() {
    MeshResult<D> out;
    out.from_start = given_ != nullptr;
    try {
      if (given_) {
        stage("start", [&] { start_from_given(); }, out);
      } else {
        stage("init", [&] { initialize(out.init_used); }, out);
      }
      stage("positions", [&] { monte_carlo(false, *o_.mcm.position_iterations, out.stages.back()); }, out);
      stage("positions+weights", [&] { monte_carlo(true, *o_.mcm.weight_iterations, out.stages.back()); }, out);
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
      analyze(s, threads_);
      for (int round = 0; round < 3 && s.energy.n_empty > 0 && !out.cancelled; ++round)
        revive_empty(s, true, threads_);
      out.energy = s.energy.energy;
      out.n_empty = s.energy.n_empty;
    }
    out.sites = WeightedSites<D>(s.sites, s.weights);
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
    if (!progress_) return;
    MeshProgress p{current_stage_, iteration, energy_value_, elapsed(), int(state_.sites.cols())};
    last_poll_ = clock::now();
    last_iteration_ = iteration;
    if (!progress_(p)) {
      cancel_.store(true);
      throw Cancelled();
    }
  }

  // Inside a local search, before each evaluation (any thread): false once
  // the run is cancelled. On the calling thread, at most every kPollSeconds,
  // it asks the progress callback (the last report's stage and iteration), so
  // a cancel takes effect within one energy evaluation, not one search.
  static constexpr double kPollSeconds = 0.05;
  bool keep_going() const {
    if (cancel_.load(std::memory_order_relaxed)) return false;
    if (!progress_ || std::this_thread::get_id() != caller_) return true;
    const clock::time_point now = clock::now();
    if (std::chrono::duration<double>(now - last_poll_).count() < kPollSeconds) return true;
    last_poll_ = now;
    MeshProgress p{current_stage_, last_iteration_, energy_value_, elapsed(), int(state_.sites.cols())};
    if (progress_(p)) return true;
    cancel_.store(true);
    return false;
  }

  // Diagram, per-cell errors and shapes of the state's sites and weights.
  void analyze(State<D>& s, int threads) const {
    s.diagram.compute(s.sites, s.weights, domain_, DiagramOptions{threads});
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
    f_.hessians(point_batch<D>(x.data(), y.data(), z.data(), n), h.data());
    for (int i = 0; i < n; ++i)
      if (!s.diagram.cell(i).empty) s.shapes[i].metric_axis = metric_long_axis<D>(s.shapes[i], hessian_matrix<D>(&h[6 * i]));
  }

  // Renumbers the state's sites along a space-filling curve (spatial_order.h),
  // so that the per-site arrays of its diagrams and energies are read in runs
  // instead of at random (measurements: docs/optimizer.md "Site numbering").
  // Between searches only: the diagram, energy and shapes are stale after it
  // (a cancel before the next analyze is fine: run() analyzes at the end).
  // Returns the new order (order[k]: the old index of site k).
  static std::vector<int> renumber(State<D>& s) {
    std::vector<int> order = spatial_order<D>(s.sites);
    permute_columns(s.sites, order);
    permute(s.weights, order);
    return order;
  }
  // The same for an analyzed state, its energy and shapes renumbered with it
  // (not recomputed: the objective stays what it was to the bit) and its
  // diagram recomputed (the new numbering's).
  void renumber_analyzed(State<D>& s, int threads) const {
    const std::vector<int> order = renumber(s);
    permute(s.energy.cell_energy, order);
    permute(s.energy.fit, order);
    permute(s.shapes, order);
    s.diagram.compute(s.sites, s.weights, domain_, DiagramOptions{threads});
    ++s.evaluations;
  }
  // v[k] = old v[order[k]].
  template <class Vector>
  static void permute(Vector& v, const std::vector<int>& order) {
    if (std::size_t(v.size()) != order.size()) return;  // not computed (empty)
    Vector out = v;
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    std::swap(v, out);
  }
  static void permute_columns(Points<D>& p, const std::vector<int>& order) {
    Points<D> out(D, p.cols());
    for (std::size_t k = 0; k < order.size(); ++k) out.col(k) = p.col(order[k]);
    p.swap(out);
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
    local.proceed = [this, inner = std::move(local.proceed)](int k, double best) {
      return keep_going() && (!inner || inner(k, best));
    };
    const LocalSearchResult r = local_search<D>(s.sites, s.weights, domain_, f_, rho_, local);
    s.evaluations += r.evaluations;
    // The search stopped at its best point so far: a valid state to return.
    if (cancel_.load()) throw Cancelled();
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
          s.diagram.compute(s.sites, s.weights, domain_, DiagramOptions{threads});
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
    const int threads = threads_;
    s.sites = given_->sites;
    s.weights = given_->weights;
    analyze(s, threads);
    revive_empty(s, true, threads);
    energy_value_ = s.energy.energy;
    report(0);
  }

  void initialize(Init& used) {
    State<D>& s = state_;
    const int threads = threads_;
    used = o_.init;
    if (used == Init::metric) metric_initialization();
    if (used == Init::random) {
      s.sites.resize(D, o_.n_sites);
      for (int i = 0; i < o_.n_sites; ++i) s.sites.col(i) = random_point<D>(domain_, random_);
      s.weights = Eigen::VectorXd::Zero(o_.n_sites);
      renumber(s);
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
    s.diagram.compute(x, Eigen::VectorXd(), domain_, DiagramOptions{threads_});
    ++s.evaluations;
    LloydOptions lloyd;
    lloyd.iterations = o_.lloyd_iterations;
    lloyd.threads = threads_;
    lloyd.proceed = [this] { return keep_going(); };  // a cancel stops between iterations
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
    // Cancelled during the iterations: their last diagram is the result.
    if (cancel_.load()) throw Cancelled();
    renumber(s);
    energy_value_ = search(s, true, threads_).energy;
    report(0);
  }

  void paper_initialization() {
    State<D>& s = state_;
    const int threads = threads_;
    const int n = o_.n_sites;
    const int batch = (n + o_.batches - 1) / o_.batches;
    s.sites.resize(D, batch);
    for (int i = 0; i < batch; ++i) s.sites.col(i) = random_point<D>(domain_, random_);
    s.weights = Eigen::VectorXd::Zero(batch);
    renumber(s);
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
      renumber(s);  // the new sites were appended
      if (s.sites.cols() < n) {
        energy_value_ = search(s, false, threads, o_.batch_lbfgs_iterations).energy;
      } else if (o_.polish || *o_.mcm.position_iterations > 0 || *o_.mcm.weight_iterations > 0) {
        // The last batch, with a Monte-Carlo stage (which perturbs every site)
        // or the polish still to come: searched by the MCM trials' rules.
        const LocalSearchOptions trial = trial_options();
        energy_value_ = search(s, false, threads, o_.mcm.lbfgs_iterations, &trial).energy;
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
    const int threads = threads_;
    State<D>& s = state_;
    const Points<D> sites = s.sites;
    const Eigen::VectorXd weights = s.weights;
    renumber(s);  // the Monte-Carlo moves placed some sites out of order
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
    if (o_.mcm.relative_decrease > 0) local.relative_decrease = o_.mcm.relative_decrease;
    local.remaining_fraction = *o_.mcm.remaining_fraction;
    if (o_.mcm.relative_decrease > 0 || *o_.mcm.remaining_fraction > 0) local.decrease_window = o_.mcm.decrease_window;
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
    return search(trial, with_weights, threads, o_.mcm.lbfgs_iterations, &local);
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
    revive_empty(trial, with_weights, threads, &local, o_.mcm.lbfgs_iterations);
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
    const int count = o_.mcm.trials;
    const int total = total_threads(requested);
    const int concurrent = std::min(count, total);
    const int threads = std::max(1, total / concurrent);  // each trial's
    const bool cut = o_.mcm.cut_losers && count > 1;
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
    const int requested = threads_;
    // The state was analyzed by the stage before (initialize, or settle of an
    // accepted trial); analyzing it again could move its energy by rounding.
    energy_value_ = state_.energy.energy;
    if (cap > 0) renumber_analyzed(state_, requested);  // the previous stage's moves placed sites out of order
    trials_.resize(o_.mcm.trials);
    int rejections = 0;
    double scale = 1;
    const int count = o_.mcm.trials;
    for (int iteration = 1; iteration <= cap && rejections < o_.mcm.max_rejections; ++iteration) {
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
        scale *= o_.mcm.rejection_shrink;
        ++stage.rejected;
      }
      report(iteration);
    }
  }

  const Domain<D>& domain_;
  const ScalarField& f_;
  const ScalarField* rho_;
  const MesherOptions o_;  // resolved for D
  const int threads_;      // o_.threads: every diagram, evaluation and search of the run
  Random random_;
  clock::time_point start_;
  std::string current_stage_;
  const Start<D>* given_;          // null: initialize
  const MeshProgressCallback& progress_;
  State<D> state_;                 // the current point
  std::vector<State<D>> trials_;   // MCM trials of one round
  long trial_evaluations_ = 0;
  double energy_value_ = 0;
  // Cancellation (keep_going): set once the callback said no, read by every thread.
  std::thread::id caller_;
  mutable std::atomic<bool> cancel_{false};
  mutable clock::time_point last_poll_;  // touched on the calling thread only
  int last_iteration_ = 0;
};


}  // namespace

template <int D>
MeshResult<D> run_driver(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                         const MesherOptions& options, const Start<D>* start, const MeshProgressCallback& progress) {
  return Mesher<D>(domain, f, rho, options, start, progress).run();
}

template MeshResult<2> run_driver<2>(const Domain<2>&, const ScalarField&, const ScalarField*, const MesherOptions&,
                                     const Start<2>*, const MeshProgressCallback&);
template MeshResult<3> run_driver<3>(const Domain<3>&, const ScalarField&, const ScalarField*, const MesherOptions&,
                                     const Start<3>*, const MeshProgressCallback&);

}  // namespace opd
