#include "engine/manifest.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string join_problems(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p;
  return s;
}

std::string where(const ManifestValue& v, const std::string& key) {
  if (v.line == 0) return v.file + ": " + key;
  return v.file + ":" + std::to_string(v.line) + ": " + key;
}

struct Reader {
  std::map<std::string, ManifestValue> values;
  std::vector<std::string> problems;
  std::vector<fs::path> stack;  // files being read, for include cycles
  fs::path top_dir;

  void read(const fs::path& file, const std::string& included_from) {
    const fs::path canon = fs::weakly_canonical(file);
    if (std::find(stack.begin(), stack.end(), canon) != stack.end()) {
      std::string cycle;
      for (const auto& f : stack) cycle += f.filename().string() + " -> ";
      problems.push_back(included_from + ": include: cycle: " + cycle + canon.filename().string());
      return;
    }
    if (!fs::is_regular_file(file)) {
      problems.push_back(included_from + ": include: no such file: " + file.string());
      return;
    }
    toml::table table;
    try {
      table = toml::parse_file(file.string());
    } catch (const toml::parse_error& e) {
      problems.push_back(file.string() + ":" + std::to_string(e.source().begin.line) + ":" +
                         std::to_string(e.source().begin.column) +
                         ": TOML syntax: " + std::string(e.description()));
      return;
    }
    stack.push_back(canon);
    if (const toml::node* inc = table.get("include")) {
      const int line = int(inc->source().begin.line);
      const std::string here = file.string() + ":" + std::to_string(line);
      const toml::array* list = inc->as_array();
      if (!list) {
        problems.push_back(here + ": include: expected a list of file names");
      } else {
        for (const toml::node& item : *list) {
          if (auto name = item.value<std::string>()) {
            read(file.parent_path() / *name, here);
          } else {
            problems.push_back(here + ": include: expected a list of file names");
          }
        }
      }
    }
    flatten(table, "", file);
    stack.pop_back();
  }

  void flatten(const toml::table& table, const std::string& prefix, const fs::path& file) {
    for (const auto& [k, node] : table) {
      const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (prefix.empty() && key == "include") continue;
      const int line = int(node.source().begin.line);
      if (const toml::table* sub = node.as_table()) {
        // Kept so that an empty [controllers.X] still names a controller.
        tables[key] = ManifestValue{nullptr, file.string(), line};
        flatten(*sub, key, file);
        continue;
      }
      json value;
      std::string problem;
      if (const toml::array* arr = node.as_array()) {
        value = json::array();
        for (const toml::node& item : *arr) {
          json v;
          if (!scalar(item, v)) {
            problem = item.is_table() ? "arrays of tables are not supported; use named sub-tables"
                                      : "lists may hold only numbers, strings or booleans";
            break;
          }
          value.push_back(v);
        }
      } else if (!scalar(node, value)) {
        problem = "dates and times are not supported";
      }
      if (!problem.empty()) {
        problems.push_back(file.string() + ":" + std::to_string(line) + ": " + key + ": " + problem);
        continue;
      }
      values[key] = ManifestValue{value, file.string(), line};
      path_base[key] = file.parent_path();
    }
  }

  static bool scalar(const toml::node& node, json& out) {
    if (auto v = node.as_boolean()) out = v->get();
    else if (auto i = node.as_integer()) out = i->get();
    else if (auto f = node.as_floating_point()) out = f->get();
    else if (auto s = node.as_string()) out = s->get();
    else return false;
    return true;
  }

  std::map<std::string, fs::path> path_base;  // folder a key's relative path is read from
  std::map<std::string, ManifestValue> tables;  // every table's dotted path
};

std::vector<std::string> split(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '.')) parts.push_back(part);
  return parts;
}

bool matches(const std::string& pattern, const std::string& key) {
  auto p = split(pattern), k = split(key);
  if (p.size() != k.size()) return false;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != "*" && p[i] != k[i]) return false;
  }
  return true;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string suggestion(const Schema& schema, const std::string& key) {
  std::string best;
  size_t best_d = 4;
  for (const KeySpec& spec : schema) {
    size_t d = edit_distance(key, spec.path);
    if (d < best_d) best_d = d, best = spec.path;
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

}  // namespace

std::string check_value(const KeySpec& spec, json& v) {
  auto check_number = [&](json& x, bool want_int) -> std::string {
    if (want_int && !x.is_number_integer()) return "expected an integer";
    if (!want_int && !x.is_number()) return "expected a number";
    if (!want_int) x = x.get<double>();
    const double d = x.get<double>();
    if (spec.min && d < *spec.min) return "out of range: " + x.dump() + " < " + json(*spec.min).dump();
    if (spec.max && d > *spec.max) return "out of range: " + x.dump() + " > " + json(*spec.max).dump();
    return "";
  };
  auto check_string = [&](const json& x) -> std::string {
    if (!x.is_string()) return "expected a string";
    if (!spec.choices.empty() &&
        std::find(spec.choices.begin(), spec.choices.end(), x.get<std::string>()) == spec.choices.end()) {
      std::string list;
      for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
      return "'" + x.get<std::string>() + "' is not one of: " + list;
    }
    return "";
  };
  switch (spec.type) {
    case KeyType::kBool:
      return v.is_boolean() ? "" : "expected true or false";
    case KeyType::kInt:
      return check_number(v, true);
    case KeyType::kFloat:
      return check_number(v, false);
    case KeyType::kString:
      return check_string(v);
    case KeyType::kIntList:
    case KeyType::kFloatList:
    case KeyType::kStringList:
      if (!v.is_array()) return "expected a list";
      for (json& x : v) {
        std::string p = spec.type == KeyType::kStringList ? check_string(x)
                                                           : check_number(x, spec.type == KeyType::kIntList);
        if (!p.empty()) return "list element: " + p;
      }
      return "";
  }
  return "";
}

ManifestError::ManifestError(std::vector<std::string> problems)
    : std::runtime_error(join_problems(problems)), problems_(std::move(problems)) {}

std::string key_type_name(KeyType type) {
  switch (type) {
    case KeyType::kBool: return "bool";
    case KeyType::kInt: return "integer";
    case KeyType::kFloat: return "float";
    case KeyType::kString: return "string";
    case KeyType::kIntList: return "list of integers";
    case KeyType::kFloatList: return "list of floats";
    case KeyType::kStringList: return "list of strings";
  }
  return "?";
}

json manifest_value(const std::string& text) {
  try {
    toml::table t = toml::parse("v = " + text);
    const toml::node* n = t.get("v");
    json value;
    if (const toml::array* arr = n->as_array()) {
      value = json::array();
      for (const toml::node& item : *arr) {
        json x;
        if (Reader::scalar(item, x)) value.push_back(x);
      }
      return value;
    }
    if (Reader::scalar(*n, value)) return value;
  } catch (const toml::parse_error&) {
  }
  return text;  // a bare word (or a table): a string
}

namespace {

// --set key=value: the value as manifest_value reads it.
void apply_overrides(Reader& reader, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0) {
      reader.problems.push_back("command line: --set " + o + ": expected key=value");
      continue;
    }
    const std::string key = o.substr(0, eq);
    reader.values[key] = ManifestValue{manifest_value(o.substr(eq + 1)), "command line (--set)", 0};
    reader.path_base[key] = fs::current_path();
  }
}

// Concrete prefixes of wildcard tables with their pattern, "controllers.X|controllers.*".
using Instances = std::set<std::string>;

// Every value checked against its key; `values` receives the valid ones.
void check_values(Reader& reader, const Schema& schema, std::map<std::string, ManifestValue>& values,
                  Instances& instances) {
  for (auto& [key, mv] : reader.values) {
    const KeySpec* spec = nullptr;
    for (const KeySpec& s : schema) {
      if (matches(s.path, key)) {
        spec = &s;
        break;
      }
    }
    if (!spec) {
      reader.problems.push_back(where(mv, key) + ": unknown key" + suggestion(schema, key));
      continue;
    }
    std::string p = check_value(*spec, mv.value);
    if (!p.empty()) {
      reader.problems.push_back(where(mv, key) + ": " + p);
      continue;
    }
    if (spec->is_path && mv.value.is_string()) {
      // Paths are relative to the file that sets them; stored relative to the
      // top manifest so that keys do not depend on where the checkout lives.
      fs::path resolved = (reader.path_base[key] / mv.value.get<std::string>()).lexically_normal();
      if (!fs::exists(resolved)) {
        reader.problems.push_back(where(mv, key) + ": no such file or folder: " + resolved.string());
        continue;
      }
      mv.value = fs::relative(resolved, fs::absolute(reader.top_dir)).lexically_normal().string();
    }
    auto parts = split(spec->path), kparts = split(key);
    std::string prefix;
    for (size_t i = 0; i < parts.size(); ++i) {
      prefix += (i ? "." : "") + kparts[i];
      if (parts[i] == "*") instances.insert(prefix + "|" + spec->path.substr(0, spec->path.find('*') + 1));
    }
    values[key] = mv;
  }
}

// Tables: each must be a prefix of some key; an empty one under a wildcard
// (e.g. [controllers.VAE-HA]) is an instance with every default.
void check_tables(Reader& reader, const Schema& schema, Instances& instances) {
  for (const auto& [path, mv] : reader.tables) {
    bool known = false;
    for (const KeySpec& spec : schema) {
      auto parts = split(spec.path), tparts = split(path);
      if (tparts.size() >= parts.size()) continue;
      bool ok = true;
      for (size_t i = 0; i < tparts.size() && ok; ++i) ok = parts[i] == "*" || parts[i] == tparts[i];
      if (!ok) continue;
      known = true;
      if (parts[tparts.size() - 1] == "*") {
        instances.insert(path + "|" + spec.path.substr(0, spec.path.find('*') + 1));
      }
    }
    if (!known) reader.problems.push_back(where(mv, path) + ": unknown table" + suggestion(schema, path + ".x"));
  }
}

// Defaults and required keys: plain keys always; wildcard keys for each
// instance of their table that the manifest defines.
void fill_defaults(const Schema& schema, const Instances& instances, const fs::path& file,
                   std::map<std::string, ManifestValue>& values, std::vector<std::string>& problems) {
  for (const KeySpec& s : schema) {
    const size_t star = s.path.find('*');
    std::vector<std::string> concrete;
    if (star == std::string::npos) {
      concrete.push_back(s.path);
    } else {
      const std::string pattern_prefix = s.path.substr(0, star + 1);
      for (const std::string& inst : instances) {
        const auto bar = inst.find('|');
        if (inst.substr(bar + 1) != pattern_prefix) continue;
        concrete.push_back(inst.substr(0, bar) + s.path.substr(star + 1));
      }
    }
    for (const std::string& key : concrete) {
      if (values.count(key)) continue;
      if (s.default_value.is_null()) {
        problems.push_back(file.string() + ": " + key + ": missing (" + s.doc + ")");
      } else {
        values[key] = ManifestValue{s.default_value, kDefaultSource, 0};
      }
    }
  }
}

}  // namespace

Manifest Manifest::load(const fs::path& file, const Schema& schema, const std::vector<std::string>& overrides,
                        const Check& owner_check) {
  Reader reader;
  reader.top_dir = fs::absolute(file).parent_path();
  reader.read(file, file.string());
  apply_overrides(reader, overrides);
  Manifest m;
  m.file_ = file;
  m.dir_ = reader.top_dir;
  Instances instances;
  check_values(reader, schema, m.values_, instances);
  check_tables(reader, schema, instances);
  fill_defaults(schema, instances, file, m.values_, reader.problems);
  if (owner_check) owner_check(m, reader.problems);
  if (!reader.problems.empty()) throw ManifestError(reader.problems);
  return m;
}

const json& Manifest::at(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw std::runtime_error(file_.string() + ": " + key + ": not set");
  return it->second.value;
}

fs::path Manifest::path(const std::string& key) const {
  return (dir() / at(key).get<std::string>()).lexically_normal();
}

std::vector<std::string> Manifest::tables(const std::string& prefix) const {
  std::set<std::string> names;
  const std::string p = prefix + ".";
  for (const auto& [key, v] : values_) {
    if (key.rfind(p, 0) != 0) continue;
    const std::string rest = key.substr(p.size());
    const auto dot = rest.find('.');
    if (dot != std::string::npos) names.insert(rest.substr(0, dot));
  }
  return {names.begin(), names.end()};
}

json Manifest::subtree(const std::string& prefix) const {
  json out = json::object();
  const std::string p = prefix + ".";
  for (const auto& [key, v] : values_) {
    if (key.rfind(p, 0) != 0) continue;
    json* node = &out;
    for (const std::string& part : split(key.substr(p.size()))) node = &(*node)[part];
    *node = v.value;
  }
  return out;
}

std::string Manifest::canonical() const {
  std::string s;
  for (const auto& [key, v] : values_) s += key + "=" + v.value.dump() + "\n";
  return s;
}

}  // namespace runner
