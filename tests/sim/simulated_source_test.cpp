#include "core/sim/simulated_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace qs {
namespace {

Config SlowCamera(const std::string& scenario) {
  Config c;
  c.simulation.scenario = scenario;
  c.simulation.camera_rate_hz = 1.0;  // one frame per second of flight: few frames cover a scenario
  return c;
}

TEST(ScenarioHeight, HoverIsTheConfiguredHeight) {
  for (double t : {0.0, 1.0, 17.3, 300.0}) EXPECT_DOUBLE_EQ(ScenarioHeight("hover", 1.2, t), 1.2);
}

TEST(ScenarioHeight, StaircaseClimbsInQuarterMetreStepsAndComesBack) {
  // Mid-dwell of each 4 s segment: 0.5 0.75 ... 2.0 ... 0.75 0.5.
  const double expected[] = {0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 1.75, 1.5, 1.25, 1.0, 0.75, 0.5};
  for (int k = 0; k < 13; ++k) {
    EXPECT_NEAR(ScenarioHeight("staircase", 1.5, 4.0 * k + 2.5), expected[k], 1e-12) << "segment " << k;
  }
  EXPECT_NEAR(ScenarioHeight("staircase", 1.5, 52.0 + 2.5), 0.5, 1e-12);  // the next cycle
  // Each ramp is monotone and continuous.
  double last = ScenarioHeight("staircase", 1.5, 4.0);
  for (double t = 4.0; t <= 5.0; t += 0.01) {
    const double h = ScenarioHeight("staircase", 1.5, t);
    EXPECT_GE(h, last - 1e-12);
    EXPECT_LE(h - last, 0.01);
    last = h;
  }
}

TEST(ScenarioHeight, StepRisesHalfAMetreCriticallyDampedAndReturns) {
  EXPECT_DOUBLE_EQ(ScenarioHeight("step", 1.0, 2.9), 1.0);
  EXPECT_NEAR(ScenarioHeight("step", 1.0, 3.0 + 0.3), 1.0 + 0.5 * (1.0 - 2.0 * std::exp(-1.0)), 1e-12);
  EXPECT_NEAR(ScenarioHeight("step", 1.0, 12.9), 1.5, 1e-6);
  EXPECT_NEAR(ScenarioHeight("step", 1.0, 19.9), 1.0, 1e-6);
  EXPECT_NEAR(ScenarioHeight("step", 1.0, 22.0), 1.0, 1e-6);  // the next cycle starts settled
  // The climb rate is continuous: no jump at the step.
  const double dt = 1e-4;
  const double rate_before = (ScenarioHeight("step", 1.0, 3.0) - ScenarioHeight("step", 1.0, 3.0 - dt)) / dt;
  const double rate_after = (ScenarioHeight("step", 1.0, 3.0 + dt) - ScenarioHeight("step", 1.0, 3.0)) / dt;
  EXPECT_NEAR(rate_before, 0.0, 1e-9);
  EXPECT_NEAR(rate_after, 0.0, 0.01);
}

TEST(ScenarioHeight, UnknownScenarioNamesTheField) {
  try {
    ScenarioHeight("loop", 1.0, 0.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.scenario"), std::string::npos);
  }
  Config c;
  c.simulation.scenario = "loop";
  EXPECT_THROW(SimulatedFrameSource(c, RigKind::kStereo), std::invalid_argument);
}

TEST(ScriptedFlight, Figure17FliesAFigureEightOverTheLandmark) {
  Config c;
  c.simulation.scenario = "figure17";
  const ScriptedFlight flight(c.simulation, c.MakeStereoRig().X_BS);
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (double t = 0; t < 20.0; t += 0.1) {
    const Eigen::Vector3d p = flight.At(t).X_WB.translation();
    min_x = std::min(min_x, p.x()), max_x = std::max(max_x, p.x());
    min_y = std::min(min_y, p.y()), max_y = std::max(max_y, p.y());
  }
  EXPECT_NEAR(max_x - min_x, 0.8, 0.06);
  EXPECT_NEAR(max_y - min_y, 0.4, 0.06);
}

TEST(ScriptedFlight, HoverPerturbationsAreSmall) {
  Config c;
  const RigidTransform X_BS = c.MakeStereoRig().X_BS;
  const ScriptedFlight flight(c.simulation, X_BS);
  for (double t = 0; t < 30.0; t += 0.37) {
    const FlightSample s = flight.At(t);
    const Eigen::Vector3d p_WS = (s.X_WB * X_BS).translation();
    EXPECT_LE(std::hypot(p_WS.x(), p_WS.y()), 0.03);
    EXPECT_NEAR(p_WS.z(), c.simulation.hover_height_m, 0.0051);
    EXPECT_DOUBLE_EQ(s.h_setpoint_m, c.simulation.hover_height_m);
  }
}

TEST(SimulatedFrameSource, TruthHeightFollowsTheStaircase) {
  SimulatedFrameSource source(SlowCamera("staircase"), RigKind::kStereo);
  EXPECT_EQ(source.name(), "sim:staircase (stereo)");
  for (int k = 0; k < 10; ++k) {
    const std::optional<FramePair> pair = source.Next();
    ASSERT_TRUE(pair && pair->truth);
    EXPECT_EQ(pair->t_ns, static_cast<std::int64_t>(k) * 1000000000);
    EXPECT_EQ(pair->left.size(), cv::Size(640, 480));
    EXPECT_NEAR(pair->truth->height_m, ScenarioHeight("staircase", 1.5, k), 0.0051) << "t " << k << " s";
    EXPECT_TRUE(pair->truth->landmark_left.in_image);
    EXPECT_TRUE(pair->truth->landmark_right.in_image);
  }
  EXPECT_EQ(source.frames_emitted(), 10);
}

TEST(SimulatedFrameSource, IsDeterministicForASeed) {
  Config c = SlowCamera("hover");
  SimulatedFrameSource a(c, RigKind::kStereo), b(c, RigKind::kStereo);
  c.simulation.seed = 2;
  SimulatedFrameSource other(c, RigKind::kStereo);
  for (int k = 0; k < 3; ++k) {
    const FramePair pa = *a.Next(), pb = *b.Next(), po = *other.Next();
    EXPECT_EQ(cv::norm(pa.left, pb.left, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(pa.right, pb.right, cv::NORM_INF), 0.0);
    EXPECT_EQ(pa.truth->height_m, pb.truth->height_m);
    EXPECT_GT(cv::norm(pa.left, po.left, cv::NORM_L1), 0.0);
  }
}

TEST(SimulatedFrameSource, VergenceHeadsFixateTheLandmarkThroughTheServos) {
  Config c;
  c.simulation.scenario = "step";
  c.simulation.camera_rate_hz = 10.0;
  SimulatedFrameSource source(c, RigKind::kVergence);
  for (int k = 0; k < 60; ++k) {  // through the 0.5 m step at 3 s
    const FramePair pair = *source.Next();
    ASSERT_TRUE(pair.measured && pair.truth && pair.truth->heads);
    EXPECT_EQ(pair.rig, RigKind::kVergence);
    const Eigen::Vector2d centre(319.5, 239.5);
    // The servos lag a moving target a little; at rest they sit on it to a pixel.
    const double tolerance_px = (k > 25 && k < 45) ? 40.0 : 1.0;
    EXPECT_LT((pair.truth->landmark_left.center_px - centre).norm(), tolerance_px) << "frame " << k;
    EXPECT_LT((pair.truth->landmark_right.center_px - centre).norm(), tolerance_px) << "frame " << k;
    // The encoders read the true angle to a quantisation step (no backlash or offset in 14bit).
    EXPECT_NEAR(pair.measured->head1.pan_rad, pair.truth->heads->head1.pan_rad, 4e-4);
    EXPECT_NEAR(pair.measured->head2.tilt_rad, pair.truth->heads->head2.tilt_rad, 4e-4);
  }
}

}  // namespace
}  // namespace qs
