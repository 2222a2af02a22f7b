// HsvThresholds: the colour window that segments the landmark, on OpenCV's 8-bit HSV scale
// (H in [0, 179], twice-degrees; S and V in [0, 255]).
//
// Hue wraps: h_lo > h_hi means the window crosses 0, as red does (e.g. 170..10 takes
// 170..179 and 0..10). Saturation and value windows do not wrap (s_lo <= s_hi, v_lo <= v_hi).
// Validate() throws std::invalid_argument naming the field.
#pragma once

#include <string>

#include "core/base/field_spec.h"

namespace qs {

struct HsvThresholds {
  int h_lo = 170;
  int h_hi = 3;
  int s_lo = 120;
  int s_hi = 255;
  int v_lo = 70;
  int v_hi = 255;

  bool WrapsHue() const { return h_lo > h_hi; }
  bool Contains(int h, int s, int v) const;
  void Validate(const std::string& prefix = "") const;

  template <class V>
  void Fields(V& v) {
    v.Field("h_lo", h_lo, FieldSpec::Closed(0, 179, "lowest hue (OpenCV 0..179); h_lo > h_hi wraps through 0"));
    v.Field("h_hi", h_hi, FieldSpec::Closed(0, 179, "highest hue (OpenCV 0..179)"));
    v.Field("s_lo", s_lo, FieldSpec::Closed(0, 255, "lowest saturation (0..255)"));
    v.Field("s_hi", s_hi, FieldSpec::Closed(0, 255, "highest saturation (0..255)"));
    v.Field("v_lo", v_lo, FieldSpec::Closed(0, 255, "lowest value (0..255)"));
    v.Field("v_hi", v_hi, FieldSpec::Closed(0, 255, "highest value (0..255)"));
  }
};

}  // namespace qs
