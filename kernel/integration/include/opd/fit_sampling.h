// The piecewise-affine function of an optimal power diagram (the fit P_i* on
// each cell) sampled at given points: what `opd mesh` writes as the fitted
// picture of an image field and as the fit on a data mesh.
#pragma once

#include <vector>

#include "opd/geometry.h"
#include "opd/linear_fit.h"
#include "opd/power_diagram.h"

namespace opd {

// For each point (a column of `points`), the index of the cell of `diagram`
// (computed from `sites` and `weights`; empty weights: all 0) that contains
// it: among the non-empty cells whose bounding box contains the point, the
// one of least power distance |x - x_i|^2 - w_i (ties: the lowest index), or
// -1 if no cell's box contains it. Exact for points of the domain (a power
// cell is where its site's power distance is least); a point outside the
// domain but inside some cell's box gets that cell. O(points + cells).
template <int D>
std::vector<int> containing_cells(const PowerDiagram<D>& diagram, const Points<D>& sites,
                                  const Eigen::VectorXd& weights, const Points<D>& points);

// fits[cell](x) at each point (NaN where containing_cells gives -1).
template <int D>
std::vector<double> sample_fits(const PowerDiagram<D>& diagram, const Points<D>& sites, const Eigen::VectorXd& weights,
                                const std::vector<LinearFit<D>>& fits, const Points<D>& points);

// The centres of a W x H pixel grid laid on `box` as image_field.h lays an
// image: column i + row j * W is (x0 + (i + 1/2) dx, y1 - (j + 1/2) dy).
Points<2> pixel_centres(const Box<2>& box, int width, int height);

// Root mean square of a - b over the entries, and the peak signal-to-noise
// ratio 10 log10(peak^2 / mean square) in dB (infinite for equal inputs).
// Throws std::invalid_argument on different sizes or empty inputs.
struct ImageDifference {
  double rmse = 0, psnr = 0;
};
ImageDifference image_difference(const std::vector<double>& a, const std::vector<double>& b, double peak = 1);

}  // namespace opd
