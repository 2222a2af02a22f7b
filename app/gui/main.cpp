// quadsight: the ground station (GUI). Parses options, loads the config, runs the window loop.
// Exit codes: 0 normal, 2 bad usage, bad config or no display (one line on stderr).
#include <CLI/CLI.hpp>
#include <iostream>

#include "app/frame_allocator.h"
#include "core/config/config.h"
#include "ui/ground_station.h"

int main(int argc, char** argv) {
  qs::app::KeepFrameBuffersInHeap();
  CLI::App app{"quadsight: ground station for camera-only height estimation of an indoor quadrotor"};
  app.set_version_flag("--version", std::string("quadsight ") + QS_VERSION);
  qs::ui::GroundStationOptions options;
  app.add_option("--config", options.config_path, "YAML configuration (defaults: assets/config/default.yaml)");
  std::string scenario;
  app.add_option("--scenario", scenario, "Flight the simulated source plays (default: simulation.scenario of the config)")
      ->check(CLI::IsMember(qs::ScenarioNames()));
  app.add_option("--source", options.source, "Frame source: sim (the default: the dynamics world), sim:kinematic, "
                                             "sim:stereo|vergence|truth (what the world flies on), replay:F.qsdb (a recorded session)");
  std::string rig = "stereo";
  app.add_option("--rig", rig, "Camera rig of the simulated source: stereo or vergence")
      ->check(CLI::IsMember({"stereo", "vergence"}));
  app.add_option("--frames", options.frames, "Quit after N frames (0: run until the window closes)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--screenshot", options.screenshot_path, "Write the last frame as PNG (with --frames)");
  app.add_option("--record", options.record_path, "Record a session into this file (.qsdb) from the start");
  double seek_s = -1.0;
  app.add_option("--seek", seek_s, "A replayed source (--source replay:F.qsdb): start at S seconds from its first frame")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--stats", options.stats, "Print frame time median and p95 on exit");
  app.add_option("--max-fps", options.max_fps,
                 "Draw at most N frames per second, leaving the CPU to the pipeline (0: no limit)")
      ->check(CLI::Range(0.0, 1000.0));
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
  if (seek_s >= 0.0) options.seek_s = seek_s;
  try {
    if (!options.config_path.empty()) options.config = qs::LoadConfig(options.config_path);
    if (!scenario.empty()) options.config.simulation.scenario = scenario;
    options.rig = rig == "vergence" ? qs::RigKind::kVergence : qs::RigKind::kStereo;
  } catch (const qs::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return qs::ui::RunGroundStation(options);
}
