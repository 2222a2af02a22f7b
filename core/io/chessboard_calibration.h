// Stereo calibration from chessboard image pairs (cv::calibrateCamera, cv::stereoCalibrate), with
// its residuals: reprojection RMS and the epipolar error after rectification. Frames and units:
// calibration.h; the rectification it adds: rectification.h.
//
// Throws std::invalid_argument naming the bad input ("pairs[3].left: expected ...").
#pragma once

#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/io/calibration.h"

namespace qs {

struct StereoCalibrationResult {
  StereoCalibration calibration;           // plumb bob, with rectification and RMS
  double rms_reprojection_error_px = 0.0;  // cv::stereoCalibrate's RMS over both cameras
  double left_rms_px = 0.0;                // cv::calibrateCamera RMS of each camera alone
  double right_rms_px = 0.0;
  // |y_left - y_right| of the corner pairs after rectification (undistorted, rectified), px.
  double epipolar_error_mean_px = 0.0;
  double epipolar_error_max_px = 0.0;
  int pairs_used = 0;
  std::vector<bool> pair_used;  // per input pair: the board was found in both images, a new view
  // Per input pair: the index of the earlier pair it repeats (every corner within
  // kDuplicateViewPx in both images), -1 otherwise; such a pair is not used.
  std::vector<int> duplicate_of;
  int duplicates = 0;
};

inline constexpr int kMinBoardCorners = 3;      // per side: OpenCV finds no smaller board
inline constexpr int kMinDistinctViews = 3;     // pairs with the board, repeats counted once
inline constexpr double kDuplicateViewPx = 2.0;  // corners this close to an earlier view: a repeat
// Above these a calibration is wrong, not merely imprecise (a good one is ~0.1-0.5 px): the
// command refuses to write it unless told to (calibrate --force).
inline constexpr double kMaxCalibrationRmsPx = 1.0;
inline constexpr double kMaxEpipolarErrorPx = 2.0;

// "" for a result within kMaxCalibrationRmsPx and kMaxEpipolarErrorPx; otherwise one line with
// the number and what most likely caused it.
std::string CalibrationQualityProblem(const StereoCalibrationResult& result);

// Finds the board (inner_corners columns x rows, e.g. 9x6) in each pair with
// cv::findChessboardCorners, refines the corners with cv::cornerSubPix (half-window a quarter of
// the smallest corner spacing, at most 30 iterations or 0.01 px: the usual fixed 11x11 half-window
// reaches neighbouring corners on small boards and moves them by pixels), skips pairs where
// either image fails, calibrates each camera (cv::calibrateCamera, k1 k2 p1 p2 k3), then
// cv::stereoCalibrate with CALIB_FIX_INTRINSIC: each camera's intrinsics are best determined by
// its own views, and solving only R and T (as ROS's calibrator does) keeps them from trading
// accuracy for a lower joint residual; then ComputeStereoRectification(alpha 0).
// Images: 8-bit grey or BGR, one size for all. square_m: side of a square (m); T comes out in
// the same unit. Throws std::invalid_argument for no pairs, empty or differently sized images,
// a board smaller than 3x3 (OpenCV's limit) or larger than 1000x1000, a square size not finite or
// <= 0, or fewer than kMinDistinctViews usable pairs once repeated views are counted once.
StereoCalibrationResult CalibrateStereoFromChessboards(
    const std::vector<std::pair<cv::Mat, cv::Mat>>& pairs, cv::Size inner_corners, double square_m);

}  // namespace qs
