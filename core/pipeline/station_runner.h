// StationRunner: the ground station's loop, headless (DESIGN.md, The pipeline). It makes a
// FrameSource from a SourceSpec through the SourceRegistry, steps the one Pipeline over its
// pairs, and publishes an immutable PipelineSnapshot per frame plus compact history samples.
// The UI only draws what it publishes and sends commands (STYLE.md: a slider edits a copy of the
// config that the core applies between frames).
//
// Commands (a new config, source, options; pause, step, speed, restart) are queued under a mutex
// and taken between frames, so no estimator ever sees a half-edited config. A config whose
// source-side sections changed (everything but the HSV thresholds) restarts the source (a new
// flight); a config the pipeline state cannot carry over to (Pipeline::StateCarriesOver) resets
// that state; other changes keep both.
// Pacing belongs to the source: after a frame the loop waits pacing_period_s() / speed of wall
// time (anchored, so that source time runs at speed x the wall clock), or runs flat out and says
// so when it cannot keep up. A source that ends stops the loop ("the source ended"); one that
// throws stops it with the error's text; both until the next restart, config or source.
//
// Threads: threaded = true runs the loop on a worker thread (the GUI); threaded = false runs no
// thread and the caller turns the loop with Pump() (the tests, a headless tool). Every public
// method may be called from any one thread.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/height_estimate.h"
#include "core/pipeline/pipeline.h"
#include "core/pipeline/devices.h"
#include "core/pipeline/playback.h"
#include "core/pipeline/source_registry.h"

namespace qs {

// One frame, compact: what the plots and the 3D trajectories need.
struct HistorySample {
  std::int64_t frame_index = 0;
  double t_s = 0.0;
  bool has_truth = false;
  double h_true_m = 0.0;
  Eigen::Vector3d p_WS_true = Eigen::Vector3d::Zero();  // rig origin (m), from the truth
  std::vector<HeightEstimate> estimates;
  // The rig origin from the rig's own estimator and the attitude sample, when valid
  // (PipelineSnapshot::p_WS_estimated).
  std::optional<Eigen::Vector3d> p_WS_estimated;
  // A recorded source: what was recorded for this frame (the what-if's other trace).
  std::vector<HeightEstimate> recorded;
};

struct RunnerStatus {
  bool running = false;
  bool paused = false;
  double speed = 1.0;
  std::string source_name;        // the source's own name ("" when none runs)
  RigKind rig = RigKind::kStereo; // the running source's rig
  double source_time_s = 0.0;
  double frames_per_s = 0.0;      // frames the loop processed per wall second (recent)
  bool behind_real_time = false;  // the loop cannot keep up with speed x real time
  std::string error;              // the last failure building or running the source ("" none)
  std::int64_t frames = 0;        // since the source (re)started
  // A recorded source (Playback): where the play is. nullopt for other sources.
  std::optional<PlaybackPosition> playback;
  bool loop = false;
  // Incremented whenever the history starts again (a new source, a seek): a display that keeps
  // the history drops what it has when this changes.
  std::int64_t history_epoch = 0;
  bool tapped = false;            // a tap (the recorder) is attached
  // A live source (DeviceReporter): its devices, after the last turn. Empty for other sources.
  std::vector<DeviceStatus> devices;
  std::string waiting;            // a live source had no frame last turn (FrameTimeout): why
  std::string control_result;     // the answer to the last SetDeviceControl ("" applied)
};

class StationRunner {
 public:
  // registry must outlive the runner. Nothing is built until the loop's first turn: a bad config
  // or spec shows up in status().error.
  StationRunner(const SourceRegistry& registry, const Config& config, const SourceSpec& source,
                const PipelineOptions& options, bool threaded = true);
  ~StationRunner();  // stops and joins the worker
  StationRunner(const StationRunner&) = delete;
  StationRunner& operator=(const StationRunner&) = delete;

  std::shared_ptr<const PipelineSnapshot> Latest() const;
  std::vector<HistorySample> TakeHistory();
  RunnerStatus status() const;

  void ApplyConfig(const Config& config);
  void SetSource(const SourceSpec& source);
  void SetOptions(const PipelineOptions& options);
  void Restart();
  void SetPaused(bool paused);
  void Step();                  // one frame while paused
  void SetSpeed(double speed);  // source seconds per wall second, clamped to [0.05, 10]
  // A recorded source (Playback): move to the frame at or before t_s (seconds of the recording's
  // clock) and show it, paused or not; the pipeline state is the one recorded before it when
  // the config allows (Playback::StateBeforeNext), else the pipeline warms up over the
  // warmup_s before it. Ignored for other sources.
  void Seek(double t_s);
  // Moves n frames (negative: back) and shows the frame landed on. For a source that cannot
  // seek, n > 0 is n Step()s and n < 0 does nothing.
  void StepFrames(std::int64_t n);
  void SetLoop(bool loop);
  // A live source's device control (DeviceReporter::SetControl), applied between frames; the
  // answer lands in status().control_result.
  void SetDeviceControl(const std::string& device, const std::string& control, double value);
  // Every processed frame goes to the tap (nullptr: none). The tap is dropped, after
  // OnSourceEnd, when the source restarts, changes or ends.
  void SetTap(std::shared_ptr<StationTap> tap);
  static constexpr double kSeekWarmupS = 2.0;

  // One turn of the loop without a worker (threaded = false): applies the queued commands and
  // processes one frame unless paused with no step pending. Returns the wall-clock time (s) the
  // loop should leave before the next frame at the current speed (0 when it should not pace:
  // paused, stopped, or a source that paces itself).
  double Pump();

 private:
  struct Shared;
  struct Loop;
  void Run();
  void SeekPipelineState(Playback* playback);
  std::unique_ptr<Shared> shared_;
  std::unique_ptr<Loop> loop_;
  std::thread worker_;
};

}  // namespace qs
