#pragma once
// Strict YAML options reader: every key must be read exactly by the options it belongs to.
// Unknown keys, wrong types and out-of-range values are collected (file, line, key) and
// reported all at once by Reader::Check(), before anything starts.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace cogmap::config {

// The spellings of an enum's values in config files and on command lines: one table per enum,
// so that a value is named in one place and compared as a value everywhere else.
template <typename E>
using EnumNames = std::vector<std::pair<std::string, E>>;

// The spelling of `value` ("" when the table lacks it).
template <typename E>
std::string NameOf(E value, const EnumNames<E>& names) {
  for (const auto& [name, v] : names) {
    if (v == value) return name;
  }
  return "";
}
// The value spelled `name`, if any.
template <typename E>
std::optional<E> ValueOf(const std::string& name, const EnumNames<E>& names) {
  for (const auto& [n, v] : names) {
    if (n == name) return v;
  }
  return std::nullopt;
}
// The spellings in table order (for GetChoice and command-line checks).
template <typename E>
std::vector<std::string> Spellings(const EnumNames<E>& names) {
  std::vector<std::string> out;
  for (const auto& entry : names) out.push_back(entry.first);
  return out;
}

struct Issue {
  std::string file;
  int line = 0;  // 1-based; 0 when unknown
  std::string key;
  std::string message;
  std::string ToString() const;
};

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<Issue> issues);
  const std::vector<Issue>& issues() const { return issues_; }

 private:
  std::vector<Issue> issues_;
};

class Reader {
 public:
  // Throws ConfigError when the file cannot be read or is not valid YAML.
  static Reader FromFile(const std::string& path);
  static Reader FromString(const std::string& yaml, const std::string& name = "<inline>");
  // An empty map (all defaults).
  static Reader Empty(const std::string& name = "<defaults>");

  bool Has(const std::string& key) const;
  // Reads an optional scalar or scalar sequence; an absent key keeps the in-class default.
  template <typename T>
  void Get(const std::string& key, T* out);
  // As Get, and records an error when the value is outside [lo, hi].
  template <typename T>
  void Get(const std::string& key, T* out, T lo, T hi);
  // Reads a string that must be one of `choices`.
  void GetChoice(const std::string& key, std::string* out, const std::vector<std::string>& choices);
  // Reads a string that must spell one of `names` and stores its value; anything else is an
  // error naming the key and the allowed spellings (the value keeps its default).
  template <typename E>
  void GetEnum(const std::string& key, E* out, const EnumNames<E>& names) {
    std::string spelled = NameOf(*out, names);
    GetChoice(key, &spelled, Spellings(names));
    if (auto v = ValueOf(spelled, names)) *out = *v;
  }
  // A nested map; an absent key gives an empty child (all defaults).
  Reader Child(const std::string& key);
  // Elements of a sequence of maps.
  std::vector<Reader> Sequence(const std::string& key);
  // Marks the whole subtree of `key` as consumed (for sections owned by another parser).
  void Skip(const std::string& key);
  // Top-level keys present in this map.
  std::vector<std::string> Keys() const;
  // Keys an options parser asked for (Get, GetChoice, Child, Sequence) that the file does not
  // set, as dotted paths, sorted: empty when a config file spells out every option.
  std::vector<std::string> Unset() const;
  // Keys the file sets to another value than the options held when they asked, as dotted
  // paths, sorted. Parsed into default-constructed options, these are the options whose in-code
  // default differs from the file, i.e. what a tool run without that file would do differently.
  std::vector<std::string> Differing() const;

  // Adds an error at this map's key `key` (for cross-field checks in options parsers).
  void Fail(const std::string& key, const std::string& message);
  // Adds unknown-key errors for every key not consumed below the root, then throws
  // ConfigError if any error was recorded. Call once on the root reader.
  void Check();
  const std::string& file() const { return state_->file; }

 private:
  struct State {
    std::string file;
    YAML::Node root;
    std::set<std::string> used;
    std::set<std::string> asked;      ///< every key a parser asked for, present or not
    std::set<std::string> differing;  ///< keys set to another value than the options held
    std::vector<Issue> issues;
  };
  Reader(std::shared_ptr<State> state, YAML::Node node, std::string path);
  std::string PathOf(const std::string& key) const;
  int LineOf(const YAML::Node& n) const;
  void AddIssue(const YAML::Node& n, const std::string& key, const std::string& message);
  void CollectUnknown(const YAML::Node& n, const std::string& path);
  template <typename T>
  bool Convert(const YAML::Node& n, const std::string& key, T* out);

  std::shared_ptr<State> state_;
  YAML::Node node_;
  std::string path_;
};

// Options types provide `void ReadOptions(Reader&, T*)` found by ADL.
template <typename T>
T Parse(Reader& reader) {
  T options;
  ReadOptions(reader, &options);
  return options;
}
template <typename T>
T ParseString(const std::string& yaml) {
  Reader r = Reader::FromString(yaml);
  T options = Parse<T>(r);
  r.Check();
  return options;
}
template <typename T>
T ParseFile(const std::string& path) {
  Reader r = Reader::FromFile(path);
  T options = Parse<T>(r);
  r.Check();
  return options;
}
// Parses the section `section` of a whole-system config file; other top-level sections are
// left to their own parsers (but must be known region names: see KnownSections()).
inline const std::vector<std::string>& KnownSections() {
  static const std::vector<std::string> kSections{"player", "vo",   "oracle", "localview",
                                                  "hd",     "grid", "dg",     "expmap",
                                                  "synth",  "viz",  "run",    "bvc"};
  return kSections;
}
template <typename T>
T ParseSection(const std::string& path, const std::string& section) {
  Reader r = path.empty() ? Reader::Empty() : Reader::FromFile(path);
  Reader child = r.Child(section);
  T options = Parse<T>(child);
  for (const auto& k : r.Keys()) {
    const auto& known = KnownSections();
    if (k != section && std::find(known.begin(), known.end(), k) != known.end()) r.Skip(k);
  }
  r.Check();
  return options;
}

// ---- implementation of templates ----
namespace detail {
template <typename T>
struct IsVector : std::false_type {};
template <typename T>
struct IsVector<std::vector<T>> : std::true_type {};
template <typename T>
std::string TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "a boolean";
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) return "an integer";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  return "a value";
}
}  // namespace detail

template <typename T>
bool Reader::Convert(const YAML::Node& n, const std::string& key, T* out) {
  if constexpr (detail::IsVector<T>::value) {
    if (!n.IsSequence()) {
      AddIssue(n, key, "expected a sequence");
      return false;
    }
    T values;
    for (std::size_t i = 0; i < n.size(); ++i) {
      typename T::value_type v{};
      if (!Convert(n[i], key + "[" + std::to_string(i) + "]", &v)) return false;
      values.push_back(v);
    }
    *out = values;
    return true;
  } else {
    if (!n.IsScalar()) {
      AddIssue(n, key, "expected " + detail::TypeName<T>());
      return false;
    }
    try {
      if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
        // yaml-cpp happily truncates 1.5 to an int; refuse it.
        const std::string s = n.Scalar();
        if (s.find_first_of(".eE") != std::string::npos && s.find("0x") == std::string::npos) {
          AddIssue(n, key, "expected an integer, got '" + s + "'");
          return false;
        }
      }
      const T v = n.as<T>();
      if constexpr (std::is_floating_point_v<T>) {
        // yaml-cpp reads .nan and .inf; no option of any region means either.
        if (!std::isfinite(v)) {
          AddIssue(n, key, "expected a finite number, got '" + n.Scalar() + "'");
          return false;
        }
      }
      *out = v;
      return true;
    } catch (const YAML::Exception&) {
      AddIssue(n, key, "expected " + detail::TypeName<T>() + ", got '" + n.Scalar() + "'");
      return false;
    }
  }
}

template <typename T>
void Reader::Get(const std::string& key, T* out) {
  state_->asked.insert(PathOf(key));
  if (!node_.IsMap() || !node_[key]) return;
  state_->used.insert(PathOf(key));
  const T before = *out;
  if (Convert(node_[key], key, out) && !(*out == before)) state_->differing.insert(PathOf(key));
}

template <typename T>
void Reader::Get(const std::string& key, T* out, T lo, T hi) {
  state_->asked.insert(PathOf(key));
  if (!node_.IsMap() || !node_[key]) return;
  state_->used.insert(PathOf(key));
  T v = *out;
  if (!Convert(node_[key], key, &v)) return;
  if (!(v >= lo && v <= hi)) {  // (also false for NaN)
    AddIssue(node_[key], key,
             "value " + node_[key].Scalar() + " out of range [" + YAML::Node(lo).Scalar() + ", " +
                 YAML::Node(hi).Scalar() + "]");
    return;
  }
  if (!(v == *out)) state_->differing.insert(PathOf(key));
  *out = v;
}

}  // namespace cogmap::config
