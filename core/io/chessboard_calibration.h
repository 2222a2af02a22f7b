// Stereo calibration from chessboard image pairs (cv::calibrateCamera, cv::stereoCalibrate), with
// its residuals: reprojection RMS and the epipolar error after rectification. Frames and units:
// calibration.h; the rectification it adds: rectification.h.
//
// Throws std::invalid_argument naming the bad input ("pairs[3].left: expected ...").
#pragma once

#include <cstdint>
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
  // The views it was calibrated from (one entry per used pair): the board's corners in the board
  // frame (m) and as found in each image (px). BootstrapStereoCalibration resamples them.
  std::vector<cv::Point3f> board_points;
  std::vector<std::vector<cv::Point2f>> left_corners, right_corners;
  cv::Size image_size;
};

// The uncertainty of a chessboard calibration by a bootstrap over its views (Efron): `rounds`
// times, draw as many views as were used, with replacement (at least kMinDistinctViews distinct;
// a draw with fewer is drawn again), and calibrate them again with cv::stereoCalibrate, both
// cameras' intrinsics and the extrinsics free, starting from the calibration's (fast: a few
// iterations from a good start); then cv::stereoRectify. The standard deviations over the rounds
// are those of StereoCalibrationUncertainty: the focal length (the mean of fx, fy of both cameras,
// which maps the rectified pixels to rays: the rectified P1(0,0) of alpha 0 is scaled with the
// distortion to crop the frame, a choice and not an error, 3.5 % in a test) and the baseline
// |T|, relative to their mean, each camera's cx and cy (the four in quadrature / 2: the rms of
// one), and the rotation of the right camera relative to the calibration's, R_b R^T as a rotation
// vector in Cr, expressed in the rectified rig frame (R2 of the calibration), per axis.
// Deterministic for a seed (std::mt19937_64, indices by modulo); `rounds` bounds the time: one
// cv::stereoCalibrate of the n views per round (13 pairs of 640x480, 50 rounds: 1.5 s of CPU,
// 5 s of wall time on this 2-core machine shared by four builds; `calibrate` reports it).
struct CalibrationBootstrapOptions {
  int rounds = 50;         // >= 2 (calibrate --bootstrap; 0 there: none)
  std::uint64_t seed = 1;  // calibrate --seed
};

struct CalibrationBootstrap {
  StereoCalibrationUncertainty uncertainty;
  int rounds = 0;         // rounds that gave a calibration
  int failed_rounds = 0;  // rounds cv::stereoCalibrate or cv::stereoRectify failed on (not used)
  double seconds = 0.0;   // wall time
  // The standard deviation of the disparity offset (px) the rounds' cameras give a point at
  // infinity on the rectified optical axis: the rotation about y_S and the principal points
  // together, as the estimator suffers them. The joint fit trades cx against R (their errors
  // are anti-correlated), so this is much smaller than the raw extrinsic rotation's f sigma_y;
  // it is what uncertainty.rotation_rad.y() holds (this over f: the residual rotation about y_S
  // after rectification, as calibration_uncertainty.h defines it).
  double disparity_offset_px = 0.0;
};

// Throws std::invalid_argument for a result without its views (board_points empty), rounds < 2,
// or fewer than 2 rounds that succeed.
CalibrationBootstrap BootstrapStereoCalibration(const StereoCalibrationResult& result,
                                                const CalibrationBootstrapOptions& options = {});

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
