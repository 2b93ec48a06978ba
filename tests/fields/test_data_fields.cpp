// ImageField and MeshField on samples of known functions: values and
// derivatives against the closed forms and against finite differences of
// values(); errors on bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <vector>

#include "opd/image_field.h"
#include "opd/mesh_field.h"
#include "test_support.h"

using namespace opd;

namespace {

// Samples g at the pixel centres of a W x H image on box (row 0 at the top).
GrayImage df_sample_image(int w, int h, const Box<2>& box, const std::function<double(double, double)>& g) {
  GrayImage im;
  im.width = w;
  im.height = h;
  const double dx = (box.hi[0] - box.lo[0]) / w, dy = (box.hi[1] - box.lo[1]) / h;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) im.value.push_back(g(box.lo[0] + (i + 0.5) * dx, box.hi[1] - (j + 0.5) * dy));
  return im;
}

struct DfProbe {
  std::vector<double> x, y;
  PointBatch batch() const { return PointBatch{x.data(), y.data(), nullptr, int(x.size())}; }
};

DfProbe df_random_points(int n, double lo0, double hi0, double lo1, double hi1, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u0(lo0, hi0), u1(lo1, hi1);
  DfProbe p;
  for (int k = 0; k < n; ++k) {
    p.x.push_back(u0(rng));
    p.y.push_back(u1(rng));
  }
  return p;
}

// Central differences of values() (steps well above rounding, below a pixel).
void df_finite_differences(const ScalarField& f, double x, double y, double h, double* g, double* hess) {
  auto v = [&](double a, double b) { return f.value(a, b); };
  g[0] = (v(x + h, y) - v(x - h, y)) / (2 * h);
  g[1] = (v(x, y + h) - v(x, y - h)) / (2 * h);
  hess[0] = (v(x + h, y) - 2 * v(x, y) + v(x - h, y)) / (h * h);
  hess[1] = (v(x, y + h) - 2 * v(x, y) + v(x, y - h)) / (h * h);
  hess[3] = (v(x + h, y + h) - v(x + h, y - h) - v(x - h, y + h) + v(x - h, y - h)) / (4 * h * h);
}

}  // namespace

TEST_CASE("image field: a quadratic is reproduced exactly inside, with its gradient and Hessian") {
  const Box<2> box{Vec2(-1, 0), Vec2(2, 1)};  // 3:1, pixels 3/96 by 1/32: square
  auto q = [](double x, double y) { return 0.3 + 0.2 * x - 0.1 * y + 0.05 * x * x + 0.4 * x * y - 0.3 * y * y; };
  const ImageField f(df_sample_image(96, 32, box, q), box, "q");
  CHECK(f.feature_size() == doctest::Approx(1.0 / 32));
  // Inside the band of the outer pixel centres plus one pixel (the ghost samples there are linear).
  const DfProbe p = df_random_points(200, -1 + 2.0 / 32, 2 - 2.0 / 32, 2.0 / 32, 1 - 2.0 / 32, 3);
  std::vector<double> v(200), g(600), h(1200);
  f.values(p.batch(), v.data());
  f.gradients(p.batch(), g.data());
  f.hessians(p.batch(), h.data());
  for (int k = 0; k < 200; ++k) {
    const double x = p.x[k], y = p.y[k];
    CHECK(v[k] == doctest::Approx(q(x, y)).epsilon(1e-12));
    CHECK(g[3 * k] == doctest::Approx(0.2 + 0.1 * x + 0.4 * y).epsilon(1e-9));
    CHECK(g[3 * k + 1] == doctest::Approx(-0.1 + 0.4 * x - 0.6 * y).epsilon(1e-9));
    CHECK(g[3 * k + 2] == 0);
    CHECK(h[6 * k + 0] == doctest::Approx(0.1).epsilon(1e-8));
    CHECK(h[6 * k + 1] == doctest::Approx(-0.6).epsilon(1e-8));
    CHECK(h[6 * k + 3] == doctest::Approx(0.4).epsilon(1e-8));
    CHECK(h[6 * k + 2] == 0);
  }
  // The pixel centre of the first row, first column is the top-left sample.
  CHECK(f.value(-1 + 1.5 / 32, 1 - 0.5 / 32) == doctest::Approx(q(-1 + 1.5 / 32, 1 - 0.5 / 32)));
}

TEST_CASE("image field: sin cos on 512 x 512, derivatives within the interpolant's order, C1 across pixels") {
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  const double w = 2 * opd::test::kPi;
  auto g = [w](double x, double y) { return 0.5 + 0.3 * std::sin(w * x) * std::cos(w * y); };
  const ImageField f(df_sample_image(512, 512, box, g), box, "sincos");
  const DfProbe p = df_random_points(300, 0, 1, 0, 1, 5);
  std::vector<double> v(300), gr(900), h(1800);
  f.values(p.batch(), v.data());
  f.gradients(p.batch(), gr.data());
  f.hessians(p.batch(), h.data());
  double value_err = 0, grad_err = 0, hess_err = 0;
  for (int k = 0; k < 300; ++k) {
    const double x = p.x[k], y = p.y[k], s = std::sin(w * x), c = std::cos(w * x), sy = std::sin(w * y),
                 cy = std::cos(w * y);
    value_err = std::max(value_err, std::abs(v[k] - g(x, y)));
    grad_err = std::max({grad_err, std::abs(gr[3 * k] - 0.3 * w * c * cy), std::abs(gr[3 * k + 1] + 0.3 * w * s * sy)});
    hess_err = std::max({hess_err, std::abs(h[6 * k] + 0.3 * w * w * s * cy), std::abs(h[6 * k + 1] + 0.3 * w * w * s * cy),
                         std::abs(h[6 * k + 3] + 0.3 * w * w * c * sy)});
  }
  // Catmull-Rom: value O(h^3), gradient O(h^2), Hessian O(h) (h = 1/512):
  // the bounds are the leading terms' sizes with a factor of about 3 to spare.
  CHECK(value_err < 1e-5);                 // |f| ~ 0.8
  CHECK(grad_err < 2e-3 * 0.3 * w);        // |grad| up to 1.9
  CHECK(hess_err < 3e-2 * 0.3 * w * w);    // |H| up to 11.8
  // The derivatives are the interpolant's own: finite differences of values().
  for (int k = 0; k < 20; ++k) {
    double fd[2], fh[6];
    df_finite_differences(f, p.x[k], p.y[k], 1e-5, fd, fh);
    CHECK(gr[3 * k] == doctest::Approx(fd[0]).epsilon(1e-5));
    CHECK(gr[3 * k + 1] == doctest::Approx(fd[1]).epsilon(1e-5));
  }
  // C1: the gradient on both sides of a pixel-centre line agrees.
  std::vector<double> x = {100.5 / 512 - 1e-9, 100.5 / 512 + 1e-9}, y = {0.3, 0.3}, gg(6);
  f.gradients(PointBatch{x.data(), y.data(), nullptr, 2}, gg.data());
  CHECK(gg[0] == doctest::Approx(gg[3]).epsilon(1e-6));
}

TEST_CASE("image field: the border band and outside the box, against finite differences of its values") {
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  auto g = [](double x, double y) { return std::exp(-3 * (x - 0.2) * (x - 0.2) - 5 * y * y); };
  const ImageField f(df_sample_image(16, 16, box, g), box, "gauss");
  // Inside the half-pixel band near each corner and side, off the pixel lines.
  for (const Vec2& at : {Vec2(0.01, 0.013), Vec2(0.99, 0.5), Vec2(0.4, 0.995), Vec2(0.987, 0.991)}) {
    double fd[2], fh[6];
    df_finite_differences(f, at[0], at[1], 1e-5, fd, fh);
    std::vector<double> x = {at[0]}, y = {at[1]}, gr(3), h(6);
    f.gradients(PointBatch{x.data(), y.data(), nullptr, 1}, gr.data());
    f.hessians(PointBatch{x.data(), y.data(), nullptr, 1}, h.data());
    CAPTURE(at.transpose());
    CHECK(gr[0] == doctest::Approx(fd[0]).epsilon(1e-5));
    CHECK(gr[1] == doctest::Approx(fd[1]).epsilon(1e-5));
    CHECK(h[0] == doctest::Approx(fh[0]).epsilon(1e-3));
    CHECK(h[1] == doctest::Approx(fh[1]).epsilon(1e-3));
    CHECK(h[3] == doctest::Approx(fh[3]).epsilon(1e-3));
  }
  // Outside: the nearest box point's value.
  CHECK(f.value(-0.5, 0.5) == f.value(0, 0.5));
  CHECK(f.value(0.3, 7) == f.value(0.3, 1));
  CHECK(std::isnan(f.value(std::nan(""), 0.5)));
}

TEST_CASE("image field: bad images and boxes are errors") {
  const Box<2> box{Vec2(0, 0), Vec2(1, 1)};
  CHECK_THROWS_AS(ImageField(GrayImage{}, box, "e"), std::invalid_argument);
  CHECK_THROWS_AS(ImageField(GrayImage{2, 2, {1, 2, 3}}, box, "e"), std::invalid_argument);
  CHECK_THROWS_AS(ImageField(GrayImage{1, 1, {std::nan("")}}, box, "e"), std::invalid_argument);
  CHECK_THROWS_AS(ImageField(GrayImage{1, 1, {0.5}}, Box<2>{Vec2(0, 0), Vec2(0, 1)}, "e"), std::invalid_argument);
  const ImageField one(GrayImage{1, 1, {0.25}}, box, "one");
  CHECK(one.value(0.1, 0.9) == 0.25);
}

namespace {

// A structured triangulation of [0,1]^2, k x k squares cut along alternating
// diagonals, interior nodes jittered by up to a quarter of a square.
struct DfTestMesh {
  Points<2> nodes;
  std::vector<MeshField2::Element> elements;
};

DfTestMesh df_square_mesh(int k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  DfTestMesh m;
  m.nodes.resize(2, (k + 1) * (k + 1));
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) {
      Vec2 p(double(i) / k, double(j) / k);
      if (i > 0 && i < k && j > 0 && j < k) p += Vec2(u(rng), u(rng)) / k;
      m.nodes.col(j * (k + 1) + i) = p;
    }
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      const int a = j * (k + 1) + i, b = a + 1, c = a + k + 1, d = c + 1;
      if ((i + j) % 2) {
        m.elements.push_back({a, b, d});
        m.elements.push_back({a, d, c});
      } else {
        m.elements.push_back({a, b, c});
        m.elements.push_back({b, d, c});
      }
    }
  return m;
}

}  // namespace

TEST_CASE("mesh field: P1 values, exact recovered derivatives of a quadratic, outside is NaN") {
  const DfTestMesh m = df_square_mesh(20, 7);
  auto q = [](double x, double y) { return 1 + 0.5 * x - 2 * y + 3 * x * x - x * y + 0.5 * y * y; };
  std::vector<double> v;
  for (int k = 0; k < m.nodes.cols(); ++k) v.push_back(q(m.nodes(0, k), m.nodes(1, k)));
  const MeshField2 f(m.nodes, m.elements, v, "q");
  // Recovered at the nodes: exact (least squares of an exact quadratic).
  for (int k = 0; k < f.node_count(); k += 7) {
    const double x = m.nodes(0, k), y = m.nodes(1, k);
    CHECK(f.node_gradient(k)[0] == doctest::Approx(0.5 + 6 * x - y).epsilon(1e-8));
    CHECK(f.node_gradient(k)[1] == doctest::Approx(-2 - x + y).epsilon(1e-8));
    CHECK(f.node_hessian(k)(0, 0) == doctest::Approx(6).epsilon(1e-8));
    CHECK(f.node_hessian(k)(0, 1) == doctest::Approx(-1).epsilon(1e-8));
    CHECK(f.node_hessian(k)(1, 1) == doctest::Approx(1).epsilon(1e-8));
  }
  const DfProbe p = df_random_points(100, 0, 1, 0, 1, 9);
  std::vector<double> val(100), h(600);
  f.values(p.batch(), val.data());
  f.hessians(p.batch(), h.data());
  for (int k = 0; k < 100; ++k) {
    // Values: P1 interpolation, within h^2/8 max|f''| of the quadratic (h ~ 1.5/20).
    CHECK(std::abs(val[k] - q(p.x[k], p.y[k])) < 0.125 * std::pow(1.5 / 20, 2) * 7);
    CHECK(h[6 * k] == doctest::Approx(6).epsilon(1e-8));
  }
  // A node value is reproduced exactly at the node.
  CHECK(f.value(m.nodes(0, 30), m.nodes(1, 30)) == doctest::Approx(v[30]).epsilon(1e-13));
  CHECK(std::isnan(f.value(1.2, 0.5)));
  CHECK(std::isnan(f.value(0.5, -1e-6)));
  CHECK_FALSE(std::isnan(f.value(1.0, 0.0)));  // a corner
}

TEST_CASE("mesh field: sin cos on a fine mesh, recovered derivatives converge") {
  const double w = 2 * opd::test::kPi;
  auto g = [w](double x, double y) { return std::sin(w * x) * std::cos(w * y); };
  double previous_grad = 0, previous_hess = 0;
  for (int k : {40, 80}) {
    const DfTestMesh m = df_square_mesh(k, 11);
    std::vector<double> v;
    for (int n = 0; n < m.nodes.cols(); ++n) v.push_back(g(m.nodes(0, n), m.nodes(1, n)));
    const MeshField2 f(m.nodes, m.elements, v, "g");
    const DfProbe p = df_random_points(300, 0.05, 0.95, 0.05, 0.95, 13);
    std::vector<double> gr(900), h(1800);
    f.gradients(p.batch(), gr.data());
    f.hessians(p.batch(), h.data());
    double ge = 0, he = 0;
    for (int q = 0; q < 300; ++q) {
      const double x = p.x[q], y = p.y[q];
      ge = std::max(ge, std::abs(gr[3 * q] - w * std::cos(w * x) * std::cos(w * y)));
      he = std::max(he, std::abs(h[6 * q + 3] + w * w * std::cos(w * x) * std::sin(w * y)));
    }
    MESSAGE("k = " << k << ": max gradient error " << ge << " (of " << w << "), Hessian " << he << " (of " << w * w << ")");
    // Interpolating the nodal values: O(h^2) of |grad| ~ w, O(h) of |H| ~ w^2.
    CHECK(ge < 0.05 * w);
    CHECK(he < 0.25 * w * w);
    if (previous_grad > 0) {
      CHECK(ge < 0.5 * previous_grad);
      CHECK(he < 0.8 * previous_hess);
    }
    previous_grad = ge;
    previous_hess = he;
  }
}

TEST_CASE("mesh field: bad meshes are errors naming the element or node") {
  Points<2> nodes(2, 3);
  nodes << 0, 1, 0, 0, 0, 1;
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message([&] { MeshField2(nodes, {}, {1, 2, 3}, "m"); }).find("no elements") != std::string::npos);
  CHECK(message([&] { MeshField2(nodes, {{0, 1, 2}}, {1, 2}, "m"); }).find("2 values for 3 nodes") != std::string::npos);
  CHECK(message([&] { MeshField2(nodes, {{0, 1, 5}}, {1, 2, 3}, "m"); }).find("element 1 uses node 6") != std::string::npos);
  Points<2> flat(2, 3);
  flat << 0, 1, 2, 0, 0, 0;
  CHECK(message([&] { MeshField2(flat, {{0, 1, 2}}, {1, 2, 3}, "m"); }).find("element 1 has no area") != std::string::npos);
}

TEST_CASE("mesh field: tetrahedra, recovered Hessian of a quadratic") {
  // A cube of 5^3 unit cells, each cut into 6 tetrahedra (Kuhn), scaled to [0,1]^3.
  const int k = 5;
  Points<3> nodes(3, (k + 1) * (k + 1) * (k + 1));
  auto id = [&](int i, int j, int l) { return (l * (k + 1) + j) * (k + 1) + i; };
  for (int l = 0; l <= k; ++l)
    for (int j = 0; j <= k; ++j)
      for (int i = 0; i <= k; ++i) nodes.col(id(i, j, l)) = Vec3(i, j, l) / k;
  std::vector<MeshField3::Element> el;
  const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int l = 0; l < k; ++l)
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < k; ++i)
        for (const auto& p : perm) {
          int c[3] = {i, j, l};
          MeshField3::Element e;
          e[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            e[s + 1] = id(c[0], c[1], c[2]);
          }
          el.push_back(e);
        }
  auto q = [](const Vec3& x) { return x[0] * x[0] + 2 * x[1] * x[2] - 0.5 * x[2] * x[2] + x[0]; };
  std::vector<double> v;
  for (int n = 0; n < nodes.cols(); ++n) v.push_back(q(nodes.col(n)));
  const MeshField3 f(nodes, el, v, "q3");
  std::vector<double> x = {0.31, 0.77}, y = {0.42, 0.13}, z = {0.55, 0.91}, h(12), val(2);
  f.hessians(PointBatch{x.data(), y.data(), z.data(), 2}, h.data());
  f.values(PointBatch{x.data(), y.data(), z.data(), 2}, val.data());
  for (int p = 0; p < 2; ++p) {
    CHECK(h[6 * p + 0] == doctest::Approx(2).epsilon(1e-8));
    CHECK(h[6 * p + 2] == doctest::Approx(-1).epsilon(1e-8));
    CHECK(h[6 * p + 5] == doctest::Approx(2).epsilon(1e-8));
    CHECK(std::abs(h[6 * p + 3]) < 1e-8);
    CHECK(std::abs(val[p] - q(Vec3(x[p], y[p], z[p]))) < 0.125 * 3.0 / 25 * 3);
  }
}
