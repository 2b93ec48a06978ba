#include "vtu_writer.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <ostream>

#include "atomic_file.h"
#include "polytope_faces.h"

namespace opd::app {
namespace {

constexpr int kVtkPolygon = 7, kVtkPolyhedron = 42;

template <class Range, class Write>
void data_array(std::ostream& s, const char* type, const std::string& name, int components, const Range& values,
                Write write) {
  s << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\"";
  if (components > 1) s << " NumberOfComponents=\"" << components << "\"";
  s << " format=\"ascii\">\n";
  int column = 0;
  for (const auto& v : values) {
    s << (column == 0 ? "          " : " ");
    write(s, v);
    if (++column == 12) {
      s << '\n';
      column = 0;
    }
  }
  if (column) s << '\n';
  s << "        </DataArray>\n";
}

}  // namespace

template <int D>
void write_vtu(const std::string& path, const PowerDiagram<D>& diagram, const std::vector<CellField>& fields) {
  std::vector<int> cells, parts;  // per written VTK cell: its site and its part
  std::vector<double> part_measure;
  std::vector<double> points;  // x, y, z per point
  std::vector<std::int64_t> connectivity, offsets, faces, face_offsets;
  std::vector<int> types;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<D> cell = diagram.cell(i);
    if (cell.empty) continue;
    for (int p = 0; p < std::max(cell.part_count, 1); ++p) {
      const CellView<D> c = cell.part(p);
      cells.push_back(i);
      parts.push_back(p);
      part_measure.push_back(c.measure);
      const PolytopeFaces outline = polytope_faces<D>(c);
      const std::int64_t base = std::int64_t(points.size() / 3);
      // A polygon's points are its corners in order; a polyhedron's, its vertices.
      for (int v : outline.vertex) {
        points.push_back(c.vertex[v][0]);
        points.push_back(c.vertex[v][1]);
        points.push_back(D == 3 ? c.vertex[v][D - 1] : 0.0);
      }
      if constexpr (D == 2) {
        for (int k = 0; k < outline.face_size(0); ++k) connectivity.push_back(base + outline.corner[k]);
      } else {
        for (std::size_t v = 0; v < outline.vertex.size(); ++v) connectivity.push_back(base + std::int64_t(v));
      }
      offsets.push_back(std::int64_t(connectivity.size()));
      types.push_back(D == 2 ? kVtkPolygon : kVtkPolyhedron);
      if constexpr (D == 3) {
        faces.push_back(outline.face_count());
        for (int f = 0; f < outline.face_count(); ++f) {
          faces.push_back(outline.face_size(f));
          for (int k = outline.first[f]; k < outline.first[f + 1]; ++k) faces.push_back(base + outline.corner[k]);
        }
        face_offsets.push_back(std::int64_t(faces.size()));  // VTK: one past the cell's last entry
      }
    }
  }

  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  auto integer = [](std::ostream& o, std::int64_t v) { o << v; };
  auto real = [](std::ostream& o, double v) { o << v; };
  s << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    << "  <UnstructuredGrid>\n"
    << "    <Piece NumberOfPoints=\"" << points.size() / 3 << "\" NumberOfCells=\"" << cells.size() << "\">\n"
    << "      <Points>\n";
  data_array(s, "Float64", "Points", 3, points, real);
  s << "      </Points>\n      <Cells>\n";
  data_array(s, "Int64", "connectivity", 1, connectivity, integer);
  data_array(s, "Int64", "offsets", 1, offsets, integer);
  data_array(s, "UInt8", "types", 1, types, integer);
  if (D == 3) {
    data_array(s, "Int64", "faces", 1, faces, integer);
    data_array(s, "Int64", "faceoffsets", 1, face_offsets, integer);
  }
  s << "      </Cells>\n      <CellData Scalars=\"site_id\">\n";
  data_array(s, "Int32", "site_id", 1, cells, integer);
  data_array(s, "Int32", "part", 1, parts, integer);
  data_array(s, "Float64", D == 2 ? "part_area" : "part_volume", 1, part_measure, real);
  std::vector<double> values(cells.size());
  for (const CellField& field : fields) {
    for (std::size_t k = 0; k < cells.size(); ++k) values[k] = field.values[cells[k]];
    // VTK's ASCII reader takes nan but not "-nan"; metrics of degenerate cells may be NaN.
    data_array(s, "Float64", field.name, 1, values, [](std::ostream& o, double v) {
      if (v != v)
        o << "nan";
      else
        o << v;
    });
  }
  s << "      </CellData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  file.commit();
}

template void write_vtu<2>(const std::string&, const PowerDiagram<2>&, const std::vector<CellField>&);
template void write_vtu<3>(const std::string&, const PowerDiagram<3>&, const std::vector<CellField>&);

}  // namespace opd::app
