// RigidTransform: a proper rigid motion X_AB = (R_AB, p_AB), in Drake's monogram notation.
//
// X_AB maps a point expressed in frame B to frame A: p_AQ = X_AB * p_BQ = R_AB * p_BQ + p_AB.
// Composition follows the frames: X_AC = X_AB * X_BC; X_BA = X_AB.inverse().
// Units: metres. The rotation is checked at construction (orthonormal, det +1, to 1e-9) and
// the translation must be finite; violations throw std::invalid_argument. FitToRotation in
// rotation.h is the lossy way to build one from a nearly orthonormal matrix.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace qs {

class RigidTransform {
 public:
  RigidTransform() = default;  // identity
  RigidTransform(const Eigen::Matrix3d& R_AB, const Eigen::Vector3d& p_AB);
  explicit RigidTransform(const Eigen::Vector3d& p_AB);  // pure translation

  // Throws std::invalid_argument unless the 3x3 block is a rotation and the last row is 0 0 0 1.
  static RigidTransform FromMatrix4(const Eigen::Matrix4d& T);

  const Eigen::Matrix3d& rotation() const { return R_; }
  const Eigen::Vector3d& translation() const { return p_; }

  Eigen::Matrix4d matrix() const;
  Eigen::Isometry3d isometry() const;

  RigidTransform inverse() const;
  RigidTransform operator*(const RigidTransform& X_BC) const;   // X_AB * X_BC = X_AC
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_BQ) const;  // p_AQ

  // Largest difference of rotation entries and of translation components.
  bool IsNearlyEqualTo(const RigidTransform& other, double tol) const;

 private:
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
};

}  // namespace qs
