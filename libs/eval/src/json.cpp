#include "cogmap/eval/json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace cogmap::eval {
namespace {

// The double closest to `v` printed with 10 significant digits: nlohmann writes the shortest
// form that reads back exactly, so that is the 10-digit text (or a shorter one).
double TenDigits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return std::strtod(buf, nullptr);
}

void RoundFloats(Json* j) {
  if (j->is_number_float()) {
    const double v = j->get<double>();
    if (std::isfinite(v)) *j = TenDigits(v);
  } else if (j->is_structured()) {
    for (auto& child : *j) RoundFloats(&child);
  }
}

}  // namespace

std::string DumpJson(const Json& j, int indent) {
  Json rounded = j;
  RoundFloats(&rounded);
  return rounded.dump(indent, ' ', false, Json::error_handler_t::replace);
}

}  // namespace cogmap::eval
