// HeightPlot (panel e): every height source against the truth over a scrolling time window, each
// with its 1-sigma band, and below it each source's error (estimate - truth) with the same band.
// Drawn with ImGui draw lists (ImGui 1.86 has no plot widget beyond PlotLines). Owns its history
// (fed with the runner's HistorySamples); a sample earlier than the last one (a restarted
// flight) clears it. Sources are whatever the samples carry (stereo today; vergence, monocular,
// fused appear by themselves when the pipeline adds them). A replayed session also carries what
// was recorded for each frame (HistorySample::recorded): drawn as a second, dashed and dimmer
// trace per source, labelled "recorded" (the what-if: this run against the recorded one).
#pragma once

#include <deque>
#include <vector>

#include "core/pipeline/station_runner.h"

namespace qs::ui {

class HeightPlot {
 public:
  void Add(const std::vector<HistorySample>& samples);
  void Draw();
  void Clear() { samples_.clear(); }  // the runner's history_epoch changed (a seek, a new source)

 private:
  std::deque<HistorySample> samples_;
  float window_s_ = 20.0f;
  bool show_[4] = {true, true, true, true};  // by HeightSource
  bool show_recorded_ = true;
};

}  // namespace qs::ui
