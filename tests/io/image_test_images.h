// Small images made in memory for the image header and reader tests (tests/io/), and helpers
// that damage them the way a hostile or broken file would.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

namespace qs::test {

// A 64x48 BGR gradient with some texture, so that JPEG and PNG carry real entropy-coded data.
inline cv::Mat TestPattern(int width = 64, int height = 48) {
  cv::Mat m(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(x * 4), static_cast<std::uint8_t>(y * 5),
                                        static_cast<std::uint8_t>((x * y) % 251));
  return m;
}

inline std::vector<std::uint8_t> Encode(const std::string& ext, const cv::Mat& m,
                                        const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> out;
  cv::imencode(ext, m, out, params);
  return out;
}

inline void PutBe32(std::vector<std::uint8_t>* b, std::size_t at, std::uint32_t v) {
  (*b)[at] = static_cast<std::uint8_t>(v >> 24);
  (*b)[at + 1] = static_cast<std::uint8_t>(v >> 16);
  (*b)[at + 2] = static_cast<std::uint8_t>(v >> 8);
  (*b)[at + 3] = static_cast<std::uint8_t>(v);
}

// CRC-32 as PNG uses it (bitwise: independent of the parser's table).
inline std::uint32_t PngCrc(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFU;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFU;
}

// A PNG whose IHDR claims width x height, with a CRC that matches, so only the size is wrong.
inline std::vector<std::uint8_t> PngWithSize(std::vector<std::uint8_t> png, std::uint32_t width,
                                             std::uint32_t height) {
  PutBe32(&png, 16, width);
  PutBe32(&png, 20, height);
  PutBe32(&png, 29, PngCrc(png.data() + 12, 17));
  return png;
}

// Position of the JPEG SOF0/SOF2 segment's height field, or 0.
inline std::size_t JpegSofSizeAt(const std::vector<std::uint8_t>& j) {
  for (std::size_t i = 2; i + 9 < j.size(); ++i)
    if (j[i] == 0xFF && (j[i + 1] == 0xC0 || j[i + 1] == 0xC2)) return i + 5;
  return 0;
}

}  // namespace qs::test
