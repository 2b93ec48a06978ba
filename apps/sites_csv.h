// The sites file: CSV with a header `x,y[,w]` (2D) or `x,y,z[,w]` (3D).
#pragma once

#include <string>

#include <Eigen/Core>

namespace opd::app {

struct SitesFile {
  int dim = 0;
  Eigen::MatrixXd positions;  // dim x n
  Eigen::VectorXd weights;    // n (zeros when the file has no w column)
  bool has_weights = false;
};

// Throws std::runtime_error naming the file and line of the first problem.
SitesFile read_sites_csv(const std::string& path);

}  // namespace opd::app
