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
#include "app/number_options.h"
#include "core/base/atomic_file.h"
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
  std::optional<long long> seed;  // not given: the config's simulation.seed
};

int Fail(const std::string& message) {
  std::cerr << "quadsight-cli render: " << message << "\n";
  return 2;
}

// The PNG bytes of image, written to a temporary beside path (committed with the others).
void WritePng(AtomicFile* file, const cv::Mat& image) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, bytes);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw OutputError(file->path() + ": cannot encode the image as PNG");
  file->stream().write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

int RunRender(const RenderOptions& o) {
  const std::optional<Config> loaded = LoadConfigOrReport(o.config_path);
  if (!loaded) return 2;
  const Config& config = *loaded;
  const std::uint64_t seed = o.seed ? static_cast<std::uint64_t>(*o.seed) : config.simulation.seed;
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

  // left.png, right.png and truth.json are one group: all three replace earlier ones, or none.
  const std::filesystem::path dir(o.out_dir);
  AtomicFile left((dir / "left.png").string()), right((dir / "right.png").string()),
      json((dir / "truth.json").string());
  WritePng(&left, pair.left);
  WritePng(&right, pair.right);
  json.stream() << FramePairToJson(pair, intrinsics, seed, config.landmark.radius_m);
  CommitAll({&left, &right, &json});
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
  NumberRange height = NumberRange::Between(0.0, 1000.0, "m");
  height.min_inclusive = false;
  app::AddNumber(cmd, "--height", &o->height_m, height, "height of the rig origin above the floor")->required();
  app::AddNumber(cmd, "--x", &o->x_m, NumberRange::Between(-1000.0, 1000.0, "m"), "rig position over the floor, x_W");
  app::AddNumber(cmd, "--y", &o->y_m, NumberRange::Between(-1000.0, 1000.0, "m"), "rig position over the floor, y_W");
  app::AddNumber(cmd, "--roll", &o->roll_rad, NumberRange::Between(-1.5, 1.5, "rad"), "body roll");
  app::AddNumber(cmd, "--pitch", &o->pitch_rad, NumberRange::Between(-1.5, 1.5, "rad"), "body pitch");
  app::AddNumber(cmd, "--yaw", &o->yaw_rad, NumberRange::Between(-6.3, 6.3, "rad"), "body yaw");
  cmd->add_option("--rig", o->rig, "stereo or vergence")->check(CLI::IsMember({"stereo", "vergence"}));
  app::AddInteger(cmd, "--seed", &o->seed, NumberRange::Integer(0, std::nullopt),
                  "noise and texture seed (default: simulation.seed of the config)");
  cmd->add_option("--out", o->out_dir, "output directory (created if missing)")->required();
  cmd->callback([&action, o] { action = [o] { return RunRender(*o); }; });
}

}  // namespace qs::cli
