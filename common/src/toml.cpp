#include "common/toml.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

namespace common {

const char* toml_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

namespace {

std::string expected(const char* what, const toml::node& n) {
  return std::string("expected ") + what + ", got " + toml_type_name(n);
}

}  // namespace

toml::table TomlReader::parse_file() const {
  if (!std::filesystem::is_regular_file(file_)) throw TomlError(file_ + ":0: (file): cannot open");
  try {
    return toml::parse_file(file_);
  } catch (const toml::parse_error& e) {
    throw TomlError(file_ + ":" + std::to_string(e.source().begin.line) + ": (syntax): " + std::string(e.description()));
  }
}

toml::table TomlReader::parse(std::string_view text) const {
  try {
    return toml::parse(text, file_);
  } catch (const toml::parse_error& e) {
    throw TomlError(file_ + ":" + std::to_string(e.source().begin.line) + ": (syntax): " + std::string(e.description()));
  }
}

std::string TomlReader::message(const toml::node* where, std::string_view key, std::string_view problem) const {
  const int line = where == nullptr ? 0 : std::max(1, int(where->source().begin.line));
  std::ostringstream s;
  s << file_ << ':' << line << ": " << key << ": " << problem;
  return s.str();
}

void TomlReader::fail(const toml::node* where, std::string_view key, std::string_view problem) const {
  throw TomlError(message(where, key, problem));
}

void TomlReader::only_keys(const toml::table& t, const std::string& prefix,
                           std::initializer_list<std::string_view> allowed_in) const {
  std::vector<std::string_view> allowed(allowed_in);
  std::sort(allowed.begin(), allowed.end());
  for (auto&& [k, v] : t) {
    if (std::binary_search(allowed.begin(), allowed.end(), k.str())) continue;
    std::string list;
    for (const auto& a : allowed) (list += list.empty() ? "" : ", ") += a;
    fail(&v, prefix + std::string(k.str()), "unknown key (allowed: " + list + ")");
  }
}

const toml::node& TomlReader::require(const toml::table& t, const std::string& prefix, const std::string& key) const {
  const toml::node* n = t.get(key);
  if (n == nullptr) fail(&t, prefix + key, "missing key");
  return *n;
}

double TomlReader::number(const toml::node& n, const std::string& key) const {
  if (const auto* i = n.as_integer()) return double(i->get());
  const auto* f = n.as_floating_point();
  if (f == nullptr) fail(&n, key, expected("a float", n));
  if (!std::isfinite(f->get())) fail(&n, key, "expected a finite float, got " + std::to_string(f->get()));
  return f->get();
}

int64_t TomlReader::integer(const toml::node& n, const std::string& key) const {
  const auto* i = n.as_integer();
  if (i == nullptr) fail(&n, key, expected("an integer", n));
  return i->get();
}

std::string TomlReader::string(const toml::node& n, const std::string& key) const {
  const auto* s = n.as_string();
  if (s == nullptr) fail(&n, key, expected("a string", n));
  return s->get();
}

bool TomlReader::boolean(const toml::node& n, const std::string& key) const {
  const auto* b = n.as_boolean();
  if (b == nullptr) fail(&n, key, expected("a boolean", n));
  return b->get();
}

const toml::table& TomlReader::table(const toml::node& n, const std::string& key) const {
  const auto* t = n.as_table();
  if (t == nullptr) fail(&n, key, expected("a table", n));
  return *t;
}

const toml::array& TomlReader::array(const toml::node& n, const std::string& key) const {
  const auto* a = n.as_array();
  if (a == nullptr) fail(&n, key, expected("an array", n));
  return *a;
}

std::vector<double> TomlReader::numbers(const toml::node& n, const std::string& key, size_t size,
                                        std::string_view form) const {
  const toml::array& a = array(n, key);
  if (a.size() != size) {
    fail(&n, key, "expected " + std::string(form) + ", got " + std::to_string(a.size()) + " values");
  }
  std::vector<double> out;
  for (size_t i = 0; i < size; ++i) out.push_back(number(*a.get(i), key));
  return out;
}

}  // namespace common
