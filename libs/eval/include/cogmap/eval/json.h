#pragma once
// A minimal ordered JSON value for writing metrics files (keys keep insertion order, so
// metrics.json diffs stay readable). Writing only; numbers that are not finite become null.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace cogmap::eval {

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  Json() = default;
  Json(bool b) : type_(Type::kBool), bool_(b) {}                      // NOLINT
  Json(double d) : type_(Type::kNumber), number_(d) {}                // NOLINT
  Json(int i) : type_(Type::kNumber), number_(i), integral_(true) {}  // NOLINT
  Json(std::int64_t i)
      : type_(Type::kNumber), number_(static_cast<double>(i)), integral_(true) {}  // NOLINT
  Json(std::uint64_t i)
      : type_(Type::kNumber), number_(static_cast<double>(i)), integral_(true) {}  // NOLINT
  Json(const char* s) : type_(Type::kString), string_(s) {}                        // NOLINT
  Json(std::string s) : type_(Type::kString), string_(std::move(s)) {}             // NOLINT

  static Json Array() {
    Json j;
    j.type_ = Type::kArray;
    return j;
  }
  static Json Object() {
    Json j;
    j.type_ = Type::kObject;
    return j;
  }

  // Object access: inserts the key (in order) when absent. Turns a null into an object.
  Json& operator[](const std::string& key);
  // Array append. Turns a null into an array.
  void push_back(Json value);

  Type type() const { return type_; }
  // Serialises with `indent` spaces per level (0 = one line).
  std::string Dump(int indent = 2) const;

 private:
  void DumpTo(std::string* out, int indent, int level) const;

  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  bool integral_ = false;
  std::string string_;
  std::vector<Json> array_;
  std::vector<std::pair<std::string, Json>> object_;
};

// JSON string literal with escapes.
std::string JsonQuote(const std::string& s);

}  // namespace cogmap::eval
