// Live devices as the station shows them (the Devices panel, `quadsight-cli devices`), and the
// two optional interfaces a live source implements beside FrameSource (as a recorded one
// implements Playback, playback.h):
//   DeviceReporter  the status of every device the source reads (cameras, the pan-tilt
//                   controller), and camera/servo controls set from the panel;
//   RigFeedback     the pipeline's result for each pair the source delivered: the vergence rig's
//                   visual servo runs on it and sends its targets to the heads (core/hw).
// The station runner (station_runner.h) publishes device_status() in RunnerStatus::devices after
// every turn and calls OnSnapshot after every frame; both on the runner's loop thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/rigs.h"
#include "core/pipeline/pipeline.h"

namespace qs {

struct DeviceStatus {
  std::string name;       // "left /dev/video0", "pan-tilt /dev/hidraw3", "pan-tilt (simulated)"
  std::string kind;       // "camera" | "pantilt" | "pair" (the pairing of two cameras)
  bool connected = false;
  bool simulated = false;  // a simulated device (the GUI says so)
  double frames_per_s = 0.0;   // frames (or reports) per second, recent
  std::int64_t frames = 0;     // frames (reports) received since the source started
  std::int64_t dropped = 0;    // frames superseded before use / reports malformed or unknown
  std::int64_t rejected = 0;   // pairs beyond the skew limit
  double skew_ms = 0.0;        // the last pair's |t_right - t_left|
  double max_skew_ms = 0.0;    // the largest accepted since the start
  std::int64_t reconnects = 0;
  std::string last_error;      // "" none; the newest fault, in words
  // A pan-tilt controller: where the joints are and where they were sent.
  std::optional<HeadAngles> angles, targets;
  double encoder_gap_ms = 0.0;  // frame time minus the newest encoder sample used (interpolation gap)
  std::vector<std::string> faults;  // "head 1 pan at limit", "torque off", ...
  // Anything else worth a line in the panel: ("size", "640x480"), ("fourcc", "MJPG"), ...
  std::vector<std::pair<std::string, std::string>> details;
};

class DeviceReporter {
 public:
  virtual ~DeviceReporter() = default;
  virtual std::vector<DeviceStatus> device_status() const = 0;
  // A control of one device (DeviceStatus::name): "exposure", "gain", "torque" (0/1), ...
  // Returns "" when applied, else why not (unknown device or control, not supported).
  virtual std::string SetControl(const std::string& device, const std::string& control, double value) {
    (void)device, (void)control, (void)value;
    return "this source has no controls";
  }
};

class RigFeedback {
 public:
  virtual ~RigFeedback() = default;
  // After the pipeline stepped on the pair the source returned last. Must return quickly
  // (queue device writes, never block on them).
  virtual void OnSnapshot(const PipelineSnapshot& snapshot) = 0;
};

}  // namespace qs
