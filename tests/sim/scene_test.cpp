#include "core/sim/scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/config/config.h"
#include "core/vision/hsv_thresholds.h"

namespace qs {
namespace {

// Fraction of the pixels of a BGR(A) image inside the HSV window (OpenCV's conversion).
double FractionInside(const cv::Mat& image, const HsvThresholds& t) {
  cv::Mat bgr, hsv;
  if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = image;
  }
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  int inside = 0;
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      inside += t.Contains(p[0], p[1], p[2]);
    }
  return static_cast<double>(inside) / static_cast<double>(hsv.total());
}

TEST(FloorTexture, DeterministicPeriodicAndMipmapped) {
  for (FloorPattern pattern : {FloorPattern::kCarpet, FloorPattern::kWood, FloorPattern::kTiles}) {
    const FloorTexture a = FloorTexture::Generate(pattern, 5, 256);
    const FloorTexture b = FloorTexture::Generate(pattern, 5, 256);
    const FloorTexture c = FloorTexture::Generate(pattern, 6, 256);
    EXPECT_EQ(cv::norm(a.level(0), b.level(0), cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(a.level(0), c.level(0), cv::NORM_L1), 0.0);
    EXPECT_EQ(a.levels(), 7);  // 256 .. 4
    EXPECT_EQ(a.level(3).cols, 32);
    // Periodic: a lookup one period away is the same.
    for (double x : {0.0123, -0.2, 0.7}) {
      const cv::Vec3f s0 = a.Sample(x, 0.31, 0), s1 = a.Sample(x + a.period_m(), 0.31 - a.period_m(), 0);
      EXPECT_LT(cv::norm(s0 - s1), 1e-5);
    }
    // The mip levels keep the mean albedo.
    const cv::Scalar m0 = cv::mean(a.level(0)), m4 = cv::mean(a.level(4));
    EXPECT_NEAR(m0[1], m4[1], 1.0);
    // Texture has structure (stereo matching needs it) but no texel is landmark red.
    cv::Scalar mean, stddev;
    cv::meanStdDev(a.level(0), mean, stddev);
    EXPECT_GT(stddev[1], 5.0);
    EXPECT_EQ(FractionInside(a.level(0), HsvThresholds{}), 0.0);
  }
}

TEST(Scene, DistractorsAreNearRedButOnlyTheSquareIsInTheRedWindow) {
  const std::vector<FloorPatch> d = Scene::DefaultDistractors();
  ASSERT_EQ(d.size(), 3u);
  const HsvThresholds red;
  auto in_red = [&](const FloorPatch& p) {
    cv::Mat px(1, 1, CV_8UC3, cv::Scalar(p.albedo_bgr[0] * 255, p.albedo_bgr[1] * 255, p.albedo_bgr[2] * 255));
    return FractionInside(px, red) > 0;
  };
  EXPECT_FALSE(in_red(d[0]));  // orange
  EXPECT_FALSE(in_red(d[1]));  // pink
  EXPECT_TRUE(in_red(d[2]));   // the red square
  EXPECT_TRUE(in_red(Scene{}.landmark));
  for (const FloorPatch& p : d) EXPECT_GT(p.center_W.norm(), 0.3);  // away from the landmark
}

TEST(Scene, FromConfigAndValidation) {
  Config c;
  c.scene.floor = "tiles";
  c.scene.distractors = true;
  c.landmark.radius_m = 0.2;
  c.landmark.position_m = {0.5, -0.25};
  c.simulation.lighting = "outdoor";
  const Scene s = Scene::FromConfig(c);
  EXPECT_EQ(s.distractors.size(), 3u);
  EXPECT_DOUBLE_EQ(s.landmark.radius_m, 0.2);
  EXPECT_DOUBLE_EQ(s.landmark.center_W.x(), 0.5);
  EXPECT_GT(s.lighting.haze_bgr[0], 0.0f);
  Scene bad = s;
  bad.landmark.radius_m = 0.0;
  try {
    bad.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("landmark.radius_m"), std::string::npos) << e.what();
  }
  bad = s;
  bad.distractors[1].center_W.x() = std::nan("");
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  EXPECT_THROW(FloorPatternFromName("marble"), std::invalid_argument);
  EXPECT_THROW(Lighting::FromName("night"), std::invalid_argument);
  EXPECT_THROW(FloorTexture::Generate(FloorPattern::kWood, 1, 100), std::invalid_argument);
}

}  // namespace
}  // namespace qs
