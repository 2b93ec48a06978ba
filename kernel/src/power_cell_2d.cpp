#include "opd/power_cell_2d.h"

#include <algorithm>

namespace opd {

void PowerCell2::reset(const Vec2& lo, const Vec2& hi) {
  vertex_.assign({Vec2(lo.x(), lo.y()), Vec2(hi.x(), lo.y()), Vec2(hi.x(), hi.y()),
                  Vec2(lo.x(), hi.y())});
  tag_.assign(4, kDomainBoundary);
}

bool PowerCell2::clip(const Vec2& normal, double offset, int tag) {
  const int n = size();
  if (n == 0) return false;
  side_.resize(n);
  int outside = 0;
  for (int k = 0; k < n; ++k) {
    side_[k] = normal.dot(vertex_[k]) - offset;
    outside += side_[k] > 0;
  }
  if (outside == 0) return false;
  if (outside == n) {
    make_empty();
    return true;
  }
  // Sutherland–Hodgman on a convex polygon; each emitted vertex carries the tag
  // of the edge that leaves it.
  next_vertex_.clear();
  next_tag_.clear();
  for (int k = 0; k < n; ++k) {
    const int k1 = k + 1 == n ? 0 : k + 1;
    const double s0 = side_[k], s1 = side_[k1];
    if (s0 <= 0) {
      if (s1 <= 0) {
        next_vertex_.push_back(vertex_[k]);
        next_tag_.push_back(tag_[k]);
      } else if (s0 == 0) {  // leaves exactly at vertex k: it starts the new edge
        next_vertex_.push_back(vertex_[k]);
        next_tag_.push_back(tag);
      } else {
        next_vertex_.push_back(vertex_[k]);
        next_tag_.push_back(tag_[k]);
        // s0 < 0 < s1: the denominator cannot vanish and t lies in (0, 1).
        const double t = s0 / (s0 - s1);
        next_vertex_.push_back(vertex_[k] + t * (vertex_[k1] - vertex_[k]));
        next_tag_.push_back(tag);
      }
    } else if (s1 < 0) {  // re-enters strictly inside edge k
      const double t = s0 / (s0 - s1);
      next_vertex_.push_back(vertex_[k] + t * (vertex_[k1] - vertex_[k]));
      next_tag_.push_back(tag_[k]);
    }
    // s0 > 0, s1 == 0: vertex k1 is emitted by the next step.
  }
  vertex_.swap(next_vertex_);
  tag_.swap(next_tag_);
  if (vertex_.size() < 3) make_empty();
  return true;
}

double PowerCell2::max_squared_radius() const {
  double r2 = 0;
  for (const Vec2& v : vertex_) r2 = std::max(r2, v.squaredNorm());
  return r2;
}

double PowerCell2::area() const {
  const int n = size();
  double twice = 0;
  for (int k = 1; k + 1 < n; ++k) {
    const Vec2 a = vertex_[k] - vertex_[0], b = vertex_[k + 1] - vertex_[0];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

Vec2 PowerCell2::centroid() const {
  const int n = size();
  double twice = 0;
  Vec2 moment = Vec2::Zero();
  for (int k = 1; k + 1 < n; ++k) {
    const Vec2 a = vertex_[k] - vertex_[0], b = vertex_[k + 1] - vertex_[0];
    const double t = a.x() * b.y() - a.y() * b.x();
    twice += t;
    moment += t * (a + b);
  }
  if (twice <= 0) return vertex_[0];
  return vertex_[0] + moment / (3 * twice);
}

}  // namespace opd
