// TEMPORARY stand-in (not committed): replaced by the frame codec work.
#pragma once
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>
namespace qs {
struct FrameEncoding {
  enum class Kind { kLossless, kJpeg, kNone } kind = Kind::kLossless;
  int jpeg_quality = 90;
  static FrameEncoding Parse(const std::string& text);
  std::string ToString() const;
};
struct EncodedImage {
  std::string codec;
  int width = 0, height = 0;
  std::vector<std::uint8_t> bytes;
};
EncodedImage EncodeImage(const cv::Mat& bgr, const FrameEncoding& encoding);
EncodedImage StoreJpeg(const std::vector<std::uint8_t>& jpeg, int width, int height);
cv::Mat DecodeImage(const EncodedImage& image);
}
