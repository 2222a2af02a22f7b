// LandmarkTracker: finds the landmark in each frame of one camera and follows it.
//
// Each Step predicts where the landmark will be from its last position and image velocity,
// segments only a region of interest around the prediction (the landmark's box grown by
// roi_growth radii plus a margin), and falls back to the whole frame when the ROI holds no
// landmark. States: kSearching until the first detection; kTracking while found (and for up to
// lost_after_misses - 1 consecutive misses, coasting on the prediction); kLost after that many
// misses; a detection in any state returns to kTracking (re-acquisition).
//
// State lives in TrackerState, owned by the caller (one per camera), so replay and tests drive
// the same pure step. Pixel units, image coordinates; t_ns in nanoseconds.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/vision/blobs.h"
#include "core/vision/motion_vector.h"
#include "core/vision/segmenter.h"

namespace qs {

enum class TrackState { kSearching, kTracking, kLost };
const char* TrackStateName(TrackState s);  // "searching" | "tracking" | "lost"

struct TrackerParams {
  int lost_after_misses = 5;
  double roi_growth = 1.5;   // ROI = landmark box grown by this many radii on each side...
  int roi_margin_px = 8;     // ...plus this margin, plus the predicted motion
  LandmarkCriteria criteria;
  bool subpixel = true;      // refine with MeasureLandmark
};

struct TrackerState {
  TrackState state = TrackState::kSearching;
  int misses = 0;
  bool has_track = false;  // last_* are valid
  Eigen::Vector2d last_centroid_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_px_s = Eigen::Vector2d::Zero();
  double last_radius_px = 0.0;
  std::int64_t last_t_ns = 0;
};

struct TrackResult {
  bool found = false;
  TrackState state = TrackState::kSearching;
  LandmarkMeasurement landmark;   // valid when found
  Blob blob;                      // the binary blob it came from
  cv::Rect roi;                   // the region searched first (empty: whole frame)
  bool used_full_frame = false;   // the ROI missed (or there was none) and the frame was searched
  MotionVector motion;            // since the previous detection (zero on the first)
};

class LandmarkTracker {
 public:
  LandmarkTracker(const HsvThresholds& thresholds, const TrackerParams& params = {});

  // expected_radius_px > 0 overrides the criteria's prior (e.g. from the height estimate).
  // Throws std::invalid_argument for an empty or non-BGR image.
  TrackResult Step(const cv::Mat& bgr, std::int64_t t_ns, TrackerState* state, double expected_radius_px = 0.0) const;
  // The ROI Step will search first in an image of `size` at t_ns from this state; empty when it
  // will search the whole frame. When Step finds the landmark there (used_full_frame false), the
  // ROI holds every pixel it read: MeasureLandmark stays inside the segmented region. So an
  // image rendered only within it gives the same TrackResult as the whole frame.
  cv::Rect PredictedRoi(const TrackerState& state, std::int64_t t_ns, cv::Size size) const;

  const HsvSegmenter& segmenter() const { return segmenter_; }
  const TrackerParams& params() const { return params_; }

 private:
  bool Detect(const cv::Mat& bgr, const cv::Rect& roi, const LandmarkCriteria& criteria, TrackResult* out) const;

  HsvSegmenter segmenter_;
  TrackerParams params_;
};

}  // namespace qs
