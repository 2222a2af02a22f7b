// Fuzz target: the PFM reader (core/io/pfm.h), from bytes. Either a CV_32FC1 map whose size
// matches the data exactly and stays within the pixel budget, or a PfmError of one line.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/io/pfm.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const cv::Mat m = qs::ParsePfm(bytes, "fuzz.pfm");
    QS_FUZZ_CHECK(m.type() == CV_32FC1 && !m.empty());
    QS_FUZZ_CHECK(static_cast<std::int64_t>(m.total()) <= qs::kMaxPfmPixels);
    QS_FUZZ_CHECK(m.total() * sizeof(float) < size);
  } catch (const qs::PfmError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  return 0;
}
