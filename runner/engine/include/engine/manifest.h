// Manifests: TOML files that name everything a run does (runner/README.md, "How a run works").
// A manifest is read into a flat map of dotted keys ("vae.epochs") to values
// that remember the file and line they came from, so every error can name
// them. Includes are merged first (later ones win), then the file itself,
// then --set overrides. Validation against the key schema happens before
// anything is written.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace runner {

struct ManifestValue {
  nlohmann::json value;  // scalars, or arrays of scalars
  std::string file;      // where it was set ("command line" for --set; kDefaultSource: nowhere)
  int line = 0;
};
inline constexpr const char* kDefaultSource = "default";

// One or more problems, each "FILE:LINE: KEY: problem", all reported together.
class ManifestError : public std::runtime_error {
 public:
  explicit ManifestError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

enum class KeyType { kBool, kInt, kFloat, kString, kIntList, kFloatList, kStringList };

// One key the runner understands. A path segment "*" matches any one name
// (e.g. "controllers.*.state" for each named controller).
struct KeySpec {
  std::string path;
  KeyType type;
  nlohmann::json default_value;  // null: required when its table is present
  std::string doc;
  std::optional<double> min = std::nullopt;  // for numbers and each list element
  std::optional<double> max = std::nullopt;
  std::vector<std::string> choices = {};  // for strings and string lists
  bool is_path = false;  // a file or folder, relative to the manifest; must exist
};

// The key table a manifest is validated against; the pipeline owns it.
using Schema = std::vector<KeySpec>;
std::string key_type_name(KeyType type);

class Manifest {
 public:
  // Reads, merges includes and overrides ("key=value", value in TOML syntax,
  // bare words taken as strings), validates. Throws ManifestError.
  // `check` adds the problems only its owner can see (e.g. a named file that
  // is missing) to the others, so that all are reported at once; it sees the
  // values that passed validation (a failed one is absent, its default stands in).
  using Check = std::function<void(const Manifest&, std::vector<std::string>& problems)>;
  static Manifest load(const std::filesystem::path& file, const Schema& schema,
                       const std::vector<std::string>& overrides = {}, const Check& check = {});

  const std::filesystem::path& file() const { return file_; }
  // Absolute (taken at load), so that a manifest named without a folder ("ci.toml") has one.
  const std::filesystem::path& dir() const { return dir_; }
  // The values after validation, defaults filled in.
  const std::map<std::string, ManifestValue>& values() const { return values_; }

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // Set by a manifest file or an override, not left at its default.
  bool is_set(const std::string& key) const {
    const auto it = values_.find(key);
    return it != values_.end() && it->second.file != kDefaultSource;
  }
  const nlohmann::json& at(const std::string& key) const;  // throws if absent
  template <class T>
  T get(const std::string& key) const {
    return at(key).get<T>();
  }
  std::filesystem::path path(const std::string& key) const;  // resolved against dir()
  // Names of the sub-tables under a prefix ("controllers" -> {"VAE-HA", ...}).
  std::vector<std::string> tables(const std::string& prefix) const;
  // The sub-tree under a prefix as one JSON object (for stage parameters).
  nlohmann::json subtree(const std::string& prefix) const;
  // Canonical text of every value (for the manifest hash).
  std::string canonical() const;

 private:
  std::filesystem::path file_;
  std::filesystem::path dir_;
  std::map<std::string, ManifestValue> values_;
};

// A value written in TOML syntax, as --set and controllers.NAME.set take it
// ("1_000", "+1.5", "true", "[1, 2]", "\"text\""); a bare word is a string.
nlohmann::json manifest_value(const std::string& text);
// What is wrong with v as a value of spec ("expected a number", "out of
// range: ..."), or "" when nothing is; an integer given for a float becomes one.
std::string check_value(const KeySpec& spec, nlohmann::json& v);

}  // namespace runner
