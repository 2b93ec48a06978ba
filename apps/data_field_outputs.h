// The command line's side of fields from data (image:, field: specs; see
// opd/data_field.h): loading them on a domain, and the outputs for their
// users: the fitted picture of an image, the fit on a data mesh.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mesh_analysis.h"
#include "opd/domain.h"
#include "opd/scalar_field.h"

namespace opd::app {

// The field of `spec` on `domain` (io's make_field: an image is mapped onto
// the domain's bounding box; a data mesh must have the domain's dimension).
template <int D>
std::unique_ptr<ScalarField> load_field(const std::string& spec, const Domain<D>& domain);

// The domain an image spec implies when --domain is not given
// ("box:0,W/H,0,1"); empty for any other spec.
std::string implied_domain(const std::string& f_spec);

// For an ImageField f: writes DIR/fitted.png (the fit sampled at the image's
// pixel centres, 8-bit grey) and DIR/side_by_side.png (the image, then the
// fit), and returns {"width", "height", "psnr_db", "pixel_rmse"} (against
// the image's own values). For a MeshField f: writes DIR/data_fit.vtu (the
// data mesh with point data "data", "fit" and "fit_error" = fit - data) and
// returns {"nodes", "elements", "node_rmse"}. Other fields: nothing, null.
// The names of the files written are appended to `files`.
template <int D>
nlohmann::ordered_json write_data_field_outputs(const std::string& dir, const ScalarField& f, const MeshAnalysis<D>& mesh,
                                                const Points<D>& sites, const Eigen::VectorXd& weights,
                                                std::vector<std::string>& files);

}  // namespace opd::app
