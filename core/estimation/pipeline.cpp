#include "core/estimation/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/estimation/monocular.h"
#include "core/sim/servo.h"

namespace qs {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

bool SameThresholds(const HsvThresholds& a, const HsvThresholds& b) {
  return a.h_lo == b.h_lo && a.h_hi == b.h_hi && a.s_lo == b.s_lo && a.s_hi == b.s_hi && a.v_lo == b.v_lo &&
         a.v_hi == b.v_hi;
}

int AutoMaxDisparity(const StereoRig& rig) {
  const double d = rig.camera.fx_px * rig.baseline_m / 0.45;
  const int rounded = static_cast<int>(std::ceil(d / 16.0)) * 16;
  return std::clamp(rounded, 16, 256);
}

// The dense matcher's options for a pair scaled by `scale`; bm and sgbm need a multiple of 16.
DisparityOptions DenseOptions(const PipelineOptions& o, int max_disparity_full_px) {
  DisparityOptions d;
  d.method = o.disparity_method;
  const int scaled = static_cast<int>(std::ceil(max_disparity_full_px * o.dense_scale));
  d.max_disparity_px = std::max(16, (scaled + 15) / 16 * 16);
  return d;
}

}  // namespace

void PipelineOptions::Validate() const {
  if (dense_every_n_frames < 1) throw std::invalid_argument("pipeline.dense_every_n_frames: expected >= 1");
  if (!(dense_scale > 0.0 && dense_scale <= 1.0)) throw std::invalid_argument("pipeline.dense_scale: expected in (0, 1]");
  if (max_disparity_px < 0 || max_disparity_px > 1024) {
    throw std::invalid_argument("pipeline.max_disparity_px: expected 0 (automatic) or 1..1024");
  }
}

double PipelineSnapshot::total_latency_ms() const {
  double total = 0.0;
  for (const StageLatency& s : latencies) total += s.carried ? 0.0 : s.ms;
  return total;
}

struct Pipeline::Impl {
  StereoRig stereo_rig;
  VergenceRig vergence_rig;
  std::unique_ptr<LandmarkTracker> tracker;
  std::unique_ptr<StereoHeightEstimator> stereo;
  std::unique_ptr<VergenceHeightEstimator> vergence;
  std::unique_ptr<MonocularHeightEstimator> monocular;
  HeightFusionParams fusion_params;
  HeightFusionState fusion;
  std::unique_ptr<DisparityMatcher> matcher;
  DisparityOptions matcher_options;
  int max_disparity_px = 64;
  TrackerState left_state, right_state;
  std::int64_t frames = 0;
  // The last dense map, carried to the frames in between (never written after it is shared).
  DisparityMap last_map;
  bool has_map = false;
  std::int64_t map_frame = -1;
  DisparityMethod map_method = DisparityMethod::kPoc;
  double map_ms = 0.0;  // latency of the last dense computation
};

Pipeline::Pipeline(const Config& config, const PipelineOptions& options) : impl_(std::make_unique<Impl>()) {
  Configure(config, options);
}

Pipeline::~Pipeline() = default;

void Pipeline::Configure(const Config& config, const PipelineOptions& options) {
  config.Validate();
  options.Validate();
  const StereoRig rig = config.MakeStereoRig();  // validates the rig
  const bool first = impl_->tracker == nullptr;
  const bool new_thresholds = first || !SameThresholds(config.hsv, config_.hsv);
  const bool new_camera = first || !(config.camera.width_px == config_.camera.width_px &&
                                     config.camera.height_px == config_.camera.height_px &&
                                     config.camera.fov_x_deg == config_.camera.fov_x_deg &&
                                     config.camera.distortion == config_.camera.distortion &&
                                     config.stereo.baseline_m == config_.stereo.baseline_m);
  if (new_thresholds) impl_->tracker = std::make_unique<LandmarkTracker>(config.hsv);
  StereoHeightOptions stereo_options;
  stereo_options.landmark_radius_m = config.landmark.radius_m;
  impl_->stereo = std::make_unique<StereoHeightEstimator>(rig, stereo_options);
  impl_->stereo_rig = rig;
  const VergenceRig vergence_rig = config.MakeVergenceRig();
  VergenceHeightOptions vergence_options;
  vergence_options.landmark_radius_m = config.landmark.radius_m;
  impl_->vergence = std::make_unique<VergenceHeightEstimator>(
      vergence_rig, VergenceNoise::FromServo(ServoParams::Profile(config.vergence.servo_profile)), vergence_options);
  impl_->vergence_rig = vergence_rig;
  MonocularHeightOptions monocular_options;
  monocular_options.landmark_radius_m = config.landmark.radius_m;
  // Both rigs' cameras share the config's intrinsics.
  impl_->monocular = std::make_unique<MonocularHeightEstimator>(rig.camera, monocular_options);
  impl_->max_disparity_px = options.max_disparity_px > 0 ? options.max_disparity_px : AutoMaxDisparity(rig);
  const DisparityOptions dense = DenseOptions(options, impl_->max_disparity_px);
  if (!impl_->matcher || dense.method != impl_->matcher_options.method ||
      dense.max_disparity_px != impl_->matcher_options.max_disparity_px) {
    impl_->matcher = std::make_unique<DisparityMatcher>(dense);
    impl_->matcher_options = dense;
  }
  if (new_thresholds || new_camera) {
    impl_->left_state = TrackerState{};
    impl_->right_state = TrackerState{};
    impl_->fusion = HeightFusionState{};
  }
  if (new_camera || options.dense_scale != options_.dense_scale) impl_->has_map = false;
  config_ = config;
  options_ = options;
}

void Pipeline::Reset() {
  impl_->fusion = HeightFusionState{};
  impl_->left_state = TrackerState{};
  impl_->right_state = TrackerState{};
  impl_->has_map = false;
  impl_->last_map = DisparityMap{};
  impl_->map_frame = -1;
}

PipelineSnapshot Pipeline::Process(const FramePair& pair) {
  Impl& m = *impl_;
  PipelineSnapshot s;
  s.frame_index = m.frames;
  s.t_ns = pair.t_ns;
  s.rig = pair.rig;
  s.left = pair.left;
  s.right = pair.right;
  s.measured = pair.measured;
  s.truth = pair.truth;
  s.thresholds = config_.hsv;
  s.fx_px = m.stereo_rig.camera.fx_px;
  s.baseline_m = m.stereo_rig.baseline_m;
  s.max_disparity_px = m.max_disparity_px;

  const bool images_ok = !pair.left.empty() && !pair.right.empty() && pair.left.type() == CV_8UC3 &&
                         pair.right.type() == CV_8UC3;
  if (!images_ok) {
    s.warnings.push_back("frame " + std::to_string(m.frames) + ": expected two BGR images");
    ++m.frames;
    return s;
  }

  // Trackers, one per camera.
  auto track = [&](const cv::Mat& image, TrackerState* state, CameraTrack* out, const char* stage) {
    const auto start = Clock::now();
    out->result = m.tracker->Step(image, pair.t_ns, state);
    out->state = *state;
    s.latencies.push_back({stage, MsSince(start)});
  };
  track(pair.left, &m.left_state, &s.track_left, "track left");
  track(pair.right, &m.right_state, &s.track_right, "track right");
  if (!s.track_left.result.found) s.warnings.push_back(std::string("left camera: landmark ") + TrackStateName(s.track_left.result.state));
  if (!s.track_right.result.found) s.warnings.push_back(std::string("right camera: landmark ") + TrackStateName(s.track_right.result.state));

  const Eigen::Matrix3d R_WB = pair.truth ? pair.truth->X_WB.rotation() : Eigen::Matrix3d::Identity();
  if (!pair.truth) s.warnings.push_back("no attitude: the stereo height assumes a level craft");

  if (pair.rig == RigKind::kStereo) {
    // Height sources of the stereo rig.
    const auto start = Clock::now();
    const StereoMeasurement sm =
        m.stereo->Estimate(pair.left, pair.right, s.track_left.result.found, s.track_left.result.landmark,
                           s.track_right.result.found, s.track_right.result.landmark, R_WB);
    s.latencies.push_back({"stereo height", MsSince(start)});
    s.estimates.push_back(sm.ToHeightEstimate(pair.t_ns));
    if (!sm.valid) s.warnings.push_back("stereo: " + sm.reason);
    if (sm.valid) {
      s.landmark_disparity_px = sm.disparity_px;
      s.p_SL = sm.p_SL;
    } else if (s.track_left.result.found && s.track_right.result.found) {
      s.landmark_disparity_px =
          s.track_left.result.landmark.centroid_px.x() - s.track_right.result.landmark.centroid_px.x();
    }
    s.stereo = sm;

    // The POC surface of the landmark window (for display; the estimator keeps its own).
    if (options_.poc_surface && s.track_left.result.found && s.track_right.result.found) {
      const auto poc_start = Clock::now();
      const LandmarkMeasurement& l = s.track_left.result.landmark;
      // The estimator's window when it used one (three radii, a power of two up to 256 px).
      int n = 32;
      while (n < 3.0 * l.radius_px && n < 256) n *= 2;
      if (sm.window_px >= 32) n = sm.window_px;
      const int cx = static_cast<int>(std::lround(l.centroid_px.x())), cy = static_cast<int>(std::lround(l.centroid_px.y()));
      const int shift0 = static_cast<int>(std::lround(l.centroid_px.x() - s.track_right.result.landmark.centroid_px.x()));
      const cv::Rect wl(cx - n / 2, cy - n / 2, n, n), wr(cx - shift0 - n / 2, cy - n / 2, n, n);
      const cv::Rect frame(0, 0, pair.left.cols, pair.left.rows);
      if ((wl & frame) == wl && (wr & frame) == wr) {
        PocOptions po;
        po.band_limit = 0.6;
        const PhaseCorrelator poc(cv::Size(n, n), po);
        const PocResult pr = poc.Correlate(pair.left(wl), pair.right(wr), &s.poc_surface);
        s.poc_peak = pr.peak;
      }
      s.latencies.push_back({"POC surface", MsSince(poc_start)});
    }

    // Dense disparity at a reduced size and rate.
    if (options_.dense_disparity && (m.frames % options_.dense_every_n_frames == 0 || !m.has_map ||
                                     m.map_method != options_.disparity_method)) {
      const auto start_dense = Clock::now();
      cv::Mat l = pair.left, r = pair.right;
      if (options_.dense_scale < 1.0) {
        cv::resize(pair.left, l, cv::Size(), options_.dense_scale, options_.dense_scale, cv::INTER_AREA);
        cv::resize(pair.right, r, cv::Size(), options_.dense_scale, options_.dense_scale, cv::INTER_AREA);
      }
      DisparityMap map;  // fresh buffers: the last map may be on display in another thread
      m.matcher->Compute(l, r, &map);
      if (map.valid && options_.dense_scale < 1.0) {
        // Back to full-size pixels: the size is kept small (the display scales it), the values
        // are divided by the scale (+inf stays +inf).
        map.disparity_px *= 1.0 / options_.dense_scale;
      }
      m.last_map = map;
      m.has_map = true;
      m.map_frame = m.frames;
      m.map_method = options_.disparity_method;
      m.map_ms = MsSince(start_dense);
      s.latencies.push_back({"dense disparity", m.map_ms});
    } else if (m.has_map) {
      s.latencies.push_back({"dense disparity", m.map_ms, true});
    }
    if (m.has_map) {
      s.disparity = m.last_map;
      s.has_disparity = true;
      s.disparity_frame_index = m.map_frame;
      s.disparity_method = m.map_method;
      if (!m.last_map.valid) s.warnings.push_back(std::string("dense disparity: ") + m.last_map.reason);
    }
  } else if (pair.measured) {
    const auto start = Clock::now();
    const VergenceMeasurement vm =
        m.vergence->Estimate(s.track_left.result.found, s.track_left.result.landmark, s.track_right.result.found,
                             s.track_right.result.landmark, *pair.measured, R_WB);
    s.latencies.push_back({"vergence height", MsSince(start)});
    s.estimates.push_back(vm.ToHeightEstimate(pair.t_ns));
    if (vm.valid) {
      s.p_SL = vm.p_SL;
    } else {
      s.warnings.push_back("vergence: " + vm.reason);
    }
    s.vergence = vm;
  } else {
    s.warnings.push_back("vergence rig: the pair carries no head angles");
  }

  // Monocular (known landmark size), each camera of the rig, combined.
  {
    const auto start = Clock::now();
    const bool stereo_rig = pair.rig == RigKind::kStereo;
    const RigidTransform& X_BS = stereo_rig ? m.stereo_rig.X_BS : m.vergence_rig.X_BS;
    const Eigen::Matrix3d R_WS = R_WB * X_BS.rotation();
    RigidTransform X_SC1 = m.stereo_rig.X_SCl(), X_SC2 = m.stereo_rig.X_SCr();
    bool posed = true;
    if (!stereo_rig) {
      posed = pair.measured.has_value();
      if (posed) {
        X_SC1 = m.vergence_rig.head1.X_SC(pair.measured->head1);
        X_SC2 = m.vergence_rig.head2.X_SC(pair.measured->head2);
      }
    }
    if (posed) {
      const MonocularMeasurement a = m.monocular->Estimate(s.track_left.result.found, s.track_left.result.landmark, X_SC1, R_WS);
      const MonocularMeasurement b = m.monocular->Estimate(s.track_right.result.found, s.track_right.result.landmark, X_SC2, R_WS);
      s.estimates.push_back(MonocularHeightEstimator::Combine(a, b).ToHeightEstimate(pair.t_ns));
    }
    s.latencies.push_back({"monocular height", MsSince(start)});
  }

  // Fusion of every source above.
  {
    const auto start = Clock::now();
    const HeightFusionOutput fused = StepHeightFusion(&m.fusion, pair.t_ns, s.estimates, std::nullopt, m.fusion_params);
    s.estimates.push_back(fused.estimate);
    s.fusion_warning = fused.warning;
    if (!fused.warning.empty()) s.warnings.push_back("fusion: " + fused.warning);
    s.latencies.push_back({"fusion", MsSince(start)});
  }
  ++m.frames;
  return s;
}

}  // namespace qs
