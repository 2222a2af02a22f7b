// The closed visual loop in simulated time: the quadrotor dynamics at dynamics_rate_hz (RK4),
// the cameras at camera_rate_hz (both rigs rendered from the true pose), and the one pipeline
// (core/pipeline) through SimulatedRigs (rig_loop.h): trackers, every height estimator, the
// vergence heads' visual servo, the fusion filter; then the visual hover controller and the
// cascade's attitude loops. Deterministic for a seed.
//
// What the estimators and the controller get is what a real craft has: the images, the head
// encoders, and the attitude of a simulated AHRS (ahrs.h: MEMS gyro and accelerometer noise and
// bias, a Mahony filter) stepped with the dynamics; the controller's attitude loops fly on the
// AHRS attitude and the gyro's rates. Each frame's estimate reaches the controller
// simulation.vision_latency_s after its exposure. The true state is used to render, to score,
// and in the "truth" vision mode (a reference flight on the true rig height and offset, every
// estimator still running and logged).
//
// Faults: simulation.faults (faults.h), applied where a rig suffers them: the images after
// rendering, the heads' servos and encoders, and the AHRS sample the estimators get (an
// attitude_loss freezes the link to the ground station; the flight controller's own attitude
// loops keep their AHRS). The estimators, the fusion and the controller must notice them.
//
// The rig: simulation.realism (realism.h). "ideal" renders the nominal rig with perfectly
// synchronised global-shutter cameras (every flight before it, bit for bit). Otherwise the
// flight draws its fixed errors once (DrawRealism, seeded from simulation.seed), renders through
// the realistic rig (SimulatedRigs::StepFlight: each camera at its own exposure time, the body's
// pose within the frame extrapolated from the state at constant velocity), and the pipeline is
// told what a calibration of that rig would tell it (ApplyRealismCalibration).
//
// Scenarios: scenario.h, over a cycle of scenario_period_s (0: the default 36 s).
// Vision modes: the estimate the controller flies on: stereo, vergence, fused (the default) or
// truth.
//
// Units SI; t in s (t_ns in ns of simulated time). Frames per DESIGN.md. Throws
// std::invalid_argument naming the field for a bad scenario, vision mode, rate or duration.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/dynamics/quad_model.h"
#include "core/dynamics/quad_params.h"
#include "core/estimation/height_estimate.h"
#include "core/config/config.h"
#include "core/control/visual_hover.h"
#include "core/frames/frame_pair.h"
#include "core/frames/frame_source.h"
#include "core/estimation/fusion.h"
#include "core/sim/faults.h"
#include "core/sim/realism.h"
#include "core/sim/scenario.h"
#include "core/sim/scene.h"

namespace qs {

enum class VisionMode { kStereo, kVergence, kFused, kTruth };
const char* VisionModeName(VisionMode m);                  // "stereo" | "vergence" | "fused" | "truth"
bool ParseVisionMode(const std::string& s, VisionMode* m);

struct WorldOptions {
  std::string scenario = "hover";  // hover | staircase | step | figure17 (scenario.h)
  double duration_s = 10.0;
  VisionMode vision = VisionMode::kFused;
  bool keep_images = false;        // whole frames of both rigs in WorldFrame (for a display)
  // Render each camera only where the pipeline will read: the same results as whole frames,
  // in a fraction of the time (rig_loop.h). Off with keep_images.
  bool render_regions = true;
  // Cycle of the scenario (s); 0: kDefaultScenarioPeriodS.
  double scenario_period_s = 0.0;

  void Validate() const;
};

// What happened at one camera frame.
struct WorldFrame {
  std::int64_t t_ns = 0;
  QuadState state;                  // true state at the exposure
  double h_true_m = 0.0;            // true height of the stereo rig's origin
  ScenarioCommand command;
  // Each at the stereo rig's origin (the vergence rig's moved there with the attitude).
  HeightEstimate stereo, vergence, monocular, fused;
  HeightEstimate flown;             // what the controller will get (one of the above, or truth)
  AttitudeSample attitude;          // the AHRS sample the estimators used
  // Wall-clock time of the pipeline's stages for this frame, rendering aside: the slower rig's
  // (the two run in parallel) plus the fusion. What vision latency a ground station adds.
  double pipeline_ms = 0.0;
  FramePair stereo_pair, vergence_pair;  // images only with keep_images
  // Faults (simulation.faults, faults.h): those on at this frame ("" none), what the fusion made
  // of each source, and the hover controller's status when the frame was taken.
  std::string active_faults;
  std::vector<SourceReport> fusion_sources;
  std::string fusion_warning;
  std::vector<std::string> warnings;  // both rigs' pipeline warnings, then the fusion's
  VisualHoverStatus hover_status = VisualHoverStatus::kVisionLost;
};

// The frame's vehicle state, command and flown estimate (flown in `vision` mode), as a FramePair
// carries them.
VehicleSample VehicleSampleOf(const WorldFrame& frame, VisionMode vision);

class World {
 public:
  // config: camera, rigs, landmark, scene, sensor, simulation (rates, hover height, seed).
  // scene: Scene::FromConfig(config) when another owner has built it already (it must outlive
  // the world; building one takes about a second); nullptr builds the world's own.
  World(const Config& config, const QuadParams& params, const WorldOptions& options, const Scene* scene = nullptr);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Frames are at t = k / camera_rate_hz for t < duration; after the last one the dynamics run
  // to the duration.
  bool done() const;
  // Runs the dynamics up to the next camera frame and processes that frame.
  const WorldFrame& StepFrame();
  // States at every dynamics step since the last call, decimated to log_rate_hz (for the log).
  std::vector<std::pair<double, QuadState>> TakeTrajectory();
  double time_s() const;
  const QuadParams& params() const;
  // The rig flown (simulation.realism) and this flight's draw of its fixed errors.
  const RealismProfile& realism() const;
  const RealismDraw& realism_draw() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The closed-loop flight as a FrameSource: the ground station's simulated source. Each Next()
// steps the world one camera frame and returns the pair of `rig` the world rendered (whole, with
// its truth) and flew on, so the station shows the same flight that `fly` runs for this config.
class WorldFrameSource : public FrameSource {
 public:
  WorldFrameSource(const Config& config, const QuadParams& params, RigKind rig, VisionMode vision = VisionMode::kFused);
  std::string name() const override;
  RigKind rig() const override { return rig_; }
  double frame_period_s() const override { return period_s_; }
  // With the realistic rig's calibration error on: the nominal rig and the uncertainty a
  // calibration would give the station's pipeline (as a live pair's calibration file does).
  std::optional<StereoRig> stereo_rig() const override { return calibrated_rig_; }
  const StereoCalibrationUncertainty* stereo_uncertainty() const override {
    return calibrated_rig_ ? &uncertainty_ : nullptr;
  }
  std::optional<FramePair> Next() override;
  const RealismProfile& realism() const { return world_.realism(); }

  const WorldFrame* last_frame() const { return has_frame_ ? &last_ : nullptr; }

 private:
  std::string scenario_;
  RigKind rig_;
  VisionMode vision_;
  double period_s_;
  World world_;
  std::optional<StereoRig> calibrated_rig_;
  StereoCalibrationUncertainty uncertainty_;
  WorldFrame last_;
  bool has_frame_ = false;
};

}  // namespace qs
