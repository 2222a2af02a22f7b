// Playback: what a recorded source offers beyond FrameSource (core/record/replay_source.h
// implements it), so that the station runner can seek, step back and restore the pipeline state
// a straight play would have had, without knowing where the frames come from.
//
// Positions are frame times (t_ns of the recording's clock). Seek(t) moves to the frame at or
// before t (the first frame when t is before it): the next Next() returns that frame.
// Threads: as FrameSource (the pipeline's thread).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "core/config/config.h"
#include "core/estimation/height_estimate.h"
#include "core/pipeline/pipeline.h"

namespace qs {

struct PlaybackPosition {
  std::int64_t frame = 0;         // number of the frame Next() returns next (0-based)
  std::int64_t frames = 0;        // in the recording
  std::int64_t t_ns = 0;          // its time
  std::int64_t begin_ns = 0, end_ns = 0;  // first and last frame
};

// What was recorded with the frame Next() last returned.
struct RecordedOutputs {
  std::int64_t t_ns = 0;
  std::vector<HeightEstimate> estimates;
  std::optional<Eigen::Vector3d> p_WS_estimated;
};

class Playback {
 public:
  virtual ~Playback() = default;
  virtual PlaybackPosition position() const = 0;
  virtual void Seek(std::int64_t t_ns) = 0;
  // Moves by n frames from the frame last returned (n = 0 repeats it; negative: back).
  virtual void StepFrames(std::int64_t n) = 0;
  virtual void SetLoop(bool loop) = 0;
  // The pipeline state recorded just before the next frame (after the frame before it; for the
  // first frame, the state the recorder started with), when the recording has it and it was
  // made under a config that `config` can carry on from (Pipeline::StateCarriesOver).
  virtual std::optional<PipelineState> StateBeforeNext(const Config& config) = 0;
  virtual const RecordedOutputs* last_recorded() const = 0;
};

// StationTap: whatever wants every frame the station runner processes (the recorder). Called on
// the runner's loop thread, after each frame is published; must return quickly (queue, not write).
class StationTap {
 public:
  virtual ~StationTap() = default;
  virtual void OnFrame(const FramePair& pair, const PipelineSnapshot& snapshot, const PipelineState& after) = 0;
  // Attached (or a new source started under it): the config and the pipeline state before the
  // next frame.
  virtual void OnAttach(std::int64_t t_ns, const Config& config, const PipelineState& before) = 0;
  virtual void OnConfig(std::int64_t t_ns, const Config& config) = 0;
  virtual void OnEvent(std::int64_t t_ns, const std::string& kind, const std::string& detail) = 0;
  // The source restarted, changed or ended: the tap's session is over.
  virtual void OnSourceEnd(const std::string& why) = 0;
};

}  // namespace qs
