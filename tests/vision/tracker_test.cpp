#include "core/vision/tracker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry/rigs.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/renderer.h"
#include "core/geometry/disk_image.h"

namespace qs {
namespace {

TEST(MotionVector, IsThePapersEquationsOneToThree) {
  const MotionVector m = ComputeMotionVector({10, 20}, {13, 16});
  EXPECT_DOUBLE_EQ(m.vx_px, 3);
  EXPECT_DOUBLE_EQ(m.vy_px, -4);
  EXPECT_DOUBLE_EQ(m.magnitude_px, 5);
  EXPECT_NEAR(m.theta_rad, std::atan2(-4.0, 3.0), 1e-15);
  EXPECT_NEAR(m.pan_px, 3, 1e-12);
  EXPECT_NEAR(m.tilt_px, -4, 1e-12);
  const MotionVector still = ComputeMotionVector({1, 1}, {1, 1});
  EXPECT_EQ(still.magnitude_px, 0.0);
  EXPECT_EQ(still.theta_rad, 0.0);
}

// The craft flies forward until the landmark leaves the image, then comes back.
TEST(LandmarkTracker, LosesTheLandmarkWhenItLeavesAndReacquiresItWhenItReturns) {
  const Config config;
  Scene scene = Scene::FromConfig(config);
  const CameraRenderer renderer(config.camera.ToIntrinsics());
  const RigidTransform X_BS = config.MakeStereoRig().X_BS;
  const LandmarkTracker tracker(config.hsv);
  TrackerState state;
  SensorModel sensor = SensorModel::FromConfig(config.sensor);

  const int n = 60;
  bool was_lost = false, reacquired = false;
  int visible = 0, visible_roi = 0, misses_while_out = 0;
  TrackState last = TrackState::kSearching;
  for (int i = 0; i < n; ++i) {
    const double phase = i < n / 2 ? i / (n / 2.0) : (n - i) / (n / 2.0);  // 0 -> 1 -> 0
    const double x = 1.1 * phase;
    const RigidTransform X_WB = BodyPoseForRigHeight(X_BS, x, 0.02, 1.0, 0.0, 0.0, 0.0);
    const RigidTransform X_WC = X_WB * X_BS;
    cv::Mat image;
    renderer.Render(scene, X_WC, sensor, static_cast<std::uint64_t>(i), &image);
    const std::int64_t t_ns = static_cast<std::int64_t>(i * 1e9 / 30);
    const TrackResult r = tracker.Step(image, t_ns, &state);
    const DiskImage truth = ImageOfDisk(renderer.camera(), X_WC, Eigen::Vector3d::Zero(), 0.1);
    const bool fully_in = truth.in_image;
    const double r_out = truth.radius_px + 2;  // the whole disk beyond one border
    const bool fully_out = !truth.valid || truth.center_px.y() < -r_out || truth.center_px.y() > 480 + r_out ||
                           truth.center_px.x() < -r_out || truth.center_px.x() > 640 + r_out;
    if (i == 0) {
      EXPECT_TRUE(r.found);
      EXPECT_TRUE(r.used_full_frame);
    }
    if (fully_in) {
      EXPECT_TRUE(r.found) << "frame " << i;
      if (r.found) {
        EXPECT_LT((r.landmark.centroid_px - truth.centroid_px).norm(), 0.2) << "frame " << i;
      }
      ++visible;
      if (i > 0 && !r.used_full_frame) ++visible_roi;
      if (was_lost && r.found) reacquired = true;
    }
    if (fully_out) {
      EXPECT_FALSE(r.found) << "frame " << i;
      ++misses_while_out;
    }
    if (r.state == TrackState::kLost) was_lost = true;
    if (last == TrackState::kLost && r.found) {
      EXPECT_EQ(r.state, TrackState::kTracking);
    }
    last = r.state;
  }
  EXPECT_GE(misses_while_out, tracker.params().lost_after_misses);  // out long enough to be declared lost
  EXPECT_TRUE(was_lost);
  EXPECT_TRUE(reacquired);
  EXPECT_EQ(state.state, TrackState::kTracking);
  // While the landmark stays in view, the ROI around the prediction is enough.
  EXPECT_GE(visible_roi, (visible - 3) * 8 / 10);
}

TEST(LandmarkTracker, SearchesUntilFoundAndRejectsBadInput) {
  const LandmarkTracker tracker{HsvThresholds{}};
  TrackerState state;
  cv::Mat grey(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  const TrackResult r = tracker.Step(grey, 0, &state);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.state, TrackState::kSearching);  // never found: searching, not lost
  EXPECT_STREQ(TrackStateName(r.state), "searching");
  EXPECT_THROW(tracker.Step(cv::Mat(), 0, &state), std::invalid_argument);
  EXPECT_THROW(tracker.Step(cv::Mat(10, 10, CV_8UC1), 0, &state), std::invalid_argument);
  TrackerParams bad;
  bad.lost_after_misses = 0;
  EXPECT_THROW(LandmarkTracker(HsvThresholds{}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace qs
