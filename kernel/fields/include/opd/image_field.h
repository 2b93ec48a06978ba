// A target function (or density) sampled on a pixel grid: an image mapped onto
// a box, read between the pixels by a C1 piecewise-cubic interpolant.
//
// Mapping. A W x H image is laid on the box [x0, x1] x [y0, y1]: pixel (i, j)
// (column i, row j, row 0 the first row of the file, i.e. the top) is the
// square of side dx = (x1 - x0) / W by dy = (y1 - y0) / H whose centre is
//   x = x0 + (i + 1/2) dx,   y = y1 - (j + 1/2) dy,
// and the field there equals the pixel's value.
//
// Interpolant: Catmull-Rom, the tensor product of the cubic Hermite
// interpolant whose slopes are central differences of the samples. It
// interpolates the pixels, has a 4 x 4 support (no global prefilter), is C1
// (the gradient is continuous, the Hessian is piecewise smooth, discontinuous
// across the lines through the pixel centres) and reproduces quadratics
// exactly. Beyond the outer pixel centres (the half-pixel band along the
// box's sides) the samples are continued linearly (ghost sample 2 p0 - p1),
// which keeps the interpolant C1 and exact for affine images. A point outside
// the box takes the value and derivatives of the nearest point of the box.
// gradients() and hessians() are the exact derivatives of the interpolant.
//
// 2D field: a 3D batch ignores z (the image extended as a cylinder).
// Thread safety: immutable after construction; every member is const.
#pragma once

#include <string>
#include <vector>

#include "opd/geometry.h"
#include "opd/scalar_field.h"

namespace opd {

// Grey values of a W x H image, row-major, row 0 the top row of the file.
struct GrayImage {
  int width = 0, height = 0;
  std::vector<double> value;  // width * height samples, value[j * width + i]
  double at(int i, int j) const { return value[std::size_t(j) * width + i]; }
};

class ImageField : public ScalarField {
 public:
  // Throws std::invalid_argument if the image is empty, its value count is not
  // width * height, a value is not finite, or the box is empty or not finite.
  // `description` is what description() returns (e.g. the spec "image:a.png").
  ImageField(GrayImage image, const Box<2>& box, std::string description);

  void values(const PointBatch& batch, double* out) const override;
  void gradients(const PointBatch& batch, double* out) const override;
  void hessians(const PointBatch& batch, double* out) const override;
  bool has_analytic_derivatives() const override { return true; }
  double feature_size() const override;  // the larger pixel side, max(dx, dy)
  std::string description() const override { return description_; }

  const GrayImage& image() const { return image_; }
  const Box<2>& box() const { return box_; }

 private:
  // Order 0: value, 1: gradient, 2: Hessian, written at out (1, 3 or 6 per point).
  template <int Order>
  void evaluate(const PointBatch& batch, double* out) const;
  GrayImage image_;
  Box<2> box_;
  double dx_, dy_;
  std::string description_;
};

}  // namespace opd
