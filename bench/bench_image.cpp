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
struct Blob {
  double x, y, r, height;
};

GrayImage make_picture(int size) {
  // 40 disks at fixed pseudo-random places (a linear congruential sequence, the same everywhere).
  std::vector<Blob> blobs;
  unsigned long long state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53);
  };
  for (int k = 0; k < 40; ++k) {
    const double bx = next(), by = next(), br = 0.01 + 0.03 * next(), bh = 0.3 * (next() - 0.4);
    blobs.push_back({bx, by, br, bh});
  }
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
      // Scattered small disks (2-pixel rims) and a patch of diagonal waves: detail that needs many cells.
      for (const Blob& b : blobs) v += b.height / (1 + std::exp((std::hypot(x - b.x, y - b.y) - b.r) / 0.002));
      if (x < 0.3 && y < 0.35) v += 0.1 * std::sin(60 * (x + y)) * std::exp(-((x - 0.15) * (x - 0.15) + (y - 0.12) * (y - 0.12)) / 0.01);
      v = std::clamp(v, 0.0, 1.0);
      im.value[std::size_t(j) * size + i] = std::round(v * 255) / 255;
    }
  return im;
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Row {
  int n = 0;
  double opd_seconds = 0, opd_psnr = 0, cvt_seconds = 0, cvt_psnr = 0, opd_energy_db = 0, cvt_energy_db = 0;
  std::vector<double> opd_fit, cvt_fit;
};

// Also sets `energy_db`: 10 log10(area / E), the PSNR the continuous L2 error
// of the fit (the OPD energy) implies: a cross-check of the pixel PSNR.
std::vector<double> fitted(const Domain2& domain, const Points<2>& sites, const Eigen::VectorXd& weights,
                           const ImageField& f, int threads, double& energy_db) {
  PowerDiagram<2> diagram;
  diagram.compute(sites, weights, domain, DiagramOptions{threads});
  EnergyOptions e;
  e.gradient = false;
  e.threads = threads;
  e.quadrature_degree = 10;
  e.subdivision = 2;  // the fits of cells 10-50 pixels wide: sub-simplices of a few pixels
  EnergyResult<2> r;
  EnergyEvaluator<2>().evaluate(diagram, sites, f, nullptr, e, r);
  energy_db = 10 * std::log10(domain.measure() / r.energy);
  return sample_fits<2>(diagram, sites, weights, r.fit, pixel_centres(f.box(), f.image().width, f.image().height));
}

Row run(int n, const ImageField& f, const Domain2& domain, int threads) {
  Row row;
  row.n = n;
  MesherOptions m;
  m.n_sites = n;
  m.seed = 1;
  m.threads = threads;
  m = m.resolved(2);
  double t = now();
  const MeshResult<2> opd = optimal_power_diagram<2>(domain, f, nullptr, m);
  row.opd_seconds = now() - t;
  row.opd_fit = fitted(domain, opd.sites.positions, opd.sites.weights, f, threads, row.opd_energy_db);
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
  row.cvt_fit = fitted(domain, x, Eigen::VectorXd::Zero(n), f, threads, row.cvt_energy_db);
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
  std::printf("(dB from E: 10 log10(area / E), the continuous L2 error's PSNR, a cross-check)\n");
  std::printf("%6s %8s %8s %10s %8s %8s %10s %8s\n", "n", "OPD s", "OPD dB", "dB from E", "CVT s", "CVT dB",
              "dB from E", "OPD-CVT");
  std::vector<double> picture_opd, picture_cvt;
  for (int n : sizes) {
    const Row r = run(n, f, domain, threads);
    std::printf("%6d %8.1f %8.2f %10.2f %8.1f %8.2f %10.2f %+8.2f\n", n, r.opd_seconds, r.opd_psnr, r.opd_energy_db,
                r.cvt_seconds, r.cvt_psnr, r.cvt_energy_db, r.opd_psnr - r.cvt_psnr);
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
