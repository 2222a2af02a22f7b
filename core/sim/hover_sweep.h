// The height sweep of the paper's Figure 15, headless: at each height the craft hovers as a real
// hover does (smooth small motion: x, y 3 cm and z 1 cm amplitude, roll and pitch 2 deg, a slow
// yaw drift, random phases from the seed), both rigs render at 30 Hz, the vergence heads run
// their visual servo through the servo model, and every estimator (stereo, vergence, monocular,
// fused) scores each frame against the truth.
//
// Profiles (SweepProfile::Named): "default" is this project's methods (sub-pixel POC stereo,
// 14-bit heads with the refined two-ray estimator); "paper" is hardware and methods like the
// paper's, assumption by assumption in docs/paper_profile.md (whole-pixel matching, AX-12
// servos, the closed form).
//
// Determinism: a height's numbers depend only on (config, profile, height, frames, seed), not
// on which thread runs it or in which order, so a sweep gives the same numbers for a seed
// whatever the thread count. Units: m, s.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/control/pantilt_tracking.h"
#include "core/estimation/fusion.h"
#include "core/estimation/monocular.h"
#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"
#include "core/io/config.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/servo_heads.h"
#include "core/vision/tracker.h"

namespace qs {

struct SweepProfile {
  std::string name = "default";
  StereoHeightOptions stereo;
  std::string servo_profile = "14bit";
  VergenceMethod vergence_method = VergenceMethod::kRefined;

  // "default" or "paper"; throws std::invalid_argument naming both for anything else.
  static SweepProfile Named(const std::string& name, const Config& config);
};

// The smooth hover of one sweep height: the body pose at time t.
class HoverMotion {
 public:
  HoverMotion(const RigidTransform& X_BS, double height_m, std::uint64_t seed);
  RigidTransform X_WB(double t_s) const;

 private:
  RigidTransform X_BS_;
  double height_m_;
  double phase_[6];
  double yaw0_;
};

// One vergence rig flying with its servos, trackers and head loops (state across frames).
class VergenceHeadsLoop {
 public:
  VergenceHeadsLoop(const Config& config, const std::string& servo_profile, VergenceMethod method);
  // Heads at rest, fixating the landmark from this pose; trackers and loops reset.
  void Start(const RigidTransform& X_WB);
  // Renders at the heads' true angles, tracks, estimates with the encoders' readings, then
  // commands the heads and steps the servos for dt_s. *h_true: the truth of this rig.
  // other_method (optional): the same frame through the other estimator (closed form or refined);
  // pair_out (optional): the rendered head images and their truth.
  VergenceMeasurement Step(const Scene& scene, const LandmarkTracker& tracker, const RigidTransform& X_WB,
                           std::int64_t t_ns, std::uint64_t seed, double dt_s, double* h_true_m,
                           VergenceMeasurement* other_method = nullptr, FramePair* pair_out = nullptr);
  const VergenceRig& rig() const { return rig_; }
  // Render each head only within its tracker's ROI (default; the results are the same, see
  // region_tracking.h). Off: whole frames, for the test that compares both.
  void set_render_regions(bool on) { render_regions_ = on; }

 private:
  bool render_regions_ = true;
  VergenceRig rig_;
  HeadServos servos_;
  VergencePairSimulator sim_;
  VergenceHeightEstimator estimator_, other_;
  PanTiltTrackingParams params_;
  ServoHeadsState heads_;
  TrackerState t1_, t2_;
  PanTiltTrackingState p1_, p2_;
};

struct SweepRow {
  std::string system;  // "stereo" | "vergence" | "monocular" | "fused"
  double h_true_m = 0.0;
  int n = 0, n_valid = 0;
  double mean_m = 0.0, bias_m = 0.0, rmse_m = 0.0, std_m = 0.0, sigma_reported_m = 0.0;  // 0 when n_valid = 0
};

struct SweepOptions {
  std::vector<HeightSource> systems{HeightSource::kStereo, HeightSource::kVergence, HeightSource::kMonocular,
                                    HeightSource::kFused};
  int frames = 50;
  int settle_frames = 20;  // before scoring: the heads lock on, the filter starts
  double camera_rate_hz = 30.0;
  std::uint64_t seed = 1;
};

// One height: a row per system in options.systems (in that order). scene: Scene::FromConfig(config),
// built once and shared (read only) by every height.
std::vector<SweepRow> RunSweepHeight(const Config& config, const Scene& scene, const SweepProfile& profile,
                                     double height_m, const SweepOptions& options);

// Every height on `threads` threads (>= 1), rows grouped by height in the order given;
// progress(done, total) is called from the calling thread after each height.
std::vector<SweepRow> RunSweep(const Config& config, const SweepProfile& profile, const std::vector<double>& heights_m,
                               const SweepOptions& options, int threads,
                               const std::function<void(int, int)>& progress = {});

}  // namespace qs
