// FieldSpec: what a configuration field accepts (a numeric interval or a list of choices) and
// what it means, in one place, so that the YAML loader, the YAML writer and the UI's config panel
// all read the same description.
//
// Config structs describe their fields once, in a member template
//   template <class V> void Fields(V& v) { v.Field("fov_x_deg", fov_x_deg, FieldSpec::Open(0, 180, "...")); }
// and v.Section("camera", camera) for nested structs. A visitor implements Field() for the
// scalar types it supports and Section() for nesting.
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace qs {

struct FieldSpec {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  std::vector<std::string> choices;  // strings only; empty: any string
  std::string doc;                   // meaning and unit, written as the YAML comment

  static FieldSpec Closed(double lo, double hi, std::string doc) {
    FieldSpec s;
    s.lo = lo;
    s.hi = hi;
    s.doc = std::move(doc);
    return s;
  }
  static FieldSpec Open(double lo, double hi, std::string doc) {
    FieldSpec s = Closed(lo, hi, std::move(doc));
    s.lo_open = s.hi_open = true;
    return s;
  }
  static FieldSpec Positive(std::string doc) {
    FieldSpec s = Closed(0, std::numeric_limits<double>::infinity(), std::move(doc));
    s.lo_open = true;
    return s;
  }
  static FieldSpec Any(std::string doc) {
    FieldSpec s;
    s.doc = std::move(doc);
    return s;
  }
  static FieldSpec OneOf(std::vector<std::string> choices, std::string doc) {
    FieldSpec s;
    s.choices = std::move(choices);
    s.doc = std::move(doc);
    return s;
  }

  bool Accepts(double x) const;
  bool Accepts(const std::string& s) const;
  // "a number in (0, 180]", "one of 'paper', 'cf2x'"; integer = true says "an integer".
  std::string Expected(bool integer = false) const;
};

}  // namespace qs
