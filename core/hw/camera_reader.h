// CameraReader: the reader thread of one live camera (issue 17). It reads the camera as fast as
// it delivers and keeps only the newest frame (a slow consumer gets the latest exposure, never a
// stale buffer); a frame replaced before it was taken counts as dropped. A camera that fails (a
// read fails or times out: unplugged) is reported lost, closed and reopened every retry_s until
// it is back; the reader then goes on and counts the reconnect. A finite camera (a file) ends.
//
// Every published frame, loss and end bumps a FrameSignal, which the consumer (the camera-pair
// source, one signal for both cameras) waits on.
// Threads: one worker per reader, started by Start() and joined by Stop() or the destructor;
// every public method may be called from any thread. Controls are queued and applied by the
// worker between reads (a VideoCapture is not used from two threads).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/hw/camera.h"
#include "core/pipeline/devices.h"

namespace qs {

class FrameSignal {
 public:
  std::int64_t generation() const;
  void Notify();
  // True when the generation differs from `seen` before the deadline.
  bool WaitChange(std::int64_t seen, std::chrono::steady_clock::time_point deadline) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::int64_t generation_ = 0;
};

class CameraReader {
 public:
  // role: "left" | "right" (the status names the device "left /dev/video0"). open: the camera
  // is open already (the source opened it to report a bad device at once).
  CameraReader(std::unique_ptr<Camera> camera, std::string role, FrameSignal* signal, bool open,
               double retry_s = 1.0);
  ~CameraReader();
  CameraReader(const CameraReader&) = delete;
  CameraReader& operator=(const CameraReader&) = delete;

  void Start();
  void Stop();  // idempotent; joins

  // The newest frame not taken before, if any.
  std::optional<CameraFrame> Take();
  bool lost() const;
  bool ended() const;
  std::string device_name() const { return role_ + " " + camera_name_; }
  DeviceStatus status() const;
  void QueueControl(const std::string& control, double value);
  double fps() const;  // the camera's nominal rate (0 unknown)

 private:
  void Run();
  bool WaitRetry();  // false when stopping

  std::unique_ptr<Camera> camera_;
  const std::string role_, camera_name_;
  FrameSignal* signal_;
  const double retry_s_;
  bool open_;
  std::thread worker_;

  mutable std::mutex mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::optional<CameraFrame> slot_;
  bool lost_ = false, ended_ = false, ever_open_ = false;
  std::int64_t frames_ = 0, dropped_ = 0, reconnects_ = 0;
  std::string last_error_;
  std::vector<std::pair<std::string, std::string>> details_;
  std::deque<std::chrono::steady_clock::time_point> recent_;
  std::vector<std::pair<std::string, double>> controls_;
  double fps_ = 0.0;
};

}  // namespace qs
