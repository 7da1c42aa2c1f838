// The claims file (format in experiments/claims/README.md). Every problem is
// collected as "FILE:LINE: KEY: problem" and all are thrown together.
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "claims/claims.h"

namespace claims {

ClaimsError::ClaimsError(std::vector<std::string> errors)
    : std::runtime_error([&] {
        std::string s;
        for (const auto& e : errors) s += (s.empty() ? "" : "\n") + e;
        return s;
      }()),
      errors_(std::move(errors)) {}

const std::vector<std::string>& metric_names() {
  static const std::vector<std::string> names = {"success",
                                                 "collision",
                                                 "timeout",
                                                 "collision_human",
                                                 "collision_wall",
                                                 "collision_furniture",
                                                 "t_star",
                                                 "f_t_star_m",
                                                 "frechet_m",
                                                 "discrete_frechet_m",
                                                 "path_length_m",
                                                 "time_to_goal_s",
                                                 "min_human_distance_m",
                                                 "intimate_share",
                                                 "personal_share",
                                                 "path_irregularity",
                                                 "mean_jerk",
                                                 "side_agreement",
                                                 "clearance_error_m"};
  return names;
}

namespace {

// A missing optional value: the reader already recorded why.
struct Bad {};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  std::vector<std::string> errors;

  void error(const toml::node* where, const std::string& key, const std::string& problem) {
    const int line = where != nullptr ? int(where->source().begin.line) : 0;
    errors.push_back(file_ + ":" + std::to_string(line) + ": " + key + ": " + problem);
  }
  void only_keys(const toml::table& t, const std::string& prefix, const std::set<std::string>& allowed) {
    for (auto&& [k, v] : t) {
      if (allowed.count(std::string(k.str()))) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      error(&v, prefix + std::string(k.str()), "unknown key (allowed: " + list + ")");
    }
  }
  std::string string(const toml::node& n, const std::string& key) {
    if (const auto* s = n.as_string()) {
      if (!s->get().empty()) return s->get();
      error(&n, key, "empty string");
      throw Bad{};
    }
    error(&n, key, "expected a string");
    throw Bad{};
  }
  double number(const toml::node& n, const std::string& key) {
    if (const auto* f = n.as_floating_point(); f && std::isfinite(f->get())) return f->get();
    if (const auto* i = n.as_integer()) return double(i->get());
    error(&n, key, "expected a finite number");
    throw Bad{};
  }
  std::string one_of(const toml::node& n, const std::string& key, const std::vector<std::string>& allowed) {
    const std::string s = string(n, key);
    if (std::find(allowed.begin(), allowed.end(), s) != allowed.end()) return s;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    error(&n, key, "\"" + s + "\" is not one of " + list);
    throw Bad{};
  }
  std::vector<std::string> names(const toml::node& n, const std::string& key) {
    const auto* a = n.as_array();
    if (a == nullptr || a->empty()) {
      error(&n, key, "expected a non-empty array of configuration names");
      throw Bad{};
    }
    std::vector<std::string> out;
    for (const auto& e : *a) out.push_back(string(e, key));
    return out;
  }
  std::string metric_name(const toml::node& n, const std::string& key, const std::string& name) {
    const auto& all = metric_names();
    if (std::find(all.begin(), all.end(), name) != all.end()) return name;
    error(&n, key, "unknown metric \"" + name + "\" (README: metrics)");
    throw Bad{};
  }
  // "METRIC OP NUMBER", OP one of >= > <= <.
  std::optional<Condition> condition(const toml::node& n, const std::string& key, bool required);
  Metric metric(const toml::node& n, const std::string& key);
  Population population(const toml::node& n, const std::string& key);
  Side side(const toml::node& n, const std::string& key, const Side& defaults);
  Test test(const toml::table& t, const std::string& prefix);
  Settings settings(const toml::node& n);
  Claim claim(const toml::node& n, const std::string& prefix, std::set<std::string>& ids);

 private:
  std::string file_;
};

std::optional<Condition> Reader::condition(const toml::node& n, const std::string& key, bool required) {
  const std::string s = string(n, key);
  static const std::pair<const char*, Op> ops[] = {
      {">=", Op::at_least}, {"<=", Op::at_most}, {">", Op::above}, {"<", Op::below}};
  for (const auto& [text, op] : ops) {
    const size_t at = s.find(text);
    if (at == std::string::npos) continue;
    auto trim = [](std::string x) {
      x.erase(0, x.find_first_not_of(' '));
      x.erase(x.find_last_not_of(' ') + 1);
      return x;
    };
    const std::string name = trim(s.substr(0, at)), number = trim(s.substr(at + std::string(text).size()));
    std::istringstream in(number);
    double v = 0.0;
    if (!(in >> v) || !in.eof() || !std::isfinite(v)) {
      error(&n, key, "\"" + number + "\" is not a number (expected \"METRIC OP NUMBER\")");
      throw Bad{};
    }
    return Condition{metric_name(n, key, name), op, v};
  }
  if (!required) return std::nullopt;
  error(&n, key, "\"" + s + "\" is not a condition \"METRIC OP NUMBER\" (OP: >=, >, <=, <)");
  throw Bad{};
}

Metric Reader::metric(const toml::node& n, const std::string& key) {
  if (auto c = condition(n, key, false)) return {c->metric, c};
  return {metric_name(n, key, string(n, key)), std::nullopt};
}

Population Reader::population(const toml::node& n, const std::string& key) {
  const auto* t = n.as_table();
  if (t == nullptr) {
    error(&n, key, "expected a table");
    throw Bad{};
  }
  only_keys(*t, key + ".", {"episodes", "human_modes", "scenarios", "where", "ablations"});
  Population p;
  if (const auto* e = t->get("episodes")) {
    const std::string s = one_of(*e, key + ".episodes", {"all", "random", "scenario"});
    p.episodes = s == "random" ? Episodes::random : s == "scenario" ? Episodes::scenario : Episodes::all;
  }
  if (const auto* m = t->get("human_modes")) {
    const auto* a = m->as_array();
    if (a == nullptr) error(m, key + ".human_modes", "expected an array of integers 1-5");
    for (size_t i = 0; a && i < a->size(); ++i) {
      const auto* v = (*a)[i].as_integer();
      if (v == nullptr || v->get() < 1 || v->get() > 5) {
        error(&(*a)[i], key + ".human_modes", "expected an integer 1-5");
      } else {
        p.human_modes.push_back(int(v->get()));
      }
    }
  }
  if (const auto* s = t->get("scenarios")) p.scenarios = names(*s, key + ".scenarios");
  if (const auto* w = t->get("where")) p.where = condition(*w, key + ".where", true);
  if (const auto* b = t->get("ablations")) {
    if (const auto* v = b->as_boolean()) {
      p.ablations = v->get();
    } else {
      error(b, key + ".ablations", "expected true or false");
    }
  }
  return p;
}

Side Reader::side(const toml::node& n, const std::string& key, const Side& defaults) {
  Side s = defaults;
  if (n.is_string()) {
    s.configurations = {string(n, key)};
    return s;
  }
  if (n.is_array()) {
    s.combine = Combine::every;
    s.configurations = names(n, key);
    return s;
  }
  const auto* t = n.as_table();
  if (t == nullptr) {
    error(&n, key, "expected a configuration name, an array of names or a table");
    throw Bad{};
  }
  only_keys(*t, key + ".", {"config", "every", "pool", "metric", "population"});
  const int forms = int(t->contains("config")) + int(t->contains("every")) + int(t->contains("pool"));
  if (forms != 1) {
    error(&n, key, "needs exactly one of config, every, pool");
    throw Bad{};
  }
  if (const auto* c = t->get("config")) s.configurations = {string(*c, key + ".config")};
  if (const auto* e = t->get("every")) s.combine = Combine::every, s.configurations = names(*e, key + ".every");
  if (const auto* p = t->get("pool")) {
    s.combine = Combine::pooled;
    if (p->is_string()) {
      s.all = one_of(*p, key + ".pool", {"all"}) == "all";
    } else {
      s.configurations = names(*p, key + ".pool");
    }
  }
  if (const auto* m = t->get("metric")) s.metric = metric(*m, key + ".metric");
  if (const auto* p = t->get("population")) s.population = population(*p, key + ".population");
  return s;
}

const std::set<std::string> kTestKeys = {"metric", "population", "aggregate", "compare", "set",    "others",
                                         "best",   "a",          "b",         "margin",  "better", "threshold"};

Test Reader::test(const toml::table& t, const std::string& prefix) {
  Test out;
  out.line = int(t.source().begin.line);
  Side defaults;
  bool ok = true;
  auto get = [&](const char* key, bool required) -> const toml::node* {
    const toml::node* n = t.get(key);
    if (n == nullptr && required) error(&t, prefix + key, "missing key"), ok = false;
    return n;
  };
  auto attempt = [&](auto&& f) {
    try {
      f();
    } catch (const Bad&) {
      ok = false;
    }
  };
  if (const auto* m = get("metric", true)) attempt([&] { defaults.metric = metric(*m, prefix + "metric"); });
  if (const auto* p = get("population", false))
    attempt([&] { defaults.population = population(*p, prefix + "population"); });
  if (const auto* a = get("aggregate", false)) {
    attempt([&] {
      const std::string s = one_of(*a, prefix + "aggregate", {"mean", "iqm", "median"});
      out.aggregate = s == "iqm" ? Aggregate::iqm : s == "median" ? Aggregate::median : Aggregate::mean;
    });
  }
  const toml::node* c = get("compare", true);
  if (c == nullptr) throw Bad{};
  std::string kind;
  attempt([&] {
    kind = one_of(*c, prefix + "compare",
                  {"best_of_set", "less", "greater", "not_worse", "at_least", "at_most", "smaller_gap"});
  });
  if (kind.empty()) throw Bad{};
  static const std::map<std::string, std::pair<Compare, std::set<std::string>>> uses = {
      {"best_of_set", {Compare::best_of_set, {"set", "best"}}},
      {"less", {Compare::less, {"a", "b"}}},
      {"greater", {Compare::greater, {"a", "b"}}},
      {"not_worse", {Compare::not_worse, {"a", "b", "margin", "better"}}},
      {"at_least", {Compare::at_least, {"a", "threshold"}}},
      {"at_most", {Compare::at_most, {"a", "threshold"}}},
      {"smaller_gap", {Compare::smaller_gap, {"a", "b"}}}};
  const auto& [compare, needed] = uses.at(kind);
  out.compare = compare;
  for (const char* k : {"set", "others", "best", "a", "b", "margin", "better", "threshold"}) {
    const bool optional = kind == "best_of_set" && std::string(k) == "others";
    if (needed.count(k) == 0 && !optional && t.contains(k)) {
      error(t.get(k), prefix + k, "not used by compare = \"" + kind + "\""), ok = false;
    }
    if (needed.count(k)) get(k, true);
  }
  if (const auto* s = t.get("set"); s && kind == "best_of_set") {
    attempt(
        [&] { out.a = defaults, out.a.combine = Combine::every, out.a.configurations = names(*s, prefix + "set"); });
    out.b = defaults, out.b.combine = Combine::every, out.b.all = true;
    if (const auto* o = t.get("others"))
      attempt([&] { out.b.configurations = names(*o, prefix + "others"); }), out.b.all = false;
  }
  if (const auto* b = t.get("best"); b && kind == "best_of_set") {
    attempt([&] { out.higher_is_better = one_of(*b, prefix + "best", {"highest", "lowest"}) == "highest"; });
  }
  if (const auto* a = t.get("a"); a && needed.count("a")) attempt([&] { out.a = side(*a, prefix + "a", defaults); });
  if (const auto* b = t.get("b"); b && needed.count("b")) attempt([&] { out.b = side(*b, prefix + "b", defaults); });
  if (kind == "smaller_gap") {
    for (const auto& [k, s] : {std::pair{"a", &out.a}, std::pair{"b", &out.b}}) {
      if (t.contains(k) && (s->combine != Combine::every || s->all || s->configurations.size() != 2)) {
        error(t.get(k), prefix + k, "compare = \"smaller_gap\" takes two configurations: [FIRST, SECOND]"), ok = false;
      }
    }
  }
  if (const auto* m = t.get("margin"); m && needed.count("margin")) {
    attempt([&] {
      out.margin = number(*m, prefix + "margin");
      if (out.margin < 0) error(m, prefix + "margin", "must be >= 0"), ok = false;
    });
  }
  if (const auto* b = t.get("better"); b && needed.count("better")) {
    attempt([&] { out.higher_is_better = one_of(*b, prefix + "better", {"higher", "lower"}) == "higher"; });
  }
  if (const auto* th = t.get("threshold"); th && needed.count("threshold")) {
    attempt([&] { out.threshold = number(*th, prefix + "threshold"); });
  }
  if (!ok) throw Bad{};
  return out;
}

Settings Reader::settings(const toml::node& n) {
  Settings s;
  const auto* t = n.as_table();
  if (t == nullptr) {
    error(&n, "statistics", "expected a table");
    return s;
  }
  only_keys(*t, "statistics.", {"resamples", "confidence", "seed"});
  try {
    if (const auto* r = t->get("resamples")) {
      const auto* i = r->as_integer();
      if (i == nullptr || i->get() < 100 || i->get() > 1000000) {
        error(r, "statistics.resamples", "expected an integer in [100, 1000000]");
      } else {
        s.resamples = int(i->get());
      }
    }
    if (const auto* c = t->get("confidence")) {
      s.confidence = number(*c, "statistics.confidence");
      if (!(s.confidence > 0 && s.confidence < 1)) error(c, "statistics.confidence", "must be in (0, 1)");
    }
    if (const auto* r = t->get("seed")) {
      const auto* i = r->as_integer();
      if (i == nullptr || i->get() < 0) {
        error(r, "statistics.seed", "expected a non-negative integer");
      } else {
        s.seed = uint64_t(i->get());
      }
    }
  } catch (const Bad&) {
  }
  return s;
}

Claim Reader::claim(const toml::node& n, const std::string& prefix, std::set<std::string>& ids) {
  const auto* t = n.as_table();
  if (t == nullptr) {
    error(&n, prefix, "expected a table ([[claim]])");
    throw Bad{};
  }
  std::set<std::string> allowed = kTestKeys;
  allowed.insert({"id", "text", "paper", "also"});
  only_keys(*t, prefix + ".", allowed);
  Claim c;
  c.line = int(t->source().begin.line);
  bool ok = true;
  for (auto [key, field] : {std::pair{"id", &c.id}, {"text", &c.text}, {"paper", &c.paper}}) {
    const toml::node* v = t->get(key);
    if (v == nullptr) {
      error(t, prefix + "." + key, "missing key"), ok = false;
      continue;
    }
    try {
      *field = string(*v, prefix + "." + key);
    } catch (const Bad&) {
      ok = false;
    }
  }
  if (!c.id.empty() && !ids.insert(c.id).second)
    error(t->get("id"), prefix + ".id", "duplicate id \"" + c.id + "\""), ok = false;
  try {
    c.tests.push_back(test(*t, prefix + "."));
  } catch (const Bad&) {
    ok = false;
  }
  if (const auto* also = t->get("also")) {
    const auto* a = also->as_array();
    if (a == nullptr || !a->is_array_of_tables())
      error(also, prefix + ".also", "expected [[claim.also]] tables"), ok = false;
    for (size_t i = 0; a && a->is_array_of_tables() && i < a->size(); ++i) {
      const std::string p = prefix + ".also[" + std::to_string(i + 1) + "].";
      only_keys(*(*a)[i].as_table(), p, kTestKeys);
      try {
        c.tests.push_back(test(*(*a)[i].as_table(), p));
      } catch (const Bad&) {
        ok = false;
      }
    }
  }
  if (!ok) throw Bad{};
  return c;
}

}  // namespace

ClaimsFile parse_claims(std::string_view text, const std::string& file_name) {
  toml::table root;
  try {
    root = toml::parse(text, file_name);
  } catch (const toml::parse_error& e) {
    throw ClaimsError(
        {file_name + ":" + std::to_string(e.source().begin.line) + ": (syntax): " + std::string(e.description())});
  }
  Reader r(file_name);
  ClaimsFile out;
  out.path = file_name;
  r.only_keys(root, "", {"statistics", "claim"});
  if (const auto* s = root.get("statistics")) out.statistics = r.settings(*s);
  const auto* list = root.get("claim");
  if (list == nullptr || !list->is_array_of_tables() || list->as_array()->empty()) {
    r.error(list ? list : &root, "claim", "expected one or more [[claim]] tables");
  } else {
    std::set<std::string> ids;
    const auto& a = *list->as_array();
    for (size_t i = 0; i < a.size(); ++i) {
      try {
        out.claims.push_back(r.claim(a[i], "claim[" + std::to_string(i + 1) + "]", ids));
      } catch (const Bad&) {
      }
    }
  }
  if (!r.errors.empty()) throw ClaimsError(r.errors);
  return out;
}

ClaimsFile load_claims(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ClaimsError({path + ":0: (file): cannot be read"});
  std::ostringstream s;
  s << in.rdbuf();
  return parse_claims(s.str(), path);
}

bool Condition::holds(double x) const {
  switch (op) {
    case Op::at_least:
      return x >= value;
    case Op::above:
      return x > value;
    case Op::at_most:
      return x <= value;
    default:
      return x < value;
  }
}

std::string Metric::label() const {
  if (!indicator) return name;
  static const char* ops[] = {">=", ">", "<=", "<"};
  std::ostringstream s;
  s << "share(" << name << ' ' << ops[int(indicator->op)] << ' ' << indicator->value << ')';
  return s.str();
}

}  // namespace claims
