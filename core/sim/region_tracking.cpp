#include "core/sim/region_tracking.h"

#include <cmath>

namespace qs {

PairTracks TrackRenderedRegions(const LandmarkTracker& tracker, std::int64_t t_ns, FramePair* pair,
                                std::array<cv::Rect, 2>* rendered, TrackerState* left, TrackerState* right,
                                const std::function<void(int, cv::Mat*)>& render_whole) {
  PairTracks out;
  for (int i = 0; i < 2; ++i) {
    cv::Mat* image = i == 0 ? &pair->left : &pair->right;
    TrackerState* state = i == 0 ? left : right;
    TrackResult& track = i == 0 ? out.left : out.right;
    const TrackerState before = *state;
    track = tracker.Step(*image, t_ns, state);
    cv::Rect& region = (*rendered)[static_cast<std::size_t>(i)];
    if (track.used_full_frame && !region.empty()) {
      render_whole(i, image);
      region = cv::Rect();
      *state = before;
      track = tracker.Step(*image, t_ns, state);
    }
  }
  return out;
}

bool RegionHolds(const cv::Rect& rendered, const cv::Rect& read, cv::Size frame) {
  if (rendered.empty()) return true;
  const cv::Rect r = read & cv::Rect(0, 0, frame.width, frame.height);
  return (r & rendered) == r;
}

namespace {

// What a stereo camera's tracker and POC window will read, from the tracker's state.
cv::Rect StereoReadRegion(const LandmarkTracker& tracker, const TrackerState& s, std::int64_t t_ns, cv::Size size,
                          double window_radii) {
  const cv::Rect roi = tracker.PredictedRoi(s, t_ns, size);
  if (roi.empty()) return roi;
  // The POC window is a power of two >= window_radii radii in [32, 256], centred on the
  // landmark; allow for a radius 5 % larger and a centre a quarter radius off the prediction.
  // (A window that still leaves the region has its camera rendered whole: RenderTrackStereo.)
  const double r = s.last_radius_px;
  int n = 32;
  while (n < window_radii * 1.05 * r && n < 256) n *= 2;
  const double half = 0.5 * n + 0.25 * r + 2;
  const cv::Point2d c(roi.x + 0.5 * roi.width, roi.y + 0.5 * roi.height);
  const cv::Rect window(static_cast<int>(std::floor(c.x - half)), static_cast<int>(std::floor(c.y - half)),
                        static_cast<int>(std::ceil(2 * half)) + 1, static_cast<int>(std::ceil(2 * half)) + 1);
  return (roi | window) & cv::Rect(0, 0, size.width, size.height);
}

}  // namespace

StereoFrame RenderTrackStereo(const StereoPairSimulator& sim, const Scene& scene, const RigidTransform& X_WB,
                              std::int64_t t_ns, std::uint64_t seed, const LandmarkTracker& tracker,
                              const StereoHeightEstimator& stereo, TrackerState* left, TrackerState* right,
                              bool regions) {
  const cv::Size size(sim.rig().camera.width_px, sim.rig().camera.height_px);
  std::array<cv::Rect, 2> rendered{};
  if (regions) {
    const double radii = stereo.options().window_radii;
    rendered = {StereoReadRegion(tracker, *left, t_ns, size, radii), StereoReadRegion(tracker, *right, t_ns, size, radii)};
  }
  StereoFrame f;
  f.pair = sim.Render(scene, X_WB, t_ns, seed, nullptr, rendered);
  auto render_whole = [&](int camera, cv::Mat* image) { sim.RenderWhole(scene, f.pair, seed, camera, image); };
  f.tracks = TrackRenderedRegions(tracker, t_ns, &f.pair, &rendered, left, right, render_whole);
  const TrackResult &tl = f.tracks.left, &tr = f.tracks.right;
  if (tl.found && tr.found) {
    const std::array<cv::Rect, 2> windows = stereo.PocWindows(tl.landmark, tr.landmark, X_WB.rotation());
    for (int i = 0; i < 2; ++i) {
      cv::Rect& reg = rendered[static_cast<std::size_t>(i)];
      if (!RegionHolds(reg, windows[static_cast<std::size_t>(i)], size)) {
        render_whole(i, i == 0 ? &f.pair.left : &f.pair.right);
        reg = cv::Rect();
      }
    }
  }
  f.measurement = stereo.Estimate(f.pair.left, f.pair.right, tl.found, tl.landmark, tr.found, tr.landmark, X_WB.rotation());
  return f;
}

}  // namespace qs
