#include "svg_canvas.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace opd::app {

std::string px(double v, int decimals) {
  // As snprintf's "%.*f", through std::to_chars (the same text, faster: large pictures are mostly numbers).
  char text[400];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) return "0";  // beyond 1e300: no picture coordinate
  std::string s(text, r.ptr);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string escape_xml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void svg_begin(std::ostream& s, double width, double height) {
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << px(width, 0) << "\" height=\"" << px(height, 0)
    << "\" viewBox=\"0 0 " << px(width, 0) << ' ' << px(height, 0) << "\" font-family=\"sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

void svg_end(std::ostream& s) { s << "</svg>\n"; }

void svg_text(std::ostream& s, double x, double y, const std::string& text, int size, const char* anchor) {
  s << "<text x=\"" << px(x) << "\" y=\"" << px(y) << "\" font-size=\"" << size << "\" text-anchor=\"" << anchor
    << "\">" << escape_xml(text) << "</text>\n";
}

std::string short_number(double v, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", digits, v);
  return text;
}

void svg_colour_bar(std::ostream& s, double x, double y, double height, const ColourScale& scale,
                    const std::string& label, const std::string& id) {
  const double width = 16;
  s << "<defs><linearGradient id=\"" << id << "\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
  for (int k = 0; k < kViridisStops; ++k)
    s << "<stop offset=\"" << px(double(k) / (kViridisStops - 1), 3) << "\" stop-color=\"" << hex(viridis_stop(k))
      << "\"/>";
  s << "</linearGradient></defs>\n";
  s << "<rect x=\"" << px(x) << "\" y=\"" << px(y) << "\" width=\"" << width << "\" height=\"" << px(height)
    << "\" fill=\"url(#" << id << ")\" stroke=\"#333\" stroke-width=\"0.5\"/>\n";
  std::vector<double> ticks;
  if (scale.log && scale.lo > 0 && scale.hi > scale.lo) {
    // The ends, and the decades between them that are not too close to an end.
    ticks.push_back(scale.lo);
    const int first = int(std::ceil(std::log10(scale.lo))), last = int(std::floor(std::log10(scale.hi)));
    const int step = std::max(1, (last - first + 1) / 8);
    for (int e = first; e <= last; e += step) {
      const double t = std::pow(10.0, e), u = scale(t);
      if (u > 0.08 && u < 0.92) ticks.push_back(t);
    }
    ticks.push_back(scale.hi);
  } else {
    for (int k = 0; k <= 4; ++k) ticks.push_back(scale.lo + (scale.hi - scale.lo) * k / 4);
  }
  for (double t : ticks) {
    const double ty = y + height * (1 - scale(t));
    s << "<line x1=\"" << px(x + width) << "\" y1=\"" << px(ty) << "\" x2=\"" << px(x + width + 4) << "\" y2=\""
      << px(ty) << "\" stroke=\"#333\" stroke-width=\"0.8\"/>\n";
    svg_text(s, x + width + 6, ty + 4, short_number(t, 3), 11);
  }
  svg_text(s, x, y - 8, label, 12);
}

}  // namespace opd::app
