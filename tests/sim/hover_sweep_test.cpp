#include "core/sim/hover_sweep.h"

#include <gtest/gtest.h>

#include "core/io/plot.h"

namespace qs {
namespace {

SweepOptions Tiny() {
  SweepOptions o;
  o.frames = 5;
  o.settle_frames = 10;
  return o;
}

TEST(HoverSweep, TinySweepHasARowPerSystemAndHeightAndIsThreadIndependent) {
  const Config config;
  const SweepProfile profile = SweepProfile::Named("default", config);
  const std::vector<double> heights{0.5, 2.5, 4.5};
  int calls = 0;
  const std::vector<SweepRow> one = RunSweep(config, profile, heights, Tiny(), 1, [&](int done, int total) {
    EXPECT_EQ(total, 3);
    EXPECT_EQ(done, ++calls);
  });
  EXPECT_EQ(calls, 3);
  ASSERT_EQ(one.size(), 12u);
  const std::vector<SweepRow> two = RunSweep(config, profile, heights, Tiny(), 2);
  ASSERT_EQ(two.size(), one.size());
  const char* systems[] = {"stereo", "vergence", "monocular", "fused"};
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].system, systems[i % 4]);
    EXPECT_EQ(one[i].h_true_m, heights[i / 4]);
    EXPECT_EQ(one[i].n, 5);
    EXPECT_EQ(one[i].n_valid, 5) << one[i].system << " at " << one[i].h_true_m;
    EXPECT_EQ(one[i].rmse_m, two[i].rmse_m) << "thread count changed the numbers";
    EXPECT_EQ(one[i].sigma_reported_m, two[i].sigma_reported_m);
    EXPECT_NEAR(one[i].rmse_m * one[i].rmse_m, one[i].bias_m * one[i].bias_m + one[i].std_m * one[i].std_m, 1e-15);
    EXPECT_NEAR(one[i].mean_m - one[i].h_true_m, one[i].bias_m, 0.02);  // the hover's own z motion is 1 cm
    EXPECT_GT(one[i].sigma_reported_m, 0.0);
  }
}

TEST(HoverSweep, PaperProfileErrorGrowsWithHeight) {
  const Config config;
  const SweepProfile paper = SweepProfile::Named("paper", config);
  EXPECT_FALSE(paper.stereo.subpixel);
  EXPECT_EQ(paper.servo_profile, "ax12");
  SweepOptions o = Tiny();
  o.systems = {HeightSource::kStereo, HeightSource::kVergence};
  const std::vector<SweepRow> rows = RunSweep(config, paper, {0.5, 2.5, 4.5}, o, 2);
  ASSERT_EQ(rows.size(), 6u);
  for (int s = 0; s < 2; ++s) {
    EXPECT_LT(rows[static_cast<std::size_t>(s)].rmse_m, rows[static_cast<std::size_t>(2 + s)].rmse_m) << rows[static_cast<std::size_t>(s)].system;
    EXPECT_LT(rows[static_cast<std::size_t>(2 + s)].rmse_m, rows[static_cast<std::size_t>(4 + s)].rmse_m) << rows[static_cast<std::size_t>(s)].system;
  }
  // And our methods beat it at 4.5 m by far.
  const std::vector<SweepRow> ours = RunSweep(config, SweepProfile::Named("default", config), {4.5}, o, 1);
  EXPECT_LT(10 * ours[0].rmse_m, rows[4].rmse_m);
  EXPECT_LT(5 * ours[1].rmse_m, rows[5].rmse_m);
  EXPECT_THROW(SweepProfile::Named("fast", config), std::invalid_argument);
}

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
