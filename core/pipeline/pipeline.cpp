#include "core/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <stdexcept>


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


// What a stereo camera's tracker and POC window will read, from the tracker's state.
cv::Rect StereoReadRegion(const LandmarkTracker& tracker, const TrackerState& s, std::int64_t t_ns, cv::Size size,
                          double window_radii) {
  const cv::Rect roi = tracker.PredictedRoi(s, t_ns, size);
  if (roi.empty()) return roi;
  // The POC window is a power of two >= window_radii radii in [32, 256], centred on the
  // landmark; allow for a radius 5 % larger and a centre a quarter radius off the prediction.
  // (A window that still leaves the region is caught by RigResult::read.)
  const double r = s.last_radius_px;
  int n = 32;
  while (n < window_radii * 1.05 * r && n < 256) n *= 2;
  const double half = 0.5 * n + 0.25 * r + 2;
  const cv::Point2d c(roi.x + 0.5 * roi.width, roi.y + 0.5 * roi.height);
  const cv::Rect window(static_cast<int>(std::floor(c.x - half)), static_cast<int>(std::floor(c.y - half)),
                        static_cast<int>(std::ceil(2 * half)) + 1, static_cast<int>(std::ceil(2 * half)) + 1);
  return (roi | window) & cv::Rect(0, 0, size.width, size.height);
}

bool SameCamera(const Config& a, const Config& b) {
  return a.camera.width_px == b.camera.width_px && a.camera.height_px == b.camera.height_px &&
         a.camera.fov_x_deg == b.camera.fov_x_deg && a.camera.distortion == b.camera.distortion &&
         a.stereo.baseline_m == b.stereo.baseline_m && a.vergence.separation_m == b.vergence.separation_m &&
         a.stereo.mount.offset_m == b.stereo.mount.offset_m && a.stereo.mount.tilt_deg == b.stereo.mount.tilt_deg &&
         a.vergence.mount.offset_m == b.vergence.mount.offset_m && a.vergence.mount.tilt_deg == b.vergence.mount.tilt_deg;
}

// The height of the reference rig's origin from an estimate of another rig's origin.
HeightEstimate AtReference(HeightEstimate e, const Eigen::Matrix3d& R_WB, const RigidTransform& X_B_reference,
                           const RigidTransform& X_B_rig) {
  if (e.valid) e.h_m += (R_WB * (X_B_reference.translation() - X_B_rig.translation())).z();
  return e;
}

// A strided sample of the image's bytes: equal for a repeated frame, different for two exposures
// of a camera with any sensor noise.
std::uint64_t ContentHash(const cv::Mat& bgr) {
  std::uint64_t h = 1469598103934665603ull;
  for (int y = 0; y < bgr.rows; y += 2) {
    const unsigned char* row = bgr.ptr<unsigned char>(y);
    for (int x = 0; x < bgr.cols * 3; x += 7) {
      h ^= row[x];
      h *= 1099511628211ull;
    }
  }
  return h;
}

struct Exposure {
  double mean_level = 0.0;          // mean of max(B, G, R) (DN)
  double saturated_fraction = 0.0;  // of pixels with max(B, G, R) >= 250
};

Exposure ExposureOf(const cv::Mat& bgr, const cv::Rect& region) {
  Exposure e;
  const cv::Rect r = region & cv::Rect(0, 0, bgr.cols, bgr.rows);
  double sum = 0.0;
  long n = 0, sat = 0;
  for (int y = r.y; y < r.y + r.height; y += 2) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = r.x; x < r.x + r.width; x += 2) {
      const int v = std::max({row[x][0], row[x][1], row[x][2]});
      sum += v;
      sat += v >= 250 ? 1 : 0;
      ++n;
    }
  }
  if (n > 0) {
    e.mean_level = sum / static_cast<double>(n);
    e.saturated_fraction = static_cast<double>(sat) / static_cast<double>(n);
  }
  return e;
}

std::string Fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// Whether the sample is an attitude for this frame: valid and at most kMaxAttitudeAgeS away.
bool AttitudeFresh(const AttitudeSample& a, std::int64_t t_ns) {
  return a.valid && std::abs(1e-9 * static_cast<double>(t_ns - a.t_ns)) <= kMaxAttitudeAgeS;
}

}  // namespace

void PipelineOptions::Validate() const {
  if (dense_every_n_frames < 1) throw std::invalid_argument("pipeline.dense_every_n_frames: expected >= 1");
  if (!(dense_scale > 0.0 && dense_scale <= 1.0)) throw std::invalid_argument("pipeline.dense_scale: expected in (0, 1]");
  if (max_disparity_px < 0 || max_disparity_px > 1024) {
    throw std::invalid_argument("pipeline.max_disparity_px: expected 0 (automatic) or 1..1024");
  }
  if (encoder) encoder->Validate();
  stereo_uncertainty.Validate("pipeline.stereo_uncertainty.");
  heads_uncertainty.Validate("pipeline.heads_uncertainty.");
}

double PipelineSnapshot::total_latency_ms() const {
  double total = 0.0;
  for (const StageLatency& s : latencies) total += s.carried ? 0.0 : s.ms;
  return total;
}

Pipeline::Pipeline(const Config& config, const PipelineOptions& options) : config_(config), options_(options) {
  config.Validate();
  options.Validate();
  stereo_rig_ = options.stereo_rig ? *options.stereo_rig : config.MakeStereoRig();  // validates the rig
  vergence_rig_ = options.vergence_rig ? *options.vergence_rig : config.MakeVergenceRig();
  tracker_ = std::make_unique<LandmarkTracker>(config.hsv);
  StereoHeightOptions stereo_options;
  stereo_options.landmark_radius_m = config.landmark.radius_m;
  stereo_options.subpixel = options.stereo_subpixel;
  stereo_options.calibration = options.stereo_uncertainty;  // its part of sigma is systematic
  stereo_ = std::make_unique<StereoHeightEstimator>(stereo_rig_, stereo_options);
  VergenceHeightOptions vergence_options;
  vergence_options.landmark_radius_m = config.landmark.radius_m;
  vergence_options.method = options.vergence_method;
  vergence_options.calibration = options.heads_uncertainty;
  const EncoderSpec encoder = options.encoder ? *options.encoder : EncoderSpec::Profile(config.vergence.servo_profile);
  vergence_ = std::make_unique<VergenceHeightEstimator>(vergence_rig_, VergenceNoise::FromEncoder(encoder), vergence_options);
  MonocularHeightOptions monocular_options;
  monocular_options.landmark_radius_m = config.landmark.radius_m;
  MonocularHeightOptions monocular_stereo_options = monocular_options;
  monocular_stereo_options.focal_rel_sigma = options.stereo_uncertainty.focal_rel;  // the rectified f
  monocular_stereo_ = std::make_unique<MonocularHeightEstimator>(stereo_rig_.camera, monocular_stereo_options);
  monocular_vergence_ = std::make_unique<MonocularHeightEstimator>(vergence_rig_.camera, monocular_options);
  max_disparity_px_ = options.max_disparity_px > 0 ? options.max_disparity_px : AutoMaxDisparity(stereo_rig_);
  matcher_ = std::make_unique<DisparityMatcher>(DenseOptions(options, max_disparity_px_));
}

Pipeline::~Pipeline() = default;

bool Pipeline::StateCarriesOver(const Config& before, const Config& after) {
  return SameThresholds(before.hsv, after.hsv) && SameCamera(before, after) &&
         before.landmark.radius_m == after.landmark.radius_m;
}

std::array<cv::Rect, 2> Pipeline::PredictReads(RigKind rig, const PipelineState& state, std::int64_t t_ns) const {
  const cv::Size size(stereo_rig_.camera.width_px, stereo_rig_.camera.height_px);
  const PipelineState::Cameras& c = state.of(rig);
  if (rig == RigKind::kStereo && stereo_->options().use_poc) {
    const double radii = stereo_->options().window_radii;
    return {StereoReadRegion(*tracker_, c.left, t_ns, size, radii), StereoReadRegion(*tracker_, c.right, t_ns, size, radii)};
  }
  return {tracker_->PredictedRoi(c.left, t_ns, size), tracker_->PredictedRoi(c.right, t_ns, size)};
}

RigResult Pipeline::StepRig(const FramePair& pair, PipelineState* state) const {
  RigResult out;
  out.rig = pair.rig;
  out.t_ns = pair.t_ns;
  const bool images_ok = !pair.left.empty() && !pair.right.empty() && pair.left.type() == CV_8UC3 &&
                         pair.right.type() == CV_8UC3 && pair.left.size() == pair.right.size();
  const char* first_name = pair.rig == RigKind::kStereo ? "left camera" : "head 1 camera";
  const char* second_name = pair.rig == RigKind::kStereo ? "right camera" : "head 2 camera";
  if (!images_ok) {
    // A camera that delivered no frame (or a pair that does not match): every estimate of the
    // rig is invalid with that reason, so the fusion and the display say why.
    std::string reason = "expected two BGR images of one size";
    if (pair.left.empty() != pair.right.empty()) {
      reason = std::string(pair.left.empty() ? first_name : second_name) + ": no frame";
    } else if (pair.left.empty()) {
      reason = "no frames from either camera";
    }
    out.warnings.push_back(reason);
    const HeightSource own = pair.rig == RigKind::kStereo ? HeightSource::kStereo : HeightSource::kVergence;
    out.estimates.push_back(MakeHeightEstimate(pair.t_ns, own, false, 0, 0, reason));
    out.estimates.push_back(MakeHeightEstimate(pair.t_ns, HeightSource::kMonocular, false, 0, 0, reason));
    return out;
  }
  out.images_ok = true;
  PipelineState::Cameras& cams = state->of(pair.rig);
  const cv::Rect frame(0, 0, pair.left.cols, pair.left.rows);

  // Trackers, one per camera.
  auto track = [&](const cv::Mat& image, std::int64_t t_ns, TrackerState* s, CameraTrack* track_out, const char* stage) {
    const auto start = Clock::now();
    track_out->result = tracker_->Step(image, t_ns, s);
    track_out->state = *s;
    out.latencies.push_back({stage, MsSince(start)});
  };
  const std::int64_t t_left = pair.t_left_ns != 0 ? pair.t_left_ns : pair.t_ns;
  const std::int64_t t_right = pair.t_right_ns != 0 ? pair.t_right_ns : pair.t_ns;
  // A repeated frame, by timestamp or content, once the camera has shown that it advances.
  std::array<std::string, 2> camera_fault;
  const std::array<const cv::Mat*, 2> images{&pair.left, &pair.right};
  const std::array<std::int64_t, 2> t_cam{t_left, t_right};
  const std::array<CameraCheck*, 2> checks{&cams.check_left, &cams.check_right};
  std::array<std::uint64_t, 2> hashes{};
  for (std::size_t i = 0; i < 2; ++i) {
    CameraCheck& c = *checks[i];
    hashes[i] = ContentHash(*images[i]);
    if (c.has && c.seen_new_time && t_cam[i] <= c.t_ns) {
      camera_fault[i] = "frozen (the timestamp of the last frame again)";
    } else if (c.has && c.seen_new_content && hashes[i] == c.hash) {
      camera_fault[i] = "frozen (the same image again)";
    }
  }

  track(pair.left, t_left, &cams.left, &out.track_left, "track left");
  track(pair.right, t_right, &cams.right, &out.track_right, "track right");
  for (int i = 0; i < 2; ++i) {
    const TrackResult& t = i == 0 ? out.track_left.result : out.track_right.result;
    out.read[static_cast<std::size_t>(i)] = t.used_full_frame || t.roi.empty() ? frame : (t.roi & frame);
  }
  // Exposure of what the stages read: a dark or saturated camera, a lighting jump.
  for (std::size_t i = 0; i < 2; ++i) {
    CameraCheck& c = *checks[i];
    const bool full = out.read[i] == frame;
    const Exposure e = ExposureOf(*images[i], out.read[i]);
    if (camera_fault[i].empty() && e.mean_level < kDarkMeanLevel) {
      camera_fault[i] = "too dark (mean level " + Fixed(e.mean_level, 0) + " of 255)";
    } else if (camera_fault[i].empty() && e.saturated_fraction > kSaturatedFraction) {
      camera_fault[i] = "saturated (" + Fixed(100 * e.saturated_fraction, 0) + " % of the pixels at 250 or more)";
    } else if (camera_fault[i].empty() && c.has && c.mean_full == full && c.mean_level >= kDarkMeanLevel) {
      const double ratio = e.mean_level / c.mean_level;
      if (ratio > kLightingJumpRatio || ratio < 1.0 / kLightingJumpRatio) {
        out.warnings.push_back(std::string(i == 0 ? first_name : second_name) + ": lighting changed (mean level " +
                               Fixed(c.mean_level, 0) + " -> " + Fixed(e.mean_level, 0) + ")");
      }
    }
    if (c.has) {
      c.seen_new_time = c.seen_new_time || t_cam[i] > c.t_ns;
      c.seen_new_content = c.seen_new_content || hashes[i] != c.hash;
    }
    c.has = true;
    c.t_ns = std::max(c.t_ns, t_cam[i]);
    c.hash = hashes[i];
    c.mean_level = e.mean_level;
    c.mean_full = full;
  }

  const bool attitude_fresh = AttitudeFresh(pair.attitude, pair.t_ns);
  const Eigen::Matrix3d R_WB = attitude_fresh ? pair.attitude.R_WB : Eigen::Matrix3d::Identity();
  if (!pair.attitude.valid) {
    out.warnings.push_back("no attitude: the estimators assume a level craft");
  } else if (!attitude_fresh) {
    out.warnings.push_back("attitude stale (" + Fixed(1e-9 * static_cast<double>(pair.t_ns - pair.attitude.t_ns), 2) +
                           " s old): the estimators assume a level craft");
  }

  // A head whose encoder reading jumps faster than any servo turns (kMaxJointRateRadps): the
  // reading is not what the joint did. The jump is latched; the head's readings are not trusted
  // until a jump back cancels it, or for kEncoderLatchS (then the new reading is taken as true).
  if (pair.rig == RigKind::kVergence && pair.measured) {
    for (std::size_t i = 0; i < 2; ++i) {
      CameraCheck& c = *checks[i];
      const JointAngles& q = i == 0 ? pair.measured->head1 : pair.measured->head2;
      const std::array<double, 2> angles{q.pan_rad, q.tilt_rad};
      const double dt = 1e-9 * static_cast<double>(pair.t_ns - c.joints_t_ns);
      if (c.has_joints && dt > 0 && dt <= 0.5) {
        for (std::size_t j = 0; j < 2; ++j) {
          const double step = angles[j] - c.joint_rad[j];
          if (std::abs(step) > kMaxJointRateRadps * dt + 0.01) {
            if (std::abs(c.joint_latch_rad[j]) < 1e-9) c.latch_since_ns = pair.t_ns;
            c.joint_latch_rad[j] += step;
            if (std::abs(c.joint_latch_rad[j]) < 0.02) c.joint_latch_rad[j] = 0.0;  // jumped back
          }
        }
      }
      const bool latched = std::abs(c.joint_latch_rad[0]) > 0 || std::abs(c.joint_latch_rad[1]) > 0;
      if (latched && 1e-9 * static_cast<double>(pair.t_ns - c.latch_since_ns) > kEncoderLatchS) {
        c.joint_latch_rad = {0.0, 0.0};
      } else if (latched) {
        const double jump = std::abs(c.joint_latch_rad[0]) > 0 ? c.joint_latch_rad[0] : c.joint_latch_rad[1];
        camera_fault[i] = std::string("encoder reading not trusted (it jumped ") + Fixed(jump, 2) +
                          " rad, faster than a servo turns)";
      }
      c.has_joints = true;
      c.joint_rad = angles;
      c.joints_t_ns = pair.t_ns;
    }
  }

  // A faulty camera has not found the landmark, whatever its tracker saw.
  TrackResult tl = out.track_left.result, tr = out.track_right.result;
  std::string fault_reason;
  for (std::size_t i = 0; i < 2; ++i) {
    if (camera_fault[i].empty()) continue;
    (i == 0 ? tl : tr).found = false;
    const std::string text = std::string(i == 0 ? first_name : second_name) + ": " + camera_fault[i];
    fault_reason += (fault_reason.empty() ? "" : "; ") + text;
    out.warnings.push_back(text);
  }
  if (!tl.found && camera_fault[0].empty())
    out.warnings.push_back(std::string(first_name) + ": landmark " + TrackStateName(tl.state));
  if (!tr.found && camera_fault[1].empty())
    out.warnings.push_back(std::string(second_name) + ": landmark " + TrackStateName(tr.state));

  // The rig's own estimator: its estimate, its landmark position, its reason when invalid.
  auto take = [&](auto measurement, const char* name, Clock::time_point start, auto* slot) {
    out.latencies.push_back({std::string(name) + " height", MsSince(start)});
    out.estimates.push_back(measurement.ToHeightEstimate(pair.t_ns));
    if (measurement.valid) {
      out.p_SL = measurement.p_SL;
    } else {
      out.warnings.push_back(std::string(name) + ": " + measurement.reason);
    }
    *slot = std::move(measurement);
  };
  // Cameras that exposed at different times (free-running webcams) while the craft moved: the
  // second camera's landmark is brought to the first one's exposure with the attitude's body
  // rate and the rig's velocity from earlier frames (exposure_sync.h). The depth it needs only
  // roughly: the landmark's known size and the second camera's radius give it.
  const bool stereo_pair = pair.rig == RigKind::kStereo;
  RigVelocityTracker& rig_motion = state->of(pair.rig).motion;
  const RigidTransform& X_BS_rig = stereo_pair ? stereo_rig_.X_BS : vergence_rig_.X_BS;
  const double sync_dt_s = 1e-9 * static_cast<double>(t_right - t_left);
  Eigen::Vector2d right_sync_px = Eigen::Vector2d::Zero();
  double right_sync_sigma_px = 0.0;
  RigMotion motion;
  if (sync_dt_s != 0.0 && std::abs(sync_dt_s) < 0.2 && tr.found && tr.landmark.radius_px > 0 &&
      (stereo_pair || pair.measured)) {
    const Eigen::Matrix3d R_WS_now = R_WB * X_BS_rig.rotation();
    motion = RigMotionFrom(attitude_fresh ? pair.attitude : AttitudeSample{}, X_BS_rig.rotation(),
                           rig_motion.VelocityS(R_WS_now));
    const CameraIntrinsics& k = stereo_pair ? stereo_rig_.camera : vergence_rig_.camera;
    const RigidTransform X_SC2 = stereo_pair ? stereo_rig_.X_SCr() : vergence_rig_.head2.X_SC(pair.measured->head2);
    const double depth_m = k.fx_px * config_.landmark.radius_m / tr.landmark.radius_px;
    const std::optional<Eigen::Vector2d> synced =
        SyncedPixel(PinholeCamera(k), X_SC2, tr.landmark.centroid_px, depth_m, motion, sync_dt_s);
    if (synced) {
      right_sync_px = *synced - tr.landmark.centroid_px;
      // What is not known of the rig's velocity moves the synced pixel by f sigma_v dt / Z.
      right_sync_sigma_px = k.fx_px * rig_motion.horizontal_sigma_mps() * std::abs(sync_dt_s) / depth_m;
    }
  }
  if (pair.rig == RigKind::kStereo) {
    const auto start = Clock::now();
    take(stereo_->Estimate(pair.left, pair.right, tl.found, tl.landmark, tr.found, tr.landmark, R_WB, right_sync_px,
                           right_sync_sigma_px),
         "stereo", start, &out.stereo);
    for (std::size_t i = 0; i < 2; ++i) {
      const cv::Rect& w = out.stereo->poc_windows[i];
      if (!w.empty()) out.read[i] = (out.read[i] | w) & frame;
    }
  } else if (pair.measured) {
    const auto start = Clock::now();
    LandmarkMeasurement l2 = tr.landmark;
    l2.centroid_px += right_sync_px;
    l2.sigma_px = Eigen::Vector2d(std::hypot(l2.sigma_px.x(), right_sync_sigma_px), std::hypot(l2.sigma_px.y(), right_sync_sigma_px));
    take(vergence_->Estimate(tl.found, tl.landmark, tr.found, l2, *pair.measured, R_WB), "vergence", start,
         &out.vergence);
  } else {
    out.warnings.push_back("vergence rig: the pair carries no head angles");
  }

  // The rig's velocity from the first camera alone (which the exposure offset does not touch):
  // its landmark ray at the depth the landmark's size gives (smooth, unlike a disparity's).
  if (tl.found && tl.landmark.radius_px > 0 && (stereo_pair || pair.measured)) {
    const CameraIntrinsics& k = stereo_pair ? stereo_rig_.camera : vergence_rig_.camera;
    const RigidTransform X_SC1 = stereo_pair ? stereo_rig_.X_SCl() : vergence_rig_.head1.X_SC(pair.measured->head1);
    const std::optional<Eigen::Vector3d> p_C1L =
        PinholeCamera(k).Unproject(tl.landmark.centroid_px, k.fx_px * config_.landmark.radius_m / tl.landmark.radius_px);
    if (p_C1L) rig_motion.Add(t_left, X_SC1 * *p_C1L, R_WB * X_BS_rig.rotation());
  }

  // Monocular (known landmark size), each camera of the rig, combined.
  const auto start = Clock::now();
  const bool stereo_rig = pair.rig == RigKind::kStereo;
  const RigidTransform& X_BS = stereo_rig ? stereo_rig_.X_BS : vergence_rig_.X_BS;
  const Eigen::Matrix3d R_WS = R_WB * X_BS.rotation();
  if (stereo_rig || pair.measured) {
    const RigidTransform X_SC1 = stereo_rig ? stereo_rig_.X_SCl() : vergence_rig_.head1.X_SC(pair.measured->head1);
    const RigidTransform X_SC2 = stereo_rig ? stereo_rig_.X_SCr() : vergence_rig_.head2.X_SC(pair.measured->head2);
    const MonocularHeightEstimator& mono = stereo_rig ? *monocular_stereo_ : *monocular_vergence_;
    const MonocularMeasurement a = mono.Estimate(tl.found, tl.landmark, X_SC1, R_WS, pair.left_jpeg_quality);
    const MonocularMeasurement b = mono.Estimate(tr.found, tr.landmark, X_SC2, R_WS, pair.right_jpeg_quality);
    out.monocular = MonocularHeightEstimator::Combine(a, b);
    out.estimates.push_back(out.monocular->ToHeightEstimate(pair.t_ns));
  }
  out.latencies.push_back({"monocular height", MsSince(start)});

  // The estimators take the attitude as exact; its own error tilts the line to the landmark, so
  // the height moves by the landmark's horizontal distance times the tilt error (first order).
  // Added here once, for every source of the rig.
  // Without a fresh attitude the tilt is unknown: kUnknownTiltSigmaRad, its lever and the
  // height's cosine loss.
  const double tilt_sigma_rad = attitude_fresh ? pair.attitude.tilt_sigma_rad : kUnknownTiltSigmaRad;
  if (tilt_sigma_rad > 0 && out.p_SL) {
    const double lever_m = (R_WS * *out.p_SL).head<2>().norm();
    double sigma_attitude_m = tilt_sigma_rad * lever_m;
    if (!attitude_fresh) sigma_attitude_m += 0.5 * tilt_sigma_rad * tilt_sigma_rad * std::abs(out.p_SL->z());
    for (HeightEstimate& e : out.estimates) {
      if (e.valid) e.sigma_m = std::hypot(e.sigma_m, sigma_attitude_m);
    }
  }
  if (!fault_reason.empty()) {
    for (HeightEstimate& e : out.estimates) {
      if (!e.valid) e.reason = fault_reason;
    }
  }
  return out;
}

FusionResult Pipeline::Fuse(std::int64_t t_ns, const std::vector<const RigResult*>& rigs, const AttitudeSample& attitude,
                            HeightFusionState* fusion) const {
  const auto start = Clock::now();
  FusionResult out;
  const bool attitude_fresh = AttitudeFresh(attitude, t_ns);
  const Eigen::Matrix3d R_WB = attitude_fresh ? attitude.R_WB : Eigen::Matrix3d::Identity();
  const RigidTransform& X_B_ref = stereo_rig_.X_BS;
  auto mount = [&](RigKind rig) -> const RigidTransform& {
    return rig == RigKind::kStereo ? stereo_rig_.X_BS : vergence_rig_.X_BS;
  };
  for (const RigResult* r : rigs) {
    for (const HeightEstimate& e : r->estimates) {
      if (e.source != HeightSource::kMonocular) out.inputs.push_back(AtReference(e, R_WB, X_B_ref, mount(r->rig)));
    }
  }
  for (const RigResult* r : rigs) {
    const auto mono = std::find_if(r->estimates.begin(), r->estimates.end(),
                                   [](const HeightEstimate& e) { return e.source == HeightSource::kMonocular; });
    if (mono != r->estimates.end()) {
      out.inputs.push_back(AtReference(*mono, R_WB, X_B_ref, mount(r->rig)));
      break;
    }
  }
  // The IMU's vertical acceleration drives the filter's prediction from the last fused frame;
  // an instantaneous sample stands for the interval only at camera rates, so a longer gap (a
  // slow or stalled source) predicts without it.
  constexpr std::int64_t kMaxAccelHoldNs = 100'000'000;
  const bool accel_usable = attitude_fresh && attitude.has_vertical_accel &&
                            (!fusion->initialized || t_ns - fusion->t_ns <= kMaxAccelHoldNs);
  const std::optional<double> a_z = accel_usable ? std::optional<double>(attitude.a_z_W_mps2) : std::nullopt;
  const HeightFusionOutput fused = StepHeightFusion(fusion, t_ns, out.inputs, a_z, fusion_params_);
  out.fused = fused.estimate;
  out.sources = fused.sources;
  out.warning = fused.warning;
  out.ms = MsSince(start);
  return out;
}

PipelineSnapshot Pipeline::Step(const FramePair& pair, PipelineState* state) {
  PipelineSnapshot s;
  s.frame_index = state->frames;
  s.t_ns = pair.t_ns;
  s.rig = pair.rig;
  s.left = pair.left;
  s.right = pair.right;
  s.measured = pair.measured;
  s.attitude = pair.attitude;
  s.truth = pair.truth;
  if (pair.vehicle) {
    s.injected_faults = pair.vehicle->active_faults;
    s.controller_status = pair.vehicle->hover_status;
  }
  s.thresholds = config_.hsv;
  s.fx_px = stereo_rig_.camera.fx_px;
  s.baseline_m = stereo_rig_.baseline_m;
  s.max_disparity_px = max_disparity_px_;

  RigResult r = StepRig(pair, state);
  s.track_left = r.track_left;
  s.track_right = r.track_right;
  s.stereo = r.stereo;
  s.vergence = r.vergence;
  s.p_SL = r.p_SL;
  s.latencies = r.latencies;
  s.warnings = r.warnings;
  s.estimates = r.estimates;
  if (r.p_SL) {
    const Eigen::Matrix3d R_WB = pair.attitude.valid ? pair.attitude.R_WB : Eigen::Matrix3d::Identity();
    const RigidTransform& X_BS = pair.rig == RigKind::kStereo ? stereo_rig_.X_BS : vergence_rig_.X_BS;
    const Eigen::Vector3d c_W(config_.landmark.position_m[0], config_.landmark.position_m[1], 0.0);
    s.p_WS_estimated = c_W - R_WB * X_BS.rotation() * *r.p_SL;
  }
  if (!r.images_ok) {
    ++state->frames;
    return s;
  }

  const FusionResult f = Fuse(pair.t_ns, {&r}, pair.attitude, &state->fusion);
  s.estimates.push_back(f.fused);
  s.fusion_warning = f.warning;
  s.fusion_sources = f.sources;
  if (!f.warning.empty()) s.warnings.push_back("fusion: " + f.warning);
  s.latencies.push_back({"fusion", f.ms});

  if (pair.rig == RigKind::kStereo) {
    const TrackResult& tl = r.track_left.result;
    const TrackResult& tr = r.track_right.result;
    if (s.stereo && s.stereo->valid) {
      s.landmark_disparity_px = s.stereo->disparity_px;
    } else if (tl.found && tr.found) {
      s.landmark_disparity_px = tl.landmark.centroid_px.x() - tr.landmark.centroid_px.x();
    }
    // The POC surface of the estimator's own landmark windows (for display).
    if (options_.poc_surface && s.stereo && !s.stereo->poc_windows[0].empty()) {
      const auto poc_start = Clock::now();
      const std::array<cv::Rect, 2>& w = s.stereo->poc_windows;
      const PhaseCorrelator poc(w[0].size(), stereo_->options().poc);
      const PocResult pr = poc.Correlate(pair.left(w[0]), pair.right(w[1]), &s.poc_surface);
      s.poc_peak = pr.peak;
      s.latencies.push_back({"POC surface", MsSince(poc_start)});
    }

    // Dense disparity at a reduced size and rate.
    DenseDisparityCache& dense = state->dense;
    if (options_.dense_disparity && (state->frames % options_.dense_every_n_frames == 0 || !dense.has_map ||
                                     dense.method != options_.disparity_method)) {
      const auto start_dense = Clock::now();
      cv::Mat l = pair.left, rr = pair.right;
      if (options_.dense_scale < 1.0) {
        cv::resize(pair.left, l, cv::Size(), options_.dense_scale, options_.dense_scale, cv::INTER_AREA);
        cv::resize(pair.right, rr, cv::Size(), options_.dense_scale, options_.dense_scale, cv::INTER_AREA);
      }
      DisparityMap map;  // fresh buffers: the last map may be on display in another thread
      matcher_->Compute(l, rr, &map);
      if (map.valid && options_.dense_scale < 1.0) {
        // Back to full-size pixels: the size is kept small (the display scales it), the values
        // are divided by the scale (+inf stays +inf).
        map.disparity_px *= 1.0 / options_.dense_scale;
      }
      dense.map = map;
      dense.has_map = true;
      dense.frame = state->frames;
      dense.method = options_.disparity_method;
      dense.ms = MsSince(start_dense);
      s.latencies.push_back({"dense disparity", dense.ms});
    } else if (dense.has_map) {
      s.latencies.push_back({"dense disparity", dense.ms, true});
    }
    if (options_.dense_disparity && dense.has_map) {
      s.disparity = dense.map;
      s.has_disparity = true;
      s.disparity_frame_index = dense.frame;
      s.disparity_method = dense.method;
      if (!dense.map.valid) s.warnings.push_back(std::string("dense disparity: ") + dense.map.reason);
    }
  }
  ++state->frames;
  return s;
}

}  // namespace qs
