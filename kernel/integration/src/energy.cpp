#include "opd/energy.h"
#include "opd/best_fit.h"
#include "opd/thread_count.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "opd/cell_quadrature.h"
#include "opd/quadrature.h"

namespace opd {

void EnergyOptions::check() const {
  if (quadrature_degree < 1 || quadrature_degree + 1 > std::min(max_triangle_degree(), max_tetrahedron_degree()))
    throw std::invalid_argument("energy option quadrature_degree must be in [1, " +
                                std::to_string(std::min(max_triangle_degree(), max_tetrahedron_degree()) - 1) +
                                "], got " + std::to_string(quadrature_degree));
  if (subdivision < 0 || subdivision > kMaxSubdivision)
    throw std::invalid_argument("energy option subdivision must be in [0, " + std::to_string(kMaxSubdivision) +
                                "], got " + std::to_string(subdivision));
  if (threads < 0) throw std::invalid_argument("energy option threads must be >= 0, got " + std::to_string(threads));
}

template <int D>
double EnergyResult<D>::gradient_norm() const {
  return std::sqrt(position_gradient.squaredNorm() + weight_gradient.squaredNorm());
}

// On cache lines of its own: a thread writes its scratch's counters for every
// cell, so no two threads' scratches share a line.
template <int D>
struct alignas(64) EnergyEvaluator<D>::Scratch {
  QuadraturePoints points;
  SampleBuffer f, rho;
  std::vector<int> facet_end;  // end of each facet's points in `points`
  std::vector<int> partner;    // per facet of the cell (see evaluate, pass 2)
  // First bad sample seen by this thread (lowest cell index wins at the end).
  int bad_cell = std::numeric_limits<int>::max();
  std::string bad_what;
  Vec3 bad_point = Vec3::Zero();
};

// Every cell's points of one pass, one after the other (cell i's are
// [start[i], start[i + 1])), and f and rho at all of them.
template <int D>
struct EnergyEvaluator<D>::WholePass {
  std::vector<long> start;
  SampleBuffer x, y, z, f, rho;
};

template <int D>
EnergyEvaluator<D>::EnergyEvaluator() = default;
template <int D>
EnergyEvaluator<D>::~EnergyEvaluator() = default;
template <int D>
EnergyEvaluator<D>::EnergyEvaluator(EnergyEvaluator&&) noexcept = default;
template <int D>
EnergyEvaluator<D>& EnergyEvaluator<D>::operator=(EnergyEvaluator&&) noexcept = default;

namespace {

std::string field_error_message(const std::string& problem, const Vec3& point, int dimension,
                                const std::string& location) {
  std::ostringstream s;
  s.precision(17);
  s << problem << " at (" << point.x() << ", " << point.y();
  if (dimension == 3) s << ", " << point.z();
  s << ") (" << location << ")";
  return s.str();
}

}  // namespace

FieldError::FieldError(std::string problem, const Vec3& point, int dimension, std::string location)
    : std::runtime_error(field_error_message(problem, point, dimension, location)),
      problem(std::move(problem)), point(point), dimension(dimension), location(std::move(location)) {}

namespace {

// v in 3D, (v, 0) in 2D.
template <int D>
Vec3 pad3(const Vec<D>& v) {
  if constexpr (D == 2)
    return Vec3(v[0], v[1], 0);
  else
    return v;
}

// Evaluates f (and rho) at all points and multiplies the points' weights by
// rho, so the sums over samples read one weight per point (and nothing when
// there is no rho). Returns false and describes the first bad sample
// (non-finite f or rho, negative rho). Without rho the scan of f is left to
// the caller (kDeferFCheck): every sum the energy takes over the samples
// (positive weights times f, f - P, ...) is non-finite when some f is, so the
// caller runs find_bad_sample only on a cell or facet whose sums are not
// finite (a scan of every f was 2-3% of a run).
constexpr bool kDeferFCheck = true;
template <int D>
bool checked_samples(bool has_rho, QuadraturePoints& p, const SampleBuffer& fv, const SampleBuffer& rv,
                     std::string& what, Vec3& where);
template <int D>
bool find_bad_sample(bool has_rho, const QuadraturePoints& p, const SampleBuffer& fv, const SampleBuffer& rv,
                     std::string& what, Vec3& where);

template <int D>
bool sample(const ScalarField& f, const ScalarField* rho, QuadraturePoints& p, SampleBuffer& fv,
            SampleBuffer& rv, std::string& what, Vec3& where) {
  const int n = p.size();
  if (fv.size() < std::size_t(n)) fv.resize(n);  // storage: entries from n on are stale
  const PointBatch batch{p.x.data(), p.y.data(), D == 3 ? p.z.data() : nullptr, n};
  f.values(batch, fv.data());
  if (rho) {
    if (rv.size() < std::size_t(n)) rv.resize(n);
    rho->values(batch, rv.data());
  }
  return checked_samples<D>(rho != nullptr, p, fv, rv, what, where);
}

// The check and the rho weighting of sample(), on values already taken.
template <int D>
bool checked_samples(bool has_rho, QuadraturePoints& p, const SampleBuffer& fv, const SampleBuffer& rv,
                     std::string& what, Vec3& where) {
  const int n = p.size();
  const bool rho = has_rho;
  if (!rho && kDeferFCheck) return true;
  // One vectorized scan (v * 0 is NaN exactly when v is not finite); the
  // per-point search below runs only when something is wrong. (A branch per
  // point was 6% of a 3D evaluation.)
  // With rho the weighting is done in the same pass: when something is wrong
  // the weights are not used (the evaluation throws).
  const double* fp = fv.data();
  double poison = 0, lowest_rho = 0;
  if (rho) {
    double* __restrict w = p.weight.data();
    const double* __restrict rp = rv.data();
    OPD_SIMD(reduction(+ : poison) reduction(min : lowest_rho))
    for (int q = 0; q < n; ++q) {
      poison += fp[q] * 0.0 + rp[q] * 0.0;
      lowest_rho = rp[q] < lowest_rho ? rp[q] : lowest_rho;
      w[q] *= rp[q];
    }
  } else {
    OPD_SIMD(reduction(+ : poison))
    for (int q = 0; q < n; ++q) poison += fp[q] * 0.0;
  }
  if (poison == 0 && lowest_rho >= 0) return true;
  return find_bad_sample<D>(has_rho, p, fv, rv, what, where);
}

// The per-point search of checked_samples: false and the first bad sample's
// description if there is one.
template <int D>
bool find_bad_sample(bool has_rho, const QuadraturePoints& p, const SampleBuffer& fv, const SampleBuffer& rv,
                     std::string& what, Vec3& where) {
  const int n = p.size();
  const bool rho = has_rho;
  for (int q = 0; q < n; ++q) {
    const bool bad_f = !std::isfinite(fv[q]), bad_rho = rho && (!std::isfinite(rv[q]) || rv[q] < 0);
    if (!bad_f && !bad_rho) continue;
    std::ostringstream s;
    s.precision(17);
    if (bad_f)
      s << "f = " << fv[q];
    else
      s << "rho = " << rv[q] << (rv[q] < 0 ? " (negative)" : "");
    what = s.str();
    where = Vec3(p.x[q], p.y[q], D == 3 ? p.z[q] : 0.0);
    return false;
  }
  return true;
}

// Over samples q in [begin, end) of a facet between cells i and j, with
// e = (f - P)^2 and rho in the weights: jump = sum of weight (e_i - e_j),
// moment = sum of weight (e_i - e_j) (x - x_i). One vectorized pass.
template <int D>
void facet_moments(const QuadraturePoints& p, const double* f, int begin, int end,
                   const LinearFit<D>& P_i, const LinearFit<D>& P_j, const Vec<D>& x_i, double& jump,
                   Vec<D>& moment) {
  // P(x) = value + slope . (x - center), written out as LinearFit does.
  const Vec3 ci = pad3<D>(P_i.center), gi = pad3<D>(P_i.slope), cj = pad3<D>(P_j.center),
             gj = pad3<D>(P_j.slope), xi = pad3<D>(x_i);
  const double vi = P_i.value, vj = P_j.value;
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* z = p.z.data();
  const double* weight = p.weight.data();
  double sum = 0, mx = 0, my = 0, mz = 0;
  if constexpr (D == 2) {
    OPD_SIMD(reduction(+ : sum, mx, my))
    for (int q = begin; q < end; ++q) {
      const double r_i = f[q] - (vi + (gi[0] * (x[q] - ci[0]) + gi[1] * (y[q] - ci[1])));
      const double r_j = f[q] - (vj + (gj[0] * (x[q] - cj[0]) + gj[1] * (y[q] - cj[1])));
      const double w = weight[q] * ((r_i - r_j) * (r_i + r_j));  // no cancellation of f^2
      sum += w;
      mx += w * (x[q] - xi[0]);
      my += w * (y[q] - xi[1]);
    }
    moment = Vec<D>(mx, my);
  } else {
    OPD_SIMD(reduction(+ : sum, mx, my, mz))
    for (int q = begin; q < end; ++q) {
      const double r_i =
          f[q] - (vi + (gi[0] * (x[q] - ci[0]) + gi[1] * (y[q] - ci[1]) + gi[2] * (z[q] - ci[2])));
      const double r_j =
          f[q] - (vj + (gj[0] * (x[q] - cj[0]) + gj[1] * (y[q] - cj[1]) + gj[2] * (z[q] - cj[2])));
      const double w = weight[q] * ((r_i - r_j) * (r_i + r_j));  // no cancellation of f^2
      sum += w;
      mx += w * (x[q] - xi[0]);
      my += w * (y[q] - xi[1]);
      mz += w * (z[q] - xi[2]);
    }
    moment = Vec<D>(mx, my, mz);
  }
  jump = sum;
}

}  // namespace

// Runs body(scratch, i) for every cell i, in the diagram's build order, in
// parallel with one reusable scratch per thread. Statically: a thread keeps
// its range of cells in every pass, so what one pass writes for a cell (its
// fit) the next reads on the same core (chunks handed out dynamically made
// 2-thread evaluations 1.45x slower, docs/optimizer.md "Site numbering").
template <int D>
template <class Body>
void EnergyEvaluator<D>::for_each_cell(const PowerDiagram<D>& diagram, int threads, Body&& body) {
  const std::vector<int>& order = diagram.build_order();
  const int n = int(order.size());
  // The next cell's record is fetched while a cell is integrated: for sites in
  // no spatial order the records are read at random.
  const auto visit = [&](Scratch& s, int at) {
    if (at + 1 < n) diagram.prefetch(order[at + 1]);
    body(s, order[at]);
  };
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    Scratch& s = *scratch_[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (int at = 0; at < n; ++at) visit(s, at);
  }
#else
  (void)threads;
  for (int at = 0; at < n; ++at) visit(*scratch_[0], at);
#endif
}

// Gathers the points cell_points(scratch, i) puts in scratch.points for every
// cell i, then evaluates f and rho once over all of them. The points are
// placed twice (counted, then written at their cell's offset), which keeps
// only the concatenation in memory.
template <int D>
template <class CellPoints>
void EnergyEvaluator<D>::sample_whole_pass(int n, const PowerDiagram<D>& diagram, int threads,
                                           CellPoints&& cell_points, const ScalarField& f,
                                           const ScalarField* rho) {
  if (!whole_) whole_ = std::make_unique<WholePass>();
  WholePass& w = *whole_;
  w.start.assign(n + 1, 0);
  for_each_cell(diagram, threads, [&](Scratch& s, int i) {
    cell_points(s, i);
    w.start[i + 1] = s.points.size();
  });
  for (int i = 0; i < n; ++i) w.start[i + 1] += w.start[i];
  const long total = w.start[n];
  if (total > std::numeric_limits<int>::max())
    throw std::invalid_argument("energy: " + std::to_string(total) + " quadrature points in one pass, more than a batch holds");
  w.x.resize(total);
  w.y.resize(total);
  w.z.resize(total);
  for_each_cell(diagram, threads, [&](Scratch& s, int i) {
    cell_points(s, i);
    const int count = s.points.size();
    std::copy_n(s.points.x.data(), count, w.x.data() + w.start[i]);
    std::copy_n(s.points.y.data(), count, w.y.data() + w.start[i]);
    std::copy_n(s.points.z.data(), count, w.z.data() + w.start[i]);
  });
  w.f.resize(total);
  const PointBatch batch{w.x.data(), w.y.data(), D == 3 ? w.z.data() : nullptr, int(total)};
  if (total > 0) f.values(batch, w.f.data());
  if (rho) {
    w.rho.resize(total);
    if (total > 0) rho->values(batch, w.rho.data());
  }
}

// 2D: a facet is a few points, and finding the neighbour's side of it cost
// more than sampling it twice (4% slower per evaluation, 800 cells); 3D: a
// facet is ~20 points (5% faster). See pass 2.
template <int D>
constexpr bool kFacetsFromBothSides = D == 2;

template <int D>
void EnergyEvaluator<D>::evaluate(const PowerDiagram<D>& diagram, const Points<D>& sites,
                                  const ScalarField& f, const ScalarField* rho,
                                  const EnergyOptions& options, EnergyResult<D>& result) {
  options.check();
  const int n = diagram.size();
  if (sites.cols() != n)
    throw std::invalid_argument("energy: " + std::to_string(sites.cols()) + " sites for a diagram of " +
                                std::to_string(n) + " cells");
  // A field g(B y) with rho absent or of the same map: sample g and rho's g at
  // points placed by B (see the header).
  Eigen::Matrix3d map3 = Eigen::Matrix3d::Identity();
  const ScalarField* field = f.linear_preimage(map3);
  const ScalarField* density = rho;
  if (field && rho) {
    Eigen::Matrix3d rho_map = Eigen::Matrix3d::Identity();
    density = rho->linear_preimage(rho_map);
    if (!density || rho_map.topLeftCorner<D, D>() != map3.topLeftCorner<D, D>()) field = nullptr;
  }
  if (!field) {
    field = &f;
    density = rho;
  }
  const Eigen::Matrix<double, D, D> B = map3.topLeftCorner<D, D>();
  const Eigen::Matrix<double, D, D>* map = field != &f ? &B : nullptr;
  const Eigen::Matrix<double, D, D> B_inverse = map ? Eigen::Matrix<double, D, D>(B.inverse()) : B;
  // A bad sample's point in the coordinates of f (y, not B y).
  const auto unmapped = [&](Vec3& point) {
    if (map) point.template head<D>() = B_inverse * point.template head<D>();
  };
  if (map) mapped_fit_.resize(n);
  const std::vector<LinearFit<D>>& fits = map ? mapped_fit_ : result.fit;

  const SimplexRule& cell_rule = subdivided_rule(simplex_rule<D>(options.quadrature_degree), D, options.subdivision);
  const SimplexRule& facet_rule = triangle_rule(options.facet_degree());
  const SegmentRule& segment_rule = gauss_legendre((options.facet_degree() + 2) / 2);  // degree 2n - 1

  // Cells are visited in the diagram's build order (for_each_cell): neighbours are near in memory.
  result.cell_energy.resize(n);
  result.fit.resize(n);
  result.position_gradient.setZero(D, options.gradient ? n : 0);
  result.weight_gradient.setZero(options.gradient ? n : 0);

  // No more threads than chunks of 64 cells; by default few enough that each
  // has work worth waking it for. Results do not depend on the count.
  const int threads = thread_count<D>(options.threads, n, (n + 63) / 64);
  while (int(scratch_.size()) < threads) scratch_.push_back(std::make_unique<Scratch>());
  for (auto& s : scratch_) s->bad_cell = std::numeric_limits<int>::max();

  // A field that prefers whole passes (ScalarField::prefers_whole_passes) is
  // evaluated once per pass over the points of every cell, gathered by the
  // same code that places them; each cell then takes its share.
  const bool whole = field->prefers_whole_passes() || (density && density->prefers_whole_passes());
  const auto sample_cell = [&](Scratch& s, int i) {
    if (!whole) return sample<D>(*field, density, s.points, s.f, s.rho, s.bad_what, s.bad_point);
    const int count = s.points.size();  // as gathered: the same code placed them
    assert(whole_->start[i + 1] - whole_->start[i] == count);
    if (s.f.size() < std::size_t(count)) s.f.resize(count);
    std::copy_n(whole_->f.data() + whole_->start[i], count, s.f.data());
    if (density) {
      if (s.rho.size() < std::size_t(count)) s.rho.resize(count);
      std::copy_n(whole_->rho.data() + whole_->start[i], count, s.rho.data());
    }
    return checked_samples<D>(density != nullptr, s.points, s.f, s.rho, s.bad_what, s.bad_point);
  };

  // Pass 1: best fits and cell energies.
  const auto cell_points = [&](Scratch& s, int i) {
    const CellView<D> cell = diagram.cell(i);
    s.points.clear();
    if (!cell.empty) append_cell_points<D>(cell, cell_rule, s.points, map);
  };
  if (whole) sample_whole_pass(n, diagram, threads, cell_points, *field, density);
  for_each_cell(diagram, threads, [&](Scratch& s, int i) {
    const CellView<D> cell = diagram.cell(i);
    result.cell_energy[i] = 0;
    result.fit[i] = LinearFit<D>{cell.centroid, 0.0, Vec<D>::Zero()};
    if (cell.empty || i > s.bad_cell) return;
    cell_points(s, i);
    if (!sample_cell(s, i)) {
      unmapped(s.bad_point);
      s.bad_cell = std::min(s.bad_cell, i);
      return;
    }
    const Vec<D> center = map ? Vec<D>(B * cell.centroid) : cell.centroid;
    BestFitPlane<D> fit(center, D == 2 ? std::sqrt(cell.measure) : std::cbrt(cell.measure));  // pow was 1% of a 2D run
    const QuadraturePoints& p = s.points;
    const double* z = D == 3 ? p.z.data() : nullptr;
    fit.add(p.x.data(), p.y.data(), z, p.weight.data(), s.f.data(), p.size());
    const LinearFit<D> P = fit.solve();
    if (map) {
      mapped_fit_[i] = P;  // value + slope . (B y - B c) = value + (B^T slope) . (y - c)
      result.fit[i] = LinearFit<D>{cell.centroid, P.value, B.transpose() * P.slope};
    } else {
      result.fit[i] = P;
    }
    result.cell_energy[i] = squared_error<D>(P, p.x.data(), p.y.data(), z, p.weight.data(), s.f.data(), p.size());
    if (!density && !std::isfinite(result.cell_energy[i]) &&
        !find_bad_sample<D>(false, p, s.f, s.rho, s.bad_what, s.bad_point)) {
      unmapped(s.bad_point);
      s.bad_cell = std::min(s.bad_cell, i);
    }
  });
  throw_first_bad("");
  result.n_cells = n;
  result.n_empty = diagram.n_empty();
  result.energy = 0;
  for (int i = 0; i < n; ++i) result.energy += result.cell_energy[i];
  if (!options.gradient) return;

  // Pass 2: facet integrals of the jump of the local error,
  //   jump = integral of (e_i - e_j),  moment = integral of (e_i - e_j) (x - x_i),
  // on each facet V_ij. In 3D a facet is sampled once, by its lower-index
  // cell i, which also gives cell j its integrals: -jump and
  // -(moment + jump (x_i - x_j)) (sampling both sides doubled the facet
  // points, 2/5 of all points). Each facet slot (facet_start_[i] + k for facet
  // k of cell i) receives its cell's gradient terms; j's share of all of i's
  // facets on j goes to j's first facet on i, written only by i. A facet on a
  // lower-index cell that has none back (rounding, at a vanishing facet) is
  // sampled by its own side, as is every facet in 2D (kFacetsFromBothSides).
  facet_start_.resize(n + 1);
  facet_start_[0] = 0;
  for (int i = 0; i < n; ++i) facet_start_[i + 1] = facet_start_[i] + diagram.facet_count(i);
  facet_dx_.assign(facet_start_[n], Vec<D>::Zero());
  facet_dw_.assign(facet_start_[n], 0.0);
  // The facet points of cell i in s.points, with s.partner and s.facet_end.
  const auto facet_points = [&](Scratch& s, int i) {
    const CellView<D> cell = diagram.cell(i);
    s.points.clear();
    s.facet_end.clear();
    if (cell.empty) return;
    // partner[k]: the slot of j's first facet on i, -1 if j has none, -2 if
    // the facet is not sampled here (boundary, empty neighbour, or sampled by j).
    s.partner.resize(cell.facet_count);
    for (int k = 0; k < cell.facet_count; ++k) {
      const int j = cell.facet[k].neighbor;
      int partner = -2;
      if (j >= 0 && j != i && !diagram.empty(j) && !kFacetsFromBothSides<D>) {
        const CellView<D> other = diagram.cell(j);
        int back = 0;
        while (back < other.facet_count && other.facet[back].neighbor != i) ++back;
        if (back < other.facet_count)
          partner = j > i ? facet_start_[j] + back : -2;
        else
          partner = -1;
      } else if (j >= 0 && j != i && !diagram.empty(j)) {
        partner = -1;
      }
      s.partner[k] = partner;
      if (partner != -2) append_facet_points<D>(cell, k, segment_rule, facet_rule, s.points, map);
      s.facet_end.push_back(s.points.size());
    }
  };
  if (whole) sample_whole_pass(n, diagram, threads, facet_points, *field, density);
  for_each_cell(diagram, threads, [&](Scratch& s, int i) {
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty || i > s.bad_cell) return;
    facet_points(s, i);
    if (s.points.size() == 0) return;
    if (!sample_cell(s, i)) {
      unmapped(s.bad_point);
      s.bad_cell = std::min(s.bad_cell, i);
      return;
    }
    const Vec<D> x_i = sites.col(i);
    const Vec<D> sampled_x_i = map ? Vec<D>(B * x_i) : x_i;  // in the samples' coordinates
    const LinearFit<D>& P_i = fits[i];
    int q = 0;
    bool finite = true;
    for (int k = 0; k < cell.facet_count; ++k) {
      const int end = s.facet_end[k];
      if (s.partner[k] == -2) continue;
      const int j = cell.facet[k].neighbor;
      Vec<D> moment;
      double jump;
      facet_moments<D>(s.points, s.f.data(), q, end, P_i, fits[j], sampled_x_i, jump, moment);
      if (map) moment = B_inverse * moment;  // sum of weight (e_i - e_j) (y - y_i)
      finite = finite && std::isfinite(jump);
      q = end;
      const Vec<D> x_j = sites.col(j);
      const double inverse_distance = 1 / (x_j - x_i).norm();
      facet_dx_[facet_start_[i] + k] = inverse_distance * moment;
      facet_dw_[facet_start_[i] + k] = 0.5 * inverse_distance * jump;
      if (s.partner[k] >= 0) {
        facet_dx_[s.partner[k]] -= inverse_distance * (moment + jump * (x_i - x_j));
        facet_dw_[s.partner[k]] -= 0.5 * inverse_distance * jump;
      }
    }
    if (!density && !finite && !find_bad_sample<D>(false, s.points, s.f, s.rho, s.bad_what, s.bad_point)) {
      unmapped(s.bad_point);
      s.bad_cell = std::min(s.bad_cell, i);
    }
  });
  throw_first_bad("on a facet of ");
  for_each_cell(diagram, threads, [&](Scratch&, int i) {
    Vec<D> dx = Vec<D>::Zero();
    double dw = 0;
    for (int g = facet_start_[i]; g < facet_start_[i + 1]; ++g) {
      dx += facet_dx_[g];
      dw += facet_dw_[g];
    }
    result.position_gradient.col(i) = dx;
    result.weight_gradient[i] = dw;
  });
}

template <int D>
void EnergyEvaluator<D>::throw_first_bad(const char* where) const {
  // Every thread skips only cells above its own first failure, so the lowest
  // failing cell over all threads is found whatever the schedule.
  const Scratch* first = nullptr;
  for (const auto& s : scratch_)
    if (s->bad_cell != std::numeric_limits<int>::max() && (!first || s->bad_cell < first->bad_cell))
      first = s.get();
  if (first)
    throw FieldError(first->bad_what, first->bad_point, D,
                     std::string(where) + "cell " + std::to_string(first->bad_cell));
}

template <int D>
EnergyResult<D> opd_energy(const WeightedSites<D>& sites, const Domain<D>& domain, const ScalarField& f,
                           const ScalarField* rho, const EnergyOptions& options) {
  PowerDiagram<D> diagram;
  diagram.compute(sites, domain, DiagramOptions{options.threads});
  EnergyEvaluator<D> evaluator;
  EnergyResult<D> result;
  evaluator.evaluate(diagram, sites.positions, f, rho, options, result);
  return result;
}

template struct EnergyResult<2>;
template struct EnergyResult<3>;
template class EnergyEvaluator<2>;
template class EnergyEvaluator<3>;
template EnergyResult<2> opd_energy<2>(const WeightedSites<2>&, const Domain<2>&, const ScalarField&,
                                       const ScalarField*, const EnergyOptions&);
template EnergyResult<3> opd_energy<3>(const WeightedSites<3>&, const Domain<3>&, const ScalarField&,
                                       const ScalarField*, const EnergyOptions&);

}  // namespace opd
