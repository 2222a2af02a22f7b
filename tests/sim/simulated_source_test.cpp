#include "core/sim/simulated_source.h"

#include "core/sim/scenario.h"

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

TEST(SimulatedFrameSource, AnUnknownScenarioIsRefused) {
  Config c;
  c.simulation.scenario = "loop";
  EXPECT_THROW(SimulatedFrameSource(c, RigKind::kStereo), std::invalid_argument);
}

TEST(ScriptedFlight, Figure17FliesAFigureEightOverTheLandmark) {
  Config c;
  c.simulation.scenario = "figure17";
  const ScriptedFlight flight(c.simulation, c.MakeStereoRig().X_BS);
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (double t = 2.0; t < 22.0; t += 0.1) {  // one loop, after the 2 s of hover
    const Eigen::Vector3d p = flight.At(t).X_WB.translation();
    min_x = std::min(min_x, p.x()), max_x = std::max(max_x, p.x());
    min_y = std::min(min_y, p.y()), max_y = std::max(max_y, p.y());
  }
  EXPECT_NEAR(max_x - min_x, 0.8, 0.06);
  EXPECT_NEAR(max_y - min_y, 0.2, 0.06);  // the figure eight of scenario.h: y within +-0.1 m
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
  EXPECT_EQ(source.name(), "sim:staircase (stereo), kinematic");
  for (int k = 0; k < 10; ++k) {
    const std::optional<FramePair> pair = source.Next();
    ASSERT_TRUE(pair && pair->truth);
    EXPECT_EQ(pair->t_ns, static_cast<std::int64_t>(k) * 1000000000);
    EXPECT_EQ(pair->left.size(), cv::Size(640, 480));
    EXPECT_NEAR(pair->truth->height_m, ScenarioSmoothHeight("staircase", k, kDefaultScenarioPeriodS, 1.5), 0.0051)
        << "t " << k << " s";
    // What a real rig delivers: both exposure times and an AHRS attitude near the truth.
    EXPECT_EQ(pair->t_left_ns, pair->t_ns);
    EXPECT_EQ(pair->t_right_ns, pair->t_ns);
    ASSERT_TRUE(pair->attitude.valid);
    EXPECT_LT((pair->attitude.R_WB - pair->truth->X_WB.rotation()).norm(), 0.05);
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
  c.simulation.scenario = "staircase";
  c.simulation.camera_rate_hz = 10.0;
  SimulatedFrameSource source(c, RigKind::kVergence);
  for (int k = 0; k < 60; ++k) {  // through the 0.5 m step at 4 s (ramped over 1 s)
    const FramePair pair = *source.Next();
    ASSERT_TRUE(pair.measured && pair.truth && pair.truth->heads);
    EXPECT_EQ(pair.rig, RigKind::kVergence);
    const Eigen::Vector2d centre(319.5, 239.5);
    // The servos lag a moving target a little; at rest they sit on it to a pixel.
    const double tolerance_px = (k > 38 && k < 56) ? 40.0 : 1.0;
    EXPECT_LT((pair.truth->landmark_left.center_px - centre).norm(), tolerance_px) << "frame " << k;
    EXPECT_LT((pair.truth->landmark_right.center_px - centre).norm(), tolerance_px) << "frame " << k;
    // The encoders read the true angle to a quantisation step (no backlash or offset in 14bit).
    EXPECT_NEAR(pair.measured->head1.pan_rad, pair.truth->heads->head1.pan_rad, 4e-4);
    EXPECT_NEAR(pair.measured->head2.tilt_rad, pair.truth->heads->head2.tilt_rad, 4e-4);
  }
}

}  // namespace
}  // namespace qs
