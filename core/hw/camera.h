// Camera: one camera of a live pair as the camera-pair source reads it (issue 17). A camera
// delivers BGR frames, each with the time of its exposure, and optionally the undecoded MJPG
// bytes it came as. Implementations: V4l2Camera (camera_v4l2.h, a webcam through OpenCV's V4L2
// backend), VideoCamera (video_camera.h, a recorded file), and the tests' fakes.
//
// Clock: CameraFrame::t_ns is nanoseconds of the host's monotonic clock (std::chrono::steady_clock,
// CLOCK_MONOTONIC on Linux) for a live camera; a video file's frames carry the file's own clock
// (video_camera.h). The two cameras of a pair must share one clock: the pairing compares them.
//
// Threads: a camera is used by one thread at a time (its reader, camera_reader.h), Open, Read,
// Close, details() and SetControl alike.
// Errors: nothing throws for a device fault; Open returns why it failed and Read returns kFailed
// with the reason (one line), after which the reader closes and reopens the camera.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace qs {

struct CameraFrame {
  cv::Mat image;          // CV_8UC3 BGR
  std::int64_t t_ns = 0;  // exposure time (see above)
  // The camera's own MJPG bytes of `image` when it delivered them undecoded; null otherwise.
  std::shared_ptr<const std::vector<std::uint8_t>> jpeg;
  // Set by the reader: steady_clock ns when the frame left it (the latency benchmark's start).
  std::int64_t handoff_ns = 0;
};

enum class CameraRead {
  kFrame,   // *frame filled
  kEnd,     // a finite camera (a file) has no more frames
  kFailed,  // the read failed or timed out: the device is away; reopen it
};

class Camera {
 public:
  virtual ~Camera() = default;
  // "/dev/video0", "left.avi": what the operator knows it by.
  virtual std::string name() const = 0;
  // Opens (or reopens after kFailed). "" when open, else why not, one line.
  virtual std::string Open() = 0;
  virtual void Close() = 0;
  // The next frame; blocks at most the camera's read timeout (a live camera) before kFailed.
  virtual CameraRead Read(CameraFrame* frame, std::string* error) = 0;
  // Nominal frame rate (Hz) once open; 0 when unknown.
  virtual double fps() const = 0;
  // Image size once known (a file: when open; a webcam: after its first frame); 0x0 before.
  virtual cv::Size size() const = 0;
  // Wakes a Read that waits (a paced file sleeping until its frame's time) so that it returns
  // kEnd soon. The one call that may come from another thread than the reader's.
  virtual void Cancel() {}
  // What the status panel shows once open: ("size", "640x480"), ("fourcc", "MJPG"), ...; also
  // the controls the camera refused ("refused", "exposure=-6, gain=10").
  virtual std::vector<std::pair<std::string, std::string>> details() const { return {}; }
  // "exposure", "gain", "auto_exposure" (0/1) on an open camera. "" when applied, else why not.
  virtual std::string SetControl(const std::string& control, double value) {
    (void)control, (void)value;
    return "this camera has no controls";
  }
};

// The message for a failed V4L2 open/stream start (a pure function, tested): errno_value is the
// errno after the failure (0 unknown), opencv_text what OpenCV printed or threw ("" none). ENOSPC,
// or "No space left on device" in the text, is VIDIOC_STREAMON refusing a stream the USB bus has
// no bandwidth left for; the message says so and what to do. Otherwise a line naming the device
// and the system's reason.
std::string DescribeCameraFailure(const std::string& device, int errno_value,
                                  const std::string& opencv_text);

}  // namespace qs
