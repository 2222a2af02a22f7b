// ParseImageHeader: what an image file's bytes claim to be, read without decoding a pixel and
// without any library (issue 19). Every reader of a user-supplied image (io/image_file.h) checks
// this first, so a 400 KB PNG that claims 20000x20000 px is refused before anything allocates,
// and a file cut short is refused rather than decoded as far as it goes.
//
// Input: the whole file (data, size). Output: ImageHeader: format, width and height (px),
// channels and bit depth as stored, and whether the structure is complete:
//   PNG   the signature, IHDR first (13 bytes, valid depth/colour type), every chunk inside the
//         file with a matching CRC-32, at least one IDAT, ending with IEND;
//   JPEG  SOI, a SOF (baseline, extended, progressive or lossless) before the first SOS, every
//         marker segment inside the file, EOI after the entropy-coded data;
//   PNM   P5 (grey) or P6 (RGB) with maxval 1..65535, at least width x height x channels x
//         (1 or 2) bytes of data after the header;
//   BMP   BITMAPCOREHEADER or BITMAPINFOHEADER and later, 1/4/8/16/24/32 bits, the pixel array
//         inside the file for uncompressed and bit-field images.
// Recognised and refused by name ("unsupported"): TIFF, WebP, GIF, JPEG 2000, OpenEXR, Radiance
// HDR, PFM, PAM/other PNM variants. Anything else is kUnknown.
//
// Total: never reads outside [data, data + size), never throws, allocates only the strings of
// the result. error is empty when the header is usable and complete; otherwise one phrase
// ("zero width in the PNG header", "truncated: no IEND chunk") that a caller puts after the
// file's name.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace qs {

enum class ImageFormat { kUnknown, kPng, kJpeg, kPnm, kBmp, kUnsupported };

struct ImageHeader {
  ImageFormat format = ImageFormat::kUnknown;
  std::string format_name;  // "PNG", "JPEG", "PNM", "BMP", or the unsupported one's ("TIFF")
  std::int64_t width = 0;   // px, as stored (0 when not read)
  std::int64_t height = 0;  // px
  int channels = 0;         // stored samples per pixel (a palette image counts 3, or 4 with alpha)
  int bit_depth = 0;        // bits per sample as stored (PNG 1..16, JPEG 8/12/16, PNM 8/16)
  bool complete = false;    // the structure checks above all passed
  std::string error;        // empty when usable
  bool ok() const { return error.empty(); }
};

ImageHeader ParseImageHeader(const std::uint8_t* data, std::size_t size);

// The JPEG walk of ParseImageHeader, for readers of a JPEG's own marker segments (jpeg_quality.h):
// visit(marker, payload, length) is called for each marker segment that has a length field, in
// file order, as the walk reaches it (so also for the segments of a file found incomplete
// later): marker the code after 0xFF (0xDB for DQT), payload the bytes after the 2-byte length
// field, length their number (the field's value minus 2), all inside [data, data + size).
// Returns what ParseImageHeader returns for a JPEG; bytes that do not start with SOI give an
// error header and no call. A caller uses the segments only when the result is ok().
using JpegSegmentVisitor =
    std::function<void(int marker, const std::uint8_t* payload, std::size_t length)>;
ImageHeader WalkJpegSegments(const std::uint8_t* data, std::size_t size, const JpegSegmentVisitor& visit);

// "PNG, JPEG, PNM (P5/P6) or BMP": what the readers accept, for messages.
const char* SupportedImageFormats();

}  // namespace qs
