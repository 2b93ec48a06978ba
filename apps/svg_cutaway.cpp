#include "svg_cutaway.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <vector>

#include "atomic_file.h"
#include "colormap.h"
#include "svg_canvas.h"

namespace opd::app {
namespace {

// Orthonormal view frame: right, up, toward the viewer. The viewer looks from
// +x (the side a cut along x opens), a little from -y, and from above.
struct View {
  Vec3 right, up, toward;
  View() {
    toward = Vec3(1.0, -0.75, 0.6).normalized();
    right = Vec3(0, 0, 1).cross(toward).normalized();
    up = toward.cross(right);
  }
};

struct Face {
  double depth;  // along `toward`: larger is nearer
  int cell, part, facet;  // facet of part `part` of the cell (geometry is per part)
  double shade;
};

}  // namespace

void write_solid_svg(const std::string& path, const PowerDiagram<3>& diagram, const Eigen::VectorXd& cell_error,
                     const Box<3>& box, const SolidPicture& picture) {
  const View view;
  const Vec3 light = (0.35 * view.right + 0.6 * view.up + view.toward).normalized();
  const int n = diagram.size();
  std::vector<char> drawn(n, 0);
  for (int i = 0; i < n; ++i) {
    const CellView<3> c = diagram.cell(i);
    drawn[i] = !c.empty && (!picture.cutaway || c.centroid[picture.cut_axis] <= picture.cut_at);
  }

  ColourScale scale;
  scale.log = true;
  scale.hi = 0;
  scale.lo = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i)
    if (drawn[i] && cell_error[i] > 0) {
      scale.hi = std::max(scale.hi, cell_error[i]);
      scale.lo = std::min(scale.lo, cell_error[i]);
    }
  if (!(scale.hi > 0)) scale = ColourScale{0, 1, false};
  else scale.lo = std::max(scale.lo, scale.hi * 1e-8);

  std::vector<Face> faces;
  for (int i = 0; i < n; ++i) {
    if (!drawn[i]) continue;
    const CellView<3> cell = diagram.cell(i);
    for (int part = 0; part < cell.part_count; ++part) {
      const CellView<3> c = cell.part(part);
      for (int f = 0; f < c.facet_count; ++f) {
        const Facet& facet = c.facet[f];
        if (facet.neighbor == kInteriorFace) continue;  // between two parts of this cell
        if (facet.neighbor >= 0 && facet.neighbor < n && drawn[facet.neighbor]) continue;  // inside the drawn set
        // Newell's normal of the (counter-clockwise from outside) loop: outward.
        Vec3 normal = Vec3::Zero(), centre = Vec3::Zero();
        for (int k = 0; k < facet.size; ++k) {
          const Vec3& p = c.vertex[c.loop[facet.first + k]];
          const Vec3& q = c.vertex[c.loop[facet.first + (k + 1) % facet.size]];
          normal += p.cross(q);
          centre += p;
        }
        const double length = normal.norm();
        if (!(length > 0)) continue;
        normal /= length;
        if (normal.dot(view.toward) <= 0) continue;  // turned away
        centre /= facet.size;
        faces.push_back(Face{centre.dot(view.toward), i, part, f, 0.3 + 0.7 * std::max(0.0, normal.dot(light))});
      }
    }
  }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) {
    if (a.depth != b.depth) return a.depth < b.depth;
    if (a.cell != b.cell) return a.cell < b.cell;
    return a.part != b.part ? a.part < b.part : a.facet < b.facet;
  });

  // Screen extent of the whole mesh (every cell, drawn or not: the cutaway and
  // the exterior view share one frame), or of the box if there is no cell.
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  auto extend = [&](const Vec3& p) {
    x_lo = std::min(x_lo, p.dot(view.right));
    x_hi = std::max(x_hi, p.dot(view.right));
    y_lo = std::min(y_lo, p.dot(view.up));
    y_hi = std::max(y_hi, p.dot(view.up));
  };
  for (int i = 0; i < n; ++i) {
    const CellView<3> c = diagram.cell(i);
    if (!c.empty)
      for (int v = 0; v < c.vertex_count; ++v) extend(c.vertex[v]);
  }
  if (!(x_hi > x_lo) || !(y_hi > y_lo))
    for (int corner = 0; corner < 8; ++corner)
      extend(Vec3(corner & 1 ? box.hi[0] : box.lo[0], corner & 2 ? box.hi[1] : box.lo[1],
                  corner & 4 ? box.hi[2] : box.lo[2]));
  const double margin = 16, side = 600, bar_space = 130, caption_space = 28;
  const double pixels = side / std::max(x_hi - x_lo, y_hi - y_lo);
  const double width = (x_hi - x_lo) * pixels, height = (y_hi - y_lo) * pixels;
  auto sx = [&](const Vec3& p) { return margin + (p.dot(view.right) - x_lo) * pixels; };
  auto sy = [&](const Vec3& p) { return margin + (y_hi - p.dot(view.up)) * pixels; };

  AtomicFile file(path);
  std::ostream& s = file.stream();
  svg_begin(s, 2 * margin + width + bar_space, 2 * margin + height + caption_space);
  s << "<g stroke=\"#1a1a1a\" stroke-width=\"0.3\" stroke-linejoin=\"round\">\n";
  for (const Face& face : faces) {
    const CellView<3> c = diagram.cell(face.cell).part(face.part);
    const Facet& facet = c.facet[face.facet];
    s << "<polygon points=\"";
    for (int k = 0; k < facet.size; ++k) {
      const Vec3& p = c.vertex[c.loop[facet.first + k]];
      s << (k ? " " : "") << px(sx(p)) << ',' << px(sy(p));
    }
    s << "\" fill=\"" << hex(scaled(viridis(scale(cell_error[face.cell])), face.shade)) << "\"/>\n";
  }
  s << "</g>\n";
  svg_colour_bar(s, margin + width + 24, margin + 20, std::min(height - 20, 400.0), scale, "cell error E_i", "bar");
  svg_text(s, margin, margin + height + 20, picture.caption, 13);
  svg_end(s);
  file.commit();
}

}  // namespace opd::app
