#include "core/estimation/stereo_height.h"

#include <gtest/gtest.h>

#include <random>

#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/tracker.h"

namespace qs {
namespace {

struct Fixture {
  Config config;
  Scene scene = Scene::FromConfig(config);
  StereoRig rig = config.MakeStereoRig();
  StereoPairSimulator sim{rig, SensorModel::FromConfig(config.sensor)};
  LandmarkTracker tracker{config.hsv};
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

StereoMeasurement Measure(const StereoHeightEstimator& est, const FramePair& pair) {
  TrackerState sl, sr;
  const TrackResult tl = F().tracker.Step(pair.left, 0, &sl), tr = F().tracker.Step(pair.right, 0, &sr);
  return est.Estimate(pair.left, pair.right, tl.found, tl.landmark, tr.found, tr.landmark, pair.truth->X_WB.rotation());
}

TEST(StereoHeight, RenderedPairsGiveTheHeightWithinItsSigmaAndTheTargets) {
  const StereoHeightEstimator est(F().rig);
  const StereoHeightEstimator whole(F().rig, [] {
    StereoHeightOptions o;
    o.subpixel = false;
    return o;
  }());
  std::mt19937 rng(2);
  std::normal_distribution<double> att(0.0, 0.03);
  for (double h : {0.5, 1.65, 3.0, 4.5}) {
    double worst = 0, worst_whole = 0;
    for (int k = 0; k < 4; ++k) {
      const RigidTransform X_WB = BodyPoseForRigHeight(F().rig.X_BS, 0.02 * k, -0.01 * k, h, att(rng), att(rng), 0.4 * k);
      const FramePair pair = F().sim.Render(F().scene, X_WB, 0, static_cast<std::uint64_t>(h * 1000 + k));
      const StereoMeasurement m = Measure(est, pair);
      ASSERT_TRUE(m.valid) << m.reason;
      const double e = m.height_m - pair.truth->height_m;
      EXPECT_LT(std::abs(e), 4 * m.sigma_height_m + 1e-4) << "h " << h;
      EXPECT_NEAR(m.disparity_px, pair.truth->disparity_px, 0.1) << "h " << h;
      EXPECT_GT(m.sigma_height_m, 0.0);
      worst = std::max(worst, std::abs(e));
      const StereoMeasurement w = Measure(whole, pair);
      ASSERT_TRUE(w.valid) << w.reason;
      worst_whole = std::max(worst_whole, std::abs(w.height_m - pair.truth->height_m));
    }
    // The targets: 5 mm at 1.65 m, 20 mm at 4.5 m (as RMSE; here the worst of 4 frames).
    EXPECT_LT(worst, h < 2 ? 0.005 : 0.02) << "h " << h;
    if (h > 1) {
      EXPECT_GT(worst_whole, worst) << "whole-pixel matching should be worse at " << h << " m";
    }
  }
}

TEST(StereoHeight, InvalidWithAReasonNeverNaN) {
  const StereoHeightEstimator est(F().rig);
  const RigidTransform X_WB = BodyPoseForRigHeight(F().rig.X_BS, 0, 0, 1.65, 0, 0, 0);
  const FramePair pair = F().sim.Render(F().scene, X_WB, 0, 7);
  TrackerState sl, sr;
  const TrackResult tl = F().tracker.Step(pair.left, 0, &sl), tr = F().tracker.Step(pair.right, 0, &sr);
  ASSERT_TRUE(tl.found && tr.found);
  const Eigen::Matrix3d R = X_WB.rotation();
  auto expect_invalid = [](const StereoMeasurement& m, const std::string& words) {
    EXPECT_FALSE(m.valid);
    EXPECT_NE(m.reason.find(words), std::string::npos) << m.reason;
    EXPECT_TRUE(std::isfinite(m.height_m) && std::isfinite(m.sigma_height_m) && std::isfinite(m.disparity_px));
    const HeightEstimate e = m.ToHeightEstimate(5);
    EXPECT_FALSE(e.valid);
    EXPECT_EQ(e.h_m, 0.0);
    EXPECT_FALSE(e.reason.empty());
  };
  expect_invalid(est.Estimate(pair.left, pair.right, true, tl.landmark, false, tr.landmark, R), "right");
  expect_invalid(est.Estimate(pair.left, pair.right, false, tl.landmark, true, tr.landmark, R), "left");
  // Swapped images: the disparity comes out negative.
  expect_invalid(est.Estimate(pair.right, pair.left, true, tr.landmark, true, tl.landmark, R), "disparity");
  LandmarkMeasurement off = tr.landmark;
  off.centroid_px.y() += 15;
  expect_invalid(est.Estimate(pair.left, pair.right, true, tl.landmark, true, off, R), "epipolar");
  expect_invalid(est.Estimate(pair.left, cv::Mat(100, 100, CV_8UC3), true, tl.landmark, true, tr.landmark, R), "same size");
  // A flat right image: POC has nothing to correlate, the centroids still give the height.
  const StereoMeasurement flat = est.Estimate(pair.left, cv::Mat(pair.left.size(), CV_8UC3, cv::Scalar(90, 90, 90)), true,
                                              tl.landmark, true, tr.landmark, R);
  EXPECT_TRUE(flat.valid);
  EXPECT_FALSE(flat.used_poc);
  EXPECT_NE(flat.poc_note.find("POC not used"), std::string::npos);
  const StereoMeasurement ok = est.Estimate(pair.left, pair.right, true, tl.landmark, true, tr.landmark, R);
  ASSERT_TRUE(ok.valid);
  EXPECT_TRUE(ok.used_poc);
  const HeightEstimate e = ok.ToHeightEstimate(42);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(e.t_ns, 42);
  EXPECT_STREQ(HeightSourceName(e.source), "stereo");
  EXPECT_NEAR(e.h_m, 1.65, 0.005);
}

}  // namespace
}  // namespace qs
