#include "opd/power_cell_2d.h"

#include <algorithm>
#include <cmath>

namespace opd {
namespace {
// Distance to a clip line, relative to the cell's radius, below which a vertex
// is taken to lie on the line.
constexpr double kOnLine = 1e-14;
}  // namespace

void PowerCell2::reset(const Vec2& lo, const Vec2& hi, const int* face_tag) {
  if (vertex_.size() < 8) {
    vertex_.resize(8);
    tag_.resize(8);
  }
  vertex_[0] = Vec2(lo.x(), lo.y());
  vertex_[1] = Vec2(hi.x(), lo.y());
  vertex_[2] = Vec2(hi.x(), hi.y());
  vertex_[3] = Vec2(lo.x(), hi.y());
  // Edges: bottom (y lower), right (x upper), top (y upper), left (x lower).
  const int face_of_edge[4] = {2, 1, 3, 0};
  for (int k = 0; k < 4; ++k) tag_[k] = face_tag ? face_tag[face_of_edge[k]] : kDomainBoundary;
  size_ = 4;
  radius2_ = 0;
  for (int k = 0; k < 4; ++k) radius2_ = std::max(radius2_, vertex_[k].squaredNorm());
}

bool PowerCell2::clip(const Vec2& normal, double offset, int tag) {
  const int n = size_;
  if (n == 0) return false;
  if (int(side_.size()) < n) side_.resize(2 * n);
  // A vertex within rounding of the line counts as on it: the line then passes
  // through the vertex instead of cutting off a sliver edge of length ~1e-16
  // (which would make the vertex list, and the fan over it, flicker).
  const double on_line = kOnLine * std::sqrt(radius2_);
  int outside = 0;
  for (int k = 0; k < n; ++k) {
    double s = normal.dot(vertex_[k]) - offset;
    if (std::abs(s) <= on_line) s = 0;
    side_[k] = s;
    outside += s > 0;
  }
  if (outside == 0) return false;
  if (outside == n) {
    make_empty();
    return true;
  }
  // Sutherland–Hodgman on a convex polygon; each emitted vertex carries the tag
  // of the edge that leaves it. A convex polygon gains at most one vertex.
  if (int(next_vertex_.size()) < n + 1) {
    next_vertex_.resize(2 * n + 2);
    next_tag_.resize(2 * n + 2);
  }
  Vec2* out = next_vertex_.data();
  int* out_tag = next_tag_.data();
  int m = 0;
  double r2 = 0;
  auto emit = [&](const Vec2& v, int t) {
    out[m] = v;
    out_tag[m++] = t;
    r2 = std::max(r2, v.squaredNorm());
  };
  for (int k = 0; k < n; ++k) {
    const int k1 = k + 1 == n ? 0 : k + 1;
    const double s0 = side_[k], s1 = side_[k1];
    if (s0 <= 0) {
      if (s1 <= 0) {
        emit(vertex_[k], tag_[k]);
      } else if (s0 == 0) {  // leaves exactly at vertex k: it starts the new edge
        emit(vertex_[k], tag);
      } else {
        emit(vertex_[k], tag_[k]);
        // s0 < 0 < s1: the denominator cannot vanish and t lies in (0, 1).
        emit(vertex_[k] + (s0 / (s0 - s1)) * (vertex_[k1] - vertex_[k]), tag);
      }
    } else if (s1 < 0) {  // re-enters strictly inside edge k
      emit(vertex_[k] + (s0 / (s0 - s1)) * (vertex_[k1] - vertex_[k]), tag_[k]);
    }
    // s0 > 0, s1 == 0: vertex k1 is emitted by the next step.
  }
  vertex_.swap(next_vertex_);
  tag_.swap(next_tag_);
  size_ = m;
  radius2_ = r2;
  if (m < 3) make_empty();
  return true;
}

bool PowerCell2::has_tag(int tag) const {
  return std::find(tag_.begin(), tag_.begin() + size_, tag) != tag_.begin() + size_;
}

double PowerCell2::area() const {
  double twice = 0;
  for (int k = 1; k + 1 < size_; ++k) {
    const Vec2 a = vertex_[k] - vertex_[0], b = vertex_[k + 1] - vertex_[0];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

Vec2 PowerCell2::centroid() const {
  double twice = 0;
  Vec2 moment = Vec2::Zero();
  for (int k = 1; k + 1 < size_; ++k) {
    const Vec2 a = vertex_[k] - vertex_[0], b = vertex_[k + 1] - vertex_[0];
    const double t = a.x() * b.y() - a.y() * b.x();
    twice += t;
    moment += t * (a + b);
  }
  if (twice <= 0) return vertex_[0];
  return vertex_[0] + moment / (3 * twice);
}

}  // namespace opd
