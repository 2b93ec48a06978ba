// parse_finite_double / parse_long against the C library's strtod / strtol in
// the "C" locale (the syntax every reader promised before), and their refusals.
#include "opd/parse_number.h"

#include <doctest/doctest.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

using namespace opd;

TEST_CASE("parse_finite_double reads what strtod reads in the C locale") {
  for (const char* text : {"0", "-0", "1", "+1", "0.5", ".5", "5.", "-2.25e-3", "1E10", "+3e+4", "123456789012345678",
                           "2.2250738585072014e-308", "1.7976931348623157e308", "0.1", "-7.0000000000000001"}) {
    CAPTURE(text);
    const auto v = parse_finite_double(text);
    REQUIRE(v.has_value());
    CHECK(*v == std::strtod(text, nullptr));
  }
}

TEST_CASE("parse_finite_double refuses partial, non-finite and out-of-range text") {
  for (const char* text : {"", " 1", "1 ", "1,5", "0x10", "inf", "-inf", "nan", "1e400", "-1e400", "+-1", "++1", "-",
                           "+", ".", "e5", "1e", "1.2.3", "one"}) {
    CAPTURE(text);
    CHECK_FALSE(parse_finite_double(text).has_value());
  }
}

TEST_CASE("parse_long reads decimal integers that fit and refuses the rest") {
  CHECK(parse_long("42") == 42L);
  CHECK(parse_long("+7") == 7L);
  CHECK(parse_long("-12") == -12L);
  CHECK(parse_long("9223372036854775807") == std::strtol("9223372036854775807", nullptr, 10));
  for (const char* text : {"", "1.0", "9223372036854775808", "0x1", " 3", "3 ", "--3"}) {
    CAPTURE(text);
    CHECK_FALSE(parse_long(text).has_value());
  }
}
