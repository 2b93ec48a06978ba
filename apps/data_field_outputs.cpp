#include "data_field_outputs.h"

#include <cmath>

#include "atomic_file.h"
#include "opd/data_field.h"
#include "opd/fit_sampling.h"
#include "opd/image_field.h"
#include "opd/image_reader.h"
#include "opd/mesh_field.h"

namespace opd::app {

template <int D>
std::unique_ptr<ScalarField> load_field(const std::string& spec, const Domain<D>& domain) {
  FieldContext context;
  context.dimension = D;
  if constexpr (D == 2) context.image_box = domain.bounding_box();
  return make_field(spec, context);
}

std::string implied_domain(const std::string& f_spec) {
  return is_image_spec(f_spec) ? image_domain_spec(f_spec) : std::string();
}

namespace {

nlohmann::ordered_json image_outputs(const std::string& dir, const ImageField& f, const MeshAnalysis<2>& mesh,
                                     const Points<2>& sites, const Eigen::VectorXd& weights,
                                     std::vector<std::string>& files) {
  const GrayImage& image = f.image();
  const int w = image.width, h = image.height;
  const std::vector<double> fitted =
      sample_fits<2>(mesh.diagram, sites, weights, mesh.energy.fit, pixel_centres(f.box(), w, h));
  // A pixel no cell covers (a domain smaller than the image's box) counts as 0.
  std::vector<double> shown(fitted);
  for (double& v : shown)
    if (std::isnan(v)) v = 0;
  const ImageDifference d = image_difference(shown, image.value);
  write_png_gray8(dir + "/fitted.png", w, h, fitted);
  files.push_back("fitted.png");
  const int gap = std::max(2, w / 100), wide = 2 * w + gap;
  std::vector<double> both(std::size_t(wide) * h, 1.0);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      both[std::size_t(j) * wide + i] = image.at(i, j);
      both[std::size_t(j) * wide + w + gap + i] = fitted[std::size_t(j) * w + i];
    }
  write_png_gray8(dir + "/side_by_side.png", wide, h, both);
  files.push_back("side_by_side.png");
  nlohmann::ordered_json out;
  out["width"] = w;
  out["height"] = h;
  out["psnr_db"] = d.psnr;
  out["pixel_rmse"] = d.rmse;
  return out;
}

template <int D>
nlohmann::ordered_json mesh_outputs(const std::string& dir, const MeshField<D>& f, const MeshAnalysis<D>& mesh,
                                    const Points<D>& sites, const Eigen::VectorXd& weights,
                                    std::vector<std::string>& files) {
  const Points<D>& nodes = f.nodes();
  const std::vector<double> fit = sample_fits<D>(mesh.diagram, sites, weights, mesh.energy.fit, nodes);
  const std::vector<double>& data = f.node_values();
  double sum = 0;
  int counted = 0;
  for (std::size_t k = 0; k < data.size(); ++k)
    if (!std::isnan(fit[k])) sum += (fit[k] - data[k]) * (fit[k] - data[k]), ++counted;
  AtomicFile file(dir + "/data_fit.vtu");
  std::ostream& s = file.stream();
  s.precision(17);
  const int n = int(nodes.cols()), m = f.element_count();
  s << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
    << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << m << "\">\n"
    << "<PointData Scalars=\"data\">\n";
  auto array = [&](const char* name, auto value) {
    s << "<DataArray type=\"Float64\" Name=\"" << name << "\" format=\"ascii\">\n";
    for (int k = 0; k < n; ++k) {
      const double v = value(k);
      s << (std::isnan(v) ? 0.0 : v) << '\n';  // a node outside every cell (no fit there) is written as 0
    }
    s << "</DataArray>\n";
  };
  array("data", [&](int k) { return data[k]; });
  array("fit", [&](int k) { return fit[k]; });
  array("fit_error", [&](int k) { return fit[k] - data[k]; });
  s << "</PointData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (int k = 0; k < n; ++k) s << nodes(0, k) << ' ' << nodes(1, k) << ' ' << (D == 3 ? nodes(D - 1, k) : 0.0) << '\n';
  s << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& e : f.elements()) {
    for (int v = 0; v <= D; ++v) s << e[v] << (v == D ? '\n' : ' ');
  }
  s << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (int e = 0; e < m; ++e) s << (e + 1) * (D + 1) << '\n';
  s << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (int e = 0; e < m; ++e) s << (D == 2 ? 5 : 10) << '\n';
  s << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  file.commit();
  files.push_back("data_fit.vtu");
  nlohmann::ordered_json out;
  out["nodes"] = n;
  out["elements"] = m;
  out["node_rmse"] = counted ? std::sqrt(sum / counted) : 0.0;
  return out;
}

}  // namespace

template <int D>
nlohmann::ordered_json write_data_field_outputs(const std::string& dir, const ScalarField& f, const MeshAnalysis<D>& mesh,
                                                const Points<D>& sites, const Eigen::VectorXd& weights,
                                                std::vector<std::string>& files) {
  if constexpr (D == 2)
    if (const auto* image = dynamic_cast<const ImageField*>(&f)) return image_outputs(dir, *image, mesh, sites, weights, files);
  if (const auto* data = dynamic_cast<const MeshField<D>*>(&f)) return mesh_outputs<D>(dir, *data, mesh, sites, weights, files);
  return nullptr;
}

template std::unique_ptr<ScalarField> load_field<2>(const std::string&, const Domain<2>&);
template std::unique_ptr<ScalarField> load_field<3>(const std::string&, const Domain<3>&);
template nlohmann::ordered_json write_data_field_outputs<2>(const std::string&, const ScalarField&, const MeshAnalysis<2>&,
                                                            const Points<2>&, const Eigen::VectorXd&,
                                                            std::vector<std::string>&);
template nlohmann::ordered_json write_data_field_outputs<3>(const std::string&, const ScalarField&, const MeshAnalysis<3>&,
                                                            const Points<3>&, const Eigen::VectorXd&,
                                                            std::vector<std::string>&);

}  // namespace opd::app
