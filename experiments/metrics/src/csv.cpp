#include "metrics/csv.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace metrics {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

bool to_double(std::string_view s, double& v) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

Curve parse_curve_csv(std::string_view text, const std::string& name) {
  Curve out;
  std::size_t col_x = 0, col_y = 1;
  bool first = true;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::string_view raw =
        text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
    ++line_no;
    const std::string_view line = trim(raw);
    if (line.empty() || line.front() == '#') continue;
    const auto fields = split(line);
    const auto where = [&] { return name + ":" + std::to_string(line_no) + ": "; };
    if (first) {
      first = false;
      bool numeric = true;
      double v;
      for (auto f : fields) numeric = numeric && to_double(f, v);
      if (!numeric) {
        bool hx = false, hy = false;
        for (std::size_t c = 0; c < fields.size(); ++c) {
          if (fields[c] == "x") { col_x = c; hx = true; }
          if (fields[c] == "y") { col_y = c; hy = true; }
        }
        if (hx != hy) throw std::runtime_error(where() + "header names only one of x and y");
        if (fields.size() < 2) throw std::runtime_error(where() + "header has fewer than 2 columns");
        continue;
      }
    }
    const std::size_t need = std::max(col_x, col_y) + 1;
    if (fields.size() < need) {
      throw std::runtime_error(where() + "expected at least " + std::to_string(need) +
                               " fields, got " + std::to_string(fields.size()));
    }
    Point p;
    if (!to_double(fields[col_x], p.x) || !std::isfinite(p.x)) {
      throw std::runtime_error(where() + "x is not a finite number: '" + std::string(fields[col_x]) + "'");
    }
    if (!to_double(fields[col_y], p.y) || !std::isfinite(p.y)) {
      throw std::runtime_error(where() + "y is not a finite number: '" + std::string(fields[col_y]) + "'");
    }
    out.push_back(p);
  }
  if (out.empty()) throw std::runtime_error(name + ": no points");
  return out;
}

Curve read_curve_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_curve_csv(ss.str(), path);
}

}  // namespace metrics
