// Private to the calibration files (calibration.cpp, calibration_opencv.cpp, calibration_ros.cpp,
// chessboard_calibration.cpp, rectification.cpp): the helpers more than one of them needs, so that
// every file reads a lens model, checks a camera matrix and words an error the same way. Nothing
// outside core/io includes it; use the public headers named in calibration.h.
//
// Conventions (frames, units, lens models, error text) as in calibration.h. The helpers taking a
// source and a field throw CalibrationError; Require throws std::invalid_argument.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/camera.h"
#include "core/io/calibration.h"

namespace qs::calibration_detail {

// Orthonormality tolerance for every rotation a file gives (Validate and the ROS loader).
inline constexpr double kRotationTol = 1e-5;  // 6-decimal files (ROS) are orthonormal to about 3e-6

// Throws std::invalid_argument("<field>: expected <expected>") unless ok.
void Require(bool ok, const std::string& field, const std::string& expected);

// The shortest decimal that reads back as x: error messages show the number the file holds.
std::string Num(double x);

// Newlines to spaces, trailing spaces dropped: CalibrationError promises one line.
std::string OneLine(std::string s);

std::string ShapeText(int rows, int cols);  // "3x4"

// --- Eigen <-> OpenCV ------------------------------------------------------------------------

template <int R, int C>
cv::Mat ToMat(const Eigen::Matrix<double, R, C>& m) {
  cv::Mat out(R, C, CV_64F);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

template <int R, int C>
Eigen::Matrix<double, R, C> FromMat(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  Eigen::Matrix<double, R, C> out;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) out(r, c) = d.at<double>(r, c);
  return out;
}

cv::Mat KMat(const CameraIntrinsics& k);
cv::Mat PlumbBobMat(const Distortion& d);        // 1x5 k1 k2 p1 p2 k3
cv::Mat FisheyeMat(const FisheyeDistortion& d);  // 1x4 k1 k2 k3 k4

// --- Lens model from coefficients ------------------------------------------------------------

struct Lens {
  DistortionModel model = DistortionModel::kPlumbBob;
  Distortion plumb_bob;
  FisheyeDistortion fisheye;
  bool inferred_fisheye = false;  // four coefficients read as fisheye without the file saying so
};

// Decides the lens model from the coefficients as calibration.h describes; throws CalibrationError
// (source, field) for a count or model it cannot hold.
// declared: the file's distortion_model ("" when it names none).
Lens InterpretDistortion(const std::vector<double>& d, const std::string& declared,
                         const std::string& source, const std::string& field);

// The distortion_model_note for four coefficients read as fisheye; what: where they came from.
std::string FisheyeNote(const std::string& what, const std::string& declared);

// Throws CalibrationError unless K is [fx 0 cx; 0 fy cy; 0 0 1] (CameraIntrinsics has no skew).
void RequireCameraMatrix(const Eigen::Matrix3d& K, const std::string& source,
                         const std::string& field);

// fx fy cx cy from K, the given size, no distortion.
CameraIntrinsics IntrinsicsFrom(const Eigen::Matrix3d& K, int width_px, int height_px);

// Splits "field: rest" of an invalid_argument message.
std::pair<std::string, std::string> SplitField(const std::string& what);

bool StartsWith(const std::string& s, const std::string& prefix);

}  // namespace qs::calibration_detail
