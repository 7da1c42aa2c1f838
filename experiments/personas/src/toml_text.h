// TOML values as the generated demonstration and index files write them
// (plan.cpp, generate.cpp).
#pragma once

#include <charconv>
#include <string>

namespace personas {

// Shortest text that reads back as the same double, always with a decimal
// point or exponent so that TOML reads a float.
inline std::string toml_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// A basic TOML string: quotes and backslashes escaped.
inline std::string toml_quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

}  // namespace personas
