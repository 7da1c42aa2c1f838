// Typed settings and their manifest keys, bound once. A settings struct
// lists its fields in a table: the key's name under a prefix (which is also
// the job parameter's name), the member that holds it, its meaning and range.
// The key table (validation, `runner keys`) takes each key's type from its
// member and its default from a default-constructed struct, so a key's name
// is written once (in its table) and its default once (the member's
// initializer, or the library config the member belongs to).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/manifest.h"

namespace runner::settings {

template <class T>
constexpr KeyType key_type() {
  if constexpr (std::is_same_v<T, bool>) return KeyType::kBool;
  else if constexpr (std::is_integral_v<T>) return KeyType::kInt;
  else if constexpr (std::is_floating_point_v<T>) return KeyType::kFloat;
  else if constexpr (std::is_same_v<T, std::string>) return KeyType::kString;
  else if constexpr (std::is_same_v<T, std::vector<int>>) return KeyType::kIntList;
  else if constexpr (std::is_same_v<T, std::vector<double>>) return KeyType::kFloatList;
  else {
    static_assert(std::is_same_v<T, std::vector<std::string>>, "no key type for this member");
    return KeyType::kStringList;
  }
}

// Integers enter JSON as signed, as the manifest reads them: a size_t member
// gives the same job parameters as an int one.
template <class T>
nlohmann::json to_json_value(const T& v) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) return nlohmann::json(int64_t(v));
  else return nlohmann::json(v);
}

template <class S>
struct Field {
  std::string name;
  KeyType type = KeyType::kBool;
  std::function<nlohmann::json(const S&)> get;
  std::function<void(S&, const nlohmann::json&)> set;
  std::function<const void*(const S&)> address;  // of the member: which field a member pointer names
  std::string doc;
  std::optional<double> min, max;
  std::vector<std::string> choices;
  bool is_path = false;
  bool required = false;
  // Absent from job parameters while at its default: a key added after jobs
  // were planned without it leaves those jobs' keys as they were.
  bool omit_at_default = false;
  // Its default is the paper's value (Table I, Sec. III-D, IV-C): a run that
  // sets another one departs from the paper, and its report says so.
  bool paper_default = false;

  Field one_of(std::vector<std::string> c) && { choices = std::move(c); return std::move(*this); }
  Field path() && { is_path = true; return std::move(*this); }
  Field no_default() && { required = true; return std::move(*this); }
  Field omitted_at_default() && { omit_at_default = true; return std::move(*this); }
  Field the_papers_default() && { paper_default = true; return std::move(*this); }
};

template <class S>
using Fields = std::vector<Field<S>>;

// A field of member `member`, range [min, max] for numbers and list elements.
template <class S, class T>
Field<S> field(std::string name, T S::*member, std::string doc, std::optional<double> min = std::nullopt,
               std::optional<double> max = std::nullopt) {
  Field<S> f;
  f.name = std::move(name);
  f.type = key_type<T>();
  f.get = [member](const S& s) { return to_json_value(s.*member); };
  f.set = [member](S& s, const nlohmann::json& v) { s.*member = v.get<T>(); };
  f.address = [member](const S& s) -> const void* { return &(s.*member); };
  f.doc = std::move(doc);
  f.min = min;
  f.max = max;
  return f;
}

// A field of a member's member (TrainSettings::td3 -> learn::Td3Config::lr_actor).
template <class S, class Sub, class T>
Field<S> field(std::string name, Sub S::*sub, T Sub::*member, std::string doc,
               std::optional<double> min = std::nullopt, std::optional<double> max = std::nullopt) {
  Field<S> f;
  f.name = std::move(name);
  f.type = key_type<T>();
  f.get = [sub, member](const S& s) { return to_json_value(s.*sub.*member); };
  f.set = [sub, member](S& s, const nlohmann::json& v) { s.*sub.*member = v.get<T>(); };
  f.address = [sub, member](const S& s) -> const void* { return &(s.*sub.*member); };
  f.doc = std::move(doc);
  f.min = min;
  f.max = max;
  return f;
}

// The fields' keys under `prefix` ("train", "controllers.*"), defaults from `defaults`.
template <class S>
void append_keys(Schema& schema, const std::string& prefix, const Fields<S>& fields, const S& defaults = S{}) {
  for (const Field<S>& f : fields) {
    schema.push_back({prefix + "." + f.name, f.type, f.required ? nlohmann::json() : f.get(defaults), f.doc, f.min,
                      f.max, f.choices, f.is_path});
  }
}

// The fields' values from a validated manifest (defaults filled in), under
// `prefix` ("train", "controllers.VAE-HA").
template <class S>
void read(const Manifest& m, const std::string& prefix, const Fields<S>& fields, S& s) {
  for (const Field<S>& f : fields) f.set(s, m.at(prefix + "." + f.name));
}

// The fields as job parameters, one entry each (none for a field at its
// default that is omitted there).
template <class S>
void write_params(const S& s, const Fields<S>& fields, nlohmann::json& params, const S& defaults = S{}) {
  for (const Field<S>& f : fields) {
    nlohmann::json v = f.get(s);
    if (f.omit_at_default && v == f.get(defaults)) continue;
    params[f.name] = std::move(v);
  }
}

// The inverse of write_params: every field is required, except those omitted
// at their default, which keep the struct's value when absent.
template <class S>
void read_params(const nlohmann::json& params, const Fields<S>& fields, S& s) {
  for (const Field<S>& f : fields) {
    if (f.omit_at_default && !params.contains(f.name)) continue;
    f.set(s, params.at(f.name));
  }
}

// Where `s` departs from the paper: each field whose default is the paper's
// value and whose value in `s` is another, as {key, value, paper's value, doc}.
struct Departure {
  std::string key;
  nlohmann::json value, paper;
  std::string doc;
};
template <class S>
std::vector<Departure> departures(const std::string& prefix, const Fields<S>& fields, const S& s,
                                  const S& defaults = S{}) {
  std::vector<Departure> out;
  for (const Field<S>& f : fields) {
    if (!f.paper_default) continue;
    nlohmann::json value = f.get(s), paper = f.get(defaults);
    if (value != paper) out.push_back({prefix + "." + f.name, std::move(value), std::move(paper), f.doc});
  }
  return out;
}

// The full key of the field that holds `member` (or `sub`'s `member`), for
// errors and for code that sets a key: "train.human_modes".
template <class S>
std::string key_of_address(const std::string& prefix, const Fields<S>& fields, const S& probe, const void* address) {
  for (const Field<S>& f : fields) {
    if (f.address(probe) == address) return prefix + "." + f.name;
  }
  throw std::logic_error("settings: no field of " + prefix + " holds this member");
}
template <class S, class T>
std::string key_of(const std::string& prefix, const Fields<S>& fields, T S::*member) {
  static const S probe{};
  return key_of_address(prefix, fields, probe, &(probe.*member));
}
template <class S, class Sub, class T>
std::string key_of(const std::string& prefix, const Fields<S>& fields, Sub S::*sub, T Sub::*member) {
  static const S probe{};
  return key_of_address(prefix, fields, probe, &(probe.*sub.*member));
}

// A table of a member's struct as fields of the outer one (the td3 keys as train's).
template <class S, class Sub>
Fields<S> lift(const Fields<Sub>& inner, Sub S::*sub) {
  Fields<S> out;
  for (const Field<Sub>& f : inner) {
    Field<S> g;
    g.name = f.name;
    g.type = f.type;
    g.doc = f.doc;
    g.min = f.min;
    g.max = f.max;
    g.choices = f.choices;
    g.is_path = f.is_path;
    g.required = f.required;
    g.omit_at_default = f.omit_at_default;
    g.paper_default = f.paper_default;
    g.get = [get = f.get, sub](const S& s) { return get(s.*sub); };
    g.set = [set = f.set, sub](S& s, const nlohmann::json& v) { set(s.*sub, v); };
    g.address = [address = f.address, sub](const S& s) { return address(s.*sub); };
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace runner::settings
