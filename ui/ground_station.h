// The ground station's window and loop: GLFW + Dear ImGui over the headless core.
//
// RunGroundStation opens the window, draws the panels until the window is closed (or for
// options.frames frames), and returns the process exit code: 0 after a normal run, 2 when no
// display can be opened (the message names quadsight-cli as the headless alternative) or the
// screenshot cannot be written. No GLFW, GL or ImGui type appears in this header.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "core/config/config.h"
#include "core/frames/frame_pair.h"
#include "core/pipeline/source_registry.h"
#include "ui/calibration_session.h"
#include "ui/devices_panel.h"

namespace qs::ui {

struct GroundStationOptions {
  Config config;
  std::string config_path;     // "" when the built-in defaults are in use
  std::string source = "sim";      // a source specification (core/pipeline/source_registry.h)
  RigKind rig = RigKind::kStereo;  // the source's rig (the scenario is in config)
  int frames = 0;              // quit after this many frames; 0 = run until closed
  std::string screenshot_path; // PNG of the last frame, "" for none
  std::string record_path;     // record a session into this file from the start ("" none)
  std::optional<double> seek_s;  // a replayed source: start at this many seconds from its first frame
  bool stats = false;          // print frame time median and p95 on exit
  // The UI draws at most this many frames per second and leaves the rest of the CPU to the
  // pipeline's worker (a software rasteriser shares the same cores); 0: no limit.
  double max_fps = 90.0;
  int width_px = 1280;
  int height_px = 800;

  // Live devices (issue 17). The app fills these two from hw/ (ListCameras, ListHidDevices;
  // RegisterHardwareSources, the heads' connector): the ground station itself knows no device.
  // enumerate_devices runs on the Devices panel's worker thread, once at start and on Scan.
  EnumerateDevices enumerate_devices;                      // empty: nothing to list
  std::function<void(SourceRegistry*)> register_sources;  // more source kinds; empty: sim and replay only
  bool devices_panel = false;            // open the Devices panel at start
  // Open the calibration wizard at start on this folder of leftNN/rightNN pairs ("" none);
  // calibration_auto: capture every pair and calibrate (the last frame waits for the result).
  std::string calibration_wizard_dir;
  bool calibration_auto = false;
  BoardSpec calibration_board;
};

int RunGroundStation(const GroundStationOptions& options);

}  // namespace qs::ui
