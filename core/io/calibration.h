// Stereo calibration of a real rig: the value type StereoCalibration, its parts (lens model,
// rectification) and its checks, and the conventions every calibration file shares. Loading,
// writing, calibrating and rectifying live in the headers included at the end.
//
// Frames (DESIGN.md): Cl, Cr the left and right cameras, OpenCV optical convention (x right,
// y down, z along the optical axis). Nl, Nr the rectified ("new") cameras of cv::stereoRectify:
// they share one orientation, that of the rectified rig S (rigs.h), and for a horizontal rig Nr is
// Nl moved by the baseline b along +x_Nl. Pixels follow OpenCV (camera.h): (0, 0) is the centre
// of the top-left pixel.
//
// Units: intrinsics, P1, P2 in pixels; R_CrCl and p_CrCl (OpenCV's R and T) map a point from the
// left to the right camera, p_Cr = R_CrCl p_Cl + p_CrCl, with p_CrCl in metres; the disparity
// d = u_left - u_right in px; Q maps (u, v, d, 1) to homogeneous p_Nl in metres.
//
// An image size of 0 x 0 (width_px = height_px = 0 in both cameras) means "unknown": OpenCV's
// stereo files often leave it out. Everything loads without it; building rectification maps,
// computing a rectification and RectifiedStereoRig (rectification.h) need it and throw
// std::invalid_argument.
//
// Lens models. CameraIntrinsics::distortion is OpenCV's pinhole model (k1 k2 p1 p2 k3, ROS
// "plumb_bob"). A fisheye rig (OpenCV's cv::fisheye, ROS "equidistant") keeps its k1..k4 in
// left_fisheye / right_fisheye and zero in CameraIntrinsics::distortion, so that nothing that only
// knows the pinhole model applies fisheye coefficients as if they were k1 k2 p1 p2. The loaders
// read the model a file names (`distortion_model`); where a file names none, or names one its
// coefficients contradict, they decide from the coefficient count and say so in
// distortion_model_note:
//   5 (or 8, 12, 14 with the extra coefficients zero) -> plumb_bob;
//   4 -> equidistant (fisheye) k1..k4: cv::fisheye::stereoCalibrate writes four, while
//        cv::stereoCalibrate and ROS's pinhole calibrator write five. This covers ROS files that
//        label four fisheye coefficients "plumb_bob" (a ROS plumb_bob has five: k1 k2 t1 t2 k3),
//        as ../shared/data/calibration/ros_image_pipeline_fisheye_stereo/left.yaml does;
//   0 -> plumb_bob without distortion.
// Non-zero rational (k4..k6), thin-prism or tilt coefficients are rejected: CameraIntrinsics
// cannot hold them.
//
// Errors: the loaders and the writer throw CalibrationError, one line "SOURCE: FIELD: expected
// ..., got ..." (which file, which key); Validate(), the chessboard calibration and the
// rectification functions throw std::invalid_argument naming the field ("p_CrCl: expected ...").
#pragma once

#include "core/base/input_error.h"

#include <Eigen/Core>
#include <opencv2/core/matx.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/estimation/calibration_uncertainty.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"

namespace qs {

class CalibrationError : public InputError {
 public:
  // source: the file (may be empty); field: its key ("K1", "camera_matrix.data"; may be empty
  // for file-level errors); message: "expected ..., got ...".
  CalibrationError(std::string source, std::string field, std::string message);

  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_, field_, message_;
};

enum class DistortionModel {
  kPlumbBob,     // pinhole, k1 k2 p1 p2 k3 in CameraIntrinsics::distortion
  kEquidistant,  // fisheye (Kannala-Brandt), k1..k4 in FisheyeDistortion
};

// "plumb_bob" or "equidistant", the ROS names (also written to OpenCV files by the writer).
const char* DistortionModelName(DistortionModel model);

// OpenCV's fisheye model: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
// theta the angle of the ray from the optical axis, pixel = K (theta_d / r) (x, y) for r = |(x,
// y)|.
struct FisheyeDistortion {
  double k1 = 0.0, k2 = 0.0, k3 = 0.0, k4 = 0.0;
  cv::Vec4d ToOpenCv() const { return {k1, k2, k3, k4}; }
};

// The output of cv::stereoRectify, in its names.
struct StereoRectification {
  Eigen::Matrix3d R1 = Eigen::Matrix3d::Identity();  // R_NlCl: p_Nl = R1 p_Cl
  Eigen::Matrix3d R2 = Eigen::Matrix3d::Identity();  // R_NrCr
  // Projection of the rectified cameras, px: pixel ~ P1 (p_Nl, 1) and ~ P2 (p_Nl, 1). For a
  // horizontal rig P2(0, 3) = -fx b; for a vertical one P2(1, 3) = -fy b.
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Identity();
  Eigen::Matrix<double, 3, 4> P2 = Eigen::Matrix<double, 3, 4>::Identity();
  Eigen::Matrix4d Q = Eigen::Matrix4d::Identity();  // (u, v, d, 1) -> homogeneous p_Nl (m)
};

// Q as cv::stereoRectify builds it from P1 and P2 (horizontal rig when |P2(0,3)| >= |P2(1,3)|).
// Precondition: P1 and P2 share their 3x3 part with fx > 0 and P2 has a baseline term.
Eigen::Matrix4d DisparityToDepthMatrix(const Eigen::Matrix<double, 3, 4>& P1,
                                       const Eigen::Matrix<double, 3, 4>& P2);

struct StereoCalibration {
  CameraIntrinsics left;   // K, image size (0 x 0: unknown), plumb-bob distortion
  CameraIntrinsics right;  // same image size as left
  DistortionModel distortion_model = DistortionModel::kPlumbBob;  // both cameras
  FisheyeDistortion left_fisheye, right_fisheye;                  // used only when kEquidistant
  // Empty when the model was read as the source named it; otherwise how it was decided (above).
  std::string distortion_model_note;

  Eigen::Matrix3d R_CrCl = Eigen::Matrix3d::Identity();  // OpenCV's R
  Eigen::Vector3d p_CrCl{-0.15, 0.0, 0.0};               // OpenCV's T (m), position of Cl in Cr

  std::optional<StereoRectification> rectification;
  std::optional<double> rms_reprojection_error_px;  // of the calibration that made it, if known
  // How well it is known (core/estimation/calibration_uncertainty.h): `calibrate` bootstraps its
  // views (chessboard_calibration.h), the OpenCV files keep it under `uncertainty`. All zero:
  // unknown (ROS files, older files).
  StereoCalibrationUncertainty uncertainty;

  bool has_image_size() const { return left.width_px > 0 && left.height_px > 0; }
  double baseline_m() const { return p_CrCl.norm(); }
  // Lossy: R_CrCl fitted to the nearest rotation (files carry 6 to 17 digits).
  RigidTransform X_CrCl() const;

  // Throws std::invalid_argument("<field>: expected ...") for the first bad field: intrinsics
  // (CameraIntrinsics::Validate, or without the principal-point bound when the size is unknown),
  // one image size for both cameras, zero plumb-bob distortion for a fisheye rig, finite
  // coefficients, rotations (orthonormal with det +1 to 1e-5, which 6-decimal ROS files meet),
  // a baseline in (0, 10] m (a larger one is most likely in mm), rectification projections with
  // positive focal lengths whose baseline agrees with |p_CrCl| to 0.1 %, a non-negative RMS.
  // It is also the sanity gate every reader's result passes (issue 19): fx, fy at most 1e5 px
  // with fx / fy in [1/4, 4], distortion coefficients of magnitude at most 100, and the rig's
  // geometry the estimators assume: a horizontal rig (|T.x| >= 0.9 |T|; a vertical or
  // front-to-back rig is refused) with the right camera on the right (T.x < 0; a flipped sign,
  // left and right swapped, is refused), each message saying what to do; an uncertainty whose
  // standard deviations are negative, non-finite or absurd ("uncertainty.focal_rel: ...").
  void Validate() const;
};

}  // namespace qs

// The umbrella for the calibration files: code that included this one header for everything keeps
// compiling. New code should include the header it needs.
#include "core/io/calibration_opencv.h"
#include "core/io/calibration_ros.h"
#include "core/io/chessboard_calibration.h"
#include "core/io/rectification.h"
