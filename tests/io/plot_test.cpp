#include "core/io/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace qs {
namespace {

TEST(Plot, DrawsSeriesWhereTheAxesPutThem) {
  PlotSeries s;
  s.x = {0, 1, 2};
  s.y = {0.001, 0.01, 0.1};
  s.color = cv::Scalar(0, 0, 255);
  s.label = "red";
  PlotOptions o;
  o.log_y = true;
  o.x_range = std::make_pair(0.0, 2.0);
  o.y_range = std::make_pair(0.001, 0.1);
  const cv::Mat img = RenderPlot({s}, o);
  ASSERT_EQ(img.size(), cv::Size(o.width_px, o.height_px));
  // On a log axis the three points are on one straight line: its middle is red.
  int red = 0;
  const int cx = 90 + (o.width_px - 120) / 2, cy = 20 + (o.height_px - 80) / 2;
  for (int dy = -3; dy <= 3; ++dy)
    for (int dx = -3; dx <= 3; ++dx) {
      const cv::Vec3b p = img.at<cv::Vec3b>(cy + dy, cx + dx);
      red += p[2] > 200 && p[0] < 120 && p[1] < 120;
    }
  EXPECT_GT(red, 3);
  // A non-finite or non-positive point (on the log axis) is skipped, never a crash.
  s.y = {std::nan(""), -1, 0.1};
  EXPECT_NO_THROW(RenderPlot({s}, o));
  EXPECT_THROW(WritePlotPng("/no/such/dir/p.png", {s}, o), std::runtime_error);
}

}  // namespace
}  // namespace qs
