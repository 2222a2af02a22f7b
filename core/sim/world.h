// The closed visual loop in simulated time: the quadrotor dynamics at dynamics_rate_hz (RK4),
// the cameras at camera_rate_hz (both rigs rendered from the true pose), the vergence heads'
// visual servo and servo model, the trackers and every height estimator, the fusion filter, the
// visual hover controller and the cascade's attitude loops. Deterministic for a seed.
//
// Scenarios (the commanded height h_cmd(t) and the commanded horizontal offset of the rig from
// the landmark, both in W; the craft starts hovering at the first command):
//   hover      h = hover_height_m, over the landmark;
//   staircase  0.5 to 4.5 m in 0.5 m steps, equal dwell (timeline / 9, at least 2 s);
//   step       hover_height_m, then +0.5 m at a third of the timeline;
//   figure17   a flight over the landmark like the paper's flight test (Fig. 17): at
//              hover_height_m, a figure eight of 0.4 m by 0.2 m around the landmark, 20 s a loop.
// Vision modes: the estimate the controller flies on: stereo, vergence, fused (the default) or
// truth (the true rig height and offset; every estimator still runs and is logged).
// IMU: the controller gets the true attitude and body rates, and the fusion filter the true
// vertical acceleration, as a good IMU would give them.
//
// Units SI; t in s (t_ns in ns of simulated time). Frames per DESIGN.md. Throws
// std::invalid_argument naming the field for a bad scenario, vision mode, rate or duration.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/dynamics/quad_model.h"
#include "core/dynamics/quad_params.h"
#include "core/estimation/height_estimate.h"
#include "core/io/config.h"
#include "core/sim/frame_pair.h"
#include "core/sim/frame_source.h"

namespace qs {

enum class VisionMode { kStereo, kVergence, kFused, kTruth };
const char* VisionModeName(VisionMode m);                  // "stereo" | "vergence" | "fused" | "truth"
bool ParseVisionMode(const std::string& s, VisionMode* m);

struct WorldOptions {
  std::string scenario = "hover";  // hover | staircase | step | figure17
  double duration_s = 10.0;
  VisionMode vision = VisionMode::kFused;
  bool keep_images = false;        // keep the last frame's images in WorldFrame (for a display)
  // Render each camera only where its tracker (and the stereo POC) will read: the same results
  // as whole frames, in a fraction of the time (region_tracking.h). Off with keep_images.
  bool render_regions = true;
  // Length of the scenario's timeline (s); 0: the duration. An open-ended run (the ground
  // station) sets it so that the staircase and the step repeat instead of stretching over it.
  double scenario_period_s = 0.0;
  double timeline_s() const { return scenario_period_s > 0 ? scenario_period_s : duration_s; }

  void Validate() const;
};

// The command of a scenario at time t, for a timeline of timeline_s: the staircase and the step
// are laid out over it and repeat after it (t is taken modulo timeline_s).
struct ScenarioCommand {
  double h_m = 1.5;
  Eigen::Vector2d offset_W = Eigen::Vector2d::Zero();  // rig minus landmark, x_W y_W (m)
};
ScenarioCommand ScenarioAt(const std::string& scenario, double t_s, double timeline_s, double hover_height_m);

// What happened at one camera frame.
struct WorldFrame {
  std::int64_t t_ns = 0;
  QuadState state;                  // true state at the exposure
  double h_true_m = 0.0;            // true height of the stereo rig's origin
  ScenarioCommand command;
  HeightEstimate stereo, vergence, monocular, fused;
  HeightEstimate flown;             // what the controller used (one of the above, or truth)
  FramePair stereo_pair, vergence_pair;  // images only with keep_images
};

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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The closed-loop flight as a FlightPath (frame_source.h), so the ground station's simulated
// source shows the dynamics world flying the config's scenario on the fused estimate: Advance(t)
// steps the world frame by frame up to t and returns the true body pose. The world renders and
// estimates on its own (that is what it flies on); the source renders again for the display.
class WorldFlight : public FlightPath {
 public:
  // scene: as for World.
  WorldFlight(const Config& config, const QuadParams& params, VisionMode vision = VisionMode::kFused,
              const Scene* scene = nullptr);
  std::string name() const override;
  FlightSample Advance(double t_s) override;

 private:
  std::string scenario_;
  VisionMode vision_;
  World world_;
  FlightSample last_;
  bool started_ = false;
};

}  // namespace qs
