// Rectification of a calibrated stereo pair: R1 R2 P1 P2 Q from cv::stereoRectify, the
// undistort-and-rectify maps and the rectified images, and the rectified pair as the project's
// StereoRig. Frames (Cl, Cr, Nl, Nr), units and the 0 x 0 "unknown" image size: calibration.h;
// everything here needs a known image size.
//
// Throws std::invalid_argument naming the field ("left.width_px: expected ...").
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/rigs.h"
#include "core/io/calibration.h"

namespace qs {

// cv::stereoRectify with CALIB_ZERO_DISPARITY (both rectified cameras share cx) at the
// calibration's image size. alpha 0 keeps only valid pixels (no black border), 1 keeps every
// source pixel, -1 is OpenCV's default scaling. Plumb-bob calibrations only: throws
// std::invalid_argument for a fisheye one, an unknown image size or an invalid calibration.
StereoRectification ComputeStereoRectification(const StereoCalibration& calib, double alpha = 0.0);

struct RectifiedPair {
  cv::Mat left, right;
};

// Undistort-and-rectify maps, built once (cv::initUndistortRectifyMap, or
// cv::fisheye::initUndistortRectifyMap for an equidistant rig) from calib.rectification; the
// rectified images have the calibration's image size.
class StereoRectifier {
 public:
  // Throws std::invalid_argument when calib is invalid, has no rectification or no image size.
  explicit StereoRectifier(const StereoCalibration& calib);

  cv::Size image_size() const { return size_; }
  // Throws std::invalid_argument when an image is empty or not of image_size().
  RectifiedPair Rectify(const cv::Mat& left, const cv::Mat& right,
                        int interpolation = cv::INTER_LINEAR) const;

 private:
  cv::Size size_;
  cv::Mat left_map1_, left_map2_, right_map1_, right_map2_;
};

// The rectified pair as the project's StereoRig: camera fx, fy, cx, cy from P1 and the image
// size, no distortion; baseline_m = -P2(0,3) / P2(0,0); X_BS the default DownLookingMount() (a
// calibration does not know the mount: set it from the config). Throws std::invalid_argument
// without a rectification or image size, for a vertical rig, for P1 and P2 with different 3x3
// parts (not rectified with CALIB_ZERO_DISPARITY) or a non-positive baseline (cameras swapped),
// and when the rectified camera fails CameraIntrinsics::Validate (principal point outside).
StereoRig RectifiedStereoRig(const StereoCalibration& calib);

}  // namespace qs
