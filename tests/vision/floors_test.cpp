// The tracker on floors it was not tuned to (issue 18, part 5), against OpenCV's binary moments
// of the same HSV mask on the same images (tests/vision/test_floors.h). A subset of the table
// that tracker_floors_bench prints (all kinds and radii, 4 images each instead of 40, fixed
// seeds), so that it runs in a few seconds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "core/vision/blobs.h"
#include "core/vision/segmenter.h"
#include "core/vision/tracker.h"
#include "tests/vision/test_floors.h"

namespace qs {
namespace {

using test_floors::FloorKind;

TEST(TrackerFloors, NoWorseThanBinaryMomentsOnEveryKindAndBetterOnAverage) {
  const std::string data_dir = QS_DATA_DIR;
  const bool photos = test_floors::PhotoFloorsAvailable(data_dir);
  double sum_c_ours = 0, sum_c_mom = 0, sum_r_ours = 0, sum_r_mom = 0;
  int kinds = 0;
  for (FloorKind kind : test_floors::AllFloorKinds()) {
    if (test_floors::IsPhotoFloor(kind) && !photos) continue;  // no shared data here
    double c_ours = 0, c_mom = 0, r_ours = 0, r_mom = 0;
    const double radii[] = {6, 8, 12, 20, 40, 60};
    for (double radius : radii) {
      const test_floors::FloorComparison c =
          test_floors::CompareOnFloors(kind, radius, 4, 77, data_dir);
      EXPECT_EQ(c.ours.misses, 0) << test_floors::FloorKindName(kind) << " r " << radius;
      EXPECT_EQ(c.moments.misses, 0) << test_floors::FloorKindName(kind) << " r " << radius;
      c_ours += c.ours.mean_centroid_px / 6;
      c_mom += c.moments.mean_centroid_px / 6;
      r_ours += c.ours.mean_radius_rel / 6;
      r_mom += c.moments.mean_radius_rel / 6;
    }
    // Per kind: no worse than the moments, with 0.01 px (and 0.05 % of the radius) for ties.
    EXPECT_LE(c_ours, c_mom + 0.01) << test_floors::FloorKindName(kind);
    EXPECT_LE(r_ours, r_mom + 0.0005) << test_floors::FloorKindName(kind);
    sum_c_ours += c_ours;
    sum_c_mom += c_mom;
    sum_r_ours += r_ours;
    sum_r_mom += r_mom;
    ++kinds;
  }
  ASSERT_GE(kinds, 11);
  // On average over the kinds: at most half the moments' error, centroid and radius (the area
  // the monocular height uses is pi r^2, its relative error twice the radius's).
  EXPECT_LE(sum_c_ours, 0.5 * sum_c_mom);
  EXPECT_LE(sum_r_ours, 0.5 * sum_r_mom);
  std::printf(
      "TrackerFloors over %d kinds: centroid ours %.4f px, moments %.4f px; radius ours %.3f %%, "
      "moments %.3f %%\n",
      kinds, sum_c_ours / kinds, sum_c_mom / kinds, 100 * sum_r_ours / kinds,
      100 * sum_r_mom / kinds);
}

TEST(TrackerFloors, TheGeneratorsDiskIsWhereItSaysOnAPlainFloor) {
  // No noise, no blur, no JPEG: the exact-coverage disk's binary moments are within the
  // quantisation of the truth, and a measurement of the fractions recovers it far closer.
  for (std::uint32_t seed = 0; seed < 40; ++seed) {
    const test_floors::FloorImage img =
        test_floors::MakeFloorImage(FloorKind::kUniformGrey, 20, seed, "");
    if (img.noise_dn > 1 || img.blur_sigma_px > 0 || img.jpeg_quality > 0) continue;
    const test_floors::MomentsMeasurement m =
        test_floors::OpenCvBinaryMoments(img.bgr, HsvThresholds{});
    ASSERT_TRUE(m.found);
    EXPECT_LT((m.centroid_px - img.centre_px).norm(), 0.15) << seed;
    EXPECT_NEAR(m.radius_px, 20, 0.6) << seed;
    const LandmarkTracker tracker{HsvThresholds{}};
    TrackerState state;
    const TrackResult r = tracker.Step(img.bgr, 0, &state);
    ASSERT_TRUE(r.found);
    EXPECT_EQ(r.landmark.method, LandmarkMethod::kUnmixing);
    EXPECT_LT((r.landmark.centroid_px - img.centre_px).norm(), 0.02) << seed;
    EXPECT_NEAR(r.landmark.radius_px, 20, 0.02) << seed;
  }
}

TEST(TrackerFloors, AFloorTheColourModelCannotExplainFallsBackToTheMomentsAndSaysSo) {
  // Grey floor with per-pixel colour speckle (each channel +-28 DN, never saturated enough for the
  // HSV window: S <= 255 * 56 / 128 < 120) around a dull red disk: the fraction measured on the
  // floor is as noisy as a fifth of the contrast in every colour direction, so no projection
  // explains it, the unmixing is refused, and the binary moments of the mask are reported.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-28.f, 28.f);
  cv::Mat f(140, 140, CV_32FC3);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x)
      f.at<cv::Vec3f>(y, x) = cv::Vec3f(100 + u(rng), 100 + u(rng), 100 + u(rng));
  const Eigen::Vector2d c(70.3, 69.6);
  const double radius = 20;
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      int in = 0;
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double sx = x - 0.5 + (i + 0.5) / 8 - c.x(), sy = y - 0.5 + (j + 0.5) / 8 - c.y();
          in += sx * sx + sy * sy < radius * radius;
        }
      const float cov = static_cast<float>(in) / 64.f;
      f.at<cv::Vec3f>(y, x) = cov * cv::Vec3f(55, 55, 125) + (1 - cov) * f.at<cv::Vec3f>(y, x);
    }
  cv::Mat bgr;
  f.convertTo(bgr, CV_8UC3);
  const LandmarkTracker tracker{HsvThresholds{}};
  TrackerState state;
  const TrackResult r = tracker.Step(bgr, 0, &state);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.landmark.method, LandmarkMethod::kMoments);
  EXPECT_FALSE(r.landmark.subpixel);
  EXPECT_GT(r.landmark.fraction_residual, 0.2);
  EXPECT_STREQ(LandmarkMethodName(r.landmark.method), "moments");
  // The fallback is OpenCV's answer to the same question.
  const test_floors::MomentsMeasurement m = test_floors::OpenCvBinaryMoments(bgr, HsvThresholds{});
  ASSERT_TRUE(m.found);
  EXPECT_NEAR(r.landmark.centroid_px.x(), m.centroid_px.x(), 1e-9);
  EXPECT_NEAR(r.landmark.centroid_px.y(), m.centroid_px.y(), 1e-9);
  EXPECT_NEAR(r.landmark.area_px2, m.area_px2, 1e-9);
  EXPECT_LT((r.landmark.centroid_px - c).norm(), 0.5);
}

}  // namespace
}  // namespace qs
