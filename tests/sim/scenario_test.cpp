#include "core/sim/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/config/config.h"

namespace qs {
namespace {

TEST(Scenario, CommandsWhatItPromises) {
  EXPECT_EQ(ScenarioAt("hover", 17.3, 0, 1.2).h_m, 1.2);
  EXPECT_EQ(ScenarioAt("staircase", 0.0, 36, 1.5).h_m, 0.5);
  EXPECT_EQ(ScenarioAt("staircase", 4.1, 36, 1.5).h_m, 1.0);
  EXPECT_EQ(ScenarioAt("staircase", 35.9, 36, 1.5).h_m, 4.5);
  EXPECT_EQ(ScenarioAt("step", 1.0, 6, 1.5).h_m, 1.5);
  EXPECT_EQ(ScenarioAt("step", 2.5, 6, 1.5).h_m, 2.0);
  // Past its period a scenario repeats (the open-ended ground station).
  EXPECT_EQ(ScenarioAt("staircase", 36.0 + 5.0, 36, 1.5).h_m, 1.0);
  EXPECT_EQ(ScenarioAt("step", 6.0 + 1.0, 6, 1.5).h_m, 1.5);
  EXPECT_EQ(ScenarioAt("figure17", 1.0, 30, 1.5).offset_W.norm(), 0.0);
  EXPECT_NEAR(ScenarioAt("figure17", 7.0, 30, 1.5).offset_W.x(), 0.4, 1e-12);  // a quarter loop in
  // Period 0 is the default.
  EXPECT_EQ(ScenarioAt("staircase", 20.0, 0, 1.5).h_m, ScenarioAt("staircase", 20.0, kDefaultScenarioPeriodS, 1.5).h_m);
}

TEST(Scenario, EveryConfigNameIsAScenarioAndNothingElse) {
  for (const std::string& name : ScenarioNames()) EXPECT_NO_THROW(ScenarioAt(name, 1.0, 0, 1.5)) << name;
  try {
    ScenarioAt("loop", 1.0, 0, 1.5);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hover, staircase, step or figure17"), std::string::npos) << e.what();
  }
}

// The kinematic flight's height follows the command with C1 ramps: continuous in position and
// rate, on the command outside the ramps.
TEST(Scenario, SmoothHeightRampsEachChangeContinuously) {
  const double dt = 1e-4;
  double last = ScenarioSmoothHeight("staircase", 0.0, 36, 1.5);
  double last_rate = 0.0;
  for (double t = dt; t < 35.99; t += dt) {  // one cycle: 0.5 m steps
    const double h = ScenarioSmoothHeight("staircase", t, 36, 1.5);
    const double rate = (h - last) / dt;
    ASSERT_LT(std::abs(h - last), 0.5 * 3.1416 / 2 * dt * 1.01 + 1e-12) << t;  // peak rate: 0.5 m * pi/2 / 1 s
    ASSERT_LT(std::abs(rate - last_rate), 0.5 * 3.1416 * 3.1416 / 2 * dt * 1.05 + 1e-9) << t;
    last = h;
    last_rate = rate;
  }
  // The cycle's end comes back down from 4.5 m, continuously too.
  EXPECT_NEAR(ScenarioSmoothHeight("staircase", 36.0, 36, 1.5), 4.5, 1e-9);
  EXPECT_NEAR(ScenarioSmoothHeight("staircase", 36.5, 36, 1.5), 2.5, 1e-9);
  EXPECT_EQ(ScenarioSmoothHeight("staircase", 6.0, 36, 1.5), 1.0);   // settled on the command
  EXPECT_NEAR(ScenarioSmoothHeight("staircase", 4.5, 36, 1.5), 0.75, 1e-12);  // half way up the ramp
  EXPECT_EQ(ScenarioSmoothHeight("hover", 4.5, 36, 1.3), 1.3);
}

}  // namespace
}  // namespace qs
