#include "opd/field_factory.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "opd/builtin_fields.h"

#ifdef OPD_WITH_MUPARSER
#include "opd/formula_field.h"
#endif

namespace opd {

namespace {

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

bool names_builtin(const std::string& spec) {
  if (starts_with(spec, "aniso:")) return true;
  const std::vector<std::string> names = builtin_field_names();
  return std::find(names.begin(), names.end(), spec) != names.end();
}

}  // namespace

std::unique_ptr<ScalarField> make_field(const std::string& spec) {
  const std::string builtin_prefix = "builtin:";
  if (starts_with(spec, builtin_prefix)) return make_builtin_field(spec.substr(builtin_prefix.size()));
  if (names_builtin(spec)) return make_builtin_field(spec);
#ifdef OPD_WITH_MUPARSER
  return std::make_unique<FormulaField>(spec);
#else
  std::string known;
  for (const std::string& name : builtin_field_names()) known += name + ", ";
  throw std::invalid_argument("field \"" + spec + "\" is not a built-in (known: " + known +
                              "aniso:a,b,c), and formulas need muparser: rebuild opd with "
                              "OPD_WITH_MUPARSER=ON (Debian package libmuparser-dev)");
#endif
}

}  // namespace opd
