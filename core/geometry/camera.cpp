#include "core/geometry/camera.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace qs {
namespace {

constexpr double kPi = 3.14159265358979323846;

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

}  // namespace

CameraIntrinsics CameraIntrinsics::FromFov(int width_px, int height_px, double fov_x_deg) {
  Require(width_px > 0 && height_px > 0, "width_px/height_px", "a positive image size");
  Require(std::isfinite(fov_x_deg) && fov_x_deg > 0 && fov_x_deg < 180, "fov_x_deg",
          "a horizontal field of view in (0, 180) deg");
  CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = 0.5 * width_px / std::tan(0.5 * fov_x_deg * kPi / 180.0);
  k.fy_px = k.fx_px;
  k.cx_px = 0.5 * (width_px - 1);
  k.cy_px = 0.5 * (height_px - 1);
  return k;
}

void CameraIntrinsics::Validate(const std::string& prefix) const {
  Require(width_px >= 1 && width_px <= 65536, prefix + "width_px", "an integer in [1, 65536]");
  Require(height_px >= 1 && height_px <= 65536, prefix + "height_px", "an integer in [1, 65536]");
  Require(std::isfinite(fx_px) && fx_px > 0, prefix + "fx_px", "a finite focal length > 0 px");
  Require(std::isfinite(fy_px) && fy_px > 0, prefix + "fy_px", "a finite focal length > 0 px");
  // Outside the image is legal (a wide lens rectified to a narrower, shifted view, as OpenCV's
  // stereoRectify and ROS calibrations produce); farther than one image size is a unit error.
  Require(std::isfinite(cx_px) && cx_px >= -width_px && cx_px <= 2.0 * width_px, prefix + "cx_px",
          "a principal point within one image size of the image, in [-width_px, 2 width_px]");
  Require(std::isfinite(cy_px) && cy_px >= -height_px && cy_px <= 2.0 * height_px, prefix + "cy_px",
          "a principal point within one image size of the image, in [-height_px, 2 height_px]");
  const Distortion& d = distortion;
  Require(std::isfinite(d.k1) && std::isfinite(d.k2) && std::isfinite(d.p1) &&
              std::isfinite(d.p2) && std::isfinite(d.k3),
          prefix + "distortion", "finite coefficients k1 k2 p1 p2 k3");
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return K;
}

cv::Matx33d CameraIntrinsics::ToOpenCvK() const {
  return {fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1};
}

double CameraIntrinsics::fov_x_deg() const {
  return 2.0 * std::atan(0.5 * width_px / fx_px) * 180.0 / kPi;
}

double CameraIntrinsics::fov_y_deg() const {
  return 2.0 * std::atan(0.5 * height_px / fy_px) * 180.0 / kPi;
}

namespace {

// First radius where d(r_d)/dr = radial(r^2) + 2 r^2 radial'(r^2) stops being positive, by a
// scan out to r = 20 (about 174 deg across), then bisection.
double MonotonicRadius(const Distortion& d) {
  if (d.k1 == 0 && d.k2 == 0 && d.k3 == 0) return std::numeric_limits<double>::infinity();
  auto slope = [&](double r) {
    const double r2 = r * r;
    return 1.0 + r2 * (3.0 * d.k1 + r2 * (5.0 * d.k2 + r2 * 7.0 * d.k3));
  };
  constexpr double kStep = 0.01, kMax = 20.0;
  double lo = 0.0;
  for (double r = kStep; r <= kMax; r += kStep) {
    if (slope(r) <= 0.0) {
      double hi = r;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (slope(mid) > 0.0 ? lo : hi) = mid;
      }
      return lo;
    }
    lo = r;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

PinholeCamera::PinholeCamera(const CameraIntrinsics& intrinsics)
    : k_(intrinsics), valid_radius_(0.0) {
  k_.Validate();
  valid_radius_ = MonotonicRadius(k_.distortion);
}

Eigen::Vector2d PinholeCamera::Distort(const Eigen::Vector2d& x_n) const {
  const Distortion& d = k_.distortion;
  const double x = x_n.x(), y = x_n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
          y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
}

Eigen::Matrix2d PinholeCamera::DistortJacobian(const Eigen::Vector2d& x_n) const {
  const Distortion& d = k_.distortion;
  const double x = x_n.x(), y = x_n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double dradial_dr2 = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
  Eigen::Matrix2d J;
  J(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
  J(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  J(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  J(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return J;
}

std::optional<Eigen::Vector2d> PinholeCamera::Undistort(const Eigen::Vector2d& x_d) const {
  if (!x_d.allFinite()) return std::nullopt;
  if (k_.distortion.IsZero()) return x_d;
  Eigen::Vector2d x = x_d;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d r = Distort(x) - x_d;
    if (r.norm() < 1e-14) break;
    const Eigen::Matrix2d J = DistortJacobian(x);
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return std::nullopt;
    x -= J.inverse() * r;
    if (!x.allFinite()) return std::nullopt;
  }
  if ((Distort(x) - x_d).norm() >= 1e-12 || x.norm() > valid_radius_) return std::nullopt;
  return x;
}

Eigen::Vector2d PinholeCamera::NormalizedToPixel(const Eigen::Vector2d& x_d) const {
  return {k_.fx_px * x_d.x() + k_.cx_px, k_.fy_px * x_d.y() + k_.cy_px};
}

Eigen::Vector2d PinholeCamera::PixelToNormalized(const Eigen::Vector2d& pixel) const {
  return {(pixel.x() - k_.cx_px) / k_.fx_px, (pixel.y() - k_.cy_px) / k_.fy_px};
}

std::optional<Eigen::Vector2d> PinholeCamera::Project(const Eigen::Vector3d& p_CQ) const {
  if (!p_CQ.allFinite() || p_CQ.z() <= 0.0) return std::nullopt;
  const Eigen::Vector2d x_n = p_CQ.head<2>() / p_CQ.z();
  if (x_n.norm() > valid_radius_) return std::nullopt;
  return NormalizedToPixel(Distort(x_n));
}

std::optional<Eigen::Vector3d> PinholeCamera::Unproject(const Eigen::Vector2d& pixel,
                                                        double depth_m) const {
  if (!(depth_m > 0.0) || !std::isfinite(depth_m)) return std::nullopt;
  const auto x_n = Undistort(PixelToNormalized(pixel));
  if (!x_n) return std::nullopt;
  return Eigen::Vector3d(x_n->x() * depth_m, x_n->y() * depth_m, depth_m);
}

std::optional<Eigen::Vector3d> PinholeCamera::PixelRay(const Eigen::Vector2d& pixel) const {
  const auto x_n = Undistort(PixelToNormalized(pixel));
  if (!x_n) return std::nullopt;
  return Eigen::Vector3d(x_n->x(), x_n->y(), 1.0).normalized();
}

bool PinholeCamera::InImage(const Eigen::Vector2d& pixel, double margin_px) const {
  return pixel.allFinite() && pixel.x() >= -0.5 + margin_px &&
         pixel.x() <= k_.width_px - 0.5 - margin_px && pixel.y() >= -0.5 + margin_px &&
         pixel.y() <= k_.height_px - 0.5 - margin_px;
}

}  // namespace qs
