#include "polytope_faces.h"

#include <algorithm>

namespace opd::app {

template <int D>
PolytopeFaces polytope_faces(const CellView<D>& part) {
  Vec<D> lo = part.vertex[0], hi = part.vertex[0];
  for (int v = 1; v < part.vertex_count; ++v) {
    lo = lo.cwiseMin(part.vertex[v]);
    hi = hi.cwiseMax(part.vertex[v]);
  }
  const double tolerance = 1e-12 * (hi - lo).maxCoeff();
  // Each vertex stands for the first vertex at its place.
  std::vector<int> same(part.vertex_count);
  for (int v = 0; v < part.vertex_count; ++v) {
    same[v] = v;
    for (int u = 0; u < v; ++u)
      if ((part.vertex[u] - part.vertex[v]).cwiseAbs().maxCoeff() <= tolerance) {
        same[v] = same[u];
        break;
      }
  }
  PolytopeFaces faces;
  faces.first.push_back(0);
  const int count = D == 2 ? 1 : part.facet_count;
  for (int f = 0; f < count; ++f) {
    const int begin = int(faces.corner.size());
    const int size = D == 2 ? part.vertex_count : part.facet[f].size;
    for (int k = 0; k < size; ++k) {
      const int v = same[D == 2 ? k : part.loop[part.facet[f].first + k]];
      if (int(faces.corner.size()) == begin || faces.corner.back() != v) faces.corner.push_back(v);
    }
    while (int(faces.corner.size()) - begin > 1 && faces.corner.back() == faces.corner[begin]) faces.corner.pop_back();
    if (int(faces.corner.size()) - begin < 3)
      faces.corner.resize(begin);
    else
      faces.first.push_back(int(faces.corner.size()));
  }
  faces.vertex = faces.corner;
  std::sort(faces.vertex.begin(), faces.vertex.end());
  faces.vertex.erase(std::unique(faces.vertex.begin(), faces.vertex.end()), faces.vertex.end());
  for (int& c : faces.corner) c = int(std::lower_bound(faces.vertex.begin(), faces.vertex.end(), c) - faces.vertex.begin());
  return faces;
}

template PolytopeFaces polytope_faces<2>(const CellView<2>&);
template PolytopeFaces polytope_faces<3>(const CellView<3>&);

}  // namespace opd::app
