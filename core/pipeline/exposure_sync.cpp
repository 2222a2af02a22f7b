#include "core/pipeline/exposure_sync.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace qs {

RigidTransform RigMotion::Between(double dt_s) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (has_rate) {
    const Eigen::Vector3d theta = w_S * dt_s;
    const double angle = theta.norm();
    if (angle > 0.0) R = Eigen::AngleAxisd(angle, theta / angle).toRotationMatrix();
  }
  const Eigen::Vector3d p = has_velocity ? Eigen::Vector3d(v_S * dt_s) : Eigen::Vector3d::Zero();
  return RigidTransform(R, p);
}

RigMotion RigMotionFrom(const AttitudeSample& attitude, const Eigen::Matrix3d& R_BS,
                        const std::optional<Eigen::Vector3d>& v_S) {
  RigMotion m;
  if (attitude.valid && attitude.has_rate && attitude.w_WB_B.allFinite()) {
    m.has_rate = true;
    m.w_S = R_BS.transpose() * attitude.w_WB_B;
  }
  if (v_S && v_S->allFinite()) {
    m.has_velocity = true;
    m.v_S = *v_S;
  }
  return m;
}

std::optional<Eigen::Vector2d> SyncedPixel(const PinholeCamera& camera, const RigidTransform& X_SC,
                                           const Eigen::Vector2d& pixel, double depth_m, const RigMotion& motion,
                                           double dt_s) {
  if (!(depth_m > 0.0) || !std::isfinite(depth_m) || !std::isfinite(dt_s)) return std::nullopt;
  const std::optional<Eigen::Vector3d> p_CQ = camera.Unproject(pixel, depth_m);
  if (!p_CQ) return std::nullopt;
  // The point in the first exposure's rig frame, then in the camera as it was then.
  const Eigen::Vector3d p_SlQ = motion.Between(dt_s) * (X_SC * *p_CQ);
  return camera.Project(X_SC.inverse() * p_SlQ);
}

void RigVelocityTracker::Add(std::int64_t t_ns, const Eigen::Vector3d& p_SL, const Eigen::Matrix3d& R_WS) {
  if (!p_SL.allFinite()) {
    Reset();
    return;
  }
  const Eigen::Vector3d p_W = -(R_WS * p_SL);  // the rig relative to the landmark, level frame
  if (has_last_ && t_ns == t_last_ns_) return;  // the same exposure again adds nothing
  if (has_last_) {
    const double dt = 1e-9 * static_cast<double>(t_ns - t_last_ns_);
    if (!(dt > 0.0) || dt > max_gap_s_) {
      has_velocity_ = false;
      innovations_ = 0;
    } else {
      const Eigen::Vector3d v = (p_W - p_last_W_) / dt;
      if (!has_velocity_) {
        v_W_ = v;
        s2_ = 0.0;
        has_velocity_ = true;
      } else {
        const double a = dt / (tau_s_ + dt);
        const double inn2 = (v - v_W_).head<2>().squaredNorm();
        v_W_ += a * (v - v_W_);
        // The innovations' mean square over some ten frames (the first ones count whole).
        const double b = std::max(dt / (10.0 * tau_s_ + dt), 1.0 / static_cast<double>(++innovations_));
        s2_ += b * (inn2 - s2_);
      }
    }
  }
  has_last_ = true;
  t_last_ns_ = t_ns;
  p_last_W_ = p_W;
}

std::optional<Eigen::Vector3d> RigVelocityTracker::VelocityS(const Eigen::Matrix3d& R_WS) const {
  if (!has_velocity_) return std::nullopt;
  return Eigen::Vector3d(R_WS.transpose() * v_W_);
}

}  // namespace qs
