// Timeline: the play controls of a recorded source (status().playback set), drawn under the
// camera pair: play/pause, one frame back/forward, speed (0.1x to 10x), loop, a scrub bar over
// the recording's [begin, end] that seeks while dragged, the time and "frame k / n", and markers
// on the bar at config and HSV changes, tracker losses and dropped frames. Keyboard (only while
// no text field has focus): space pauses, left/right one frame, shift+left/right one second.
//
// The markers and the whole recorded trajectory come from ReadOverview (core/record/
// session_tools.h), read once per replayed file on a background thread (std::async) when a
// "replay:F" source starts; overview() is null until it has arrived (or when it failed: error()).
// Times are seconds of the recording's clock (PlaybackPosition's t_ns * 1e-9). Draw() returns
// what the operator asked for; the owner passes it to the StationRunner. UI thread only.
#pragma once

#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/station_runner.h"
#include "core/record/session_tools.h"

namespace qs::ui {

struct PlaybackCommand {
  bool restart = false;                     // the play had ended: build the source again first
  std::optional<bool> paused;
  std::optional<std::int64_t> step_frames;  // StepFrames(n)
  std::optional<double> seek_s;             // Seek(t_s)
  std::optional<double> speed;
  std::optional<bool> loop;
};

class Timeline {
 public:
  Timeline() = default;
  ~Timeline();  // waits for an overview still being read
  Timeline(const Timeline&) = delete;
  Timeline& operator=(const Timeline&) = delete;

  // Each UI frame, before Draw: starts reading the overview when a new replay source runs and
  // takes it when it has arrived. Returns true on the frame the overview arrived.
  bool Update(const RunnerStatus& runner);
  // Height of the bar and its controls (px), for the owner's layout.
  float height() const;
  PlaybackCommand Draw(const RunnerStatus& runner);
  // The keyboard shortcuts (call once per frame while a replay runs).
  PlaybackCommand Keys(const RunnerStatus& runner) const;

  const std::shared_ptr<const SessionOverview>& overview() const { return overview_; }
  const std::string& error() const { return error_; }

 private:
  std::string path_;  // the replayed file whose overview is (being) read
  std::future<SessionOverview> loading_;
  // Reads started for files no longer shown: kept until they finish, so that dropping one never
  // waits on the UI thread.
  std::vector<std::future<SessionOverview>> retired_;
  std::shared_ptr<const SessionOverview> overview_;
  std::string error_;
  bool dragging_ = false;
  double drag_t_s_ = 0.0;
  std::optional<double> last_seek_s_;
};

}  // namespace qs::ui
