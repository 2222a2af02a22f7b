// Pipeline: the ground station's per-frame stage runner, headless (DESIGN.md, The pipeline).
//
// Process(pair) runs, in order: a LandmarkTracker per camera (HSV -> mask -> blobs -> landmark,
// tracker state kept here between frames), the height estimators that apply to the pair's rig
// (stereo rig: stereo and monocular; vergence rig: vergence and monocular; each rig: the fusion
// filter over them, with its state kept here), the dense disparity of the selected
// method (poc | bm | sgbm) every dense_every_n_frames frames on a dense_scale-reduced pair (the map
// is carried between computations), and the POC surface of the landmark window. It returns a
// PipelineSnapshot: a value holding everything a display needs for that frame, including the
// wall-clock latency of each stage. Images in a snapshot share pixels with the FramePair
// (cv::Mat reference counting); the pipeline never writes into a Mat after it has returned it.
//
// Units: px, m, s; t_ns as in FramePair; latencies in ms of wall-clock time. The body attitude
// for the stereo height is the pair's ground truth (the simulated IMU); a pair without truth is
// estimated level, with a warning.
// Threads: one Pipeline is used by one thread (the UI runs it on its own worker thread and reads
// the snapshots it publishes). Configure() is called between frames on that thread.
// Throws: the constructor and Configure() throw std::invalid_argument (or ConfigError) for an
// invalid config or options; Process() does not throw for data problems (a stage that cannot run
// leaves its result invalid and adds a warning).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimation/fusion.h"
#include "core/estimation/height_estimate.h"
#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"
#include "core/io/config.h"
#include "core/sim/frame_pair.h"
#include "core/vision/disparity.h"
#include "core/vision/hsv_thresholds.h"
#include "core/vision/tracker.h"

namespace qs {

struct PipelineOptions {
  bool dense_disparity = true;
  DisparityMethod disparity_method = DisparityMethod::kPoc;
  int dense_every_n_frames = 3;  // compute the dense map on every n-th frame (>= 1)
  double dense_scale = 0.5;      // of the input images, (0, 1]: the map is computed this size
  // Largest disparity searched (px of the full-size images); 0: from the nearest height expected,
  // fx b / 0.45 m, rounded up to a multiple of 16 px and clamped to [16, 256] px.
  int max_disparity_px = 0;
  bool poc_surface = true;  // the POC function of the landmark window, for display

  void Validate() const;  // throws std::invalid_argument naming the field
};

struct StageLatency {
  std::string stage;  // "track left", "track right", "stereo height", "dense disparity", ...
  double ms = 0.0;
  bool carried = false;  // the stage did not run on this frame: ms is its last run's
};

struct CameraTrack {
  TrackResult result;
  TrackerState state;  // after this frame
};

struct PipelineSnapshot {
  std::int64_t frame_index = -1;  // frames processed before this one; -1: no frame yet
  std::int64_t t_ns = 0;
  RigKind rig = RigKind::kStereo;
  std::string source;  // the frame source's name, filled by whoever runs the pipeline

  cv::Mat left, right;                     // the input pair (BGR)
  std::optional<HeadAngles> measured;      // encoder readings (vergence)
  std::optional<FramePairTruth> truth;     // simulated sources
  CameraTrack track_left, track_right;
  HsvThresholds thresholds;                // the ones the trackers used

  // One estimate per height source that ran on this frame, in the order stereo or vergence,
  // monocular, fused (HeightEstimate::source says which; a new source is one more entry).
  std::vector<HeightEstimate> estimates;
  std::optional<StereoMeasurement> stereo;      // the stereo estimator's details (stereo rig)
  std::optional<VergenceMeasurement> vergence;  // the vergence estimator's details (vergence rig)
  std::string fusion_warning;                   // the fusion filter's ("" none)
  // The landmark centre in the rig frame from the rig's own estimator (stereo or vergence), when
  // valid: with the attitude it places the rig in W (the estimated trajectory).
  std::optional<Eigen::Vector3d> p_SL;

  // Dense disparity of the left image, in px of the FULL-size images (already divided by
  // dense_scale), +inf where invalid. Carried from the last frame it was computed on.
  DisparityMap disparity;
  bool has_disparity = false;
  std::int64_t disparity_frame_index = -1;
  DisparityMethod disparity_method = DisparityMethod::kPoc;
  int max_disparity_px = 0;  // search range of the dense map (full-size px)
  // The landmark's disparity (px): the stereo estimate's when valid, else the centroids'.
  std::optional<double> landmark_disparity_px;
  // POC function of the landmark window (CV_32FC1, zero shift at the centre), empty if none.
  cv::Mat poc_surface;
  double poc_peak = 0.0;

  double fx_px = 0.0, baseline_m = 0.0;  // to turn a disparity into a depth: Z = fx b / d

  std::vector<StageLatency> latencies;
  std::vector<std::string> warnings;

  double total_latency_ms() const;  // of the stages that ran on this frame
};

class Pipeline {
 public:
  explicit Pipeline(const Config& config, const PipelineOptions& options = {});
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Takes a new config and options between frames. Tracker state is kept unless the thresholds,
  // the camera or the rig geometry changed; the dense matcher is rebuilt when its settings change.
  void Configure(const Config& config, const PipelineOptions& options);
  // Forgets the trackers' state and the carried disparity map (a new flight, a new source).
  void Reset();

  PipelineSnapshot Process(const FramePair& pair);

  const Config& config() const { return config_; }
  const PipelineOptions& options() const { return options_; }

 private:
  struct Impl;
  Config config_;
  PipelineOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace qs
