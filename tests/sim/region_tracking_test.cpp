#include "core/sim/region_tracking.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/config/config.h"

namespace qs {
namespace {

// Once the trackers hold the landmark, a stereo frame is rendered only around it (the rest of
// the image stays black), and its tracks and estimate equal those of the whole frame.
TEST(RegionTracking, RendersOnlyAroundTheLandmarkAndGivesTheWholeFramesEstimate) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const StereoRig rig = config.MakeStereoRig();
  const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
  const LandmarkTracker tracker(config.hsv);
  StereoHeightOptions so;
  so.landmark_radius_m = config.landmark.radius_m;
  const StereoHeightEstimator stereo(rig, so);
  TrackerState sl, sr;
  for (int k = 0; k < 4; ++k) {
    const std::int64_t t_ns = k * 33'333'333;
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.01 * k, -0.005 * k, 1.5 + 0.01 * k, 0.01, -0.01, 0.1 * k);
    TrackerState wl = sl, wr = sr;
    const StereoFrame part = RenderTrackStereo(sim, scene, X_WB, t_ns, 100 + k, tracker, stereo, &sl, &sr, true);
    const StereoFrame whole = RenderTrackStereo(sim, scene, X_WB, t_ns, 100 + k, tracker, stereo, &wl, &wr, false);
    ASSERT_TRUE(part.measurement.valid) << part.measurement.reason;
    EXPECT_EQ(part.measurement.height_m, whole.measurement.height_m);
    EXPECT_EQ(part.measurement.sigma_height_m, whole.measurement.sigma_height_m);
    EXPECT_EQ(part.tracks.left.landmark.centroid_px, whole.tracks.left.landmark.centroid_px);
    EXPECT_EQ(part.tracks.right.landmark.centroid_px, whole.tracks.right.landmark.centroid_px);
    EXPECT_EQ(sl.last_centroid_px, wl.last_centroid_px);
    cv::Mat grey;
    cv::cvtColor(part.pair.left, grey, cv::COLOR_BGR2GRAY);
    const double drawn = static_cast<double>(cv::countNonZero(grey)) / static_cast<double>(grey.total());
    if (k == 0) {
      EXPECT_GT(drawn, 0.99);  // no track yet: the whole frame
    } else {
      EXPECT_LT(drawn, 0.3) << "frame " << k;  // the ROI and the POC window only
      EXPECT_EQ(cv::countNonZero(grey(cv::Rect(0, 0, 64, 64))), 0);
      EXPECT_TRUE(part.tracks.left.roi.contains(cv::Point(static_cast<int>(part.tracks.left.landmark.centroid_px.x()),
                                                          static_cast<int>(part.tracks.left.landmark.centroid_px.y()))));
    }
  }
}

TEST(RegionTracking, RegionHoldsOnlyWhatWasRendered) {
  const cv::Size frame(640, 480);
  EXPECT_TRUE(RegionHolds(cv::Rect(), cv::Rect(10, 10, 50, 50), frame));  // a whole frame holds anything
  EXPECT_TRUE(RegionHolds(cv::Rect(0, 0, 100, 100), cv::Rect(10, 10, 50, 50), frame));
  EXPECT_FALSE(RegionHolds(cv::Rect(0, 0, 100, 100), cv::Rect(60, 10, 50, 50), frame));
  // Only the part inside the image is read.
  EXPECT_TRUE(RegionHolds(cv::Rect(600, 440, 40, 40), cv::Rect(610, 450, 100, 100), frame));
}

}  // namespace
}  // namespace qs
