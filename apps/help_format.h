// The look of `opd ... --help`: one plain line per option, "--name VALUE" and
// the description (which states the default in words), without CLI11's
// decorations (type names, "=default", "Excludes:", "{false}" of negated flags).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace opd::app {

class PlainFormatter : public CLI::Formatter {
 public:
  PlainFormatter() { column_width(34); }
  // " VALUE": the option's option_text, which the commands set on every
  // option that takes a value (flags have none).
  std::string make_option_opts(const CLI::Option* opt) const override {
    return opt->get_option_text().empty() ? std::string() : " " + opt->get_option_text();
  }
  // The names without a negated flag's "{false}".
  std::string make_option_name(const CLI::Option* opt, bool positional) const override {
    std::string name = CLI::Formatter::make_option_name(opt, positional);
    for (std::size_t open; (open = name.find('{')) != std::string::npos;) {
      const std::size_t close = name.find('}', open);
      name.erase(open, close == std::string::npos ? std::string::npos : close - open + 1);
    }
    return name;
  }
};

}  // namespace opd::app
