#include "core/vision/hsv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace qs {
namespace {

// Every one of the 2^24 colours, 256 x 256 at a time.
TEST(Hsv, EightBitEqualsOpenCvOnEveryColourAndFloatIsWithinOne) {
  cv::Mat img(256, 256, CV_8UC3), ref;
  long long exact_mismatches = 0, float_off_by_one = 0, float_worse = 0;
  for (int r = 0; r < 256; ++r) {
    for (int g = 0; g < 256; ++g) {
      cv::Vec3b* row = img.ptr<cv::Vec3b>(g);
      for (int b = 0; b < 256; ++b) row[b] = cv::Vec3b(static_cast<uchar>(b), static_cast<uchar>(g), static_cast<uchar>(r));
    }
    cv::cvtColor(img, ref, cv::COLOR_BGR2HSV);
    for (int g = 0; g < 256; ++g) {
      const cv::Vec3b* o = ref.ptr<cv::Vec3b>(g);
      for (int b = 0; b < 256; ++b) {
        const Hsv8 p = BgrToHsv8(static_cast<uchar>(b), static_cast<uchar>(g), static_cast<uchar>(r));
        exact_mismatches += p.h != o[b][0] || p.s != o[b][1] || p.v != o[b][2];
        const HsvF f = BgrToHsvF(b / 255.0f, g / 255.0f, r / 255.0f);
        int h8 = static_cast<int>(std::lround(f.h_deg / 2.0f)) % 180;
        const int s8 = static_cast<int>(std::lround(f.s * 255.0f)), v8 = static_cast<int>(std::lround(f.v * 255.0f));
        int dh = std::abs(h8 - o[b][0]);
        dh = std::min(dh, 180 - dh);  // hue is circular: 179 and 0 are neighbours
        const int d = std::max({dh, std::abs(s8 - o[b][1]), std::abs(v8 - o[b][2])});
        float_off_by_one += d == 1;
        float_worse += d > 1;
      }
    }
  }
  EXPECT_EQ(exact_mismatches, 0);
  EXPECT_EQ(float_worse, 0);
  // The float form rounds where OpenCV's fixed point truncates a little differently.
  EXPECT_GT(float_off_by_one, 0);
  EXPECT_LT(float_off_by_one, (1 << 24) / 20);
}

TEST(Hsv, FloatFormFollowsTheCorrectedEquation) {
  const HsvF red = BgrToHsvF(0, 0, 1), green = BgrToHsvF(0, 1, 0), blue = BgrToHsvF(1, 0, 0);
  EXPECT_FLOAT_EQ(red.h_deg, 0);
  EXPECT_FLOAT_EQ(green.h_deg, 120);  // the seed's eq. 4 says 180 here
  EXPECT_FLOAT_EQ(blue.h_deg, 240);
  const HsvF orange = BgrToHsvF(0.0f, 0.5f, 1.0f);
  EXPECT_NEAR(orange.h_deg, 30.0f, 1e-4);  // 60 (G - B) / C, C = V - min, not / S
  const HsvF pink = BgrToHsvF(0.8f, 0.4f, 1.0f);
  EXPECT_NEAR(pink.h_deg, 360.0f - 60.0f * 0.4f / 0.6f, 1e-3);
  EXPECT_NEAR(pink.s, 0.6f, 1e-6);
  const HsvF black = BgrToHsvF(0, 0, 0), grey = BgrToHsvF(0.5f, 0.5f, 0.5f);
  EXPECT_EQ(black.s, 0.0f);
  EXPECT_EQ(grey.h_deg, 0.0f);
  EXPECT_EQ(grey.s, 0.0f);
}

TEST(Hsv, ImageConversionAndBadInput) {
  cv::Mat bgr(7, 9, CV_8UC3), ours, ref;
  cv::randu(bgr, 0, 256);
  BgrToHsvImage(bgr, &ours);
  cv::cvtColor(bgr, ref, cv::COLOR_BGR2HSV);
  EXPECT_EQ(cv::norm(ours, ref, cv::NORM_INF), 0.0);
  EXPECT_THROW(BgrToHsvImage(cv::Mat(), &ours), std::invalid_argument);
  EXPECT_THROW(BgrToHsvImage(cv::Mat(4, 4, CV_8UC1), &ours), std::invalid_argument);
}

}  // namespace
}  // namespace qs
