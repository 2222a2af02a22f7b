#include "core/vision/hsv.h"

#include <algorithm>
#include <stdexcept>

namespace qs {

HsvTables::HsvTables() {
  for (int i = 1; i < 256; ++i) {
    sdiv_[static_cast<std::size_t>(i)] = cv::saturate_cast<int>((255 << kShift) / (1.0 * i));
    hdiv_[static_cast<std::size_t>(i)] = cv::saturate_cast<int>((180 << kShift) / (6.0 * i));
  }
}

const HsvTables& HsvTables::Get() {
  static const HsvTables tables;
  return tables;
}

HsvF BgrToHsvF(float b, float g, float r) {
  HsvF out;
  const float v = std::max(r, std::max(g, b));
  const float c = v - std::min(r, std::min(g, b));
  out.v = v;
  out.s = v > 0.0f ? c / v : 0.0f;
  if (c > 0.0f) {
    float h;
    if (v == r) {
      h = 60.0f * (g - b) / c;
    } else if (v == g) {
      h = 120.0f + 60.0f * (b - r) / c;
    } else {
      h = 240.0f + 60.0f * (r - g) / c;
    }
    if (h < 0.0f) h += 360.0f;
    if (h >= 360.0f) h -= 360.0f;
    out.h_deg = h;
  }
  return out;
}

void BgrToHsvImage(const cv::Mat& bgr, cv::Mat* hsv) {
  if (bgr.empty()) throw std::invalid_argument("BgrToHsvImage: empty image");
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("BgrToHsvImage: expected an 8-bit, 3-channel BGR image");
  const HsvTables& t = HsvTables::Get();
  hsv->create(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3b* out = hsv->ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const Hsv8 p = t.Convert(in[x][0], in[x][1], in[x][2]);
      out[x] = cv::Vec3b(p.h, p.s, p.v);
    }
  }
}

}  // namespace qs
