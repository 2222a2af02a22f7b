#include "core/base/field_spec.h"

#include <cmath>
#include <cstdio>

namespace qs {

bool FieldSpec::Accepts(double x) const {
  if (!std::isfinite(x)) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  if (hi_open ? !(x < hi) : !(x <= hi)) return false;
  return true;
}

bool FieldSpec::Accepts(const std::string& s) const {
  if (choices.empty()) return true;
  for (const auto& c : choices) {
    if (c == s) return true;
  }
  return false;
}

std::string FieldSpec::Expected(bool integer) const {
  if (!choices.empty()) {
    std::string out = "one of ";
    for (std::size_t i = 0; i < choices.size(); ++i) out += (i ? ", '" : "'") + choices[i] + "'";
    return out;
  }
  std::string out = integer ? "an integer" : "a number";
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  auto bound = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return std::string(buf);
  };
  if (has_lo && has_hi) {
    out += std::string(" in ") + (lo_open ? "(" : "[") + bound(lo) + ", " + bound(hi) +
           (hi_open ? ")" : "]");
  } else if (has_lo) {
    out += (lo_open ? " > " : " >= ") + bound(lo);
  } else if (has_hi) {
    out += (hi_open ? " < " : " <= ") + bound(hi);
  }
  return out;
}

}  // namespace qs
