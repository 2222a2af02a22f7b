// ROS camera_info YAML files (camera_calibration_parsers): one camera, or the stereo pair that
// ROS's camera_calibration writes (left.yaml, right.yaml), loaded as a StereoCalibration. Frames,
// units and how a lens model is decided from the coefficients: calibration.h.
//
// Throws CalibrationError naming the file and the key.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/geometry/camera.h"
#include "core/io/calibration.h"

namespace qs {

struct RosCameraInfo {
  std::string camera_name;      // empty when absent
  CameraIntrinsics intrinsics;  // K, image size, plumb-bob distortion
  DistortionModel distortion_model = DistortionModel::kPlumbBob;
  FisheyeDistortion fisheye;                                    // when kEquidistant
  std::string distortion_model_note;                            // as in StereoCalibration
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();  // R: p_N = R p_C
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Identity();  // P (px)
};

// Keys image_width, image_height, camera_matrix, distortion_coefficients, rectification_matrix,
// projection_matrix (each {rows, cols, data}), optional camera_name and distortion_model.
RosCameraInfo LoadRosCameraInfo(const std::string& path);
// The same from the file's text (strict YAML, config/yaml_strict.h); path names it in errors.
RosCameraInfo ParseRosCameraInfo(const std::string& text, const std::string& path);

// A stereo pair written by ROS's camera_calibration (left.yaml, right.yaml). ROS stores no R and
// T; they follow from the rectification. The rectified cameras are P_i = K_N [I | t_i] in one
// common frame (K_N the shared 3x3 part of P1 and P2, t_i = K_N^-1 P_i.col(3), t1 = 0 in practice)
// and p_Ni = R_i p_Ci, so p_Nr = R1 p_Cl + (t2 - t1), which gives
//   R_CrCl = R2^T R1,   p_CrCl = R2^T (t2 - t1),   Q = DisparityToDepthMatrix(P1, P2),
// with R1, R2 fitted to the nearest rotations first (lossy: ROS writes 6 decimals), so that
// |p_CrCl| is exactly the baseline of P2; rectification holds R1, R2, P1, P2 exactly as the files
// give them, and that Q. The files must agree on the image size, the distortion model and the
// rectified camera (the 3x3 parts of P1 and P2, to 1e-6).
StereoCalibration LoadRosStereoCalibration(const std::string& left_path,
                                           const std::string& right_path);
// The stereo calibration of two camera_info files already read (the sources name them).
StereoCalibration RosStereoCalibrationFrom(const RosCameraInfo& left, const RosCameraInfo& right,
                                           const std::string& left_source,
                                           const std::string& right_source);

}  // namespace qs
