#include "opd/mesh_writers.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <limits>
#include <numeric>
#include <ostream>

#include "mesh_support.h"
#include "opd/atomic_file.h"

namespace opd {
namespace {

constexpr int kVtkLine = 3, kVtkPolygon = 7, kVtkPolyhedron = 42;

// A double as `o << v` writes it (printf's %.*g with the stream's precision),
// through std::to_chars: the same text, several times faster than the stream's
// locale-aware path, which dominated the writing of large meshes.
struct Num {
  double v;
};
std::ostream& operator<<(std::ostream& o, Num x) {
  char text[64];
  const std::to_chars_result r =
      std::to_chars(text, text + sizeof text, x.v, std::chars_format::general, int(o.precision()));
  return o.write(text, r.ptr - text);
}
template <class Int>
void put_integer(std::ostream& o, Int v) {
  char text[24];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  o.write(text, r.ptr - text);
}

// VTK's ASCII reader takes nan but not "-nan".
void put(std::ostream& o, double v) {
  if (v != v)
    o << "nan";
  else
    o << Num{v};
}
void put(std::ostream& o, std::int64_t v) { put_integer(o, v); }
void put(std::ostream& o, int v) { put_integer(o, v); }

template <class T>
void data_array(std::ostream& s, const char* type, const std::string& name, int components, const std::vector<T>& values) {
  s << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\"";
  if (components > 1) s << " NumberOfComponents=\"" << components << "\"";
  s << " format=\"ascii\">\n";
  int column = 0;
  for (const T& v : values) {
    s << (column == 0 ? "          " : " ");
    put(s, v);
    if (++column == 12) {
      s << '\n';
      column = 0;
    }
  }
  if (column) s << '\n';
  s << "        </DataArray>\n";
}

template <int D>
std::vector<double> xyz(const std::vector<Vec<D>>& p) {
  std::vector<double> out;
  out.reserve(3 * p.size());
  for (const Vec<D>& x : p) {
    out.push_back(x[0]);
    out.push_back(x[1]);
    out.push_back(D == 3 ? x[D - 1] : 0.0);
  }
  return out;
}

// The cell order of the VTU files: by node count, stable.
template <int D>
std::vector<int> vtu_order(const PolytopalMesh<D>& mesh) {
  std::vector<int> order(mesh.cell_count());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return mesh.cell_node_start[a + 1] - mesh.cell_node_start[a] < mesh.cell_node_start[b + 1] - mesh.cell_node_start[b];
    });
  return order;
}

struct VtuCells {
  std::vector<std::int64_t> connectivity, offsets, faces, face_offsets;
  std::vector<int> types;
};

void vtu_header(std::ostream& s, std::size_t points, std::size_t cells) {
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    << "  <UnstructuredGrid>\n"
    << "    <Piece NumberOfPoints=\"" << points << "\" NumberOfCells=\"" << cells << "\">\n";
}

void vtu_cells(std::ostream& s, const std::vector<double>& points, const VtuCells& c, bool polyhedra) {
  s << "      <Points>\n";
  data_array(s, "Float64", "Points", 3, points);
  s << "      </Points>\n      <Cells>\n";
  data_array(s, "Int64", "connectivity", 1, c.connectivity);
  data_array(s, "Int64", "offsets", 1, c.offsets);
  data_array(s, "UInt8", "types", 1, c.types);
  if (polyhedra) {
    data_array(s, "Int64", "faces", 1, c.faces);
    data_array(s, "Int64", "faceoffsets", 1, c.face_offsets);
  }
  s << "      </Cells>\n";
}

void vtu_footer(std::ostream& s) { s << "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n"; }

// Cells of `mesh` in `order`, their nodes renumbered by `point_of` (cell, node) -> point.
template <int D, class PointOf>
VtuCells make_cells(const PolytopalMesh<D>& mesh, const std::vector<int>& order, PointOf point_of) {
  VtuCells c;
  std::vector<int> v;
  for (int cell : order) {
    for (int k = mesh.cell_node_start[cell]; k < mesh.cell_node_start[cell + 1]; ++k)
      c.connectivity.push_back(point_of(cell, mesh.cell_node[k]));
    c.offsets.push_back(std::int64_t(c.connectivity.size()));
    c.types.push_back(D == 2 ? kVtkPolygon : kVtkPolyhedron);
    if (D == 3) {
      c.faces.push_back(mesh.cell_face_start[cell + 1] - mesh.cell_face_start[cell]);
      for (int k = mesh.cell_face_start[cell]; k < mesh.cell_face_start[cell + 1]; ++k) {
        oriented_face<D>(mesh, mesh.cell_face[k], v);
        c.faces.push_back(std::int64_t(v.size()));
        for (int node : v) c.faces.push_back(point_of(cell, node));
      }
      c.face_offsets.push_back(std::int64_t(c.faces.size()));
    }
  }
  return c;
}

}  // namespace

template <int D>
void write_cells_vtu(const std::string& path, const PolytopalMesh<D>& mesh, const std::vector<SiteField>& fields) {
  const std::vector<int> order = vtu_order(mesh);
  const VtuCells cells = make_cells(mesh, order, [](int, int node) { return node; });
  AtomicFile file(path);
  std::ostream& s = file.stream();
  vtu_header(s, mesh.node.size(), order.size());
  vtu_cells(s, xyz<D>(mesh.node), cells, D == 3);
  s << "      <CellData Scalars=\"site_id\">\n";
  std::vector<int> site;
  std::vector<double> measure;
  for (int c : order) {
    site.push_back(mesh.cell_site[c]);
    measure.push_back(mesh.cell_measure[c]);
  }
  data_array(s, "Int32", "site_id", 1, site);
  data_array(s, "Float64", D == 2 ? "area" : "volume", 1, measure);
  std::vector<double> values;
  for (const SiteField& field : fields) {
    values.clear();
    for (int c : order)
      for (int k = 0; k < field.components; ++k) values.push_back(field.values[std::size_t(mesh.cell_site[c]) * field.components + k]);
    data_array(s, "Float64", field.name, field.components, values);
  }
  s << "      </CellData>\n";
  vtu_footer(s);
  file.commit();
}

template <int D>
void write_fit_vtu(const std::string& path, const PolytopalMesh<D>& mesh, const std::vector<LinearFit<D>>& fit) {
  const std::vector<int> order = vtu_order(mesh);
  // Point of (cell, node): the cell's copies come one after the other, in the cell's node order.
  std::vector<int> first(mesh.cell_count());
  std::vector<Vec<D>> points;
  std::vector<double> value;
  for (int c : order) {
    first[c] = int(points.size());
    for (int k = mesh.cell_node_start[c]; k < mesh.cell_node_start[c + 1]; ++k) {
      const Vec<D>& x = mesh.node[mesh.cell_node[k]];
      points.push_back(x);
      value.push_back(fit[mesh.cell_site[c]](x));
    }
  }
  const VtuCells cells = make_cells(mesh, order, [&](int cell, int node) {
    const int* begin = &mesh.cell_node[mesh.cell_node_start[cell]];
    const int count = mesh.cell_node_start[cell + 1] - mesh.cell_node_start[cell];
    int k = 0;
    if (D == 3)
      k = int(std::lower_bound(begin, begin + count, node) - begin);  // 3D cell nodes are ascending
    else
      while (k < count && begin[k] != node) ++k;
    return first[cell] + k;
  });
  AtomicFile file(path);
  std::ostream& s = file.stream();
  vtu_header(s, points.size(), order.size());
  vtu_cells(s, xyz<D>(points), cells, D == 3);
  s << "      <PointData Scalars=\"fit\">\n";
  data_array(s, "Float64", "fit", 1, value);
  s << "      </PointData>\n      <CellData Scalars=\"site_id\">\n";
  std::vector<int> site;
  for (int c : order) site.push_back(mesh.cell_site[c]);
  data_array(s, "Int32", "site_id", 1, site);
  s << "      </CellData>\n";
  vtu_footer(s);
  file.commit();
}

template <int D>
void write_boundary_vtu(const std::string& path, const PolytopalMesh<D>& mesh) {
  VtuCells cells;
  std::vector<int> tag, id, group, site;
  for (int f = 0; f < mesh.face_count(); ++f) {
    if (!mesh.is_boundary(f)) continue;
    for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k) cells.connectivity.push_back(mesh.face_node[k]);
    cells.offsets.push_back(std::int64_t(cells.connectivity.size()));
    cells.types.push_back(D == 2 ? kVtkLine : kVtkPolygon);
    const BoundaryTag& t = mesh.face_tag[f];
    tag.push_back(t.group >= 0 ? t.group : t.id);
    id.push_back(t.id);
    group.push_back(t.group);
    site.push_back(mesh.cell_site[mesh.face_cell[f][0]]);
  }
  AtomicFile file(path);
  std::ostream& s = file.stream();
  vtu_header(s, mesh.node.size(), tag.size());
  vtu_cells(s, xyz<D>(mesh.node), cells, false);
  s << "      <CellData Scalars=\"tag\">\n";
  data_array(s, "Int32", "tag", 1, tag);
  data_array(s, "Int32", "face_id", 1, id);
  data_array(s, "Int32", "group", 1, group);
  data_array(s, "Int32", "site_id", 1, site);
  s << "      </CellData>\n";
  vtu_footer(s);
  file.commit();
}

template <int D>
void write_mesh_off(const std::string& path, const PolytopalMesh<D>& mesh) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  const int faces = D == 2 ? mesh.cell_count() : mesh.face_count();
  s << "OFF\n" << mesh.node_count() << ' ' << faces << " 0\n";
  for (const Vec<D>& x : mesh.node) s << Num{x[0]} << ' ' << Num{x[1]} << ' ' << Num{D == 3 ? x[D - 1] : 0.0} << '\n';
  if constexpr (D == 2) {
    for (int c = 0; c < mesh.cell_count(); ++c) {
      s << mesh.cell_node_start[c + 1] - mesh.cell_node_start[c];
      for (int k = mesh.cell_node_start[c]; k < mesh.cell_node_start[c + 1]; ++k) s << ' ' << mesh.cell_node[k];
      s << '\n';
    }
  } else {
    for (int f = 0; f < mesh.face_count(); ++f) {
      s << mesh.face_start[f + 1] - mesh.face_start[f];
      for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k) s << ' ' << mesh.face_node[k];
      s << '\n';
    }
  }
  file.commit();
}

template <int D>
void write_mesh_obj(const std::string& path, const PolytopalMesh<D>& mesh) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "# opd polytopal mesh: " << mesh.node_count() << " vertices, " << mesh.cell_count() << " cells\n";
  for (const Vec<D>& x : mesh.node) s << "v " << Num{x[0]} << ' ' << Num{x[1]} << ' ' << Num{D == 3 ? x[D - 1] : 0.0} << '\n';
  if constexpr (D == 2) {
    for (int c = 0; c < mesh.cell_count(); ++c) {
      s << "g site_" << mesh.cell_site[c] << "\nf";
      for (int k = mesh.cell_node_start[c]; k < mesh.cell_node_start[c + 1]; ++k) s << ' ' << mesh.cell_node[k] + 1;
      s << '\n';
    }
  } else {
    for (int boundary = 0; boundary < 2; ++boundary) {
      s << (boundary ? "g boundary\n" : "g interior\n");
      for (int f = 0; f < mesh.face_count(); ++f) {
        if (mesh.is_boundary(f) != bool(boundary)) continue;
        s << 'f';
        for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k) s << ' ' << mesh.face_node[k] + 1;
        s << '\n';
      }
    }
  }
  file.commit();
}

void write_polygon_mesh_text(const std::string& path, const PolytopalMesh<2>& mesh) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "# opd polygonal mesh (docs/mesh.md): 1-based indices\n";
  s << "nodes " << mesh.node_count() << '\n';
  for (const Vec2& x : mesh.node) s << Num{x[0]} << ' ' << Num{x[1]} << '\n';
  s << "elements " << mesh.cell_count() << '\n';
  for (int c = 0; c < mesh.cell_count(); ++c) {
    s << mesh.cell_node_start[c + 1] - mesh.cell_node_start[c];
    for (int k = mesh.cell_node_start[c]; k < mesh.cell_node_start[c + 1]; ++k) s << ' ' << mesh.cell_node[k] + 1;
    s << '\n';
  }
  s << "element_sites " << mesh.cell_count() << '\n';
  for (int c = 0; c < mesh.cell_count(); ++c) s << mesh.cell_site[c] << '\n';
  int boundary = 0;
  for (int f = 0; f < mesh.face_count(); ++f) boundary += mesh.is_boundary(f);
  s << "boundary " << boundary << '\n';
  for (int f = 0; f < mesh.face_count(); ++f) {
    if (!mesh.is_boundary(f)) continue;
    const int* v = &mesh.face_node[mesh.face_start[f]];
    s << v[0] + 1 << ' ' << v[1] + 1 << ' ' << mesh.face_cell[f][0] + 1 << ' ' << mesh.face_tag[f].id << ' '
      << mesh.face_tag[f].group << '\n';
  }
  file.commit();
}

void write_polyhedral_mesh_text(const std::string& path, const PolytopalMesh<3>& mesh) {
  AtomicFile file(path);
  std::ostream& s = file.stream();
  s.precision(std::numeric_limits<double>::max_digits10);
  s << "# opd polyhedral mesh (docs/mesh.md): 1-based indices\n";
  s << "nodes " << mesh.node_count() << '\n';
  for (const Vec3& x : mesh.node) s << Num{x[0]} << ' ' << Num{x[1]} << ' ' << Num{x[2]} << '\n';
  s << "faces " << mesh.face_count() << '\n';
  for (int f = 0; f < mesh.face_count(); ++f) {
    s << mesh.face_start[f + 1] - mesh.face_start[f];
    for (int k = mesh.face_start[f]; k < mesh.face_start[f + 1]; ++k) s << ' ' << mesh.face_node[k] + 1;
    s << '\n';
  }
  s << "cells " << mesh.cell_count() << '\n';
  for (int c = 0; c < mesh.cell_count(); ++c) {
    s << mesh.cell_face_start[c + 1] - mesh.cell_face_start[c];
    for (int k = mesh.cell_face_start[c]; k < mesh.cell_face_start[c + 1]; ++k) {
      const int f = mesh.cell_face[k];
      s << ' ' << (f >= 0 ? f + 1 : -(~f + 1));
    }
    s << '\n';
  }
  s << "cell_sites " << mesh.cell_count() << '\n';
  for (int c = 0; c < mesh.cell_count(); ++c) s << mesh.cell_site[c] << '\n';
  int boundary = 0;
  for (int f = 0; f < mesh.face_count(); ++f) boundary += mesh.is_boundary(f);
  s << "boundary " << boundary << '\n';
  for (int f = 0; f < mesh.face_count(); ++f)
    if (mesh.is_boundary(f)) s << f + 1 << ' ' << mesh.face_tag[f].id << ' ' << mesh.face_tag[f].group << '\n';
  file.commit();
}

template void write_cells_vtu<2>(const std::string&, const PolytopalMesh<2>&, const std::vector<SiteField>&);
template void write_cells_vtu<3>(const std::string&, const PolytopalMesh<3>&, const std::vector<SiteField>&);
template void write_fit_vtu<2>(const std::string&, const PolytopalMesh<2>&, const std::vector<LinearFit<2>>&);
template void write_fit_vtu<3>(const std::string&, const PolytopalMesh<3>&, const std::vector<LinearFit<3>>&);
template void write_boundary_vtu<2>(const std::string&, const PolytopalMesh<2>&);
template void write_boundary_vtu<3>(const std::string&, const PolytopalMesh<3>&);
template void write_mesh_off<2>(const std::string&, const PolytopalMesh<2>&);
template void write_mesh_off<3>(const std::string&, const PolytopalMesh<3>&);
template void write_mesh_obj<2>(const std::string&, const PolytopalMesh<2>&);
template void write_mesh_obj<3>(const std::string&, const PolytopalMesh<3>&);

}  // namespace opd
