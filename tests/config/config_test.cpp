#include "core/config/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace qs {
namespace {

// Parses text that must be rejected and returns the error.
ConfigError Reject(const std::string& yaml) {
  try {
    ParseConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return ConfigError("", 0, 0, "", "");
}

void ExpectError(const std::string& yaml, int line, const std::string& field, const std::string& words) {
  const ConfigError e = Reject(yaml);
  const std::string what = e.what();
  EXPECT_EQ(e.source(), "test.yaml") << what;
  EXPECT_EQ(e.line(), line) << what;
  EXPECT_EQ(e.field(), field) << what;
  EXPECT_NE(what.find(words), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
  EXPECT_EQ(what.rfind("test.yaml:" + std::to_string(line) + ":", 0), 0u) << what;
}

TEST(Config, DefaultsAreTheDesignsWebcamRig) {
  const Config c;
  c.Validate();
  EXPECT_EQ(c.camera.width_px, 640);
  EXPECT_EQ(c.camera.height_px, 480);
  EXPECT_DOUBLE_EQ(c.camera.fov_x_deg, 60.0);
  EXPECT_DOUBLE_EQ(c.stereo.baseline_m, 0.15);
  EXPECT_DOUBLE_EQ(c.vergence.separation_m, 0.15);
  EXPECT_DOUBLE_EQ(c.landmark.radius_m, 0.10);
  EXPECT_NEAR(c.MakeStereoRig().camera.fx_px, 554.25625842204, 1e-9);
  EXPECT_NEAR(c.MakeVergenceRig().separation_m(), 0.15, 1e-15);
}

TEST(Config, EmptyAndPartialFilesKeepTheDefaults) {
  EXPECT_EQ(ParseConfig(""), Config{});
  EXPECT_EQ(ParseConfig("# nothing\n"), Config{});
  const Config c = ParseConfig("stereo:\n  baseline_m: 0.2\nhsv: {h_lo: 160}\n");
  EXPECT_DOUBLE_EQ(c.stereo.baseline_m, 0.2);
  EXPECT_EQ(c.hsv.h_lo, 160);
  EXPECT_EQ(c.hsv.h_hi, HsvThresholds{}.h_hi);
  EXPECT_EQ(c.camera.width_px, 640);
}

TEST(Config, YamlRoundTripIsExact) {
  Config c;
  c.camera.fov_x_deg = 62.123456789012345;
  c.camera.distortion = {-0.28, 0.09, 1e-3, -7e-4, 0.1 / 3};
  c.stereo.mount.offset_m = {0.01, -0.02, -0.05};
  c.vergence.servo_profile = "ax12";
  c.landmark.color_bgr = {10, 20, 250};
  c.quadrotor.params = "cf2x";
  c.simulation.seed = 123456789012345;
  c.simulation.lighting = "outdoor";
  const Config back = ParseConfig(ConfigToYaml(c));
  EXPECT_EQ(back, c);
  EXPECT_DOUBLE_EQ(back.camera.fov_x_deg, c.camera.fov_x_deg);
  EXPECT_DOUBLE_EQ(back.camera.distortion[4], 0.1 / 3);
  EXPECT_EQ(back.simulation.seed, 123456789012345);
  EXPECT_NE(back, Config{});
}

TEST(Config, SaveAndLoadThroughAFile) {
  Config c;
  c.simulation.hover_height_m = 3.25;
  const std::string path = ::testing::TempDir() + "/qs_config_roundtrip.yaml";
  SaveConfig(c, path);
  EXPECT_EQ(LoadConfig(path), c);
  std::remove(path.c_str());
  EXPECT_THROW(SaveConfig(c, "/nonexistent-dir/x.yaml"), ConfigError);
}

TEST(Config, AssetsDefaultYamlIsTheInClassDefaults) {
  const std::string path = std::string(QS_SOURCE_DIR) + "/assets/config/default.yaml";
  EXPECT_EQ(LoadConfig(path), Config{}) << "regenerate with: quadsight-cli config dump > " << path;
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, ConfigToYaml(Config{}));
}

TEST(Config, RejectsUnknownKeysWithTheirPath) {
  ExpectError("camera:\n  width_px: 640\n  widht_px: 320\n", 3, "camera.widht_px", "unknown key");
  ExpectError("camera:\n  width_px: 640\n  widht_px: 320\n", 3, "camera.widht_px", "width_px");
  ExpectError("cameras: {}\n", 1, "cameras", "unknown key");
  ExpectError("stereo:\n  mount:\n    offset: [0, 0, 0]\n", 3, "stereo.mount.offset", "unknown key");
}

TEST(Config, RejectsWrongTypes) {
  ExpectError("camera:\n  fov_x_deg: wide\n", 2, "camera.fov_x_deg", "expected a number");
  ExpectError("camera:\n  width_px: 640.5\n", 2, "camera.width_px", "expected an integer");
  ExpectError("camera:\n  width_px: [640]\n", 2, "camera.width_px", "got a sequence");
  ExpectError("camera: 3\n", 1, "camera", "expected a mapping");
  ExpectError("camera:\n  distortion: [0, 0, 0]\n", 2, "camera.distortion", "list of 5 values");
  ExpectError("camera:\n  distortion: [0, 0, x, 0, 0]\n", 2, "camera.distortion[2]", "expected a number");
  ExpectError("landmark:\n  color_bgr: [0, 0, 255.5]\n", 2, "landmark.color_bgr[2]", "an integer");
  ExpectError("- camera\n", 1, "", "expected a mapping of sections");
}

TEST(Config, RejectsValuesOutOfRange) {
  ExpectError("camera:\n  fov_x_deg: 180\n", 2, "camera.fov_x_deg", "(0, 180)");
  ExpectError("camera:\n  fov_x_deg: .nan\n", 2, "camera.fov_x_deg", "got '.nan'");
  ExpectError("stereo:\n  baseline_m: 0\n", 2, "stereo.baseline_m", "(0, 10]");
  ExpectError("stereo:\n  baseline_m: -0.15\n", 2, "stereo.baseline_m", "got '-0.15'");
  ExpectError("landmark:\n  radius_m: -0.1\n", 2, "landmark.radius_m", "landmark disk radius");
  ExpectError("hsv:\n  h_hi: 180\n", 2, "hsv.h_hi", "[0, 179]");
  ExpectError("camera:\n  width_px: 99999999999999999999\n", 2, "camera.width_px", "an integer");
  ExpectError("quadrotor:\n  params: crazyflie\n", 2, "quadrotor.params", "one of 'paper', 'cf2x', 'hummingbird'");
  ExpectError("simulation:\n  scenario: 7\n", 2, "simulation.scenario", "got '7'");
}

TEST(Config, RejectsInconsistentFieldsAtTheFieldsLine) {
  ExpectError("hsv:\n  s_lo: 200\n  s_hi: 100\n", 2, "hsv.s_lo", "s_lo <= s_hi");
  ExpectError("simulation:\n  camera_rate_hz: 500\n  dynamics_rate_hz: 200\n", 2,
              "simulation.camera_rate_hz", "no higher than");
  // A cross-field error on defaults the file did not set still names the field.
  const ConfigError e = Reject("hsv:\n  v_lo: 255\n  v_hi: 100\n");
  EXPECT_EQ(e.field(), "hsv.v_lo");
}

TEST(Config, RejectsBrokenYamlAndMissingFiles) {
  const ConfigError e = Reject("camera: [1, 2\n");
  EXPECT_NE(std::string(e.what()).find("invalid YAML"), std::string::npos) << e.what();
  EXPECT_GT(e.line(), 0);
  try {
    LoadConfig("/nonexistent/quadsight.yaml");
    FAIL();
  } catch (const ConfigError& err) {
    EXPECT_EQ(std::string(err.what()).rfind("/nonexistent/quadsight.yaml: no such file", 0), 0u)
        << err.what();
  }
}

TEST(Config, MountTiltTurnsTheRig) {
  Config c;
  c.stereo.mount.tilt_deg = {0, 0, 90};  // yaw the rig a quarter turn about its optical axis
  const RigidTransform X_BS = c.MakeStereoRig().X_BS;
  // The optical axis still points down; the baseline (x_S) now runs along -x_B... rotated 90 deg.
  EXPECT_LT((X_BS.rotation().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((X_BS.rotation().col(0) - DownLookingMount().rotation().col(1)).norm(), 1e-12);
}

}  // namespace
}  // namespace qs
