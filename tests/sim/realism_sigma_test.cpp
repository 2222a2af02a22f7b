// Issue 18, part 3 and 4 on the realistic rig (core/sim/realism.h): the sigma an estimator
// reports is within 1.5x of its RMSE over many flights (each flight its own calibration error,
// exposure offset and noise), and the exposure offset of free-running cameras is brought to one
// time (core/pipeline/exposure_sync.h) so that it costs little. Fixed seeds; the frames of a
// height are shared among 20 flights of 2 scored frames.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/config/config.h"
#include "core/sim/hover_sweep.h"
#include "core/sim/scene.h"

namespace qs {
namespace {

std::vector<SweepRow> Height(const SweepProfile& profile, double h_m, int flights, int frames) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  SweepProfile p = profile;
  p.flights = flights;
  SweepOptions o;
  o.frames = frames;
  o.seed = 18;
  return RunSweepHeight(config, scene, p, h_m, o);
}

const SweepRow& Of(const std::vector<SweepRow>& rows, const std::string& system) {
  for (const SweepRow& r : rows)
    if (r.system == system) return r;
  ADD_FAILURE() << "no row for " << system;
  return rows.front();
}

TEST(RealisticSigma, EveryEstimatorReportsASigmaWithinOneAndAHalfTimesItsRmse) {
  const SweepProfile realistic = SweepProfile::Named("realistic", Config{});
  for (const double h : {0.5, 1.65, 4.5}) {
    const std::vector<SweepRow> rows = Height(realistic, h, 20, 40);
    for (const char* system : {"stereo", "vergence", "monocular", "fused"}) {
      const SweepRow& r = Of(rows, system);
      std::printf("%-9s h %.2f m: rmse %.4f m, sigma %.4f m, ratio %.2f, valid %d/%d\n", system, h, r.rmse_m,
                  r.sigma_reported_m, r.sigma_reported_m / r.rmse_m, r.n_valid, r.n);
      EXPECT_GE(r.n_valid, r.n * 9 / 10) << system << " at " << h << " m";
      ASSERT_GT(r.rmse_m, 0.0);
      EXPECT_LE(r.sigma_reported_m, 1.5 * r.rmse_m) << system << " at " << h << " m";
      EXPECT_GE(r.sigma_reported_m, r.rmse_m / 1.5) << system << " at " << h << " m";
    }
  }
}

TEST(RealisticSigma, FreeRunningCamerasCostLittleOnceBroughtToOneTime) {
  // Only the exposure offset (up to a frame period, per flight) with the craft hovering: the
  // right camera sees the landmark from where the rig was up to 33 ms later. Brought to the left
  // camera's time with the attitude's rate and the rig's velocity, stereo at 4.5 m stays within
  // a few centimetres (without it: about 20 cm, docs/error_budget.md) and under 6 mm at 1.65 m.
  SweepProfile unsync = SweepProfile::Named("realistic", Config{});
  unsync.realism = RealismProfile::Only("unsync");
  for (const double h : {1.65, 4.5}) {
    const SweepRow s = Of(Height(unsync, h, 20, 40), "stereo");
    std::printf("stereo unsync h %.2f m: rmse %.4f m, sigma %.4f m\n", h, s.rmse_m, s.sigma_reported_m);
    EXPECT_EQ(s.n_valid, s.n);
    EXPECT_LT(s.rmse_m, h == 4.5 ? 0.03 : 0.006) << h;
    // What is left is known: the rig's velocity's uncertainty is in sigma (before the velocity
    // tracker was kept whole across a rig's second step, sigma was a sixth of the RMSE).
    EXPECT_GE(s.sigma_reported_m, s.rmse_m / 2.5) << h;
  }
}

}  // namespace
}  // namespace qs
