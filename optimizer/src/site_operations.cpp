#include "opd/site_operations.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "opd/symmetric_eigen.h"

namespace opd {

namespace {

// splitmix64's output function: a bijection that scatters nearby inputs.
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

Random::Random(std::uint64_t seed) : state_(mix(seed + 0x632BE59BD9B4E019ull)) {}

std::uint64_t Random::next() { return mix(state_ += 0x9E3779B97F4A7C15ull); }

template <int D>
Vec<D> Random::in_unit_ball() {
  while (true) {
    Vec<D> v;
    for (int a = 0; a < D; ++a) v[a] = 2 * uniform() - 1;
    if (v.squaredNorm() <= 1) return v;
  }
}

template <int D>
CellShape<D> cell_shape(const CellView<D>& cell) {
  CellShape<D> shape;
  if (cell.empty || !(cell.measure > 0)) return shape;
  shape.centroid = cell.centroid;
  // Integral of u u^T over a simplex with vertices p_k (relative to the
  // centroid): measure / ((d+1)(d+2)) * (sum p_k p_k^T + s s^T), s = sum p_k.
  Eigen::Matrix<double, D, D> second = Eigen::Matrix<double, D, D>::Zero();
  auto simplex = [&](const Vec<D>* p, double measure) {
    Vec<D> s = Vec<D>::Zero();
    Eigen::Matrix<double, D, D> m = Eigen::Matrix<double, D, D>::Zero();
    for (int k = 0; k <= D; ++k) {
      s += p[k];
      m += p[k] * p[k].transpose();
    }
    second += measure / ((D + 1) * (D + 2)) * (m + s * s.transpose());
  };
  const Vec<D>& c = cell.centroid;
  for (int part = 0; part < cell.part_count; ++part) {  // a restricted cell: every convex part
    const CellView<D> convex = cell.part(part);
    if constexpr (D == 2) {
      for (int k = 1; k + 1 < convex.vertex_count; ++k) {
        const Vec2 p[3] = {convex.vertex[0] - c, convex.vertex[k] - c, convex.vertex[k + 1] - c};
        const Vec2 e1 = p[1] - p[0], e2 = p[2] - p[0];
        simplex(p, 0.5 * (e1.x() * e2.y() - e1.y() * e2.x()));
      }
    } else {
      // Signed tetrahedra from the centroid to every facet triangle: exact for
      // any apex over a closed surface, even one outside the part.
      for (int f = 0; f < convex.facet_count; ++f) {
        const Facet& facet = convex.facet[f];
        const int* loop = convex.loop + facet.first;
        for (int k = 1; k + 1 < facet.size; ++k) {
          const Vec3 p[4] = {Vec3::Zero(), convex.vertex[loop[0]] - c, convex.vertex[loop[k]] - c,
                             convex.vertex[loop[k + 1]] - c};
          simplex(p, p[1].dot(p[2].cross(p[3])) / 6);
        }
      }
    }
  }
  shape.covariance = second / cell.measure;
  const SymmetricEigen<D> eigen = symmetric_eigen<D>(shape.covariance);
  shape.short_axis = eigen.vectors.col(0);
  shape.short_length = std::sqrt(12 * std::max(eigen.values[0], 0.0));
  shape.long_axis = eigen.vectors.col(D - 1);
  shape.long_length = std::sqrt(12 * std::max(eigen.values[D - 1], 0.0));
  return shape;
}

template <int D>
Vec<D> metric_long_axis(const CellShape<D>& shape, const Eigen::Matrix<double, D, D>& hessian) {
  using Matrix = Eigen::Matrix<double, D, D>;
  if (!hessian.allFinite()) return shape.long_axis;
  const SymmetricEigen<D> h = symmetric_eigen<D>(hessian);
  Vec<D> scale = h.values.cwiseAbs();
  const double top = scale.maxCoeff();
  if (!(top > 0)) return shape.long_axis;
  scale = (scale.array() + 0.01 * top).sqrt();
  const Matrix& V = h.vectors;
  const Matrix S = V * scale.asDiagonal() * V.transpose();
  const SymmetricEigen<D> stretched = symmetric_eigen<D>(S * shape.covariance * S);
  const Vec<D> axis = V * scale.cwiseInverse().asDiagonal() * V.transpose() * stretched.vectors.col(D - 1);
  const double length = axis.norm();
  return length > 0 && std::isfinite(length) ? Vec<D>(axis / length) : shape.long_axis;
}

template <int D>
void split_cell(const CellShape<D>& shape, SplitAxis axis, Vec<D>& site, Vec<D>& new_site) {
  const bool metric_set = shape.metric_axis.squaredNorm() > 0;
  const Vec<D>& direction = axis == SplitAxis::short_axis                 ? shape.short_axis
                            : axis == SplitAxis::metric_axis && metric_set ? shape.metric_axis
                                                                           : shape.long_axis;
  // A quarter of the short side either way: the new site starts next to the old one.
  const Vec<D> offset = 0.25 * shape.short_length * direction;
  site = shape.centroid - offset;
  new_site = shape.centroid + offset;
}

template <int D>
void split_weighted(const PowerDiagram<D>& diagram, const Points<D>& sites, const Eigen::VectorXd& weights, int host,
                    SplitAxis axis, Vec<D>& new_site, double& new_weight) {
  const CellView<D> cell = diagram.cell(host);
  const CellShape<D> shape = cell_shape<D>(cell);
  const Vec<D> x = sites.col(host);
  // The gauge's scale: site distances over centroid distances to the host's
  // neighbours (1 for sites at their centroids; s in a gauge squashed by s).
  double site_distance = 0, centroid_distance = 0, nearest = INFINITY;
  for (int f = 0; f < cell.facet_count; ++f) {
    const int j = cell.facet[f].neighbor;
    if (j < 0 || diagram.cell(j).empty) continue;
    site_distance += (sites.col(j) - x).norm();
    centroid_distance += (diagram.cell(j).centroid - cell.centroid).norm();
  }
  for (int j = 0; j < int(sites.cols()); ++j)
    if (j != host && !diagram.cell(j).empty) nearest = std::min(nearest, (sites.col(j) - x).norm());
  const double scale = site_distance > 0 && centroid_distance > 0 ? site_distance / centroid_distance : 1.0;
  Vec<D> a, b;
  split_cell<D>(shape, axis, a, b);
  // The step: half of split_cell's, in the gauge's scale, but at most a tenth
  // of the distance to the nearest other site. The new cell also takes a band
  // of every cell j beyond the host's, of depth up to |d| / |x_j - x_h| times
  // the distance from the centroid (there its power distance drops below
  // j's): where sites are packed tighter than the gauge's scale says, the
  // full step took whole neighbourhoods (bench_soak seed 925: 10 revivals
  // emptied 136 cells). Not below 1e-3 of the full step either: a host split
  // again and again would otherwise shrink it geometrically, until cells
  // exist by power differences of 1e-14 that the frame's back-mapping erases.
  const double full = 0.5 * scale * (b - a).norm();
  const double step = std::isfinite(nearest) ? std::min(full, std::max(0.1 * nearest, 1e-3 * full)) : full;
  const Vec<D> axis_direction = (b - a).norm() > 0 ? Vec<D>((b - a).normalized()) : Vec<D>(Vec<D>::Unit(0));
  const Vec<D> d = step * axis_direction;
  new_site = x + d;
  // Bisector of (x, w) and (x + d, w'): 2 d.y = d.(2x + d) + w - w'; through the
  // centroid c iff w' = w + d.(2 (x - c) + d), written with differences so that
  // large coordinates do not cancel.
  const double w = weights.size() ? weights[host] : 0.0;
  new_weight = w + d.dot(2 * (x - shape.centroid) + d);
}

template <int D>
void perturb_positions(Points<D>& sites, const std::vector<CellShape<D>>& shapes, double lambda,
                       const Box<D>& box, Random& random) {
  for (int i = 0; i < sites.cols(); ++i) {
    const Vec<D> moved = sites.col(i) + lambda * shapes[i].short_length * random.in_unit_ball<D>();
    sites.col(i) = moved.cwiseMax(box.lo).cwiseMin(box.hi);
  }
}

template <int D>
Vec<D> random_point(const Domain<D>& domain, Random& random) {
  const Box<D>& box = domain.bounding_box();
  for (int attempt = 0; attempt < 1000000; ++attempt) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = box.lo[a] + (box.hi[a] - box.lo[a]) * random.uniform();
    if (domain.contains(x)) return x;
  }
  throw std::invalid_argument("random_point: the domain fills almost none of its bounding box");
}

template Vec2 Random::in_unit_ball<2>();
template Vec3 Random::in_unit_ball<3>();
template CellShape<2> cell_shape<2>(const CellView<2>&);
template CellShape<3> cell_shape<3>(const CellView<3>&);
template Vec2 metric_long_axis<2>(const CellShape<2>&, const Eigen::Matrix2d&);
template Vec3 metric_long_axis<3>(const CellShape<3>&, const Eigen::Matrix3d&);
template void split_cell<2>(const CellShape<2>&, SplitAxis, Vec2&, Vec2&);
template void split_cell<3>(const CellShape<3>&, SplitAxis, Vec3&, Vec3&);
template void split_weighted<2>(const PowerDiagram<2>&, const Points<2>&, const Eigen::VectorXd&, int, SplitAxis, Vec2&,
                                double&);
template void split_weighted<3>(const PowerDiagram<3>&, const Points<3>&, const Eigen::VectorXd&, int, SplitAxis, Vec3&,
                                double&);
template void perturb_positions<2>(Points<2>&, const std::vector<CellShape<2>>&, double, const Box<2>&, Random&);
template void perturb_positions<3>(Points<3>&, const std::vector<CellShape<3>>&, double, const Box<3>&, Random&);
template Vec2 random_point<2>(const Domain<2>&, Random&);
template Vec3 random_point<3>(const Domain<3>&, Random&);

}  // namespace opd
