#include "opd/fit_sampling.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "opd/box_index.h"

namespace opd {

template <int D>
std::vector<int> containing_cells(const PowerDiagram<D>& diagram, const Points<D>& sites,
                                  const Eigen::VectorXd& weights, const Points<D>& points) {
  std::vector<Box<D>> boxes;
  std::vector<int> cell_of_box;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    Box<D> b{c.vertex[0], c.vertex[0]};
    for (int k = 1; k < c.vertex_count; ++k) {
      b.lo = b.lo.cwiseMin(c.vertex[k]);
      b.hi = b.hi.cwiseMax(c.vertex[k]);
    }
    // A hair wider, so a point on a cell's side is inside its box.
    const Vec<D> pad = (b.hi - b.lo).cwiseAbs() * 1e-9 + Vec<D>::Constant(1e-300);
    boxes.push_back({b.lo - pad, b.hi + pad});
    cell_of_box.push_back(i);
  }
  const BoxIndex<D> index(boxes);
  std::vector<int> out(points.cols(), -1);
  for (int k = 0; k < int(points.cols()); ++k) {
    const Vec<D> x = points.col(k);
    double best = std::numeric_limits<double>::infinity();
    int best_cell = -1;
    index.any_at(x, [&](int b) {
      const int i = cell_of_box[b];
      const double power = (x - sites.col(i)).squaredNorm() - (weights.size() ? weights[i] : 0.0);
      if (power < best || (power == best && i < best_cell)) {
        best = power;
        best_cell = i;
      }
      return false;
    });
    out[k] = best_cell;
  }
  return out;
}

template <int D>
std::vector<double> sample_fits(const PowerDiagram<D>& diagram, const Points<D>& sites, const Eigen::VectorXd& weights,
                                const std::vector<LinearFit<D>>& fits, const Points<D>& points) {
  const std::vector<int> cell = containing_cells<D>(diagram, sites, weights, points);
  std::vector<double> out(points.cols());
  for (int k = 0; k < int(points.cols()); ++k)
    out[k] = cell[k] < 0 ? std::nan("") : fits[cell[k]](points.col(k));
  return out;
}

Points<2> pixel_centres(const Box<2>& box, int width, int height) {
  Points<2> p(2, std::size_t(width) * height);
  const double dx = (box.hi[0] - box.lo[0]) / width, dy = (box.hi[1] - box.lo[1]) / height;
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i)
      p.col(std::size_t(j) * width + i) = Vec2(box.lo[0] + (i + 0.5) * dx, box.hi[1] - (j + 0.5) * dy);
  return p;
}

ImageDifference image_difference(const std::vector<double>& a, const std::vector<double>& b, double peak) {
  if (a.size() != b.size() || a.empty())
    throw std::invalid_argument("image_difference: " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                                " values");
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  const double mse = sum / double(a.size());
  ImageDifference d;
  d.rmse = std::sqrt(mse);
  d.psnr = mse > 0 ? 10 * std::log10(peak * peak / mse) : std::numeric_limits<double>::infinity();
  return d;
}

template std::vector<int> containing_cells<2>(const PowerDiagram<2>&, const Points<2>&, const Eigen::VectorXd&,
                                              const Points<2>&);
template std::vector<int> containing_cells<3>(const PowerDiagram<3>&, const Points<3>&, const Eigen::VectorXd&,
                                              const Points<3>&);
template std::vector<double> sample_fits<2>(const PowerDiagram<2>&, const Points<2>&, const Eigen::VectorXd&,
                                            const std::vector<LinearFit<2>>&, const Points<2>&);
template std::vector<double> sample_fits<3>(const PowerDiagram<3>&, const Points<3>&, const Eigen::VectorXd&,
                                            const std::vector<LinearFit<3>>&, const Points<3>&);

}  // namespace opd
