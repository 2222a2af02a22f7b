// Fuzz target: the OpenCV FileStorage calibration reader (core/io/calibration_opencv.h), from
// bytes. Either a calibration that passes Validate() (the sanity gate) or a CalibrationError of
// one line; no cv::Exception, no other exception, no crash inside OpenCV's parsers.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/io/calibration_opencv.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::StereoCalibration c = qs::ParseOpenCvStereoCalibration(text, "fuzz.yml");
    c.Validate();
    QS_FUZZ_CHECK(c.baseline_m() > 0 && c.p_CrCl.x() < 0);
  } catch (const qs::CalibrationError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  return 0;
}
