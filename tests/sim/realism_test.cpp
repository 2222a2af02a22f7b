// The realistic rig (core/sim/realism.h): each effect checked against physics or against a
// direct rendering of what it claims to render, and the error budget's shape.
#include "core/sim/realism.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/config/config.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/hover_sweep.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/rig_loop.h"
#include "core/sim/servo.h"

namespace qs {
namespace {

// Centroid (x, y) of the landmark's red in a BGR image: moments of max(0, R - max(G, B)).
Eigen::Vector2d RedCentroid(const cv::Mat& bgr) {
  double m0 = 0, mx = 0, my = 0;
  for (int v = 0; v < bgr.rows; ++v) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(v);
    for (int u = 0; u < bgr.cols; ++u) {
      const double w = std::max(0, static_cast<int>(row[u][2]) - std::max(row[u][0], row[u][1]) - 40);
      m0 += w;
      mx += w * u;
      my += w * v;
    }
  }
  return m0 > 0 ? Eigen::Vector2d(mx / m0, my / m0) : Eigen::Vector2d(-1, -1);
}

Eigen::Vector2d CoverageCentroid(const cv::Mat& coverage) {
  const cv::Moments m = cv::moments(coverage);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

AttitudeSample Level(std::int64_t t_ns, const RigidTransform& X_WB) {
  AttitudeSample a;
  a.t_ns = t_ns;
  a.R_WB = X_WB.rotation();
  a.tilt_sigma_rad = 1e-3;
  a.yaw_sigma_rad = 1e-2;
  a.valid = true;
  return a;
}

TEST(Realism, RotationAboutYShiftsTheDisparityByFocalTimesAngleAndThePipelineKeepsTheNominalRig) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const Pipeline pipeline(config, PipelineOptions{});
  const StereoRig& rig = pipeline.stereo_rig();
  const double angle = 2e-3;  // rad about y_S: f * angle = 1.1 px
  StereoRigError error;
  error.rotation_rad = Eigen::Vector3d(0, angle, 0);
  const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0, 0, 2.0, 0, 0, 0);
  const StereoPairSimulator nominal(rig, SensorModel::Ideal()), rotated(rig, SensorModel::Ideal(), error);
  const FramePair a = nominal.Render(scene, X_WB, 0, 1), b = rotated.Render(scene, X_WB, 0, 1);
  const double d_nominal = RedCentroid(a.left).x() - RedCentroid(a.right).x();
  const double d_rotated = RedCentroid(b.left).x() - RedCentroid(b.right).x();
  // A right camera turned by +angle about its (down) y axis sees the scene moved left by f angle.
  EXPECT_NEAR(d_rotated - d_nominal, rig.camera.fx_px * angle, 0.05 * rig.camera.fx_px * angle);
  EXPECT_NEAR(b.truth->disparity_px - a.truth->disparity_px, rig.camera.fx_px * angle, 0.02);

  // Through SimulatedRigs and the pipeline: the estimator keeps the nominal rig, so its height
  // moves by -h d(d)/d = -h^2 angle / b (5 cm here) instead of staying at the truth.
  RealismProfile only = RealismProfile::Only("calibration");
  RealismDraw draw;
  draw.stereo = error;
  RigLoopOptions options;
  options.parallel = false;
  options.vergence = false;
  SimulatedRigs ideal_rigs(config, pipeline, scene, options, RealismProfile::Ideal(), RealismDraw{});
  SimulatedRigs real_rigs(config, pipeline, scene, options, only, draw);
  EXPECT_EQ(real_rigs.stereo_rig().baseline_m, rig.baseline_m);
  EXPECT_EQ(real_rigs.stereo_rig().camera.fx_px, rig.camera.fx_px);
  PipelineState s0, s1;
  double h0 = 0, h1 = 0;
  auto pose = [&](double) { return X_WB; };
  for (int i = 0; i < 3; ++i) {
    const std::int64_t t = i * 33'333'333;
    const RigLoopFrame f0 = ideal_rigs.StepFlight(pose, Level(t, X_WB), t, 5, 6, 1.0 / 30, &s0);
    const RigLoopFrame f1 = real_rigs.StepFlight(pose, Level(t, X_WB), t, 5, 6, 1.0 / 30, &s1);
    ASSERT_TRUE(f0.stereo && f1.stereo);
    for (const HeightEstimate& e : f0.stereo->estimates)
      if (e.source == HeightSource::kStereo && e.valid) h0 = e.h_m;
    for (const HeightEstimate& e : f1.stereo->estimates)
      if (e.source == HeightSource::kStereo && e.valid) h1 = e.h_m;
  }
  const double expected = -2.0 * 2.0 * angle / rig.baseline_m;
  EXPECT_NEAR(h0, 2.0, 0.002);
  EXPECT_NEAR(h1 - h0, expected, 0.1 * std::abs(expected));
}

TEST(Realism, UnsyncRendersTheRightCameraAtItsOwnTime) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const Pipeline pipeline(config, PipelineOptions{});
  const RealismProfile profile = RealismProfile::Only("unsync");
  const RealismDraw draw = DrawRealism(profile, 1.0 / 30, 42);
  ASSERT_GT(draw.right_delay_s, 0.0);
  ASSERT_LT(draw.right_delay_s, 1.0 / 30);
  RigLoopOptions options;
  options.parallel = false;
  options.regions = false;  // whole frames, to compare with a direct rendering
  SimulatedRigs rigs(config, pipeline, scene, options, profile, draw);
  // Moving sideways at 0.5 m/s: the right camera's pose differs from the left's by 0.5 * delay.
  auto pose = [&](double t) { return BodyPoseForRigHeight(pipeline.stereo_rig().X_BS, 0.5 * t, 0, 1.5, 0, 0, 0); };
  rigs.Start(pose(0));
  PipelineState state;
  const std::int64_t t_ns = 100'000'000;
  const RigLoopFrame f = rigs.StepFlight(pose, Level(t_ns, pose(0.1)), t_ns, 11, 12, 1.0 / 30, &state);
  const std::int64_t delay_ns = std::llround(draw.right_delay_s * 1e9);
  EXPECT_EQ(f.stereo_pair.t_left_ns, t_ns);
  EXPECT_EQ(f.stereo_pair.t_right_ns - f.stereo_pair.t_left_ns, delay_ns);
  EXPECT_EQ(f.vergence_pair.t_right_ns - f.vergence_pair.t_left_ns, delay_ns);

  const StereoPairSimulator direct(pipeline.stereo_rig(), SensorModel::FromConfig(config.sensor));
  const double t_right = 1e-9 * static_cast<double>(t_ns + delay_ns);
  const FramePair at_right = direct.Render(scene, pose(t_right), t_ns + delay_ns, 11);
  const FramePair at_left = direct.Render(scene, pose(0.1), t_ns, 11);
  EXPECT_EQ(cv::norm(f.stereo_pair.right, at_right.right, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f.stereo_pair.left, at_left.left, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(f.stereo_pair.right, at_left.right, cv::NORM_INF), 0.0) << "the delay moved nothing";
}

TEST(Realism, RollingShutterShiftsTheLandmarkBySpeedTimesRowTime) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const CameraIntrinsics k;
  const CameraRenderer renderer(k);
  SensorModel gs = SensorModel::Ideal();
  SensorModel rs = gs;
  rs.row_time_s = 32e-6;
  CameraMotion motion;
  const double speed = 2.0, z = 1.2;  // m/s along x_W (= x_C), m above the floor
  motion.v_WC_W = Eigen::Vector3d(speed, 0, 0);
  const Eigen::Matrix3d R_WC = Eigen::Vector3d(1, -1, -1).asDiagonal();  // looking down, x_C = x_W
  for (double y_m : {0.0, -0.15}) {  // landmark near the centre row, then lower in the image
    const RigidTransform X_WC(R_WC, Eigen::Vector3d(0, y_m, z));
    cv::Mat img, cov_gs, cov_rs;
    renderer.Render(scene, X_WC, gs, 1, &img, &cov_gs, &motion);
    renderer.Render(scene, X_WC, rs, 1, &img, &cov_rs, &motion);
    const Eigen::Vector2d c_gs = CoverageCentroid(cov_gs), c_rs = CoverageCentroid(cov_rs);
    // Row v sees the camera moved by speed * v * row_time: the floor moves by -f that / z px.
    const double expected = -k.fx_px * speed * rs.row_time_s * c_gs.y() / z;
    EXPECT_NEAR(c_rs.x() - c_gs.x(), expected, 0.03 * std::abs(expected)) << "landmark row " << c_gs.y();
    EXPECT_NEAR(c_rs.y(), c_gs.y(), 0.05);
  }
}

TEST(Realism, ProfilesSwitchExactlyTheirEffectsAndValidateNamesTheField) {
  for (const std::string& name : RealismProfile::EffectNames()) {
    const RealismProfile p = RealismProfile::Only(name);
    int on = 0;
    for (const std::string& other : RealismProfile::EffectNames()) on += p.IsOn(other) ? 1 : 0;
    EXPECT_EQ(on, 1) << name;
    EXPECT_TRUE(p.IsOn(name));
    EXPECT_TRUE(RealismProfile::Realistic().IsOn(name));
    EXPECT_FALSE(RealismProfile::Ideal().IsOn(name));
  }
  EXPECT_THROW(RealismProfile::Only("sunspots"), std::invalid_argument);
  auto message = [](RealismProfile p) {
    try {
      p.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  RealismProfile p = RealismProfile::Realistic();
  EXPECT_EQ(message(p), "");
  p.rolling_shutter.row_time_s = -1e-6;
  EXPECT_NE(message(p).find("realism.rolling_shutter.row_time_s"), std::string::npos) << message(p);
  p = RealismProfile::Realistic();
  p.calibration.stereo.rotation_rad.y() = std::nan("");
  EXPECT_NE(message(p).find("rotation_rad.y"), std::string::npos) << message(p);
  p = RealismProfile::Realistic();
  p.unsync.max_offset_frames = 1.5;
  EXPECT_NE(message(p).find("realism.unsync.max_offset_frames"), std::string::npos);
  p = RealismProfile::Realistic();
  p.mjpg.quality = 0;
  EXPECT_NE(message(p).find("realism.mjpg.quality"), std::string::npos);
  p = RealismProfile::Realistic();
  p.flicker.depth = 1.0;
  EXPECT_NE(message(p).find("realism.flicker.depth"), std::string::npos);
}

TEST(Realism, DrawsAreDeterministicAndIndependentOfTheOtherSwitches) {
  const RealismProfile all = RealismProfile::Realistic();
  const RealismDraw a = DrawRealism(all, 1.0 / 30, 7), b = DrawRealism(all, 1.0 / 30, 7), c = DrawRealism(all, 1.0 / 30, 8);
  EXPECT_EQ(a.stereo.rotation_rad, b.stereo.rotation_rad);
  EXPECT_EQ(a.right_delay_s, b.right_delay_s);
  EXPECT_NE(a.stereo.rotation_rad, c.stereo.rotation_rad);
  // Only one effect on: its numbers are those of the all-on draw, the rest neutral.
  const RealismDraw cal = DrawRealism(RealismProfile::Only("calibration"), 1.0 / 30, 7);
  EXPECT_EQ(cal.stereo.rotation_rad, a.stereo.rotation_rad);
  EXPECT_EQ(cal.encoder_offset_rad, a.encoder_offset_rad);
  EXPECT_EQ(cal.right_delay_s, 0.0);
  EXPECT_EQ(cal.right_gain, 1.0);
  const RealismDraw unsync = DrawRealism(RealismProfile::Only("unsync"), 1.0 / 30, 7);
  EXPECT_EQ(unsync.right_delay_s, a.right_delay_s);
  EXPECT_EQ(unsync.stereo.rotation_rad, Eigen::Vector3d::Zero());
  // Over many flights the rotation about y has the profile's standard deviation.
  double s2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) s2 += std::pow(DrawRealism(all, 1.0 / 30, 1000 + i).stereo.rotation_rad.y(), 2);
  EXPECT_NEAR(std::sqrt(s2 / n), all.calibration.stereo.rotation_rad.y(), 0.05 * all.calibration.stereo.rotation_rad.y());
}

TEST(Realism, FlickerGainIsTheMeanOfTheLightOverTheExposure) {
  RealismProfile::Flicker f;
  // Numerical mean of 1 + depth cos(2 pi 100 t + phase) over 8 ms.
  for (double t0 : {0.0, 0.0123, 0.031}) {
    double sum = 0;
    const int n = 8000;
    for (int i = 0; i < n; ++i) {
      const double t = t0 + 0.008 * (i + 0.5) / n;
      sum += 1 + f.depth * std::cos(2 * 3.14159265358979323846 * 100 * t + 0.4);
    }
    EXPECT_NEAR(FlickerGain(f, 0.4, t0, 0.008), sum / n, 1e-6);
  }
  // An exposure of a whole period (10 ms) sees no flicker.
  EXPECT_NEAR(FlickerGain(f, 0.4, 0.0071, 0.010), 1.0, 1e-12);
}

TEST(Realism, BudgetHasARowPerEffectSystemAndHeightAndCalibrationCostsStereoAccuracyFar) {
  const Config config;
  SweepOptions o;
  o.frames = 2;  // 2 flights of 1 scored frame per height
  const std::vector<double> heights{4.5};  // the CLI test (tests/cli/sweep_budget.cmake) flies two
  int last = 0;
  const std::vector<BudgetRow> rows = RunErrorBudget(config, heights, o, 2, [&](int done, int total) {
    EXPECT_EQ(total, 10);
    last = done;
  });
  EXPECT_EQ(last, 10);
  const std::vector<std::string> effects = BudgetEffects();
  ASSERT_EQ(effects.size(), 10u);
  ASSERT_EQ(rows.size(), effects.size() * heights.size() * 4);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].effect, effects[i / 4]);
    EXPECT_EQ(rows[i].row.h_true_m, 4.5);
    seen.insert(rows[i].effect + "/" + rows[i].row.system);
  }
  EXPECT_EQ(seen.size(), 40u);
  auto rmse = [&](const std::string& effect, const std::string& system, double h) {
    for (const BudgetRow& b : rows)
      if (b.effect == effect && b.row.system == system && b.row.h_true_m == h) return b.row.rmse_m;
    return -1.0;
  };
  // Two draws of the calibration error at 4.5 m: centimetres, where the ideal
  // rig is at millimetres.
  EXPECT_GT(rmse("calibration", "stereo", 4.5), 3 * rmse("ideal", "stereo", 4.5));
  EXPECT_GT(rmse("calibration", "stereo", 4.5), 0.01);
  // Deterministic for the seed.
  SweepProfile profile = SweepProfile::Named("realistic", config);
  const Scene scene = Scene::FromConfig(config);
  const std::vector<SweepRow> a = RunSweepHeight(config, scene, profile, 1.0, o);
  const std::vector<SweepRow> b = RunSweepHeight(config, scene, profile, 1.0, o);
  ASSERT_EQ(a.size(), 4u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rmse_m, b[i].rmse_m);
}

TEST(Realism, RegionsWithBlurDefocusAndMjpgHoldTheWholeFramesBytes) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const CameraRenderer renderer{CameraIntrinsics{}};
  SensorModel s = SensorModel::FromConfig(config.sensor);
  s.motion_blur = true;
  s.exposure_time_s = 0.008;
  s.defocus_sigma_px = 0.7;
  s.jpeg_quality = 80;
  s.row_time_s = 32e-6;
  CameraMotion motion;
  motion.v_WC_W = Eigen::Vector3d(0.4, 0.2, 0);
  const RigidTransform X_WC(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(0.02, 0.01, 1.0));
  cv::Mat whole, part;
  renderer.Render(scene, X_WC, s, 3, &whole, nullptr, &motion);
  const cv::Rect region(250, 170, 140, 130);
  renderer.Render(scene, X_WC, s, 3, &part, nullptr, &motion, region);
  cv::Mat diff;
  cv::absdiff(whole(region), part(region), diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  EXPECT_LE(max_diff, 1.0);
  EXPECT_LT(cv::countNonZero(diff.reshape(1)), static_cast<int>(0.01 * region.area() * 3));
  EXPECT_EQ(cv::countNonZero(part(cv::Rect(0, 0, 200, 100)).reshape(1)), 0) << "outside the region stays zero";
}

TEST(Realism, ExposureMismatchAndFlickerScaleTheRightCamerasChannels) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  const CameraRenderer renderer{CameraIntrinsics{}};
  const SensorModel base = SensorModel::Ideal();
  const RealismProfile profile = RealismProfile::Only("exposure_mismatch");
  const RealismDraw draw = DrawRealism(profile, 1.0 / 30, 5);
  const SensorModel left = RealisticSensor(base, profile, draw, 0, 0.0);
  const SensorModel right = RealisticSensor(base, profile, draw, 1, 0.0);
  EXPECT_EQ(left.exposure, base.exposure);
  const RigidTransform X_WC(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(0.4, 0.3, 1.0));
  cv::Mat a, b;
  renderer.Render(scene, X_WC, left, 1, &a);
  renderer.Render(scene, X_WC, right, 1, &b);
  const cv::Scalar ma = cv::mean(a), mb = cv::mean(b);
  for (int c = 0; c < 3; ++c) {
    // The floor is far from saturation: each channel's mean scales by the gain times its own.
    EXPECT_NEAR(mb[c] / ma[c], draw.right_gain * draw.right_channel_gain_bgr[c], 0.01) << "channel " << c;
  }
  // Flicker: both cameras, by the light's mean over their own exposure.
  const RealismProfile flicker = RealismProfile::Only("flicker");
  const RealismDraw fd = DrawRealism(flicker, 1.0 / 30, 5);
  const SensorModel f0 = RealisticSensor(base, flicker, fd, 0, 0.010);
  EXPECT_NEAR(f0.exposure / base.exposure, FlickerGain(flicker.flicker, fd.flicker_phase_rad, 0.010, 0.008), 1e-12);
  // The documented amplitude (docs/error_budget.md): +-4.7 % after an 8 ms exposure of 20 % flicker.
  double peak = 0;
  for (int i = 0; i < 1000; ++i) peak = std::max(peak, std::abs(FlickerGain(flicker.flicker, 0.0, i * 1e-5, 0.008) - 1.0));
  EXPECT_NEAR(peak, 0.047, 0.0005);
}

std::string ParseError(const std::string& text) {
  try {
    RealismProfile::Parse(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// simulation.realism: "ideal", "realistic" or effects, each once; Name() reads back as the same
// switches for every one of the 256 subsets.
TEST(RealismConfig, ParsesIdealRealisticAndEveryListOfEffects) {
  const std::vector<std::string>& names = RealismProfile::EffectNames();
  for (const std::string& n : names) {
    EXPECT_FALSE(RealismProfile::Parse("ideal").IsOn(n));
    EXPECT_TRUE(RealismProfile::Parse("realistic").IsOn(n));
  }
  const RealismProfile two = RealismProfile::Parse(" unsync , calibration");
  for (const std::string& n : names) EXPECT_EQ(two.IsOn(n), n == "unsync" || n == "calibration") << n;
  EXPECT_EQ(two.Name(), "calibration,unsync");
  EXPECT_EQ(two.Describe(), "calibration, unsync");
  EXPECT_EQ(RealismProfile::Parse("ideal").Describe(), "ideal");
  EXPECT_EQ(RealismProfile::Realistic().Describe().rfind("realistic (calibration, unsync, rolling_shutter,", 0), 0u)
      << RealismProfile::Realistic().Describe();
  for (unsigned mask = 0; mask < (1u << names.size()); ++mask) {
    std::string list;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (!(mask >> i & 1u)) continue;
      list += (list.empty() ? "" : ",") + names[i];
    }
    const RealismProfile parsed = RealismProfile::Parse(list.empty() ? "ideal" : list);
    const RealismProfile again = RealismProfile::Parse(parsed.Name());
    for (std::size_t i = 0; i < names.size(); ++i) {
      EXPECT_EQ(parsed.IsOn(names[i]), (mask >> i & 1u) != 0) << list;
      EXPECT_EQ(again.IsOn(names[i]), parsed.IsOn(names[i])) << parsed.Name();
    }
    if (mask == (1u << names.size()) - 1) {
      EXPECT_EQ(parsed.Name(), "realistic");
    }
  }
}

TEST(RealismConfig, RejectsUnknownEmptyAndRepeatedNamesNamingTheWordAndTheEffects) {
  for (const auto& [text, word] : std::vector<std::pair<std::string, std::string>>{
           {"sunspots", "'sunspots'"},
           {"calibration,sunspots", "'sunspots'"},
           {"Calibration", "'Calibration'"},
           {"ideal,calibration", "'ideal'"},
           {"realistic,mjpg", "'realistic'"},
           {"", "empty"},
           {"   ", "empty"},
           {"calibration,", "empty name"},
           {",unsync", "empty name"},
           {"mjpg,,flicker", "empty name"},
           {"mjpg,flicker,mjpg", "'mjpg' twice"}}) {
    const std::string m = ParseError(text);
    ASSERT_FALSE(m.empty()) << "'" << text << "' was accepted";
    EXPECT_NE(m.find(word), std::string::npos) << m;
    for (const std::string& n : RealismProfile::EffectNames()) EXPECT_NE(m.find(n), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

// The config field: the loader takes any string (it cannot see the names), CheckConfigRealism
// names the file and the field; a YAML list is refused by the loader.
TEST(RealismConfig, TheConfigFieldIsCheckedWhereTheSimulatorIsVisible) {
  EXPECT_EQ(Config{}.simulation.realism, "ideal");
  const Config good = ParseConfig("simulation:\n  realism: calibration, rolling_shutter\n", "good.yaml");
  EXPECT_EQ(good.simulation.realism, "calibration, rolling_shutter");
  EXPECT_NO_THROW(CheckConfigRealism(good, "good.yaml"));
  EXPECT_TRUE(RealismOfConfig(good).rolling_shutter.on);
  EXPECT_FALSE(RealismOfConfig(good).unsync.on);
  EXPECT_EQ(ParseConfig(ConfigToYaml(good)), good);  // written and read back
  const Config bad = ParseConfig("simulation:\n  realism: calibration,sunspot\n", "bad.yaml");
  try {
    CheckConfigRealism(bad, "bad.yaml");
    ADD_FAILURE() << "sunspot accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("bad.yaml: simulation.realism: expected ideal, realistic or", 0), 0u) << m;
    EXPECT_NE(m.find("'sunspot'"), std::string::npos) << m;
    EXPECT_NE(m.find("exposure_mismatch"), std::string::npos) << m;
  }
  EXPECT_THROW(RealismOfConfig(bad), std::invalid_argument);
  EXPECT_THROW(ParseConfig("simulation:\n  realism: [calibration]\n"), ConfigError);
}

// One function tells both the sweep and the world what a calibration would: the profile's
// uncertainty and the mount's backlash on top of the servo profile's encoder.
TEST(RealismConfig, TheCalibrationTheRealisticRigTellsThePipeline) {
  PipelineOptions base;
  base.poc_surface = false;
  PipelineOptions ideal = base;
  ApplyRealismCalibration(RealismProfile::Parse("unsync,mjpg"), "14bit", &ideal);
  EXPECT_FALSE(ideal.encoder.has_value());
  EXPECT_FALSE(ideal.stereo_uncertainty.known());
  EXPECT_FALSE(ideal.poc_surface);
  const RealismProfile cal = RealismProfile::Parse("calibration");
  for (const std::string servo : {"14bit", "ax12"}) {
    PipelineOptions o = base;
    ApplyRealismCalibration(cal, servo, &o);
    ASSERT_TRUE(o.encoder.has_value());
    EXPECT_DOUBLE_EQ(o.encoder->backlash_rad, ServoParams::Profile(servo).encoder().backlash_rad + cal.calibration.backlash_rad);
    EXPECT_EQ(o.stereo_uncertainty.rotation_rad, cal.calibration.stereo.rotation_rad);
    EXPECT_EQ(o.heads_uncertainty.encoder_offset_rad, cal.calibration.heads.encoder_offset_rad);
    EXPECT_FALSE(o.poc_surface);
  }
  const SweepProfile realistic = SweepProfile::Named("realistic", Config{});
  const PipelineOptions swept = realistic.pipeline_options();
  ASSERT_TRUE(swept.encoder.has_value());
  PipelineOptions fourteen = base;
  ApplyRealismCalibration(cal, "14bit", &fourteen);
  EXPECT_DOUBLE_EQ(swept.encoder->backlash_rad, fourteen.encoder->backlash_rad);
}

}  // namespace
}  // namespace qs
