// Tracking a pair rendered only where its trackers read. The simulated loops (World, the heads
// of VergenceHeadsLoop) render each camera within its tracker's predicted ROI
// (LandmarkTracker::PredictedRoi) instead of the whole frame, which is most of a frame's cost.
// TrackRenderedRegions then steps both trackers; a tracker that had to search beyond its ROI
// (used_full_frame while it had one) gets its camera's whole frame from render_whole and steps
// again from the state it had. Because a region holds the whole frame's bytes
// (CameraRenderer::Render), the tracks equal whole-frame tracking exactly; world_test checks a
// whole flight both ways.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>

#include "core/estimation/stereo_height.h"
#include "core/sim/frame_pair.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/tracker.h"

namespace qs {

struct PairTracks {
  TrackResult left, right;
};

// rendered[i]: the region camera i was rendered in (empty: its whole frame). render_whole(i, image)
// renders camera i's whole frame into image; afterwards rendered[i] is empty.
PairTracks TrackRenderedRegions(const LandmarkTracker& tracker, std::int64_t t_ns, FramePair* pair,
                                std::array<cv::Rect, 2>* rendered, TrackerState* left, TrackerState* right,
                                const std::function<void(int, cv::Mat*)>& render_whole);

// Whether the pixels a consumer reads (`read`, clipped to the frame) were rendered.
bool RegionHolds(const cv::Rect& rendered, const cv::Rect& read, cv::Size frame);

// One stereo frame of a simulated loop: rendered within what the trackers and the POC windows
// will read (predicted from the trackers' states: the ROI, grown to hold a POC window centred
// near the prediction), tracked, and estimated; a camera whose POC window turns out to leave its
// region is rendered whole before the estimate. regions = false renders whole frames. The
// result equals whole-frame rendering exactly.
struct StereoFrame {
  FramePair pair;
  PairTracks tracks;
  StereoMeasurement measurement;
};
StereoFrame RenderTrackStereo(const StereoPairSimulator& sim, const Scene& scene, const RigidTransform& X_WB,
                              std::int64_t t_ns, std::uint64_t seed, const LandmarkTracker& tracker,
                              const StereoHeightEstimator& stereo, TrackerState* left, TrackerState* right,
                              bool regions);

}  // namespace qs
