#include "core/vision/segmenter.h"

#include <opencv2/core/hal/intrin.hpp>
#include <stdexcept>

#include "core/vision/hsv.h"

namespace qs {

HsvSegmenter::HsvSegmenter(const HsvThresholds& thresholds) : thresholds_(thresholds) {
  thresholds_.Validate("hsv.");
  table_.assign(std::size_t{1} << 18, 0);
  const HsvTables& hsv = HsvTables::Get();
  const HsvThresholds& t = thresholds_;
  for (int r = 0; r < 256; ++r) {
    for (int g = 0; g < 256; ++g) {
      std::uint64_t* words = &table_[static_cast<std::size_t>((r << 16) | (g << 8)) >> 6];
      for (int b = 0; b < 256; ++b) {
        const Hsv8 p = hsv.Convert(b, g, r);
        if (t.Contains(p.h, p.s, p.v)) words[b >> 6] |= std::uint64_t{1} << (b & 63);
      }
    }
  }
}

cv::Rect HsvSegmenter::Segment(const cv::Mat& bgr, cv::Mat* mask, MaskMoments* moments, const cv::Rect& roi_in) const {
  if (bgr.empty()) throw std::invalid_argument("HsvSegmenter::Segment: empty image");
  if (bgr.type() != CV_8UC3) {
    throw std::invalid_argument("HsvSegmenter::Segment: expected an 8-bit, 3-channel BGR image (CV_8UC3)");
  }
  const cv::Rect frame(0, 0, bgr.cols, bgr.rows);
  const cv::Rect roi = roi_in.empty() ? frame : (roi_in & frame);
  if (roi.empty()) throw std::invalid_argument("HsvSegmenter::Segment: the region of interest misses the image");
  cv::Mat local;
  cv::Mat* out = mask ? mask : &local;
  out->create(roi.size(), CV_8UC1);
  MaskMoments m;

  // A colour can only be inside if v_lo <= V <= v_hi and S >= s_lo. S is round(255 C / V) in the
  // fixed point of BgrToHsv8, so S >= s_lo implies 255 C >= (s_lo - 1) V: a pre-test that never
  // rejects an inside colour.
  const HsvThresholds& t = thresholds_;
  const int s_floor = std::max(0, t.s_lo - 1);

  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    const uchar* src = bgr.ptr<uchar>(y) + 3 * roi.x;
    uchar* dst = out->ptr<uchar>(y - roi.y);
    int x = 0;
    auto exact = [&](int i) {
      const uchar* p = src + 3 * i;
      const bool in = Contains(p[0], p[1], p[2]);
      dst[i] = in ? 255 : 0;
      if (in) {
        const std::int64_t X = roi.x + i, Y = y;
        m.m00 += 1;
        m.m10 += X;
        m.m01 += Y;
        m.m20 += X * X;
        m.m11 += X * Y;
        m.m02 += Y * Y;
      }
    };
#if CV_SIMD128
    const cv::v_uint8x16 v_lo = cv::v_setall_u8(static_cast<uchar>(t.v_lo));
    const cv::v_uint8x16 v_hi = cv::v_setall_u8(static_cast<uchar>(t.v_hi));
    const cv::v_uint16x8 k255 = cv::v_setall_u16(255), ks = cv::v_setall_u16(static_cast<ushort>(s_floor));
    for (; x + 16 <= roi.width; x += 16) {
      cv::v_uint8x16 b, g, r;
      cv::v_load_deinterleave(src + 3 * x, b, g, r);
      const cv::v_uint8x16 v = cv::v_max(cv::v_max(b, g), r);
      const cv::v_uint8x16 c = v - cv::v_min(cv::v_min(b, g), r);
      cv::v_uint8x16 candidate = (v >= v_lo) & (v <= v_hi);
      if (s_floor > 0) {
        cv::v_uint16x8 v0, v1, c0, c1;
        cv::v_expand(v, v0, v1);
        cv::v_expand(c, c0, c1);
        const cv::v_uint16x8 ok0 = cv::v_mul_wrap(c0, k255) >= cv::v_mul_wrap(v0, ks);
        const cv::v_uint16x8 ok1 = cv::v_mul_wrap(c1, k255) >= cv::v_mul_wrap(v1, ks);
        candidate = candidate & cv::v_pack(ok0, ok1);
      }
      if (!cv::v_check_any(candidate)) {
        cv::v_store(dst + x, cv::v_setzero_u8());
        continue;
      }
      alignas(16) uchar flags[16];
      cv::v_store_aligned(flags, candidate);
      for (int j = 0; j < 16; ++j) {
        if (flags[j]) {
          exact(x + j);
        } else {
          dst[x + j] = 0;
        }
      }
    }
#endif
    for (; x < roi.width; ++x) exact(x);
  }
  if (moments) *moments = m;
  return roi;
}

}  // namespace qs
