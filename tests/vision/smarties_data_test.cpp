// The default red thresholds on a real photograph: ../shared/data/red_marker/opencv_smarties.png
// (4 red sweets, 2 orange ones whose shaded sides reach red hues, 2 brown).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/vision/blobs.h"
#include "core/vision/segmenter.h"

namespace qs {
namespace {

TEST(SmartiesData, DefaultRedThresholdsFindTheFourRedSweetsAndNoOrange) {
  const cv::Mat img = cv::imread(std::string(QS_DATA_DIR) + "/red_marker/opencv_smarties.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const HsvSegmenter seg{HsvThresholds{}};
  cv::Mat mask;
  seg.Segment(img, &mask);
  // Round blobs of landmark size (the criteria the tracker uses, without a height prior).
  const LandmarkCriteria criteria;
  std::vector<Blob> round;
  for (const Blob& b : FindBlobs(mask, {}, 50)) {
    if (b.circularity >= criteria.min_circularity && b.axis_ratio >= criteria.min_axis_ratio) round.push_back(b);
  }
  // Centres of the sweets, read off the image.
  const std::vector<Eigen::Vector2d> red = {{33, 228}, {99, 260}, {287, 213}, {219, 306}};
  const std::vector<Eigen::Vector2d> orange = {{205, 210}, {133, 326}};
  ASSERT_EQ(round.size(), red.size());
  for (const Eigen::Vector2d& c : red) {
    int hits = 0;
    for (const Blob& b : round) hits += (b.centroid_px - c).norm() < 5.0;
    EXPECT_EQ(hits, 1) << c.transpose();
  }
  for (const Eigen::Vector2d& c : orange) {
    for (const Blob& b : round) EXPECT_GT((b.centroid_px - c).norm(), 20.0) << c.transpose();
    EXPECT_EQ(mask.at<uchar>(static_cast<int>(c.y()), static_cast<int>(c.x())), 0) << c.transpose();
  }
  // The landmark picker takes one of the red sweets.
  const auto pick = SelectLandmark(FindBlobs(mask), criteria);
  ASSERT_TRUE(pick);
  double nearest = 1e9;
  for (const Eigen::Vector2d& c : red) nearest = std::min(nearest, (pick->centroid_px - c).norm());
  EXPECT_LT(nearest, 5.0);
}

}  // namespace
}  // namespace qs
