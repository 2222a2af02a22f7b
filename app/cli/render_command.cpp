// `quadsight-cli render`: one simulated pose of the stereo or vergence rig, as left.png,
// right.png and truth.json.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "app/cli/command.h"
#include "core/config/config.h"
#include "core/io/truth_json.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/servo.h"

namespace qs::cli {
namespace {

struct RenderOptions {
  std::string config_path;
  double height_m = 0.0;
  double x_m = 0.0, y_m = 0.0, roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
  std::string rig = "stereo";
  std::string out_dir;
  long long seed = -1;  // -1: the config's simulation.seed
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli render: " << message << "\n";
  return 2;
}

bool WritePng(const std::string& path, const cv::Mat& image, std::string* error) {
  try {
    if (cv::imwrite(path, image)) return true;
  } catch (const cv::Exception& e) {
    *error = e.what();
  }
  if (error->empty()) *error = "cannot write " + path;
  return false;
}

int RunRender(const RenderOptions& o) {
  const std::optional<Config> loaded = LoadConfigOrReport(o.config_path);
  if (!loaded) return 2;
  const Config& config = *loaded;
  if (!std::isfinite(o.height_m) || o.height_m <= 0.0) {
    return Fail("--height: expected the rig's height above the floor in metres (> 0), got " + std::to_string(o.height_m));
  }
  const std::uint64_t seed = static_cast<std::uint64_t>(o.seed >= 0 ? o.seed : config.simulation.seed);
  try {
    std::filesystem::create_directories(o.out_dir);
  } catch (const std::filesystem::filesystem_error& e) {
    return Fail("--out: cannot create directory " + o.out_dir + ": " + e.code().message());
  }

  FramePair pair;
  CameraIntrinsics intrinsics;
  try {
    const Scene scene = Scene::FromConfig(config);
    const SensorModel sensor = SensorModel::FromConfig(config.sensor);
    if (o.rig == "stereo") {
      const StereoRig rig = config.MakeStereoRig();
      intrinsics = rig.camera;
      const RigidTransform X_WB =
          BodyPoseForRigHeight(rig.X_BS, o.x_m, o.y_m, o.height_m, o.roll_rad, o.pitch_rad, o.yaw_rad);
      pair = StereoPairSimulator(rig, sensor).Render(scene, X_WB, 0, seed);
    } else {
      const VergenceRig rig = config.MakeVergenceRig();
      intrinsics = rig.camera;
      const RigidTransform X_WB =
          BodyPoseForRigHeight(rig.X_BS, o.x_m, o.y_m, o.height_m, o.roll_rad, o.pitch_rad, o.yaw_rad);
      // The heads verge on the landmark centre; the encoders read it through the servo model.
      const Eigen::Vector3d c_W(scene.landmark.center_W.x(), scene.landmark.center_W.y(), 0.0);
      const Eigen::Vector3d p_SQ = (X_WB * rig.X_BS).inverse() * c_W;
      const auto q1 = rig.head1.FixationAngles(p_SQ), q2 = rig.head2.FixationAngles(p_SQ);
      if (!q1 || !q2) return Fail("the heads cannot fixate the landmark from this pose");
      const HeadAngles truth{*q1, *q2};
      const ServoParams servo = ServoParams::Profile(config.vergence.servo_profile);
      auto measure = [&](const JointAngles& q) {
        return JointAngles{MeasuredAngle(ServoAt(q.pan_rad), servo), MeasuredAngle(ServoAt(q.tilt_rad), servo)};
      };
      const HeadAngles measured{measure(truth.head1), measure(truth.head2)};
      pair = VergencePairSimulator(rig, sensor).Render(scene, X_WB, truth, measured, 0, seed);
    }
  } catch (const std::invalid_argument& e) {
    return Fail(e.what());
  }

  std::string error;
  const std::filesystem::path dir(o.out_dir);
  if (!WritePng((dir / "left.png").string(), pair.left, &error) ||
      !WritePng((dir / "right.png").string(), pair.right, &error)) {
    return Fail(error);
  }
  std::ofstream json((dir / "truth.json").string());
  json << FramePairToJson(pair, intrinsics, seed, config.landmark.radius_m);
  if (!json) return Fail("cannot write " + (dir / "truth.json").string());
  std::cout << "wrote " << (dir / "left.png").string() << ", right.png and truth.json (" << o.rig << " rig, "
            << o.height_m << " m)\n";
  return 0;
}

}  // namespace

void RegisterRenderCommand(CLI::App& app, Action& action) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render the simulated rig at one pose: left.png, right.png and truth.json in --out");
  cmd->add_option("--config", o->config_path, "YAML configuration (default: the built-in defaults)");
  cmd->add_option("--height", o->height_m, "height of the rig origin above the floor (m)")->required();
  cmd->add_option("--x", o->x_m, "rig position over the floor, x_W (m)");
  cmd->add_option("--y", o->y_m, "rig position over the floor, y_W (m)");
  cmd->add_option("--roll", o->roll_rad, "body roll (rad)");
  cmd->add_option("--pitch", o->pitch_rad, "body pitch (rad)");
  cmd->add_option("--yaw", o->yaw_rad, "body yaw (rad)");
  cmd->add_option("--rig", o->rig, "stereo or vergence")->check(CLI::IsMember({"stereo", "vergence"}));
  cmd->add_option("--seed", o->seed, "noise and texture seed (default: simulation.seed of the config)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--out", o->out_dir, "output directory (created if missing)")->required();
  cmd->callback([&action, o] { action = [o] { return RunRender(*o); }; });
}

}  // namespace qs::cli
