#pragma once
// What became of a sample offered to a region's joiner slot (Region::Input): stored, a second
// sample for the same input of a frame (counted as a duplicate), or malformed (dropped, counted
// in Health as bad, with the reason logged).
#include <string>
#include <utility>

namespace cogmap::services {

struct FillResult {
  enum class Kind { kStored, kDuplicate, kMalformed };
  Kind kind = Kind::kStored;
  std::string why;  ///< kMalformed: what is wrong with the sample

  static FillResult Stored() { return {}; }
  static FillResult Duplicate() { return {Kind::kDuplicate, ""}; }
  static FillResult Malformed(std::string why) { return {Kind::kMalformed, std::move(why)}; }
};

}  // namespace cogmap::services
