#include "core/estimation/monocular.h"

#include <gtest/gtest.h>

#include <random>

#include "core/geometry/rotation.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/geometry/disk_image.h"
#include "core/vision/tracker.h"

namespace qs {
namespace {

TEST(MonocularHeight, ExactDiskImagesGiveTheHeightInObliqueViews) {
  const Config config;
  const StereoRig rig = config.MakeStereoRig();
  const PinholeCamera cam(rig.camera);
  const MonocularHeightEstimator est(rig.camera);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 40; ++k) {
    const double h = 0.8 + 1.8 * (1 + u(rng));
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.1 * h * u(rng), 0.1 * h * u(rng), h, 0.12 * u(rng),
                                                     0.12 * u(rng), 3 * u(rng));
    const RigidTransform X_WS = X_WB * rig.X_BS;
    const RigidTransform X_WC = X_WS * rig.X_SCl();
    const DiskImage d = ImageOfDisk(cam, X_WC, Eigen::Vector3d::Zero(), 0.10);
    ASSERT_TRUE(d.in_image) << k;
    LandmarkMeasurement l;
    l.centroid_px = d.centroid_px;
    l.area_px2 = d.area_px2;
    l.radius_px = d.radius_px;
    const MonocularMeasurement m = est.Estimate(true, l, rig.X_SCl(), X_WS.rotation());
    ASSERT_TRUE(m.valid) << m.reason;
    EXPECT_NEAR(m.height_m, h, 2e-6 * h) << k;
    EXPECT_NEAR(m.range_m, X_WC.translation().norm(), 2e-6 * h);
    EXPECT_GT(m.sigma_height_m, 0.0);
  }
}

TEST(MonocularHeight, RenderedPairsGiveTheHeightWithinTheirSigma) {
  Config config;
  const Scene scene = Scene::FromConfig(config);
  const StereoRig rig = config.MakeStereoRig();
  const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
  const LandmarkTracker tracker(config.hsv);
  const MonocularHeightEstimator est(rig.camera);
  for (double h : {0.5, 1.65, 3.0, 4.5}) {
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.02, 0.01, h, 0.02, -0.01, 0.5);
    const FramePair pair = sim.Render(scene, X_WB, 0, static_cast<std::uint64_t>(h * 10));
    TrackerState sl, sr;
    const TrackResult tl = tracker.Step(pair.left, 0, &sl), tr = tracker.Step(pair.right, 0, &sr);
    const Eigen::Matrix3d R_WS = X_WB.rotation() * rig.X_BS.rotation();
    const MonocularMeasurement m = MonocularHeightEstimator::Combine(est.Estimate(tl.found, tl.landmark, rig.X_SCl(), R_WS),
                                                                     est.Estimate(tr.found, tr.landmark, rig.X_SCr(), R_WS));
    ASSERT_TRUE(m.valid) << m.reason;
    EXPECT_LT(std::abs(m.height_m - h), 4 * m.sigma_height_m) << "h " << h << " sigma " << m.sigma_height_m;
    EXPECT_LT(m.sigma_height_m, 0.01 * h) << "h " << h;  // about 1 % or better
  }
}

TEST(MonocularHeight, TooSmallClippedOrMissingIsInvalid) {
  const Config config;
  const StereoRig rig = config.MakeStereoRig();
  const MonocularHeightEstimator est(rig.camera);
  LandmarkMeasurement l;
  l.centroid_px = {320, 240};
  l.radius_px = 2;
  l.area_px2 = M_PI * 4;
  EXPECT_FALSE(est.Estimate(true, l, rig.X_SCl(), Eigen::Matrix3d::Identity()).valid);
  l.radius_px = 20;
  l.area_px2 = M_PI * 400;
  l.centroid_px = {5, 240};
  const MonocularMeasurement border = est.Estimate(true, l, rig.X_SCl(), Eigen::Matrix3d::Identity());
  EXPECT_FALSE(border.valid);
  EXPECT_NE(border.reason.find("border"), std::string::npos);
  const MonocularMeasurement none = est.Estimate(false, l, rig.X_SCl(), Eigen::Matrix3d::Identity());
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.ToHeightEstimate(1).source, HeightSource::kMonocular);
  MonocularHeightOptions bad;
  bad.landmark_radius_m = -1;
  EXPECT_THROW(MonocularHeightEstimator(rig.camera, bad), std::invalid_argument);
}

}  // namespace
}  // namespace qs
