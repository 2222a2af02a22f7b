// Threshold suggestion on a real photograph: ../shared/data/red_marker/opencv_smarties.png
// (413x356, sweets on white: 4 red, 2 orange of a near-red hue, green, blue, brown).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/vision/threshold_suggestion.h"

namespace qs {
namespace {

// Sweet centres, found once by a scratch program: connected components of
// inRange(HSV, (0, 120, 40), (180, 255, 255)) on this image, centroids rounded, and the HSV under
// each printed (red: hue 0 with a tail down to 170, S 255; orange: hue 5..9, S 255).
const cv::Point kRedSweets[] = {{287, 213}, {33, 228}, {99, 259}, {218, 305}};
const cv::Point kOrangeSweets[] = {{205, 211}, {133, 327}};
constexpr double kSweetRadiusPx = 26;  // about half of each component's 51..58 px bounding box

cv::Mat LoadSmarties() {
  const std::string path = std::string(QS_DATA_DIR) + "/red_marker/opencv_smarties.png";
  cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_FALSE(bgr.empty()) << path;
  return bgr;
}

bool Accepts(const cv::Mat& hsv, const HsvThresholds& t, cv::Point p) {
  const cv::Vec3b v = hsv.at<cv::Vec3b>(p);
  return t.Contains(v[0], v[1], v[2]);
}

TEST(ThresholdSuggestionData, RedSweetAcceptedOrangeSweetsRejected) {
  const cv::Mat bgr = LoadSmarties();
  ASSERT_EQ(bgr.cols, 413);
  ASSERT_EQ(bgr.rows, 356);

  // A click on the first red sweet, the radius a little inside its rim (the background ring
  // then starts at 30 px, outside the sweet).
  const ThresholdSuggestion s = SuggestThresholds(bgr, cv::Point2d(kRedSweets[0]), 20);
  const HsvThresholds& t = s.thresholds;
  SCOPED_TRACE("h " + std::to_string(t.h_lo) + ".." + std::to_string(t.h_hi) + " s " +
               std::to_string(t.s_lo) + ".." + std::to_string(t.s_hi) + " v " +
               std::to_string(t.v_lo) + ".." + std::to_string(t.v_hi));
  RecordProperty("thresholds", "h " + std::to_string(t.h_lo) + ".." + std::to_string(t.h_hi) +
                                   " s " + std::to_string(t.s_lo) + ".." + std::to_string(t.s_hi) +
                                   " v " + std::to_string(t.v_lo) + ".." + std::to_string(t.v_hi));
  RecordProperty("inside_fraction", std::to_string(s.inside_fraction));
  RecordProperty("outside_fraction", std::to_string(s.outside_fraction));
  EXPECT_GT(s.inside_fraction, 0.9);
  EXPECT_GT(s.outside_fraction, 0.95);
  EXPECT_TRUE(t.WrapsHue());
  // The whole sweet, rim included, is mostly accepted.
  EXPECT_GT(ScoreThresholds(bgr, cv::Point2d(kRedSweets[0]), kSweetRadiusPx - 2, t).inside_fraction,
            0.9);

  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  // No pixel of the orange sweets' centres (5x5 around each) is in the mask ...
  for (const cv::Point& o : kOrangeSweets) {
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        EXPECT_FALSE(Accepts(hsv, t, o + cv::Point(dx, dy))) << o + cv::Point(dx, dy);
      }
    }
  }
  // ... while the centres of the other red sweets, never seen by the suggestion, are.
  for (const cv::Point& r : kRedSweets) EXPECT_TRUE(Accepts(hsv, t, r)) << r;
}

}  // namespace
}  // namespace qs
