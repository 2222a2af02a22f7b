// Height from a user's own image pair, for images that no simulation made (quadsight-cli
// height): the pair through the one pipeline (core/pipeline) with a fresh state: the landmark
// tracked in each image (HSV thresholds), then the stereo or the vergence estimator.
//
// Stereo: the images are rectified already, or `rectifier` rectifies them first (a calibration
// that carries R1 R2 P1 P2). The rig's intrinsics must be for the images' size; a calibration for
// another size gives valid = false with the reason. Vergence: the two head images and the
// encoders' joint angles at the exposure. R_WB is the craft's attitude (level: identity).
//
// Never throws for image content: a missing landmark, a size mismatch or degenerate geometry is
// valid = false with a reason, and no number is NaN. Throws std::invalid_argument for empty or
// non-BGR images (the caller reads the files and reports unreadable ones).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <opencv2/core.hpp>
#include <string>

#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"
#include "core/geometry/rigs.h"
#include "core/io/calibration.h"
#include "core/frames/frame_pair.h"
#include "core/vision/hsv_thresholds.h"

namespace qs {

struct ImageLandmark {
  double cx_px = 0.0, cy_px = 0.0, radius_px = 0.0;
};

struct ImageHeightResult {
  std::string system;  // "stereo" | "vergence"
  bool valid = false;
  double h_m = 0.0, sigma_m = 0.0;           // 0 when invalid
  std::optional<double> disparity_px;        // stereo, when valid
  std::optional<ImageLandmark> landmark_left, landmark_right;  // where each tracker found it
  std::string reason;                        // "" when valid
};

// rectifier: nullptr when the images are rectified already. rig.camera's size is checked
// against the (rectified) images.
ImageHeightResult StereoHeightFromImages(const cv::Mat& left_bgr, const cv::Mat& right_bgr, const StereoRig& rig,
                                         const StereoRectifier* rectifier, const HsvThresholds& hsv,
                                         const Eigen::Matrix3d& R_WB, const StereoHeightOptions& options = {});

ImageHeightResult VergenceHeightFromImages(const cv::Mat& head1_bgr, const cv::Mat& head2_bgr, const VergenceRig& rig,
                                           const HeadAngles& measured, const EncoderSpec& encoder,
                                           const HsvThresholds& hsv, const Eigen::Matrix3d& R_WB,
                                           const VergenceHeightOptions& options = {});

}  // namespace qs
