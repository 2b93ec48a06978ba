// Pictures of a 3D mesh (SVG), like the paper's exterior and cutaway figures:
// an orthographic view from the front right, above; faces drawn back to front
// (painter's algorithm) with flat Lambert shading of the cell's error colour.
//
// Only the surface of the set of drawn cells is drawn: a facet shared by two
// drawn cells is inside and hidden, so it is skipped, as are faces turned away
// from the viewer. The drawn set is a union of convex cells, so sorting faces by
// the depth of their centroids is exact for the exterior of a convex domain and
// a close approximation on the cut.
#pragma once

#include <string>

#include <Eigen/Core>

#include "opd/power_diagram.h"

namespace opd::app {

struct SolidPicture {
  std::string caption;
  // Cutaway: only cells whose centroid satisfies centroid[cut_axis] <= cut_at are
  // drawn (the far half, seen through the cut). Exterior: every cell.
  bool cutaway = true;
  int cut_axis = 0;
  double cut_at = 0;
};

void write_solid_svg(const std::string& path, const PowerDiagram<3>& diagram, const Eigen::VectorXd& cell_error,
                     const Box<3>& box, const SolidPicture& picture);

}  // namespace opd::app
