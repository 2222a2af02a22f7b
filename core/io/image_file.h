// ReadImage: the one reader of a user-supplied image file (issue 19). Every command, source and
// the GUI read images through it, never through cv::imread, so every one of them gets the same
// checks, in this order:
//   1. ReadInputFile (base/file_read.h): a regular file of at most budget.max_file_bytes;
//   2. ParseImageHeader (io/image_header.h): a supported format, a sane size, a complete file;
//   3. the pixel budget from the header, before anything is decoded or allocated:
//      width, height <= budget.max_side and width x height <= budget.max_pixels;
//   4. a strict decode in which no library prints anything: JPEG through libjpeg and PNG through
//      libpng, each with our own error and warning handlers, where a warning (a CRC error, corrupt
//      or missing data, an extraneous byte) is an error; PNM and BMP, whose whole structure the
//      header check has already verified, through OpenCV's own decoders.
// Defaults (kDefaultImageBudget): 50 Mpx and 16384 px a side, 256 MiB a file. The largest image
// any command reads in earnest is a Middlebury full-size view, about 3000 x 2000 (6 Mpx).
//
// Pixels are returned as stored: unlike cv::imread, a JPEG's EXIF orientation is not applied
// (a calibration refers to the sensor's rows and columns, not to how a phone held it).
// Modes: kColour gives CV_8UC3 BGR; kGrey CV_8UC1; kUnchanged keeps the stored channels (1: grey,
// 3: BGR, 4: BGRA; grey + alpha gives BGRA) and depth (CV_8U, or CV_16U for 16-bit PNG and PNM).
//
// Throws ImageError (an InputError) with one line "<what> <path>: <reason>", e.g.
// "left image l.png: 20000x20000 px exceeds the budget of 50000000 px (16384 px a side)".
//
// DecodeStrictJpeg is also the decoder of recorded and live MJPG frames (record/frame_codec.cpp,
// hw/camera_v4l2.cpp). Every function may be called from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "core/base/input_error.h"
#include "core/io/image_header.h"

namespace qs {

class ImageError : public InputError {
 public:
  using InputError::InputError;
};

enum class ImageMode { kColour, kGrey, kUnchanged };

struct ImageBudget {
  std::size_t max_file_bytes = std::size_t{256} << 20;
  std::int64_t max_pixels = 50'000'000;  // width x height
  std::int64_t max_side = 16384;         // px, width and height each
};
inline constexpr ImageBudget kDefaultImageBudget{};

cv::Mat ReadImage(const std::string& path, ImageMode mode, const std::string& what,
                  const ImageBudget& budget = kDefaultImageBudget);

// ReadImage and the JPEG quality the file was compressed at (its quantisation tables,
// io/jpeg_quality.h): 1..100 for a JPEG, 0 for any other format. For sources that fill
// FramePair::left_jpeg_quality from files (hw/image_folder_source.h). Throws as ReadImage.
struct ImageFile {
  cv::Mat image;
  int jpeg_quality = 0;
};
ImageFile ReadImageFile(const std::string& path, ImageMode mode, const std::string& what,
                        const ImageBudget& budget = kDefaultImageBudget);

// Steps 2-4 on bytes already in memory; `name` stands where the path would ("left image l.png").
cv::Mat DecodeImageBytes(const std::uint8_t* data, std::size_t size, ImageMode mode,
                         const std::string& name, const ImageBudget& budget = kDefaultImageBudget);

// Empty when the header fits the budget, else the reason (for callers that check a header only).
std::string CheckImageBudget(const ImageHeader& header, const ImageBudget& budget);

// Strict JPEG: reads the header and, when out is not null, decodes into *out (allocated here:
// CV_8UC3 BGR, or CV_8UC1 for kGrey and for a grey JPEG in kUnchanged). When expect_width and
// expect_height are positive, a different header size is an error before any allocation.
// Returns an empty string on success, else one phrase saying what went wrong. Never prints.
// Every libjpeg warning is an error; progressive scans are bounded.
std::string DecodeStrictJpeg(const std::uint8_t* data, std::size_t size, ImageMode mode,
                             int expect_width, int expect_height, cv::Mat* out);

// Strict PNG through libpng, the same contract (CV_16U kept for 16-bit in kUnchanged).
std::string DecodeStrictPng(const std::uint8_t* data, std::size_t size, ImageMode mode,
                            cv::Mat* out);

}  // namespace qs
