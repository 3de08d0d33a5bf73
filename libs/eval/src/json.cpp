#include "cogmap/eval/json.h"

#include <cmath>
#include <cstdio>

namespace cogmap::eval {

Json& Json::operator[](const std::string& key) {
  if (type_ == Type::kNull) type_ = Type::kObject;
  for (auto& kv : object_) {
    if (kv.first == key) return kv.second;
  }
  object_.emplace_back(key, Json());
  return object_.back().second;
}

void Json::push_back(Json value) {
  if (type_ == Type::kNull) type_ = Type::kArray;
  array_.push_back(std::move(value));
}

std::string JsonQuote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

namespace {
std::string FormatNumber(double v, bool integral) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  if (integral && std::fabs(v) < 9e15) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.10g", v);
  }
  return buf;
}
}  // namespace

std::string Json::Dump(int indent) const {
  std::string out;
  DumpTo(&out, indent, 0);
  return out;
}

void Json::DumpTo(std::string* out, int indent, int level) const {
  const std::string pad =
      indent > 0 ? std::string(static_cast<size_t>(indent * (level + 1)), ' ') : "";
  const std::string close_pad =
      indent > 0 ? std::string(static_cast<size_t>(indent * level), ' ') : "";
  const std::string nl = indent > 0 ? "\n" : "";
  switch (type_) {
    case Type::kNull:
      *out += "null";
      return;
    case Type::kBool:
      *out += bool_ ? "true" : "false";
      return;
    case Type::kNumber:
      *out += FormatNumber(number_, integral_);
      return;
    case Type::kString:
      *out += JsonQuote(string_);
      return;
    case Type::kArray: {
      if (array_.empty()) {
        *out += "[]";
        return;
      }
      // Arrays of scalars stay on one line: per-frame tables are long.
      bool scalars = true;
      for (const auto& v : array_) scalars &= v.type_ != Type::kArray && v.type_ != Type::kObject;
      *out += "[";
      for (size_t i = 0; i < array_.size(); ++i) {
        if (i) *out += scalars ? ", " : ",";
        if (!scalars) *out += nl + pad;
        array_[i].DumpTo(out, indent, level + 1);
      }
      if (!scalars) *out += nl + close_pad;
      *out += "]";
      return;
    }
    case Type::kObject: {
      if (object_.empty()) {
        *out += "{}";
        return;
      }
      *out += "{";
      for (size_t i = 0; i < object_.size(); ++i) {
        if (i) *out += ",";
        *out += nl + pad + JsonQuote(object_[i].first) + (indent > 0 ? ": " : ":");
        object_[i].second.DumpTo(out, indent, level + 1);
      }
      *out += nl + close_pad + "}";
      return;
    }
  }
}

}  // namespace cogmap::eval
