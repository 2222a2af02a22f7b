// Fuzz target: the image header parser (core/io/image_header.h), which every image read meets
// before any decoder. Any bytes give a result, never a crash or a read outside the input (the
// sanitizers check that): a usable result names a supported format with a positive size,
// channels and depth that the format allows, and a complete structure; an unusable one says why
// in one line. The parser is pure, so the same bytes give the same answer. The JPEG quality
// estimator (core/io/jpeg_quality.h), which walks the same markers, runs on the same bytes: a
// quality in 1..100 only for a usable JPEG, else none.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "core/io/image_header.h"
#include "core/io/jpeg_quality.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const qs::ImageHeader h = qs::ParseImageHeader(data, size);
  QS_FUZZ_CHECK(h.error.find('\n') == std::string::npos);
  if (h.ok()) {
    QS_FUZZ_CHECK(h.complete);
    QS_FUZZ_CHECK(h.format == qs::ImageFormat::kPng || h.format == qs::ImageFormat::kJpeg ||
                  h.format == qs::ImageFormat::kPnm || h.format == qs::ImageFormat::kBmp);
    QS_FUZZ_CHECK(h.width >= 1 && h.width <= 0x7FFFFFFF && h.height >= 1 && h.height <= 0x7FFFFFFF);
    QS_FUZZ_CHECK(h.channels >= 1 && h.channels <= 4);
    QS_FUZZ_CHECK(h.bit_depth >= 1 && h.bit_depth <= 16);
    QS_FUZZ_CHECK(!h.format_name.empty());
  } else {
    QS_FUZZ_CHECK(!h.error.empty());
    QS_FUZZ_CHECK(h.format != qs::ImageFormat::kUnsupported || !h.format_name.empty());
  }
  const qs::ImageHeader again = qs::ParseImageHeader(data, size);
  QS_FUZZ_CHECK(again.error == h.error && again.width == h.width && again.height == h.height);
  const std::optional<int> q = qs::EstimateJpegQuality(data, size);
  if (q) {
    QS_FUZZ_CHECK(*q >= 1 && *q <= 100);
    QS_FUZZ_CHECK(h.ok() && h.format == qs::ImageFormat::kJpeg);
  }
  QS_FUZZ_CHECK(qs::EstimateJpegQuality(data, size) == q);
  return 0;
}
