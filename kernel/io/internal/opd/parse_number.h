// Locale-independent number parsing for every reader of the project.
//
// std::strtod and streams follow the C / C++ locale: a host program that set a
// comma-decimal locale (de_DE, fr_FR) would read "0.5" as 0 followed by junk.
// These parse the whole text with std::from_chars, which ignores the locale.
#pragma once

#include <optional>
#include <string_view>

namespace opd {

// The value of `text` if the whole of it is one finite decimal number in the
// C locale's syntax: an optional sign, digits with an optional '.', an
// optional exponent (1, -2.5, +3e-4, .5). Not accepted: empty text, leading or
// trailing spaces, hexadecimal, inf / nan, and values that overflow or
// underflow to zero or a subnormal from a non-zero text (as strtod's ERANGE).
std::optional<double> parse_finite_double(std::string_view text);

// The value of `text` if the whole of it is a decimal integer (optional sign)
// that fits in a long.
std::optional<long> parse_long(std::string_view text);

}  // namespace opd
