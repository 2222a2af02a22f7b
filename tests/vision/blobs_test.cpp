#include "core/vision/blobs.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/vision/segmenter.h"

namespace qs {
namespace {

TEST(FindBlobs, ShapesAndSelection) {
  cv::Mat mask = cv::Mat::zeros(200, 300, CV_8UC1);
  cv::circle(mask, {60, 60}, 20, 255, cv::FILLED);                  // the landmark
  cv::rectangle(mask, cv::Rect(150, 30, 60, 60), 255, cv::FILLED);   // a bigger red square
  cv::ellipse(mask, {240, 150}, {30, 8}, 20, 0, 360, 255, cv::FILLED);  // an elongated blob
  cv::circle(mask, {30, 170}, 1, 255, cv::FILLED);                    // a speck
  const std::vector<Blob> blobs = FindBlobs(mask, {10, 5}, 6);
  ASSERT_EQ(blobs.size(), 3u);
  const Blob* disk = nullptr;
  for (const Blob& b : blobs) {
    if ((b.centroid_px - Eigen::Vector2d(70, 65)).norm() < 0.5) disk = &b;
  }
  ASSERT_NE(disk, nullptr);  // offset applied
  EXPECT_NEAR(disk->radius_px, 20.0, 0.6);
  EXPECT_GT(disk->circularity, 0.85);
  EXPECT_GT(disk->axis_ratio, 0.97);
  EXPECT_EQ(disk->bbox, cv::Rect(50, 45, 41, 41));
  for (const Blob& b : blobs) {
    if (&b == disk) continue;
    EXPECT_LT(b.circularity, 0.82);  // the square (pi/4) and the ellipse
  }
  // Without a prior the roundest wins over the larger square; with one, size decides too.
  const auto pick = SelectLandmark(blobs, LandmarkCriteria{});
  ASSERT_TRUE(pick);
  EXPECT_NEAR(pick->centroid_px.x(), 70.0, 0.5);
  LandmarkCriteria prior;
  prior.expected_radius_px = 20.0;
  EXPECT_NEAR(SelectLandmark(blobs, prior)->centroid_px.x(), 70.0, 0.5);
  prior.expected_radius_px = 100.0;  // nothing that size
  EXPECT_FALSE(SelectLandmark(blobs, prior));
  EXPECT_THROW(FindBlobs(cv::Mat(), {}), std::invalid_argument);
  EXPECT_THROW(FindBlobs(cv::Mat(5, 5, CV_32F), {}), std::invalid_argument);
}

// FindBlobs computes area, box and centroid itself from OpenCV's labels: they must be OpenCV's
// connectedComponentsWithStats answer, on random masks with many touching and nested blobs.
TEST(FindBlobs, StatisticsAreOpenCvsConnectedComponentsWithStats) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    cv::Mat mask = cv::Mat::zeros(97 + trial, 131, CV_8UC1);
    std::uniform_int_distribution<int> x(0, mask.cols - 1), y(0, mask.rows - 1), r(0, 12);
    for (int k = 0; k < 25; ++k) cv::circle(mask, {x(rng), y(rng)}, r(rng), 255, cv::FILLED);
    for (int k = 0; k < 10; ++k) cv::circle(mask, {x(rng), y(rng)}, r(rng), 0, cv::FILLED);  // holes, splits
    const cv::Point offset(trial, -trial);
    const std::vector<Blob> blobs = FindBlobs(mask, offset, 1);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    ASSERT_EQ(static_cast<int>(blobs.size()), n - 1) << "trial " << trial;
    ASSERT_GT(n, 3);
    for (int i = 1; i < n; ++i) {
      const Blob& b = blobs[static_cast<std::size_t>(i - 1)];
      EXPECT_EQ(b.area_px, stats.at<int>(i, cv::CC_STAT_AREA));
      EXPECT_EQ(b.bbox, cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                                 stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT)) +
                            offset);
      EXPECT_NEAR(b.centroid_px.x(), centroids.at<double>(i, 0) + offset.x, 1e-9);
      EXPECT_NEAR(b.centroid_px.y(), centroids.at<double>(i, 1) + offset.y, 1e-9);
    }
  }
}

// On rendered frames with the default sensor (noise, vignetting), the sub-pixel measurement
// against the geometry's truth, over heights 0.5 to 4.5 m and hover-like attitudes.
TEST(MeasureLandmark, RenderedFramesGiveSubpixelCentroidAndRadius) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const StereoRig rig = config.MakeStereoRig();
  const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
  const HsvSegmenter seg(config.hsv);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> tilt(-0.08, 0.08), yaw(-3.1, 3.1), off(-0.15, 0.15);
  double worst_c = 0, worst_r = 0, sum_binary = 0, sum_subpixel = 0;
  int n = 0;
  for (double h : {0.5, 0.8, 1.2, 1.65, 2.2, 3.0, 3.7, 4.5}) {
    for (int k = 0; k < 4; ++k) {
      const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, off(rng), off(rng), h, tilt(rng), tilt(rng), yaw(rng));
      const FramePair pair = sim.Render(scene, X_WB, 0, static_cast<std::uint64_t>(100 * h + k));
      const DiskImage& truth = pair.truth->landmark_left;
      if (!truth.in_image) continue;
      cv::Mat mask;
      seg.Segment(pair.left, &mask);
      LandmarkCriteria criteria;
      criteria.expected_radius_px = truth.radius_px;
      const auto blob = SelectLandmark(FindBlobs(mask), criteria);
      ASSERT_TRUE(blob) << h;
      const LandmarkMeasurement m = MeasureLandmark(pair.left, mask, {}, *blob);
      EXPECT_TRUE(m.subpixel);
      const double ec = (m.centroid_px - truth.centroid_px).norm();
      const double er = std::abs(m.radius_px / truth.radius_px - 1.0);
      EXPECT_LT(ec, 0.1) << "h " << h << " k " << k;
      EXPECT_LT(er, 0.01) << "h " << h << " k " << k << " r " << m.radius_px << " truth " << truth.radius_px;
      worst_c = std::max(worst_c, ec);
      worst_r = std::max(worst_r, er);
      sum_binary += (blob->centroid_px - truth.centroid_px).norm();
      sum_subpixel += ec;
      ++n;
    }
  }
  EXPECT_GE(n, 28);
  // The grey-level weighting beats the binary centroid on average.
  EXPECT_LT(sum_subpixel, sum_binary);
  std::printf("MeasureLandmark over %d frames: worst centroid %.4f px, worst radius %.3f %%; mean binary %.4f px, sub-pixel %.4f px\n",
              n, worst_c, 100 * worst_r, sum_binary / n, sum_subpixel / n);
}

}  // namespace
}  // namespace qs
