#include "core/vision/segmenter.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace qs {
namespace {

// OpenCV's answer to the same question: cvtColor, inRange (twice and OR for a wrapping hue).
cv::Mat OpenCvMask(const cv::Mat& bgr, const HsvThresholds& t) {
  cv::Mat hsv, a, b;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  if (t.WrapsHue()) {
    cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(179, t.s_hi, t.v_hi), a);
    cv::inRange(hsv, cv::Scalar(0, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), b);
    return a | b;
  }
  cv::inRange(hsv, cv::Scalar(t.h_lo, t.s_lo, t.v_lo), cv::Scalar(t.h_hi, t.s_hi, t.v_hi), a);
  return a;
}

TEST(HsvSegmenter, MaskAndMomentsEqualOpenCvForWrappingAndPlainWindows) {
  cv::RNG rng(5);
  // Random colours plus a smooth colour wheel, so every window has pixels on both sides.
  cv::Mat bgr(97, 203, CV_8UC3);  // odd sizes: the SIMD loop's tail is exercised
  rng.fill(bgr, cv::RNG::UNIFORM, 0, 256);
  cv::Mat wheel(97, 203, CV_8UC3);
  for (int y = 0; y < wheel.rows; ++y)
    for (int x = 0; x < wheel.cols; ++x)
      wheel.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x), static_cast<uchar>(2 * y), static_cast<uchar>(255 - x));
  cv::Mat wheel_hsv;
  cv::cvtColor(wheel, wheel_hsv, cv::COLOR_HSV2BGR_FULL);
  for (const HsvThresholds& t : {HsvThresholds{170, 10, 100, 255, 60, 255}, HsvThresholds{175, 3, 0, 255, 0, 255},
                                 HsvThresholds{40, 80, 50, 200, 30, 250}, HsvThresholds{0, 179, 1, 255, 1, 255},
                                 HsvThresholds{90, 90, 0, 0, 0, 0}}) {
    const HsvSegmenter seg(t);
    for (const cv::Mat* img : {&bgr, &wheel_hsv}) {
      cv::Mat mask;
      MaskMoments m;
      seg.Segment(*img, &mask, &m);
      const cv::Mat ref = OpenCvMask(*img, t);
      EXPECT_EQ(cv::countNonZero(mask != ref), 0) << t.h_lo << ".." << t.h_hi;
      const cv::Moments cm = cv::moments(ref, true);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m00), cm.m00);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m10), cm.m10);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m01), cm.m01);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m20), cm.m20);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m11), cm.m11);
      EXPECT_DOUBLE_EQ(static_cast<double>(m.m02), cm.m02);
    }
  }
}

TEST(HsvSegmenter, RegionOfInterestGivesTheSameMaskThereAndImageCoordinates) {
  cv::RNG rng(9);
  cv::Mat grey(120, 160, CV_8UC1), bgr;
  rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);  // a grey, noisy floor
  cv::circle(bgr, {100, 60}, 15, cv::Scalar(40, 30, 200), cv::FILLED);
  const HsvSegmenter seg{HsvThresholds{}};
  cv::Mat full, part;
  MaskMoments mf, mp;
  seg.Segment(bgr, &full, &mf);
  const cv::Rect roi = seg.Segment(bgr, &part, &mp, cv::Rect(70, 30, 200, 61));  // clipped on the right
  EXPECT_EQ(roi, cv::Rect(70, 30, 90, 61));
  ASSERT_EQ(part.size(), roi.size());
  EXPECT_EQ(cv::countNonZero(part != full(roi)), 0);
  const cv::Moments cm = cv::moments(full(roi), true);
  EXPECT_DOUBLE_EQ(static_cast<double>(mp.m00), cm.m00);
  EXPECT_DOUBLE_EQ(static_cast<double>(mp.m10), cm.m10 + 70 * cm.m00);  // image coordinates
  EXPECT_NEAR(mp.centroid().x(), 100.0, 0.5);
  EXPECT_NEAR(mp.centroid().y(), 60.0, 0.5);
  MaskMoments only;
  seg.Segment(bgr, nullptr, &only);
  EXPECT_EQ(only.m00, mf.m00);
}

TEST(HsvSegmenter, BadInputIsRejectedClearly) {
  const HsvSegmenter seg{HsvThresholds{}};
  cv::Mat mask;
  EXPECT_THROW(seg.Segment(cv::Mat(), &mask), std::invalid_argument);
  EXPECT_THROW(seg.Segment(cv::Mat(10, 10, CV_8UC1), &mask), std::invalid_argument);
  EXPECT_THROW(seg.Segment(cv::Mat(10, 10, CV_32FC3), &mask), std::invalid_argument);
  EXPECT_THROW(seg.Segment(cv::Mat(10, 10, CV_8UC3), &mask, nullptr, cv::Rect(20, 20, 5, 5)), std::invalid_argument);
  HsvThresholds bad;
  bad.s_lo = 300;
  try {
    HsvSegmenter s(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hsv.s_lo"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qs
