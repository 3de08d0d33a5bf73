#include "cogmap/config/reader.h"

#include <fstream>
#include <sstream>

namespace cogmap::config {

std::string Issue::ToString() const {
  std::ostringstream os;
  os << file;
  if (line > 0) os << ":" << line;
  os << ": ";
  if (!key.empty()) os << "'" << key << "': ";
  os << message;
  return os.str();
}

namespace {
std::string JoinIssues(const std::vector<Issue>& issues) {
  std::ostringstream os;
  for (std::size_t i = 0; i < issues.size(); ++i) {
    if (i) os << "\n";
    os << issues[i].ToString();
  }
  return os.str();
}
}  // namespace

ConfigError::ConfigError(std::vector<Issue> issues)
    : std::runtime_error(JoinIssues(issues)), issues_(std::move(issues)) {}

Reader::Reader(std::shared_ptr<State> state, YAML::Node node, std::string path)
    : state_(std::move(state)), node_(std::move(node)), path_(std::move(path)) {}

Reader Reader::FromString(const std::string& yaml, const std::string& name) {
  auto state = std::make_shared<State>();
  state->file = name;
  try {
    state->root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw ConfigError({{name, e.mark.line + 1, "", "invalid YAML: " + e.msg}});
  }
  if (state->root.IsNull()) state->root = YAML::Node(YAML::NodeType::Map);
  if (!state->root.IsMap()) {
    throw ConfigError({{name, 1, "", "top level must be a map of keys"}});
  }
  return Reader(state, state->root, "");
}

Reader Reader::FromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError({{path, 0, "", "cannot open config file"}});
  std::stringstream ss;
  ss << in.rdbuf();
  // An empty file would silently give every region its in-code defaults, which are not
  // config/default.yaml's: almost always a truncated copy or a wrong path.
  Reader reader = FromString(ss.str(), path);
  if (reader.state_->root.size() == 0) throw ConfigError({{path, 0, "", "config file is empty"}});
  return reader;
}

Reader Reader::Empty(const std::string& name) { return FromString("{}", name); }

std::string Reader::PathOf(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int Reader::LineOf(const YAML::Node& n) const {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

void Reader::AddIssue(const YAML::Node& n, const std::string& key, const std::string& message) {
  state_->issues.push_back({state_->file, LineOf(n.IsDefined() ? n : node_), PathOf(key), message});
}

bool Reader::Has(const std::string& key) const { return node_.IsMap() && node_[key]; }

void Reader::Fail(const std::string& key, const std::string& message) {
  YAML::Node n = Has(key) ? node_[key] : node_;
  AddIssue(n, key, message);
}

void Reader::GetChoice(const std::string& key, std::string* out,
                       const std::vector<std::string>& choices) {
  state_->asked.insert(PathOf(key));
  std::string v = *out;
  if (!Has(key)) return;
  Get(key, &v);
  for (const auto& c : choices) {
    if (c == v) {
      *out = v;
      return;
    }
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  AddIssue(node_[key], key, "'" + v + "' is not one of: " + list);
}

Reader Reader::Child(const std::string& key) {
  state_->asked.insert(PathOf(key));
  if (!Has(key)) return Reader(state_, YAML::Node(YAML::NodeType::Map), PathOf(key));
  state_->used.insert(PathOf(key));
  YAML::Node n = node_[key];
  if (!n.IsMap()) {
    AddIssue(n, key, "expected a map of keys");
    return Reader(state_, YAML::Node(YAML::NodeType::Map), PathOf(key));
  }
  return Reader(state_, n, PathOf(key));
}

std::vector<Reader> Reader::Sequence(const std::string& key) {
  std::vector<Reader> out;
  state_->asked.insert(PathOf(key));
  if (!Has(key)) return out;
  state_->used.insert(PathOf(key));
  YAML::Node n = node_[key];
  if (!n.IsSequence()) {
    AddIssue(n, key, "expected a sequence");
    return out;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = PathOf(key) + "[" + std::to_string(i) + "]";
    state_->used.insert(p);
    if (!n[i].IsMap()) {
      AddIssue(n[i], key + "[" + std::to_string(i) + "]", "expected a map of keys");
      continue;
    }
    out.push_back(Reader(state_, n[i], p));
  }
  return out;
}

void Reader::Skip(const std::string& key) {
  if (Has(key)) state_->used.insert(PathOf(key) + "/*");
}

std::vector<std::string> Reader::Unset() const {
  std::vector<std::string> unset;
  for (const auto& p : state_->asked) {
    if (!state_->used.count(p)) unset.push_back(p);
  }
  return unset;
}

std::vector<std::string> Reader::Differing() const {
  return {state_->differing.begin(), state_->differing.end()};
}

std::vector<std::string> Reader::Keys() const {
  std::vector<std::string> keys;
  if (!node_.IsMap()) return keys;
  for (const auto& kv : node_) keys.push_back(kv.first.as<std::string>());
  return keys;
}

void Reader::CollectUnknown(const YAML::Node& n, const std::string& path) {
  if (n.IsMap()) {
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      const std::string p = path.empty() ? key : path + "." + key;
      if (state_->used.count(p + "/*")) continue;
      if (!state_->used.count(p)) {
        state_->issues.push_back({state_->file, LineOf(kv.first), p, "unknown key"});
        continue;
      }
      CollectUnknown(kv.second, p);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if (state_->used.count(p)) CollectUnknown(n[i], p);
    }
  }
}

void Reader::Check() {
  CollectUnknown(state_->root, "");
  if (!state_->issues.empty()) throw ConfigError(state_->issues);
}

}  // namespace cogmap::config
