// SessionPanel: the recording and session controls of the status tile.
//   Record: a file name (default session-YYYYmmdd-HHMMSS.qsdb in the current folder), Record and
//           Stop; while recording, the file, its size (MB), the frames and the frames dropped; once
//           the recorder has stopped by itself (the source restarted or ended), why.
//   Open:   a session file (a path field, the recent files of this run and the *.qsdb files of
//           the current folder) and Open, which replays it ("replay:F" source).
// Owns only its text fields, the recent files and the last message; Draw() returns what the
// operator asked for, and the owner builds the Recorder or sets the source (a Recorder that
// cannot create its file comes back as SetMessage). UI thread only.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/station_runner.h"
#include "core/record/recorder.h"

namespace qs::ui {

struct SessionCommand {
  std::optional<std::string> record;  // start recording into this file
  bool stop = false;                  // stop the recording
  std::optional<std::string> open;    // replay this session file
};

class SessionPanel {
 public:
  SessionPanel();
  // recorder: the current (or last) recording's status, nullopt when none was started.
  SessionCommand Draw(const RunnerStatus& runner, const std::optional<RecorderStatus>& recorder);
  void SetMessage(const std::string& message) { message_ = message; }
  void AddRecent(const std::string& path);  // most recent first, a few kept

  // session-YYYYmmdd-HHMMSS.qsdb for the local time now.
  static std::string DefaultFileName();

 private:
  char record_path_[512] = {};
  char open_path_[512] = {};
  std::vector<std::string> recent_;
  std::string message_;
  bool was_recording_ = false;  // a new default name once a recording has ended
};

}  // namespace qs::ui
