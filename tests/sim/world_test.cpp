#include "core/sim/world.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace qs {
namespace {

QuadParams Cf2x() { return QuadParamsByName("cf2x", std::string(QS_SOURCE_DIR) + "/assets"); }

struct FlightStats {
  double height_rms = 0, offset_rms = 0;
  int frames = 0, fused_valid = 0;
  double last_h = 0;
};

FlightStats Fly(const std::string& scenario, double duration, VisionMode vision, double settle_s = 0.5,
               double period_s = 0.0) {
  Config config;
  WorldOptions o;
  o.scenario = scenario;
  o.duration_s = duration;
  o.scenario_period_s = period_s;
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
  const FlightStats s = Fly("step", 6.0, VisionMode::kVergence, 100.0, 6.0);
  EXPECT_NEAR(s.last_h, 2.0, 0.05);  // 1.5 m, then 2.0 m from t = 2 s (a third of the period)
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
    o.scenario_period_s = 18.0;  // the staircase climbs from 0.5 m at 2 s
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

// The ground station's simulated source is the world that `fly` runs: the same setpoints, the
// same flight, frame by frame, and the pairs it shows are those the world flew on.
TEST(World, TheGroundStationsSourceFliesWhatFlyFlies) {
  for (const std::string scenario : {"staircase", "figure17"}) {
    Config config;
    config.simulation.scenario = scenario;
    WorldFrameSource source(config, Cf2x(), RigKind::kStereo);
    EXPECT_EQ(source.name(), "sim:" + scenario + " (stereo), dynamics on fused");
    WorldOptions o;  // as quadsight-cli fly --scenario NAME sets them
    o.scenario = scenario;
    o.duration_s = 5.0;
    World fly(config, Cf2x(), o);
    int frames = 0;
    while (!fly.done()) {
      const WorldFrame& f = fly.StepFrame();
      const std::optional<FramePair> pair = source.Next();
      ASSERT_TRUE(pair && source.last_frame());
      const WorldFrame& g = *source.last_frame();
      ASSERT_EQ(f.t_ns, g.t_ns);
      ASSERT_EQ(f.command.h_m, g.command.h_m) << scenario << " frame " << frames;
      ASSERT_EQ(f.command.offset_W, g.command.offset_W) << scenario << " frame " << frames;
      ASSERT_EQ(f.fused.h_m, g.fused.h_m) << scenario << " frame " << frames;
      ASSERT_EQ(f.state.p_WB, g.state.p_WB) << scenario << " frame " << frames;
      ASSERT_TRUE(pair->truth);
      EXPECT_EQ(pair->truth->height_m, g.h_true_m);
      EXPECT_FALSE(pair->left.empty());
      ++frames;
    }
    EXPECT_EQ(frames, 150);
  }
}

// The estimators and the controller get the AHRS's attitude, not the truth: off by a fraction
// of a degree, and a vision estimate reaches the controller vision_latency_s after its exposure.
TEST(World, FliesOnTheAhrsAttitudeWithVisionLatency) {
  Config config;
  WorldOptions o;
  o.duration_s = 2.0;
  World world(config, Cf2x(), o);
  double max_tilt_error = 0.0, sum_tilt_error = 0.0;
  int n = 0;
  while (!world.done()) {
    const WorldFrame& f = world.StepFrame();
    ASSERT_TRUE(f.attitude.valid);
    const double e = Eigen::AngleAxisd(f.attitude.R_WB.transpose() * f.state.q_WB.toRotationMatrix()).angle();
    max_tilt_error = std::max(max_tilt_error, e);
    sum_tilt_error += e;
    ++n;
  }
  EXPECT_GT(sum_tilt_error / n, 1e-5);                      // not the truth
  EXPECT_LT(max_tilt_error, 3.0 * 3.14159265358979 / 180);  // but within a few degrees (yaw drifts)
  // With no latency the flight differs: the controller acts on each estimate sooner.
  Config instant = config;
  instant.simulation.vision_latency_s = 0.0;
  World a(config, Cf2x(), o), b(instant, Cf2x(), o);
  bool differ = false;
  while (!a.done()) differ = a.StepFrame().state.p_WB != b.StepFrame().state.p_WB || differ;
  EXPECT_TRUE(differ);
}


// simulation.realism "realistic" (core/sim/realism.h) flown: the craft holds the hover on the
// fused estimate of a rig with a calibration error, unsynchronised rolling-shutter cameras, blur,
// defocus, MJPG, mismatched exposures and flicker; the estimate stays valid and its error within
// a few of its own sigma (the calibration's bias is in sigma, so it is not averaged away).
TEST(World, FliesTheRealisticRigAndTheFusedSigmaCoversTheError) {
  Config config;
  config.simulation.realism = "realistic";
  WorldOptions o;
  o.duration_s = 4.0;
  World world(config, Cf2x(), o);
  ASSERT_EQ(world.realism().Name(), "realistic");
  EXPECT_GT(world.realism_draw().right_delay_s, 0.0);  // the right camera exposes later
  double se_cmd = 0, sz2 = 0, max_z = 0, se_fused = 0;
  int n = 0, valid = 0;
  while (!world.done()) {
    const WorldFrame& f = world.StepFrame();
    ASSERT_TRUE(f.state.p_WB.allFinite());
    for (const HeightEstimate* e : {&f.stereo, &f.vergence, &f.monocular, &f.fused}) {
      if (e->valid) {
        ASSERT_TRUE(std::isfinite(e->h_m) && std::isfinite(e->sigma_m) && e->sigma_m > 0) << HeightSourceName(e->source);
      }
    }
    if (1e-9 * static_cast<double>(f.t_ns) < 1.0) continue;  // take-off transient and the filter's start
    ++n;
    se_cmd += std::pow(f.h_true_m - f.command.h_m, 2);
    if (!f.fused.valid) continue;
    ++valid;
    const double err = f.fused.h_m - f.h_true_m, z = err / f.fused.sigma_m;
    se_fused += err * err;
    sz2 += z * z;
    max_z = std::max(max_z, std::abs(z));
  }
  ASSERT_GT(valid, 0);
  const double rms_cmd = std::sqrt(se_cmd / n), rms_fused = std::sqrt(se_fused / valid), rms_z = std::sqrt(sz2 / valid);
  // Seed 1: 2.2 mm from the command, fused 1.8 mm RMS, z RMS 0.35 (max 0.87), 90 of 90 valid.
  EXPECT_GE(valid, n * 9 / 10);
  EXPECT_LT(rms_cmd, 0.05);
  EXPECT_LT(rms_fused, 0.02);  // the budget's fused at 1.75 m: 1.2 cm
  EXPECT_LT(rms_z, 3.0);
  EXPECT_LT(max_z, 5.0);
  EXPECT_LT(rms_fused / rms_z, 0.02);  // and sigma (about rms / z) not inflated to cover anything
}

// "ideal" is every earlier flight: a config that names it flies exactly as one without the field;
// one effect on changes the estimates (the field reaches the world).
TEST(World, TheIdealRigIsTheFlightWithoutTheField) {
  const Config none = ParseConfig("simulation:\n  seed: 3\n");
  const Config ideal = ParseConfig("simulation:\n  seed: 3\n  realism: ideal\n");
  Config calibration = ideal;
  calibration.simulation.realism = "calibration";
  WorldOptions o;
  o.duration_s = 1.0;
  World a(none, Cf2x(), o), b(ideal, Cf2x(), o), c(calibration, Cf2x(), o);
  EXPECT_EQ(b.realism().Name(), "ideal");
  bool differ = false;
  while (!a.done()) {
    const WorldFrame& fa = a.StepFrame();
    const WorldFrame& fb = b.StepFrame();
    const WorldFrame& fc = c.StepFrame();
    for (const auto& [ea, eb] : {std::pair{&fa.stereo, &fb.stereo}, {&fa.vergence, &fb.vergence},
                                 {&fa.monocular, &fb.monocular}, {&fa.fused, &fb.fused}}) {
      ASSERT_EQ(ea->valid, eb->valid);
      ASSERT_EQ(ea->h_m, eb->h_m) << HeightSourceName(ea->source);
      ASSERT_EQ(ea->sigma_m, eb->sigma_m) << HeightSourceName(ea->source);
    }
    ASSERT_EQ(fa.state.p_WB, fb.state.p_WB);
    differ = differ || fc.stereo.h_m != fa.stereo.h_m;
  }
  EXPECT_TRUE(differ);
  Config bad = ideal;
  bad.simulation.realism = "sunspots";
  EXPECT_THROW(World(bad, Cf2x(), o), std::invalid_argument);
}

// The ground station's source says which rig it flies and gives the station's pipeline the
// calibration's uncertainty, as a live pair's calibration file does.
TEST(World, TheStationsSourceNamesTheRealisticRig) {
  Config config;
  WorldFrameSource ideal(config, Cf2x(), RigKind::kStereo);
  EXPECT_EQ(ideal.stereo_uncertainty(), nullptr);
  EXPECT_FALSE(ideal.stereo_rig().has_value());
  config.simulation.realism = "calibration,unsync";
  WorldFrameSource realistic(config, Cf2x(), RigKind::kStereo);
  EXPECT_EQ(realistic.name(), "sim:hover (stereo), dynamics on fused, rig calibration,unsync");
  ASSERT_NE(realistic.stereo_uncertainty(), nullptr);
  EXPECT_TRUE(realistic.stereo_uncertainty()->known());
  ASSERT_TRUE(realistic.stereo_rig().has_value());
  EXPECT_EQ(realistic.stereo_rig()->baseline_m, config.stereo.baseline_m);  // the nominal rig, not the drawn one
}

}  // namespace
}  // namespace qs
