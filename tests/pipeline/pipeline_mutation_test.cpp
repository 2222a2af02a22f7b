// Mutation checks (issue 19, docs/mutation_checks.md): what no other pipeline test pinned down.
#include <gtest/gtest.h>

#include <cmath>

#include "core/pipeline/pipeline.h"
#include "core/sim/simulated_source.h"

namespace qs {
namespace {

// The estimators take the attitude as exact; the pipeline adds the attitude sample's own tilt
// error once, as tilt_sigma times the landmark's horizontal distance from the rig origin, to
// every valid estimate of the rig. The same pair with and without that error: each estimate's
// variance grows by exactly (tilt_sigma lever)^2 and its height does not move.
TEST(PipelineMutation, TheAttitudesTiltErrorWidensEverySigmaByItsLever) {
  Config c;
  c.simulation.camera_rate_hz = 1.0;
  SimulatedFrameSource source(c, RigKind::kStereo);
  FramePair pair = *source.Next();
  ASSERT_TRUE(pair.attitude.valid);
  PipelineOptions o;
  o.dense_disparity = false;
  Pipeline pipeline(c, o);

  pair.attitude.tilt_sigma_rad = 0.0;
  PipelineState exact_state;
  const PipelineSnapshot exact = pipeline.Step(pair, &exact_state);
  const double tilt_sigma_rad = 0.02;
  pair.attitude.tilt_sigma_rad = tilt_sigma_rad;
  PipelineState tilted_state;
  const PipelineSnapshot tilted = pipeline.Step(pair, &tilted_state);

  ASSERT_TRUE(exact.p_SL.has_value());
  const Eigen::Matrix3d R_WS = pair.attitude.R_WB * pipeline.stereo_rig().X_BS.rotation();
  const double lever_m = (R_WS * *exact.p_SL).head<2>().norm();
  ASSERT_GT(lever_m, 0.01);  // the landmark is off the rig origin's vertical: the term is visible
  const double added_m = tilt_sigma_rad * lever_m;
  ASSERT_EQ(exact.estimates.size(), tilted.estimates.size());
  int checked = 0;
  for (std::size_t i = 0; i < exact.estimates.size(); ++i) {
    const HeightEstimate& a = exact.estimates[i];
    const HeightEstimate& b = tilted.estimates[i];
    if (a.source == HeightSource::kFused) continue;  // the filter's own dynamics
    ASSERT_TRUE(a.valid && b.valid) << HeightSourceName(a.source);
    EXPECT_EQ(a.h_m, b.h_m) << HeightSourceName(a.source);
    EXPECT_NEAR(b.sigma_m, std::hypot(a.sigma_m, added_m), 1e-12) << HeightSourceName(a.source);
    EXPECT_GT(b.sigma_m, a.sigma_m + 0.2 * added_m) << HeightSourceName(a.source);
    ++checked;
  }
  EXPECT_EQ(checked, 2);  // stereo and monocular
}

}  // namespace
}  // namespace qs
