// Frame codecs of the session file (issue 16): how one camera image of a recorded frame pair is
// turned into bytes and back.
//
// Input: an 8-bit BGR image (CV_8UC3, any size up to kMaxImageSide per side, continuous or a
// ROI view). Output: EncodedImage, whose `codec` string names the format of `bytes` completely,
// so a file stays readable whatever the recorder's default becomes. Codecs:
//   <zstd|lz4>[-<pred>][-gdiff][-planar]-bgr8
//                lossless: a reversible per-channel predictor (none; sub: left neighbour; up;
//                avg: (left + up) / 2; paeth: PNG's; med: LOCO-I's median edge detector), its
//                residuals mod 256, with gdiff the B and R residuals minus the G one, with
//                planar stored as three planes (all B, all G, all R) rather than interleaved,
//                after an 8-byte header (width, height: uint32 little-endian), through zstd or
//                lz4 (one block);
//   raw-bgr8     the pixels as they are (rows top to bottom, B G R per pixel);
//   png          PNG, read and written through OpenCV (the slow reference);
//   jpeg         baseline or progressive JFIF/EXIF, grey or colour (a camera's own MJPG frames).
// The lossless default, zstd-avg-gdiff-planar-bgr8 at zstd level 1, was chosen by measurement,
// not derived (tests/bench/frame_codec_bench.cpp, table in its header comment): on noisy
// rendered frames it was the smallest of the 50 codecs tried (1.85x, OpenCV's PNG 1.61x), at
// about 1.4 ms to encode and 1.2 ms to decode a 640x480 image on one core (PNG: 21 ms and 6 ms).
// On photographs only med (2.04x against 1.97x) and on JPEG-decoded images med, paeth and up
// (up to 11 %) were smaller; med and paeth decode 2-3x as slowly (a serial chain through the
// left neighbour). Higher zstd levels were slower and no smaller.
//
// Integrity: the zstd codecs carry zstd's content checksum, so corrupt bytes are detected; lz4
// and raw-bgr8 detect only a wrong length (a flipped byte decodes to a wrong pixel); png has its
// chunk CRCs; jpeg is decoded strictly (every libjpeg warning, such as corrupt or missing data,
// is an error), which catches truncation and most corruption but not a flip that still decodes;
// a camera whose JPEGs always draw a libjpeg warning (extraneous bytes, say) is stored by
// StoreJpeg all the same, but DecodeImage refuses its frames.
//
// Throws: Parse std::invalid_argument; EncodeImage / EncodeLossless std::invalid_argument for an
// image that is not CV_8UC3, empty or too large, or an unknown codec; StoreJpeg and DecodeImage
// std::runtime_error with one line "frame codec '<codec>': <what>" for bad bytes from outside.
// Every function may be called from any thread: nothing is shared (a zstd context is made per
// image; keeping one per thread saved under 1 %, measured).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace qs {

// What the user picks: --frames lossless | jpeg[:Q] | none.
struct FrameEncoding {
  enum class Kind { kLossless, kJpeg, kNone } kind = Kind::kLossless;
  int jpeg_quality = 90;  // 1..100, used by kJpeg

  // "lossless", "jpeg" (quality 90), "jpeg:Q" with Q in 1..100, "none". Throws
  // std::invalid_argument with a one-line message naming the expected forms.
  static FrameEncoding Parse(const std::string& text);
  std::string ToString() const;  // the form Parse reads back ("jpeg:90", not "jpeg")
};

struct EncodedImage {
  std::string codec;  // self-describing, stored in the file: "zstd-sub-bgr8", "jpeg", "none", ...
  int width = 0;      // px, of the decoded BGR image
  int height = 0;     // px
  std::vector<std::uint8_t> bytes;
};

// Largest width and height DecodeImage accepts (px), checked before anything is allocated.
constexpr int kMaxImageSide = 8192;
// Written by EncodeImage for FrameEncoding::Kind::kLossless (measured; see above).
inline constexpr char kDefaultLosslessCodec[] = "zstd-avg-gdiff-planar-bgr8";
// zstd level of the zstd codecs unless EncodeLossless is given another (measured too: levels
// 2, 3, 5 were slower and no smaller on these residuals; -1 stores them nearly raw).
constexpr int kDefaultZstdLevel = 1;

// kLossless: kDefaultLosslessCodec; kJpeg: cv::imencode's JPEG at the quality; kNone: codec
// "none", no bytes, the image's size (metadata only).
EncodedImage EncodeImage(const cv::Mat& bgr, const FrameEncoding& encoding);

// One named lossless codec (any from the grammar above, "raw-bgr8" or "png"), for the
// measurement of the candidates and for tests; zstd_level applies to the zstd codecs only.
EncodedImage EncodeLossless(const cv::Mat& bgr, const std::string& codec,
                            int zstd_level = kDefaultZstdLevel);

// A camera's own JPEG bytes, kept exactly as they came (no re-encoding), after checking that the
// header is a JPEG of width x height (header only: corrupt scan data is found by DecodeImage).
EncodedImage StoreJpeg(const std::vector<std::uint8_t>& jpeg, int width, int height);

// The BGR image (CV_8UC3, width x height). Throws std::runtime_error for an unknown codec or
// "none", a width or height outside 1..kMaxImageSide, corrupt or truncated bytes, or bytes
// whose image is not width x height. Never reads outside `bytes`.
cv::Mat DecodeImage(const EncodedImage& image);

}  // namespace qs
