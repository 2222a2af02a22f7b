// FrameSource: the producer interface every source of FramePairs implements (DESIGN.md, The
// pipeline): the simulated rig (core/sim), and later live cameras and heads (core/hw) and a
// recorded session (replay). The station runner (core/pipeline/station_runner.h) and the CLI
// loop over it and know nothing else of a source.
//
// Pacing belongs to the source: pacing_period_s() says how long a consumer should wait between
// frames at speed 1 (a simulated source: its camera period; a live one: 0, its reads block until
// a frame arrives; a replay: the time to its next recorded frame).
// Threads: a source is used by one thread at a time (the pipeline's).
// Errors: Next() throws std::runtime_error (or a subclass) for a fault the source cannot
// recover from (the runner reports it and stops); it returns nullopt at the end of a finite
// stream. A live source whose device is away (unplugged, reconnecting) or late throws
// FrameTimeout from Next() after its read timeout instead: no frame this turn, the stream goes on
// (the runner shows the message and calls Next() again; the CLI waits within its own limit).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

#include "core/frames/frame_pair.h"

namespace qs {

struct StereoCalibrationUncertainty;  // core/estimation/calibration_uncertainty.h

// No pair within the source's read timeout; the source is still usable (see above).
class FrameTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // What the operator sees: "sim:hover (stereo)", "replay:<file>", "cameras:/dev/video0,..."
  virtual std::string name() const = 0;
  virtual RigKind rig() const = 0;
  // Nominal time between frames (s), > 0.
  virtual double frame_period_s() const = 0;
  // Wall-clock time a consumer should leave between frames at speed 1 (s); 0: do not pace (the
  // source blocks on its own). Default: the frame period.
  virtual double pacing_period_s() const { return frame_period_s(); }
  // The rectified stereo geometry of this source's images when it knows it (a calibrated camera
  // pair): whoever runs the pipeline on it uses this instead of the config's camera and baseline
  // (PipelineOptions::stereo_rig). nullopt: the config's.
  virtual std::optional<StereoRig> stereo_rig() const { return std::nullopt; }
  // How well that geometry is known (its calibration's uncertainty, owned by the source, valid
  // while it lives): whoever runs the pipeline copies it into PipelineOptions::stereo_uncertainty.
  // nullptr: unknown. (Declared only: frames does not depend on estimation.)
  virtual const StereoCalibrationUncertainty* stereo_uncertainty() const { return nullptr; }
  // The next pair; nullopt at the end of a finite stream.
  virtual std::optional<FramePair> Next() = 0;
};

}  // namespace qs
