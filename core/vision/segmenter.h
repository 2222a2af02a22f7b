// HsvSegmenter: the landmark's colour mask and its moments in one pass over the frame, with no
// intermediate HSV image.
//
// The thresholds are compiled into a 2^24-bit table over 8-bit BGR (2 MB; about 0.1 s to build)
// holding, for every colour, whether its HSV (BgrToHsv8, identical to cv::cvtColor) lies in the
// window; so the mask equals cv::cvtColor + cv::inRange (+ bitwise_or for a wrapping hue) bit for
// bit. A SIMD pre-test on V and S (16 pixels at a time, OpenCV's universal intrinsics) skips the
// table for pixels that cannot be inside; only the rest look it up.
//
// Moments are the raw spatial moments of the binary mask (as cv::moments(mask, true) gives them),
// in full-image pixel coordinates (pixel centres at integers), exact in 64-bit integers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/vision/hsv_thresholds.h"

namespace qs {

struct MaskMoments {
  std::int64_t m00 = 0, m10 = 0, m01 = 0, m20 = 0, m11 = 0, m02 = 0;

  bool empty() const { return m00 == 0; }
  // Precondition: !empty().
  Eigen::Vector2d centroid() const {
    return {static_cast<double>(m10) / static_cast<double>(m00), static_cast<double>(m01) / static_cast<double>(m00)};
  }
};

class HsvSegmenter {
 public:
  explicit HsvSegmenter(const HsvThresholds& thresholds);  // validates (std::invalid_argument)

  const HsvThresholds& thresholds() const { return thresholds_; }
  bool Contains(std::uint8_t b, std::uint8_t g, std::uint8_t r) const {
    const std::uint32_t i = (static_cast<std::uint32_t>(r) << 16) | (static_cast<std::uint32_t>(g) << 8) | b;
    return (table_[i >> 6] >> (i & 63)) & 1u;
  }

  // Segments `roi` of `bgr` (the whole image when roi is empty; clipped to the image) and returns
  // the clipped roi. mask, when given, receives a CV_8UC1 image of the roi's size, 255 inside the
  // window and 0 outside; moments, when given, the mask's moments in image coordinates.
  // Throws std::invalid_argument for an empty image or one that is not CV_8UC3, and for a roi
  // that does not overlap the image.
  cv::Rect Segment(const cv::Mat& bgr, cv::Mat* mask, MaskMoments* moments = nullptr,
                   const cv::Rect& roi = cv::Rect()) const;

 private:
  HsvThresholds thresholds_;
  std::vector<std::uint64_t> table_;  // bit i: colour (r << 16 | g << 8 | b) is inside
};

}  // namespace qs
