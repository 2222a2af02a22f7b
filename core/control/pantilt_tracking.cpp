#include "core/control/pantilt_tracking.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace qs {

const char* HeadTrackingStatusName(HeadTrackingStatus s) {
  switch (s) {
    case HeadTrackingStatus::kSearching: return "searching";
    case HeadTrackingStatus::kTracking: return "tracking";
    case HeadTrackingStatus::kSettled: return "settled";
    case HeadTrackingStatus::kLost: return "lost";
  }
  return "?";
}

void PanTiltTrackingParams::Validate() const {
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok) throw std::invalid_argument(std::string("pan-tilt tracking: ") + field + ": expected " + expected);
  };
  require(std::isfinite(gain) && gain > 0 && gain < 2, "gain", "a value in (0, 2)");
  require(std::isfinite(feedforward_frames) && feedforward_frames >= 0, "feedforward_frames", "a value >= 0");
  require(std::isfinite(rate_filter_alpha) && rate_filter_alpha > 0 && rate_filter_alpha <= 1, "rate_filter_alpha",
          "a value in (0, 1]");
  require(max_rate_rad_s > 0, "max_rate_rad_s", "a value > 0 (rad/s)");
  require(std::isfinite(dead_band_px) && dead_band_px >= 0, "dead_band_px", "a value >= 0 (px)");
  require(std::isfinite(settle_px) && settle_px > 0, "settle_px", "a value > 0 (px)");
  require(settle_frames >= 1, "settle_frames", "an integer >= 1");
  require(lost_after_frames >= 1, "lost_after_frames", "an integer >= 1");
  require(std::isfinite(moving_px_per_frame) && moving_px_per_frame >= 0, "moving_px_per_frame", "a value >= 0 (px)");
  require(std::isfinite(windup_margin_rad) && windup_margin_rad > 0, "windup_margin_rad", "a value > 0 (rad)");
  require(std::isfinite(assumed_range_m) && assumed_range_m > 0, "assumed_range_m", "a value > 0 (m)");
}

PanTiltTrackingOutput StepPanTiltTracking(PanTiltTrackingState* state, const PanTiltHead& head, const PinholeCamera& camera,
                                          bool found, const Eigen::Vector2d& centroid_px, const JointAngles& measured,
                                          double dt_s, const PanTiltTrackingParams& p) {
  PanTiltTrackingState& s = *state;
  PanTiltTrackingOutput out;
  const bool inputs_ok = centroid_px.allFinite() && std::isfinite(measured.pan_rad) &&
                         std::isfinite(measured.tilt_rad) && dt_s > 0 && std::isfinite(dt_s);
  std::optional<JointAngles> desired;
  if (found && inputs_ok) {
    const auto ray_C = camera.PixelRay(centroid_px);
    if (ray_C) {
      const RigidTransform X_SC = head.X_SC(measured);
      desired = head.FixationAngles(X_SC.translation() + p.assumed_range_m * (X_SC.rotation() * *ray_C));
    }
  }
  if (!desired) {
    ++s.missed_frames;
    s.settled_frames = 0;
    if (s.status != HeadTrackingStatus::kSearching)
      s.status = s.missed_frames >= p.lost_after_frames ? HeadTrackingStatus::kLost : HeadTrackingStatus::kTracking;
    if (s.status == HeadTrackingStatus::kLost) s.has_target = false;
    out.command = s.command;
    out.status = s.status;
    return out;
  }
  const Eigen::Vector2d e(desired->pan_rad - measured.pan_rad, desired->tilt_rad - measured.tilt_rad);
  const Eigen::Vector2d principal(camera.intrinsics().cx_px, camera.intrinsics().cy_px);
  out.error_px = (centroid_px - principal).norm();
  if (s.has_target) {
    out.motion = ComputeMotionVector(s.last_centroid_px, centroid_px);
    const Eigen::Vector2d rate((desired->pan_rad - s.last_desired.pan_rad) / dt_s,
                               (desired->tilt_rad - s.last_desired.tilt_rad) / dt_s);
    s.target_rate_rad_s += p.rate_filter_alpha * (rate - s.target_rate_rad_s);
  } else {
    s.target_rate_rad_s.setZero();
  }
  // Feedforward only for a landmark that really moves: below moving_px_per_frame the rate
  // estimate is mostly encoder quantisation and backlash, and leading it makes the head hunt.
  const double image_rate_px = s.target_rate_rad_s.norm() * dt_s * camera.intrinsics().fx_px;
  const bool moving = image_rate_px > p.moving_px_per_frame;
  const Eigen::Vector2d lead = moving ? Eigen::Vector2d(p.feedforward_frames * dt_s * s.target_rate_rad_s)
                                      : Eigen::Vector2d::Zero();
  Eigen::Vector2d delta = Eigen::Vector2d::Zero();
  if (!(out.error_px < p.dead_band_px && !moving)) delta = p.gain * e + lead;
  const double max_step = p.max_rate_rad_s * dt_s;
  const Eigen::Vector2d desired_v(desired->pan_rad, desired->tilt_rad);
  const Eigen::Vector2d command_v(s.command.pan_rad, s.command.tilt_rad);
  Eigen::Vector2d next = command_v;
  for (int i = 0; i < 2; ++i) {
    next[i] = command_v[i] + std::clamp(delta[i], -max_step, max_step);
    // Anti-windup: never command past where the landmark is (plus what the integrator needs
    // to work through quantisation and backlash) while the servo is still catching up.
    const double target = desired_v[i] + lead[i];
    next[i] = std::clamp(next[i], target - p.windup_margin_rad, target + p.windup_margin_rad);
  }
  if (next.allFinite()) {
    s.command.pan_rad = next.x();
    s.command.tilt_rad = next.y();
  }
  s.has_target = true;
  s.last_desired = *desired;
  s.last_centroid_px = centroid_px;
  s.missed_frames = 0;
  s.settled_frames = out.error_px < p.settle_px ? s.settled_frames + 1 : 0;
  s.status = s.settled_frames >= p.settle_frames ? HeadTrackingStatus::kSettled : HeadTrackingStatus::kTracking;
  out.command = s.command;
  out.status = s.status;
  return out;
}

}  // namespace qs
