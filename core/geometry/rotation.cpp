#include "core/geometry/rotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace qs {

Eigen::Matrix3d RotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

Eigen::Matrix3d RotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

Eigen::Matrix3d RotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix3d RotationFromEulerZyx(const EulerZyx& e) {
  return RotZ(e.yaw) * RotY(e.pitch) * RotX(e.roll);
}

EulerZyx EulerZyxFromRotation(const Eigen::Matrix3d& R) {
  // R(2,0) = -sin(pitch). Near |sin(pitch)| = 1 the atan2 forms for roll and yaw lose their
  // arguments, so use the gimbal-lock form there.
  EulerZyx e;
  const double s = std::clamp(-R(2, 0), -1.0, 1.0);
  const double c = std::hypot(R(0, 0), R(1, 0));  // |cos(pitch)|, >= 0
  e.pitch = std::atan2(s, c);
  if (c > 1e-9) {
    e.roll = std::atan2(R(2, 1), R(2, 2));
    e.yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // pitch = +pi/2: R(0,1) = sin(roll - yaw), R(1,1) = cos(roll - yaw);
    // pitch = -pi/2: R(0,1) = -sin(roll + yaw), R(1,1) = cos(roll + yaw). With roll = 0 both
    // read R(0,1) = -sin(yaw), R(1,1) = cos(yaw).
    e.roll = 0.0;
    e.yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return e;
}

bool IsRotation(const Eigen::Matrix3d& R, double tol) {
  if (!R.allFinite()) return false;
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return ortho <= tol && std::abs(R.determinant() - 1.0) <= 3.0 * tol;
}

// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's fixed-size JacobiSVD at -O3.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
Eigen::Matrix3d FitToRotation(const Eigen::Matrix3d& M) {
  if (!M.allFinite()) throw std::invalid_argument("FitToRotation: matrix is not finite");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(2) <= 1e-12 * std::max(1.0, svd.singularValues()(0))) {
    throw std::invalid_argument("FitToRotation: matrix is singular");
  }
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace qs
