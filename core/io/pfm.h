// Portable Float Map (PFM), the format of Middlebury's disparity maps: one grey float32 channel.
//
// File layout: "Pf\n<width> <height>\n<scale>\n" and then width * height float32 values, rows
// stored BOTTOM-TO-TOP (the last image row first). The sign of <scale> gives the byte order
// (negative: little-endian, positive: big-endian); its magnitude carries no unit for disparity
// maps and is ignored. Middlebury marks unknown values with +inf, which both directions keep.
//
// ReadPfm returns CV_32FC1 with rows top-to-bottom (row 0 = the top image row), any byte order.
// WritePfm writes CV_32FC1 little-endian (scale -1), rows bottom-to-top.
// Errors: a missing, unreadable, unwritable or malformed file throws PfmError (a
// std::runtime_error), one line naming the file and what was expected; WritePfm throws
// std::invalid_argument for an image that is not a non-empty CV_32FC1.
// Colour PFMs ("PF") are rejected: nothing in quadsight stores three float channels.
#pragma once

#include "core/base/input_error.h"

#include <opencv2/core/mat.hpp>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace qs {

class PfmError : public InputError {
 public:
  using InputError::InputError;
};

// Budget of a map, checked on the header before any allocation: 32 Mpx (128 MiB of floats; a
// full-size Middlebury 2014 map is 6 Mpx) and 32768 px a side.
inline constexpr std::int64_t kMaxPfmPixels = std::int64_t{1} << 25;
inline constexpr std::int64_t kMaxPfmSidePx = 32768;
inline constexpr std::size_t kMaxPfmBytes = static_cast<std::size_t>(kMaxPfmPixels) * 4 + 4096;

// Reads path (a regular file within kMaxPfmBytes, file_read.h) and parses it with ParsePfm.
cv::Mat ReadPfm(const std::string& path);
// The bytes of a PFM file; path names it in errors. The header's numbers follow the one decimal
// grammar (base/strict_number.h); the data must be exactly width * height floats. The fuzz
// target's entry point.
cv::Mat ParsePfm(const std::string& bytes, const std::string& path);
void WritePfm(const std::string& path, const cv::Mat& image);

}  // namespace qs
