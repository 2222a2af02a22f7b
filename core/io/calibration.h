// Stereo calibration of a real rig: the value type, loaders for OpenCV and ROS files, a writer,
// calibration from chessboard pairs, and rectification (maps and the rectified StereoRig).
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
// computing a rectification and RectifiedStereoRig need it and throw std::invalid_argument.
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
// Errors: loaders and the writer throw CalibrationError, one line "SOURCE: FIELD: expected ...,
// got ..." (which file, which key); Validate(), the chessboard calibration and the rectification
// functions throw std::invalid_argument naming the field ("p_CrCl: expected ...").
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"
#include "core/geometry/rigs.h"

namespace qs {

class CalibrationError : public std::runtime_error {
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
  void Validate() const;
};

// --- OpenCV FileStorage (YAML, XML or JSON, whatever cv::FileStorage reads) -----------------
// Keys: K1 D1 K2 D2 R T (M1 and M2 are accepted for K1 and K2, as OpenCV's stereo_calib sample
// writes them), optional R1 R2 P1 P2 Q (all five or none), optional image size (image_width and
// image_height, width and height, or image_size [w, h]), optional distortion_model, optional
// rms_reprojection_error_px (or rms). Matrices as !!opencv-matrix or plain sequences.
// A file with intrinsics only (OpenCV's intrinsics.yml: M1 D1 M2 D2) is rejected: without R and T
// it is no stereo calibration. The sample writes R and T to a second file, extrinsics.yml; load
// the two together with the two-path overload.
StereoCalibration LoadOpenCvStereoCalibration(const std::string& path);
// Each key is looked up in intrinsics_path first, then in extrinsics_path.
StereoCalibration LoadOpenCvStereoCalibration(const std::string& intrinsics_path,
                                              const std::string& extrinsics_path);

// Writes the keys above (K1 D1 K2 D2 R T, the rectification and RMS when present, image_width
// and image_height when known, distortion_model always) in the format the extension names
// (.xml, .json, otherwise YAML), through a temporary file. Doubles keep all 17 digits, so loading
// gives back exactly the same numbers. Throws std::invalid_argument when calib is invalid and
// CalibrationError when the file cannot be written.
void SaveOpenCvStereoCalibration(const StereoCalibration& calib, const std::string& path);

// --- ROS camera_info YAML (camera_calibration_parsers) ---------------------------------------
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

// --- Calibration from chessboard pairs --------------------------------------------------------
struct StereoCalibrationResult {
  StereoCalibration calibration;           // plumb bob, with rectification and RMS
  double rms_reprojection_error_px = 0.0;  // cv::stereoCalibrate's RMS over both cameras
  double left_rms_px = 0.0;                // cv::calibrateCamera RMS of each camera alone
  double right_rms_px = 0.0;
  // |y_left - y_right| of the corner pairs after rectification (undistorted, rectified), px.
  double epipolar_error_mean_px = 0.0;
  double epipolar_error_max_px = 0.0;
  int pairs_used = 0;
  std::vector<bool> pair_used;  // per input pair: the board was found in both images
};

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
// a board smaller than 2x2, a square size not finite or <= 0, or fewer than 3 usable pairs.
StereoCalibrationResult CalibrateStereoFromChessboards(
    const std::vector<std::pair<cv::Mat, cv::Mat>>& pairs, cv::Size inner_corners, double square_m);

// --- Rectification ---------------------------------------------------------------------------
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
