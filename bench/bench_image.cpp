// Images as target functions: a 1024 x 1024 picture made here (no third-party
// image) approximated by the piecewise-linear fit of n cells, OPD against a
// CVT of the same n (`opd mesh --method cvt`: Lloyd on |x|^2, the fits of its
// cells). Prints a table: n, seconds, PSNR of each against the pixels, and
// the difference in dB. --picture FILE also writes a small side-by-side PNG
// (the image, OPD, CVT at n = 2000, halved), the README candidate.
//
//   bench_image [--sizes 500,2000,8000] [--threads T] [--picture FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "opd/builtin_fields.h"
#include "opd/energy.h"
#include "opd/fit_sampling.h"
#include "opd/image_field.h"
#include "opd/image_reader.h"
#include "opd/mesher.h"
#include "opd/ovt.h"
#include "opd/site_operations.h"

using namespace opd;

namespace {

// The picture: a smooth shading, a disk with a sharp (8-pixel) rim, a curved
// thin ridge and a ramp of stripes: edges in every direction, flat parts, and
// fine anisotropic detail. 8-bit, as a photograph's grey would be.
GrayImage make_picture(int size) {
  GrayImage im;
  im.width = im.height = size;
  im.value.resize(std::size_t(size) * size);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double x = (i + 0.5) / size, y = 1 - (j + 0.5) / size;
      double v = 0.15 + 0.35 * x * y;
      const double r = std::hypot(x - 0.38, y - 0.62);
      v += 0.45 / (1 + std::exp((r - 0.22) / 0.004));
      const double ridge = y - 0.2 - 0.08 * std::sin(7 * x);
      v += 0.3 * std::exp(-ridge * ridge / (2 * 0.012 * 0.012));
      if (x > 0.7 && y > 0.45) v += 0.12 * (1 + std::tanh(12 * std::sin(40 * (y - 0.45)) )) * (x - 0.7) / 0.3;
      v = std::clamp(v, 0.0, 1.0);
      im.value[std::size_t(j) * size + i] = std::round(v * 255) / 255;
    }
  return im;
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Row {
  int n;
  double opd_seconds, opd_psnr, cvt_seconds, cvt_psnr;
  std::vector<double> opd_fit, cvt_fit;
};

std::vector<double> fitted(const Domain2& domain, const Points<2>& sites, const Eigen::VectorXd& weights,
                           const ImageField& f, int threads) {
  PowerDiagram<2> diagram;
  diagram.compute(sites, weights, domain, DiagramOptions{threads, 2.0});
  EnergyOptions e;
  e.gradient = false;
  e.threads = threads;
  e.quadrature_degree = 10;
  e.subdivision = 2;  // the fits of cells 10-50 pixels wide: sub-simplices of a few pixels
  EnergyResult<2> r;
  EnergyEvaluator<2>().evaluate(diagram, sites, f, nullptr, e, r);
  return sample_fits<2>(diagram, sites, weights, r.fit, pixel_centres(f.box(), f.image().width, f.image().height));
}

Row run(int n, const ImageField& f, const Domain2& domain, int threads) {
  Row row{n, 0, 0, 0, 0, {}, {}};
  MesherOptions m;
  m.n_sites = n;
  m.seed = 1;
  m.local.energy.threads = threads;
  m = m.resolved(2);
  double t = now();
  const MeshResult<2> opd = optimal_power_diagram<2>(domain, f, nullptr, m);
  row.opd_seconds = now() - t;
  row.opd_fit = fitted(domain, opd.sites, opd.weights, f, threads);
  row.opd_psnr = image_difference(row.opd_fit, f.image().value).psnr;
  // CVT as `opd mesh --method cvt` runs it: random start, Lloyd of |x|^2.
  t = now();
  const std::unique_ptr<ScalarField> paraboloid = make_builtin_field("x2y2");
  Random random(1);
  Points<2> x(2, n);
  for (int i = 0; i < n; ++i) x.col(i) = random_point<2>(domain, random);
  LloydOptions lloyd;
  lloyd.iterations = m.lloyd_iterations;
  lloyd.threads = threads;
  ovt_lloyd<2>(x, domain, *paraboloid, lloyd);
  row.cvt_seconds = now() - t;
  row.cvt_fit = fitted(domain, x, Eigen::VectorXd::Zero(n), f, threads);
  row.cvt_psnr = image_difference(row.cvt_fit, f.image().value).psnr;
  return row;
}

std::vector<double> halve(const std::vector<double>& v, int size) {
  const int h = size / 2;
  std::vector<double> out(std::size_t(h) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < h; ++i) {
      const std::size_t a = std::size_t(2 * j) * size + 2 * i;
      out[std::size_t(j) * h + i] = 0.25 * (v[a] + v[a + 1] + v[a + size] + v[a + size + 1]);
    }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {500, 2000, 8000};
  int threads = 0;
  std::string picture;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--sizes" && a + 1 < argc) {
      sizes.clear();
      std::stringstream s(argv[++a]);
      std::string item;
      while (std::getline(s, item, ',')) sizes.push_back(std::atoi(item.c_str()));
    } else if (arg == "--threads" && a + 1 < argc) {
      threads = std::atoi(argv[++a]);
    } else if (arg == "--picture" && a + 1 < argc) {
      picture = argv[++a];
    } else {
      std::cerr << "usage: bench_image [--sizes 500,2000,8000] [--threads T] [--picture FILE]\n";
      return 2;
    }
  }
  const int size = 1024;
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  const ImageField f(make_picture(size), box, "bench picture");
  const Domain2 domain = Domain2::box(box.lo, box.hi);
  std::printf("image %d x %d (made by the program, 8-bit), box [0,1]^2; PSNR of the cells' fits at the pixel centres\n",
              size, size);
  std::printf("%6s %10s %10s %10s %10s %10s\n", "n", "OPD s", "OPD dB", "CVT s", "CVT dB", "OPD-CVT");
  std::vector<double> picture_opd, picture_cvt;
  for (int n : sizes) {
    const Row r = run(n, f, domain, threads);
    std::printf("%6d %10.1f %10.2f %10.1f %10.2f %+10.2f\n", n, r.opd_seconds, r.opd_psnr, r.cvt_seconds, r.cvt_psnr,
                r.opd_psnr - r.cvt_psnr);
    std::fflush(stdout);
    if (n == 2000 || picture_opd.empty()) {
      picture_opd = r.opd_fit;
      picture_cvt = r.cvt_fit;
    }
  }
  if (!picture.empty() && !picture_opd.empty()) {
    const int h = size / 2, gap = 6, wide = 3 * h + 2 * gap;
    const std::vector<double> a = halve(f.image().value, size), b = halve(picture_opd, size), c = halve(picture_cvt, size);
    std::vector<double> out(std::size_t(wide) * h, 1.0);
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < h; ++i) {
        const std::size_t k = std::size_t(j) * h + i;
        out[std::size_t(j) * wide + i] = a[k];
        out[std::size_t(j) * wide + h + gap + i] = b[k];
        out[std::size_t(j) * wide + 2 * (h + gap) + i] = c[k];
      }
    write_png_gray8(picture, wide, h, out);
    std::printf("wrote %s (the image | OPD | CVT, n = %d, halved)\n", picture.c_str(),
                std::find(sizes.begin(), sizes.end(), 2000) != sizes.end() ? 2000 : sizes.front());
  }
  return 0;
}
