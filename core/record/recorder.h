// Recorder: the station runner's tap (core/pipeline/playback.h) that records a session
// (session.h) through a SessionWriter: every frame pair, the snapshot's estimates and tracks, the
// pipeline state after each frame (the checkpoints a seek restores), the truth and vehicle
// sample of a simulated source, the configs and the operator's events. `fly --record` calls it
// directly, without a runner.
//
// A recording follows one run of one source: when the source restarts, changes or ends, the
// session is closed (OnSourceEnd) and the status says why. A frame whose time does not follow the
// last one's is left out and counted (a session's frame times increase).
//
// Threads: the StationTap calls come from the runner's loop thread; status() from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "core/pipeline/playback.h"
#include "core/record/session_writer.h"

namespace qs {

struct RecorderStatus {
  std::string path;
  bool open = false;          // still recording
  std::string ended;          // why it stopped ("" while open)
  std::int64_t frames = 0;    // frames recorded (with or without images)
  std::int64_t out_of_order = 0;
  SessionWriterStats writer;
};

class Recorder : public StationTap {
 public:
  // Creates the file (SessionWriter's rules). info.config_yaml is filled from `config` when empty.
  Recorder(const std::string& path, SessionInfo info, const Config& config, const SessionWriterOptions& options = {});
  ~Recorder() override;

  void OnAttach(std::int64_t t_ns, const Config& config, const PipelineState& before) override;
  void OnFrame(const FramePair& pair, const PipelineSnapshot& snapshot, const PipelineState& after) override;
  void OnConfig(std::int64_t t_ns, const Config& config) override;
  void OnEvent(std::int64_t t_ns, const std::string& kind, const std::string& detail) override;
  void OnSourceEnd(const std::string& why) override;

  RecorderStatus status() const;
  // Closes the session (idempotent); false when the writing had failed.
  bool Close(const std::string& why = "closed");

 private:
  SessionWriter writer_;
  mutable std::mutex mutex_;
  bool open_ = true;
  std::string ended_;
  std::int64_t frames_ = 0, out_of_order_ = 0;
  std::int64_t last_t_ns_ = 0;
  bool has_last_ = false;
  std::optional<PipelineState> before_first_;  // written with the first frame
};

}  // namespace qs
