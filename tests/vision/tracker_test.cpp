#include "core/vision/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <string>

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

// What the ROI prediction is for (issue 19): a landmark moving 15-40 px a frame, on a line or a
// curve, is found in the ROI around its predicted position frame after frame, never by a
// full-frame reacquisition, and the ROI is centred on where the landmark really is. A tracker
// whose ROI ignores the velocity fails here (its ROI trails the landmark by a whole frame's
// motion) even though the full-frame fallback would still find the landmark every frame.
TEST(LandmarkTracker, AFastLandmarkStaysInItsPredictedRoiFrameAfterFrame) {
  const double radius_px = 8.0;
  const cv::Size size(640, 480);
  auto render = [&](const Eigen::Vector2d& c) {
    cv::Mat image(size, CV_8UC3, cv::Scalar(90, 90, 90));
    const int shift = 4;  // sub-pixel centre: 1/16 px
    cv::circle(image, cv::Point(static_cast<int>(std::lround(c.x() * 16)), static_cast<int>(std::lround(c.y() * 16))),
               static_cast<int>(std::lround(radius_px * 16)), cv::Scalar(30, 30, 200), cv::FILLED, cv::LINE_AA, shift);
    return image;
  };
  struct Motion {
    std::string name;
    int frames;
    std::function<Eigen::Vector2d(int)> at;  // the disk's centre in frame i (px)
    double speed_px;                          // per frame
    double curvature_px;                      // the constant-velocity prediction's own error per frame
  };
  const double kPi = 3.14159265358979323846;
  auto circle = [&](double r, double step_rad, double phase) {
    return [=](int i) {
      const double a = phase + step_rad * i;
      return Eigen::Vector2d(320 + r * std::cos(a), 240 + r * std::sin(a));
    };
  };
  const std::vector<Motion> motions{
      {"straight 15 px", 30, [](int i) { return Eigen::Vector2d(80.3 + 15.0 * i, 240.6); }, 15, 0},
      {"straight 40 px diagonal", 12, [](int i) { return Eigen::Vector2d(80.2 + 32.0 * i, 80.7 + 24.0 * i); }, 40, 0},
      // Second difference of a circle of radius r stepped by a: 2 r (1 - cos a).
      {"circle 30 px", 40, circle(150, 0.2, 0.3), 30, 2 * 150 * (1 - std::cos(0.2))},
      {"circle 40 px, the other way", 30, circle(160, -0.25, kPi), 40, 2 * 160 * (1 - std::cos(0.25))},
  };
  const LandmarkTracker tracker{HsvThresholds{}};
  for (const Motion& m : motions) {
    SCOPED_TRACE(m.name);
    TrackerState state;
    int in_roi = 0, reacquired = 0;
    double worst_prediction_px = 0.0;
    for (int i = 0; i < m.frames; ++i) {
      const Eigen::Vector2d truth = m.at(i);
      if (i > 0) {
        ASSERT_NEAR((truth - m.at(i - 1)).norm(), m.speed_px, 0.05 * m.speed_px);
      }
      const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(i * 1e9 / 30));
      const TrackResult r = tracker.Step(render(truth), t_ns, &state);
      ASSERT_TRUE(r.found) << "frame " << i;
      EXPECT_LT((r.landmark.centroid_px - truth).norm(), 0.3) << "frame " << i;
      EXPECT_EQ(r.state, TrackState::kTracking);
      // Frame 0 has no track and frame 1 no velocity yet: both may search the whole frame.
      if (i < 2) continue;
      ASSERT_FALSE(r.roi.empty()) << "frame " << i;
      // The ROI is whole (never clipped by the image on these paths), so its centre is the
      // prediction, to the pixel its corners were rounded to.
      ASSERT_GT(r.roi.x, 0);
      ASSERT_GT(r.roi.y, 0);
      ASSERT_LT(r.roi.br().x, size.width);
      ASSERT_LT(r.roi.br().y, size.height);
      const Eigen::Vector2d roi_centre(r.roi.x + 0.5 * r.roi.width, r.roi.y + 0.5 * r.roi.height);
      const double prediction_px = (roi_centre - truth).norm();
      worst_prediction_px = std::max(worst_prediction_px, prediction_px);
      EXPECT_LE(prediction_px, m.curvature_px + 1.5) << "frame " << i;
      if (r.used_full_frame) {
        ++reacquired;
      } else {
        ++in_roi;
      }
      EXPECT_TRUE(r.roi.contains(cv::Point(static_cast<int>(truth.x()), static_cast<int>(truth.y()))));
    }
    EXPECT_EQ(reacquired, 0);
    EXPECT_EQ(in_roi, m.frames - 2);
    // Far less than a frame's motion: the ROI follows the landmark, it does not trail it.
    EXPECT_LT(worst_prediction_px, 0.35 * m.speed_px);
  }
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
