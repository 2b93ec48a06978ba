#include "obj_off_writer.h"

#include <limits>
#include <ostream>

#include "atomic_file.h"

namespace opd::app {
namespace {

template <int D>
void write_point(std::ostream& s, const Vec<D>& p) {
  s << p[0] << ' ' << p[1] << ' ';
  if constexpr (D == 3)
    s << p[2];
  else
    s << 0;
}

// Calls face(corner, size) for each face of the convex part c, corner(k) being
// the part's vertex index of the face's k-th corner.
template <int D, class Face>
void for_each_face(const CellView<D>& c, Face face) {
  if constexpr (D == 2) {
    face([](int k) { return k; }, c.vertex_count);
  } else {
    for (int f = 0; f < c.facet_count; ++f) {
      const int* corners = c.loop + c.facet[f].first;
      face([corners](int k) { return corners[k]; }, c.facet[f].size);
    }
  }
}

}  // namespace

template <int D>
void write_obj(const std::string& path, const PowerDiagram<D>& diagram) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "# opd power diagram: " << diagram.size() << " sites, one group per non-empty cell\n";
  long base = 1;  // OBJ indices start at 1
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    s << "g site_" << i << '\n';
    for (int v = 0; v < c.vertex_count; ++v) {
      s << "v ";
      write_point<D>(s, c.vertex[v]);
      s << '\n';
    }
    for (int p = 0; p < c.part_count; ++p) {
      const CellView<D> part = c.part(p);
      const long part_base = base + (part.vertex - c.vertex);
      for_each_face<D>(part, [&](auto corner, int size) {
        s << 'f';
        for (int k = 0; k < size; ++k) s << ' ' << part_base + corner(k);
        s << '\n';
      });
    }
    base += c.vertex_count;
  }
  file.commit();
}

template <int D>
void write_off(const std::string& path, const PowerDiagram<D>& diagram) {
  long vertices = 0, faces = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    vertices += c.vertex_count;
    faces += D == 2 ? c.part_count : c.facet_count;
  }
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "OFF\n" << vertices << ' ' << faces << " 0\n";
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    for (int v = 0; v < c.vertex_count; ++v) {
      write_point<D>(s, c.vertex[v]);
      s << '\n';
    }
  }
  long base = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    for (int p = 0; p < c.part_count; ++p) {
      const CellView<D> part = c.part(p);
      const long part_base = base + (part.vertex - c.vertex);
      for_each_face<D>(part, [&](auto corner, int size) {
        s << size;
        for (int k = 0; k < size; ++k) s << ' ' << part_base + corner(k);
        s << '\n';
      });
    }
    base += c.vertex_count;
  }
  file.commit();
}

template void write_obj<2>(const std::string&, const PowerDiagram<2>&);
template void write_obj<3>(const std::string&, const PowerDiagram<3>&);
template void write_off<2>(const std::string&, const PowerDiagram<2>&);
template void write_off<3>(const std::string&, const PowerDiagram<3>&);

}  // namespace opd::app
