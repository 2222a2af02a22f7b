#include "core/vision/hsv_thresholds.h"

#include <stdexcept>

namespace qs {

bool HsvThresholds::Contains(int h, int s, int v) const {
  const bool hue_in = WrapsHue() ? (h >= h_lo || h <= h_hi) : (h >= h_lo && h <= h_hi);
  return hue_in && s >= s_lo && s <= s_hi && v >= v_lo && v <= v_hi;
}

void HsvThresholds::Validate(const std::string& prefix) const {
  auto in = [&](int x, int lo, int hi, const char* name) {
    if (x < lo || x > hi) {
      throw std::invalid_argument(prefix + name + ": expected an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                                  std::to_string(x));
    }
  };
  in(h_lo, 0, 179, "h_lo");
  in(h_hi, 0, 179, "h_hi");
  in(s_lo, 0, 255, "s_lo");
  in(s_hi, 0, 255, "s_hi");
  in(v_lo, 0, 255, "v_lo");
  in(v_hi, 0, 255, "v_hi");
  if (s_lo > s_hi) {
    throw std::invalid_argument(prefix + "s_lo: expected s_lo <= s_hi (saturation does not wrap)");
  }
  if (v_lo > v_hi) {
    throw std::invalid_argument(prefix + "v_lo: expected v_lo <= v_hi (value does not wrap)");
  }
}

}  // namespace qs
