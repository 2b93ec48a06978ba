#include "svg_histograms.h"

#include <algorithm>
#include <ostream>

#include "atomic_file.h"
#include "colormap.h"
#include "svg_canvas.h"

namespace opd::app {
void write_histograms_svg(const std::string& path, const std::vector<NamedSummary>& panels,
                          const std::string& caption) {
  const double panel_width = 300, panel_height = 220, margin = 40, gap = 30;
  const double width = 2 * margin + panels.size() * panel_width + (panels.size() - 1) * gap;
  const double height = panel_height + 2 * margin + 50;
  AtomicFile file(path);
  std::ostream& s = file.stream();
  svg_begin(s, width, height);
  const std::string bar_colour = hex(viridis(0.45));
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Summary& h = panels[p].summary;
    const double x0 = margin + p * (panel_width + gap), y0 = margin, y1 = margin + panel_height;
    std::string title = panels[p].name;
    for (char& c : title)
      if (c == '_') c = ' ';
    svg_text(s, x0 + panel_width / 2, y0 - 14, title, 14, "middle");
    s << "<rect x=\"" << px(x0) << "\" y=\"" << px(y0) << "\" width=\"" << px(panel_width) << "\" height=\""
      << px(panel_height) << "\" fill=\"none\" stroke=\"#999\" stroke-width=\"0.6\"/>\n";
    const int peak = h.histogram.empty() ? 0 : *std::max_element(h.histogram.begin(), h.histogram.end());
    if (h.count == 0 || peak == 0) {
      svg_text(s, x0 + panel_width / 2, (y0 + y1) / 2, "no finite values", 12, "middle");
      continue;
    }
    const double bar = panel_width / h.histogram.size();
    s << "<g fill=\"" << bar_colour << "\" stroke=\"white\" stroke-width=\"0.5\">\n";
    for (std::size_t b = 0; b < h.histogram.size(); ++b) {
      const double bar_height = (panel_height - 10) * h.histogram[b] / peak;
      s << "<rect x=\"" << px(x0 + b * bar) << "\" y=\"" << px(y1 - bar_height) << "\" width=\"" << px(bar)
        << "\" height=\"" << px(bar_height) << "\"/>\n";
    }
    s << "</g>\n";
    svg_text(s, x0, y1 + 16, short_number(h.lo, 4), 11, "start");
    svg_text(s, x0 + panel_width, y1 + 16, short_number(h.hi, 4), 11, "end");
    svg_text(s, x0 + 4, y0 + 14, "peak " + std::to_string(peak) + " cells", 11);
    svg_text(s, x0 + panel_width / 2, y1 + 34,
             "mean " + short_number(h.mean, 4) + ", std " + short_number(h.stddev, 4) + ", " + std::to_string(h.count) +
                 " cells",
             11, "middle");
  }
  svg_text(s, margin, height - 10, caption, 13);
  svg_end(s);
  file.commit();
}

}  // namespace opd::app
