#include "opd/image_field.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace opd {

namespace {

// Catmull-Rom weights of the samples at offsets -1, 0, 1, 2 for a parameter
// t in [0, 1] from sample 0, and their first and second derivatives in t.
inline void weights(double t, double* w, double* dw, double* ddw) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t3 + 2 * t2 - t);
  w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
  w[3] = 0.5 * (t3 - t2);
  dw[0] = 0.5 * (-3 * t2 + 4 * t - 1);
  dw[1] = 0.5 * (9 * t2 - 10 * t);
  dw[2] = 0.5 * (-9 * t2 + 8 * t + 1);
  dw[3] = 0.5 * (3 * t2 - 2 * t);
  ddw[0] = -3 * t + 2;
  ddw[1] = 9 * t - 5;
  ddw[2] = -9 * t + 4;
  ddw[3] = 3 * t - 1;
}

// Sample m of a row of n values continued linearly beyond both ends.
inline double row_sample(const double* row, int n, int m) {
  if (m >= 0 && m < n) return row[m];
  if (n == 1) return row[0];
  if (m < 0) return row[0] + m * (row[1] - row[0]);
  return row[n - 1] + (m - n + 1) * (row[n - 1] - row[n - 2]);
}

}  // namespace

ImageField::ImageField(GrayImage image, const Box<2>& box, std::string description)
    : image_(std::move(image)), box_(box), description_(std::move(description)) {
  if (image_.width <= 0 || image_.height <= 0)
    throw std::invalid_argument("image field: the image is empty (" + std::to_string(image_.width) + " x " +
                                std::to_string(image_.height) + ")");
  if (image_.value.size() != std::size_t(image_.width) * std::size_t(image_.height))
    throw std::invalid_argument("image field: " + std::to_string(image_.value.size()) + " values for a " +
                                std::to_string(image_.width) + " x " + std::to_string(image_.height) + " image");
  for (double v : image_.value)
    if (!std::isfinite(v)) throw std::invalid_argument("image field: a pixel value is not finite");
  if (!box_.lo.allFinite() || !box_.hi.allFinite() || !(box_.hi.array() > box_.lo.array()).all())
    throw std::invalid_argument("image field: the box is empty or not finite");
  dx_ = (box_.hi[0] - box_.lo[0]) / image_.width;
  dy_ = (box_.hi[1] - box_.lo[1]) / image_.height;
}

double ImageField::feature_size() const { return std::max(dx_, dy_); }

template <int Order>
void ImageField::evaluate(const PointBatch& batch, double* out) const {
  const int w = image_.width, h = image_.height;
  const double* pixels = image_.value.data();
  for (int k = 0; k < batch.size; ++k) {
    // Continuous column u and row v, pixel centres at integers.
    const double x = std::clamp(batch.x[k], box_.lo[0], box_.hi[0]);
    const double y = std::clamp(batch.y[k], box_.lo[1], box_.hi[1]);
    const double u = (x - box_.lo[0]) / dx_ - 0.5, v = (box_.hi[1] - y) / dy_ - 0.5;
    // NaN coordinates: clamp keeps them NaN; so does the result.
    if (!(u == u) || !(v == v)) {
      for (int c = 0; c < (Order == 0 ? 1 : Order == 1 ? 3 : 6); ++c)
        out[(Order == 0 ? 1 : Order == 1 ? 3 : 6) * k + c] = std::nan("");
      continue;
    }
    const int i = std::min(int(std::floor(u)), w - 1), j = std::min(int(std::floor(v)), h - 1);
    double wu[4], du[4], ddu[4], wv[4], dv[4], ddv[4];
    weights(u - i, wu, du, ddu);
    weights(v - j, wv, dv, ddv);
    // The 4 x 4 samples, rows j-1..j+2, columns i-1..i+2.
    double s[4][4];
    const bool inside = i >= 1 && i + 2 < w && j >= 1 && j + 2 < h;
    if (inside) {
      for (int r = 0; r < 4; ++r) {
        const double* row = pixels + std::size_t(j - 1 + r) * w + (i - 1);
        for (int c = 0; c < 4; ++c) s[r][c] = row[c];
      }
    } else {
      for (int r = 0; r < 4; ++r) {
        const int m = j - 1 + r;
        for (int c = 0; c < 4; ++c) {
          const int col = i - 1 + c;
          // Continue each column linearly beyond the top and bottom rows.
          if (m >= 0 && m < h) {
            s[r][c] = row_sample(pixels + std::size_t(m) * w, w, col);
          } else if (h == 1) {
            s[r][c] = row_sample(pixels, w, col);
          } else {
            const int a = m < 0 ? 0 : h - 1, b = m < 0 ? 1 : h - 2;
            const double pa = row_sample(pixels + std::size_t(a) * w, w, col);
            const double pb = row_sample(pixels + std::size_t(b) * w, w, col);
            const int steps = m < 0 ? -m : m - (h - 1);
            s[r][c] = pa + steps * (pa - pb);
          }
        }
      }
    }
    if constexpr (Order == 0) {
      double f = 0;
      for (int r = 0; r < 4; ++r) f += wv[r] * (wu[0] * s[r][0] + wu[1] * s[r][1] + wu[2] * s[r][2] + wu[3] * s[r][3]);
      out[k] = f;
    } else if constexpr (Order == 1) {
      double fu = 0, fv = 0;
      for (int r = 0; r < 4; ++r) {
        fu += wv[r] * (du[0] * s[r][0] + du[1] * s[r][1] + du[2] * s[r][2] + du[3] * s[r][3]);
        fv += dv[r] * (wu[0] * s[r][0] + wu[1] * s[r][1] + wu[2] * s[r][2] + wu[3] * s[r][3]);
      }
      out[3 * k + 0] = fu / dx_;
      out[3 * k + 1] = -fv / dy_;
      out[3 * k + 2] = 0;
    } else {
      double fuu = 0, fvv = 0, fuv = 0;
      for (int r = 0; r < 4; ++r) {
        fuu += wv[r] * (ddu[0] * s[r][0] + ddu[1] * s[r][1] + ddu[2] * s[r][2] + ddu[3] * s[r][3]);
        fvv += ddv[r] * (wu[0] * s[r][0] + wu[1] * s[r][1] + wu[2] * s[r][2] + wu[3] * s[r][3]);
        fuv += dv[r] * (du[0] * s[r][0] + du[1] * s[r][1] + du[2] * s[r][2] + du[3] * s[r][3]);
      }
      double* hk = out + 6 * k;
      hk[0] = fuu / (dx_ * dx_);
      hk[1] = fvv / (dy_ * dy_);
      hk[2] = 0;
      hk[3] = -fuv / (dx_ * dy_);
      hk[4] = 0;
      hk[5] = 0;
    }
  }
}

void ImageField::values(const PointBatch& batch, double* out) const { evaluate<0>(batch, out); }
void ImageField::gradients(const PointBatch& batch, double* out) const { evaluate<1>(batch, out); }
void ImageField::hessians(const PointBatch& batch, double* out) const { evaluate<2>(batch, out); }

}  // namespace opd
