#include "opd/nodal_data_reader.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "opd/parse_number.h"

namespace opd {

namespace {

bool data_file_has_suffix(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "\"" : ", \"") + n + "\"";
  return out.empty() ? "none" : out;
}

// ---- Gmsh $NodeData ----

// Tokens of a text with line numbers; a double-quoted string is one token
// (without its quotes).
struct LineTokens {
  std::vector<std::string> token;
  std::vector<int> line;
  std::size_t at = 0;
  std::string path;
  int last_line = 0;

  [[noreturn]] void fail(const std::string& what, int at_line = -1) const {
    const int l = at_line >= 0 ? at_line : at < line.size() ? line[at] : last_line;
    throw std::invalid_argument(path + ":" + std::to_string(l) + ": " + what);
  }
  bool done() const { return at >= token.size(); }
  int here() const { return at < line.size() ? line[at] : last_line; }
  const std::string& next(const char* what) {
    if (done()) fail(std::string("unexpected end of file (truncated?) while reading ") + what);
    return token[at++];
  }
  long integer(const char* what) {
    const int l = here();
    const std::string& t = next(what);
    const std::optional<long> v = parse_long(t);
    if (!v) fail("expected an integer (" + std::string(what) + "), got \"" + t + "\"", l);
    return *v;
  }
  double real(const char* what) {
    const int l = here();
    const std::string& t = next(what);
    const std::optional<double> v = parse_finite_double(t);
    if (!v) fail("expected a finite number (" + std::string(what) + "), got \"" + t + "\"", l);
    return *v;
  }
};

LineTokens tokenize(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the data file");
  LineTokens t;
  t.path = path;
  std::string text;
  int n = 0;
  while (std::getline(in, text)) {
    ++n;
    std::size_t i = 0;
    while (i < text.size()) {
      if (std::isspace(static_cast<unsigned char>(text[i]))) {
        ++i;
      } else if (text[i] == '"') {
        const std::size_t end = text.find('"', i + 1);
        if (end == std::string::npos) t.fail("unterminated string", n);
        t.token.push_back(text.substr(i + 1, end - i - 1));
        t.line.push_back(n);
        i = end + 1;
      } else {
        std::size_t end = i;
        while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
        t.token.push_back(text.substr(i, end - i));
        t.line.push_back(n);
        i = end;
      }
    }
  }
  t.last_line = n;
  return t;
}

NodalData read_gmsh_data(const std::string& path, const std::string& wanted) {
  NodalData out;
  out.mesh = read_mesh_file(path);  // the mesh, with every check of the mesh reader
  std::unordered_map<long, int> index;
  for (int k = 0; k < int(out.mesh.point_id.size()); ++k) index.emplace(out.mesh.point_id[k], k);
  LineTokens t = tokenize(path);
  std::vector<std::string> names;
  bool found = false;
  while (!t.done()) {
    if (t.next("a section") != "$NodeData") continue;
    const int section_line = t.line[t.at - 1];
    const long strings = t.integer("the number of string tags");
    if (strings < 0) t.fail("negative number of string tags");
    std::string name;
    for (long k = 0; k < strings; ++k) {
      const std::string& s = t.next("a string tag");
      if (k == 0) name = s;
    }
    const long reals = t.integer("the number of real tags");
    if (reals < 0) t.fail("negative number of real tags");
    for (long k = 0; k < reals; ++k) t.real("a real tag");
    const long integers = t.integer("the number of integer tags");
    if (integers < 3) t.fail("$NodeData needs 3 integer tags (time step, components, node count), got " + std::to_string(integers));
    long tags[3] = {0, 0, 0};
    for (long k = 0; k < integers; ++k) {
      const long v = t.integer("an integer tag");
      if (k < 3) tags[k] = v;
    }
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    const bool take = !found && (wanted.empty() || name == wanted);
    const long components = tags[1], count = tags[2];
    if (take && components != 1)
      t.fail("$NodeData \"" + name + "\" has " + std::to_string(components) + " components; only scalar data (1) can be a field",
             section_line);
    if (count < 0 || components < 1) t.fail("bad $NodeData counts", section_line);
    std::vector<double> values;
    std::vector<char> seen;
    if (take) {
      if (count != long(out.mesh.points.size()))
        t.fail("$NodeData \"" + name + "\" has values at " + std::to_string(count) + " nodes, the mesh has " +
                   std::to_string(out.mesh.points.size()) + " (node count mismatch)",
               section_line);
      values.assign(out.mesh.points.size(), 0);
      seen.assign(out.mesh.points.size(), 0);
    }
    for (long k = 0; k < count; ++k) {
      const int l = t.here();
      const long tag = t.integer("a node tag");
      for (long c = 0; c < components; ++c) {
        const double v = t.real("a node value");
        if (!take) continue;
        const auto it = index.find(tag);
        if (it == index.end()) t.fail("$NodeData \"" + name + "\": node " + std::to_string(tag) + " is not in the mesh", l);
        if (seen[it->second]) t.fail("$NodeData \"" + name + "\": node " + std::to_string(tag) + " has two values", l);
        seen[it->second] = 1;
        values[it->second] = v;
      }
    }
    const int end_line = t.here();
    if (t.next("$EndNodeData") != "$EndNodeData") t.fail("expected $EndNodeData (more values than announced?)", end_line);
    if (take) {
      out.values = std::move(values);
      out.name = name;
      found = true;
    }
  }
  if (!found)
    throw std::invalid_argument(path + ": " +
                                (wanted.empty() ? std::string("no $NodeData section") : "no $NodeData named \"" + wanted + "\"") +
                                " (the file has: " + quoted_list(names) + ")");
  if (wanted.empty() && names.size() > 1)
    throw std::invalid_argument(path + ": several $NodeData names (" + quoted_list(names) +
                                "): choose one with field:" + path + ":NAME");
  return out;
}

// ---- VTU (ASCII) ----

struct XmlTag {
  std::string name;  // "DataArray", "/DataArray", ...
  std::map<std::string, std::string> attribute;
  std::size_t end = 0;  // just past '>'
};

std::optional<XmlTag> next_tag(const std::string& text, std::size_t& at) {
  while (true) {
    const std::size_t open = text.find('<', at);
    if (open == std::string::npos) return std::nullopt;
    if (text.compare(open, 4, "<!--") == 0) {
      const std::size_t close = text.find("-->", open);
      if (close == std::string::npos) return std::nullopt;
      at = close + 3;
      continue;
    }
    const std::size_t close = text.find('>', open);
    if (close == std::string::npos) return std::nullopt;
    XmlTag tag;
    std::size_t i = open + 1;
    while (i < close && !std::isspace(static_cast<unsigned char>(text[i])) && text[i] != '/' && text[i] != '>') ++i;
    if (i == open + 1 && text[i] == '/') {
      ++i;
      while (i < close && !std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    }
    tag.name = text.substr(open + 1, i - open - 1);
    while (i < close) {
      while (i < close && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == '/')) ++i;
      const std::size_t eq = text.find('=', i);
      if (eq == std::string::npos || eq > close) break;
      std::string key = text.substr(i, eq - i);
      while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
      std::size_t q = eq + 1;
      while (q < close && std::isspace(static_cast<unsigned char>(text[q]))) ++q;
      if (q >= close || (text[q] != '"' && text[q] != '\'')) break;
      const std::size_t qe = text.find(text[q], q + 1);
      if (qe == std::string::npos || qe > close) break;
      tag.attribute[key] = text.substr(q + 1, qe - q - 1);
      i = qe + 1;
    }
    tag.end = close + 1;
    at = close + 1;
    return tag;
  }
}

std::vector<double> numbers(const std::string& path, const std::string& what, const std::string& text) {
  std::vector<double> out;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= text.size()) break;
    std::size_t end = i;
    while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
    const std::optional<double> v = parse_finite_double(std::string_view(text).substr(i, end - i));
    if (!v) throw std::invalid_argument(path + ": " + what + ": \"" + text.substr(i, end - i) + "\" is not a finite number");
    out.push_back(*v);
    i = end;
  }
  return out;
}

NodalData read_vtu_data(const std::string& path, const std::string& wanted) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot open the data file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  auto fail = [&](const std::string& why) -> void { throw std::invalid_argument(path + ": " + why); };
  std::size_t at = 0;
  std::string section;  // Points, Cells, PointData, CellData
  long n_points = -1, n_cells = -1;
  std::vector<double> points, connectivity, offsets, types, values;
  std::vector<std::string> names;
  bool found = false, grid = false;
  while (auto tag = next_tag(text, at)) {
    const std::string& n = tag->name;
    if (n == "VTKFile") {
      if (tag->attribute.count("type") && tag->attribute["type"] != "UnstructuredGrid")
        fail("a VTK " + tag->attribute["type"] + " file, not an UnstructuredGrid");
      grid = true;
    } else if (n == "Piece") {
      if (n_points >= 0) fail("several Pieces are not supported");
      const std::optional<long> p = parse_long(tag->attribute["NumberOfPoints"]);
      const std::optional<long> c = parse_long(tag->attribute["NumberOfCells"]);
      if (!p || !c || *p < 0 || *c < 0) fail("a Piece without valid NumberOfPoints / NumberOfCells");
      n_points = *p;
      n_cells = *c;
    } else if (n == "Points" || n == "Cells" || n == "PointData" || n == "CellData") {
      section = n;
    } else if (n == "/Points" || n == "/Cells" || n == "/PointData" || n == "/CellData") {
      section.clear();
    } else if (n == "DataArray") {
      const std::string name = tag->attribute.count("Name") ? tag->attribute["Name"] : "";
      const std::string format = tag->attribute.count("format") ? tag->attribute["format"] : "ascii";
      const std::size_t close = text.find("</DataArray>", tag->end);
      if (close == std::string::npos) fail("truncated file: a DataArray has no </DataArray>");
      at = close + 12;
      const bool wanted_array = section == "PointData" && !found && (wanted.empty() || name == wanted);
      if (section == "PointData" && std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
      const bool needed = section == "Points" || section == "Cells" || wanted_array;
      if (!needed) continue;
      if (format != "ascii")
        fail("DataArray \"" + name + "\" is in format \"" + format + "\"; only ASCII VTU is supported (e.g. meshio: binary=False)");
      std::vector<double> v = numbers(path, "DataArray \"" + name + "\"", text.substr(tag->end, close - tag->end));
      if (section == "Points") {
        points = std::move(v);
      } else if (section == "Cells") {
        if (name == "connectivity") connectivity = std::move(v);
        else if (name == "offsets") offsets = std::move(v);
        else if (name == "types") types = std::move(v);
      } else {
        const std::string comps = tag->attribute.count("NumberOfComponents") ? tag->attribute["NumberOfComponents"] : "1";
        if (comps != "1")
          fail("PointData \"" + name + "\" has " + comps + " components; only scalar data (1) can be a field");
        values = std::move(v);
        found = true;
        if (wanted.empty() && names.size() > 1) break;
        if (!wanted.empty()) names.assign(1, name);
      }
    }
  }
  if (!grid || n_points < 0) fail("not a VTK UnstructuredGrid file (no <VTKFile type=\"UnstructuredGrid\"> with a <Piece>)");
  if (!found)
    fail((wanted.empty() ? std::string("no PointData array") : "no PointData named \"" + wanted + "\"") +
         " (the file has: " + quoted_list(names) + ")");
  // Names seen after the chosen one.
  while (auto tag = next_tag(text, at)) {
    if (tag->name == "PointData") section = "PointData";
    if (tag->name == "/PointData") section.clear();
    if (tag->name == "DataArray" && section == "PointData") {
      const std::string name = tag->attribute.count("Name") ? tag->attribute["Name"] : "";
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  if (wanted.empty() && names.size() > 1)
    fail("several PointData arrays (" + quoted_list(names) + "): choose one with field:" + path + ":NAME");
  if (long(points.size()) != 3 * n_points)
    fail("Points has " + std::to_string(points.size()) + " numbers, " + std::to_string(3 * n_points) + " expected for " +
         std::to_string(n_points) + " points");
  if (long(values.size()) != n_points)
    fail("PointData \"" + (wanted.empty() ? names[0] : wanted) + "\" has " + std::to_string(values.size()) +
         " values, the mesh has " + std::to_string(n_points) + " points (node count mismatch)");
  if (long(offsets.size()) != n_cells || long(types.size()) != n_cells)
    fail("Cells: " + std::to_string(offsets.size()) + " offsets and " + std::to_string(types.size()) + " types for " +
         std::to_string(n_cells) + " cells");
  NodalData out;
  out.name = wanted.empty() ? names[0] : wanted;
  out.values = std::move(values);
  for (long k = 0; k < n_points; ++k) out.mesh.points.push_back(Vec3(points[3 * k], points[3 * k + 1], points[3 * k + 2]));
  std::vector<std::array<int, 4>> triangles, tetrahedra;
  long begin = 0;
  for (long c = 0; c < n_cells; ++c) {
    const long end = long(offsets[c]);
    if (end < begin || end > long(connectivity.size())) fail("Cells: offset " + std::to_string(c + 1) + " is out of range");
    const int type = int(types[c]);
    const int per = type == 5 ? 3 : type == 10 ? 4 : -1;
    if (per > 0) {
      if (end - begin != per) fail("Cells: cell " + std::to_string(c + 1) + " of type " + std::to_string(type) + " has " + std::to_string(end - begin) + " nodes");
      std::array<int, 4> cell{0, 0, 0, 0};
      for (int v = 0; v < per; ++v) {
        const double id = connectivity[begin + v];
        if (id < 0 || id >= double(n_points) || id != std::floor(id))
          fail("Cells: cell " + std::to_string(c + 1) + " uses point " + std::to_string(id) + " of " + std::to_string(n_points));
        cell[v] = int(id);
      }
      (per == 3 ? triangles : tetrahedra).push_back(cell);
    }
    begin = end;
  }
  out.mesh.dimension = tetrahedra.empty() ? 2 : 3;
  out.mesh.cells = tetrahedra.empty() ? triangles : tetrahedra;
  if (out.mesh.cells.empty()) fail("no triangles (type 5) nor tetrahedra (type 10) in the mesh");
  out.mesh.point_file = path;
  out.mesh.cell_file.assign(1, path);
  return out;
}

}  // namespace

NodalData read_nodal_data(const std::string& path, const std::string& name) {
  if (data_file_has_suffix(path, ".msh")) return read_gmsh_data(path, name);
  if (data_file_has_suffix(path, ".vtu")) return read_vtu_data(path, name);
  throw std::invalid_argument(path + ": unknown data file format (expected .msh or .vtu)");
}

}  // namespace opd
