// Pictures of a 2D mesh (SVG): the cells coloured by their approximation error,
// and the piecewise-linear fitted function.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "opd/linear_fit.h"
#include "opd/power_diagram.h"

namespace opd::app {

struct MeshPicture {
  std::string caption;  // one line under the picture (f, n, E, ...)
  bool sites = false;   // also draw the sites as dots
};

// mesh.svg: every cell filled by its error E_i on a log scale (viridis), thin
// dark edges, a colour bar. Cells with E_i = 0 take the low end of the scale;
// the scale spans at most 8 decades below the largest error, so that one
// exact cell does not wash out the rest.
void write_error_svg(const std::string& path, const PowerDiagram<2>& diagram, const Points<2>& sites,
                     const Eigen::VectorXd& cell_error, const Box<2>& box, const MeshPicture& picture);

// fitted.svg: the discontinuous piecewise-linear best fit P_i* drawn exactly:
// each cell is filled with a linear gradient along the slope of its plane,
// with the colour map's stops at the values they stand for, on one linear scale
// shared by all cells.
void write_fitted_svg(const std::string& path, const PowerDiagram<2>& diagram, const std::vector<LinearFit<2>>& fits,
                      const Box<2>& box, const std::string& caption);

}  // namespace opd::app
