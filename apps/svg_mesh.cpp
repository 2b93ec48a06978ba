#include "svg_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>

#include "atomic_file.h"
#include "colormap.h"
#include "svg_canvas.h"

namespace opd::app {
namespace {

// The domain's bounding box mapped to pixels: the long side is 640 px, y up.
struct Frame {
  static constexpr double kMargin = 16, kLongSide = 640, kBarSpace = 130, kCaption = 28;
  double scale, x0, y1, width, height;
  explicit Frame(const Box<2>& box) {
    const Vec2 size = box.hi - box.lo;
    scale = kLongSide / std::max(size[0], size[1]);
    x0 = box.lo[0];
    y1 = box.hi[1];
    width = size[0] * scale;
    height = size[1] * scale;
  }
  double x(double v) const { return kMargin + (v - x0) * scale; }
  double y(double v) const { return kMargin + (y1 - v) * scale; }
  double svg_width() const { return 2 * kMargin + width + kBarSpace; }
  double svg_height() const { return 2 * kMargin + height + kCaption; }
};

// The cell's outline as a polygon, or as a path of its convex parts (non-convex
// domains): `fill` is the rest of the element's attributes.
void polygon_points(std::ostream& s, const Frame& frame, const CellView<2>& c) {
  if (c.part_count <= 1) {
    s << "<polygon points=\"";
    for (int v = 0; v < c.vertex_count; ++v)
      s << (v ? " " : "") << px(frame.x(c.vertex[v][0])) << ',' << px(frame.y(c.vertex[v][1]));
    s << '"';
    return;
  }
  s << "<path d=\"";
  for (int p = 0; p < c.part_count; ++p) {
    const CellView<2> part = c.part(p);
    for (int v = 0; v < part.vertex_count; ++v)
      s << (v ? " L" : "M") << px(frame.x(part.vertex[v][0])) << ',' << px(frame.y(part.vertex[v][1]));
    s << " Z";
  }
  s << '"';
}

void frame_end(std::ostream& s, const Frame& frame, const ColourScale& scale, const std::string& label,
               const std::string& caption) {
  svg_colour_bar(s, Frame::kMargin + frame.width + 24, Frame::kMargin + 20, std::min(frame.height - 20, 400.0), scale,
                 label, "bar");
  svg_text(s, Frame::kMargin, Frame::kMargin + frame.height + 20, caption, 13);
  svg_end(s);
}

// Cell edges for `cells` non-empty cells in the frame: at 900 px, 10,000
// cells (6.4 px apart in the 640 px frame) with 0.35 px dark edges and
// antialiasing were a moire. Edges thin in proportion below a mean spacing
// of 16 px and vanish below 8 px (about 6,400 cells in a square), where each cell is stroked in its own fill colour instead (no
// seams between cells). Returns the group's stroke attributes; `own_colour`
// says whether each polygon must set stroke to its fill.
std::string edge_stroke(const Frame& frame, int cells, double width, bool& own_colour) {
  const double spacing = std::sqrt(frame.width * frame.height / std::max(1, cells));
  own_colour = spacing < 8;
  if (own_colour) return "stroke-width=\"0.5\"";
  std::ostringstream text;
  text << "stroke=\"#1a1a1a\" stroke-width=\"" << (spacing < 16 ? width * spacing / 16 : width) << "\"";
  return text.str();
}

int non_empty(const PowerDiagram<2>& diagram) { return diagram.size() - diagram.n_empty(); }

}  // namespace

void write_error_svg(const std::string& path, const PowerDiagram<2>& diagram, const Points<2>& sites,
                     const Eigen::VectorXd& cell_error, const Box<2>& box, const MeshPicture& picture) {
  ColourScale scale;
  scale.log = true;
  scale.hi = 0;
  scale.lo = std::numeric_limits<double>::infinity();
  for (int i = 0; i < diagram.size(); ++i)
    if (!diagram.cell(i).empty && cell_error[i] > 0) {
      scale.hi = std::max(scale.hi, cell_error[i]);
      scale.lo = std::min(scale.lo, cell_error[i]);
    }
  if (!(scale.hi > 0)) scale = ColourScale{0, 1, false};  // every cell exact: one colour
  else scale.lo = std::max(scale.lo, scale.hi * 1e-8);

  const Frame frame(box);
  AtomicFile file(path);
  std::ostream& s = file.stream();
  svg_begin(s, frame.svg_width(), frame.svg_height());
  bool own_colour = false;
  s << "<g " << edge_stroke(frame, non_empty(diagram), 0.35, own_colour) << " stroke-linejoin=\"round\">\n";
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<2> c = diagram.cell(i);
    if (c.empty) continue;
    polygon_points(s, frame, c);
    const std::string colour = hex(viridis(scale(cell_error[i])));
    s << " fill=\"" << colour << "\"" << (own_colour ? " stroke=\"" + colour + "\"" : "") << "/>\n";
  }
  s << "</g>\n";
  if (picture.sites) {
    s << "<g fill=\"#d62728\">\n";
    for (int i = 0; i < sites.cols(); ++i)
      s << "<circle cx=\"" << px(frame.x(sites(0, i))) << "\" cy=\"" << px(frame.y(sites(1, i)))
        << "\" r=\"1.3\"/>\n";
    s << "</g>\n";
  }
  frame_end(s, frame, scale, "cell error E_i", picture.caption);
  file.commit();
}

void write_fitted_svg(const std::string& path, const PowerDiagram<2>& diagram, const std::vector<LinearFit<2>>& fits,
                      const Box<2>& box, const std::string& caption) {
  ColourScale scale;
  scale.lo = std::numeric_limits<double>::infinity();
  scale.hi = -scale.lo;
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<2> c = diagram.cell(i);
    if (c.empty) continue;
    for (int v = 0; v < c.vertex_count; ++v) {
      const double value = fits[i](c.vertex[v]);
      scale.lo = std::min(scale.lo, value);
      scale.hi = std::max(scale.hi, value);
    }
  }
  if (!(scale.hi > scale.lo)) scale = ColourScale{scale.hi - 1, scale.hi + 1, false};

  const Frame frame(box);
  AtomicFile file(path);
  std::ostream& s = file.stream();
  svg_begin(s, frame.svg_width(), frame.svg_height());
  bool own_colour = false;
  s << "<g " << edge_stroke(frame, non_empty(diagram), 0.25, own_colour) << " stroke-linejoin=\"round\">\n";
  for (int i = 0; i < diagram.size(); ++i) {
    const CellView<2> c = diagram.cell(i);
    if (c.empty) continue;
    const LinearFit<2>& fit = fits[i];
    const double slope = fit.slope.norm();
    // The plane's range over the cell is reached at vertices: project them on
    // the slope direction to get the ends of the gradient.
    double t0 = 0, t1 = 0;
    const Vec2 direction = slope > 0 ? Vec2(fit.slope / slope) : Vec2(1, 0);
    for (int v = 0; v < c.vertex_count; ++v) {
      const double t = direction.dot(c.vertex[v] - c.centroid);
      t0 = v ? std::min(t0, t) : t;
      t1 = v ? std::max(t1, t) : t;
    }
    const Vec2 a = c.centroid + t0 * direction, b = c.centroid + t1 * direction;
    const double fa = fit(a), fb = fit(b);
    const double ua = scale(fa), ub = scale(fb);
    if (slope * (t1 - t0) < 1e-6 * (scale.hi - scale.lo)) {  // flat on this cell: one colour
      polygon_points(s, frame, c);
      const std::string colour = hex(viridis(0.5 * (ua + ub)));
      s << " fill=\"" << colour << "\"" << (own_colour ? " stroke=\"" + colour + "\"" : "") << "/>\n";
      continue;
    }
    // Stops where the colour map has its control points between ua and ub.
    s << "<linearGradient id=\"g" << i << "\" gradientUnits=\"userSpaceOnUse\" x1=\"" << px(frame.x(a[0]))
      << "\" y1=\"" << px(frame.y(a[1])) << "\" x2=\"" << px(frame.x(b[0])) << "\" y2=\"" << px(frame.y(b[1]))
      << "\"><stop offset=\"0\" stop-color=\"" << hex(viridis(ua)) << "\"/>";
    for (int k = 1; k + 1 < kViridisStops; ++k) {
      const double u = double(k) / (kViridisStops - 1);
      if ((u - ua) * (u - ub) < 0)
        s << "<stop offset=\"" << px((u - ua) / (ub - ua), 3) << "\" stop-color=\"" << hex(viridis_stop(k))
          << "\"/>";
    }
    s << "<stop offset=\"1\" stop-color=\"" << hex(viridis(ub)) << "\"/></linearGradient>";
    polygon_points(s, frame, c);
    s << " fill=\"url(#g" << i << ")\"";
    if (own_colour) s << " stroke=\"url(#g" << i << ")\"";
    s << "/>\n";
  }
  s << "</g>\n";
  frame_end(s, frame, scale, "fitted P_i*(x)", caption);
  file.commit();
}

}  // namespace opd::app
