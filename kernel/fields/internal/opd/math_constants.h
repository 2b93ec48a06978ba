// The constants formulas name (pi, e), as muparser defines them.
#pragma once

namespace opd {

constexpr double kPi = 3.14159265358979323846;
constexpr double kE = 2.71828182845904523536;

}  // namespace opd
