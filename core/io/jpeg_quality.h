// EstimateJpegQuality: the libjpeg quality (1..100) a JPEG was compressed at, read from its
// quantisation tables without decoding a pixel and without any library (issue 18: block
// artifacts move the landmark's rim; the estimators widen their edge error with the quality that
// FramePair::left_jpeg_quality / right_jpeg_quality carry).
//
// Model. libjpeg (and every encoder built on it: OpenCV's imencode, most webcams' firmware,
// FFmpeg's mjpeg) scales the IJG standard luminance table (ITU-T T.81 Annex K, table K.1) by
// jpeg_quality_scaling(q): scale = q < 50 ? 5000 / q : 200 - 2 q (percent), each entry
// (t * scale + 50) / 100 in integers, clamped to [1, 255] for a baseline (8-bit) table and to
// [1, 32767] otherwise. Tables are stored in zigzag order in DQT segments (T.81 B.2.4.1), 8-bit
// (Pq = 0) or 16-bit (Pq = 1) entries. The luminance table is the one with id 0 (the first
// defined when there is no id 0; the first definition of id 0 when it is redefined).
// The answer is the q whose scaled table equals it exactly; a table that is no scaled IJG table
// (a camera's own, another encoder's) gets the q whose table is nearest in the least squares of
// log entries (quality scales a table multiplicatively, so every entry counts alike).
//
// Input: the whole file or MJPG frame. nullopt for anything that is not a complete JPEG (the
// structure checks of ParseImageHeader, image_header.h: garbage, a file cut short), for a file
// without a DQT segment, and for a malformed DQT (a bad precision or table id, a table that
// runs past its segment, a zero entry). Total: never reads outside [data, data + size), never
// throws, time linear in size (one walk of the file, then 100 candidate tables).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace qs {

std::optional<int> EstimateJpegQuality(const std::uint8_t* data, std::size_t size);

// The quality as FramePair::left_jpeg_quality carries it (frame_pair.h): the estimate for these
// bytes, 0 for no bytes (null) or no estimate.
int JpegQualityOrZero(const std::vector<std::uint8_t>* bytes);

// The fit itself, on a luminance table in natural (row-major) order, entries >= 1.
struct JpegQualityFit {
  int quality = 0;       // 1..100
  bool exact = false;    // the table is libjpeg's table for `quality`
  double rms_log = 0.0;  // RMS of ln(entry / scaled entry) over the 64 entries (0 when exact)
};
JpegQualityFit FitJpegQuality(const std::array<int, 64>& table_natural);

// libjpeg's luminance table for quality q (1..100) in natural order, clamped to [1, max_entry]
// (255: baseline, what OpenCV and webcams write; 32767: libjpeg without force_baseline).
std::array<int, 64> IjgLuminanceTable(int quality, int max_entry = 255);

}  // namespace qs
