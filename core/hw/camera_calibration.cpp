#include "core/hw/camera_calibration.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/io/calibration_opencv.h"
#include "core/io/calibration_ros.h"

namespace qs {
namespace {

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

StereoCalibration LoadPairCalibration(const std::string& option_value) {
  const std::size_t comma = option_value.find(',');
  return comma == std::string::npos ? LoadOpenCvStereoCalibration(option_value)
                                    : LoadRosStereoCalibration(option_value.substr(0, comma),
                                                               option_value.substr(comma + 1));
}

PreparedRectification PrepareRectification(const StereoCalibration& calib, cv::Size size,
                                           const std::string& source, const std::string& label) {
  StereoCalibration c = calib;
  PreparedRectification out;
  out.note = label.empty() ? "the calibration" : label;
  if (!c.has_image_size()) {
    c.left.width_px = c.right.width_px = size.width;
    c.left.height_px = c.right.height_px = size.height;
    out.note += " (no image size in the file: taken as the images' " + SizeText(size) + ")";
  } else if (cv::Size(c.left.width_px, c.left.height_px) != size) {
    throw std::invalid_argument(source + ": calibration " + (label.empty() ? "" : label + " ") +
                                "is for " + SizeText(cv::Size(c.left.width_px, c.left.height_px)) +
                                " images, the images are " + SizeText(size));
  }
  if (!c.rectification) {
    c.rectification = ComputeStereoRectification(c);
    out.note += ", rectified here (alpha 0)";
  }
  out.rectifier = std::make_unique<StereoRectifier>(c);
  out.rig = RectifiedStereoRig(c);
  return out;
}

std::string CheckPipelineRig(const StereoRig& rig, double snapshot_fx_px,
                             double snapshot_baseline_m) {
  const bool fx_ok = std::abs(snapshot_fx_px - rig.camera.fx_px) <= 1e-6 * rig.camera.fx_px;
  const bool b_ok = std::abs(snapshot_baseline_m - rig.baseline_m) <= 1e-6 * rig.baseline_m;
  if (fx_ok && b_ok) return "";
  char line[320];
  std::snprintf(
      line, sizeof line,
      "the pipeline estimates with fx %.2f px and baseline %.4f m, not the calibration's rectified "
      "fx %.2f px "
      "and baseline %.4f m: its heights are wrong (pass StereoRigForSource(spec, config) as "
      "PipelineOptions::stereo_rig)",
      snapshot_fx_px, snapshot_baseline_m, rig.camera.fx_px, rig.baseline_m);
  return line;
}

}  // namespace qs
