// ReplaySource: a recorded session (session.h) as a frame source, with Playback (seek, step,
// loop, the recorded pipeline state before each frame) for the station runner.
//
// Reading ahead: a thread of its own reads and decodes the next frames (up to read_ahead of
// them) while the pipeline works on the current one; a seek drops what it had read. Frames whose
// images were not recorded (dropped, or a damaged message) are skipped and counted; a session
// with no images at all (`--frames none`) cannot be replayed, and the constructor says so.
// Pacing: pacing_period_s() is the recorded time to the next frame (the runner divides it by its
// speed); 0.1x to 10x, or as fast as possible, is the runner's or the CLI's choice.
//
// Throws SessionError (one line naming the file) from the constructor; Next() returns nullopt at
// the end (or at `to`), and starts again at `from` when looping.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "core/frames/frame_source.h"
#include "core/pipeline/playback.h"
#include "core/pipeline/source_registry.h"
#include "core/record/session_reader.h"

namespace qs {

struct ReplayOptions {
  std::optional<double> from_s, to_s;  // seconds from the first frame; nullopt: the whole session
  bool loop = false;
  int read_ahead = 4;                   // frames decoded ahead (>= 1)
};

class ReplaySource : public FrameSource, public Playback {
 public:
  ReplaySource(const std::string& path, const ReplayOptions& options = {});
  ~ReplaySource() override;

  std::string name() const override;
  RigKind rig() const override;
  double frame_period_s() const override { return period_s_; }
  double pacing_period_s() const override;
  std::optional<FramePair> Next() override;

  PlaybackPosition position() const override;
  void Seek(std::int64_t t_ns) override;
  void StepFrames(std::int64_t n) override;
  void SetLoop(bool loop) override;
  std::optional<PipelineState> StateBeforeNext(const Config& config) override;
  const RecordedOutputs* last_recorded() const override { return has_last_ ? &last_recorded_ : nullptr; }

  const SessionInfo& info() const { return info_; }
  Config recorded_config() const { return configs_.empty() ? Config{} : configs_.front().second; }
  std::int64_t skipped_frames() const;  // without images, or damaged
  std::int64_t corrupt_messages() const;

 private:
  struct Prefetched {
    std::int64_t t_ns = 0;
    std::int64_t frame_number = 0;       // its number in the range
    std::optional<RecordedFrame> frame;  // nullopt: the end
    std::optional<RecordedEstimates> estimates;
  };
  void ReadAhead();
  // Moves so that Next() returns the frame at next_t_ns (under mutex_): from what was read ahead
  // or returned lately when it is there (a step costs nothing then), else through the index.
  void ResetTo(std::int64_t next_t_ns);
  std::int64_t Offset(double s) const;

  std::string path_;
  ReplayOptions options_;
  mutable std::mutex mutex_;  // guards everything below, and the reader
  std::condition_variable wake_, ready_;
  std::unique_ptr<SessionReader> reader_;
  SessionInfo info_;
  std::vector<std::pair<std::int64_t, Config>> configs_;
  std::int64_t begin_ns_ = 0, end_ns_ = 0;   // the play range (frame times)
  std::int64_t frames_ = 0;                   // frames in the range
  double period_s_ = 1.0 / 30.0;
  // Position: next_t_ (the frame Next() returns), frame_ (its number in the range).
  std::optional<std::int64_t> next_t_;
  std::int64_t frame_ = 0;
  std::optional<std::int64_t> last_t_;         // the frame last returned
  std::deque<Prefetched> ahead_;
  std::optional<std::int64_t> ahead_from_;     // the read-ahead thread reads after this time
  std::int64_t ahead_frame_ = 0;               // the number of the frame it reads next
  std::int64_t begin_count_ = 0;               // frames before begin_ns_
  std::deque<Prefetched> recent_;              // the last frames Next() returned, newest last
  std::int64_t generation_ = 0;                // changes at each seek
  std::int64_t skipped_ = 0;
  std::int64_t ahead_corrupt_ = 0;  // damaged messages the read-ahead thread's connection met
  bool stop_ = false;
  RecordedOutputs last_recorded_;
  bool has_last_ = false;
  std::thread thread_;
};

// Registers the "replay" kind ("replay:F.qsdb") in the registry.
void RegisterReplaySource(SourceRegistry* registry);

}  // namespace qs
