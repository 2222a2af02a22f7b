// Simulated camera pairs: the stereo rig and the vergence rig carried by the craft, rendered with
// exact ground truth (FramePair). The world-stepping code moves the craft and the servo heads;
// these classes only look.
//
// Seeds: each image gets its own noise stream derived from (seed, camera index), so a pair is
// reproducible from its seed alone.
//
// Regions: Render may draw each camera only within a region (CameraRenderer::Render), and
// RenderWhole then draws one camera's whole frame with the bytes an unrestricted Render gives:
// for loops whose trackers read only their ROIs (rig_loop.h). set_disk_truth(false)
// skips the landmark's exact image in the truth (FramePairTruth::landmark_left/right stay
// invalid), which costs about as much as a frame of tracking, for loops that do not score it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "core/geometry/rigs.h"
#include "core/frames/frame_pair.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"

namespace qs {

// How the true stereo cameras differ from the nominal rig (a calibration's residual errors,
// core/sim/realism.h): both cameras' focal length scaled by (1 + focal_rel) and principal point
// moved by principal_px (a rectified pair shares them), the baseline scaled by (1 + baseline_rel)
// about the rig origin, and the right camera rotated by rotation_rad about x_S, y_S, z_S
// (R = Rx Ry Rz). Zero: the nominal rig.
struct StereoRigError {
  double focal_rel = 0.0, baseline_rel = 0.0;
  Eigen::Vector2d principal_px = Eigen::Vector2d::Zero();
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();
};

// The body's velocity during an exposure: v_WB_W (m/s, in W), w_WB_B (rad/s, in B).
struct BodyVelocity {
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
};

// The velocity of a camera mounted at X_BC on a body at X_WB moving with `body`.
CameraMotion CameraMotionOf(const BodyVelocity& body, const RigidTransform& X_WB, const RigidTransform& X_BC);

// When each camera of a pair exposes and where the body is then (its first row, for a rolling
// shutter): equal times and poses for a hardware-triggered pair. velocity: the body's, for
// rolling shutter and motion blur (nullopt: neither sees motion).
struct PairExposure {
  std::int64_t t_left_ns = 0, t_right_ns = 0;
  RigidTransform X_WB_left, X_WB_right;
  std::optional<BodyVelocity> velocity;
  static PairExposure Synchronised(const RigidTransform& X_WB, std::int64_t t_ns) {
    PairExposure e;
    e.t_left_ns = e.t_right_ns = t_ns;
    e.X_WB_left = e.X_WB_right = X_WB;
    return e;
  }
};

class StereoPairSimulator {
 public:
  StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor);  // validates both
  // Renders with the true cameras of `error`; rig() stays the nominal rig.
  StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor, const StereoRigError& error);

  const StereoRig& rig() const { return rig_; }
  // Each camera at its own exposure (unsynchronised pairs), with its velocity from the body's.
  FramePair Render(const Scene& scene, const PairExposure& exposure, std::uint64_t seed,
                   const std::array<cv::Rect, 2>& regions = {}) const;
  // Camera 0 or 1's motion during `exposure` (nullopt without a velocity), for RenderWhole.
  std::optional<CameraMotion> MotionOf(const PairExposure& exposure, int camera) const;
  // Per-camera sensors (flicker, mismatch: core/sim/realism.h); both the constructor's before.
  void set_sensors(const SensorModel& left, const SensorModel& right);
  // Throws std::invalid_argument when a camera would be at or below the floor.
  FramePair Render(const Scene& scene, const RigidTransform& X_WB, std::int64_t t_ns, std::uint64_t seed,
                   const CameraMotion* motion = nullptr, const std::array<cv::Rect, 2>& regions = {}) const;
  // Camera 0 (left) or 1 (right) of a pair Render gave, with its whole frame.
  void RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera, cv::Mat* image,
                   const CameraMotion* motion = nullptr) const;
  void set_disk_truth(bool on) { disk_truth_ = on; }

 private:
  StereoRig rig_;
  std::array<SensorModel, 2> sensor_;
  RigidTransform X_SCl_, X_SCr_;  // the true cameras
  CameraRenderer renderer_;       // the true intrinsics
  bool disk_truth_ = true;
};

class VergencePairSimulator {
 public:
  VergencePairSimulator(const VergenceRig& rig, const SensorModel& sensor);  // validates both

  const VergenceRig& rig() const { return rig_; }
  // Renders the two head cameras at the true joint angles; `measured` is what the encoders
  // report and is passed through to the message.
  FramePair Render(const Scene& scene, const RigidTransform& X_WB, const HeadAngles& true_angles,
                   const HeadAngles& measured, std::int64_t t_ns, std::uint64_t seed,
                   const std::array<cv::Rect, 2>& regions = {}) const;
  // Each head camera at its own exposure, with its velocity from the body's (the joints' own
  // motion during the exposure is left out).
  FramePair Render(const Scene& scene, const PairExposure& exposure, const HeadAngles& true_angles,
                   const HeadAngles& measured, std::uint64_t seed, const std::array<cv::Rect, 2>& regions = {}) const;
  std::optional<CameraMotion> MotionOf(const PairExposure& exposure, const HeadAngles& true_angles, int camera) const;
  void set_sensors(const SensorModel& head1, const SensorModel& head2);
  // Head camera 0 or 1 of a pair Render gave, with its whole frame.
  void RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera, cv::Mat* image,
                   const CameraMotion* motion = nullptr) const;
  void set_disk_truth(bool on) { disk_truth_ = on; }

 private:
  VergenceRig rig_;
  std::array<SensorModel, 2> sensor_;
  CameraRenderer renderer_;
  bool disk_truth_ = true;
};

// Body pose whose rig origin is at `height_m` above the floor, at (x, y) over it, with the
// given Z-Y-X attitude: p_WB is chosen so that z_W of the rig origin equals height_m.
RigidTransform BodyPoseForRigHeight(const RigidTransform& X_BS, double x_m, double y_m, double height_m,
                                    double roll_rad, double pitch_rad, double yaw_rad);

// Seed of image `index` of the pair with seed `seed`.
std::uint64_t ImageSeed(std::uint64_t seed, int index);

}  // namespace qs
