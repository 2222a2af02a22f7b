// Pipeline: the one per-frame wiring of the estimators (DESIGN.md, The pipeline), used by the
// ground station's runner, the simulated world, the sweep and `quadsight-cli height`.
//
// The estimators are made from the config in one place (the constructor). The logic is const;
// everything that persists across frames is a plain, copyable PipelineState that the caller
// owns, so a recorder can checkpoint it and a replay or a test can seed it:
//
//   StepRig(pair, state)  one rig's stages: a LandmarkTracker per camera (HSV -> mask -> blobs
//                         -> landmark), the rig's own estimator (stereo: POC + centroids;
//                         vergence: encoder angles + image offsets) and the monocular size
//                         estimate; touches only that rig's tracker states.
//   Fuse(rigs, attitude, state)  the fusion filter over the rigs' estimates, each moved to the
//                         reference rig's origin (the stereo rig's, as the config mounts it).
//   Step(pair, state)     both for one pair, plus the display extras (dense disparity every
//                         dense_every_n_frames frames on a reduced pair, carried in the state;
//                         the POC surface of the estimator's own windows), as a snapshot.
//
// What it reads of a pair: the images, their timestamps, the encoder readings and the attitude
// sample, never the truth (a snapshot carries the pair's truth through for display only). An
// invalid attitude sample, or one older than kMaxAttitudeAgeS, is taken as level, with a
// warning, and every estimate's sigma grows by an unknown tilt of kUnknownTiltSigmaRad.
//
// Faults it finds in what it is given (core/sim/faults.h injects them; docs/faults.md): a camera
// with no frame, a frame repeated (its timestamp or its content), an image too dark (mean level
// below kDarkMeanLevel) or saturated (more than kSaturatedFraction of the pixels read at 250 or
// more): that camera counts as not having found the landmark, and every estimate that needed it
// is invalid with the camera's reason. A mean level that jumps by more than kLightingJumpRatio
// between frames is a warning ("lighting changed"). On the vergence rig, a head whose encoder
// reading changes faster than kMaxJointRateRadps (the fastest servo profile's rate limit, with
// 0.01 rad of slack) has a glitch: the jump is latched and the head's estimates are invalid
// ("encoder reading not trusted") until a jump back cancels it, or for kEncoderLatchS. A slow
// error (a camera slipping on its shaft) passes this check: only the fusion's gate, against
// stereo, catches it.
//
// Units: px, m, s; t_ns as in FramePair; latencies in ms of wall-clock time. Images in a snapshot
// share pixels with the FramePair (cv::Mat reference counting); the pipeline never writes into a
// Mat after it has returned it.
// Threads: StepRig and Fuse are const and may run concurrently for different rigs of one state;
// Step is not const (the dense matcher keeps scratch buffers): one thread at a time.
// Throws: the constructor throws std::invalid_argument (or ConfigError) for an invalid config or
// options; the steps do not throw for data problems (a stage that cannot run leaves its result
// invalid and adds a warning).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/encoder_spec.h"
#include "core/estimation/fusion.h"
#include "core/estimation/height_estimate.h"
#include "core/estimation/monocular.h"
#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"
#include "core/frames/frame_pair.h"
#include "core/estimation/calibration_uncertainty.h"
#include "core/pipeline/exposure_sync.h"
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

  // Estimator choices (the sweep's profiles set them; SweepProfile in core/sim/hover_sweep.h).
  bool stereo_subpixel = true;  // false: whole-pixel matching (the paper's)
  VergenceMethod vergence_method = VergenceMethod::kRefined;
  // The heads' encoders; nullopt: those of config.vergence.servo_profile (a live controller's
  // identify reply sets them).
  std::optional<EncoderSpec> encoder;
  // The rigs; nullopt: the config's (a calibration's rectified rig replaces it for real cameras
  // and `height --calib`). Their cameras are also the monocular estimator's.
  std::optional<StereoRig> stereo_rig;
  std::optional<VergenceRig> vergence_rig;
  // How well those rigs are known (core/estimation/calibration_uncertainty.h): a calibration's
  // own uncertainty, or the realistic profile's. All zero: unknown (no systematic term).
  StereoCalibrationUncertainty stereo_uncertainty;
  HeadsCalibrationUncertainty heads_uncertainty;

  void Validate() const;  // throws std::invalid_argument naming the field
};

// The dense map carried between the frames it is computed on.
struct DenseDisparityCache {
  DisparityMap map;  // never written after it is shared (fresh buffers each computation)
  bool has_map = false;
  std::int64_t frame = -1;
  DisparityMethod method = DisparityMethod::kPoc;
  double ms = 0.0;  // latency of the last computation
};

// What the pipeline remembers of one camera's frames to notice a fault in it (a frozen or
// missing frame, a dark or saturated image, a lighting jump) and, on a head, of its encoder
// readings (a jump no servo could make).
struct CameraCheck {
  bool has = false;
  std::int64_t t_ns = 0;      // timestamp of the last frame
  std::uint64_t hash = 0;     // its content (a strided sample)
  double mean_level = 0.0;    // mean of max(B, G, R) over what the stages read (DN)
  bool mean_full = false;     // that mean was of the whole frame
  bool seen_new_time = false, seen_new_content = false;  // the camera has shown that it advances
  // A head's encoder readings (pan, tilt) and the jumps no servo could make, latched.
  bool has_joints = false;
  std::array<double, 2> joint_rad{0.0, 0.0};
  std::int64_t joints_t_ns = 0;
  std::array<double, 2> joint_latch_rad{0.0, 0.0};
  std::int64_t latch_since_ns = 0;
};

// Everything the pipeline carries from one frame to the next. Plain and copyable.
struct PipelineState {
  // What StepRig carries for one rig (a caller that steps a rig's frame again restores it).
  struct Cameras {
    TrackerState left, right;  // vergence: head 1, head 2
    CameraCheck check_left, check_right;
    // The rig's velocity relative to the landmark, from its estimates (exposure_sync.h): with
    // the attitude's rate it brings the second camera's exposure to the first's.
    RigVelocityTracker motion;
  };
  Cameras stereo, vergence;  // each rig's trackers
  HeightFusionState fusion;
  std::int64_t frames = 0;   // pairs stepped (Step) so far
  DenseDisparityCache dense;

  Cameras& of(RigKind rig) { return rig == RigKind::kStereo ? stereo : vergence; }
  const Cameras& of(RigKind rig) const { return rig == RigKind::kStereo ? stereo : vergence; }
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

// One rig's part of a step.
struct RigResult {
  RigKind rig = RigKind::kStereo;
  std::int64_t t_ns = 0;
  bool images_ok = false;  // two BGR images of one size: the stages ran
  CameraTrack track_left, track_right;
  std::optional<StereoMeasurement> stereo;      // stereo rig
  std::optional<VergenceMeasurement> vergence;  // vergence rig with encoder readings
  std::optional<MonocularMeasurement> monocular;  // both cameras combined (when the cameras are posed)
  // The rig's estimates of its own origin's height: its own estimator, then monocular; their
  // sigmas include the attitude sample's tilt error (the measurements above do not).
  std::vector<HeightEstimate> estimates;
  // The landmark centre in the rig frame from the rig's own estimator, when valid.
  std::optional<Eigen::Vector3d> p_SL;
  // What the stages read of each image (empty: nothing; the whole frame when a tracker searched
  // it): a simulator that rendered only a region checks it against these.
  std::array<cv::Rect, 2> read;
  std::vector<StageLatency> latencies;
  std::vector<std::string> warnings;
};

struct FusionResult {
  HeightEstimate fused;                   // of the reference rig's origin
  std::vector<HeightEstimate> inputs;     // the rigs' estimates at the reference origin, as fused
  std::vector<SourceReport> sources;      // per input: used or why not
  std::string warning;                    // the filter's ("" none)
  double ms = 0.0;
};

struct PipelineSnapshot {
  std::int64_t frame_index = -1;  // frames processed before this one; -1: no frame yet
  std::int64_t t_ns = 0;
  RigKind rig = RigKind::kStereo;
  std::string source;  // the frame source's name, filled by whoever runs the pipeline

  cv::Mat left, right;                     // the input pair (BGR)
  std::optional<HeadAngles> measured;      // encoder readings (vergence)
  AttitudeSample attitude;                 // the attitude the estimators used (valid = false: level assumed)
  std::optional<FramePairTruth> truth;     // simulated sources, for display and scoring only
  CameraTrack track_left, track_right;
  HsvThresholds thresholds;                // the ones the trackers used

  // One estimate per height source that ran on this frame, in the order stereo or vergence,
  // monocular, fused (HeightEstimate::source says which; a new source is one more entry).
  std::vector<HeightEstimate> estimates;
  std::optional<StereoMeasurement> stereo;      // the stereo estimator's details (stereo rig)
  std::optional<VergenceMeasurement> vergence;  // the vergence estimator's details (vergence rig)
  std::string fusion_warning;                   // the fusion filter's ("" none)
  std::vector<SourceReport> fusion_sources;     // which inputs the fusion used, and why not the others
  // The landmark centre in the rig frame from the rig's own estimator (stereo or vergence), when
  // valid: with the attitude it places the rig in W (the estimated trajectory).
  std::optional<Eigen::Vector3d> p_SL;
  // The estimated rig origin in W: the landmark's configured position minus R_WS p_SL, with
  // R_WS from the attitude sample (level when it has none). Set with p_SL.
  std::optional<Eigen::Vector3d> p_WS_estimated;

  // Dense disparity of the left image, in px of the FULL-size images (already divided by
  // dense_scale), +inf where invalid. Carried from the last frame it was computed on.
  DisparityMap disparity;
  bool has_disparity = false;
  std::int64_t disparity_frame_index = -1;
  DisparityMethod disparity_method = DisparityMethod::kPoc;
  int max_disparity_px = 0;  // search range of the dense map (full-size px)
  // The landmark's disparity (px): the stereo estimate's when valid, else the centroids'.
  std::optional<double> landmark_disparity_px;
  // POC function of the estimator's landmark windows (CV_32FC1, zero shift at the centre), empty
  // if none.
  cv::Mat poc_surface;
  double poc_peak = 0.0;

  double fx_px = 0.0, baseline_m = 0.0;  // to turn a disparity into a depth: Z = fx b / d

  // A simulated flight (FramePair::vehicle, display only): the faults injected at this frame
  // ("" none) and the hover controller's status.
  std::string injected_faults, controller_status;

  // A recorded source: the estimates recorded for this frame (filled by the station runner).
  std::vector<HeightEstimate> recorded_estimates;

  std::vector<StageLatency> latencies;
  std::vector<std::string> warnings;

  double total_latency_ms() const;  // of the stages that ran on this frame
};

// Thresholds of the fault checks (see the top of this file). Measured on the simulated rig's
// fault scenarios (tests/sim/fault_scenarios_test.cpp), not derived.
constexpr double kMaxAttitudeAgeS = 0.1;
constexpr double kUnknownTiltSigmaRad = 0.05;
constexpr double kDarkMeanLevel = 12.0;
constexpr double kSaturatedFraction = 0.5;
constexpr double kLightingJumpRatio = 1.5;
constexpr double kMaxJointRateRadps = 6.2832;  // 2 pi: ServoParams "default" (core/sim/servo.h)
constexpr double kEncoderLatchS = 2.0;

class Pipeline {
 public:
  explicit Pipeline(const Config& config, const PipelineOptions& options = {});
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  RigResult StepRig(const FramePair& pair, PipelineState* state) const;
  // rigs: this exposure's rigs (at most one of each kind). The monocular estimate of the first
  // rig that has one is fused (the stereo rig's when both run: the two see the same disk).
  FusionResult Fuse(std::int64_t t_ns, const std::vector<const RigResult*>& rigs, const AttitudeSample& attitude,
                    HeightFusionState* fusion) const;
  PipelineSnapshot Step(const FramePair& pair, PipelineState* state);

  // The regions of each camera of `rig` that StepRig will read at t_ns, predicted from the
  // state (the trackers' ROIs, grown to hold the stereo POC window around the prediction): a
  // simulator renders only these. Empty rects: the whole frame.
  std::array<cv::Rect, 2> PredictReads(RigKind rig, const PipelineState& state, std::int64_t t_ns) const;

  // Whether a state stepped under `before` may go on under `after`: false when the thresholds,
  // the camera or the rig geometry changed (the trackers' and the filter's memory is then stale).
  static bool StateCarriesOver(const Config& before, const Config& after);

  const Config& config() const { return config_; }
  const PipelineOptions& options() const { return options_; }
  const StereoRig& stereo_rig() const { return stereo_rig_; }
  const VergenceRig& vergence_rig() const { return vergence_rig_; }
  const StereoHeightEstimator& stereo_estimator() const { return *stereo_; }
  const LandmarkTracker& tracker() const { return *tracker_; }
  int max_disparity_px() const { return max_disparity_px_; }

 private:
  Config config_;
  PipelineOptions options_;
  StereoRig stereo_rig_;
  VergenceRig vergence_rig_;
  std::unique_ptr<LandmarkTracker> tracker_;
  std::unique_ptr<StereoHeightEstimator> stereo_;
  std::unique_ptr<VergenceHeightEstimator> vergence_;
  std::unique_ptr<MonocularHeightEstimator> monocular_stereo_, monocular_vergence_;  // each rig's cameras
  HeightFusionParams fusion_params_;
  std::unique_ptr<DisparityMatcher> matcher_;
  int max_disparity_px_ = 64;
};

}  // namespace qs
