#include "core/sim/hover_sweep.h"

#include <gtest/gtest.h>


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
    // Scored against the truth, through the AHRS attitude: every source within a few
    // centimetres at every height (the paper's own rig: 7 cm at 1.65 m), and its reported sigma
    // honest to a factor of a few (the 5 frames here are too few for more).
    const double limit = one[i].system == "monocular" || one[i].system == "vergence" ? 0.05 : 0.02;
    EXPECT_LT(one[i].rmse_m, limit) << one[i].system << " at " << one[i].h_true_m;
    EXPECT_GT(one[i].rmse_m, 0.0) << one[i].system << " at " << one[i].h_true_m;
    EXPECT_GT(one[i].sigma_reported_m, one[i].rmse_m / 10) << one[i].system << " at " << one[i].h_true_m;
    EXPECT_LT(one[i].sigma_reported_m, one[i].rmse_m * 10) << one[i].system << " at " << one[i].h_true_m;
  }
}

TEST(HoverSweep, PaperProfileErrorGrowsWithHeight) {
  const Config config;
  const SweepProfile paper = SweepProfile::Named("paper", config);
  EXPECT_FALSE(paper.stereo_subpixel);
  EXPECT_FALSE(paper.pipeline_options().stereo_subpixel);
  EXPECT_EQ(paper.Apply(config).vergence.servo_profile, "ax12");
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

}  // namespace
}  // namespace qs
