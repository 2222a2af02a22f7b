// quadsight: the ground station (GUI). Parses options, loads the config, runs the window loop.
// Exit codes: 0 normal, 2 bad usage, bad config or no display (one line on stderr).
#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/frame_allocator.h"
#include "app/number_options.h"
#include "core/sim/faults.h"
#include "core/sim/realism.h"
#include "core/config/config.h"
#include "core/io/video_file.h"
#include "ui/calibration_session.h"
#include "ui/device_choices.h"
#include "hw/station_sources.h"
#include "ui/ground_station.h"

namespace {

// --source cameras|heads with --cameras/--calib/--hid, composed into the spec the Devices panel
// would compose (ui/device_choices.h). Without --cameras: the first two capture devices found.
// Throws std::invalid_argument with the one line to print.
std::string LiveSourceSpec(const std::string& kind, const std::string& cameras, const std::string& calib,
                           const std::string& hid, const qs::ui::EnumerateDevices& enumerate) {
  qs::ui::DeviceChoices c;
  c.rig = kind == "heads" ? qs::ui::LiveRig::kHeads : qs::ui::LiveRig::kStereoPair;
  // Size, rate and FOURCC: the source's defaults, as quadsight-cli composes the same flags.
  c.width_px = c.height_px = 0;
  c.fps = 0.0;
  c.fourcc.clear();
  c.calib_path = calib;
  if (!hid.empty()) c.hid = hid;
  if (!cameras.empty()) {
    const auto comma = cameras.find(',');
    if (comma == std::string::npos || cameras.find(',', comma + 1) != std::string::npos)
      throw std::invalid_argument("--cameras: expected two cameras LEFT,RIGHT (a /dev/video path or an index), got '" + cameras + "'");
    c.left = cameras.substr(0, comma);
    c.right = cameras.substr(comma + 1);
  } else if (kind == "cameras" || c.hid != "sim") {
    std::vector<std::string> found;
    if (enumerate) {
      for (const qs::CameraInfo& info : enumerate().cameras) {
        if (info.capture && info.error.empty()) found.push_back(info.path);
      }
    }
    if (found.size() < 2)
      throw std::invalid_argument("--source " + kind + ": name the two cameras with --cameras LEFT,RIGHT (" +
                                  std::to_string(found.size()) + " capture devices found)");
    c.left = found[0];
    c.right = found[1];
  }
  return qs::ui::ComposeSourceSpec(c).ToString();
}

}  // namespace

int main(int argc, char** argv) {
  qs::app::KeepFrameBuffersInHeap();
  // Nothing raw on the terminal: OpenCV's and FFmpeg's logs off (io/video_file.h).
  qs::QuietVideoLogs();
  CLI::App app{"quadsight: ground station for camera-only height estimation of an indoor quadrotor"};
  app.set_version_flag("--version", std::string("quadsight ") + QS_VERSION);
  qs::ui::GroundStationOptions options;
  app.add_option("--config", options.config_path, "YAML configuration (defaults: assets/config/default.yaml)");
  std::string scenario;
  app.add_option("--scenario", scenario, "Flight the simulated source plays (default: simulation.scenario of the config)")
      ->check(CLI::IsMember(qs::ScenarioNames()));
  app.add_option("--source", options.source, "Frame source: sim (the default: the dynamics world), sim:kinematic, "
                                             "sim:stereo|vergence|truth (what the world flies on), replay:F.qsdb (a recorded session), "
                                             "cameras (a camera pair: --cameras, --calib), heads (pan-tilt heads: --hid, --cameras), "
                                             "or a full live spec such as videos:a.avi,b.avi;calib=F");
  std::string cameras, calib, hid;
  app.add_option("--cameras", cameras, "--source cameras|heads: the two cameras LEFT,RIGHT (default: the first two found)");
  app.add_option("--calib", calib, "--source cameras: the stereo calibration file (OpenCV or ROS)");
  app.add_option("--hid", hid, "--source heads: the pan-tilt controller, sim (the default) or /dev/hidrawN");
  app.add_flag("--devices-panel", options.devices_panel, "Open the Devices panel at start");
  app.add_option("--calibration-wizard", options.calibration_wizard_dir,
                 "Open the calibration wizard on a folder of leftNN/rightNN chessboard pairs; with --frames it "
                 "captures every pair and calibrates before the last frame");
  std::string board = "9x6";
  double square_m = 0.025;
  app.add_option("--board", board, "Calibration wizard: inner corners per row x per column (default 9x6)");
  qs::app::AddNumber(&app, "--square", &square_m, [] {
    qs::NumberRange r = qs::NumberRange::Between(0.0, 1.0, "m");
    r.min_inclusive = false;
    return r;
  }(),
                     "Calibration wizard: side of a chessboard square (default 0.025)");
  std::string rig = "stereo";
  app.add_option("--rig", rig, "Camera rig of the simulated source: stereo or vergence")
      ->check(CLI::IsMember({"stereo", "vergence"}));
  qs::app::AddInteger(&app, "--frames", &options.frames, qs::NumberRange::Integer(0, 1000000000),
                      "Quit after N frames (0: run until the window closes)");
  app.add_option("--screenshot", options.screenshot_path, "Write the last frame as PNG (with --frames)");
  app.add_option("--record", options.record_path, "Record a session into this file (.qsdb) from the start");
  qs::app::AddNumber(&app, "--seek", &options.seek_s, qs::NumberRange::NonNegative("s"),
                     "A replayed source (--source replay:F.qsdb): start at S seconds from its first frame");
  app.add_flag("--stats", options.stats, "Print frame time median and p95 on exit");
  qs::app::AddNumber(&app, "--max-fps", &options.max_fps, qs::NumberRange::Between(0.0, 1000.0, "Hz"),
                     "Draw at most N frames per second, leaving the CPU to the pipeline (0: no limit)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "quadsight: " << e.what() << " (see quadsight --help)\n";
    return 2;
  }
  if (!options.screenshot_path.empty() && options.frames == 0) {
    std::cerr << "quadsight: --screenshot needs --frames N (the screenshot is of the last frame)\n";
    return 2;
  }
  // The live devices: the V4L2 and HID lists and the live source kinds (hw/station_sources.h).
  options.enumerate_devices = [] {
    qs::ui::DeviceLists lists;
    try {
      const qs::DeviceLists found = qs::EnumerateDevices();
      lists.cameras = found.cameras;
      lists.hid = found.hid;
    } catch (const std::exception& e) {
      lists.error = e.what();
    }
    return lists;
  };
  options.register_sources = [](qs::SourceRegistry* registry) { qs::RegisterLiveSources(registry); };
  try {
    try {
      options.calibration_board.inner_corners = qs::ui::ParseBoardCorners(board);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--") + e.what());  // "--board: expected ..."
    }
    options.calibration_board.square_m = square_m;
    const std::string kind = options.source.substr(0, options.source.find(':'));
    if (options.source == "cameras" || options.source == "heads") {
      if (!calib.empty() && options.source == "heads")
        throw std::invalid_argument("--calib: the heads take no stereo calibration (it is for --source cameras)");
      if (!hid.empty() && options.source == "cameras") throw std::invalid_argument("--hid: only with --source heads");
      options.source = LiveSourceSpec(options.source, cameras, calib, hid, options.enumerate_devices);
    } else if (!cameras.empty() || !calib.empty() || !hid.empty()) {
      throw std::invalid_argument(std::string(!cameras.empty() ? "--cameras" : !calib.empty() ? "--calib" : "--hid") +
                                  ": only with --source cameras or heads (a full spec carries its own options)");
    }
    if (kind == "heads") rig = "vergence";
    if (!options.calibration_wizard_dir.empty()) options.calibration_auto = options.frames > 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "quadsight: " << e.what() << "\n";
    return 2;
  }
  try {
    if (!options.config_path.empty()) {
      options.config = qs::LoadConfig(options.config_path);
      qs::CheckConfigFaults(options.config, options.config_path);
      qs::CheckConfigRealism(options.config, options.config_path);
    }
    if (!scenario.empty()) options.config.simulation.scenario = scenario;
    options.rig = rig == "vergence" ? qs::RigKind::kVergence : qs::RigKind::kStereo;
  } catch (const qs::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return qs::ui::RunGroundStation(options);
}
