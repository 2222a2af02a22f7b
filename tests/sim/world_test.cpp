#include "core/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>

namespace qs {
namespace {

QuadParams Cf2x() { return QuadParamsByName("cf2x", std::string(QS_SOURCE_DIR) + "/assets"); }

struct FlightStats {
  double height_rms = 0, offset_rms = 0;
  int frames = 0, fused_valid = 0;
  double last_h = 0;
};

FlightStats Fly(const std::string& scenario, double duration, VisionMode vision, double settle_s = 0.5) {
  Config config;
  WorldOptions o;
  o.scenario = scenario;
  o.duration_s = duration;
  o.vision = vision;
  World world(config, Cf2x(), o);
  FlightStats s;
  double se = 0, so = 0;
  int n = 0;
  while (!world.done()) {
    const WorldFrame& f = world.StepFrame();
    ++s.frames;
    s.fused_valid += f.fused.valid;
    s.last_h = f.h_true_m;
    EXPECT_TRUE(f.state.p_WB.allFinite());
    if (1e-9 * static_cast<double>(f.t_ns) < settle_s) continue;
    se += std::pow(f.h_true_m - f.command.h_m, 2);
    so += f.state.p_WB.head<2>().squaredNorm();
    ++n;
  }
  s.height_rms = std::sqrt(se / n);
  s.offset_rms = std::sqrt(so / n);
  return s;
}

// The check: the visual hover holds 1.5 m within 5 cm RMS with the fused estimator.
TEST(World, VisualHoverHoldsTheHeightOnTheFusedEstimate) {
  const FlightStats s = Fly("hover", 3.0, VisionMode::kFused);
  EXPECT_EQ(s.frames, 90);
  EXPECT_EQ(s.fused_valid, s.frames);
  EXPECT_LT(s.height_rms, 0.05);
  EXPECT_LT(s.height_rms, 0.005);  // what it achieves: millimetres
  EXPECT_LT(s.offset_rms, 0.05);   // and over the landmark
}

TEST(World, AHeightStepIsFlownOnVergenceAlone) {
  const FlightStats s = Fly("step", 6.0, VisionMode::kVergence, 100.0);
  EXPECT_NEAR(s.last_h, 2.0, 0.05);  // 1.5 m, then 2.0 m from t = 2 s
}

TEST(World, IsDeterministicAndRejectsBadOptions) {
  Config config;
  WorldOptions o;
  o.duration_s = 0.5;
  World a(config, Cf2x(), o), b(config, Cf2x(), o);
  while (!a.done()) {
    const WorldFrame& fa = a.StepFrame();
    const WorldFrame& fb = b.StepFrame();
    ASSERT_EQ(fa.fused.h_m, fb.fused.h_m);
    ASSERT_EQ(fa.state.p_WB, fb.state.p_WB);
  }
  o.scenario = "loop";
  EXPECT_THROW(World(config, Cf2x(), o), std::invalid_argument);
  o.scenario = "hover";
  o.duration_s = -1;
  EXPECT_THROW(World(config, Cf2x(), o), std::invalid_argument);
  VisionMode m;
  EXPECT_TRUE(ParseVisionMode("truth", &m));
  EXPECT_EQ(m, VisionMode::kTruth);
  EXPECT_FALSE(ParseVisionMode("lidar", &m));
}

// Rendering each camera only where its tracker and the POC read must change nothing: the same
// estimates and the same flight, bit for bit, as whole frames. Over a lateral flight (the
// trackers' ROIs move) and a climb from 0.5 m (the landmark fills much of the frame, then shrinks).
TEST(World, RegionRenderingGivesTheWholeFramesFlight) {
  Config config;
  for (const auto& [scenario, duration] : {std::pair<std::string, double>{"figure17", 3.5}, {"staircase", 2.5}}) {
    WorldOptions o;
    o.scenario = scenario;
    o.duration_s = duration;
    o.render_regions = true;
    World regions(config, Cf2x(), o);
    o.render_regions = false;
    World whole(config, Cf2x(), o);
    int frames = 0;
    while (!regions.done()) {
      const WorldFrame& a = regions.StepFrame();
      const WorldFrame& b = whole.StepFrame();
      ++frames;
      for (const auto& [ea, eb] : {std::pair{&a.stereo, &b.stereo}, {&a.vergence, &b.vergence},
                                   {&a.monocular, &b.monocular}, {&a.fused, &b.fused}}) {
        ASSERT_EQ(ea->valid, eb->valid) << scenario << " frame " << frames << " " << HeightSourceName(ea->source);
        ASSERT_EQ(ea->h_m, eb->h_m) << scenario << " frame " << frames << " " << HeightSourceName(ea->source);
        ASSERT_EQ(ea->sigma_m, eb->sigma_m) << scenario << " frame " << frames;
      }
      ASSERT_EQ(a.state.p_WB, b.state.p_WB) << scenario << " frame " << frames;
      EXPECT_TRUE(a.stereo.valid && a.vergence.valid) << scenario << " frame " << frames;
    }
    EXPECT_TRUE(whole.done());
    EXPECT_EQ(frames, static_cast<int>(std::ceil(duration * 30 - 1e-6)));
  }
}

TEST(World, FliesTheGroundStationsSimulatedSource) {
  Config config;
  SimulatedFrameSource source(config, RigKind::kStereo);
  source.SetFlight(std::make_unique<WorldFlight>(config, Cf2x(), VisionMode::kFused, &source.scene()));
  std::optional<FramePair> pair;
  for (int k = 0; k < 10; ++k) pair = source.Next();
  ASSERT_TRUE(pair && pair->truth);
  EXPECT_NEAR(pair->truth->height_m, config.simulation.hover_height_m, 0.01);  // the world's hover
  ASSERT_TRUE(source.last_flight());
  EXPECT_EQ(source.last_flight()->h_setpoint_m, config.simulation.hover_height_m);
}

TEST(World, ScenariosCommandWhatTheyPromise) {
  EXPECT_EQ(ScenarioAt("staircase", 0.0, 36, 1.5).h_m, 0.5);
  EXPECT_EQ(ScenarioAt("staircase", 35.9, 36, 1.5).h_m, 4.5);
  EXPECT_EQ(ScenarioAt("step", 1.0, 6, 1.5).h_m, 1.5);
  EXPECT_EQ(ScenarioAt("step", 2.5, 6, 1.5).h_m, 2.0);
  // Past its timeline a scenario repeats (the open-ended ground station).
  EXPECT_EQ(ScenarioAt("staircase", 36.0 + 5.0, 36, 1.5).h_m, 1.0);
  EXPECT_EQ(ScenarioAt("step", 6.0 + 1.0, 6, 1.5).h_m, 1.5);
  EXPECT_EQ(ScenarioAt("figure17", 1.0, 30, 1.5).offset_W.norm(), 0.0);
  EXPECT_NEAR(ScenarioAt("figure17", 7.0, 30, 1.5).offset_W.x(), 0.4, 1e-12);  // a quarter loop in
}

}  // namespace
}  // namespace qs
