// Fuzz target: the ROS camera_info reader (core/io/calibration_ros.h), from bytes. The input is
// one camera_info file; it is read as the left camera and, where it parses, combined with itself
// shifted into a right camera so that the stereo checks run too. Only CalibrationError (one line)
// may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/io/calibration_ros.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::RosCameraInfo left = qs::ParseRosCameraInfo(text, "left.yaml");
    QS_FUZZ_CHECK(left.intrinsics.fx_px > 0 && left.intrinsics.width_px > 0);
    qs::RosCameraInfo right = left;
    right.projection(0, 3) = -0.1 * right.projection(0, 0);  // a right camera 0.1 m to the right
    const qs::StereoCalibration c =
        qs::RosStereoCalibrationFrom(left, right, "left.yaml", "right.yaml");
    QS_FUZZ_CHECK(c.baseline_m() > 0);
  } catch (const qs::CalibrationError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  return 0;
}
