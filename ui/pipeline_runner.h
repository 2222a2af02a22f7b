// PipelineRunner: runs a FrameSource and the core Pipeline on a worker thread and publishes the
// latest PipelineSnapshot for the UI (DESIGN.md, The pipeline; STYLE.md: the UI reads a const
// snapshot and emits edited config copies).
//
// Threads: the worker owns the source and the pipeline; the UI thread calls every public method.
// Commands (a new config, source, options, pause, step, speed) are queued under a mutex and taken
// by the worker between frames, so no estimator ever sees a half-edited config. Latest() hands
// out a shared_ptr to an immutable snapshot; TakeHistory() moves the compact per-frame records
// produced since the last call (plots and trajectories keep their own copies).
// Pacing: source time advances one frame period per frame; the worker waits so that source time
// runs at `speed` times the wall clock, or runs flat out (and says so) when it cannot keep up.
#pragma once

#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/estimation/height_estimate.h"
#include "core/estimation/pipeline.h"
#include "core/io/config.h"
#include "core/sim/frame_pair.h"

namespace qs::ui {

struct SourceSettings {
  RigKind rig = RigKind::kStereo;  // the scenario is config.simulation.scenario
};

// One frame, compact: what the plots and the 3D trajectories need.
struct HistorySample {
  std::int64_t frame_index = 0;
  double t_s = 0.0;
  bool has_truth = false;
  double h_true_m = 0.0;
  Eigen::Vector3d p_WS_true = Eigen::Vector3d::Zero();  // rig origin (m)
  std::vector<HeightEstimate> estimates;
  // The rig origin from the rig's own estimator (stereo or vergence: the landmark in S, the
  // attitude from the IMU), when valid.
  std::optional<Eigen::Vector3d> p_WS_estimated;
};

struct RunnerStatus {
  bool running = false;
  bool paused = false;
  double speed = 1.0;
  double source_time_s = 0.0;
  double frames_per_s = 0.0;     // frames the worker processed per wall second (recent)
  bool behind_real_time = false; // the worker cannot keep up with speed x real time
  std::string error;             // the last failure building or running the source ("" none)
  std::int64_t frames = 0;
};

class PipelineRunner {
 public:
  PipelineRunner(const Config& config, const SourceSettings& source, const PipelineOptions& options);
  ~PipelineRunner();  // stops and joins the worker
  PipelineRunner(const PipelineRunner&) = delete;
  PipelineRunner& operator=(const PipelineRunner&) = delete;

  std::shared_ptr<const PipelineSnapshot> Latest() const;
  std::vector<HistorySample> TakeHistory();
  RunnerStatus status() const;

  // Queued, applied between frames. A config whose simulation, scene, sensor, landmark, camera or
  // rig changed restarts the source (a new flight); other changes keep it running.
  void ApplyConfig(const Config& config);
  void SetSource(const SourceSettings& source);
  void SetOptions(const PipelineOptions& options);
  void Restart();
  void SetPaused(bool paused);
  void Step();  // one frame while paused
  void SetSpeed(double speed);  // source seconds per wall second, clamped to [0.05, 8]

 private:
  struct Shared;
  void Run();
  std::unique_ptr<Shared> shared_;
  std::thread worker_;
};

}  // namespace qs::ui
