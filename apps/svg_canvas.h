// What the SVG pictures share: short numbers, the document frame, text, and a
// colour bar. Coordinates are pixels with y down, as in SVG.
#pragma once

#include <ostream>
#include <string>

#include "colormap.h"

namespace opd::app {

// v with `decimals` digits after the point, without trailing zeros (pictures
// need a tenth of a pixel, not 17 digits: it keeps the files small).
std::string px(double v, int decimals = 1);
// v with `digits` significant digits (%g): tick and summary labels.
std::string short_number(double v, int digits);
std::string escape_xml(const std::string& text);

void svg_begin(std::ostream& s, double width, double height);
void svg_end(std::ostream& s);
void svg_text(std::ostream& s, double x, double y, const std::string& text, int size = 12,
              const char* anchor = "start");

// A vertical colour bar of `height` px at (x, y) (top left), viridis from
// scale.lo (bottom) to scale.hi (top), with ticks: decades on a log scale, five
// even steps otherwise. `id` names its gradient (unique within the document).
void svg_colour_bar(std::ostream& s, double x, double y, double height, const ColourScale& scale,
                    const std::string& label, const std::string& id);

}  // namespace opd::app
