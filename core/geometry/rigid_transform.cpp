#include "core/geometry/rigid_transform.h"

#include <stdexcept>

#include "core/geometry/rotation.h"

namespace qs {

RigidTransform::RigidTransform(const Eigen::Matrix3d& R_AB, const Eigen::Vector3d& p_AB)
    : R_(R_AB), p_(p_AB) {
  if (!IsRotation(R_AB)) {
    throw std::invalid_argument("RigidTransform: rotation is not orthonormal with det +1");
  }
  if (!p_AB.allFinite()) throw std::invalid_argument("RigidTransform: translation is not finite");
}

RigidTransform::RigidTransform(const Eigen::Vector3d& p_AB)
    : RigidTransform(Eigen::Matrix3d::Identity(), p_AB) {}

RigidTransform RigidTransform::FromMatrix4(const Eigen::Matrix4d& T) {
  if (!T.allFinite() || (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    throw std::invalid_argument("RigidTransform: last row of a 4x4 transform must be 0 0 0 1");
  }
  return RigidTransform(T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>());
}

Eigen::Matrix4d RigidTransform::matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R_;
  T.topRightCorner<3, 1>() = p_;
  return T;
}

Eigen::Isometry3d RigidTransform::isometry() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_;
  X.translation() = p_;
  return X;
}

RigidTransform RigidTransform::inverse() const {
  RigidTransform X;
  X.R_ = R_.transpose();
  X.p_ = -(X.R_ * p_);
  return X;
}

RigidTransform RigidTransform::operator*(const RigidTransform& X_BC) const {
  RigidTransform X_AC;
  X_AC.R_ = R_ * X_BC.R_;
  X_AC.p_ = R_ * X_BC.p_ + p_;
  return X_AC;
}

Eigen::Vector3d RigidTransform::operator*(const Eigen::Vector3d& p_BQ) const {
  return R_ * p_BQ + p_;
}

bool RigidTransform::IsNearlyEqualTo(const RigidTransform& other, double tol) const {
  return (R_ - other.R_).cwiseAbs().maxCoeff() <= tol &&
         (p_ - other.p_).cwiseAbs().maxCoeff() <= tol;
}

}  // namespace qs
