#include "sites_csv.h"

#include <optional>

#include "opd/parse_number.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace opd::app {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

}  // namespace

SitesFile read_sites_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read sites file \"" + path + "\": " + std::strerror(errno));
  auto fail = [&](long line, const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
  };
  std::string line;
  long number = 0;
  if (!std::getline(in, line)) fail(1, "empty file (expected a header x,y[,w] or x,y,z[,w])");
  ++number;
  const std::vector<std::string> header = split(line);
  SitesFile file;
  if (header == std::vector<std::string>{"x", "y"} || header == std::vector<std::string>{"x", "y", "w"}) {
    file.dim = 2;
  } else if (header == std::vector<std::string>{"x", "y", "z"} ||
             header == std::vector<std::string>{"x", "y", "z", "w"}) {
    file.dim = 3;
  } else {
    fail(1, "header \"" + trim(line) + "\" is not one of x,y | x,y,w | x,y,z | x,y,z,w");
  }
  file.has_weights = header.back() == "w";
  std::vector<double> values;
  const std::size_t columns = header.size();
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty()) continue;
    const std::vector<std::string> fields = split(line);
    if (fields.size() != columns)
      fail(number, "expected " + std::to_string(columns) + " values, found " + std::to_string(fields.size()));
    for (std::size_t c = 0; c < columns; ++c) {
      const std::string& f = fields[c];
      const std::optional<double> v = parse_finite_double(f);
      if (!v) fail(number, "column " + header[c] + ": \"" + f + "\" is not a finite number");
      values.push_back(*v);
    }
  }
  if (in.bad()) fail(number, "read error");
  const long n = long(values.size() / columns);
  if (n == 0) fail(number, "no sites (the file has a header but no data lines)");
  file.positions.resize(file.dim, n);
  file.weights = Eigen::VectorXd::Zero(n);
  for (long i = 0; i < n; ++i) {
    for (int a = 0; a < file.dim; ++a) file.positions(a, i) = values[i * columns + a];
    if (file.has_weights) file.weights[i] = values[i * columns + file.dim];
  }
  return file;
}

}  // namespace opd::app
