// Pinhole camera with OpenCV's distortion model (k1 k2 p1 p2 k3, "plumb bob").
//
// Frames and units: the camera frame C follows the OpenCV optical convention (x right, y down,
// z along the optical axis), in metres. Pixels follow OpenCV too: (0, 0) is the centre of the
// top-left pixel, u to the right, v down, so an image of width W spans u in [-0.5, W - 0.5].
//
//   normalized  x_n = (X/Z, Y/Z)
//   distorted   x_d = x_n (1 + k1 r^2 + k2 r^4 + k3 r^6) + tangential(p1, p2),  r^2 = |x_n|^2
//   pixel       u = fx x_d + cx,  v = fy x_d.y + cy
//
// This equals cv::projectPoints for the same K and distortion (tests/geometry/camera_test.cpp).
// The radial model folds over far off-axis (r_d = r (1 + k1 r^2 + ...) stops growing, e.g. at
// r = 0.82 for k1 = -0.5); beyond that radius, valid_radius(), it images points on the wrong
// side, so Project and Undistort report std::nullopt there instead of a wrong answer.
// Undistortion inverts the model by Newton's method.
// CameraIntrinsics::Validate() throws std::invalid_argument naming the bad field.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/matx.hpp>
#include <optional>
#include <string>

namespace qs {

struct Distortion {
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
  bool IsZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
  cv::Vec<double, 5> ToOpenCv() const { return {k1, k2, p1, p2, k3}; }
};

struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 554.2562584220407;  // 640 px over a 60 deg horizontal field of view
  double fy_px = 554.2562584220407;
  double cx_px = 319.5;  // image centre in the pixel-centre convention: (W - 1) / 2
  double cy_px = 239.5;
  Distortion distortion;

  // Square pixels, principal point at the image centre, no distortion. fov_x_deg is the
  // horizontal field of view from the left edge of the image to the right edge.
  // Throws std::invalid_argument for a non-positive size or a field of view outside (0, 180).
  static CameraIntrinsics FromFov(int width_px, int height_px, double fov_x_deg);

  // Throws std::invalid_argument("<prefix>fx_px: ...") for the first field out of range.
  void Validate(const std::string& prefix = "") const;

  Eigen::Matrix3d K() const;
  cv::Matx33d ToOpenCvK() const;
  double fov_x_deg() const;  // edge to edge, ignoring distortion
  double fov_y_deg() const;
};

class PinholeCamera {
 public:
  explicit PinholeCamera(const CameraIntrinsics& intrinsics);  // validates

  const CameraIntrinsics& intrinsics() const { return k_; }

  // Largest normalized radius |x_n| up to which the radial model is monotonic (infinity when it
  // is everywhere, e.g. without distortion). Tangential terms are not considered.
  double valid_radius() const { return valid_radius_; }

  // Applies the distortion model to a normalized point.
  Eigen::Vector2d Distort(const Eigen::Vector2d& x_n) const;
  // Jacobian d(x_d)/d(x_n) of Distort.
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& x_n) const;
  // Inverse of Distort; nullopt where Newton's method does not converge to 1e-12.
  std::optional<Eigen::Vector2d> Undistort(const Eigen::Vector2d& x_d) const;

  // Pixel of a point in the camera frame; nullopt when the point is not in front (Z <= 0) or lies
  // beyond valid_radius().
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_CQ) const;
  // The point at depth Z (along the optical axis) that projects to the pixel; nullopt when the
  // pixel cannot be undistorted or depth_m <= 0.
  std::optional<Eigen::Vector3d> Unproject(const Eigen::Vector2d& pixel, double depth_m) const;
  // Unit direction, in C, of the ray through the pixel (z > 0).
  std::optional<Eigen::Vector3d> PixelRay(const Eigen::Vector2d& pixel) const;

  Eigen::Vector2d NormalizedToPixel(const Eigen::Vector2d& x_d) const;
  Eigen::Vector2d PixelToNormalized(const Eigen::Vector2d& pixel) const;  // still distorted

  // True when the pixel lies inside the image, at least margin_px from its border.
  bool InImage(const Eigen::Vector2d& pixel, double margin_px = 0.0) const;

 private:
  CameraIntrinsics k_;
  double valid_radius_;
};

}  // namespace qs
