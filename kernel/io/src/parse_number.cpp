#include "opd/parse_number.h"

#include <charconv>
#include <cmath>
#include <system_error>

namespace opd {

namespace {

// from_chars takes no leading '+': strip exactly one in front of a digit or '.'.
std::string_view without_plus(std::string_view text) {
  if (text.size() >= 2 && text[0] == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
  return text;
}

}  // namespace

std::optional<double> parse_finite_double(std::string_view text) {
  text = without_plus(text);
  if (text.empty()) return std::nullopt;
  // inf / nan / hexadecimal forms: from_chars(general) reads "inf" and "nan".
  const char c = text[text[0] == '-' ? 1 : 0];
  if (!((c >= '0' && c <= '9') || c == '.')) return std::nullopt;
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<long> parse_long(std::string_view text) {
  text = without_plus(text);
  if (text.empty()) return std::nullopt;
  long value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, 10);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace opd
