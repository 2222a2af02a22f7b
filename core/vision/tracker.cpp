#include "core/vision/tracker.h"

#include <cmath>
#include <stdexcept>

namespace qs {

const char* TrackStateName(TrackState s) {
  switch (s) {
    case TrackState::kSearching: return "searching";
    case TrackState::kTracking: return "tracking";
    case TrackState::kLost: return "lost";
  }
  return "unknown";
}

LandmarkTracker::LandmarkTracker(const HsvThresholds& thresholds, const TrackerParams& params)
    : segmenter_(thresholds), params_(params) {
  if (params_.lost_after_misses < 1) throw std::invalid_argument("tracker.lost_after_misses: expected >= 1");
  if (!(params_.roi_growth >= 0) || params_.roi_margin_px < 0) {
    throw std::invalid_argument("tracker.roi_growth/roi_margin_px: expected values >= 0");
  }
}

bool LandmarkTracker::Detect(const cv::Mat& bgr, const cv::Rect& roi, const LandmarkCriteria& criteria,
                             TrackResult* out) const {
  cv::Mat mask;
  const cv::Rect used = segmenter_.Segment(bgr, &mask, nullptr, roi);
  const std::vector<Blob> blobs = FindBlobs(mask, used.tl(), criteria.min_area_px);
  const auto best = SelectLandmark(blobs, criteria);
  if (!best) return false;
  // A landmark cut by the ROI's border is measured again on the whole frame.
  const cv::Rect inner(used.x + 1, used.y + 1, used.width - 2, used.height - 2);
  if (used != cv::Rect(0, 0, bgr.cols, bgr.rows) && (best->bbox & inner) != best->bbox) return false;
  out->blob = *best;
  if (params_.subpixel) {
    out->landmark = MeasureLandmark(bgr, mask, used.tl(), *best);
  } else {
    out->landmark.centroid_px = best->centroid_px;
    out->landmark.area_px2 = best->area_px;
    out->landmark.radius_px = best->radius_px;
    out->landmark.sigma_px = Eigen::Vector2d::Constant(0.5 / std::sqrt(static_cast<double>(best->area_px)));
  }
  return true;
}

cv::Rect LandmarkTracker::PredictedRoi(const TrackerState& s, std::int64_t t_ns, cv::Size size) const {
  if (!s.has_track || s.state != TrackState::kTracking) return {};
  const double dt = std::max(0.0, static_cast<double>(t_ns - s.last_t_ns) * 1e-9);
  const Eigen::Vector2d predicted = s.last_centroid_px + s.velocity_px_s * dt;
  const double half = s.last_radius_px * (1.0 + params_.roi_growth) + params_.roi_margin_px +
                      0.5 * (s.velocity_px_s * dt).norm();
  if (!std::isfinite(predicted.x()) || !std::isfinite(predicted.y()) || !std::isfinite(half) ||
      std::abs(predicted.x()) > 1e6 || std::abs(predicted.y()) > 1e6 || half > 1e6) {
    return {};
  }
  const int x0 = static_cast<int>(std::floor(predicted.x() - half)), y0 = static_cast<int>(std::floor(predicted.y() - half));
  const int side = static_cast<int>(std::ceil(2 * half)) + 1;
  return cv::Rect(x0, y0, side, side) & cv::Rect(0, 0, size.width, size.height);
}

TrackResult LandmarkTracker::Step(const cv::Mat& bgr, std::int64_t t_ns, TrackerState* s, double expected_radius_px) const {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("LandmarkTracker::Step: expected a non-empty 8-bit BGR image (CV_8UC3)");
  }
  TrackResult r;
  LandmarkCriteria criteria = params_.criteria;
  if (expected_radius_px > 0) criteria.expected_radius_px = expected_radius_px;
  const double dt = s->has_track ? std::max(0.0, static_cast<double>(t_ns - s->last_t_ns) * 1e-9) : 0.0;

  bool found = false;
  r.roi = PredictedRoi(*s, t_ns, bgr.size());
  if (!r.roi.empty()) found = Detect(bgr, r.roi, criteria, &r);
  if (!found) {
    r.used_full_frame = true;
    found = Detect(bgr, cv::Rect(), criteria, &r);
  }

  r.found = found;
  if (found) {
    if (s->has_track) {
      r.motion = ComputeMotionVector(s->last_centroid_px, r.landmark.centroid_px);
      // Velocity from consecutive detections only (after misses the gap is too long to trust).
      s->velocity_px_s = (s->misses == 0 && dt > 0) ? Eigen::Vector2d(r.motion.vx_px / dt, r.motion.vy_px / dt)
                                                     : Eigen::Vector2d::Zero();
    }
    s->has_track = true;
    s->last_centroid_px = r.landmark.centroid_px;
    s->last_radius_px = r.landmark.radius_px;
    s->last_t_ns = t_ns;
    s->misses = 0;
    s->state = TrackState::kTracking;
  } else if (s->state != TrackState::kSearching) {
    ++s->misses;
    if (s->misses >= params_.lost_after_misses) s->state = TrackState::kLost;
  }
  r.state = s->state;
  return r;
}

}  // namespace qs
