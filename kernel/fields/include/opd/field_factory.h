// One entry point from user text (command line, config file) to a scalar field.
#pragma once

#include <memory>
#include <string>

#include "opd/scalar_field.h"

namespace opd {

// The field a user's text names:
// - a built-in name ("x2y2", "aniso:8,1,1", see builtin_fields.h), optionally written
//   "builtin:NAME": the compiled built-in (an unknown NAME after "builtin:", or a bad
//   "aniso:..." list, throws std::invalid_argument);
// - anything else: a FormulaField of that text (formula_field.h). Without muparser
//   (OPD_WITH_MUPARSER off) this throws std::invalid_argument saying formulas need it.
// A built-in name always wins over the formula of the same spelling; write the formula
// differently (e.g. "x*y" rather than "xy", which is no formula anyway) to force muparser.
std::unique_ptr<ScalarField> make_field(const std::string& spec);

}  // namespace opd
