// The calibration of a live pair as the camera-pair and image-folder sources apply it (issue 17):
// loaded from a source option the way `quadsight-cli height --calib` reads it, and checked
// against the images' size before the rectification maps are built.
//
// Throws: LoadPairCalibration CalibrationError (core/io/calibration.h: file and key);
// PrepareRectification std::invalid_argument, one line naming both sizes for a calibration of
// another image size.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/geometry/rigs.h"
#include "core/io/calibration.h"
#include "core/io/rectification.h"

namespace qs {

// "stereo.yml": an OpenCV stereo file (K1 D1 K2 D2 R T [R1 R2 P1 P2 Q]); "left.yaml,right.yaml":
// two ROS camera_info files.
StereoCalibration LoadPairCalibration(const std::string& option_value);

struct PreparedRectification {
  std::unique_ptr<StereoRectifier> rectifier;
  StereoRig rig;     // the rectified camera and baseline, X_BS the default mount
  std::string note;  // for the status: the file, and what was assumed or computed
};

// A calibration without an image size is taken for `size` (the note says so); one without R1 R2
// P1 P2 is rectified here (ComputeStereoRectification, alpha 0). source: for the message
// ("cameras:/dev/video0,/dev/video2"); label: the file(s).
PreparedRectification PrepareRectification(const StereoCalibration& calib, cv::Size size,
                                           const std::string& source, const std::string& label);

// "" when a snapshot was estimated with the rectified camera and baseline of `rig` (to 1e-6
// relative), else one line saying what the pipeline used and how to pass the rectified rig. The
// sources check every snapshot with it (RigFeedback) and show it as the pair's last_error: a
// pipeline given another rig (PipelineOptions::stereo_rig overrides the source's stereo_rig())
// gives a loud status, not a silently wrong height.
std::string CheckPipelineRig(const StereoRig& rig, double snapshot_fx_px,
                             double snapshot_baseline_m);

}  // namespace qs
