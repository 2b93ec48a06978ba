// make_field: built-in names first, formulas otherwise.
#include <doctest/doctest.h>

#include <stdexcept>
#include <string>

#include "opd/field_factory.h"
#include "opd/formula_field.h"

TEST_CASE("make_field: built-in names, with or without the builtin: prefix") {
  const auto plain = opd::make_field("x2y2");
  CHECK(plain->has_analytic_derivatives());
  CHECK(plain->description() == "x^2+y^2");
  CHECK(opd::make_field("builtin:aniso100")->description() == "100*x^2+y^2");
  CHECK(opd::make_field("aniso:8,1,1")->has_analytic_derivatives());
  CHECK(opd::make_field("builtin:aniso:2,1,1")->value(1, 1, 1) == 4.0);

  CHECK_THROWS_WITH_AS(opd::make_field("builtin:nope"), doctest::Contains("\"nope\""), std::invalid_argument);
  // A bad coefficient list is a bad built-in, not a formula.
  CHECK_THROWS_WITH_AS(opd::make_field("aniso:1,x,3"), doctest::Contains("aniso:1,x,3"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(opd::make_field("aniso:1,x,3"), doctest::Contains("coefficient"), std::invalid_argument);
}

#ifdef OPD_WITH_MUPARSER
TEST_CASE("make_field: anything else is a formula") {
  const auto field = opd::make_field("x^2+y^2");
  CHECK(dynamic_cast<const opd::FormulaField*>(field.get()) != nullptr);
  CHECK(field->description() == "x^2+y^2");
  CHECK(field->value(1, 2) == 5.0);
  CHECK_THROWS_WITH_AS(opd::make_field("x^2+*y"), doctest::Contains("position 4"), std::invalid_argument);
}
#else
TEST_CASE("make_field: without muparser, formulas are refused with the reason") {
  CHECK_THROWS_WITH_AS(opd::make_field("x^2+y^2"), doctest::Contains("muparser"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(opd::make_field("x^2+y^2"), doctest::Contains("x2y2"), std::invalid_argument);
}
#endif
