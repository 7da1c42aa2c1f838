// Checked reading of TOML files (toml++) for the scene, demonstration and
// manifest loaders. Every problem is one line "FILE:LINE: KEY: problem" that
// names what was expected and what was found ("expected a float, got a
// string"), so a human can fix the file without a debugger.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <toml++/toml.h>
#include <vector>

namespace common {

// Loaders catch it and rethrow their own error type with the same text.
class TomlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "a float", "an integer", "a string", "a boolean", "a table", "an array", "a date/time".
const char* toml_type_name(const toml::node& n);

class TomlReader {
 public:
  explicit TomlReader(std::string file) : file_(std::move(file)) {}

  // "FILE:0: (file): cannot open" or "FILE:LINE: (syntax): what toml++ says".
  toml::table parse_file() const;
  toml::table parse(std::string_view text) const;  // text read elsewhere, named file()

  // "FILE:LINE: KEY: problem"; LINE is the node's (the root table's keys are
  // on line 1), 0 without a node. message() is for callers that gather
  // problems, fail() for those that stop at the first.
  std::string message(const toml::node* where, std::string_view key, std::string_view problem) const;
  [[noreturn]] void fail(const toml::node* where, std::string_view key, std::string_view problem) const;

  // A key of `t` outside `allowed` fails as "PREFIXKEY: unknown key (allowed: a, b)".
  void only_keys(const toml::table& t, const std::string& prefix,
                 std::initializer_list<std::string_view> allowed) const;
  const toml::node& require(const toml::table& t, const std::string& prefix, const std::string& key) const;

  double number(const toml::node& n, const std::string& key) const;  // a finite float, or an integer
  int64_t integer(const toml::node& n, const std::string& key) const;
  std::string string(const toml::node& n, const std::string& key) const;
  bool boolean(const toml::node& n, const std::string& key) const;
  const toml::table& table(const toml::node& n, const std::string& key) const;
  const toml::array& array(const toml::node& n, const std::string& key) const;
  // An array of exactly `size` numbers; `form` names it ("a point [x, y]").
  std::vector<double> numbers(const toml::node& n, const std::string& key, size_t size, std::string_view form) const;

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace common
