// Camera rigs on the craft: the parallel stereo pair and the vergence ("humanoid") pair of
// pan-tilt heads. Value types with Validate(), which throws std::invalid_argument naming the field.
//
// Frames (DESIGN.md): B body (x forward, y left, z up), S the rig, Cl/Cr the stereo cameras,
// H1/H2 the pan-tilt heads. S uses the optical convention of its cameras: x_S along the baseline
// from the left (first) camera to the right (second), y_S down in the images, z_S along the
// optical axes at rest. The origin of S is the midpoint of the baseline; the rig's height is
// z_W of that origin. DownLookingMount() is the default X_BS: z_S = -z_B (looking at the floor),
// image top towards the nose (y_S = -x_B), so x_S = -y_B.
//
// Stereo: both cameras share one (rectified) intrinsics; p_SCl = (-b/2, 0, 0), p_SCr = (+b/2, 0, 0)
// and R_SC = I, so a point at depth Z has disparity d = u_left - u_right = fx b / Z.
//
// Vergence: each head pivots about a pan axis fixed in S, then about a tilt axis carried by the
// pan stage, R_SC = R(pan_axis_S, pan) * R(tilt_axis_P, tilt) * R_HC. The default heads sit at
// x_S = -D/2 (head 1) and +D/2 (head 2), with pan axes +y_S and -y_S, so that a positive pan turns
// each camera towards the other head (the paper's a1, a2 > 0 when verging) and tilt axes -x_S,
// so that a positive tilt (the paper's a3) turns the optical axis towards +y_S.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"

namespace qs {

// X_BS of a rig looking straight down with the image top towards the nose, at p_BS.
RigidTransform DownLookingMount(const Eigen::Vector3d& p_BS = Eigen::Vector3d::Zero());

struct StereoRig {
  CameraIntrinsics camera;  // shared by both rectified cameras
  double baseline_m = 0.15;
  RigidTransform X_BS = DownLookingMount();

  void Validate(const std::string& prefix = "") const;

  RigidTransform X_SCl() const;
  RigidTransform X_SCr() const;
  double DisparityAtDepth(double depth_m) const;  // fx b / Z; precondition depth_m > 0
  // Z = fx b / d; nullopt when d <= 0 or not finite.
  std::optional<double> DepthFromDisparity(double disparity_px) const;

  struct PixelPair {
    std::optional<Eigen::Vector2d> left, right;  // nullopt: behind that camera
  };
  PixelPair Project(const Eigen::Vector3d& p_SQ) const;
};

struct JointAngles {
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
};

// The joint angles of both heads of a vergence rig (true angles, commands or encoder readings).
struct HeadAngles {
  JointAngles head1;  // pan a1 and tilt of the head at x_S = -D/2
  JointAngles head2;  // pan a2 and tilt (the paper's a3) of the head at x_S = +D/2
};

struct PanTiltHead {
  Eigen::Vector3d p_SH = Eigen::Vector3d::Zero();             // pivot, in S (m)
  Eigen::Vector3d pan_axis_S = Eigen::Vector3d::UnitY();      // unit
  Eigen::Vector3d tilt_axis_P = -Eigen::Vector3d::UnitX();    // unit, pan stage frame (= S at pan 0)
  RigidTransform X_HC;  // camera relative to the pivot at zero angles; optical axis z_C

  void Validate(const std::string& prefix = "") const;

  // Pose of the head's camera in S for the given joint angles.
  RigidTransform X_SC(const JointAngles& q) const;
  // The joint angles that put p_SQ on the camera's optical axis (in front of it); nullopt when
  // the point is at the pivot, the solve does not converge, or no solution exists.
  std::optional<JointAngles> FixationAngles(const Eigen::Vector3d& p_SQ) const;
};

struct VergenceRig {
  CameraIntrinsics camera;  // both head cameras
  PanTiltHead head1;
  PanTiltHead head2;
  RigidTransform X_BS = DownLookingMount();

  // Two heads D apart along x_S, symmetric about the origin, with the default axes above.
  static VergenceRig Symmetric(const CameraIntrinsics& camera, double separation_m,
                               const RigidTransform& X_BS = DownLookingMount());

  void Validate(const std::string& prefix = "") const;
  double separation_m() const { return (head2.p_SH - head1.p_SH).norm(); }
  const PanTiltHead& head(int index) const;  // index 1 or 2
};

}  // namespace qs
