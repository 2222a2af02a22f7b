// The simulated rigs through the one pipeline: what the world (world.h) and the sweep
// (hover_sweep.h) do at every camera frame, written once.
//
// At an exposure the craft is at its true pose X_WB; SimulatedRigs renders the stereo pair and the
// two head cameras (at the servos' true angles, with the encoders' readings), stamps each pair
// with the attitude sample it is given (the simulated AHRS, never the true attitude), runs
// Pipeline::StepRig on each rig and Pipeline::Fuse over both, then steps the heads' pan-tilt
// loops on what their trackers saw (the visual servo a real head controller runs) and their
// servos over dt_s in 1 ms sub-steps.
//
// Regions: each camera is rendered only where the pipeline will read it
// (Pipeline::PredictReads); when a stage read beyond what was rendered (RigResult::read: a
// tracker that searched the whole frame, a POC window off the prediction), that camera is
// rendered whole and the rig stepped again from the state it had. Because a region holds the
// whole frame's bytes (CameraRenderer::Render), the results equal whole-frame rendering exactly
// (world_test checks a whole flight both ways). whole_frames renders every camera whole, with
// the landmark's exact image in the truth (for a display).
//
// Units: s, m, rad; t_ns as in FramePair. Threads: with parallel, the stereo branch runs on a
// second thread (the two rigs are independent until fusion), one kept for the object's life: a
// thread started per frame cost OpenCV a per-thread slot that it never gave back (~0.8 kB a
// frame, 90 MB an hour at 30 Hz; soak_bench found it). Throws what the renderer throws
// (a camera at or below the floor).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/config/config.h"
#include "core/control/pantilt_tracking.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/realism.h"
#include "core/sim/scene.h"
#include "core/sim/servo_heads.h"

namespace qs {

// Steps one rig of `pair` (rendered within `rendered`, empty rects: whole) through the pipeline;
// a camera whose reads leave its region is rendered whole by render_whole(camera, image) and the
// rig stepped again from the state it had. Afterwards rendered holds what each camera has.
RigResult StepRenderedRig(const Pipeline& pipeline, PipelineState* state, FramePair* pair,
                          std::array<cv::Rect, 2>* rendered, const std::function<void(int, cv::Mat*)>& render_whole);

// Whether the pixels a consumer reads (`read`, clipped to the frame) were rendered.
bool RegionHolds(const cv::Rect& rendered, const cv::Rect& read, cv::Size frame);

// Faults of the heads' pan joints (core/sim/faults.h), index 0 head 1, 1 head 2: what the world
// sets before each frame.
struct HeadFaults {
  std::array<bool, 2> pan_stuck{};                  // the servo does not move
  std::array<double, 2> pan_slip_rate_rad_s{};      // the camera slips on the shaft (encoder blind to it)
  std::array<double, 2> pan_encoder_error_rad{};    // added to the encoder's reading
};

// The vergence rig's physical heads: servos, encoders and the pan-tilt visual servo.
class SimulatedHeads {
 public:
  SimulatedHeads(const VergenceRig& rig, const SensorModel& sensor, const std::string& servo_profile);
  SimulatedHeads(const VergenceRig& rig, const SensorModel& sensor, const HeadServos& servos);
  // At rest, fixating the floor point c_W from X_WB (the heads were tracking before t = 0).
  void Start(const RigidTransform& X_WB, const Eigen::Vector3d& c_W);
  FramePair Render(const Scene& scene, const RigidTransform& X_WB, std::int64_t t_ns, std::uint64_t seed,
                   const std::array<cv::Rect, 2>& regions = {}) const;
  FramePair Render(const Scene& scene, const PairExposure& exposure, std::uint64_t seed,
                   const std::array<cv::Rect, 2>& regions = {}) const;
  void RenderWhole(const Scene& scene, const FramePair& pair, std::uint64_t seed, int camera, cv::Mat* image,
                   const CameraMotion* motion = nullptr) const;
  std::optional<CameraMotion> MotionOf(const PairExposure& exposure, int camera) const {
    return sim_.MotionOf(exposure, CameraAngles(), camera);
  }
  void set_sensors(const SensorModel& head1, const SensorModel& head2) { sim_.set_sensors(head1, head2); }
  // The pan-tilt loops on the heads' tracks, then the servos over dt_s.
  void Control(const RigResult& heads, double dt_s);
  void set_disk_truth(bool on) { sim_.set_disk_truth(on); }
  void set_faults(const HeadFaults& faults) { faults_ = faults; }
  const VergenceRig& rig() const { return sim_.rig(); }

 private:
  HeadAngles CameraAngles() const;   // the servos' true angles plus any slip
  HeadAngles EncoderAngles() const;  // the encoders' readings plus any glitch
  HeadFaults faults_;
  std::array<double, 2> slip_rad_{};  // accumulated slip of each pan joint (stays after the fault)
  HeadServos servos_;
  VergencePairSimulator sim_;
  PanTiltTrackingParams params_;
  ServoHeadsState heads_;
  PanTiltTrackingState p1_, p2_;
};

// A fault in a camera's image (core/sim/faults.h), applied to camera `camera` of `pair` (0 left /
// head 1, 1 right / head 2) after it is rendered, whole or in regions. It may replace the image
// (empty: no frame) and its timestamp.
using ImageFaultHook = std::function<void(RigKind rig, int camera, FramePair* pair)>;

struct RigLoopOptions {
  bool stereo = true, vergence = true;  // which rigs fly
  bool regions = true;                  // render only what the pipeline reads
  bool whole_frames = false;            // render whole frames with the disk truth (a display)
  bool parallel = true;                 // the stereo branch on a second thread
};

struct RigLoopFrame {
  FramePair stereo_pair, vergence_pair;  // as rendered (regions unless whole_frames)
  std::optional<RigResult> stereo, vergence;
  FusionResult fusion;
  double h_true_stereo_m = 0.0, h_true_vergence_m = 0.0;  // truth of each rig's origin (scoring)
};

class RigBranchWorker;  // the stereo branch's thread (rig_loop.cpp)

class SimulatedRigs {
 public:
  // pipeline and scene must outlive this object.
  SimulatedRigs(const Config& config, const Pipeline& pipeline, const Scene& scene, const RigLoopOptions& options);
  // The realistic rig (core/sim/realism.h): the stereo pair rendered with the true cameras of
  // `draw` (the pipeline keeps its nominal rig), the heads' servos with the drawn encoder
  // offsets and backlash, each camera's sensor from `realism` (StepFlight sets them per frame).
  SimulatedRigs(const Config& config, const Pipeline& pipeline, const Scene& scene, const RigLoopOptions& options,
                const RealismProfile& realism, const RealismDraw& draw);
  void Start(const RigidTransform& X_WB);
  // motion: the body's velocity during the exposure (motion blur), or nullptr.
  RigLoopFrame Step(const RigidTransform& X_WB, const AttitudeSample& attitude, std::int64_t t_ns,
                    std::uint64_t stereo_seed, std::uint64_t vergence_seed, double dt_s, PipelineState* state,
                    const CameraMotion* motion = nullptr);

  // A frame of a flight: the left camera (head 1) exposes at t_ns, the right (head 2) at t_ns +
  // the drawn delay (unsync), each at the body's pose pose_at(t) then (t in s); with a rolling
  // shutter or motion blur the body's velocity comes from pose_at by central differences
  // (+-1 ms). The FramePairs carry both exposure times.
  RigLoopFrame StepFlight(const std::function<RigidTransform(double)>& pose_at, const AttitudeSample& attitude,
                          std::int64_t t_ns, std::uint64_t stereo_seed, std::uint64_t vergence_seed, double dt_s,
                          PipelineState* state);

  const StereoRig& stereo_rig() const { return stereo_.rig(); }
  const VergenceRig& vergence_rig() const { return heads_.rig(); }
  // Faults: the hook runs on each rig's thread (it must keep each rig's memory apart).
  void set_image_fault(ImageFaultHook hook) { image_fault_ = std::move(hook); }
  void set_head_faults(const HeadFaults& faults) { heads_.set_faults(faults); }

 private:
  RigLoopFrame StepExposure(const PairExposure& exposure, const AttitudeSample& attitude, std::uint64_t stereo_seed,
                            std::uint64_t vergence_seed, double dt_s, PipelineState* state,
                            const CameraMotion* stereo_motion);
  ImageFaultHook image_fault_;
  SensorModel sensor_;                     // the config's
  std::optional<RealismProfile> realism_;  // the realistic rig's sensors, set per frame
  RealismDraw draw_;
  const Pipeline& pipeline_;
  const Scene& scene_;
  RigLoopOptions options_;
  StereoPairSimulator stereo_;
  SimulatedHeads heads_;
  std::shared_ptr<RigBranchWorker> worker_;  // started by the first parallel Step
};

}  // namespace qs
