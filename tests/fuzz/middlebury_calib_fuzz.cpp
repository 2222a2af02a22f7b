// Fuzz target: Middlebury's calib.txt (core/io/middlebury.h, ParseMiddleburyCalib), from bytes.
// Either a calibration that passes the sanity checks, or a MiddleburyError of one line.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/io/middlebury.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::MiddleburyCalib c = qs::ParseMiddleburyCalib(text, "calib.txt");
    QS_FUZZ_CHECK(c.cam0[0] > 0 && c.cam1[0] > 0 && c.baseline_mm > 0 && std::isfinite(c.baseline_mm));
    QS_FUZZ_CHECK(c.width_px > 0 && c.height_px > 0 && c.ndisp > 0);
  } catch (const qs::MiddleburyError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  return 0;
}
