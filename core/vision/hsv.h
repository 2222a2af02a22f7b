// RGB -> HSV by the seed paper's eq. 4, written correctly.
//
// The paper's eq. 4 divides the hue by S; the correct divisor is the chroma C = V - min(R, G, B),
// and its green sector starts at 120 deg, not 180:
//   V = max(R, G, B),  C = V - min(R, G, B),  S = C / V (S = 0 when V = 0)
//   H = 60 (G - B) / C        if V = R   (then + 360 when negative)
//   H = 120 + 60 (B - R) / C  if V = G
//   H = 240 + 60 (R - G) / C  if V = B   (H = 0 when C = 0)
//
// Two forms:
// - BgrToHsv8: OpenCV's 8-bit scale (H in [0, 180) as degrees / 2, S and V in [0, 255]), computed
//   with the same 12-bit fixed-point reciprocals as cv::cvtColor(COLOR_BGR2HSV), so it equals
//   OpenCV's output exactly on all 2^24 colours (tests/vision/hsv_test.cpp checks every one).
//   The mask of the fast segmenter is therefore identical to cvtColor + inRange.
// - BgrToHsvF: floating point, H in [0, 360) deg, S and V in [0, 1] from inputs in [0, 1];
//   rounded to the 8-bit scale it is within 1 unit of OpenCV everywhere.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

namespace qs {

struct Hsv8 {
  std::uint8_t h = 0;  // [0, 179]
  std::uint8_t s = 0;  // [0, 255]
  std::uint8_t v = 0;  // [0, 255]
};

struct HsvF {
  float h_deg = 0.0f;  // [0, 360)
  float s = 0.0f;      // [0, 1]
  float v = 0.0f;      // [0, 1]
};

// The 12-bit reciprocal tables of the 8-bit conversion: built once, immutable.
class HsvTables {
 public:
  static const HsvTables& Get();
  Hsv8 Convert(int b, int g, int r) const {
    const int v = std::max(r, std::max(g, b));
    const int diff = v - std::min(r, std::min(g, b));
    const int vr = v == r ? -1 : 0, vg = v == g ? -1 : 0;
    const int s = (diff * sdiv_[static_cast<std::size_t>(v)] + (1 << (kShift - 1))) >> kShift;
    int h = (vr & (g - b)) + (~vr & ((vg & (b - r + 2 * diff)) + ((~vg) & (r - g + 4 * diff))));
    h = (h * hdiv_[static_cast<std::size_t>(diff)] + (1 << (kShift - 1))) >> kShift;
    h += h < 0 ? 180 : 0;
    return {static_cast<std::uint8_t>(h), static_cast<std::uint8_t>(s), static_cast<std::uint8_t>(v)};
  }

 private:
  HsvTables();
  static constexpr int kShift = 12;
  std::array<int, 256> sdiv_{};  // round(255 * 2^12 / v)
  std::array<int, 256> hdiv_{};  // round(180 * 2^12 / (6 * chroma))
};

inline Hsv8 BgrToHsv8(std::uint8_t b, std::uint8_t g, std::uint8_t r) { return HsvTables::Get().Convert(b, g, r); }

HsvF BgrToHsvF(float b, float g, float r);

// Whole image: CV_8UC3 BGR in, CV_8UC3 HSV (8-bit scale) out. Throws std::invalid_argument for
// an empty image or another type.
void BgrToHsvImage(const cv::Mat& bgr, cv::Mat* hsv);

}  // namespace qs
