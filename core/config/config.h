// The quadsight configuration tree: plain structs with in-class defaults (SI units unless the
// name says otherwise), read from and written to YAML with yaml-cpp.
//
// One description per struct (its Fields() template, see field_spec.h) feeds the loader, the
// writer, `quadsight-cli config dump` and the UI. assets/config/default.yaml is the dump of
// these defaults; a test keeps the two equal.
//
// Loading is strict: an unknown key, a value of the wrong type, or a value out of range throws
// ConfigError whose what() is one line "FILE:LINE:COL: section.field: expected ..., got ...".
// Keys that a file leaves out keep their defaults, so a config file may hold only overrides.
#pragma once

#include "core/base/input_error.h"

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"
#include "core/geometry/rigs.h"
#include "core/base/field_spec.h"
#include "core/vision/hsv_thresholds.h"

namespace qs {

class ConfigError : public InputError {
 public:
  // field: dotted path ("camera.fov_x_deg"); may be empty for file-level errors.
  ConfigError(std::string source, int line, int column, std::string field, std::string message);

  const std::string& source() const { return source_; }
  int line() const { return line_; }  // 1-based; 0 when unknown
  int column() const { return column_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string source_, field_, message_;
  int line_, column_;
};

struct CameraConfig {
  int width_px = 640;
  int height_px = 480;
  double fov_x_deg = 60.0;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3 (OpenCV order)

  CameraIntrinsics ToIntrinsics() const;  // square pixels, principal point at the centre

  template <class V>
  void Fields(V& v) {
    v.Field("width_px", width_px, FieldSpec::Closed(16, 8192, "image width (px)"));
    v.Field("height_px", height_px, FieldSpec::Closed(16, 8192, "image height (px)"));
    v.Field("fov_x_deg", fov_x_deg, FieldSpec::Open(0, 180, "horizontal field of view, edge to edge (deg)"));
    v.Field("distortion", distortion, FieldSpec::Closed(-10, 10, "OpenCV k1 k2 p1 p2 k3"));
  }
};

// Where a rig sits on the body: X_BS = translate(offset_m) * DownLookingMount() * R(tilt_deg),
// tilt_deg a Z-Y-X (roll pitch yaw) rotation of the rig about its own axes; all zero looks down.
struct MountConfig {
  std::array<double, 3> offset_m{0, 0, 0};  // p_BS in B (m)
  std::array<double, 3> tilt_deg{0, 0, 0};  // roll pitch yaw of S relative to the down-looking mount

  RigidTransform X_BS() const;

  template <class V>
  void Fields(V& v) {
    v.Field("offset_m", offset_m, FieldSpec::Closed(-5, 5, "rig origin in the body frame, x y z (m)"));
    v.Field("tilt_deg", tilt_deg, FieldSpec::Closed(-180, 180, "rig roll pitch yaw from straight down (deg)"));
  }
};

struct StereoConfig {
  double baseline_m = 0.15;
  MountConfig mount;

  template <class V>
  void Fields(V& v) {
    v.Field("baseline_m", baseline_m, FieldSpec{0, 10, true, false, {}, "distance between the optical centres (m)"});
    v.Section("mount", mount);
  }
};

struct VergenceConfig {
  double separation_m = 0.15;        // D, between the pan pivots
  std::string servo_profile = "14bit";  // encoder and servo model of the heads
  MountConfig mount;

  template <class V>
  void Fields(V& v) {
    v.Field("separation_m", separation_m, FieldSpec{0.001, 10, false, false, {}, "D, distance between the pan pivots (m)"});
    v.Field("servo_profile", servo_profile, FieldSpec::OneOf({"14bit", "ax12", "ideal"}, "servo and encoder model of the heads"));
    v.Section("mount", mount);
  }
};

struct LandmarkConfig {
  double radius_m = 0.10;
  std::array<double, 2> position_m{0, 0};  // centre on the floor, x y in W (m)
  std::array<int, 3> color_bgr{40, 30, 200};

  template <class V>
  void Fields(V& v) {
    v.Field("radius_m", radius_m, FieldSpec{0, 5, true, false, {}, "landmark disk radius (m)"});
    v.Field("position_m", position_m, FieldSpec::Closed(-100, 100, "landmark centre x y in the world frame (m)"));
    v.Field("color_bgr", color_bgr, FieldSpec::Closed(0, 255, "landmark colour, blue green red (0..255)"));
  }
};

struct QuadrotorConfig {
  std::string params = "paper";

  template <class V>
  void Fields(V& v) {
    v.Field("params", params, FieldSpec::OneOf({"paper", "cf2x", "hummingbird"}, "parameter set in assets/quadrotor"));
  }
};

// The flight scenarios simulation.scenario accepts, in the order the UI lists them; what each
// commands is defined in core/sim/scenario.h.
inline const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> names{"hover", "staircase", "step", "figure17"};
  return names;
}

struct SimulationConfig {
  std::string scenario = "hover";
  double hover_height_m = 1.5;
  std::string lighting = "indoor";
  double camera_rate_hz = 30.0;
  double dynamics_rate_hz = 1000.0;
  std::int64_t seed = 1;
  // Exposure to estimate at the controller: one frame period of exposure and USB transfer at
  // 30 Hz (33 ms) plus this pipeline's time for both rigs on one core (measured by fly_bench:
  // see the README), rounded up.
  double vision_latency_s = 0.045;
  std::string imu = "default";  // the simulated AHRS (core/sim/ahrs.h)
  // Faults injected in flight (core/sim/faults.h): "KIND@START[+DURATION][:TARGET][=MAGNITUDE]",
  // comma-separated; "" none. Checked by the world (simulation.faults: ...).
  std::string faults;
  // The rig flown (core/sim/realism.h, docs/error_budget.md): "ideal" (the renderer's perfect rig),
  // "realistic" (every effect of the realistic rig) or a comma-separated list of its effects
  // (calibration, unsync, rolling_shutter, motion_blur, defocus, mjpg, exposure_mismatch, flicker).
  // The config layer cannot see those names: checked by the simulator (simulation.realism: ...).
  std::string realism = "ideal";

  template <class V>
  void Fields(V& v) {
    v.Field("scenario", scenario, FieldSpec::OneOf(ScenarioNames(), "flight the simulated source plays"));
    v.Field("hover_height_m", hover_height_m, FieldSpec::Closed(0.2, 10, "commanded height of the hover scenario (m)"));
    v.Field("lighting", lighting, FieldSpec::OneOf({"indoor", "outdoor"}, "lighting profile of the rendered scene"));
    v.Field("camera_rate_hz", camera_rate_hz, FieldSpec{0, 1000, true, false, {}, "camera frame rate (Hz)"});
    v.Field("dynamics_rate_hz", dynamics_rate_hz, FieldSpec::Closed(100, 100000, "dynamics integration rate (Hz)"));
    v.Field("seed", seed, FieldSpec::Closed(0, 9007199254740992.0, "random seed of noise and textures"));
    v.Field("vision_latency_s", vision_latency_s, FieldSpec::Closed(0, 1, "exposure to estimate at the controller (s)"));
    v.Field("imu", imu, FieldSpec::OneOf({"default", "ideal"}, "simulated IMU the attitude comes from (ideal: no noise or bias)"));
    v.Field("faults", faults, FieldSpec::Any("faults in flight, KIND@START[+DURATION][:TARGET][=MAGNITUDE], comma-separated (docs/faults.md)"));
    v.Field("realism", realism, FieldSpec::Any("rig flown: ideal, realistic, or realistic-rig effects comma-separated (docs/error_budget.md)"));
  }
};

// The rendered world of the simulated source (core/sim/scene.h).
struct SceneConfig {
  std::string floor = "carpet";
  bool distractors = false;

  template <class V>
  void Fields(V& v) {
    v.Field("floor", floor, FieldSpec::OneOf({"carpet", "wood", "tiles"}, "floor texture"));
    v.Field("distractors", distractors, FieldSpec::Any("add orange and pink disks and a red square away from the landmark"));
  }
};

// The simulated camera sensor (core/sim/renderer.h). DN: 8-bit digital numbers.
struct SensorConfig {
  double exposure = 1.0;
  double read_noise_dn = 1.0;
  double shot_noise_dn = 0.04;
  double vignetting = 0.15;
  int jpeg_quality = 0;
  bool motion_blur = false;
  double exposure_time_s = 0.008;
  int supersampling = 8;

  template <class V>
  void Fields(V& v) {
    v.Field("exposure", exposure, FieldSpec{0, 20, true, false, {}, "gain from scene radiance to digital numbers"});
    v.Field("read_noise_dn", read_noise_dn, FieldSpec::Closed(0, 50, "Gaussian read noise, standard deviation (DN)"));
    v.Field("shot_noise_dn", shot_noise_dn, FieldSpec::Closed(0, 10, "shot noise: variance added per DN of signal (DN)"));
    v.Field("vignetting", vignetting, FieldSpec::Closed(0, 0.9, "relative brightness loss in the image corners"));
    v.Field("jpeg_quality", jpeg_quality, FieldSpec::Closed(0, 100, "MJPG compression quality, 0 = off"));
    v.Field("motion_blur", motion_blur, FieldSpec::Any("blur along the image motion during the exposure"));
    v.Field("exposure_time_s", exposure_time_s, FieldSpec::Closed(0, 0.1, "exposure time for motion blur (s)"));
    v.Field("supersampling", supersampling, FieldSpec::Closed(4, 16, "samples per axis at landmark edges"));
  }
};

struct Config {
  CameraConfig camera;
  StereoConfig stereo;
  VergenceConfig vergence;
  LandmarkConfig landmark;
  QuadrotorConfig quadrotor;
  HsvThresholds hsv;
  SceneConfig scene;
  SensorConfig sensor;
  SimulationConfig simulation;

  // Checks that span fields (beyond each field's own range); throws ConfigError without a
  // position (line 0) naming the field.
  void Validate() const;

  StereoRig MakeStereoRig() const;
  VergenceRig MakeVergenceRig() const;

  template <class V>
  void Fields(V& v) {
    v.Section("camera", camera);
    v.Section("stereo", stereo);
    v.Section("vergence", vergence);
    v.Section("landmark", landmark);
    v.Section("quadrotor", quadrotor);
    v.Section("hsv", hsv);
    v.Section("scene", scene);
    v.Section("sensor", sensor);
    v.Section("simulation", simulation);
  }
};

bool operator==(const Config& a, const Config& b);
inline bool operator!=(const Config& a, const Config& b) { return !(a == b); }

// Parses YAML text; source names it in error messages. Throws ConfigError.
Config ParseConfig(const std::string& yaml_text, const std::string& source = "<string>");
// Reads a file; a missing or unreadable file is a ConfigError on the file itself.
Config LoadConfig(const std::string& path);
// YAML of every field, with each field's meaning as a comment. Loading it gives back config.
std::string ConfigToYaml(const Config& config);
// Writes ConfigToYaml to path (through a temporary file, so a failed write loses nothing).
// Throws ConfigError when the file cannot be written.
void SaveConfig(const Config& config, const std::string& path);

}  // namespace qs
