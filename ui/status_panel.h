// StatusPanel (panel f) with the source controls: the source and its scenario and rig, pause,
// step, speed and restart; the simulated rig flown (ideal or realistic); the UI and pipeline frame rates; the latency of each pipeline stage;
// the trackers' states; the height estimates; warnings. Owns only its control values; Draw()
// returns what the operator asked for, and the owner passes it to the StationRunner.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.h"
#include "core/pipeline/station_runner.h"

namespace qs::ui {

struct SourceCommand {
  std::optional<std::string> scenario;  // a new simulation.scenario
  std::optional<RigKind> rig;
  std::optional<bool> paused;
  bool step = false;
  bool restart = false;
  std::optional<double> speed;
};

struct StatusPanel {
  float speed = 1.0f;
  bool paused = false;

  // flown_rig: the simulated rig (RealismProfile::Describe, core/sim/realism.h), "" for a source
  // that is not the simulated world; ui_ms: the UI's last frame time, ui_median_ms its median;
  // notes: app-level warnings (shader or mesh files missing).
  SourceCommand Draw(const PipelineSnapshot* snapshot, const RunnerStatus& runner, const std::string& scenario,
                     RigKind rig, const std::string& flown_rig, double ui_ms, double ui_median_ms, const std::vector<std::string>& notes);
};

}  // namespace qs::ui
