#include "obj_off_writer.h"

#include <limits>
#include <ostream>
#include <vector>

#include "atomic_file.h"
#include "polytope_faces.h"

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
    for (int p = 0; p < c.part_count; ++p) {
      const CellView<D> part = c.part(p);
      const PolytopeFaces outline = polytope_faces<D>(part);
      for (int v : outline.vertex) {
        s << "v ";
        write_point<D>(s, part.vertex[v]);
        s << '\n';
      }
      for (int f = 0; f < outline.face_count(); ++f) {
        s << 'f';
        for (int k = outline.first[f]; k < outline.first[f + 1]; ++k) s << ' ' << base + outline.corner[k];
        s << '\n';
      }
      base += long(outline.vertex.size());
    }
  }
  file.commit();
}

template <int D>
void write_off(const std::string& path, const PowerDiagram<D>& diagram) {
  std::vector<PolytopeFaces> outlines;  // every part of every non-empty cell, in order
  std::vector<const Vec<D>*> part_vertices;
  long vertices = 0, faces = 0;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> c = diagram.cell(i);
    if (c.empty) continue;
    for (int p = 0; p < c.part_count; ++p) {
      outlines.push_back(polytope_faces<D>(c.part(p)));
      part_vertices.push_back(c.part(p).vertex);
      vertices += long(outlines.back().vertex.size());
      faces += outlines.back().face_count();
    }
  }
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "OFF\n" << vertices << ' ' << faces << " 0\n";
  for (std::size_t k = 0; k < outlines.size(); ++k)
    for (int v : outlines[k].vertex) {
      write_point<D>(s, part_vertices[k][v]);
      s << '\n';
    }
  long base = 0;
  for (const PolytopeFaces& outline : outlines) {
    for (int f = 0; f < outline.face_count(); ++f) {
      s << outline.face_size(f);
      for (int k = outline.first[f]; k < outline.first[f + 1]; ++k) s << ' ' << base + outline.corner[k];
      s << '\n';
    }
    base += long(outline.vertex.size());
  }
  file.commit();
}

template void write_obj<2>(const std::string&, const PowerDiagram<2>&);
template void write_obj<3>(const std::string&, const PowerDiagram<3>&);
template void write_off<2>(const std::string&, const PowerDiagram<2>&);
template void write_off<3>(const std::string&, const PowerDiagram<3>&);

}  // namespace opd::app
