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

#include "core/geometry/rigs.h"
#include "core/frames/frame_pair.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"

namespace qs {

class StereoPairSimulator {
 public:
  StereoPairSimulator(const StereoRig& rig, const SensorModel& sensor);  // validates both

  const StereoRig& rig() const { return rig_; }
  // Throws std::invalid_argument when a camera would be at or below the floor.
  FramePair Render(const Scene& scene, const RigidTransform& X_WB, std::int64_t t_ns, std::uint64_t seed,
                   const CameraMotion* motion = nullptr, const std::array<cv::Rect, 2>& regions = {}) const;
  // Camera 0 (left) or 1 (right) of a pair Render gave, with its whole frame.
  void RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera, cv::Mat* image,
                   const CameraMotion* motion = nullptr) const;
  void set_disk_truth(bool on) { disk_truth_ = on; }

 private:
  StereoRig rig_;
  SensorModel sensor_;
  CameraRenderer renderer_;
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
  // Head camera 0 or 1 of a pair Render gave, with its whole frame.
  void RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera, cv::Mat* image) const;
  void set_disk_truth(bool on) { disk_truth_ = on; }

 private:
  VergenceRig rig_;
  SensorModel sensor_;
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
