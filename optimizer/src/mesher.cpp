#include "opd/mesher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "opd/metric_frame.h"
#include "opd/ovt.h"
#include "opd/site_operations.h"

namespace opd {

void MesherOptions::check() const {
  if (n_sites < 1) throw std::invalid_argument("mesher: n must be >= 1, got " + std::to_string(n_sites));
  if (batches < 1) throw std::invalid_argument("mesher: batches must be >= 1");
  if (!(lambda >= 0) || !(beta >= 0)) throw std::invalid_argument("mesher: lambda and beta must be >= 0");
  if (!(global_fraction >= 0 && global_fraction < 0.5))
    throw std::invalid_argument("mesher: global_fraction must be in [0, 0.5)");
  if (!(max_frame_stretch >= 1)) throw std::invalid_argument("mesher: max_frame_stretch must be >= 1");
  if (max_rejections < 1 || position_iterations < 0 || weight_iterations < 0 || mcm_lbfgs_iterations < 0 ||
      batch_lbfgs_iterations < 0)
    throw std::invalid_argument("mesher: bad MCM limits");
  local.check();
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

template <int D>
class Mesher {
 public:
  Mesher(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho, const MesherOptions& o)
      : domain_(domain), f_(f), rho_(rho), o_(o), random_(o.seed), start_(clock::now()) {}

  MeshResult<D> run() {
    MeshResult<D> out;
    try {
      stage("init", [&] { initialize(out.init_used); }, out);
      stage("positions", [&] { monte_carlo(false, o_.position_iterations, out.stages.back()); }, out);
      stage("positions+weights", [&] { monte_carlo(true, o_.weight_iterations, out.stages.back()); }, out);
    } catch (const Cancelled&) {
      out.cancelled = true;
    }
    if (sites_.cols() == 0) {  // cancelled before the first batch existed
      sites_ = Points<D>(D, 0);
      weights_.resize(0);
    }
    if (sites_.cols() > 0) {
      // The user asked for n cells: a last local search may have hidden some
      // again, so revive them (a few rounds at most) before returning.
      analyze(sites_, weights_);
      for (int round = 0; round < 3 && energy_.n_empty > 0 && !out.cancelled; ++round)
        revive_empty(sites_, weights_, true);
      out.energy = energy_.energy;
      out.n_empty = energy_.n_empty;
    }
    out.sites = sites_;
    out.weights = weights_;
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
    const long evaluations_before = evaluations_;
    try {
      body();
    } catch (const Cancelled&) {
      out.stages.back().seconds = elapsed() - t0;
      out.stages.back().energy = energy_value_;
      out.stages.back().evaluations = int(evaluations_ - evaluations_before);
      throw;
    }
    out.stages.back().seconds = elapsed() - t0;
    out.stages.back().energy = energy_value_;
    out.stages.back().evaluations = int(evaluations_ - evaluations_before);
  }

  void report(int iteration) {
    if (!o_.progress) return;
    MeshProgress p{current_stage_, iteration, energy_value_, elapsed(), int(sites_.cols())};
    if (!o_.progress(p)) throw Cancelled();
  }

  // Diagram, per-cell errors and shapes of (sites, weights).
  void analyze(const Points<D>& sites, const Eigen::VectorXd& weights) {
    diagram_.compute(sites, weights, domain_, DiagramOptions{o_.local.energy.threads, 2.0});
    ++evaluations_;
    EnergyOptions e = o_.local.energy;
    e.gradient = false;
    evaluator_.evaluate(diagram_, sites, f_, rho_, e, energy_);
    shapes_.resize(sites.cols());
    for (int i = 0; i < sites.cols(); ++i) shapes_[i] = cell_shape<D>(diagram_.cell(i));
  }

  void split(int host, Vec<D>& a, Vec<D>& b) const { split_cell<D>(shapes_[host], o_.split_axis, a, b); }

  // Indices sorted by cell error, largest first (ties by index: deterministic).
  std::vector<int> by_error_descending() const {
    std::vector<int> order(energy_.cell_energy.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return energy_.cell_energy[a] > energy_.cell_energy[b]; });
    return order;
  }

  LocalSearchResult search(Points<D>& sites, Eigen::VectorXd& weights, bool with_weights, int iterations = 0) {
    LocalSearchOptions local = o_.local;
    local.optimize_weights = with_weights;
    if (iterations > 0) local.max_iterations = iterations;
    const LocalSearchResult r = local_search<D>(sites, weights, domain_, f_, rho_, local);
    evaluations_ += r.evaluations;
    return r;
  }

  // Sites whose cells are empty are dead weight the user paid for: give each
  // a part of the cell of largest error (split along its short axis), then
  // re-run the local search once. Requires analyze() of (sites, weights).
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
  void revive_empty(Points<D>& sites, Eigen::VectorXd& weights, bool with_weights) {
    if (energy_.n_empty == 0) return;
    for (int round = 0; round < 3 && energy_.n_empty > 0; ++round) {
      const bool weighted = with_weights || round > 0;
      const std::vector<int> order = by_error_descending();
      int next = 0;
      for (int i = 0; i < sites.cols(); ++i) {
        if (!diagram_.cell(i).empty) continue;
        while (next < int(order.size()) && diagram_.cell(order[next]).empty) ++next;
        if (next == int(order.size())) break;
        const int host = order[next++];
        if (weighted) {
          Vec<D> site;
          split_weighted<D>(diagram_, sites, weights, host, o_.split_axis, site, weights[i]);
          sites.col(i) = site;
          diagram_.compute(sites, weights, domain_, DiagramOptions{o_.local.energy.threads, 2.0});
          ++evaluations_;
        } else {
          Vec<D> a, b;
          split(host, a, b);
          sites.col(host) = a;
          sites.col(i) = b;
          weights[i] = weights[host];
        }
      }
      analyze(sites, weights);
    }
    const Points<D> revived = sites;
    const Eigen::VectorXd revived_weights = weights;
    const int revived_empty = energy_.n_empty;
    search(sites, weights, with_weights);
    analyze(sites, weights);
    if (energy_.n_empty > revived_empty) {
      sites = revived;
      weights = revived_weights;
      analyze(sites, weights);
    }
  }

  void initialize(Init& used) {
    used = o_.init;
    if (used == Init::metric && !metric_initialization()) used = Init::paper;
    if (used == Init::random) {
      sites_.resize(D, o_.n_sites);
      for (int i = 0; i < o_.n_sites; ++i) sites_.col(i) = random_point<D>(domain_, random_);
      weights_ = Eigen::VectorXd::Zero(o_.n_sites);
      energy_value_ = search(sites_, weights_, false).energy;
      report(0);
    }
    if (used == Init::paper) paper_initialization();
    analyze(sites_, weights_);
    revive_empty(sites_, weights_, used == Init::metric);
    energy_value_ = energy_.energy;
  }

  // OVT Lloyd from random sites; false (and nothing changed) if f is not convex.
  bool metric_initialization() {
    const int n = o_.n_sites;
    Points<D> x(D, n);
    for (int i = 0; i < n; ++i) x.col(i) = random_point<D>(domain_, random_);
    diagram_.compute(x, Eigen::VectorXd(), domain_, DiagramOptions{o_.local.energy.threads, 2.0});
    ++evaluations_;
    if (!is_convex_on<D>(diagram_, f_)) return false;
    LloydOptions lloyd;
    lloyd.iterations = o_.lloyd_iterations;
    lloyd.threads = o_.local.energy.threads;
    ovt_lloyd<D>(x, domain_, f_, lloyd);
    ovt_power_diagram<D>(x, f_, sites_, weights_);
    fit_power_diagram_in_box<D>(sites_, weights_, domain_.bounding_box());
    energy_value_ = search(sites_, weights_, true).energy;
    report(0);
    return true;
  }

  void paper_initialization() {
    const int n = o_.n_sites;
    const int batch = (n + o_.batches - 1) / o_.batches;
    sites_.resize(D, batch);
    for (int i = 0; i < batch; ++i) sites_.col(i) = random_point<D>(domain_, random_);
    weights_ = Eigen::VectorXd::Zero(batch);
    energy_value_ = search(sites_, weights_, false).energy;
    report(0);
    for (int round = 1; sites_.cols() < n; ++round) {
      analyze(sites_, weights_);
      revive_empty(sites_, weights_, false);
      const int old = int(sites_.cols()), add = std::min(batch, n - old);
      const std::vector<int> order = by_error_descending();
      sites_.conservativeResize(D, old + add);
      weights_.conservativeResize(old + add);
      shapes_.resize(old + add);
      for (int k = 0; k < add; ++k) {
        const int host = order[k % old];
        Vec<D> a, b;
        split(host, a, b);
        sites_.col(host) = a;
        sites_.col(old + k) = b;
        weights_[old + k] = 0;
        shapes_[old + k] = shapes_[host];
      }
      perturb_positions<D>(sites_, shapes_, o_.lambda, domain_.bounding_box(), random_);
      const bool last = sites_.cols() == n;
      energy_value_ = search(sites_, weights_, false, last ? 0 : o_.batch_lbfgs_iterations).energy;
      report(round);
    }
  }

  // Modified MCM: perturb globally (remove the lowest-error sites, split the
  // highest-error cells) and locally, search, keep the result only if lower.
  void monte_carlo(bool with_weights, int cap, MeshStage& stage) {
    analyze(sites_, weights_);
    energy_value_ = energy_.energy;
    int rejections = 0;
    for (int iteration = 1; iteration <= cap && rejections < o_.max_rejections; ++iteration) {
      Points<D> sites = sites_;
      Eigen::VectorXd weights = weights_;
      const int n = int(sites.cols());
      const std::vector<int> order = by_error_descending();
      const int moves = n >= 4 ? std::max(1, int(std::lround(o_.global_fraction * n))) : 0;
      for (int k = 0; k < moves; ++k) {
        const int host = order[k], removed = order[n - 1 - k];
        Vec<D> a, b;
        split(host, a, b);
        sites.col(host) = a;
        sites.col(removed) = b;
        weights[removed] = weights[host];
      }
      perturb_positions<D>(sites, shapes_, o_.lambda, domain_.bounding_box(), random_);
      if (with_weights)
        for (int i = 0; i < n; ++i)
          weights[i] += o_.beta * shapes_[i].short_length * shapes_[i].short_length * (2 * random_.uniform() - 1);
      search(sites, weights, with_weights, o_.mcm_lbfgs_iterations);
      analyze(sites, weights);
      revive_empty(sites, weights, with_weights);
      if (energy_.energy < energy_value_) {
        sites_ = sites;
        weights_ = weights;
        energy_value_ = energy_.energy;
        rejections = 0;
        ++stage.accepted;
      } else {
        ++rejections;
        ++stage.rejected;
      }
      report(iteration);
      if (rejections > 0) analyze(sites_, weights_);  // errors and shapes of the kept state
    }
  }

  const Domain<D>& domain_;
  const ScalarField& f_;
  const ScalarField* rho_;
  const MesherOptions& o_;
  Random random_;
  clock::time_point start_;
  std::string current_stage_;
  Points<D> sites_;
  Eigen::VectorXd weights_;
  double energy_value_ = 0;
  long evaluations_ = 0;  // diagrams computed (Lloyd steps of the metric initialization not counted)
  PowerDiagram<D> diagram_;
  EnergyEvaluator<D> evaluator_;
  EnergyResult<D> energy_;
  std::vector<CellShape<D>> shapes_;
};

}  // namespace

// Below this aspect ratio the mean optimal cell counts as round: the frame
// would only add rounding.
constexpr double kRoundEnough = 1.05;

template <int D>
MeshResult<D> optimal_power_diagram(const Domain<D>& domain, const ScalarField& f, const ScalarField* rho,
                                    const MesherOptions& options) {
  options.check();
  if (!options.metric_frame) return Mesher<D>(domain, f, rho, options).run();
  const auto start = std::chrono::steady_clock::now();
  const MetricFrame<D> frame = mean_metric_frame<D>(domain, f, rho, options.max_frame_stretch);
  if (!(frame.stretch > kRoundEnough)) return Mesher<D>(domain, f, rho, options).run();
  const Domain<D> framed = domain_in_frame<D>(domain, frame);
  const FieldInFrame<D> f_framed(f, frame);
  const std::optional<FieldInFrame<D>> rho_framed = rho ? std::optional<FieldInFrame<D>>(std::in_place, *rho, frame) : std::nullopt;
  MeshResult<D> result = Mesher<D>(framed, f_framed, rho ? &*rho_framed : nullptr, options).run();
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

template MeshResult<2> optimal_power_diagram<2>(const Domain<2>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&);
template MeshResult<3> optimal_power_diagram<3>(const Domain<3>&, const ScalarField&, const ScalarField*,
                                                const MesherOptions&);

}  // namespace opd
