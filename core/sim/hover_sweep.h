// The height sweep of the paper's Figure 15, headless: at each height the craft hovers as a real
// hover does (smooth small motion: x, y 3 cm and z 1 cm amplitude, roll and pitch 2 deg, a slow
// yaw drift, random phases from the seed), both rigs render at 30 Hz through the one pipeline
// (SimulatedRigs, rig_loop.h: the vergence heads run their visual servo through the servo
// model), the estimators get the attitude of a simulated AHRS fed by the hover's own motion
// (KinematicImu, ahrs.h), and every estimator (stereo, vergence, monocular, fused) scores each
// frame against the truth.
//
// Profiles (SweepProfile::Named): "default" is this project's methods (sub-pixel POC stereo,
// 14-bit heads with the refined two-ray estimator); "paper" is hardware and methods like the
// paper's, assumption by assumption in docs/paper_profile.md (whole-pixel matching, AX-12
// servos, the closed form); "realistic" is the default methods on the realistic rig
// (core/sim/realism.h, docs/error_budget.md): a calibration error is drawn per flight, so each
// height flies `flights` flights (10), each with its own draw, hover phases and noise, and the
// scored frames are shared among them; RMSE, bias and the reported sigma are over all of them.
//
// Determinism: a height's numbers depend only on (config, profile, height, frames, seed), not
// on which thread runs it or in which order, so a sweep gives the same numbers for a seed
// whatever the thread count. Units: m, s.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/height_estimate.h"
#include "core/geometry/rigid_transform.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/realism.h"
#include "core/sim/scene.h"

namespace qs {

struct SweepProfile {
  std::string name = "default";
  bool stereo_subpixel = true;
  std::string servo_profile = "14bit";
  VergenceMethod vergence_method = VergenceMethod::kRefined;
  RealismProfile realism;  // Ideal() but for "realistic"
  int flights = 1;         // per height; the scored frames are shared among them
  int settle_frames = -1;  // per flight; -1: SweepOptions::settle_frames
  bool realistic_imu = false;  // the AHRS "default" (core/sim/ahrs.h) whatever the config says

  // The pipeline options and config of this profile (the servo profile is the config's).
  PipelineOptions pipeline_options() const;
  Config Apply(const Config& config) const;

  // "default", "paper" or "realistic"; throws std::invalid_argument naming them for anything else.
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
  // Checked before each height is started (from the worker threads): once it returns true, the
  // heights not yet started are left out of RunSweep's rows (Ctrl-C: the heights in progress
  // finish, and their rows are whole).
  std::function<bool()> stop;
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

// The error budget (issue 18): the realistic profile's sweep once with no effect ("ideal"), once
// per effect alone (RealismProfile::EffectNames(), in that order) and once with all ("all"); the
// same seeds in every run, so each run's draws and noise are the others' (DrawRealism draws every
// effect's numbers whatever is on). Rows: effect-major, then as RunSweep's. progress(done, total)
// counts heights over all runs. options.stop leaves out what RunSweep leaves out.
struct BudgetRow {
  std::string effect;  // "ideal", an effect name, or "all"
  SweepRow row;
};
std::vector<std::string> BudgetEffects();  // "ideal", the effects, "all"
std::vector<BudgetRow> RunErrorBudget(const Config& config, const std::vector<double>& heights_m,
                                      const SweepOptions& options, int threads,
                                      const std::function<void(int, int)>& progress = {});

}  // namespace qs
