#include "core/geometry/rigs.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

bool IsUnit(const Eigen::Vector3d& v) { return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-9; }

Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

}  // namespace

RigidTransform DownLookingMount(const Eigen::Vector3d& p_BS) {
  Eigen::Matrix3d R_BS;
  R_BS.col(0) = -Eigen::Vector3d::UnitY();  // x_S: right in the image = -y_B
  R_BS.col(1) = -Eigen::Vector3d::UnitX();  // y_S: down in the image = towards the tail
  R_BS.col(2) = -Eigen::Vector3d::UnitZ();  // z_S: optical axis, at the floor
  return RigidTransform(R_BS, p_BS);
}

void StereoRig::Validate(const std::string& prefix) const {
  camera.Validate(prefix + "camera.");
  Require(std::isfinite(baseline_m) && baseline_m > 0 && baseline_m <= 10, prefix + "baseline_m",
          "a baseline in (0, 10] m");
}

RigidTransform StereoRig::X_SCl() const {
  return RigidTransform(Eigen::Vector3d(-0.5 * baseline_m, 0, 0));
}

RigidTransform StereoRig::X_SCr() const {
  return RigidTransform(Eigen::Vector3d(0.5 * baseline_m, 0, 0));
}

double StereoRig::DisparityAtDepth(double depth_m) const {
  return camera.fx_px * baseline_m / depth_m;
}

std::optional<double> StereoRig::DepthFromDisparity(double disparity_px) const {
  if (!std::isfinite(disparity_px) || disparity_px <= 0.0) return std::nullopt;
  return camera.fx_px * baseline_m / disparity_px;
}

StereoRig::PixelPair StereoRig::Project(const Eigen::Vector3d& p_SQ) const {
  const PinholeCamera cam(camera);
  return {cam.Project(X_SCl().inverse() * p_SQ), cam.Project(X_SCr().inverse() * p_SQ)};
}

void PanTiltHead::Validate(const std::string& prefix) const {
  Require(p_SH.allFinite(), prefix + "p_SH", "a finite pivot position (m)");
  Require(IsUnit(pan_axis_S), prefix + "pan_axis_S", "a unit vector");
  Require(IsUnit(tilt_axis_P), prefix + "tilt_axis_P", "a unit vector");
  Require(std::abs(pan_axis_S.dot(tilt_axis_P)) < 1e-9, prefix + "tilt_axis_P",
          "an axis perpendicular to pan_axis_S");
  const Eigen::Vector3d c0 = X_HC.rotation().col(2);
  Require(std::abs(c0.dot(pan_axis_S)) < 1e-9 && std::abs(c0.dot(tilt_axis_P)) < 1e-9,
          prefix + "X_HC", "an optical axis perpendicular to both joint axes at rest");
}

RigidTransform PanTiltHead::X_SC(const JointAngles& q) const {
  const Eigen::Matrix3d R_SP = AxisRotation(pan_axis_S, q.pan_rad);
  const Eigen::Matrix3d R_PT = AxisRotation(tilt_axis_P, q.tilt_rad);
  const RigidTransform X_SH(FitToRotation(R_SP * R_PT), p_SH);
  return X_SH * X_HC;
}

std::optional<JointAngles> PanTiltHead::FixationAngles(const Eigen::Vector3d& p_SQ) const {
  const Eigen::Vector3d r = p_SQ - p_SH;
  if (!r.allFinite() || r.norm() < 1e-12) return std::nullopt;
  const Eigen::Vector3d d = r.normalized();
  const Eigen::Vector3d& a = pan_axis_S;
  const Eigen::Vector3d& t = tilt_axis_P;
  const Eigen::Vector3d c0 = X_HC.rotation().col(2);

  // Exact when the camera sits on the pivot: tilting moves c0 towards t x c0 (parallel to a);
  // panning keeps the component along a, then turns c0 onto the projection of d.
  const double s_ta = a.dot(t.cross(c0));  // +1 or -1 by Validate()
  JointAngles q;
  q.tilt_rad = std::asin(std::clamp(a.dot(d) / s_ta, -1.0, 1.0));
  const Eigen::Vector3d d_perp = d - a.dot(d) * a;
  q.pan_rad = std::atan2(a.dot(c0.cross(d_perp)), c0.dot(d_perp));

  // With the camera offset from the pivot, refine by Newton's method on the normalized image
  // coordinates of the point (which are zero on the optical axis).
  auto residual = [&](const JointAngles& qq, Eigen::Vector2d* res) {
    const Eigen::Vector3d p_CQ = X_SC(qq).inverse() * p_SQ;
    if (p_CQ.z() <= 1e-12) return false;
    *res = p_CQ.head<2>() / p_CQ.z();
    return true;
  };
  Eigen::Vector2d res;
  for (int it = 0; it < 30; ++it) {
    if (!residual(q, &res)) return std::nullopt;
    if (res.norm() < 1e-13) return q;
    Eigen::Matrix2d J;
    constexpr double h = 1e-7;
    Eigen::Vector2d rp;
    if (!residual({q.pan_rad + h, q.tilt_rad}, &rp)) return std::nullopt;
    J.col(0) = (rp - res) / h;
    if (!residual({q.pan_rad, q.tilt_rad + h}, &rp)) return std::nullopt;
    J.col(1) = (rp - res) / h;
    if (std::abs(J.determinant()) < 1e-12) return std::nullopt;
    const Eigen::Vector2d step = J.inverse() * res;
    q.pan_rad -= step.x();
    q.tilt_rad -= step.y();
  }
  return std::nullopt;
}

VergenceRig VergenceRig::Symmetric(const CameraIntrinsics& camera, double separation_m,
                                   const RigidTransform& X_BS) {
  VergenceRig rig;
  rig.camera = camera;
  rig.X_BS = X_BS;
  rig.head1.p_SH = Eigen::Vector3d(-0.5 * separation_m, 0, 0);
  rig.head1.pan_axis_S = Eigen::Vector3d::UnitY();
  rig.head2.p_SH = Eigen::Vector3d(0.5 * separation_m, 0, 0);
  rig.head2.pan_axis_S = -Eigen::Vector3d::UnitY();
  return rig;
}

void VergenceRig::Validate(const std::string& prefix) const {
  camera.Validate(prefix + "camera.");
  head1.Validate(prefix + "head1.");
  head2.Validate(prefix + "head2.");
  const double D = separation_m();
  Require(std::isfinite(D) && D > 1e-3 && D <= 10, prefix + "separation_m",
          "heads between 1 mm and 10 m apart");
}

const PanTiltHead& VergenceRig::head(int index) const {
  if (index == 1) return head1;
  if (index == 2) return head2;
  throw std::invalid_argument("VergenceRig::head: index must be 1 or 2");
}

}  // namespace qs
