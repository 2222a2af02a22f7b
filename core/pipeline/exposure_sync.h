// Two cameras that do not expose at the same time (free-running webcams: issue 18's `unsync`)
// see the landmark from two poses of a moving craft. A rig's estimators assume one pose. This
// brings the second camera's observation (the right camera, head 2) to the first one's exposure
// time, from what a real rig knows:
//   - the body's angular rate, from the flight controller (AttitudeSample::w_WB_B): over the
//     exposure offset dt the rig turns by R_δ = exp([w_S dt]x), w_S = R_SB w_B;
//   - the rig's velocity relative to the landmark, from the estimates of earlier frames
//     (RigVelocityTracker: the landmark's position in the level frame, differenced over frames),
//     which moves the rig by v_S dt.
// Model: constant rates over dt (tens of ms). X_SlSr = (R_δ, v_S dt): the rig at the second
// exposure in the rig frame of the first. A point the second camera C (X_SC, fixed on the rig, or
// the head's pose at its encoder reading) sees at pixel u with depth Z is, in S at the first
// exposure, X_SlSr X_SC Unproject(u, Z); its pixel as C would have seen it then is
// Project((X_SC)^-1 ...). SyncedPixel returns that pixel. The depth needs only be roughly known:
// the translation's part scales with 1/Z (an error of 10 % in Z is 10 % of a part that is itself
// ~0.2 px at 4.5 m), the rotation's part does not depend on it.
//
// Units: s, rad/s, m/s, px. Frames: B body, S rig (core/geometry/rigs.h), W world.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include "core/frames/attitude.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"

namespace qs {

struct RigMotion {
  bool has_rate = false;
  Eigen::Vector3d w_S = Eigen::Vector3d::Zero();  // rig angular rate, in S (rad/s)
  bool has_velocity = false;
  Eigen::Vector3d v_S = Eigen::Vector3d::Zero();  // rig velocity relative to the landmark, in S (m/s)

  // X_SlSr over dt_s (the second exposure's rig pose in the first one's rig frame); identity for
  // what is not known.
  RigidTransform Between(double dt_s) const;
};

// The rig's motion at an exposure: the attitude's body rate turned into S (R_BS: the rig's
// mount), and the velocity when known.
RigMotion RigMotionFrom(const AttitudeSample& attitude, const Eigen::Matrix3d& R_BS,
                        const std::optional<Eigen::Vector3d>& v_S);

// The pixel at which camera C (pose X_SC in S) would have seen, dt_s earlier, the point it sees
// at `pixel` with depth depth_m (along its optical axis). nullopt when the pixel cannot be
// unprojected or the point is not in front of the camera then. dt_s = t_second - t_first.
std::optional<Eigen::Vector2d> SyncedPixel(const PinholeCamera& camera, const RigidTransform& X_SC,
                                           const Eigen::Vector2d& pixel, double depth_m, const RigMotion& motion,
                                           double dt_s);

// The rig's velocity relative to the landmark from the estimates of successive frames: the
// landmark's position seen by the first camera (p_SL, from a valid estimate) turned into the
// level frame with the attitude, differenced over time, smoothed over a few frames (a first-order
// filter of time constant tau_s) and returned in S of the current frame. Forgets its history when
// frames are more than max_gap_s apart or the estimate is invalid.
class RigVelocityTracker {
 public:
  RigVelocityTracker() = default;
  RigVelocityTracker(double tau_s, double max_gap_s) : tau_s_(tau_s), max_gap_s_(max_gap_s) {}

  // p_SL: the landmark in S at t_ns (m); R_WS: the rig's attitude then.
  void Add(std::int64_t t_ns, const Eigen::Vector3d& p_SL, const Eigen::Matrix3d& R_WS);
  void Reset() {
    has_last_ = has_velocity_ = false;
    innovations_ = 0;
  }
  // The rig's velocity relative to the landmark in S of the attitude R_WS; nullopt before two
  // close frames.
  std::optional<Eigen::Vector3d> VelocityS(const Eigen::Matrix3d& R_WS) const;
  // How well the horizontal velocity is known (m/s): the RMS of the differenced velocities about
  // the filtered one (the noise of the positions and the hover's accelerations together), once
  // kMinInnovations of them are in; before that (no velocity yet, or one from a difference or
  // two, whose spread says nothing yet) at least kUnknownSpeedMps, the speed an indoor craft may
  // have that nothing has measured yet.
  static constexpr int kMinInnovations = 3;
  static constexpr double kUnknownSpeedMps = 0.5;
  double horizontal_sigma_mps() const {
    const double s = has_velocity_ ? std::sqrt(s2_) : 0.0;
    return innovations_ >= kMinInnovations ? s : std::max(s, kUnknownSpeedMps);
  }

 private:
  double tau_s_ = 0.05, max_gap_s_ = 0.2;
  bool has_last_ = false, has_velocity_ = false;
  std::int64_t t_last_ns_ = 0;
  Eigen::Vector3d p_last_W_ = Eigen::Vector3d::Zero();  // rig relative to the landmark, in W (m)
  Eigen::Vector3d v_W_ = Eigen::Vector3d::Zero();
  double s2_ = 0.0;  // mean square of the horizontal innovations (m^2/s^2)
  long innovations_ = 0;
};

}  // namespace qs
